"""Intervals of the shifted log-normal whose cost does not grow with the resamples times n.

A percentile bootstrap refits eq. 2 on every resample: with 200 resamples of a million bundle
strengths that is minutes of work for intervals whose width is already set by the likelihood.
:func:`lognormal_ci` chooses, for a sample of ``n`` values and its fit
(:func:`couette_dem.stats.fits.fit_shifted_lognormal`):

* ``n <= subsample`` (:data:`SUBSAMPLE`): the plain i.i.d. percentile bootstrap of
  :func:`couette_dem.stats.fits.bootstrap_lognormal`, as before (its cost is bounded by
  ``reps * subsample``).
* a larger sample whose fit is a regular interior maximum: Wald intervals from the
  **sandwich** covariance ``H^-1 J H^-1`` of ``(f0, mu, sigma)``, ``H`` the observed
  information (minus the Hessian of the log-likelihood) and ``J`` the sum of the outer products
  of the per-sample scores (:func:`lognormal_covariance`). When eq. 2 is the law, ``J ~ H`` and
  this is the inverse observed information; when it is only close to the law (fiber bundle
  strengths), the sandwich is what the bootstrap estimates, the variance of the maximum
  likelihood estimate under the true law (Huber 1967, White 1982). One pass over the sample.
  sigma's interval is Wald in ``ln sigma`` (it stays positive), the skewness' is the image of
  sigma's (the skewness grows with sigma), fbar's has the delta-method variance of
  ``f0 + exp(mu)``.
* a larger sample whose fit is irregular (the Gaussian limit, f0 -> -inf; or no stationary
  point of the likelihood, the Cohen-Whitten fallback; or an information that is not positive
  definite), where the likelihood's curvature says nothing: an **m-out-of-n bootstrap**
  (:func:`subsample_intervals`), ``reps`` resamples of ``m = subsample`` values, the deviations
  of their fits from the full fit rescaled by ``sqrt(m / n)``. For the smooth, root-n
  consistent parameters of i.i.d. values, ``sqrt(m) (theta*_m - theta_n)`` has the same normal
  limit as ``sqrt(n) (theta_n - theta)`` for ``m -> inf`` (Bickel, Goetze & van Zwet 1997);
  the cost is ``reps * m`` whatever ``n``. At the Gaussian limit more resamples of ``m`` values
  than of ``n`` fall on the limit, so the open lower bounds it gives (f0 None, sigma and the
  skewness 0) are conservative.

Measured (tests/stats/test_intervals.py): coverage of the truth by the nominal 95 % sandwich
intervals on log-normal samples of sigma 0.3, n = 1e5, and widths within 25 % of the full
bootstrap's at n = 3000.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy import special

from couette_dem.stats import fits, lognormal_rows

#: samples up to this size get the plain bootstrap; larger ones the likelihood's intervals, or
#: resamples of this many values when the fit is irregular
SUBSAMPLE = 4000
#: a fit counts as a stationary point when its score is below this many standard errors
STATIONARY_SCORE = 0.1

_KEYS = ("sigma", "f0", "fbar", "skewness")


def _per_sample(x: np.ndarray, fit: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    """``u = x - f0``, ``z = (ln u - mu) / sigma`` and ``1 / u``, with mu and sigma."""
    sigma = float(fit["sigma"])
    mu = math.log(float(fit["fbar"]) - float(fit["f0"]))
    u = x - float(fit["f0"])
    z = (np.log(u) - mu) / sigma
    return u, z, 1.0 / u, mu, sigma


def lognormal_covariance(x: ArrayLike, fit: dict, *, robust: bool = True) -> np.ndarray | None:
    """Covariance of the maximum-likelihood ``(f0, mu, sigma)`` of eq. 2 at ``fit``.

    Parameters
    ----------
    x : array_like
        The fitted samples (unit of the torque or of S/N).
    fit : dict
        ``sigma``, ``f0`` and ``fbar`` of :func:`couette_dem.stats.fits.fit_shifted_lognormal`
        (``mu = ln(fbar - f0)``).
    robust : bool
        The sandwich ``H^-1 J H^-1`` (default) or the inverse observed information ``H^-1``.

    Returns
    -------
    ndarray (3, 3) or None
        In the order f0 (unit of x), mu, sigma; None when the fit is the Gaussian limit, is not
        a stationary point of the likelihood (score above :data:`STATIONARY_SCORE` standard
        errors) or its information is not positive definite.
    """
    arr = np.asarray(x, dtype=float).ravel()
    if fit.get("gaussian_limit") or not fit["f0"] < arr.min():
        return None
    _, z, inv_u, _, sigma = _per_sample(arr, fit)
    s2 = sigma * sigma
    n = arr.size
    # per-sample scores in f0, mu, sigma
    scores = np.stack([inv_u * (1.0 + z / sigma), z / sigma, (z * z - 1.0) / sigma])
    jmat = scores @ scores.T
    total = scores.sum(axis=1)
    if np.any(np.abs(total) > STATIONARY_SCORE * np.sqrt(np.diag(jmat))):
        return None
    h_ff = -np.sum(inv_u * inv_u * (1.0 + (sigma * z - 1.0) / s2))
    h_fm = np.sum(inv_u) / s2
    h_fs = 2.0 * np.sum(z * inv_u) / s2
    h_ms = 2.0 * np.sum(z) / s2
    h_ss = (3.0 * np.sum(z * z) - n) / s2
    info = np.array([[h_ff, h_fm, h_fs], [h_fm, n / s2, h_ms], [h_fs, h_ms, h_ss]])  # minus the Hessian
    if not np.all(np.isfinite(info)) or np.linalg.eigvalsh(info).min() <= 0:
        return None
    inv = np.linalg.inv(info)
    return inv @ jmat @ inv if robust else inv


def information_intervals(x: ArrayLike, fit: dict, confidence: float = 0.95, *, robust: bool = True) -> dict | None:
    """Wald intervals of ``sigma``, ``f0``, ``fbar`` and ``skewness`` from
    :func:`lognormal_covariance` (None where it is None): ``{key: [low, high]}``, units of the
    fit (sigma and the skewness dimensionless)."""
    cov = lognormal_covariance(x, fit, robust=robust)
    if cov is None:
        return None
    zq = float(special.ndtri(0.5 + 0.5 * confidence))
    sigma, f0 = float(fit["sigma"]), float(fit["f0"])
    scale = float(fit["fbar"]) - f0  # exp(mu)
    half_ln_sigma = zq * math.sqrt(cov[2, 2]) / sigma
    sig = [sigma * math.exp(-half_ln_sigma), sigma * math.exp(half_ln_sigma)]
    half_f0 = zq * math.sqrt(cov[0, 0])
    grad = np.array([1.0, scale, 0.0])  # d fbar / d (f0, mu, sigma)
    half_fbar = zq * math.sqrt(float(grad @ cov @ grad))
    fbar = float(fit["fbar"])
    return {
        "sigma": sig,
        "f0": [f0 - half_f0, f0 + half_f0],
        "fbar": [fbar - half_fbar, fbar + half_fbar],
        "skewness": [float(fits.lognormal_skewness(s)) for s in sig],
    }


def subsample_intervals(
    x: ArrayLike,
    fit: dict,
    reps: int,
    *,
    size: int = SUBSAMPLE,
    confidence: float = 0.95,
    seed: int | np.random.Generator | None = None,
) -> dict:
    """m-out-of-n bootstrap intervals of eq. 2's parameters (see the module docstring).

    ``reps`` resamples of ``m = min(size, n)`` values drawn with replacement are fitted; each
    percentile of their fits is moved towards the full fit ``fit`` by ``sqrt(m / n)``:
    ``theta_n + sqrt(m / n) (q_m - theta_n)``. ``m = n`` is the plain percentile bootstrap.
    As in :func:`couette_dem.stats.fits.lognormal_intervals`, when more than ``(1 -
    confidence) / 2`` of the resamples are fitted by the Gaussian limit the interval of f0 is
    open below (None) and those of sigma and the skewness start at 0; when the full fit itself
    is the Gaussian limit (its f0 only the end of the profile's grid) and ``m < n``, f0's
    interval is not given ([None, None]).
    """
    arr = np.asarray(x, dtype=float).ravel()
    n = arr.size
    m = int(min(size, n))
    rng = np.random.default_rng(seed)
    boot = fits.bootstrap_lognormal(arr, int(reps), seed=rng) if m == n else _fit_draws(arr, int(reps), m, rng)
    shrink = math.sqrt(m / n)
    alpha = 0.5 * (1.0 - confidence)
    full = {
        **{k: float(fit[k]) for k in ("sigma", "f0", "fbar")},
        "skewness": float(fits.lognormal_skewness(fit["sigma"])),
    }
    ci: dict[str, list[float | None]] = {}
    for key in _KEYS:
        q = np.quantile(boot[key], [alpha, 1.0 - alpha])
        ci[key] = [float(full[key] + shrink * (v - full[key])) for v in q]
    if np.mean(boot["gaussian_limit"]) > alpha:
        ci["f0"][0] = None
        ci["sigma"][0] = 0.0
        ci["skewness"][0] = 0.0
    if fit.get("gaussian_limit") and m < n:
        ci["f0"] = [None, None]  # the full fit's f0 is the grid's end, nothing to rescale around
    return ci


def _fit_draws(arr: np.ndarray, reps: int, m: int, rng: np.random.Generator, chunk: int = 50) -> dict:
    """Fits of ``reps`` resamples of ``m`` values of ``arr`` drawn with replacement."""
    out: dict[str, list] = {"sigma": [], "f0": [], "fbar": [], "gaussian_limit": []}
    done = 0
    while done < reps:
        k = min(chunk, reps - done)
        rows = arr[rng.integers(0, arr.size, size=(k, m))]
        rows = rows[np.ptp(rows, axis=1) > 0]
        res = lognormal_rows.fit_rows(rows)
        for key in out:
            out[key].append(res[key])
        done += k
    arrays = {key: np.concatenate(v) for key, v in out.items()}
    arrays["skewness"] = fits.lognormal_skewness(arrays["sigma"])
    return arrays


def likelihood_ratio_interval(x: ArrayLike, lognormal: dict, gaussian: dict, confidence: float = 0.95) -> list[float]:
    """Interval of ``2 (ll_lognormal - ll_gaussian) / n``, the statistic D per sample of
    :func:`couette_dem.stats.shape.decide` for independent values, from the spread of the
    per-sample log-density ratio ``d_i`` (Vuong 1989): ``2 mean(d) +- z 2 sd(d) / sqrt(n)``,
    each end at least 0 as the statistic is. Both fits are maxima, so their parameters' error
    moves the mean of ``d`` only to second order; one pass over the sample. Within a few per
    cent of the bootstrap's interval where the log-normal is resolved; not for a fit at the
    Gaussian limit, where ``d`` vanishes identically (the models are nested there) and the
    interval with it.

    ``lognormal`` and ``gaussian`` are :func:`couette_dem.stats.fits.fit_shifted_lognormal`
    and :func:`couette_dem.stats.fits.fit_gaussian` of ``x``.
    """
    arr = np.asarray(x, dtype=float).ravel()
    u, z, _, _, sigma = _per_sample(arr, lognormal)
    with np.errstate(invalid="ignore", divide="ignore"):
        ln_p = -np.log(u) - math.log(sigma) - 0.5 * z * z
    zg = (arr - gaussian["mean"]) / gaussian["std"]
    d = ln_p + math.log(gaussian["std"]) + 0.5 * zg * zg  # the 1/sqrt(2 pi) of both cancels
    zq = float(special.ndtri(0.5 + 0.5 * confidence))
    centre, half = 2.0 * float(np.mean(d)), 2.0 * zq * float(np.std(d, ddof=1)) / math.sqrt(arr.size)
    return [max(centre - half, 0.0), max(centre + half, 0.0)]


def lognormal_ci(
    x: ArrayLike,
    fit: dict,
    *,
    reps: int = 200,
    confidence: float = 0.95,
    seed: int | np.random.Generator | None = None,
    subsample: int = SUBSAMPLE,
) -> dict:
    """Intervals of eq. 2's ``sigma``, ``f0``, ``fbar`` and ``skewness`` at a cost bounded in n.

    Parameters
    ----------
    x : array_like
        Independent samples (e.g. bundle strengths S/N), those of ``fit``.
    fit : dict
        :func:`couette_dem.stats.fits.fit_shifted_lognormal` of ``x``.
    reps : int
        Resamples where a bootstrap is used (``n <= subsample``, or an irregular fit).
    confidence : float
        Two-sided level, in (0, 1).
    seed : int or numpy.random.Generator, optional
        Seed of the resampling.
    subsample : int
        m of the m-out-of-n bootstrap, and the largest n given the plain bootstrap.

    Returns
    -------
    dict
        ``ci`` {sigma, f0, fbar, skewness} -> [low, high] (unit of x; sigma and the skewness
        dimensionless; a low of None: open below) and ``method``: ``"bootstrap"``,
        ``"sandwich"`` (observed information, see the module docstring) or
        ``"m-out-of-n bootstrap"``, with ``resamples`` and ``subsample`` (m) where resampled.
    """
    arr = np.asarray(x, dtype=float).ravel()
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} is invalid: must lie in (0, 1)")
    if arr.size <= subsample:
        ci = subsample_intervals(arr, fit, reps, size=arr.size, confidence=confidence, seed=seed)
        return {"ci": ci, "method": "bootstrap", "resamples": int(reps), "subsample": int(arr.size)}
    info = information_intervals(arr, fit, confidence)
    if info is not None:
        return {"ci": info, "method": "sandwich"}
    ci = subsample_intervals(arr, fit, reps, size=subsample, confidence=confidence, seed=seed)
    return {"ci": ci, "method": "m-out-of-n bootstrap", "resamples": int(reps), "subsample": int(subsample)}
