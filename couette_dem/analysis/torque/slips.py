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
    the stick), the last sample whose angle stays within ``3 angle_noise`` of the stick line
    (``theta(a)`` plus the creep at the smoothed velocity of ``a``); the sub-sample onset time
    comes from the take-off ``theta - line = (a_s / 2)(t - t_on)^2`` of the next samples
    (:func:`_takeoff_time`), and ``f_s = kappa (deflection(k) + (omega0 - creep)(t_on - t_k))``.
    On an exact spring-block trace the bias is under 1e-4 of f_s at every omega0 from 1e-3 to
    0.3 rad/s (tests/test_analysis.py); taking the largest ``|f_r|`` before the smoothed slip,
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
        ``f_s`` (N m) and the index of the last stick sample before each onset.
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
        excess = theta[a:stop_search] - theta[a] - creep * dt * (idx - a)
        threshold = 3.0 * angle_noise + 1e-9
        moved = np.flatnonzero(excess > threshold)
        k = a + max(int(moved[0]) - 1, 0) if moved.size else stop
        t_on = _takeoff_time(excess, moved, threshold) if moved.size else float(k - a)
        t_on = min(max(t_on, float(k - a)), float(k - a + 1))
        values.append(spring_constant * (deflection[k] + (drive_omega - creep) * dt * (t_on - (k - a))))
        where.append(k)
        prev_end = end
    return np.asarray(values, dtype=float), np.asarray(where, dtype=int)


def _takeoff_time(excess: np.ndarray, moved: np.ndarray, threshold: float, points: int = 4) -> float:
    """Onset (in samples from the start of ``excess``) of a take-off ``excess = c (t - t_on)^2``:
    the root of a straight line fitted to ``sqrt(excess)`` over the first ``points`` samples
    above ``threshold`` (a constant acceleration; over a few ms of a slip it nearly is)."""
    first = int(moved[0])
    j = np.arange(first, min(first + points, excess.size))
    j = j[excess[j] > threshold]
    if j.size < 2:
        return float(first - 1)
    y = np.sqrt(excess[j])
    slope, intercept = np.polyfit(j.astype(float), y, 1)
    return float(-intercept / slope) if slope > 0 else float(first - 1)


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
