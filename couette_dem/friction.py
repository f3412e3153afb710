"""Friction laws of the dynamic torque: eq. 3 of Dalton et al. and the power law above omega_c.

The dynamic torque f_d (N m) is |f_r| where the plate's acceleration vanishes, measured at the
plate's instantaneous angular velocity v (rad/s) (:mod:`couette_dem.analysis` finds the points).
Eq. 3, ``f_d(v) = f0 + gamma (v - 2 w_f ln(1 + v / w_f))``, was fitted by the paper with
f0 = 0.63 N m, gamma = 0.19 N m s/rad, w_f = 0.043 rad/s; above omega_c ~ 0.1 rad/s the torque
grows as ~ v^1.9.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize, special

#: fewest (f_d, v) points for the friction law and the power law
MIN_LAW_POINTS = 10
#: default critical velocity above which the power law of f_d is fitted, rad/s (paper: ~0.1)
OMEGA_C = 0.1


def friction_law(v: np.ndarray, f0: float, gamma: float, w_f: float) -> np.ndarray:
    """Eq. 3: ``f_d(v) = f0 + gamma (v - 2 w_f ln(1 + v / w_f))``.

    Parameters
    ----------
    v : array_like
        Plate velocity, rad/s (>= 0).
    f0 : float
        N m.
    gamma : float
        N m s/rad.
    w_f : float
        rad/s.
    """
    v = np.asarray(v, dtype=float)
    return f0 + gamma * (v - 2.0 * w_f * np.log1p(v / w_f))


def fit_friction_law(v: np.ndarray, f_d: np.ndarray, *, confidence: float = 0.95) -> dict | None:
    """Least-squares fit of eq. 3 to ``f_d`` (N m) against ``v`` (rad/s).

    Returns ``None`` when it cannot be fitted: fewer than :data:`MIN_LAW_POINTS` points with
    ``v > 0``, a velocity range under one decade, or no convergence. Otherwise a dict with
    ``f0`` (N m), ``gamma`` (N m s/rad), ``w_f`` (rad/s), ``ci`` (normal-approximation
    intervals from the covariance at ``confidence``), ``residual_std`` (N m), ``n_points``.
    """
    v = np.asarray(v, dtype=float)
    f_d = np.asarray(f_d, dtype=float)
    keep = np.isfinite(v) & np.isfinite(f_d) & (v > 0)
    v, f_d = v[keep], f_d[keep]
    if v.size < MIN_LAW_POINTS or v.max() < 10.0 * v.min():
        return None
    vmed = float(np.median(v))
    p0 = [float(np.median(f_d[v <= vmed])), 1.0, 0.3 * vmed]
    p0[1] = max(float(np.ptp(f_d) / np.ptp(v)), 1e-12) if np.ptp(v) > 0 else 1.0
    try:
        popt, pcov = optimize.curve_fit(
            friction_law, v, f_d, p0=p0,
            bounds=([-np.inf, 0.0, 1e-6 * v.min()], [np.inf, np.inf, 10.0 * v.max()]),
            maxfev=20000,
        )
    except (RuntimeError, ValueError, optimize.OptimizeWarning):
        return None
    err = np.sqrt(np.clip(np.diag(pcov), 0.0, np.inf))
    if not np.all(np.isfinite(err)):
        return None
    z = float(special.ndtri(0.5 + 0.5 * confidence))
    names = ("f0", "gamma", "w_f")
    res = f_d - friction_law(v, *popt)
    return {
        **{k: float(p) for k, p in zip(names, popt)},
        "ci": {k: [float(p - z * e), float(p + z * e)] for k, p, e in zip(names, popt, err)},
        "residual_std": float(np.std(res, ddof=3)),
        "n_points": int(v.size),
    }


def fit_power_law(v: np.ndarray, f_d: np.ndarray, omega_c: float = OMEGA_C) -> dict | None:
    """Exponent beta of ``f_d = A v**beta`` for ``v > omega_c`` (log-log least squares).

    Returns ``None`` with fewer than :data:`MIN_LAW_POINTS` points above ``omega_c`` or a range
    of v under a factor 2; else ``exponent``, ``exponent_std``, ``prefactor`` (N m (s/rad)^beta),
    ``omega_c`` (rad/s), ``n_points``.
    """
    v = np.asarray(v, dtype=float)
    f_d = np.asarray(f_d, dtype=float)
    keep = (v > omega_c) & (f_d > 0)
    if keep.sum() < MIN_LAW_POINTS or v[keep].max() < 2.0 * v[keep].min():
        return None
    lv, lf = np.log(v[keep]), np.log(f_d[keep])
    (beta, lna), cov = np.polyfit(lv, lf, 1, cov=True)
    return {
        "exponent": float(beta),
        "exponent_std": float(math.sqrt(max(cov[0, 0], 0.0))),
        "prefactor": float(math.exp(lna)),
        "omega_c": float(omega_c),
        "n_points": int(keep.sum()),
    }
