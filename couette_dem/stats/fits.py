"""Torque statistics: the shifted log-normal of eq. 2, a Gaussian, model choice, bootstrap.

Eq. 2 of Dalton et al. is a three-parameter (shifted) log-normal,

.. math::

    p(f) = \\frac{1}{\\sqrt{2\\pi}\\,\\sigma\\,(f-f_0)}
           \\exp\\left[-\\frac{(\\ln(f-f_0)-\\ln(\\bar f-f_0))^2}{2\\sigma^2}\\right],
    \\qquad f > f_0 ,

i.e. ``scipy.stats.lognorm(s=sigma, loc=f0, scale=fbar - f0)``. Note that
``ln(fbar - f0)`` is the mean of ``ln(f - f0)``: **fbar is f0 plus the median of f - f0, not
the arithmetic mean of f** (the mean is ``f0 + (fbar - f0) exp(sigma**2 / 2)``). f0 is the
"rigidity", a lower bound of the torque.

Fitting
-------
The three-parameter log-normal likelihood is unbounded as ``f0 -> min(x)``: the maximum
likelihood estimate is the largest *interior local* maximum of the profile likelihood in f0
(Hill 1963). For a given gap ``d = min(x) - f0 > 0``, mu and sigma have closed forms (mean and
variance of ``ln(x - f0)``), so only a one-dimensional profile remains. It is evaluated on a
geometric grid of d (from ``1e-10`` to ``1e6`` sample standard deviations), written as
``ln(x - f0) = ln d + log1p((x - min x) / d)`` so that nothing cancels when d is large; the best
grid maximum is refined by a golden-section search in ``ln d``. Large d is the Gaussian limit
(sigma ~ std / d -> 0, f0 -> -inf), where the profile log-likelihood tends smoothly to the
Gaussian one; the fit then returns the largest grid value of d (sigma ~ 1e-6), whose
log-likelihood differs from the Gaussian's by O(n sigma skewness), i.e. ~1e-3 at n ~ 1e3.
When the profile has no interior maximum and rises towards ``f0 = min(x)`` (small or extremely
skewed samples), f0 is set by the modified estimator of Cohen & Whitten (1980),
``ln(min x - f0) = mu + sigma * Phi^-1(1 / (n + 1))``; f0 is never ``min(x)`` itself.
All of this is vectorised over bootstrap resamples.

Model choice
------------
The choice between the two laws is :mod:`couette_dem.stats.shape`'s (on the effective sample size of
a correlated series). AIC, BIC, the Kolmogorov-Smirnov p-value and the Anderson-Darling
statistic of both fits are reported here as goodness-of-fit indices only; the KS p-values use
fitted parameters and are therefore optimistic (Lilliefors), and the information criteria count
correlated samples as independent.

Bootstrap
---------
Percentile intervals from resampled fits. Measured coverage of the truth for a nominal 95 %
(sigma = 0.5, n = 300, 200 resamples; tests/test_stats.py): ~91 % for sigma, f0 and the
skewness, ~95 % for fbar, the usual shortfall of a threshold parameter. For a time series (consecutive samples
correlated),
pass ``block`` (a block length in samples) for a moving-block bootstrap. Every resample is
refitted, so the cost grows as resamples times n: for large samples of independent values
:func:`couette_dem.stats.intervals.lognormal_ci` gives the likelihood's intervals instead.

All returned numbers are plain Python floats; torques are in the unit of the input (N m).
"""

from __future__ import annotations

import math
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike
from scipy import special, stats

from couette_dem.common.errors import InputDataError
from couette_dem.stats.timeseries import block_indices

#: fewest samples accepted by the fits
MIN_SAMPLES = 10

#: profile grid of the gap d = min(x) - f0, in sample standard deviations
_GAP_GRID = np.geomspace(1e-10, 1e6, 129)
_GOLDEN_STEPS = 40
#: a single sample of over twice this size is profiled only near the maximum that an evenly
#: strided subsample of this size finds (:func:`_climb_grid`)
_GRID_SAMPLE = 100_000
_LN2PI = math.log(2.0 * math.pi)


