"""Compile the fiber bundle kernels ahead of the first command, and keep their cache honest.

Every kernel of :mod:`~couette_dem.fbm.thresholds`, :mod:`~couette_dem.fbm.rfbm`,
:mod:`~couette_dem.fbm.els` and :mod:`~couette_dem.fbm.healing` is jitted with ``cache=True``:
numba writes the machine code next to the module (``__pycache__``) when that folder is writable,
else under the user's own cache folder (``~/.cache/numba``), or under ``NUMBA_CACHE_DIR`` when
the user sets it, and the next process loads it instead of compiling (about 15 s for the
kernels of ``couette-dem fbm``). :func:`warm_up` compiles them all on tiny inputs, with the
argument types the commands pass, so that the first real command finds them compiled
(``couette-dem fbm --warm-up``; ``scripts/demo.sh`` runs it after installing).

Numba keys a function's cache to the content of its own source file only, while the kernels of
:mod:`~couette_dem.fbm.rfbm` inline helpers of :mod:`~couette_dem.fbm.thresholds` and the healing
kernel calls :func:`~couette_dem.fbm.rfbm.load_step`: after an edit of ``thresholds.py`` alone,
the cached ``rfbm`` kernels would still run the old helpers. :func:`drop_stale_caches`, called
when :mod:`couette_dem.fbm` is imported (before anything compiles), empties the cache index of
every kernel whose module uses kernels of a source file modified after that index was written.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable
from types import ModuleType

from numba.core.dispatcher import Dispatcher

from . import els, healing, rfbm, rfbm_heap, thresholds
from .run import run_bundles

#: the modules that hold jitted kernels
KERNEL_MODULES: tuple[ModuleType, ...] = (thresholds, rfbm, rfbm_heap, els, healing)


def kernels(modules: Iterable[ModuleType] = KERNEL_MODULES) -> list[Dispatcher]:
    """The jitted functions defined in ``modules``."""
    found = []
    for module in modules:
        for obj in vars(module).values():
            if isinstance(obj, Dispatcher) and obj.py_func.__module__ == module.__name__:
                found.append(obj)
    return found


def dependencies(module: ModuleType) -> set[ModuleType]:
    """``module`` and the kernel modules whose kernels it uses, directly or through another."""
    by_name = {m.__name__: m for m in KERNEL_MODULES}
    found = {module}
    todo = [module]
    while todo:
        for obj in vars(todo.pop()).values():
            if isinstance(obj, Dispatcher):
                used = by_name.get(obj.py_func.__module__)
                if used is not None and used not in found:
                    found.add(used)
                    todo.append(used)
    return found


def index_path(kernel: Dispatcher) -> str | None:
    """Where numba keeps ``kernel``'s cache index (None: not cached, or numba's layout changed)."""
    cache = getattr(kernel, "_cache", None)
    return getattr(getattr(cache, "_cache_file", None), "_index_path", None)


def drop_stale_caches() -> list[str]:
    """Empty the cache index of every kernel older than a source file its code depends on.

    Returns the qualified names of the kernels whose index was emptied (they compile again when
    next called). An index that cannot be written is left as it is.
    """
    dropped = []
    for module in KERNEL_MODULES:
        newest = max(os.stat(m.__file__).st_mtime for m in dependencies(module) if m.__file__)
        for kernel in kernels([module]):
            index = index_path(kernel)
            try:
                if index is None or os.stat(index).st_mtime >= newest:
                    continue
                kernel._cache.flush()  # type: ignore[attr-defined]  # numba sets it when cache=True
            except OSError:  # no index yet, or a cache this user cannot write
                continue
            dropped.append(f"{module.__name__}.{kernel.py_func.__name__}")
    return dropped


def warm_up() -> dict:
    """Compile (or load from the cache) every fiber bundle kernel, with the commands' types.

    Runs ``run_bundles`` with both sharing rules, keeping and checking loads, and a short
    healing drive, all on bundles of a few fibers: what it takes is the compile (or load) time.

    Returns
    -------
    dict
        ``seconds`` taken, ``kernels`` (how many are jitted), ``cached`` (how many have a cache
        index now; the inlined helpers have none, being compiled into their callers) and
        ``cache`` (the folders of those indexes).
    """
    t0 = time.perf_counter()
    for sharing in ("random", "equal"):
        run_bundles(4, 3, "uniform", sharing, seed=1, keep_loads=2, check=sharing == "random")
    healing.drive_with_healing(4, "uniform", 2, 8, seed=1)
    found = kernels()
    indexes = [p for p in map(index_path, found) if p and os.path.exists(p)]
    return {
        "seconds": time.perf_counter() - t0,
        "kernels": len(found),
        "cached": len(indexes),
        "cache": sorted({os.path.dirname(p) for p in indexes}),
    }


def format_warm_up(res: dict) -> str:
    """One line: how long the warm-up took and where the compiled kernels are cached."""
    where = ", ".join(res["cache"]) or "nowhere (caching unavailable)"
    return (
        f"fbm kernels ready in {res['seconds']:.1f} s "
        f"({res['cached']} of {res['kernels']} kernels cached, the rest inlined in them); cache: {where}"
    )
