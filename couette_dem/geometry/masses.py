"""Per-bead masses of a plate layer of any layout: the plate's mass and moment of inertia exactly,
its centre of mass on the axis (:func:`bead_masses`), and the range of moments of inertia
positive masses can reach (:func:`inertia_bounds`). Masses in kg, lengths in m."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

if TYPE_CHECKING:  # annotations only: masses stands alone
    from .layers import PlateLayer

# Tuning of the algorithms (not physics)
_COM_TOLERANCE = 1e-14  # centre of mass on the axis, relative to the layer's radius


def _second_moment(layer):
    """s_i = r_i^2 + 0.4 a^2 (m2): each bead's moment of inertia about the axis per unit mass."""
    return layer.radius2 + 0.4 * (layer.bead_diameter / 2) ** 2


def _balanced(xy):
    """True if the origin lies strictly inside the convex hull of ``xy`` (positive weights put
    their centre of mass on the axis): no angular gap between the points reaches pi."""
    if len(xy) < 2:
        return False
    phi = np.sort(np.arctan2(xy[:, 1], xy[:, 0]))
    gaps = np.diff(np.concatenate([phi, [phi[0] + 2 * math.pi]]))
    return bool(gaps.max() < math.pi * (1 - 1e-12))


def _extreme_second_moment(layer, sign):
    """Smallest (sign +1) or largest (sign -1) mean of s over positive weights centred on the axis.

    A linear programme in the weights (3 equality constraints); its optimum uses at most three
    beads, whose weights are then solved exactly. Where the innermost (outermost) beads balance
    by themselves, the extreme is their s exactly.
    """
    s = _second_moment(layer)
    edge = s.min() if sign > 0 else s.max()
    group = np.abs(s - edge) <= 1e-12 * edge
    if _balanced(layer.xy[group]):
        return float(edge)
    from scipy.optimize import linprog

    scale = float(np.sqrt(layer.radius2.max()))
    a_eq = np.vstack([np.ones(layer.n), layer.xy[:, 0] / scale, layer.xy[:, 1] / scale])
    cost = sign * (s - edge) / max(float(np.ptp(s)), 1e-300)
    res = linprog(cost, A_eq=a_eq, b_eq=[1.0, 0.0, 0.0], bounds=(0, None), method="highs")
    if res.status != 0:
        return float("nan")  # the beads cannot centre any mass on the axis
    basis = np.flatnonzero(res.x > 1e-9)
    if 1 <= len(basis) <= 3:
        # the basis' weights exactly: sum w = 1, sum w x = sum w y = 0 (least squares for < 3)
        w = np.linalg.lstsq(a_eq[:, basis], np.array([1.0, 0.0, 0.0]), rcond=None)[0]
        if np.all(w > 0) and np.allclose(a_eq[:, basis] @ w, [1.0, 0.0, 0.0], atol=1e-12):
            return float(w @ s[basis])
    return float(res.x @ s)


def inertia_bounds(layer: PlateLayer, mass: float) -> tuple[float, float]:
    """Open range of moments of inertia (kg m2) reachable with positive bead masses, the centre of
    mass on the axis.

    Each bead of mass m_i at distance r_i contributes m_i (r_i^2 + 0.4 a^2) (a = bead radius). On
    a layer whose innermost and outermost beads balance by themselves (rings, or the random
    layer's rim rows) the range is M (r_i^2 + 0.4 a^2) of those beads; otherwise its ends come
    from a linear programme (:func:`_extreme_second_moment`).

    Parameters
    ----------
    layer : PlateLayer
    mass : float
        Plate mass M (kg).

    Returns
    -------
    (float, float)
        Lower and upper bound (kg m2), both excluded.
    """
    return (mass * _extreme_second_moment(layer, +1), mass * _extreme_second_moment(layer, -1))