def _as_samples(x: ArrayLike, minimum: int = MIN_SAMPLES) -> np.ndarray:
    """Validate ``x`` as a 1-D array of finite, not all equal values; return float64 array."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise InputDataError(f"values are not numbers: {err}") from err
    if arr.ndim != 1:
        arr = arr.ravel()
    bad = ~np.isfinite(arr)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise InputDataError(f"{int(bad.sum())} of {arr.size} values are NaN or infinite (first at index {first})")
    if arr.size < minimum:
        raise InputDataError(f"too few samples for a fit: {arr.size} given, at least {minimum} needed")
    if np.ptp(arr) == 0.0:
        raise InputDataError(f"all {arr.size} values are equal ({arr[0]!r}): nothing to fit")
    return arr


@overload
def lognormal_skewness(sigma: float) -> float: ...
@overload
def lognormal_skewness(sigma: np.ndarray) -> np.ndarray: ...
def lognormal_skewness(sigma: float | np.ndarray) -> float | np.ndarray:
    """Skewness of a log-normal of shape ``sigma``: (e^s2 + 2) sqrt(e^s2 - 1), s2 = sigma**2."""
    em1 = np.expm1(np.square(sigma))
    return (em1 + 3.0) * np.sqrt(em1)


def describe(x: ArrayLike) -> dict:
    """Sample size, mean, standard deviation and skewness.

    Parameters
    ----------
    x : array_like
        Samples (any unit, e.g. N m); must be finite.

    Returns
    -------
    dict
        ``n``; ``mean``; ``std`` (ddof = 1); ``skewness`` (adjusted Fisher-Pearson G1, the
        bias-corrected estimator; NaN below 3 samples or for constant data), unit of ``x``
        except the dimensionless skewness.
    """
    arr = np.asarray(x, dtype=np.float64).ravel()
    if not np.isfinite(arr).all():
        raise InputDataError(f"{int((~np.isfinite(arr)).sum())} values are NaN or infinite")
    n = int(arr.size)
    if n == 0:
        return {"n": 0, "mean": math.nan, "std": math.nan, "skewness": math.nan}
    std = float(np.std(arr, ddof=1)) if n > 1 else math.nan
    dev = arr - arr.mean()
    m2 = float(np.mean(dev**2))
    skew = math.nan
    if n > 2 and m2 > 0:
        skew = float(np.mean(dev**3)) / m2**1.5 * math.sqrt(n * (n - 1.0)) / (n - 2.0)
    return {"n": n, "mean": float(np.mean(arr)), "std": std, "skewness": skew}


def _profile(rows: np.ndarray, gaps: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Profile log-likelihood of standardised rows at gaps ``gaps`` (shape (B,) or (B, G)).

    ``rows`` is (B, n), ``r = (x - min x) / s`` (so ``min r = 0``). Returns ll without the
    ``-n ln s`` term, the mean of ``log1p(r / d)`` and its variance (= sigma**2).
    """
    n = rows.shape[1]
    gaps = np.asarray(gaps, dtype=np.float64)
    g = np.log1p(rows / gaps[:, None])
    gbar = g.mean(axis=1)
    var = np.mean(np.square(g - gbar[:, None]), axis=1)
    with np.errstate(divide="ignore"):
        ll = -0.5 * n * (_LN2PI + np.log(var) + 1.0) - n * np.log(gaps) - n * gbar
    ll = np.where(var > 0, ll, -np.inf)
    return ll, gbar, var


