"""Fits of fiber bundle outputs: the tail of the loads before failure, the burst exponent.

Load tail
---------
Loads ``s`` (in units of their mean) above a threshold ``t`` (default 1, the mean) are fitted
by maximum likelihood with

* an exponential, ``p(s) ~ exp(-rate s)``: ``rate = 1 / mean(s - t)``;
* a stretched exponential, ``p(s) ~ exp(-(s / s0)**beta)``, normalised on ``s > t``:
  ``int_t^inf exp(-(s/s0)**beta) ds = (s0 / beta) Gamma(1/beta) Q(1/beta, (t/s0)**beta)``
  (Q the regularised upper incomplete gamma function). ``beta = 1`` is the exponential with
  ``rate = 1 / s0``, so the two fits are nested and ``beta`` says how far from exponential
  the tail is (``beta < 1`` fatter, ``beta > 1`` thinner).

The stretched exponential is fitted on its profile likelihood in ``beta``: for a fixed ``beta``
the best ``s0`` solves one equation in one unknown (see :class:`_StretchedTail`), so each
``beta`` costs one pass over the loads, about 60 passes in all.

Loads equal to the threshold to round-off (relative :data:`TIE_TOLERANCE`) are not in the tail:
with narrow thresholds most fibers of a random-sharing bundle never receive a transfer and carry
exactly the mean load, and their last-digit scatter would otherwise make a spike at ``s = t``.
``beta`` is searched in [:data:`BETA_BOUNDS`]; a fit that ends on a bound (``beta_at_bound``)
means the tail is not of either form, and its ``beta_stderr`` is NaN.

Burst exponent
--------------
A discrete power law ``D(d) ~ d**(-a)`` on ``dmin <= d <= dmax`` fitted by maximum
likelihood to a histogram of burst sizes; the standard error is the inverse square root of
the Fisher information, ``1 / sqrt(n Var(ln d))``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize, special, stats

from couette_dem.common.errors import InputDataError

#: relative distance from the threshold under which a load counts as equal to it
TIE_TOLERANCE = 1e-9
#: range searched for the stretched exponent beta
BETA_BOUNDS = (0.05, 20.0)


def _log_q(a, z):
    """``ln Q(a, z)`` (regularised upper incomplete gamma), asymptotic where Q underflows."""
    q = special.gammaincc(a, z)
    if q > 1e-290:
        return math.log(q)
    # Q(a, z) ~ z^(a-1) e^-z / Gamma(a) (1 + (a - 1) / z)
    return (a - 1) * math.log(z) - z - special.gammaln(a) + math.log1p((a - 1) / z)


def _log_norm_stretched(s0, beta, t):
    a = 1.0 / beta
    z = (t / s0) ** beta
    return math.log(s0) - math.log(beta) + special.gammaln(a) + _log_q(a, z)


class _StretchedTail:
    """Likelihood of the stretched exponential on the loads ``s > t`` (see the module docstring).

    With ``w = s / c`` (``c`` a reference load: ``t``, or the geometric mean of the loads when
    ``t = 0``) and ``lam = (c / s0)**beta``, the -log-likelihood is
    ``lam sum w**beta + n [ln c - ln beta - ln(lam) / beta + ln Gamma(1/beta, lam (t/c)**beta)]``
    (``Gamma(a, z)`` the upper incomplete gamma function). For fixed ``beta`` this is a
    one-parameter exponential family in ``lam`` (sufficient statistic ``sum w**beta``): convex
    in ``lam``, one minimum, where ``mean(w**beta)`` equals its expectation. For ``t > 0``
    (``c = t``, ``z = lam``, ``a = 1 / beta``, ``Y ~ Gamma(a)``) that is
    ``mean(w**beta) = E[Y | Y > z] / z = a / z + z**(a-1) e**-z / Gamma(a, z)``, decreasing in
    ``z`` and bracketed by ``E[Y | Y > z]`` in ``[max(z, a), z + max(a, 1)]``; solved for
    ``ln z`` by Brent's method. For ``t = 0``: ``lam = n / (beta sum w**beta)``. (Not
    ``s0**beta = mean(s**beta - t**beta)``: that is the truncated Weibull, whose density has the
    extra factor ``s**(beta-1)``.)
    """

    def __init__(self, tail, t):
        self.n = tail.size
        self.t = float(t)
        if t > 0:
            self.log_c = math.log(t)
            self.lw = np.log(tail / t)  # > 0, no cancellation near the threshold
        else:
            log_s = np.log(tail)
            self.log_c = float(np.mean(log_s))
            self.lw = log_s - self.log_c
        self.lw_max = float(self.lw.max())
        self._sums = {}

    def log_moment(self, beta):
        """``ln m`` and ``ln(m - 1)`` (NaN when t = 0), ``m = mean((s / c)**beta)``."""
        got = self._sums.get(beta)
        if got is None:
            if self.t > 0 and beta * self.lw_max < 700.0:  # m - 1 without cancellation
                m1 = float(np.sum(np.expm1(beta * self.lw))) / self.n
                got = (math.log1p(m1), math.log(m1))
            else:
                top = beta * self.lw_max
                log_m = top + math.log(float(np.sum(np.exp(beta * self.lw - top))) / self.n)
                got = (log_m, log_m + math.log(-math.expm1(-log_m)) if self.t > 0 else math.nan)
            self._sums[beta] = got
        return got

    def solve_z(self, beta):
        """``ln z`` of the best ``lam`` at this ``beta`` (t > 0)."""
        a = 1.0 / beta
        log_m, log_m1 = self.log_moment(beta)
        lg, log_a = special.gammaln(a), math.log(a)

        def excess(u):  # ln(E[Y | Y > z] / z) - ln m, decreasing in u = ln z
            z = math.exp(u)
            first = log_a - u  # ln(a / z)
            second = (a - 1.0) * u - z - lg - _log_q(a, z)  # ln(z**(a-1) e**-z / Gamma(a, z))
            top = max(first, second)
            return top + math.log(math.exp(first - top) + math.exp(second - top)) - log_m

        # E[Y | Y > z] lies in [max(z, a), z + max(a, 1)]: the root is in [a / m, max(a, 1) / (m - 1)]
        lo = math.log(a) - log_m - 0.1
        hi = math.log(max(a, 1.0)) - log_m1 + 0.1
        while excess(lo) < 0:
            lo -= 1.0
        while excess(hi) > 0:
            hi += 1.0
        return optimize.brentq(excess, lo, hi, xtol=1e-13, rtol=1e-15)

    def profile(self, beta):
        """Lowest -log-likelihood at this ``beta``, and the ``s0`` that gives it."""
        n, a = self.n, 1.0 / beta
        if self.t > 0:
            u = self.solve_z(beta)  # here c = t, so lam = z
            log_m = self.log_moment(beta)[0]
            value = n * math.exp(u + log_m) + n * (
                self.log_c - math.log(beta) - u * a + special.gammaln(a) + _log_q(a, math.exp(u))
            )
            return value, math.exp(self.log_c - u * a)
        log_sum = math.log(n) + self.log_moment(beta)[0]
        log_lam = math.log(n) - math.log(beta) - log_sum
        value = n * a + n * (self.log_c - math.log(beta) - log_lam * a + special.gammaln(a))
        return value, math.exp(self.log_c - log_lam * a)

    def nll(self, log_s0, log_beta):
        """-log-likelihood at ``(ln s0, ln beta)``."""
        beta = math.exp(log_beta)
        log_sum = math.log(self.n) + self.log_moment(beta)[0]
        return math.exp(beta * (self.log_c - log_s0) + log_sum) + self.n * _log_norm_stretched(
            math.exp(log_s0), beta, self.t
        )


#: points of the coarse grid in ln(beta) that brackets the profile minimum
_BETA_GRID = 25


def fit_load_tail(loads: ArrayLike, threshold: float = 1.0) -> dict:
    """Exponential and stretched-exponential fits of the loads above ``threshold``.

    Parameters
    ----------
    loads : array_like
        Loads in units of their mean (NaNs are dropped).
    threshold : float
        Lower end of the fitted tail, in the same units (1 = the mean), >= 0.

    Returns
    -------
    dict
        ``n`` (loads in the tail), ``threshold``, ``rate`` (exponential rate, in units of
        1/mean), ``rate_stderr``, ``ks_pvalue`` (of the exponential on ``s - t``),
        ``beta`` and ``s0`` (stretched exponential), ``beta_stderr``, ``loglik_exponential``,
        ``loglik_stretched``, ``beta_at_bound`` (the fit ended on a bound of
        :data:`BETA_BOUNDS`), ``n_at_threshold`` (loads equal to the threshold, left out).

    Notes
    -----
    The stretched exponential is fitted on its profile likelihood in ``beta`` (``s0`` solved
    for each ``beta``, see :class:`_StretchedTail`): a grid of :data:`_BETA_GRID` values of
    ``ln beta`` over :data:`BETA_BOUNDS` brackets the minimum, a bounded Brent search refines
    it. ``beta_stderr`` is ``beta`` times the standard error of ``ln beta`` from the inverse
    Hessian of the -log-likelihood in ``(ln s0, ln beta)`` (central differences, step 1e-3).
    """
    threshold = float(threshold)
    if not threshold >= 0:
        raise InputDataError(f"load tail fit: threshold {threshold!r} must be a number >= 0")
    s = np.asarray(loads, dtype=float).ravel()
    s = s[np.isfinite(s)]
    cut = threshold + TIE_TOLERANCE * max(abs(threshold), 1.0)
    tail = s[s > cut]
    ties = int(np.count_nonzero(np.abs(s - threshold) <= cut - threshold))
    n = tail.size
    if n < 10:
        raise InputDataError(f"load tail fit: {n} loads above {threshold:g}, need at least 10")
    excess = tail - threshold
    rate = 1.0 / float(np.mean(excess))
    ks = float(stats.kstest(excess, "expon", args=(0, 1 / rate)).pvalue)
    ll_exp = n * math.log(rate) - rate * float(np.sum(excess))

    like = _StretchedTail(tail, threshold)
    grid = np.linspace(math.log(BETA_BOUNDS[0]), math.log(BETA_BOUNDS[1]), _BETA_GRID)
    values = [like.profile(math.exp(g))[0] for g in grid]
    k = int(np.argmin(values))
    res = optimize.minimize_scalar(
        lambda g: like.profile(math.exp(g))[0],
        method="bounded",
        bounds=(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]),
        options={"xatol": 1e-10},
    )
    beta = math.exp(res.x)
    s0 = like.profile(beta)[1]
    theta = np.array([math.log(s0), math.log(beta)])
    # covariance of (ln s0, ln beta) from the numerical Hessian: s0 and beta are correlated
    h = 1e-3
    hess = np.empty((2, 2))
    for i in range(2):
        for j in range(2):
            ei, ej = np.eye(2)[i] * h, np.eye(2)[j] * h
            hess[i, j] = (
                like.nll(*(theta + ei + ej))
                - like.nll(*(theta + ei - ej))
                - like.nll(*(theta - ei + ej))
                + like.nll(*(theta - ei - ej))
            ) / (4 * h * h)
    try:
        var = np.linalg.inv(hess)[1, 1]
    except np.linalg.LinAlgError:
        var = math.nan
    at_bound = not BETA_BOUNDS[0] * 1.01 < beta < BETA_BOUNDS[1] / 1.01
    beta_se = beta * math.sqrt(var) if var > 0 and not at_bound else math.nan
    return {
        "n": int(n),
        "threshold": threshold,
        "rate": rate,
        "rate_stderr": rate / math.sqrt(n),
        "ks_pvalue": ks,
        "beta": beta,
        "s0": s0,
        "beta_stderr": beta_se,
        "loglik_exponential": ll_exp,
        "loglik_stretched": -float(like.nll(*theta)),
        "beta_at_bound": bool(at_bound),
        "n_at_threshold": ties,
    }


def fit_burst_exponent(hist: ArrayLike, dmin: int = 1, dmax: int | None = None) -> dict:
    """Maximum-likelihood exponent of a discrete power law fitted to a burst-size histogram.

    Parameters
    ----------
    hist : array_like of int
        ``hist[d]`` = number of bursts of size ``d``.
    dmin, dmax : int
        Fitted range, inclusive (``dmax`` defaults to the largest size in ``hist``).

    Returns
    -------
    dict
        ``exponent``, ``stderr``, ``dmin``, ``dmax``, ``n`` (bursts in the range).
    """
    h = np.asarray(hist, dtype=float)
    if dmax is None:
        dmax = h.size - 1
    dmin, dmax = int(dmin), int(min(dmax, h.size - 1))
    if dmin < 1 or dmax <= dmin:
        raise InputDataError(f"burst exponent: range [{dmin}, {dmax}] is empty")
    d = np.arange(dmin, dmax + 1, dtype=float)
    c = h[dmin : dmax + 1]
    n = float(c.sum())
    if n < 10:
        raise InputDataError(f"burst exponent: {int(n)} bursts in [{dmin}, {dmax}], need at least 10")
    logd = np.log(d)
    slog = float(np.dot(c, logd))

    def nll(a):
        return a * slog + n * special.logsumexp(-a * logd)

    res = optimize.minimize_scalar(nll, bounds=(0.2, 8.0), method="bounded", options={"xatol": 1e-10})
    a = float(res.x)
    w = np.exp(-a * logd - special.logsumexp(-a * logd))
    var = float(np.dot(w, logd**2) - np.dot(w, logd) ** 2)
    return {"exponent": a, "stderr": 1.0 / math.sqrt(n * var), "dmin": dmin, "dmax": dmax, "n": int(n)}
