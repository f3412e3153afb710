"""Reference checks of the engine's output: the torsional oscillator and eq. 1.

With no grains the plate on its spring is a torsional oscillator: started from rest while the
motor turns at omega0, its deflection is (omega0 / w) sin(w t), w = sqrt(kappa / I).
:func:`oscillator_figures` measures its period and amplitude from a trace. With grains, eq. 1
of Dalton et al. (:func:`eq1_reaction_torque`) must agree with the directly summed contact
torque. The engine tests and ``scripts/engine_checks.py`` both use these functions.
"""

from __future__ import annotations

import itertools
import math

import numpy as np


def zero_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times (units of ``t``) where ``y`` changes sign, linearly interpolated."""
    s = np.signbit(y)
    i = np.nonzero(s[1:] != s[:-1])[0]
    return t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])


def oscillator_figures(
    time: np.ndarray, deflection: np.ndarray, inertia: float, spring_constant: float, drive_omega: float
) -> dict:
    """Period and amplitude of a grainless plate's deflection against the analytic oscillator.

    Parameters
    ----------
    time : numpy.ndarray
        Time since the motor started, s (the plate at rest at t = 0).
    deflection : numpy.ndarray
        Spring deflection, rad.
    inertia : float
        Plate moment of inertia, kg m2.
    spring_constant : float
        kappa, N m/rad.
    drive_omega : float
        omega0, rad/s.

    Returns
    -------
    dict
        ``period`` (s, twice the mean interval between zero crossings), ``period_expected``
        (2 pi sqrt(I/kappa), s), ``period_relative_error``, ``half_periods`` (counted),
        ``amplitudes`` (rad, the largest |deflection| of each half period),
        ``amplitude_drift`` (the last half period's amplitude over the first one's, minus 1;
        for five periods the tenth over the first), ``amplitude_vs_analytic`` (the first
        amplitude over omega0 sqrt(I/kappa), minus 1).
    """
    t, d = np.asarray(time, float), np.asarray(deflection, float)
    expected = 2 * math.pi * math.sqrt(inertia / spring_constant)
    zc = zero_crossings(t, d)
    edges = np.concatenate([[0.0], zc])  # the oscillation starts from rest at t = 0
    amps = [float(np.max(np.abs(d[(t >= a) & (t < b)]))) for a, b in itertools.pairwise(edges)]
    period = 2 * float(np.mean(np.diff(zc))) if zc.size > 1 else math.nan
    last = min(len(amps), 10) - 1
    return {
        "period": period,
        "period_expected": expected,
        "period_relative_error": period / expected - 1,
        "half_periods": len(amps),
        "amplitudes": amps,
        "amplitude_drift": amps[last] / amps[0] - 1 if amps else math.nan,
        "amplitude_vs_analytic": (
            amps[0] / (drive_omega * math.sqrt(inertia / spring_constant)) - 1 if amps else math.nan
        ),
    }


def eq1_reaction_torque(trace) -> np.ndarray:
    """Eq. 1, f_r = I theta'' + kappa (theta - omega0 t) (N m), with theta'' the numerical
    derivative of the trace's sampled angular velocity (a second route to the contact torque)."""
    a = trace.attrs
    acc = np.gradient(trace["omega"], trace["time"])
    return a["moment_of_inertia"] * acc + a["spring_constant"] * (trace["theta"] - a["drive_omega"] * trace["time"])
