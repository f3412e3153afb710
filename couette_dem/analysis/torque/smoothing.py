"""Derivatives of a sampled plate angle by a cubic Savitzky-Golay filter, and their noise.

``theta'`` and ``theta''`` come from a least-squares cubic over a sliding window of ``window``
samples (uniform sampling required). The default window is the odd number of samples closest
to a tenth of the plate's natural period ``2 pi sqrt(I/kappa)`` (at least 7): that loses less
than 1 % of the amplitude of ``theta''`` at the natural frequency, while white angle noise
``eps`` reaches the derivatives multiplied by the filter's noise gains (:func:`noise_gains`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from couette_dem.common.errors import ConfigError, InputDataError

POLYORDER = 3
MIN_WINDOW = 7
MAX_WINDOW = 1001


def default_window(dt: float, inertia: float, spring_constant: float) -> int:
    """Odd window (samples) nearest a tenth of the natural period 2 pi sqrt(I/kappa); >= 7.

    Parameters
    ----------
    dt : float
        Sampling interval, s.
    inertia : float
        Plate moment of inertia, kg m2.
    spring_constant : float
        Spring constant, N m/rad.
    """
    period = 2.0 * math.pi * math.sqrt(inertia / spring_constant)
    n = int(round(0.1 * period / dt))
    n += 1 - n % 2
    return int(min(max(n, MIN_WINDOW), MAX_WINDOW))


def savgol_derivatives(theta: np.ndarray, dt: float, window: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed angle, velocity and acceleration by a cubic Savitzky-Golay filter.

    Parameters
    ----------
    theta : numpy.ndarray
        Plate angle, rad, uniformly sampled.
    dt : float
        Sampling interval, s.
    window : int
        Odd window length, samples.

    Returns
    -------
    tuple of numpy.ndarray
        ``theta`` (rad), ``theta'`` (rad/s), ``theta''`` (rad/s2).
    """
    kw = dict(window_length=window, polyorder=POLYORDER, delta=dt, mode="interp")
    return (
        signal.savgol_filter(theta, deriv=0, **kw),
        signal.savgol_filter(theta, deriv=1, **kw),
        signal.savgol_filter(theta, deriv=2, **kw),
    )


def noise_gains(window: int, dt: float) -> tuple[float, float]:
    """White-noise gains of the filter: (velocity, acceleration) noise per rad of angle noise.

    Returns ``||c1|| / dt`` (1/s) and ``||c2|| / dt**2`` (1/s2).
    """
    c1 = signal.savgol_coeffs(window, POLYORDER, deriv=1, use="dot")
    c2 = signal.savgol_coeffs(window, POLYORDER, deriv=2, use="dot")
    return float(np.linalg.norm(c1) / dt), float(np.linalg.norm(c2) / dt**2)


