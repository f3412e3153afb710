"""Benchmark: compiled kernels against the plain-Python loop, measured side by side.

Each figure is the median of ``repeats`` timings, after one warm-up call (numba compilation is
not timed). The compiled random-sharing kernel and the plain-Python loop of
:mod:`couette_dem.fbm.reference` load the same bundles with the same random numbers, and the
benchmark checks that they agree before reporting the ratio.
"""

from __future__ import annotations

import statistics
import time

import numba
import numpy as np

from couette_dem.common.errors import ConfigError

from .els import els_cascade, els_strength
from .reference import rfbm_bundle_py, stream_key_py
from .rfbm_heap import rfbm_run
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


def benchmark(
    n_fibers: int = 100,
    n_bundles: int = 100_000,
    python_bundles: int = 300,
    thresholds: str | Thresholds | object = "weibull:shape=2",
    seed: int = 1,
    repeats: int = 3,
    threads: int = 1,
    els_bundles: int = 100_000,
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

    Returns
    -------
    dict
        ``rfbm_kernel_bundles_per_s`` (thresholds given), ``rfbm_run_bundles_per_s``
        (thresholds drawn too), ``python_bundles_per_s``, ``ratio`` (kernel / Python),
        ``time_1e6_bundles_s`` (extrapolated from the run figure), ``els_sorted_fibers_per_s``,
        ``els_cascade_fibers_per_s``, ``agree`` (kernel == Python on the timed bundles),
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
        "machine": machine(),
    }


def format_benchmark(res: dict) -> str:
    """Human-readable lines of a :func:`benchmark` result."""
    m = res["machine"]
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
        ]
    )
