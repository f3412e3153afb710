"""The shifted log-normal fitted to many samples at once: the maximum of the profile likelihood
over the gap ``d = min(x) - f0``, per row of a (B, n) array (the fit of
:func:`couette_dem.stats.fits.fit_shifted_lognormal`, its bootstrap, the shape rule's power and
the intervals' resamples all go through :func:`fit_rows`). A grid of gaps in sample standard
deviations brackets the maximum, a golden-section search refines it; a single long sample is
profiled only near the maximum its strided subsample finds.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy import special

#: log(2 pi)
LN2PI = math.log(2.0 * math.pi)
#: profile grid of the gap d = min(x) - f0, in sample standard deviations
GAP_GRID = np.geomspace(1e-10, 1e6, 129)
GOLDEN_STEPS = 40
#: a single sample of over twice this size is profiled only near the maximum that an evenly
#: strided subsample of this size finds (:func:`_climb_grid`)
GRID_SAMPLE = 100_000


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
        ll = -0.5 * n * (LN2PI + np.log(var) + 1.0) - n * np.log(gaps) - n * gbar
    ll = np.where(var > 0, ll, -np.inf)
    return ll, gbar, var


def _climb_grid(r: np.ndarray, grid: np.ndarray, half: int = 4) -> np.ndarray:
    """The profile over ``grid`` of one long standardised row ``r`` (1, n), computed only near
    its maximum (elsewhere -inf), for :func:`fit_rows`.

    An evenly strided subsample of ~:data:`GRID_SAMPLE` values locates the maximum on the
    grid; the whole row is then evaluated on a window of ``half`` grid points either side,
    moved or widened until its highest point is inside it (or at an end of the grid). The
    maximum found is the whole row's, as in the full scan, for a fraction of the work.
    """
    ng = grid.size
    coarse = r[:, :: -(-r.shape[1] // GRID_SAMPLE)]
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


def fit_rows(x: ArrayLike) -> dict[str, np.ndarray]:
    """Fit the shifted log-normal to each row of ``x`` (B, n); return arrays of parameters."""
    x = np.asarray(x, dtype=np.float64)
    b, n = x.shape
    xmin = x.min(axis=1)
    scale = x.std(axis=1)
    scale = np.where(scale > 0, scale, 1.0)
    r = (x - xmin[:, None]) / scale[:, None]
    grid = GAP_GRID
    ng = grid.size
    if b == 1 and n > 2 * GRID_SAMPLE:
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
        for _ in range(GOLDEN_STEPS):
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
