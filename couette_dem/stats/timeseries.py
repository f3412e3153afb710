"""Correlated series: integrated autocorrelation time, effective sample size, block resampling.

A trace sampled at 1 kHz is one long correlated series. Its integrated autocorrelation time
``tau_int = 1 + 2 sum_k rho_k`` (in samples) makes ``n`` samples worth ``n / tau_int``
independent ones: white noise has ``tau_int = 1``. Every interval of a series' statistic in this
package comes from a scheme that respects that correlation: the moving-block bootstrap of
:func:`block_indices` with blocks of :func:`block_length`, or the spread of block means of
:func:`block_standard_error`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

#: Sokal's window constant: the sum of rho_k stops at the first lag m >= c tau(m)
SOKAL_WINDOW = 5.0


def _autocovariance(x: np.ndarray, lags: int) -> np.ndarray:
    """Biased autocovariance (divided by n) of the centred series ``x`` at lags 0..lags."""
    n = x.size
    size = 1 << (2 * n - 1).bit_length()
    spec = np.fft.rfft(x, size)
    return np.fft.irfft(spec * np.conj(spec), size)[: lags + 1] / n


def autocorrelation_time(x: ArrayLike, method: str = "ar") -> float:
    """Integrated autocorrelation time ``tau_int = 1 + 2 sum_k rho_k`` of the series ``x``, in
    samples (never below 1: an anti-correlated series is not counted as worth more than its
    length; never above its length).

    ``method="ar"`` (default): the spectral density at zero frequency of an autoregressive
    model over the variance, ``tau = s2 / (gamma_0 (1 - sum phi)^2)``, with the model fitted by
    Yule-Walker (Levinson-Durbin) and its order chosen by AIC up to ``10 log10 n`` (the
    effective sample size of R's coda). Measured on AR(1) series of 30,000 samples
    (tests/stats/test_shape.py): relative spread 6 % at tau = 99, against 27 % for Sokal's window.
    ``method="sokal"``: the sum of the sample autocorrelations up to Sokal's self-consistent
    window, the first lag ``m >= 5 tau(m)``; its relative standard error is about
    ``sqrt(2 (2 m + 1) / n)``.
    """
    arr = np.asarray(x, dtype=float).ravel()
    n = arr.size
    if n < 4:
        return 1.0
    arr = arr - arr.mean()
    if not np.any(arr):
        return 1.0
    if method == "sokal":
        acf = _autocovariance(arr, n - 1)
        taus = 2.0 * np.cumsum(acf / acf[0]) - 1.0
        stop = np.flatnonzero(np.arange(n) >= SOKAL_WINDOW * taus)
        return float(min(max(taus[stop[0]] if stop.size else taus[-1], 1.0), n))
    if method != "ar":
        raise ValueError(f"method = {method!r} is invalid: must be 'ar' or 'sokal'")
    order = int(min(n // 4, 10.0 * math.log10(n)))
    acov = _autocovariance(arr, order)
    phi, var = np.zeros(0), float(acov[0])
    best = (n * math.log(var), phi, var)
    for p in range(1, order + 1):  # Levinson-Durbin: every order's innovation variance
        k = (acov[p] - np.dot(phi, acov[p - 1 : 0 : -1])) / var
        phi = np.r_[phi - k * phi[::-1], k]
        var *= 1.0 - k * k
        if var <= 0:
            break
        aic = n * math.log(var) + 2.0 * p
        if aic < best[0]:
            best = (aic, phi, var)
    _, phi, var = best
    denom = acov[0] * (1.0 - phi.sum()) ** 2
    tau = var / denom if denom > 0 else float(n)
    return float(min(max(tau, 1.0), n))


def effective_sample_size(x: ArrayLike, tau: float | None = None) -> float:
    """``n / tau_int``: how many independent values the series ``x`` is worth."""
    arr = np.asarray(x, dtype=float).ravel()
    tau = autocorrelation_time(arr) if tau is None else float(tau)
    return float(arr.size / max(tau, 1.0))


def block_length(x: ArrayLike, tau: float | None = None) -> int:
    """Block length (samples) for a moving-block bootstrap of the series ``x``: ``2 tau - 1``
    rounded up, with ``tau`` its integrated autocorrelation time (:func:`autocorrelation_time`,
    or given), i.e. the span ``1 + 2 (tau - 1)`` lags over which it is correlated; at least 1
    and at most a fifth of the series (so that a resample still mixes five blocks). White
    noise (tau = 1) gets 1, the i.i.d. bootstrap."""
    arr = np.asarray(x, dtype=float).ravel()
    tau = autocorrelation_time(arr) if tau is None else float(tau)
    return int(min(max(1, math.ceil(2.0 * tau - 1.0 - 1e-9)), max(1, arr.size // 5)))


def block_indices(n: int, reps: int, block: int, rng: np.random.Generator) -> np.ndarray:
    """Indices (reps, n) of moving-block bootstrap resamples of a series of ``n`` values.

    Each resample joins ``ceil(n / block)`` blocks of ``block`` consecutive indices with
    uniformly drawn starts and keeps the first ``n``; ``block <= 1`` is the i.i.d. bootstrap.
    An interval from these resamples respects the series' correlation up to ``block`` lags
    (Kuensch 1989); an i.i.d. bootstrap of a correlated series is too narrow by about the
    square root of its autocorrelation time.
    """
    if block is None or block <= 1:
        return rng.integers(0, n, size=(reps, n))
    block = int(min(block, n))
    nblocks = -(-n // block)
    starts = rng.integers(0, n - block + 1, size=(reps, nblocks))
    return (starts[:, :, None] + np.arange(block)[None, None, :]).reshape(reps, -1)[:, :n]


def block_standard_error(x: ArrayLike, n_blocks: int = 10) -> float:
    """Standard error of the mean of a correlated series, from the spread of ``n_blocks``
    consecutive block means (same unit as x). Honest while a block is much longer than the
    series' correlation time."""
    means = [b.mean() for b in np.array_split(np.asarray(x, dtype=float), n_blocks)]
    return float(np.std(means, ddof=1) / math.sqrt(n_blocks))


def block_bootstrap_moments(
    segments: list[np.ndarray], resamples: int, blocks: list[int], rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """Mean, std (ddof 1) and adjusted skewness G1 (as :func:`couette_dem.stats.fits.describe`)
    of ``resamples`` bootstrap resamples of independent series pooled together.

    Each series of ``segments`` is resampled on its own, in moving blocks of its ``blocks``
    entry (:func:`block_indices`; 1 is the i.i.d. bootstrap), and the resampled series are
    joined before the moments are taken, so that no block straddles two independent series.

    Returns
    -------
    dict
        {"mean", "std", "skewness"}: arrays (resamples,), in the unit of the values (skewness
        dimensionless).
    """
    parts = [np.asarray(x, dtype=float)[block_indices(len(x), resamples, b, rng)] for x, b in zip(segments, blocks)]
    draws = np.concatenate(parts, axis=1)
    n = draws.shape[1]
    mean = draws.mean(axis=1)
    dev = draws - mean[:, None]
    m2 = np.mean(dev**2, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        skew = np.mean(dev**3, axis=1) / m2**1.5 * np.sqrt(n * (n - 1.0)) / (n - 2.0)
    return {"mean": mean, "std": np.sqrt(m2 * n / (n - 1.0)), "skewness": skew}
