"""The first and the second ``couette-dem fbm`` command of a fresh install, timed
(``scripts/fbm_first_call.py``).

A fresh install is simulated without touching the working copy: the installed package is
copied (without any ``__pycache__``) into a temporary folder that is then made read-only, and
every command runs with that copy first on ``PYTHONPATH``, a ``HOME`` of its own and no
``NUMBA_CACHE_DIR``, ``XDG_CACHE_HOME`` or ``COUETTE_DEM_CACHE``: numba finds no cache and
writes where it would for a new user (for a non-root user, under that ``HOME``; root can write
the read-only copy, so numba caches next to its sources). Then, in turn and each in its own
process: the warm-up (``couette-dem fbm --warm-up``, unless told not to), the first and the
second command (the default ``fbm`` command, its intervals included, unless ``bootstrap`` says
otherwise). :func:`first_call` gives the wall and CPU times, the first/second ratios and where
the cache files went.
"""

from __future__ import annotations

import os
import resource
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: variables that would point numba or the package at an existing cache
CACHE_VARIABLES = ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME", "COUETTE_DEM_CACHE")


def fresh_copy(root: Path, package: Path) -> Path:
    """The package folder ``package`` copied under ``root`` without compiled files, read-only."""
    site = root / "site"
    shutil.copytree(package, site / package.name, ignore=shutil.ignore_patterns("__pycache__"))
    for path in [site, *site.rglob("*")]:
        mode = path.stat().st_mode
        path.chmod(mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    return site


def timed(argv: list[str], env: dict, cwd: Path) -> dict:
    """Wall and CPU (user + system) seconds of ``python -m couette_dem ARGV`` (its output
    discarded; a failure raises). On a busy machine the CPU time is the steadier figure."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "couette_dem", *argv], env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return {"wall_s": wall, "cpu_s": cpu}


def cache_files(root: Path) -> dict:
    """Numba index files under ``root``, counted by the folder above their module's."""
    found: dict[str, int] = {}
    for index in root.rglob("*.nbi"):
        where = str(index.parent.relative_to(root))
        found[where] = found.get(where, 0) + 1
    return found


def first_call(
    package: Path, *, bundles: int, fibers: int, threads: int, bootstrap: int | None = None, warm_up: bool = True
) -> dict:
    """Warm-up (optional), first and second ``fbm`` command of a fresh install of the package
    folder ``package``.

    Parameters
    ----------
    package : Path
        The package folder to install (e.g. an older commit's, from ``git archive``).
    bundles, fibers, threads : int
        The command's ``--bundles``, ``--fibers`` and ``--threads``.
    bootstrap : int, optional
        Its ``--bootstrap`` (None: the command's own default, intervals included).
    warm_up : bool
        Run ``couette-dem fbm --warm-up`` first.

    Returns
    -------
    dict
        ``command``, ``uid``, ``warm_up`` (with ``warm_up``), ``first`` and ``second`` (each
        ``wall_s`` and ``cpu_s``, s), ``ratio_wall``, ``ratio_cpu`` and ``cache_files``
        (``home`` and ``package``: index files per folder).
    """
    command = ["fbm", "--bundles", str(bundles), "--fibers", str(fibers), "--threads", str(threads)]
    if bootstrap is not None:  # else the command's own default, intervals included
        command += ["--bootstrap", str(bootstrap)]
    with tempfile.TemporaryDirectory(prefix="fbm_first_call_") as tmp:
        root = Path(tmp)
        site = fresh_copy(root, package)
        (root / "home").mkdir()
        env = {k: v for k, v in os.environ.items() if k not in CACHE_VARIABLES}
        env.update(HOME=str(root / "home"), PYTHONPATH=str(site))
        res: dict = {"command": ["couette-dem", *command], "uid": os.getuid()}
        if warm_up:
            res["warm_up"] = timed(["fbm", "--warm-up"], env, root)
        res["first"] = timed(command, env, root)
        res["second"] = timed(command, env, root)
        res["ratio_wall"] = res["first"]["wall_s"] / res["second"]["wall_s"]
        res["ratio_cpu"] = res["first"]["cpu_s"] / res["second"]["cpu_s"]
        res["cache_files"] = {"home": cache_files(root / "home"), "package": cache_files(site)}
        for path in [site, *site.rglob("*")]:  # let the temporary folder go
            path.chmod(path.stat().st_mode | stat.S_IWUSR)
    return res


def format_first_call(res: dict) -> str:
    """The times, the ratios, the cache files and the load averages as text."""
    lines = [
        f"{key.replace('_', '-'):8s} {res[key]['wall_s']:7.2f} s wall {res[key]['cpu_s']:7.2f} s CPU"
        for key in ("warm_up", "first", "second")
        if key in res
    ]
    lines.append(
        f"first/second {res['ratio_wall']:.2f} wall, {res['ratio_cpu']:.2f} CPU; cache files: {res['cache_files']}"
    )
    before, after = res["machine_before"]["load_average"], res["machine"]["load_average"]
    lines.append(f"load average before, after: {before} {after}")
    return "\n".join(lines)
