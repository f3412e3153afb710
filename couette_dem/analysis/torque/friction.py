"""Friction laws of the dynamic torque: eq. 3 of Dalton et al. and the power law above omega_c.

The dynamic torque f_d (N m) is |f_r| where the plate's acceleration vanishes, measured at the
plate's instantaneous angular velocity v (rad/s) (:mod:`couette_dem.analysis.torque.analyze` finds the points).
Eq. 3, ``f_d(v) = f0 + gamma (v - 2 w_f ln(1 + v / w_f))``, was fitted by the paper with
f0 = 0.63 N m, gamma = 0.19 N m s/rad, w_f = 0.043 rad/s; above omega_c ~ 0.1 rad/s the torque
grows as ~ v^1.9.

The power law is of the torque *above the yield offset*, ``f_d - f0``: the total ``f_d`` carries
the offset f0 (~0.63 N m in the paper), which flattens a log-log fit of ``f_d`` against v and
biases its exponent low (to ~0.7 for the paper's numbers, see ``tests/analysis/torque/test_friction.py``).
:func:`fit_power_law` therefore fits ``f_d - f0`` with f0 from eq. 3 fitted below omega_c.

omega_c ~ 0.1 rad/s is the paper's cell's. A scaled cell is compared at the same plate-edge
velocity (the velocity at the effective radius): :func:`scaled_omega_c` scales it by the ratio of
the effective radii.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize, special

from couette_dem.geometry.constants import effective_radius
from couette_dem.stats.timeseries import autocorrelation_time

#: fewest (f_d, v) points for the friction law and the power law
MIN_LAW_POINTS = 10
#: default critical velocity above which the power law of f_d is fitted, rad/s (paper: ~0.1)
OMEGA_C = 0.1
#: inner and outer channel radii of the paper's cell, m
PAPER_RADII = (0.10, 0.18)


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
    intervals at ``confidence`` from the least-squares covariance, inflated by the integrated
    autocorrelation time of the residuals in the points' order: the dynamic points of a trace
    are in time order and neighbours are correlated), ``residual_std`` (N m), ``n_points``.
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
            friction_law,
            v,
            f_d,
            p0=p0,
            bounds=([-np.inf, 0.0, 1e-6 * v.min()], [np.inf, np.inf, 10.0 * v.max()]),
            maxfev=20000,
        )
    except (RuntimeError, ValueError, optimize.OptimizeWarning):
        return None
    res = f_d - friction_law(v, *popt)
    tau = autocorrelation_time(res)
    err = np.sqrt(np.clip(np.diag(pcov), 0.0, np.inf) * tau)
    if not np.all(np.isfinite(err)):
        return None
    z = float(special.ndtri(0.5 + 0.5 * confidence))
    names = ("f0", "gamma", "w_f")
    return {
        **{k: float(p) for k, p in zip(names, popt)},
        "ci": {k: [float(p - z * e), float(p + z * e)] for k, p, e in zip(names, popt, err)},
        "interval": "least-squares covariance times the residuals' autocorrelation time (points in time order)",
        "residual_autocorrelation_time": tau,
        "residual_std": float(np.std(res, ddof=3)),
        "n_points": int(v.size),
    }


#: effective radius of the paper's cell (:data:`PAPER_RADII`), m (0.1438)
PAPER_EFFECTIVE_RADIUS = effective_radius(*PAPER_RADII)


def scaled_omega_c(effective_radius: float, omega_c: float = OMEGA_C) -> float:
    """The paper's critical velocity carried over to a cell of another size, rad/s.

    The fluidisation velocity is compared at equal plate velocity at the effective radius:
    ``omega_c * r_eff_paper / r_eff``, with r_eff_paper = :data:`PAPER_EFFECTIVE_RADIUS`
    (0.1438 m) and ``omega_c`` the paper's :data:`OMEGA_C` (0.1 rad/s) by default. A cell of
    half the paper's radii gets 0.2 rad/s.

    Parameters
    ----------
    effective_radius : float
        r_eff of the simulated cell, m (> 0); see :func:`couette_dem.geometry.constants.effective_radius`.
    omega_c : float
        Critical velocity of the paper's cell, rad/s.

    Returns
    -------
    float
        Critical plate angular velocity of the cell, rad/s.
    """
    r = float(effective_radius)
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"effective_radius must be a positive length in m, got {effective_radius!r}")
    return float(omega_c) * PAPER_EFFECTIVE_RADIUS / r


def _yield_offset(v: np.ndarray, f_d: np.ndarray, omega_c: float, f0: float | None) -> tuple[float, str] | None:
    """``(f0, source)`` to subtract before the power-law fit, or None when eq. 3 cannot give it."""
    if f0 is not None:
        return float(f0), "given"
    below = v <= omega_c
    law = fit_friction_law(v[below], f_d[below])
    if law is None:
        return None
    return law["f0"], "eq. 3 fitted to the points with v <= omega_c"


def fit_power_law(v: np.ndarray, f_d: np.ndarray, omega_c: float = OMEGA_C, *, f0: float | None = None) -> dict | None:
    """Exponent beta of ``f_d - f0 = A v**beta`` for ``v > omega_c`` (log-log least squares).

    Parameters
    ----------
    v : array_like
        Plate velocity at the dynamic points, rad/s.
    f_d : array_like
        Dynamic torque there, N m (magnitudes).
    omega_c : float
        Critical velocity, rad/s: the power law is fitted above it, eq. 3 at and below it.
        For a scaled cell see :func:`scaled_omega_c`.
    f0 : float, optional
        Yield offset to subtract, N m. Default: ``f0`` of eq. 3 (:func:`fit_friction_law`)
        fitted to the points at and below ``omega_c``. (Eq. 3 fitted to all points is pulled
        up by the faster-than-linear rise above omega_c: f0 ~0.75 instead of 0.63 N m for the
        paper's law in ``tests/analysis/torque/test_friction.py``, above most f_d just above omega_c.) Pass
        ``f0=0.0`` to fit the total torque.

    Returns
    -------
    dict or None
        None when f0 is not given and eq. 3 cannot be fitted below ``omega_c``, or with fewer
        than :data:`MIN_LAW_POINTS` points above ``omega_c`` with ``f_d > f0``, or a range of v
        there under a factor 2. Else ``exponent``, ``exponent_std``, ``prefactor`` A
        (N m (s/rad)^beta), ``f0`` (the subtracted offset, N m), ``f0_source`` ("given" or the
        eq. 3 fit), ``omega_c`` (rad/s), ``n_points`` (fitted) and ``n_below_offset`` (points
        above ``omega_c`` left out because ``f_d <= f0``).

    Notes
    -----
    The residuals of ``ln(f_d - f0)`` are weighted by ``(f_d - f0) / f_d``: a relative error
    s of f_d is an error ``s f_d / (f_d - f0)`` of ``ln(f_d - f0)``, large just above the
    offset. With ``f0 = 0`` the fit is the unweighted one.
    """
    v = np.asarray(v, dtype=float)
    f_d = np.asarray(f_d, dtype=float)
    finite = np.isfinite(v) & np.isfinite(f_d)
    v, f_d = v[finite], f_d[finite]
    offset = _yield_offset(v, f_d, omega_c, f0)
    if offset is None:
        return None
    f0_value, source = offset
    above = v > omega_c
    keep = above & (f_d - f0_value > 0) & (f_d > 0)
    if keep.sum() < MIN_LAW_POINTS or v[keep].max() < 2.0 * v[keep].min():
        return None
    excess = f_d[keep] - f0_value
    lv, lf = np.log(v[keep]), np.log(excess)
    (beta, lna), cov = np.polyfit(lv, lf, 1, w=excess / f_d[keep], cov=True)
    tau = autocorrelation_time(lf - (beta * lv + lna))
    return {
        "exponent": float(beta),
        "exponent_std": float(math.sqrt(max(cov[0, 0], 0.0) * tau)),
        "residual_autocorrelation_time": tau,
        "prefactor": float(math.exp(lna)),
        "f0": float(f0_value),
        "f0_source": source,
        "omega_c": float(omega_c),
        "n_points": int(keep.sum()),
        "n_below_offset": int((above & ~keep).sum()),
    }
