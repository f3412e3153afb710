"""The formulas a bed profile is made of, each a pure function of SI quantities: the area of the
channel's cross-section, the azimuthal velocity of grains and the angular velocity of the rigid
rotation fitted to the plate's beads, the inertial number of the band, and the effective
friction of the bed under the plate from the trace's contact torque. Their definitions are in
:mod:`couette_dem.analysis.bed.profile`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from couette_dem.common.errors import InputDataError
from couette_dem.geometry.constants import GRAVITY, effective_radius


def annulus_area(inner_radius: float, outer_radius: float) -> float:
    """Area pi (Ro^2 - Ri^2) of the channel's cross-section, m2 (radii in m)."""
    return math.pi * (outer_radius**2 - inner_radius**2)


def azimuthal_velocity(x: ArrayLike, y: ArrayLike, vx: ArrayLike, vy: ArrayLike) -> np.ndarray:
    """Azimuthal velocity v_theta = (x vy - y vx) / r, m/s (positions m, velocities m/s)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return (x * np.asarray(vy, float) - y * np.asarray(vx, float)) / np.hypot(x, y)


def rigid_angular_velocity(x: ArrayLike, y: ArrayLike, vx: ArrayLike, vy: ArrayLike) -> float:
    """Angular velocity about z of the rigid rotation that fits the velocities best, rad/s:
    sum(x vy - y vx) / sum(x^2 + y^2) (exact for a rigid body turning about the axis)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return float(np.sum(x * np.asarray(vy, float) - y * np.asarray(vx, float)) / np.sum(x * x + y * y))


def inertial_number(shear_rate: float, diameter: float, pressure: float, density: float) -> float:
    """Inertial number I = gamma_dot d / sqrt(P / rho) (shear rate 1/s, diameter m, pressure
    Pa, density kg/m3); dimensionless."""
    return shear_rate * diameter / math.sqrt(pressure / density)


def effective_friction(
    contact_torque: ArrayLike, plate_mass: float, inner_radius: float, outer_radius: float, gravity: float = GRAVITY
) -> dict:
    """Effective friction of the bed under the plate from the trace.

    Parameters
    ----------
    contact_torque : array_like
        Torque of the grains on the plate, N m (<= 0 on average).
    plate_mass : float
        Plate mass M, kg.
    inner_radius, outer_radius : float
        Channel radii Ri, Ro, m.
    gravity : float
        m/s2.

    Returns
    -------
    dict
        ``mu_eff`` = |mean torque| / (M g r_eff) and its block standard error ``mu_eff_se``
        (10 blocks; None under 20 samples), ``r_eff`` (m), ``mean_torque`` (N m, signed).
    """
    from couette_dem.stats.timeseries import block_standard_error

    tq = np.asarray(contact_torque, float)
    tq = tq[np.isfinite(tq)]
    if tq.size == 0:
        raise InputDataError("no finite contact torque samples")
    r_eff = effective_radius(inner_radius, outer_radius)
    scale = plate_mass * gravity * r_eff
    se = block_standard_error(tq) / scale if tq.size >= 20 else None
    return {"mu_eff": abs(float(tq.mean())) / scale, "mu_eff_se": se, "r_eff": r_eff, "mean_torque": float(tq.mean())}
