"""Benchmark: compiled kernels against the plain-Python loop, measured side by side.

Each figure is the median of ``repeats`` timings, after one warm-up call (numba compilation is
not timed). The compiled random-sharing kernel and the plain-Python loop of
:mod:`couette_dem.fbm.reference` load the same bundles with the same random numbers, and the
benchmark checks that they agree before reporting the ratio. :func:`kernel_sizes` times the
two random-sharing kernels, the heap's and the scan's, on the same bundles from 100 to 3e5
fibers (the scan only up to ``scan_max``) and checks that they give the same numbers.
"""

from __future__ import annotations

import functools
import statistics
import time

import numba
import numpy as np

from couette_dem.common.errors import ConfigError

from .els import els_cascade, els_strength
from .reference import rfbm_bundle_py, stream_key_py
from .rfbm_heap import HEAP_FROM, rfbm_run
from .run import run_bundles
from .thresholds import STREAM_SHARING, Thresholds, as_seed, as_thresholds


def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def machine() -> dict:
    """A short description of the machine: platform, processor, cores, numba threads."""
    from couette_dem.common.machine import describe

    return {**describe(), "numba_threads": numba.get_num_threads()}


#: the bundle sizes of :func:`kernel_sizes` (fibers)
SIZES = (100, 1000, 10_000, 30_000, 100_000, 300_000)
#: fibers loaded per timing of :func:`kernel_sizes` (bundles = this / N, at least 3)
SIZE_FIBERS = 300_000


def _kernel_rate(x: np.ndarray, seed64: np.uint64, kernel: str, repeats: int) -> float:
    """Bundles per second of ``rfbm_run`` with ``kernel`` on the rows of ``x`` (compiled first)."""
    rfbm_run(x[:1], seed64, kernel=kernel)  # compile / load from cache
    return x.shape[0] / _median_time(functools.partial(rfbm_run, x, seed64, kernel=kernel), repeats)


def kernel_sizes(
    sizes: tuple[int, ...] = SIZES,
    scan_max: int = 30_000,
    thresholds: Thresholds | str = "weibull:shape=2",
    seed: int = 1,
    repeats: int = 3,
) -> list[dict]:
    """Bundles per second of the heap's and the scan's kernels, side by side, at each size.

    Parameters
    ----------
    sizes : tuple of int
        Fibers per bundle (>= 2 each).
    scan_max : int
        Largest size the scan's kernel (~N^2 a bundle) is timed at (fibers).
    thresholds, seed, repeats
        As in :func:`benchmark`; ``max(3, SIZE_FIBERS // N)`` bundles a timing.

    Returns
    -------
    list of dict
        One per size: ``fibers``, ``bundles``, ``heap_bundles_per_s``, ``scan_bundles_per_s``
        (None above ``scan_max``), ``ratio`` (heap / scan), ``agree`` (the two kernels' strengths,
        final sizes and bursts equal to the last bit; None where the scan is not timed) and
        ``auto`` (the kernel ``rfbm_run`` picks at that size).
    """
    dist = as_thresholds(thresholds)
    seed64 = as_seed(seed)
    rows = []
    for n in sizes:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
            raise ConfigError("sizes", n, "integers >= 2")
        bundles = max(3, SIZE_FIBERS // int(n))
        x = dist.draw(seed64, 0, bundles, int(n))
        row: dict = {"fibers": int(n), "bundles": bundles, "auto": "heap" if n >= HEAP_FROM else "scan"}
        row["heap_bundles_per_s"] = _kernel_rate(x, seed64, "heap", repeats)
        row["scan_bundles_per_s"] = row["ratio"] = row["agree"] = None
        if n <= scan_max:
            row["scan_bundles_per_s"] = _kernel_rate(x, seed64, "scan", repeats)
            row["ratio"] = row["heap_bundles_per_s"] / row["scan_bundles_per_s"]
            heap, scan = rfbm_run(x, seed64, kernel="heap"), rfbm_run(x, seed64, kernel="scan")
            row["agree"] = all(np.array_equal(heap[j], scan[j]) for j in (0, 1, 4))
        rows.append(row)
    return rows


def benchmark(
    n_fibers: int = 100,
    n_bundles: int = 100_000,
    python_bundles: int = 300,
    thresholds: str | Thresholds | object = "weibull:shape=2",
    seed: int = 1,
    repeats: int = 3,
    threads: int = 1,
    els_bundles: int = 100_000,
    sizes: tuple[int, ...] = SIZES,
    scan_max: int = 30_000,
) -> dict:
    """Time the random-sharing kernel, the plain-Python loop and the ELS methods.

    Parameters
    ----------
    n_fibers : int
        Fibers per bundle.
    n_bundles : int
        Bundles given to the compiled kernel per timing.
    python_bundles : int
        Bundles given to the plain-Python loop per timing (the same first bundles).
    thresholds : str
        Threshold SPEC.
    seed : int
        Run seed.
    repeats : int
        Timings per figure; the median is reported.
    threads : int
        Numba threads for the compiled kernels (1: one core).
    els_bundles : int
        Bundles of the ELS timings (``els_bundles * n_fibers`` fibers).
    sizes, scan_max
        The sizes of :func:`kernel_sizes` (fibers; empty: none), and the largest the scan's
        kernel is timed at.

    Returns
    -------
    dict
        ``rfbm_kernel_bundles_per_s`` (thresholds given), ``rfbm_run_bundles_per_s``
        (thresholds drawn too), ``python_bundles_per_s``, ``ratio`` (kernel / Python),
        ``time_1e6_bundles_s`` (extrapolated from the run figure), ``els_sorted_fibers_per_s``,
        ``els_cascade_fibers_per_s``, ``agree`` (kernel == Python on the timed bundles),
        ``kernel_sizes`` (:func:`kernel_sizes`: the heap's and the scan's kernels by size),
        ``machine`` and the parameters.
    """
    for name, value, low in (
        ("fibers", n_fibers, 2),
        ("bundles", n_bundles, 1),
        ("python_bundles", python_bundles, 1),
        ("repeats", repeats, 1),
        ("threads", threads, 1),
        ("els_bundles", els_bundles, 1),
    ):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise ConfigError(name, value, f"an integer >= {low}")
    most = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]  # numba.config sets its NUMBA_* names at run time
    if threads > most:
        raise ConfigError("threads", threads, f"at most {most} on this machine")
    dist = as_thresholds(thresholds)
    seed64 = as_seed(seed)
    old = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        x = dist.draw(seed64, 0, n_bundles, n_fibers)
        rfbm_run(x[:10], seed64)  # compile / load from cache
        kernel = _median_time(lambda: rfbm_run(x, seed64), repeats)
        run = _median_time(lambda: run_bundles(n_fibers, n_bundles, dist, "random", seed, keep_loads=0), repeats)
        xp = [list(row) for row in x[:python_bundles]]
        keys = [stream_key_py(int(seed), STREAM_SHARING, b) for b in range(python_bundles)]
        python = _median_time(lambda: [rfbm_bundle_py(r, k) for r, k in zip(xp, keys)], repeats)
        s_kernel = rfbm_run(x[:python_bundles], seed64)[0]
        s_python = np.array([rfbm_bundle_py(r, k)[0] for r, k in zip(xp, keys)])
        agree = bool(np.allclose(s_kernel, s_python, rtol=1e-12, atol=0))
        xe = dist.draw(seed64, 0, els_bundles, n_fibers)
        els_cascade(xe[:10])
        els_sorted = _median_time(lambda: els_strength(xe), repeats)
        els_casc = _median_time(lambda: els_cascade(xe), repeats)
        by_size = kernel_sizes(tuple(sizes), scan_max, dist, seed, repeats)
    finally:
        numba.set_num_threads(old)
    fibers = els_bundles * n_fibers
    return {
        "fibers": n_fibers,
        "bundles": n_bundles,
        "python_bundles": python_bundles,
        "thresholds": dist.spec,
        "threads": threads,
        "repeats": repeats,
        "rfbm_kernel_bundles_per_s": n_bundles / kernel,
        "rfbm_run_bundles_per_s": n_bundles / run,
        "python_bundles_per_s": python_bundles / python,
        "ratio": (n_bundles / kernel) / (python_bundles / python),
        "time_1e6_bundles_s": 1e6 * run / n_bundles,
        "els_fibers": fibers,
        "els_sorted_fibers_per_s": fibers / els_sorted,
        "els_cascade_fibers_per_s": fibers / els_casc,
        "agree": agree,
        "kernel_sizes": by_size,
        "machine": machine(),
    }


