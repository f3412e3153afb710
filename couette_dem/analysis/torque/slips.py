"""Slips, static torques f_s and dynamic points f_d of a plate's trace (rules in
:mod:`couette_dem.analysis.torque.analyze`'s docstring).

Pure functions of the smoothed velocity and the raw angle and deflection; angles in rad,
velocities in rad/s, torques in N m (magnitudes).
"""

from __future__ import annotations

import numpy as np


def detect_slips(velocity: np.ndarray, v_stick: float, v_slip: float) -> np.ndarray:
    """Slips as (start, end) sample indices; see the module docstring for the rule.

    Parameters
    ----------
    velocity : numpy.ndarray
        ``theta'``, rad/s.
    v_stick, v_slip : float
        Thresholds, rad/s, ``v_stick < v_slip``.

    Returns
    -------
    numpy.ndarray of int, shape (n_slips, 2)
        ``start`` is the last stick sample before the slip, ``end`` the first one after.
    """
    stick = np.flatnonzero(velocity < v_stick)
    fast = velocity > v_slip
    edges = np.diff(fast.astype(np.int8))
    run_starts = np.flatnonzero(edges == 1) + 1
    if fast[0]:
        run_starts = np.r_[0, run_starts]
    if stick.size == 0 or run_starts.size == 0:
        return np.empty((0, 2), dtype=int)
    before = np.searchsorted(stick, run_starts) - 1
    after = np.searchsorted(stick, run_starts)
    ok = (before >= 0) & (after < stick.size)
    pairs = np.column_stack([stick[before[ok]], stick[after[ok]]])
    return np.unique(pairs, axis=0) if pairs.size else np.empty((0, 2), dtype=int)


