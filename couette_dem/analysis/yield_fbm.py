"""The yield torque of the DEM against the strength of random fiber bundles.

The paper's central claim: the random fiber bundle model (RFBM) reproduces the distribution of
the yield stress, i.e. the static torques f_s at the onset of slip are distributed as the
strengths S of RFBM bundles (log-normal, eq. 2). :func:`compare_yield_with_rfbm` puts the two
side by side, each over its own mean, so that only the shape is compared:

* its size: the RFBM's number of fibers N is chosen so that the coefficient of variation (CV)
  of S/<S> equals that of f_s/<f_s> (the CV falls about as N^-1/2), scanning N on a log grid
  and interpolating log CV in log N; the DEM CV's interval gives N's interval. The grid grows
  past its last size (up to :data:`MAX_FIBERS`) until the RFBM's CV falls below the lower end
  of the DEM CV's interval, so that N and its interval are interpolated, never extrapolated
  (the bundles of many fibers run on the heap-driven kernel, :mod:`couette_dem.fbm.rfbm_heap`);
* at that N: the skewness, the CV and the log-normal sigma of both, each with its interval
  (the DEM's from a bootstrap over the slips, the RFBM's from one over its bundles) and the
  interval of their difference (DEM - RFBM, the two resampled independently);
* two-sample Anderson-Darling (:func:`scipy.stats.anderson_ksamp`) and Kolmogorov-Smirnov
  (:func:`scipy.stats.ks_2samp`) tests of f_s/<f_s> against S/<S>.

The matched N may be set beside the number of strong force chains of a contact snapshot,
:func:`couette_dem.analysis.contacts.network.count_strong_chains`, the paper's reading of a
fiber (one chain, one fiber).

The log-normal sigma here is the two-parameter one, the standard deviation of ln(f / <f>)
(f0 = 0): with tens of slips the shifted fit of eq. 2 trades sigma against f0 and determines
neither, and the same estimator is applied to both samples.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as sps

from couette_dem.fbm import run_bundles
from couette_dem.fbm.figure import FIGURE3_FAMILIES

#: the threshold family of the paper's Fig. 3 used by default (the first: exponential)
DEFAULT_THRESHOLDS = FIGURE3_FAMILIES[0]
#: bundle sizes scanned for the CV match: 10 to 1000 fibers, 11 points on a log grid
DEFAULT_SIZES = tuple(int(round(v)) for v in np.geomspace(10, 1000, 11))
#: fewest slips compared
MIN_SLIPS = 5
#: the largest bundle the CV scan grows to (fibers)
MAX_FIBERS = 1_000_000
#: fibers loaded per size of the scan past its first sizes: its bundles are this over N, at
#: least :data:`MIN_SCAN_BUNDLES` (the CV to ~7 %, N to ~14 %, against the factor of ~2 of the
#: DEM's own N interval from tens of slips)
SCAN_FIBERS = 4_000_000
MIN_SCAN_BUNDLES = 100
#: a grown scan's next size is the last one times (last CV / target CV)^2 times this margin,
#: the CV's N^-1/2 carried on, between the grid's own ratio and ten
GROWTH_MARGIN = 1.3
#: the fibers the grown sizes of the scan may load in all (~10-30 s of one core): a size that
#: would pass it is not run, and the scan stops there (a DEM CV of a few 1e-3, which needs
#: bundles of ~1e6 fibers, is told as beyond the scan instead of costing minutes)
SCAN_BUDGET = 30_000_000
#: bundles compared at the matched N: this many per slip (the RFBM side's intervals ~10x
#: narrower than the DEM's), at least :data:`MIN_BUNDLES`, at most :data:`MAX_BUNDLES`, and
#: no more than :data:`COMPARE_FIBERS` fibers in all unless that leaves fewer than 25 per slip
BUNDLES_PER_SLIP = 100
MIN_BUNDLES = 2000
MAX_BUNDLES = 20_000
COMPARE_FIBERS = 20_000_000
_STATS = ("skewness", "cv", "lognormal_sigma")


def _row_stats(x: np.ndarray) -> dict[str, np.ndarray]:
    """Skewness (adjusted G1), CV (ddof 1) and std of ln x (ddof 1) of each row of ``x``."""
    n = x.shape[-1]
    mean = x.mean(axis=-1)
    dev = x - mean[..., None]
    m2 = np.mean(dev**2, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        g1 = np.mean(dev**3, axis=-1) / m2**1.5 * math.sqrt(n * (n - 1.0)) / (n - 2.0)
        cv = np.sqrt(m2 * n / (n - 1.0)) / mean
        sigma = np.std(np.log(x), axis=-1, ddof=1) if np.all(x > 0) else np.full(mean.shape, np.nan)
    return {"skewness": g1, "cv": cv, "lognormal_sigma": sigma}


#: resamples of more values than this are m-out-of-n: this many values, their spread rescaled
SUBSAMPLE = 2000


def _bootstrap(x: np.ndarray, reps: int, rng: np.random.Generator, cells: int = 4_000_000) -> dict[str, np.ndarray]:
    """:func:`_row_stats` of ``reps`` i.i.d. resamples of ``x``, a few million values at a time.

    A sample of more than :data:`SUBSAMPLE` values (the RFBM's bundles) is resampled
    m-out-of-n, m = SUBSAMPLE, each statistic's deviations from the resamples' mean scaled by
    sqrt(m / n) about the sample's own value: for these smooth statistics of i.i.d. values both
    resampling laws have the same normal limit (Bickel, Goetze and van Zwet 1997), and the cost
    no longer grows with the bundles."""
    m = min(x.size, SUBSAMPLE)
    chunk = max(1, cells // m)
    parts = [_row_stats(x[rng.integers(0, x.size, size=(min(chunk, reps - i), m))]) for i in range(0, reps, chunk)]
    boot = {k: np.concatenate([p[k] for p in parts]) for k in _STATS}
    if m < x.size:
        point = _row_stats(x)
        scale = math.sqrt(m / x.size)
        boot = {k: point[k] + (v - np.nanmean(v)) * scale for k, v in boot.items()}
    return boot


def _interval(values: np.ndarray, confidence: float) -> list[float] | None:
    """Percentile interval of the resampled ``values``; resamples where the statistic is
    undefined (all slips equal) are dropped, and None is returned when most are."""
    finite = values[np.isfinite(values)]
    if finite.size < 0.5 * values.size or finite.size == 0:
        return None
    alpha = 0.5 * (1.0 - confidence)
    return [float(np.quantile(finite, alpha)), float(np.quantile(finite, 1.0 - alpha))]


def _side(x: np.ndarray, boot: dict[str, np.ndarray], confidence: float) -> dict:
    point = _row_stats(x)
    out: dict = {}
    for key in _STATS:
        value = float(point[key])
        out[key] = value if math.isfinite(value) else None
        out[f"{key}_ci"] = _interval(boot[key], confidence)
    return out


def _strengths(n_fibers: int, bundles: int, thresholds: str, seed: int) -> np.ndarray:
    """S / <S> of ``bundles`` RFBM bundles of ``n_fibers`` fibers."""
    s = run_bundles(int(n_fibers), int(bundles), thresholds, "random", seed, keep_loads=0).strength
    return s / s.mean()


def _size_for_cv(sizes: np.ndarray, cvs: np.ndarray, cv: float) -> float | None:
    """N at which the scanned CV(N) equals ``cv``, log-linear in both; None outside the scan."""
    if not math.isfinite(cv):
        return None
    # CV falls with N; the running minimum irons out the sampling noise of the scan
    log_cv = np.minimum.accumulate(np.log(cvs))
    target = math.log(cv)
    if target > log_cv[0] or target < log_cv[-1]:
        return None
    return float(np.exp(np.interp(-target, -log_cv, np.log(sizes))))


def _scan_bundles(n_fibers: int, most: int) -> int:
    """Bundles of the scan at ``n_fibers``: ``most`` up to SCAN_FIBERS / most fibers, fewer above."""
    return int(min(most, max(MIN_SCAN_BUNDLES, SCAN_FIBERS // n_fibers)))


def _scan(
    sizes: Sequence[int], target: float, max_fibers: int, bundles: int, thresholds: str, seed: int
) -> tuple[np.ndarray, np.ndarray, list[int], str]:
    """CV(S/<S>) on ``sizes``, then on sizes grown past them until the CV falls below ``target``:
    the sizes, their CVs and bundles (size ``i`` uses seed ``seed + i``), and what ended the
    scan (``"target"``, ``"max_fibers"`` or ``"budget"``, :data:`SCAN_BUDGET`)."""
    grid = sorted({int(n) for n in sizes})
    ratio = grid[-1] / grid[-2]
    cvs: list[float] = []
    used: list[int] = []

    def add(n: int) -> None:
        used.append(_scan_bundles(n, bundles))
        cvs.append(float(_row_stats(_strengths(n, used[-1], thresholds, seed + len(cvs)))["cv"]))

    for n in grid:
        add(n)
    spent = 0
    while not (math.isfinite(target) and min(cvs) < target):
        if grid[-1] >= max_fibers:
            return np.array(grid, dtype=float), np.array(cvs), used, "max_fibers"
        step = GROWTH_MARGIN * (min(cvs) / target) ** 2 if target > 0 else 10.0
        n = min(int(max_fibers), int(round(grid[-1] * min(10.0, max(ratio, step)))))
        spent += n * _scan_bundles(n, bundles)
        if spent > SCAN_BUDGET:
            return np.array(grid, dtype=float), np.array(cvs), used, "budget"
        grid.append(n)
        add(n)
    return np.array(grid, dtype=float), np.array(cvs), used, "target"


def _match(
    sizes: Sequence[int],
    cv: float,
    cv_ci: list[float] | None,
    bundles: int,
    thresholds: str,
    seed: int,
    max_fibers: int = MAX_FIBERS,
) -> dict:
    """The scan of CV(S/<S>), grown until it brackets the DEM CV's interval, and the N (with
    its interval) that matches ``cv``."""
    target = min(cv, cv_ci[0]) if cv_ci is not None else cv
    grid, cvs, used, stop = _scan(sizes, target, max_fibers, bundles, thresholds, seed)
    stopped = {
        "target": "",
        "max_fibers": f": max_fibers = {int(max_fibers):,}",
        "budget": f": the next size would pass the scan's budget of {SCAN_BUDGET:.2g} fibers",
    }[stop]
    n_match = _size_for_cv(grid, cvs, cv)
    ci = None
    if cv_ci is not None:  # the larger CV, the fewer fibers
        ci = [_size_for_cv(grid, cvs, cv_ci[1]), _size_for_cv(grid, cvs, cv_ci[0])]
    note = None
    extrapolated = None
    if n_match is None:
        side = "fewer" if cv > cvs.max() else "more"
        note = (
            f"the DEM's CV {cv:.3g} is outside the scan's [{cvs.min():.3g}, {cvs.max():.3g}]: "
            f"N would be {side} than scanned"
        )
        if side == "more":
            note += f" (the scan stops at {int(grid[-1]):,} fibers{stopped})"
        if math.isfinite(cv) and cv > 0 and grid.size >= 3:
            # CV ~ N^slope, the slope of the scan's end on that side (about -1/2)
            ends = slice(None, 3) if side == "fewer" else slice(-3, None)
            slope, icpt = np.polyfit(np.log(grid[ends]), np.log(cvs[ends]), 1)
            if slope < 0:
                extrapolated = float(np.exp((math.log(cv) - icpt) / slope))
                note += f" (~{extrapolated:.3g} by the scan's CV ~ N^{slope:.2f} carried on)"
    elif ci is not None and None in ci:
        note = (
            "the DEM CV's interval reaches beyond the scan "
            f"({int(grid[0]):,} to {int(grid[-1]):,} fibers{stopped}; CV {cvs.max():.3g} to {cvs.min():.3g}): "
            "an open end of N's interval is None"
        )
    return {
        "n_fibers": n_match,
        "n_fibers_ci": ci,
        "n_fibers_used": None,
        "n_fibers_extrapolated": extrapolated,
        "bracketed": n_match is not None and ci is not None and None not in ci,
        "scan": {"sizes": [int(n) for n in grid], "cv": cvs.tolist(), "bundles": used, "stop": stop},
        "note": note,
    }


def _compare_bundles(n_slips: int, n_fibers: int) -> int:
    """Bundles compared at ``n_fibers``: BUNDLES_PER_SLIP per slip in [MIN_BUNDLES, MAX_BUNDLES],
    cut to COMPARE_FIBERS fibers in all but not below 25 per slip."""
    wanted = min(MAX_BUNDLES, max(MIN_BUNDLES, BUNDLES_PER_SLIP * n_slips))
    return int(min(wanted, max(25 * n_slips, COMPARE_FIBERS // n_fibers)))


def _two_sample_tests(x: np.ndarray, s: np.ndarray) -> dict:
    with warnings.catch_warnings():  # anderson_ksamp caps its p-value to [0.001, 0.25], and says so
        warnings.simplefilter("ignore")
        ad = sps.anderson_ksamp([x, s])
    ks = sps.ks_2samp(x, s)
    return {
        "anderson_darling": {
            "statistic": float(ad.statistic),
            "p_value": float(ad.pvalue),
            "p_value_range": [0.001, 0.25],
        },
        "ks": {"statistic": float(ks.statistic), "p_value": float(ks.pvalue)},
    }


def compare_yield_with_rfbm(
    static_torques: ArrayLike,
    *,
    thresholds: str = DEFAULT_THRESHOLDS,
    sizes: Sequence[int] = DEFAULT_SIZES,
    bundles: int | None = None,
    scan_bundles: int = 4000,
    max_fibers: int = MAX_FIBERS,
    seed: int = 0,
    confidence: float = 0.95,
    bootstrap: int = 2000,
) -> dict:
    """Compare the distribution of the static torques f_s with RFBM bundle strengths S.

    Parameters
    ----------
    static_torques : array_like
        f_s, one per slip (N m; pooled over replicas by the caller). Only its shape matters:
        it is divided by its mean. NaNs are dropped.
    thresholds : str
        Fiber threshold SPEC of the RFBM (:mod:`couette_dem.fbm.thresholds`); by default the
        exponential of the paper's Fig. 3.
    sizes : sequence of int
        The first fibers per bundle scanned to match the CV (>= 2 values, fibers; default 10 to
        1000 on a log grid); the scan grows past them until the CV falls below the DEM CV's
        interval, each size the last times (CV / target)^2 (:data:`GROWTH_MARGIN`), at least the
        grid's own ratio, at most ten.
    bundles : int, optional
        RFBM bundles at the matched N, the sample compared; by default :data:`BUNDLES_PER_SLIP`
        per slip within [:data:`MIN_BUNDLES`, :data:`MAX_BUNDLES`], fewer where that would load
        more than :data:`COMPARE_FIBERS` fibers (never fewer than 25 per slip).
    scan_bundles : int
        RFBM bundles per size of the CV scan up to SCAN_FIBERS / scan_bundles fibers (4000: the
        CV to ~1.1 %, against the ~20 % of a few tens of slips); above, SCAN_FIBERS / N of them,
        at least :data:`MIN_SCAN_BUNDLES`.
    max_fibers : int
        The largest size the scan grows to (fibers; it also stops before a size that would pass
        :data:`SCAN_BUDGET`); a DEM CV below the CV there leaves N, or the upper end of its
        interval, unknown (a note says so).
    seed : int
        Seed of the RFBM runs (size ``i`` of the scan uses ``seed + i``, the matched N ``seed``)
        and of the bootstraps.
    confidence : float
        Two-sided level of every interval, in (0, 1).
    bootstrap : int
        Resamples of the slips and of the bundles for the intervals.

    Returns
    -------
    dict
        Plain JSON-ready numbers (None where undefined):

        ``n_slips``; ``thresholds``; ``bundles`` (compared at the matched N; None when nothing
        is compared); ``confidence``; ``note`` (None, or why the comparison is short: fewer than
        :data:`MIN_SLIPS` slips, a CV outside the scan, an interval reaching past it);
        ``dem`` and ``rfbm``: {``skewness``, ``cv``, ``lognormal_sigma`` (std of ln(x / <x>)),
        each with ``_ci`` [low, high]} of f_s/<f_s> and of S/<S> at the matched N (all
        dimensionless); ``difference``: {``skewness``, ``cv``, ``lognormal_sigma`` (DEM -
        RFBM), each with ``_ci``; the CV's is ~0 by construction, a check of the match};
        ``width_ratio``: {the same keys: the DEM interval's width over the RFBM's, how much the
        RFBM side is the better known}; ``match``: {``n_fibers`` (float, the N whose CV is the
        DEM's), ``n_fibers_ci`` (from the DEM CV's interval; an end None beyond the scan),
        ``n_fibers_used`` (the integer N compared), ``n_fibers_extrapolated`` (where the DEM's
        CV lies beyond the scan: the N at which the CV's power law of the scan's last three
        sizes on that side reaches it, not compared), ``bracketed`` (N and both ends of its
        interval interpolated in the scan), ``scan`` {sizes (fibers), cv, bundles, stop (what ended it:
        ``target``, the CV below the DEM CV's interval; ``max_fibers``; ``budget``,
        :data:`SCAN_BUDGET`)}, ``note``};
        ``tests``: {``anderson_darling`` {statistic, p_value (capped to p_value_range by
        scipy)}, ``ks`` {statistic, p_value}} of f_s/<f_s> against S/<S>.

    Notes
    -----
    N's interval carries the DEM CV's uncertainty only: the scan's CV is known to
    ~``1 / sqrt(2 bundles)`` relative (1.1 % with 4000 bundles, 7 % with 100 at the largest
    sizes), less than that of tens of slips. The two-sample tests have little power with tens
    of slips (a Gaussian of the matched CV is rejected only from thousands:
    tests/analysis/test_yield_fbm.py); the skewness' difference and its interval say more. Cost (one
    core): the scan to 1000 fibers ~1e7 fibers loaded, each grown size up to SCAN_FIBERS or
    100 bundles, the compared sample up to COMPARE_FIBERS, at ~0.1-0.5 us a fiber (more for
    larger bundles): seconds to half a minute, the scan's budget included.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} is invalid: must lie in (0, 1)")
    f = np.asarray(static_torques, dtype=float).ravel()
    f = f[np.isfinite(f)]
    out: dict = {
        "n_slips": int(f.size),
        "thresholds": thresholds,
        "bundles": None,
        "confidence": confidence,
        "note": None,
        "dem": None,
        "rfbm": None,
        "difference": None,
        "width_ratio": None,
        "match": None,
        "tests": None,
    }
    if f.size < MIN_SLIPS or not f.mean() > 0 or np.ptp(f) == 0:
        out["note"] = (
            f"no comparison from {f.size} slips: it needs at least {MIN_SLIPS} static torques, with a positive "
            "mean and a spread"
        )
        return out
    rng = np.random.default_rng(seed)
    x = f / f.mean()
    boot_dem = _bootstrap(x, bootstrap, rng)
    out["dem"] = _side(x, boot_dem, confidence)
    match = _match(sizes, out["dem"]["cv"], out["dem"]["cv_ci"], scan_bundles, thresholds, seed, max_fibers)
    out["match"] = match
    out["note"] = match["note"]
    if match["n_fibers"] is None:
        return out
    n_used = max(2, int(round(match["n_fibers"])))
    match["n_fibers_used"] = n_used
    out["bundles"] = int(bundles) if bundles is not None else _compare_bundles(f.size, n_used)
    s = _strengths(n_used, out["bundles"], thresholds, seed)
    boot_rfbm = _bootstrap(s, bootstrap, rng)
    out["rfbm"] = _side(s, boot_rfbm, confidence)
    out["difference"], out["width_ratio"] = _differences(out["dem"], out["rfbm"], boot_dem, boot_rfbm, confidence)
    out["tests"] = _two_sample_tests(x, s)
    return out


def _differences(dem: dict, rfbm: dict, boot_dem: dict, boot_rfbm: dict, confidence: float) -> tuple[dict, dict]:
    """DEM - RFBM of each statistic with its interval, and the DEM interval's width over the RFBM's."""
    diff: dict = {}
    ratio: dict = {}
    for key in _STATS:
        a, b = dem[key], rfbm[key]
        diff[key] = a - b if a is not None and b is not None else None
        diff[f"{key}_ci"] = _interval(boot_dem[key] - boot_rfbm[key], confidence)
        wide, narrow = dem[f"{key}_ci"], rfbm[f"{key}_ci"]
        known = wide and narrow and narrow[1] > narrow[0]
        ratio[key] = (wide[1] - wide[0]) / (narrow[1] - narrow[0]) if known else None
    return diff, ratio
