"""Numerical stability of a scene: the limits a run is watched against, and the measured stable
time steps.

A run prints a monitor line every ``numerics.monitor_interval`` seconds of simulated time
(``liggghts_inputs/monitor.in``): the step, the number of free grains, their rms speed and the
largest overlap of any touching pair. :func:`couette_dem.engine.watch.check_sample` compares it
with the run's :class:`Limits` (the plan's ``limits``); the launcher stops the engine at the
first sample that fails and raises :class:`~couette_dem.common.errors.UnstableRunError`, which
says what went wrong and what to change.

The three signs of a blow-up, each with its stated bound:

- **lost grains**: fewer free grains than the run started with (the engine also stops on an
  atom that leaves the box: ``thermo_modify lost error``);
- **largest overlap** beyond ``numerics.max_overlap`` x the smallest grain's diameter: Hertz
  contacts are resolved only while overlaps are small, and an unstable step grows them first;
- **kinetic energy** beyond what the cell can give its grains: an rms speed above
  :data:`SPEED_FACTOR` x (free fall over the box's height plus the plate's edge speed). The
  pour, the landing plate and the drive can give no more; only a numerical instability can.

This module imports no other of the package (the config imports it for the stable region).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Factor of the kinetic-energy bound, on the speed a grain could gain from the cell.
SPEED_FACTOR = 3.0

#: Default largest overlap accepted, in smallest-grain diameters (``numerics.max_overlap``): the
#: demo's stable runs reach 8 % (its strongest chains, E = 10 MPa); a blow-up passes 20 % within
#: a few steps.
MAX_OVERLAP = 0.2

#: Largest time step, in Rayleigh times, found stable at each Young's modulus (Pa) by
#: ``couette-dem bench stability`` on this project's VM (README, "Numerical stability"): the
#: tiny bed poured and its plate landed, watched every 5 steps; the next step tried (0.2 more)
#: blew up. Stiffer grains tolerate larger fractions (their contacts last longer in Rayleigh
#: times). The scene check refuses larger steps unless ``numerics.allow_unmeasured_timestep``.
STABLE_FRACTIONS = ((3e6, 0.8), (1e7, 1.0), (1e8, 1.2), (1e9, 1.7))


#: Largest step, in Hertz contact times at the plate's edge speed (:func:`hertz_time`), that the
#: plan accepts. The measured stable steps of :data:`STABLE_FRACTIONS` resolve the stability
#: bench's pour impacts (a fall of ~2 cm, 0.6 m/s) at 0.34-0.40 Hertz times, and its drive's edge
#: (1 cm/s) at 0.15-0.18; a drive whose edge hits a grain harder than those impacts, at more than
#: 0.3 Hertz times per step (edge speeds of order 0.5 m/s), is outside what was measured.
#: (``fix check/timestep/gran``'s manual example warns at 0.1.)
MAX_HERTZ_FRACTION = 0.3


def hertz_time(diameter: float, density: float, youngs_modulus: float, poisson_ratio: float, speed: float) -> float:
    """Hertz time (s) of a grain of ``diameter`` (m) hitting one like it at ``speed`` (m/s), as
    ``fix check/timestep/gran`` estimates it: 2.87 (m_eff^2 / (r_eff Y_eff^2 v))^0.2 with
    m_eff = m / 2, r_eff = r / 2, Y_eff = E / (2 (1 - nu^2)); infinite at rest."""
    if speed <= 0:
        return math.inf
    m_eff = density * math.pi * diameter**3 / 12
    y_eff = youngs_modulus / (2 * (1 - poisson_ratio**2))
    # a product of each factor's power, so that dense or stiff grains overflow no square
    return 2.87 * m_eff**0.4 / ((diameter / 4) ** 0.2 * y_eff**0.4 * speed**0.2)


def stable_fraction(youngs_modulus: float) -> float:
    """Largest measured-stable step (Rayleigh times) for grains of ``youngs_modulus`` (Pa): the
    value of the stiffest measured modulus not above it (the softest's below the map)."""
    value = STABLE_FRACTIONS[0][1]
    for modulus, fraction in STABLE_FRACTIONS:
        if youngs_modulus >= modulus:
            value = fraction
    return value


@dataclass(frozen=True)
class Limits:
    """What a run may reach before it counts as unstable.

    Attributes
    ----------
    n_grains : int
        Free grains the run starts with.
    max_overlap : float
        Largest pair overlap accepted (m).
    max_rms_speed : float
        Largest rms speed of the free grains accepted (m/s).
    timestep : float
        The run's time step (s), to state times in messages.
    hint : str
        What to change when a run goes unstable (for the error message).
    """

    n_grains: int
    max_overlap: float
    max_rms_speed: float
    timestep: float
    hint: str = ""


def speed_bound(box_height: float, edge_speed: float, gravity: float = 9.81) -> float:
    """Largest rms grain speed (m/s) accepted: SPEED_FACTOR (sqrt(2 g h) + plate edge speed)."""
    return SPEED_FACTOR * (math.sqrt(2 * gravity * max(box_height, 0.0)) + abs(edge_speed))
