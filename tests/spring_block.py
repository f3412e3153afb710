"""Exact spring-block traces with a chosen onset and arrest torque for every slip.

While the plate sticks it creeps at a constant rate ``creep`` (0: a pure stick), so the spring
deflection ``omega0 t - theta`` rises at ``omega0 - creep``; the slip starts where
``kappa * deflection`` reaches the slip's onset torque ``f_s``. During the slip the medium
resists with a constant kinetic torque ``f_k = (f_s + f_arrest) / 2``, and
``u = omega0 t - theta - f_k / kappa`` obeys ``u'' = -(kappa / I) u``: a piece of a harmonic
oscillation from ``u = (f_s - f_k) / kappa``, ``u' = omega0 - creep``, which ends where the
plate's velocity is back at the creep rate. Both ends have the same ``u'``, so the oscillation
is symmetric and the deflection at arrest is exactly ``(2 f_k - f_s) / kappa = f_arrest /
kappa``; the truth returned is evaluated from the closed form all the same (no integrator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: plate and drive of the synthetic experiment (inertia kg m2, kappa N m/rad, omega0 rad/s)
PLATE = dict(inertia=0.03, spring_constant=2.0, drive_omega=0.03)


@dataclass(frozen=True)
class Truth:
    """The exact slips of a trace, one entry per slip (SI units)."""

    onset_time: np.ndarray  # s
    onset_torque: np.ndarray  # N m
    arrest_time: np.ndarray  # s
    arrest_torque: np.ndarray  # N m
    slip_angle: np.ndarray  # rad
    duration: np.ndarray  # s
    peak_velocity: np.ndarray  # rad/s
    creep_angle: np.ndarray  # rad, NaN for the first slip


def spring_block_slips(
    onset,
    arrest,
    *,
    inertia=0.03,
    kappa=2.0,
    omega0=0.03,
    creep=0.0,
    rate=1000.0,
    noise=1e-4,
    seed=0,
    lead=1.0,
    tail=1.5,
):
    """Time (s), noisy theta (rad) and the :class:`Truth` of a trace whose slip ``i`` starts at
    torque ``onset[i]`` and arrests at ``arrest[i]`` (N m; ``arrest[i] < onset[i]`` and
    ``arrest[i] < onset[i + 1]``). The trace sticks ``lead`` s before the first slip and ``tail``
    s after the last arrest; ``noise`` is the white angle noise (rad)."""
    onset, arrest = np.asarray(onset, float), np.asarray(arrest, float)
    w = math.sqrt(kappa / inertia)
    v_rel = omega0 - creep  # rate of the deflection while stuck, rad/s
    f_k = 0.5 * (onset + arrest)
    u0 = (onset - f_k) / kappa
    alpha = np.arctan2(u0 * w, v_rel)
    duration = (2.0 * math.pi - 2.0 * alpha) / w
    u_end = u0 * np.cos(w * duration) + v_rel / w * np.sin(w * duration)
    arrest_exact = kappa * (u_end + f_k / kappa)
    t_on, t_arr = np.empty(onset.size), np.empty(onset.size)
    t_on[0] = lead
    for i in range(onset.size):
        t_arr[i] = t_on[i] + duration[i]
        if i + 1 < onset.size:
            t_on[i + 1] = t_arr[i] + (onset[i + 1] - arrest_exact[i]) / kappa / v_rel
    # the angle at each onset and arrest (deflection = omega0 t - theta)
    theta_on = omega0 * t_on - onset / kappa
    theta_arr = omega0 * t_arr - arrest_exact / kappa
    t = np.arange(0.0, t_arr[-1] + tail, 1.0 / rate)
    theta = creep * t + theta_on[0] - creep * t_on[0]  # the lead's stick
    for i in range(onset.size):
        s = t - t_on[i]
        slipping = (s >= 0) & (t < t_arr[i])
        u = u0[i] * np.cos(w * s) + v_rel / w * np.sin(w * s)
        theta = np.where(slipping, omega0 * t - (u + f_k[i] / kappa), theta)
        stick = t >= t_arr[i]
        theta = np.where(stick, theta_arr[i] + creep * (t - t_arr[i]), theta)
    creep_angle = np.r_[math.nan, creep * (t_on[1:] - t_arr[:-1])]
    truth = Truth(
        onset_time=t_on,
        onset_torque=onset,
        arrest_time=t_arr,
        arrest_torque=arrest_exact,
        slip_angle=theta_arr - theta_on,
        duration=duration,
        peak_velocity=omega0 + np.hypot(u0 * w, v_rel),
        creep_angle=creep_angle,
    )
    noisy = theta + np.random.default_rng(seed).normal(0.0, noise, t.size)
    return t, noisy, truth


def paper_like(n_slips=25, seed=0):
    """Variable onset torques (0.45 N m plus a log-normal of median 0.15 N m, sigma 0.5) over a
    tight arrest floor (0.40 +- 0.002 N m): the sawtooth that gives |f_r| a right skew."""
    rng = np.random.default_rng(seed)
    arrest = 0.40 + rng.normal(0.0, 0.002, n_slips)
    onset = 0.45 + rng.lognormal(math.log(0.15), 0.5, n_slips)
    return onset, arrest


def tight_ceiling(n_slips=25, seed=0):
    """A tight ceiling (0.70 +- 0.002 N m) over drops of 0.03 N m plus an exponential of mean
    0.06 N m: the sawtooth that gives |f_r| a left skew."""
    rng = np.random.default_rng(seed)
    onset = 0.70 + rng.normal(0.0, 0.002, n_slips)
    arrest = onset - (0.03 + rng.exponential(0.06, n_slips))
    return onset, arrest