def static_torques(
    theta: np.ndarray,
    deflection: np.ndarray,
    velocity: np.ndarray,
    slips: np.ndarray,
    *,
    v_slip: float,
    spring_constant: float,
    drive_omega: float,
    dt: float,
    angle_noise: float,
    half: int,
    begin: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """``f_s`` of each slip: ``kappa`` times the deflection at the slip's onset.

    While the plate sticks ``theta'' = 0``, so ``|f_r| = kappa * deflection`` needs no
    derivative; the smoothed velocity, which leaves the stick level up to half a window before
    the plate moves, only brackets the onset. The onset is found on the raw angle: from a stick
    sample ``a`` two half-windows before the smoothed slip start (its smoothing window wholly in
    the stick), where the angle leaves the stick line (the mean angle of the stick window
    before ``a``, plus the creep at the smoothed velocity of ``a``) by more than
    ``3 angle_noise`` for good, at the hinge of its take-off (:func:`departure`), and
    ``f_s = kappa (deflection(k) + (omega0 - creep)(t_on - t_k))``, ``k`` the sample before.
    On an exact spring-block trace the bias is under 1e-4 of f_s at every omega0 from 1e-3 to
    0.3 rad/s (tests/analysis/torque/test_analysis.py); taking the largest ``|f_r|`` before the smoothed slip,
    as before, was biased low by up to ``kappa omega0 window dt / 2``.

    Parameters
    ----------
    theta, deflection, velocity : numpy.ndarray
        Raw plate angle (rad), spring deflection (rad) and smoothed velocity (rad/s).
    slips : numpy.ndarray
        (start, end) of each slip (:func:`detect_slips`).
    v_slip, spring_constant, drive_omega, dt, angle_noise : float
        Slip threshold (rad/s), kappa (N m/rad), omega0 (rad/s), sampling interval (s) and the
        angle's white noise (rad).
    half : int
        Half the smoothing window, samples.
    begin : int
        First sample the search may use (past the filter's edge samples).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``f_s`` (N m) and each onset's position in samples (float; its floor is the last stick
        sample before the onset).
    """
    values, where = [], []
    prev_end = begin
    for start, end in slips:
        fast = np.flatnonzero(velocity[start:end] > v_slip)
        stop = start + (int(fast[0]) if fast.size else 0)
        a = max(prev_end, start - 2 * half)
        creep = float(np.clip(velocity[a], 0.0, v_slip))
        stop_search = min(end, stop + 2 * half + 1)
        idx = np.arange(a, stop_search)
        lo = max(prev_end, a - 2 * half)  # the stick line's level: a window of stick samples
        level = float(np.mean(theta[lo : a + 1] - creep * dt * np.arange(lo - a, 1)))
        excess = theta[a:stop_search] - level - creep * dt * (idx - a)
        j0 = departure(excess, 3.0 * angle_noise + 1e-9)
        t_on = float(stop - a) if j0 is None else j0
        k = a + int(np.floor(t_on))
        values.append(spring_constant * (deflection[k] + (drive_omega - creep) * dt * (a + t_on - k)))
        where.append(a + t_on)
        prev_end = end
    return np.asarray(values, dtype=float), np.asarray(where, dtype=float)


#: consecutive samples above the threshold that make a departure (white noise alone: ~(0.13 %)^3)
PERSIST = 3
#: the take-off is fitted up to where the excess reaches this many thresholds
REACH = 16.0


def departure(excess: np.ndarray, threshold: float) -> float | None:
    """Where a series that starts on its line (``excess`` within noise of 0) leaves it for good:
    the sub-sample position (in samples from the start of ``excess``), None if it never does.

    The departure is the first of :data:`PERSIST` samples in a row above ``threshold``; its
    position ``j0`` is the hinge of the least-squares take-off ``excess = c2 h^2 + c3 h^3``,
    ``h = max(j - j0, 0)`` (a finite acceleration from rest relative to the line, slowly
    varying), fitted from as far before the departure as up to where the excess reaches
    :data:`REACH` thresholds after it, ``j0`` scanned to 0.01 sample.
    """
    off = excess > threshold
    run = off.copy()
    for shift in range(1, PERSIST):
        run[:-shift] &= off[shift:]
        run[-shift:] = False
    hits = np.flatnonzero(run)
    if hits.size == 0:
        return None
    m = int(hits[0])
    far = np.flatnonzero(excess[m:] > REACH * threshold)
    hi = min(max(m + (int(far[0]) if far.size else excess.size - m), m + 4), excess.size)
    lo = max(0, m - max(hi - m, 4))
    j, y = np.arange(lo, hi, dtype=float), excess[lo:hi]

    coarse = np.arange(float(lo), m + 0.125, 0.25)
    best = float(coarse[np.argmin(_hinge_misfits(j, y, coarse))])
    fine = np.clip(np.arange(best - 0.25, best + 0.255, 0.01), lo, m)
    best = float(fine[np.argmin(_hinge_misfits(j, y, fine))])
    return best


def _hinge_misfits(j: np.ndarray, y: np.ndarray, hinges: np.ndarray) -> np.ndarray:
    """Residual sum of squares of the least-squares ``y = c2 h^2 + c3 h^3``, ``h = max(j - j0, 0)``,
    for every hinge ``j0`` of ``hinges`` (normal equations, one 2 x 2 system per hinge)."""
    h = np.clip(j[None, :] - hinges[:, None], 0.0, None)
    h2, h3 = h**2, h**3
    a, b, c = np.sum(h2 * h2, 1), np.sum(h2 * h3, 1), np.sum(h3 * h3, 1)
    r2, r3 = h2 @ y, h3 @ y
    det = a * c - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        c2 = np.where(det > 0, (c * r2 - b * r3) / det, np.where(a > 0, r2 / a, 0.0))
        c3 = np.where(det > 0, (a * r3 - b * r2) / det, 0.0)
    return float(y @ y) - (c2 * r2 + c3 * r3)


def dynamic_points(
    acceleration: np.ndarray, velocity: np.ndarray, magnitude: np.ndarray, moving: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Zero crossings of ``theta''`` inside ``moving``; returns ``(f_d, v)`` (N m, rad/s)."""
    a0, a1 = acceleration[:-1], acceleration[1:]
    cross = np.flatnonzero((a0 * a1 < 0) & moving[:-1] & moving[1:])
    exact = np.flatnonzero((acceleration == 0) & moving)
    w = a0[cross] / (a0[cross] - a1[cross])
    f_d = np.r_[magnitude[cross] + w * (magnitude[cross + 1] - magnitude[cross]), magnitude[exact]]
    v = np.r_[velocity[cross] + w * (velocity[cross + 1] - velocity[cross]), velocity[exact]]
    order = np.argsort(np.r_[cross + w, exact])
    return f_d[order], v[order]


def slips_and_dynamic_points(
    velocity: np.ndarray, acceleration: np.ndarray, magnitude: np.ndarray, half: int, v_stick: float, v_slip: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Slips (start, end sample indices) and the dynamic points ``(f_d, v)`` (N m, rad/s) of the
    smoothed ``velocity`` (rad/s) and ``acceleration`` (rad/s2) and the torque ``magnitude`` (N m);
    ``half`` is half the filter's window (samples), ``v_stick`` and ``v_slip`` the thresholds (rad/s)."""
    vel, n = velocity, velocity.size
    slips = detect_slips(vel, v_stick, v_slip)
    moving = vel > v_stick
    if slips.size:
        # keep half a window clear of any stick sample (the kink at onset and arrest)
        stuck = np.convolve((~moving).astype(float), np.ones(2 * half + 1), mode="same") > 0
        moving &= ~stuck
    moving[:half] = False
    moving[n - half :] = False
    f_d, v_d = dynamic_points(acceleration, vel, magnitude, moving)
    return slips, f_d, v_d