def format_benchmark(res: dict) -> str:
    """Human-readable lines of a :func:`benchmark` result."""
    m = res["machine"]
    sizes = [
        f"  N = {r['fibers']:>7,}: heap {r['heap_bundles_per_s']:10,.4g} bundles/s, scan "
        + (
            f"{r['scan_bundles_per_s']:10,.4g} bundles/s, heap / scan {r['ratio']:.3g}, same numbers: {r['agree']}"
            if r["scan_bundles_per_s"]
            else "not timed"
        )
        for r in res.get("kernel_sizes") or []
    ]
    head = [f"the two random-sharing kernels by size ({res['thresholds']}, median of {res['repeats']}):"]
    return "\n".join(
        [
            f"machine: {m['platform']}, {m['processor']}, {m['cpu_count']} logical CPUs, "
            f"Python {m['python']}; numba threads used: {res['threads']}",
            f"random sharing, N = {res['fibers']}, thresholds {res['thresholds']} (median of {res['repeats']}):",
            f"  compiled kernel   {res['rfbm_kernel_bundles_per_s']:12,.0f} bundles/s ({res['bundles']:,} bundles)",
            f"  kernel + draws    {res['rfbm_run_bundles_per_s']:12,.0f} bundles/s "
            f"-> 1e6 bundles in {res['time_1e6_bundles_s']:.1f} s",
            f"  plain Python loop {res['python_bundles_per_s']:12,.0f} bundles/s ({res['python_bundles']:,} bundles)",
            f"  ratio compiled / Python: {res['ratio']:,.0f}x; same strengths: {res['agree']}",
            f"equal sharing, {res['els_fibers']:,} fibers:",
            f"  sorted formula    {res['els_sorted_fibers_per_s']:12,.3g} fibers/s",
            f"  cascade kernel    {res['els_cascade_fibers_per_s']:12,.3g} fibers/s (sort included)",
            *(head + sizes if sizes else []),
        ]
    )
