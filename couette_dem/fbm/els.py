"""Equal load sharing ("democratic" fiber bundle): exact strength, quasi-static cascades, Daniels.

With equal load sharing every intact fiber carries ``F / n`` of the external load ``F``. If
the thresholds are sorted, ``x_(1) <= ... <= x_(N)``, the bundle holds ``F`` as long as
``F <= (N - k + 1) x_(k)`` for the weakest intact fiber ``k``, so the strength of one
realisation is exactly

    S_N = max_k (N - k + 1) x_(k)                                         (Daniels 1945)

:func:`els_strength` evaluates it (numpy, sorted along the fiber axis). :func:`els_cascade`
simulates the quasi-static loading explicitly: raise ``F`` until the weakest intact fiber
breaks, let the cascade run at fixed ``F`` (every fiber whose share ``F / n`` reaches its
threshold breaks, the share grows, and so on), record the burst (avalanche) size, raise ``F``
again. The test ``x <= F / n`` is written ``n x <= F``, the same product as in the formula, so
both methods give the same strength bit for bit.

Large-N asymptotics (:func:`daniels_asymptotics`): ``S_N / N -> sigma_c = max_x x (1 - P(x))``,
reached at ``x*``; Gaussian with variance ``x*^2 P(x*) (1 - P(x*)) / N`` (Daniels 1945); mean
``sigma_c + 0.996 b N^(-2/3)``, ``b = [p(x*)^2 x*^4 / (2 p(x*) + x* p'(x*))]^(1/3)`` (Smith
1982). Burst sizes of the whole loading follow ``D(Delta) ~ Delta^(-5/2)`` (Hemmer & Hansen
1992).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike
from scipy import optimize

from .thresholds import Thresholds, as_thresholds


def els_strength(x: ArrayLike) -> np.ndarray | float:
    """Exact ELS bundle strength ``S_N = max_k (N - k + 1) x_(k)`` of each row of ``x``.

    Parameters
    ----------
    x : array_like, shape (M, N) or (N,)
        Thresholds, one bundle a row.

    Returns
    -------
    ndarray, shape (M,) (or a float for one bundle)
        The largest external load each bundle holds (not divided by N). Negative thresholds
        break at zero load, so the strength is never below 0.
    """
    arr = np.asarray(x, dtype=float)
    xs = np.sort(np.atleast_2d(arr), axis=1)
    n = xs.shape[1]
    s = np.max(xs * np.arange(n, 0, -1, dtype=float), axis=1)
    s = np.maximum(s, 0.0)
    return float(s[0]) if arr.ndim == 1 else s


@njit(cache=True)
def _cascade_sorted(xs, hist):
    """Quasi-static loading of one bundle with sorted thresholds ``xs``; returns (S, final burst)."""
    n_total = xs.shape[0]
    k = 0  # fibers broken so far: the intact ones are xs[k:]
    strength = 0.0
    load = 0.0
    while k < n_total:
        n = n_total - k
        trigger = n * xs[k]  # external load at which the weakest intact fiber reaches its threshold
        if trigger > load:
            load = trigger
        strength = load
        start = k
        # cascade at fixed load: break every fiber whose share load / n reaches its threshold
        while k < n_total and (n_total - k) * xs[k] <= load:
            k += 1
        size = k - start
        if k == n_total:
            return strength, size
        hist[size] += 1
    return strength, 0


@njit(cache=True, parallel=True)
def _cascade_rows(xs, n_blocks):
    m, n = xs.shape
    strength = np.empty(m)
    final = np.empty(m, dtype=np.int64)
    hist = np.zeros((n_blocks, n + 1), dtype=np.int64)
    for blk in prange(n_blocks):
        lo = blk * m // n_blocks
        hi = (blk + 1) * m // n_blocks
        for b in range(lo, hi):
            strength[b], final[b] = _cascade_sorted(xs[b], hist[blk])
    return strength, final, hist.sum(axis=0)


def els_cascade(x: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Explicit quasi-static ELS loading with cascades, one bundle a row.

    Parameters
    ----------
    x : array_like, shape (M, N)
        Thresholds.

    Returns
    -------
    strength : ndarray, shape (M,)
        The external load that triggers the final, complete cascade (not divided by N).
    final_burst : ndarray of int, shape (M,)
        Size of that final cascade (the number of fibers intact just before it).
    burst_hist : ndarray of int, shape (N + 1,)
        ``burst_hist[d]`` = number of bursts of size ``d`` over all bundles, the final
        (catastrophic) bursts excluded.
    """
    xs = np.sort(np.atleast_2d(np.asarray(x, dtype=float)), axis=1)
    n_blocks = max(1, min(xs.shape[0], 64))
    return _cascade_rows(xs, n_blocks)


def daniels_asymptotics(thresholds: str | Thresholds | object) -> dict:
    """Daniels' and Smith's large-N results for the ELS strength per fiber.

    Parameters
    ----------
    thresholds : str, Thresholds or frozen scipy.stats distribution

    Returns
    -------
    dict
        ``x_star``, ``sigma_c`` (limit of S/N), ``std_sqrt_n`` (``sqrt(N)`` times the
        standard deviation of S/N), ``b`` (Smith's coefficient; the mean of S/N is
        ``sigma_c + 0.996 b N^(-2/3)``, see :func:`smith_mean`). Computed numerically from
        the pdf and cdf, so it works for any distribution with a single maximum of
        ``x (1 - P(x))``.
    """
    dist = as_thresholds(thresholds).frozen
    lo, hi = dist.ppf(1e-12), dist.ppf(1 - 1e-12)
    lo = max(lo, 0.0)
    grid = np.linspace(lo, hi, 4001)
    g = grid * dist.sf(grid)
    i = int(np.argmax(g))
    a, c = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    res = optimize.minimize_scalar(
        lambda t: -t * dist.sf(t), bounds=(a, c), method="bounded", options={"xatol": 1e-13 * max(1.0, abs(c))}
    )
    xs = float(res.x)
    cdf = float(dist.cdf(xs))
    pdf = float(dist.pdf(xs))
    h = 1e-4 * max(abs(xs), 1e-3)
    dpdf = float((dist.pdf(xs + h) - dist.pdf(xs - h)) / (2 * h))
    b = (pdf**2 * xs**4 / (2 * pdf + xs * dpdf)) ** (1.0 / 3.0)
    return {"x_star": xs, "sigma_c": xs * (1 - cdf), "std_sqrt_n": xs * np.sqrt(cdf * (1 - cdf)), "b": b}


def smith_mean(asymptotics: dict, n_fibers: int) -> float:
    """Smith's corrected mean of S/N, ``sigma_c + 0.996 b N^(-2/3)``."""
    return asymptotics["sigma_c"] + 0.996 * asymptotics["b"] * n_fibers ** (-2.0 / 3.0)
