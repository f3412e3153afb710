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

import math

import numpy as np
from scipy import optimize, special, stats

from ..errors import InputDataError


#: relative distance from the threshold under which a load counts as equal to it
TIE_TOLERANCE = 1e-9
#: range searched for the stretched exponent beta
BETA_BOUNDS = (0.05, 20.0)


def _log_norm_stretched(s0, beta, t):
    a = 1.0 / beta
    z = (t / s0) ** beta
    q = special.gammaincc(a, z)
    if q > 1e-290:
        log_q = math.log(q)
    else:  # asymptotic Q(a, z) ~ z^(a-1) e^-z / Gamma(a)
        log_q = (a - 1) * math.log(z) - z - special.gammaln(a) + math.log1p((a - 1) / z)
    return math.log(s0) - math.log(beta) + special.gammaln(a) + log_q


def fit_load_tail(loads, threshold=1.0):
    """Exponential and stretched-exponential fits of the loads above ``threshold``.

    Parameters
    ----------
    loads : array_like
        Loads in units of their mean (NaNs are dropped).
    threshold : float
        Lower end of the fitted tail, in the same units (1 = the mean).

    Returns
    -------
    dict
        ``n`` (loads in the tail), ``threshold``, ``rate`` (exponential rate, in units of
        1/mean), ``rate_stderr``, ``ks_pvalue`` (of the exponential on ``s - t``),
        ``beta`` and ``s0`` (stretched exponential), ``beta_stderr``, ``loglik_exponential``,
        ``loglik_stretched``, ``beta_at_bound`` (the fit ended on a bound of
        :data:`BETA_BOUNDS`), ``n_at_threshold`` (loads equal to the threshold, left out).
    """
    s = np.asarray(loads, dtype=float)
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

    def nll(theta):
        s0, beta = math.exp(theta[0]), math.exp(theta[1])
        if not BETA_BOUNDS[0] < beta < BETA_BOUNDS[1]:
            return 1e300
        return float(np.sum((tail / s0) ** beta)) + n * _log_norm_stretched(s0, beta, threshold)

    start = np.array([math.log(1.0 / rate), 0.0])
    res = optimize.minimize(nll, start, method="Nelder-Mead", options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 4000})
    s0, beta = math.exp(res.x[0]), math.exp(res.x[1])
    # covariance of (ln s0, ln beta) from the numerical Hessian: s0 and beta are correlated
    h = 1e-3
    hess = np.empty((2, 2))
    for i in range(2):
        for j in range(2):
            ei, ej = np.eye(2)[i] * h, np.eye(2)[j] * h
            hess[i, j] = (nll(res.x + ei + ej) - nll(res.x + ei - ej) - nll(res.x - ei + ej)
                          + nll(res.x - ei - ej)) / (4 * h * h)
    try:
        var = np.linalg.inv(hess)[1, 1]
    except np.linalg.LinAlgError:
        var = math.nan
    at_bound = not BETA_BOUNDS[0] * 1.01 < beta < BETA_BOUNDS[1] / 1.01
    beta_se = beta * math.sqrt(var) if var > 0 and not at_bound else math.nan
    return {
        "n": int(n),
        "threshold": float(threshold),
        "rate": rate,
        "rate_stderr": rate / math.sqrt(n),
        "ks_pvalue": ks,
        "beta": beta,
        "s0": s0,
        "beta_stderr": beta_se,
        "loglik_exponential": ll_exp,
        "loglik_stretched": -float(res.fun),
        "beta_at_bound": bool(at_bound),
        "n_at_threshold": ties,
    }


def fit_burst_exponent(hist, dmin=1, dmax=None):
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
