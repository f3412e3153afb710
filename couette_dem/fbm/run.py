"""Runs of M bundles (either sharing rule), chunked, and their summary.

Bundles are simulated in chunks of ``chunk`` bundles so that memory stays bounded; since every
bundle draws from streams keyed by ``(seed, bundle index)``, the results do not depend on the
chunk size nor on the number of threads.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from couette_dem.common.errors import ConfigError, InputDataError

from .els import els_cascade
from .fits import fit_burst_exponent, fit_load_tail
from .rfbm_heap import rfbm_run
from .thresholds import Thresholds, as_seed, as_thresholds

SHARING = ("equal", "random")


@dataclass
class FBMResult:
    """Output of :func:`run_bundles`.

    Attributes
    ----------
    strength : ndarray (M,)
        ``S / N``, the load per fiber at which each bundle fails (Daniels' convention).
    n_final : ndarray of int (M,)
        Fibers intact just before the final rupture (= size of the final cascade).
    loads : ndarray
        Loads of those fibers, each over its bundle's mean load ``S / n_final``, pooled over
        the first ``keep_loads`` bundles (with equal sharing all are 1).
    burst_hist : ndarray of int (N + 1,)
        ``burst_hist[d]`` = bursts of ``d`` fibers, final cascades excluded.
    conservation_error : float
        Largest relative error of the total load after any cascade (random sharing with
        ``check=True``; NaN otherwise).
    """

    n_fibers: int
    n_bundles: int
    sharing: str
    thresholds: str
    seed: int
    strength: np.ndarray
    n_final: np.ndarray
    loads: np.ndarray
    burst_hist: np.ndarray
    conservation_error: float = float("nan")
    elapsed_s: float = 0.0


def check_counts(n_fibers: int, n_bundles: int) -> None:
    """Validate N and M (integers, N >= 2, M >= 1)."""
    if isinstance(n_fibers, bool) or not isinstance(n_fibers, (int, np.integer)) or n_fibers < 2:
        raise ConfigError("fibers", n_fibers, "an integer >= 2")
    if isinstance(n_bundles, bool) or not isinstance(n_bundles, (int, np.integer)) or n_bundles < 1:
        raise ConfigError("bundles", n_bundles, "an integer >= 1")


#: fibers per chunk when ``chunk`` is not given (8 MB of thresholds: the draws stay in cache)
CHUNK_FIBERS = 2**20


def run_bundles(
    n_fibers: int,
    n_bundles: int,
    thresholds: str | Thresholds | object,
    sharing: str = "random",
    seed: int = 0,
    *,
    chunk: int | None = None,
    keep_loads: int = 20_000,
    check: bool = False,
    threads: int | None = None,
) -> FBMResult:
    """Load ``n_bundles`` bundles of ``n_fibers`` fibers to complete failure.

    Parameters
    ----------
    n_fibers, n_bundles : int
        N >= 2 and M >= 1.
    thresholds : str, Thresholds or frozen scipy.stats distribution
        Threshold distribution (SPEC, see :mod:`couette_dem.fbm.thresholds`).
    sharing : {"random", "equal"}
        Load sharing rule.
    seed : int
        Run seed in [0, 2**64).
    chunk : int, optional
        Bundles per chunk (memory ~ ``chunk * N * 16`` bytes); by default about
        :data:`CHUNK_FIBERS` fibers per chunk.
    keep_loads : int
        Keep the loads before the final rupture of this many bundles (the first ones).
    check : bool
        Measure load conservation through every cascade (random sharing).
    threads : int, optional
        Numba threads; results are the same for any number.

    Returns
    -------
    FBMResult
    """
    check_counts(n_fibers, n_bundles)
    if sharing not in SHARING:
        raise ConfigError("sharing", sharing, f"one of {list(SHARING)}")
    if chunk is None:
        chunk = max(1, CHUNK_FIBERS // n_fibers)
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ConfigError("chunk", chunk, "an integer >= 1")
    dist = as_thresholds(thresholds)
    seed64 = as_seed(seed)
    old_threads = numba.get_num_threads()
    if threads is not None:
        most = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]  # numba.config sets its NUMBA_* names at run time
        if not 1 <= int(threads) <= most:
            raise ConfigError("threads", threads, f"an integer in [1, {most}]")
        numba.set_num_threads(int(threads))
    t0 = time.perf_counter()
    strength, n_final, loads, errors = [], [], [], []
    hist = np.zeros(n_fibers + 1, dtype=np.int64)
    try:
        for start in range(0, n_bundles, chunk):
            count = min(chunk, n_bundles - start)
            x = dist.draw(seed64, start, count, n_fibers)
            keep = max(0, min(count, keep_loads - start))
            if sharing == "random":
                s, k, err, ld, h = rfbm_run(x, seed64, start, keep, check)
                errors.append(err.max())
                rows = ld[:keep]
                loads.append(rows[np.isfinite(rows)])
            else:
                s, k, h = els_cascade(x)
                loads.append(np.ones(int(k[:keep].sum())))
            strength.append(s / n_fibers)
            n_final.append(k)
            hist += h
    finally:
        numba.set_num_threads(old_threads)
    elapsed = time.perf_counter() - t0
    return FBMResult(
        n_fibers=int(n_fibers),
        n_bundles=int(n_bundles),
        sharing=sharing,
        thresholds=dist.spec,
        seed=int(seed),
        strength=np.concatenate(strength),
        n_final=np.concatenate(n_final),
        loads=np.concatenate(loads),
        burst_hist=hist,
        conservation_error=float(max(errors)) if (errors and check) else float("nan"),
        elapsed_s=elapsed,
    )


def burst_range(n_fibers: int) -> tuple[int, int]:
    """Default range of the burst-exponent fit: ``[2, max(10, N // 10)]``, capped at N - 1."""
    return 2, min(n_fibers - 1, max(10, n_fibers // 10))


def summarize(result: FBMResult, *, bootstrap: int = 0, seed: int = 0) -> dict:
    """The JSON-ready summary of a run (the keys of ``couette-dem fbm --json``).

    Parameters
    ----------
    result : FBMResult
    bootstrap : int
        Resamples for the 95 % intervals of the log-normal fit (0: no intervals). Up to
        :data:`couette_dem.stats.intervals.SUBSAMPLE` bundles they are a percentile bootstrap;
        above, the likelihood's (sandwich) intervals, which cost one pass over the strengths,
        or for an irregular fit an m-out-of-n bootstrap of ``bootstrap`` resamples
        (:func:`couette_dem.stats.intervals.lognormal_ci`). Either way the cost does not grow
        with the resamples times the bundles.
    seed : int
        Seed of the resampling.

    Returns
    -------
    dict
        ``strength`` {mean, std, skewness, n} of S/N; ``lognormal`` {sigma, f0, fbar,
        ks_pvalue, ..., and with ``bootstrap`` ``ci`` {sigma, f0, fbar, skewness} -> [low,
        high] and ``ci_method`` {method, resamples, subsample}} and ``gaussian`` {mean, std,
        ks_pvalue}; ``preferred`` (:data:`couette_dem.stats.shape.VERDICTS`:
        :func:`couette_dem.stats.shape.compare_fits` on independent bundles) with its
        ``skew_sign``, ``evidence``, ``rigidity`` and ``ceiling``; ``load_tail`` {rate, beta,
        s0, n, ...} of the loads before the final rupture above their mean (null with equal sharing, where all loads are
        equal); ``bursts`` {exponent, stderr, dmin, dmax, n}; run parameters; ``elapsed_s``.
    """
    from couette_dem.stats import fits as tstats
    from couette_dem.stats import shape
    from couette_dem.stats.intervals import likelihood_ratio_interval, lognormal_ci

    s = result.strength
    out: dict[str, Any] = {
        "fibers": result.n_fibers,
        "bundles": result.n_bundles,
        "sharing": result.sharing,
        "thresholds": result.thresholds,
        "seed": result.seed,
        "strength": tstats.describe(s),
    }
    if np.ptp(s) > 0 and s.size >= 10:
        cmp = shape.compare_fits(s, bootstrap=0, independent=True)
        ln, ga = cmp["lognormal"], cmp["gaussian"]
        keys_ln = ("sigma", "f0", "fbar", "ks_pvalue", "ad_statistic", "loglik", "bic")
        out["lognormal"] = {k: ln[k] for k in keys_ln if k in ln}
        if bootstrap:
            found = lognormal_ci(s, ln, reps=bootstrap, seed=seed)
            ln["ci"] = out["lognormal"]["ci"] = found.pop("ci")
            out["lognormal"]["ci_method"] = found
            cmp["rigidity"] = shape.rigidity(cmp)  # it reads f0's interval
            if not ln["gaussian_limit"]:  # there the ratio's spread vanishes and says nothing
                cmp["evidence"]["lr_per_effective_sample_ci"] = likelihood_ratio_interval(s, ln, ga)
        out["gaussian"] = {k: ga[k] for k in ("mean", "std", "ks_pvalue", "loglik", "bic") if k in ga}
        for key in ("preferred", "skew_sign", "evidence", "rigidity", "ceiling"):
            out[key] = cmp[key]
    else:
        for key in ("lognormal", "gaussian", "preferred", "skew_sign", "evidence", "rigidity", "ceiling"):
            out[key] = None
    out["load_tail"] = None
    if result.sharing == "random" and np.count_nonzero(result.loads > 1) >= 10:
        out["load_tail"] = fit_load_tail(result.loads, 1.0)
    dmin, dmax = burst_range(result.n_fibers)
    try:
        out["bursts"] = fit_burst_exponent(result.burst_hist, dmin, dmax)
    except InputDataError as err:  # too few bursts in a tiny run: say so instead of failing
        out["bursts"] = {"exponent": None, "dmin": dmin, "dmax": dmax, "note": str(err)}
    out["bursts"]["final_mean"] = float(np.mean(result.n_final))
    if result.sharing == "random" and np.isfinite(result.conservation_error):
        out["conservation_error"] = result.conservation_error
    out["elapsed_s"] = result.elapsed_s
    return out