def _climb_grid(r: np.ndarray, grid: np.ndarray, half: int = 4) -> np.ndarray:
    """The profile over ``grid`` of one long standardised row ``r`` (1, n), computed only near
    its maximum (elsewhere -inf), for :func:`_fit_rows`.

    An evenly strided subsample of ~:data:`_GRID_SAMPLE` values locates the maximum on the
    grid; the whole row is then evaluated on a window of ``half`` grid points either side,
    moved or widened until its highest point is inside it (or at an end of the grid). The
    maximum found is the whole row's, as in the full scan, for a fraction of the work.
    """
    ng = grid.size
    coarse = r[:, :: -(-r.shape[1] // _GRID_SAMPLE)]
    llc = np.array([_profile(coarse, np.array([g]))[0][0] for g in grid])
    start = int(np.argmax(llc)) if np.isfinite(llc).any() else 0
    ll = np.full((1, ng), -np.inf)
    done = np.zeros(ng, dtype=bool)
    lo, hi = max(0, start - half), min(ng - 1, start + half)
    while True:
        for j in range(lo, hi + 1):
            if not done[j]:
                ll[0, j] = _profile(r, np.array([grid[j]]))[0][0]
                done[j] = True
        top = lo + int(np.argmax(ll[0, lo : hi + 1]))
        if top == lo and lo > 0:
            lo = max(0, lo - half)
        elif top == hi and hi < ng - 1:
            hi = min(ng - 1, hi + half)
        else:
            return ll


def _fit_rows(x: ArrayLike) -> dict[str, np.ndarray]:
    """Fit the shifted log-normal to each row of ``x`` (B, n); return arrays of parameters."""
    x = np.asarray(x, dtype=np.float64)
    b, n = x.shape
    xmin = x.min(axis=1)
    scale = x.std(axis=1)
    scale = np.where(scale > 0, scale, 1.0)
    r = (x - xmin[:, None]) / scale[:, None]
    grid = _GAP_GRID
    ng = grid.size
    if b == 1 and n > 2 * _GRID_SAMPLE:
        ll = _climb_grid(r, grid)
    else:
        ll = np.empty((b, ng))
        for j, gap in enumerate(grid):
            ll[:, j], _, _ = _profile(r, np.full(b, gap))

    interior = np.zeros((b, ng), dtype=bool)
    interior[:, 1:-1] = (ll[:, 1:-1] > ll[:, :-2]) & (ll[:, 1:-1] >= ll[:, 2:])
    gaussian_end = ll[:, -1] > ll[:, -2]
    cand = np.where(interior, ll, -np.inf)
    cand[:, -1] = np.where(gaussian_end, ll[:, -1], -np.inf)
    best = np.argmax(cand, axis=1)
    found = np.isfinite(cand[np.arange(b), best])

    # golden-section refinement in ln d on [grid[k-1], grid[k+1]] for interior maxima
    refine = found & (best > 0) & (best < ng - 1)
    lo = np.log(grid[np.clip(best - 1, 0, ng - 1)])
    hi = np.log(grid[np.clip(best + 1, 0, ng - 1)])
    lngap = np.log(grid[best])
    if refine.any():
        idx = np.flatnonzero(refine)
        rr = r[idx]
        a, c = lo[idx], hi[idx]
        phi = (math.sqrt(5.0) - 1.0) / 2.0
        x1 = c - phi * (c - a)
        x2 = a + phi * (c - a)
        f1 = _profile(rr, np.exp(x1))[0]
        f2 = _profile(rr, np.exp(x2))[0]
        for _ in range(_GOLDEN_STEPS):
            left = f1 >= f2  # maximum in [a, x2]
            c = np.where(left, x2, c)
            a = np.where(left, a, x1)
            new = np.where(left, c - phi * (c - a), a + phi * (c - a))
            fnew = _profile(rr, np.exp(new))[0]
            x2, f2, x1, f1 = (
                np.where(left, x1, new),
                np.where(left, f1, fnew),
                np.where(left, new, x2),
                np.where(left, fnew, f2),
            )
        lngap[idx] = np.where(f1 >= f2, x1, x2)

    gap = np.exp(lngap)
    ll_best, gbar, var = _profile(r, gap)
    if (~found).any():
        # no interior maximum: the profile rises towards f0 = min(x). Modified MLE (Cohen &
        # Whitten 1980): the smallest sample sits at the 1/(n+1) quantile of the fitted law.
        idx = np.flatnonzero(~found)
        zq = special.ndtri(1.0 / (n + 1.0))
        rr = r[idx]
        lo_l, hi_l = np.full(idx.size, np.log(grid[0])), np.full(idx.size, np.log(grid[-1]))
        for _ in range(80):  # bisection on h(ln d) = ln d - (mu + sigma zq), increasing
            mid = 0.5 * (lo_l + hi_l)
            _, gb, vv = _profile(rr, np.exp(mid))
            h = -(gb + zq * np.sqrt(vv))  # ln d - mu - sigma zq, with mu = ln d + gbar
            lo_l = np.where(h < 0, mid, lo_l)
            hi_l = np.where(h < 0, hi_l, mid)
        gap[idx] = np.exp(0.5 * (lo_l + hi_l))
        ll_fb, gbar_fb, var_fb = _profile(rr, gap[idx])
        ll_best[idx], gbar[idx], var[idx] = ll_fb, gbar_fb, var_fb

    sigma = np.sqrt(var)
    f0 = xmin - gap * scale
    median = scale * gap * np.exp(gbar)  # exp(mu), mu = ln(s d) + mean(log1p(r / d))
    loglik = ll_best - n * np.log(scale)
    limit = found & (best == ng - 1)  # the profile rose all the way to the Gaussian end
    return {"sigma": sigma, "f0": f0, "fbar": f0 + median, "loglik": loglik, "gaussian_limit": limit}


#: above this many samples the KS p-value is that of Kolmogorov's limit law: the exact series
#: takes a third of a second at 1e6 samples, and the two differ by O(1 / sqrt(n))
KS_EXACT_MAX = 100_000


def _ks_pvalue(x: np.ndarray, dist: Any) -> float:
    """Kolmogorov-Smirnov p-value of ``x`` against the frozen ``dist`` (see :data:`KS_EXACT_MAX`)."""
    method = "exact" if x.size <= KS_EXACT_MAX else "asymp"
    return float(stats.kstest(x, dist.cdf, method=method).pvalue)


def _information(loglik: float, k: int, n: int) -> tuple[float, float]:
    return 2.0 * k - 2.0 * loglik, k * math.log(n) - 2.0 * loglik


def _anderson_darling(x: ArrayLike, dist: Any) -> float:
    """Anderson-Darling statistic A^2 of sorted-able samples ``x`` against a frozen ``dist``."""
    xs = np.sort(x)
    n = xs.size
    i = np.arange(1, n + 1)
    logcdf = dist.logcdf(xs)
    logsf = dist.logsf(xs)[::-1]
    terms = np.clip(logcdf, -745.0, 0.0) + np.clip(logsf, -745.0, 0.0)
    return float(-n - np.sum((2 * i - 1) * terms) / n)


def _resample(x: np.ndarray, reps: int, block: int | None, rng: np.random.Generator) -> np.ndarray:
    """Bootstrap resamples (reps, n): i.i.d., or moving blocks of ``block`` samples."""
    return x[block_indices(x.size, reps, block or 1, rng)]


def bootstrap_lognormal(
    x: ArrayLike, reps: int, *, block: int | None = None, seed: int | np.random.Generator | None = None, chunk: int = 50
) -> dict[str, np.ndarray]:
    """Shifted log-normal fits of ``reps`` bootstrap resamples of ``x``.

    Parameters
    ----------
    x : array_like
        Samples (unit of the torque, N m).
    reps : int
        Number of resamples.
    block : int, optional
        Moving-block length in samples for correlated time series; i.i.d. when None or 1.
    seed : int or numpy.random.Generator, optional
    chunk : int
        Resamples fitted at once (memory ~ chunk * n * 8 bytes per array).

    Returns
    -------
    dict of str -> numpy.ndarray
        ``sigma``, ``f0``, ``fbar``, ``skewness``, ``loglik``, ``gaussian_limit`` (bool: the
        resample's fit is the Gaussian limit), ``gaussian_loglik`` (the Gaussian fit's), one
        value per resample (a constant resample is dropped).
    """
    arr = _as_samples(x)
    rng = np.random.default_rng(seed)
    out: dict[str, list] = {k: [] for k in ("sigma", "f0", "fbar", "loglik", "gaussian_limit", "gaussian_loglik")}
    done = 0
    while done < reps:
        m = min(chunk, reps - done)
        res = _resample(arr, m, block, rng)
        res = res[res.std(axis=1) > 0]
        fit = _fit_rows(res)
        fit["gaussian_loglik"] = _gaussian_loglik(res.std(axis=1), res.shape[1])
        for k in out:
            out[k].append(fit[k])
        done += m
    arrays = {k: np.concatenate(v) for k, v in out.items()}
    arrays["skewness"] = lognormal_skewness(arrays["sigma"])
    return arrays


def _gaussian_loglik(std: np.ndarray | float, n: int) -> np.ndarray:
    """Maximum log-likelihood of a Gaussian with maximum-likelihood ``std`` (ddof 0)."""
    return -0.5 * n * (_LN2PI + 2.0 * np.log(std) + 1.0)


def fit_shifted_lognormal(
    x: ArrayLike, *, bootstrap: int = 0, confidence: float = 0.95, seed: int | None = None, block: int | None = None
) -> dict:
    """Maximum-likelihood fit of the shifted log-normal of eq. 2.

    Parameters
    ----------
    x : array_like
        Samples, e.g. torque magnitudes |f| in N m. At least :data:`MIN_SAMPLES`, finite.
    bootstrap : int
        Number of bootstrap resamples for the confidence intervals; 0 for none.
    confidence : float
        Two-sided confidence level of the percentile intervals, in (0, 1).
    seed : int, optional
        Seed of the bootstrap.
    block : int, optional
        Moving-block bootstrap with blocks of this many samples (for correlated time series).

    Returns
    -------
    dict
        ``sigma`` (shape, dimensionless), ``f0`` (threshold, unit of x), ``fbar`` (f0 + median
        of f - f0, unit of x; ``ln(fbar - f0)`` is the mean of ``ln(f - f0)``), ``skewness`` of
        the fitted law, ``loglik``, ``aic``, ``bic`` (k = 3), ``ks_pvalue``, ``ad_statistic``
        ``gaussian_limit`` (True when the likelihood grows all the way to sigma -> 0, f0 -> -inf:
        the sample is fitted best by the Gaussian limit of eq. 2, and sigma ~ 1e-6 with a huge
        negative f0 is only the parametrisation of that limit) and ``ci``: {"sigma", "f0",
        "fbar", "skewness"} -> [low, high] (empty when ``bootstrap == 0``).

    Raises
    ------
    InputDataError
        Too few samples, non-finite values, or all values equal.
    """
    arr = _as_samples(x)
    if not 0.0 < confidence < 1.0:
        raise InputDataError(f"confidence = {confidence!r} is invalid: must lie in (0, 1)")
    rows = _fit_rows(arr[None, :])
    limit = bool(rows.pop("gaussian_limit")[0])
    fit = {k: float(v[0]) for k, v in rows.items()}
    n = arr.size
    aic, bic = _information(fit["loglik"], 3, n)
    dist = stats.lognorm(fit["sigma"], loc=fit["f0"], scale=fit["fbar"] - fit["f0"])
    result = {
        "sigma": fit["sigma"],
        "f0": fit["f0"],
        "fbar": fit["fbar"],
        "skewness": float(lognormal_skewness(fit["sigma"])),
        "loglik": fit["loglik"],
        "aic": float(aic),
        "bic": float(bic),
        "ks_pvalue": _ks_pvalue(arr, dist),
        "ad_statistic": _anderson_darling(arr, dist),
        "gaussian_limit": limit,
        "ci": {},
    }
    if bootstrap:
        boot = bootstrap_lognormal(arr, int(bootstrap), block=block, seed=seed)
        result["ci"] = lognormal_intervals(boot, confidence)
    return result


def lognormal_intervals(boot: dict[str, np.ndarray], confidence: float) -> dict:
    """Percentile intervals of ``sigma``, ``f0``, ``fbar`` and ``skewness`` from the resampled
    fits of :func:`bootstrap_lognormal`.

    Resamples fitted by the Gaussian limit have f0 -> -inf and sigma -> 0 (their values are only
    the grid's end): when more than ``(1 - confidence) / 2`` of them are, the interval of f0 is
    open below (``None``) and that of sigma and the skewness starts at 0, i.e. the interval does
    not exclude the Gaussian limit.
    """
    alpha = 0.5 * (1.0 - confidence)
    ci: dict[str, list[float | None]] = {
        k: [float(np.quantile(boot[k], alpha)), float(np.quantile(boot[k], 1.0 - alpha))]
        for k in ("sigma", "f0", "fbar", "skewness")
    }
    if np.mean(boot["gaussian_limit"]) > alpha:
        ci["f0"][0] = None
        ci["sigma"][0] = 0.0
        ci["skewness"][0] = 0.0
    return ci


def fit_gaussian(x: ArrayLike) -> dict:
    """Maximum-likelihood Gaussian fit.

    Parameters
    ----------
    x : array_like
        Samples (unit of the torque, N m); at least :data:`MIN_SAMPLES`, finite.

    Returns
    -------
    dict
        ``mean``, ``std`` (maximum-likelihood, ddof = 0; unit of x), ``loglik``, ``aic``,
        ``bic`` (k = 2), ``ks_pvalue``, ``ad_statistic``.
    """
    arr = _as_samples(x)
    n = arr.size
    mean = float(arr.mean())
    std = float(arr.std())
    loglik = float(_gaussian_loglik(std, n))
    aic, bic = _information(loglik, 2, n)
    dist = stats.norm(mean, std)
    return {
        "mean": mean,
        "std": std,
        "loglik": loglik,
        "aic": float(aic),
        "bic": float(bic),
        "ks_pvalue": _ks_pvalue(arr, dist),
        "ad_statistic": _anderson_darling(arr, dist),
    }


def reflect_lognormal(fit: dict) -> dict:
    """A log-normal fit of ``-x`` (:func:`fit_shifted_lognormal`) read as the reflected law of ``x``.

    The reflected log-normal has ``f_max - f`` log-normal of shape ``sigma`` (f < f_max, skewed to
    the left): eq. 2 mirrored. Returns ``sigma``, ``f_max`` (the ceiling, unit of x), ``fbar``
    (f_max minus the median of f_max - f), ``skewness`` (negative), ``loglik``, ``aic``,
    ``bic``, ``ks_pvalue``, ``ad_statistic`` and ``gaussian_limit`` (all unchanged by the
    reflection) and ``ci`` {"sigma", "f_max", "fbar", "skewness"} -> [low, high], the ceiling's
    interval open above (``None``) where the fit of ``-x`` had its f0 interval open below.
    """
    out = {k: fit[k] for k in ("sigma", "loglik", "aic", "bic", "ks_pvalue", "ad_statistic", "gaussian_limit")}
    out.update(f_max=-fit["f0"], fbar=-fit["fbar"], skewness=-fit["skewness"])

    def flip(ci: list) -> list:
        return [None if ci[1] is None else -ci[1], None if ci[0] is None else -ci[0]]

    ci = fit.get("ci") or {}
    out["ci"] = {}
    if ci:
        out["ci"] = {"sigma": ci["sigma"], "f_max": flip(ci["f0"]), "fbar": flip(ci["fbar"])}
        out["ci"]["skewness"] = flip(ci["skewness"])
    return out