def bead_masses(layer: PlateLayer, mass: float, moment_of_inertia: float) -> np.ndarray:
    """Per-bead masses (kg) summing to ``mass`` whose moment of inertia is ``moment_of_inertia``,
    with the centre of mass on the axis.

    The masses are m_i proportional to exp(c s_i + b_x x_i + b_y y_i), s_i = r_i^2 + 0.4 a^2: the
    maximum-entropy weights with the four constraints sum m = M, sum m s = I,
    sum m x = sum m y = 0. They are positive, and they reach every I of :func:`inertia_bounds`.
    On a layer whose one-parameter weights (b = 0, c by root finding: equal masses at equal
    radius) already centre the mass on the axis (a ring layer), those are returned as they are;
    otherwise (c, b_x, b_y) minimise the convex dual log sum exp(...) - c I / M by Newton's
    method.

    Parameters
    ----------
    layer : PlateLayer
    mass : float
        Plate mass M (kg).
    moment_of_inertia : float
        Moment of inertia I about the axis (kg m2), each bead's own 0.4 m a^2 included.

    Returns
    -------
    ndarray, shape (n,)
        Masses (kg): sum to M to round-off, moment of inertia I to ~1e-14 relative, centre of
        mass within ~1e-16 m of the axis.

    Raises
    ------
    ValueError
        If the target lies outside the reachable range (the message gives the range).
    """
    s = _second_moment(layer)
    target = moment_of_inertia / mass
    if not s.min() < target < s.max():
        if np.ptp(s) < 1e-15 * s.max() and math.isclose(target, s[0], rel_tol=1e-9):
            return np.full(layer.n, mass / layer.n)
        raise ValueError(_out_of_reach(layer, mass, moment_of_inertia))
    scale = 1.0 / np.ptp(s)
    u = (s - s.min()) * scale

    def weights(c):
        e = c * u
        return np.exp(e - e.max())  # shifted: no overflow for large |c|

    def mean_s(c):
        w = weights(c)
        return float(np.sum(w * s) / np.sum(w)) - target

    lo, hi = -1.0, 1.0
    while mean_s(lo) > 0:
        lo *= 2
    while mean_s(hi) < 0:
        hi *= 2
    c = brentq(mean_s, lo, hi, xtol=1e-14, rtol=1e-14, maxiter=500)
    w = weights(c)
    if not w.all():  # underflow far from the target: keep every mass positive
        w = np.maximum(w, np.finfo(float).tiny)
    r_max = math.sqrt(float(layer.radius2.max()))
    com = (w @ layer.xy) / w.sum()
    if math.hypot(*com) <= _COM_TOLERANCE * r_max:
        return mass * w / w.sum()
    lo_i, hi_i = inertia_bounds(layer, mass)
    if not lo_i < moment_of_inertia < hi_i:
        raise ValueError(_out_of_reach(layer, mass, moment_of_inertia))
    return mass * _balanced_weights(layer, s, target, c, mass, moment_of_inertia)


def _out_of_reach(layer, mass, moment_of_inertia):
    lo, hi = inertia_bounds(layer, mass)
    return (
        f"moment of inertia out of reach: I = {moment_of_inertia:.6g} kg m2, but a plate of "
        f"{mass:g} kg made of these beads, its centre of mass on the axis, has "
        f"{lo:.6g} < I < {hi:.6g} kg m2"
    )


#: largest moment error (scaled statistics) at which :func:`_balanced_weights` takes full Newton steps
_NEWTON_ZONE = 1e-6


def _balanced_weights(layer, s, target, c0, mass, moment_of_inertia):
    """Normalised weights exp(c u + b . xy / r_max) with mean s = target and mean xy = 0.

    u = (s - min s) / ptp(s) and xy / r_max are the scaled statistics F. Newton's method with
    backtracking on the convex dual g(l) = log sum exp(F l) - l . t, t = (u_target, 0, 0),
    started from the one-parameter solution c0; the dual's gradient is the moment error, its
    Hessian the weighted covariance of F.
    """
    r_max = math.sqrt(float(layer.radius2.max()))
    u = (s - s.min()) / np.ptp(s)
    u_target = (target - s.min()) / np.ptp(s)
    f = np.column_stack([u, layer.xy / r_max])
    t = np.array([u_target, 0.0, 0.0])

    def dual(lam):
        e = f @ lam
        top = e.max()
        w = np.exp(e - top)
        z = w.sum()
        return top + math.log(z) - lam @ t, w / z

    lam = np.array([c0, 0.0, 0.0])
    g, w = dual(lam)
    for _ in range(200):
        mean = w @ f
        grad = mean - t
        if np.abs(grad).max() < 1e-15:
            break
        dev = f - mean
        hess = (dev * w[:, None]).T @ dev
        try:
            step = np.linalg.solve(hess, grad)
        except np.linalg.LinAlgError:
            break
        k = 1.0
        if np.abs(grad).max() < _NEWTON_ZONE:
            # close to the optimum the full Newton step converges quadratically, while the
            # dual's decrease there (~grad**2) is below its round-off: no line search
            lam = lam - step
            g, w = dual(lam)
            continue
        while k > 1e-10:
            g_new, w_new = dual(lam - k * step)
            if g_new <= g - 1e-4 * k * (grad @ step):
                break
            k *= 0.5
        else:
            break  # no descent left: the round-off floor of the dual
        lam, g, w = lam - k * step, g_new, w_new
    err = w @ f - t
    # inertia to 1e-11 relative, centre of mass to 1e-13 m
    if not (abs(err[0]) * np.ptp(s) < 1e-11 * target and np.abs(err[1:]).max() * r_max < 1e-13):
        raise ValueError(_out_of_reach(layer, mass, moment_of_inertia))
    w = np.maximum(w, np.finfo(float).tiny)  # underflow far from the target: keep every mass positive
    return w / w.sum()
