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
(sigma = 0.5, n = 300, 200 resamples; tests/stats/test_stats.py): ~91 % for sigma, f0 and the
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
from scipy import stats

from couette_dem.common.errors import InputDataError
from couette_dem.stats.lognormal_rows import LN2PI, fit_rows
from couette_dem.stats.timeseries import block_indices

#: fewest samples accepted by the fits
MIN_SAMPLES = 10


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
        fit = fit_rows(res)
        fit["gaussian_loglik"] = _gaussian_loglik(res.std(axis=1), res.shape[1])
        for k in out:
            out[k].append(fit[k])
        done += m
    arrays = {k: np.concatenate(v) for k, v in out.items()}
    arrays["skewness"] = lognormal_skewness(arrays["sigma"])
    return arrays


def _gaussian_loglik(std: np.ndarray | float, n: int) -> np.ndarray:
    """Maximum log-likelihood of a Gaussian with maximum-likelihood ``std`` (ddof 0)."""
    return -0.5 * n * (LN2PI + 2.0 * np.log(std) + 1.0)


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
    rows = fit_rows(arr[None, :])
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
