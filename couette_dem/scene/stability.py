"""Numerical stability: what a run watches while it runs, and the measured stable time steps.

A run prints a monitor line every ``numerics.monitor_interval`` seconds of simulated time
(``liggghts_inputs/monitor.in``): the step, the number of free grains, their rms speed and the
largest overlap of any touching pair. :func:`check_sample` compares it with the run's
:class:`Limits`; the launcher stops the engine at the first sample that fails and raises
:class:`~couette_dem.common.errors.UnstableRunError`, which says what went wrong and what to change.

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
import re
from dataclasses import dataclass

#: A monitor line of the deck: step, free grains, their rms speed (m/s), largest overlap (m).
_MONITOR = re.compile(r"^COUETTE_MONITOR (\d+) (\S+) (\S+) (\S+)\s*$")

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


def stable_fraction(youngs_modulus: float) -> float:
    """Largest measured-stable step (Rayleigh times) for grains of ``youngs_modulus`` (Pa): the
    value of the stiffest measured modulus not above it (the softest's below the map)."""
    value = STABLE_FRACTIONS[0][1]
    for modulus, fraction in STABLE_FRACTIONS:
        if youngs_modulus >= modulus:
            value = fraction
    return value


@dataclass(frozen=True)
class Sample:
    """One monitor line: ``step``, free grains ``n_grains``, their ``rms_speed`` (m/s) and the
    largest pair overlap ``max_overlap`` (m, 0 when no pair touches)."""

    step: int
    n_grains: int
    rms_speed: float
    max_overlap: float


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
    """

    n_grains: int
    max_overlap: float
    max_rms_speed: float
    timestep: float


def parse_monitor(line: str) -> Sample | None:
    """The :class:`Sample` of a monitor line, or None for any other line."""
    m = _MONITOR.match(line.strip())
    if not m:
        return None
    try:
        n = float(m.group(2))
        rms = float(m.group(3))
        overlap = float(m.group(4))
    except ValueError:
        return None
    # the engine's 'reduce max' of no contacts is -1e20; nan speeds stay nan (and fail)
    return Sample(int(m.group(1)), int(round(n)), rms, max(0.0, overlap))


def speed_bound(box_height: float, edge_speed: float, gravity: float = 9.81) -> float:
    """Largest rms grain speed (m/s) accepted: SPEED_FACTOR (sqrt(2 g h) + plate edge speed)."""
    return SPEED_FACTOR * (math.sqrt(2 * gravity * max(box_height, 0.0)) + abs(edge_speed))


def check_sample(limits: Limits, sample: Sample) -> str | None:
    """Why ``sample`` shows a blow-up (one sentence), or None if it is within ``limits``."""
    t = sample.step * limits.timestep
    at = f"at step {sample.step} (t = {t:.4g} s)"
    if sample.n_grains < limits.n_grains:
        return f"{limits.n_grains - sample.n_grains} of {limits.n_grains} free grains were lost {at}"
    if not math.isfinite(sample.rms_speed) or not math.isfinite(sample.max_overlap):
        return (
            f"the grains' state is no longer finite {at} (rms speed {sample.rms_speed}, overlap {sample.max_overlap})"
        )
    if sample.max_overlap > limits.max_overlap:
        return (
            f"the largest overlap reached {sample.max_overlap:.4g} m {at}, beyond the "
            f"{limits.max_overlap:.4g} m allowed (numerics.max_overlap)"
        )
    if sample.rms_speed > limits.max_rms_speed:
        return (
            f"the grains' rms speed reached {sample.rms_speed:.4g} m/s {at}, beyond the "
            f"{limits.max_rms_speed:.4g} m/s the cell can give them (kinetic energy from nowhere)"
        )
    return None


class Watch:
    """Callable the launcher feeds every output line; remembers the worst sample seen.

    ``watch(line)`` returns the reason of a blow-up (see :func:`check_sample`) or None;
    ``hint`` says what to change, for the error message.
    ``worst_overlap`` and ``worst_speed`` are the largest values seen (m, m/s); ``samples``
    counts the monitor lines read.
    """

    def __init__(self, limits: Limits, hint: str = "") -> None:
        self.limits = limits
        self.hint = hint
        self.samples = 0
        self.worst_overlap = 0.0
        self.worst_speed = 0.0

    def __call__(self, line: str) -> str | None:
        sample = parse_monitor(line)
        if sample is None:
            return None
        self.samples += 1
        if math.isfinite(sample.max_overlap):
            self.worst_overlap = max(self.worst_overlap, sample.max_overlap)
        if math.isfinite(sample.rms_speed):
            self.worst_speed = max(self.worst_speed, sample.rms_speed)
        return check_sample(self.limits, sample)

    def summary(self) -> dict:
        """``samples`` (monitor lines read), the largest ``max_overlap`` (m) and
        ``max_rms_speed`` (m/s) seen, and the limits ``overlap_limit`` (m), ``speed_limit`` (m/s)."""
        return {
            "samples": self.samples,
            "max_overlap": self.worst_overlap,
            "max_rms_speed": self.worst_speed,
            "overlap_limit": self.limits.max_overlap,
            "speed_limit": self.limits.max_rms_speed,
        }
