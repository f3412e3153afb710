"""What every benchmark shares: the stamp of a result (the machine it ran on, the UTC date, the
command line and the package's version), the one-line machine description of their reports, the
folder their runs and files go to, and the JSON files they write (``--out``'s and ``--result``'s).

A benchmark's ``--result FILE`` writes its result with that stamp: the docs' Performance page
is generated from such files under ``docs/data/bench/`` (``docs/gen_performance.py``).
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path

from couette_dem.common import jsonio
from couette_dem.common.machine import command_line, describe
from couette_dem.common.version import __version__


def engine_version() -> str | None:
    """The engine's version (:meth:`couette_dem.engine.runner.EngineProfile.version`), None
    where no engine can be started."""
    from couette_dem.engine.runner import EngineProfile

    try:
        return EngineProfile().version()
    except Exception:  # no engine installed, or one that does not answer -h: the stamp says so
        return None


def stamp(engine: bool | str = False) -> dict:
    """The stamp of a benchmark's result, taken when it starts.

    Parameters
    ----------
    engine : bool or str
        True: record the engine's version (:func:`engine_version`, which starts the engine once
        with ``-h``); a string: that version, already known; False: the benchmark runs no
        engine and ``machine.engine`` is None.

    Returns
    -------
    dict
        ``machine`` (:func:`couette_dem.common.machine.describe`, with the load average at the
        time of the call, and ``engine``), ``date`` (UTC, ISO 8601 to the second), ``command``
        (:func:`couette_dem.common.machine.command_line`) and ``version`` (the package's).
    """
    version = engine if isinstance(engine, str) else (engine_version() if engine else None)
    machine = {**describe(), "engine": version}
    return {
        "machine": machine,
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "command": command_line(),
        "version": __version__,
    }


def with_stamp(result: dict, started: dict) -> dict:
    """``result`` with every key of the stamp ``started`` it lacks (its own keys win; its
    ``machine`` is completed key by key)."""
    out = {**started, **result}
    out["machine"] = {**started.get("machine", {}), **(result.get("machine") or {})}
    return out


def write_result(result: dict, path: str | Path | None, started: dict | None = None) -> dict:
    """Write ``result``, completed by :func:`with_stamp`, to the JSON file ``path`` (the
    ``--result`` of every benchmark; its folder made if missing) when ``path`` is given.

    Parameters
    ----------
    result : dict
        A benchmark's result.
    path : str or Path, optional
        The file to write; None: nothing is written.
    started : dict, optional
        The stamp taken when the benchmark started (default: :func:`stamp` now, no engine).

    Returns
    -------
    dict
        The completed result.
    """
    full = with_stamp(result, started if started is not None else stamp())
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        jsonio.write_json(Path(path), full)
    return full


def num(value: float | None) -> float:
    """A figure of a result, NaN where its JSON has null (the package's policy for NaN and
    infinities), so that a report formats a result and its JSON alike."""
    return math.nan if value is None else value


def machine_line(res: dict) -> str:
    """``machine: PROCESSOR, N CPUs, PLATFORM, load average L; date DATE`` of a result's stamp
    (load average over the last minute; '-' where the system has none)."""
    m = res["machine"]
    load = (m.get("load_average") or [None])[0]
    shown = "-" if load is None or not math.isfinite(load) else f"{load:.2f}"
    return (
        f"machine: {m['processor']}, {m['cpu_count']} CPUs, {m['platform']}, load average {shown}; date {res['date']}"
    )


@contextmanager
def work_folder(out: str | Path | None, prefix: str) -> Iterator[Path]:
    """The folder of a benchmark's runs and files.

    Parameters
    ----------
    out : str or Path, optional
        A folder to keep (made if missing). None: a temporary folder, removed on exit.
    prefix : str
        Name prefix of the temporary folder.

    Yields
    ------
    Path
    """
    if out is not None:
        path = Path(out)
        path.mkdir(parents=True, exist_ok=True)
        yield path
        return
    with tempfile.TemporaryDirectory(prefix=prefix) as tmp:
        yield Path(tmp)


def keep(result: dict, out: str | Path | None, name: str) -> dict:
    """Write ``result`` to ``out/name`` (:func:`couette_dem.common.jsonio.write_json`) when
    ``out`` is given; return ``result``."""
    if out is not None:
        jsonio.write_json(Path(out) / name, result)
    return result