def estimate_angle_noise(theta: np.ndarray, theta_smooth: np.ndarray, window: int) -> float:
    """White angle noise (rad) from the residual of the smoothing, robust to slip edges.

    For white noise of std ``eps`` the residual has variance ``eps**2 (1 - c0)``, c0 being the
    central smoothing coefficient; the spread is the normalised median absolute deviation.
    """
    c0 = signal.savgol_coeffs(window, POLYORDER, deriv=0, use="dot")[window // 2]
    res = theta - theta_smooth
    mad = np.median(np.abs(res - np.median(res)))
    return float(1.4826 * mad / math.sqrt(1.0 - c0))


def check_series(time, **columns) -> tuple[dict, float]:
    """Validate equal-length finite 1-D arrays with strictly increasing, uniform ``time``.

    Returns the arrays as float64 and the sampling interval (s). Uniform means every interval
    within 5 % of the mean one (Savitzky-Golay assumes a uniform grid).
    """
    time = np.asarray(time, dtype=np.float64)
    out = {}
    for name, arr in {"time": time, **columns}.items():
        arr = np.asarray(arr, dtype=np.float64)
        if arr.ndim != 1 or arr.size != time.size:
            raise InputDataError(f"column {name!r} has shape {arr.shape}, expected ({time.size},)")
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise InputDataError(f"column {name!r}: {bad.size} NaN or infinite values (first at sample {bad[0]})")
        out[name] = arr
    if time.size < 3 * MIN_WINDOW:
        raise InputDataError(f"too few samples: {time.size}, at least {3 * MIN_WINDOW} needed")
    steps = np.diff(time)
    back = np.flatnonzero(steps <= 0)
    if back.size:
        i = back[0] + 1
        raise InputDataError(
            f"column 'time' is not strictly increasing at sample {i} ({float(time[i - 1])} s then {float(time[i])} s)"
        )
    dt = float(np.mean(steps))
    off = np.flatnonzero(np.abs(steps - dt) > 0.05 * dt)
    if off.size:
        i = off[0] + 1
        raise InputDataError(
            f"column 'time' is not uniformly sampled: interval {float(steps[off[0]]):.6g} s at "
            f"sample {i}, mean {dt:.6g} s (resample to a uniform grid first)"
        )
    return out, dt


def check_positive(name: str, value, allow_zero: bool = False) -> float:
    """``value`` as a float, checked finite and > 0 (>= 0 with ``allow_zero``); ``name`` is the
    field named by the :class:`~couette_dem.common.errors.ConfigError` otherwise."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, value, "must be a number") from None
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise ConfigError(name, value, "must be >= 0" if allow_zero else "must be > 0")
    return value


@dataclass(frozen=True)
class Derivatives:
    """Smoothed derivatives of the plate angle and the noise they carry."""

    velocity: np.ndarray  # rad/s
    acceleration: np.ndarray  # rad/s2
    window: int  # samples
    dt: float  # s
    angle_noise: float  # rad
    velocity_noise: float  # rad/s
    acceleration_gain: float  # 1/s2 per rad of angle noise

    @property
    def half(self) -> int:
        return self.window // 2

    @property
    def inner(self) -> slice:
        """The samples away from the filter's edges."""
        return slice(self.half, self.velocity.size - self.half)

    def report(self, inertia: float) -> dict:
        return {
            "method": "savitzky-golay",
            "polyorder": POLYORDER,
            "window_samples": self.window,
            "window_s": self.window * self.dt,
            "angle_noise": self.angle_noise,
            "velocity_noise": self.velocity_noise,
            "torque_noise": inertia * self.angle_noise * self.acceleration_gain,
        }


def plate_derivatives(
    theta: np.ndarray, dt: float, window: int | None, angle_noise: float | None, inertia: float, kappa: float
) -> Derivatives:
    """The smoothed velocity and acceleration of ``theta`` (rad, sampled every ``dt`` s), the
    window (samples; default :func:`default_window` of ``inertia`` kg m2 and ``kappa`` N m/rad)
    and the noise they carry (``angle_noise`` rad, default estimated from the data)."""
    n = theta.size
    if window is None:
        window = default_window(dt, inertia, kappa)
        if window > n // 3:
            raise InputDataError(
                f"too few samples: {n}, the default {window}-sample derivative window (a tenth "
                f"of the natural period 2 pi sqrt(I/kappa)) needs at least {3 * window}"
            )
    window = int(window)
    if window < MIN_WINDOW or window % 2 == 0 or window > n // 3:
        raise ConfigError("window", window, f"must be an odd number of samples in [{MIN_WINDOW}, {n // 3}]")
    smooth, vel, acc = savgol_derivatives(theta, dt, window)
    if angle_noise is None:
        angle_noise = estimate_angle_noise(theta, smooth, window)
    angle_noise = check_positive("angle_noise", angle_noise, allow_zero=True)
    gain_v, gain_a = noise_gains(window, dt)
    return Derivatives(vel, acc, window, dt, angle_noise, angle_noise * gain_v, gain_a)
