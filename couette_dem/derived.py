"""Quantities derived from a scene: time step, stage lengths, counts, masses, periods.

Pure formulas of a :class:`~couette_dem.config.Scene`. Scene validation uses them, and
:func:`couette_dem.plan.make_plan` evaluates them once into the plan of a run, which is what
``couette-dem check`` prints and the deck writer renders, so the two can never disagree.
This module does not import :mod:`couette_dem.config` (which imports it).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import TYPE_CHECKING

from . import geometry

if TYPE_CHECKING:  # annotations only: config imports this module
    from .config import Grains, Scene

#: Standard gravity (m/s2), the one value used by the deck and every estimate.
GRAVITY = 9.81

#: Volume fraction assumed for the settled bed when converting ``fill_height`` to a grain count
#: (random packing of mono-disperse spheres against walls; assumption).
SETTLED_PACKING_FRACTION = 0.60

#: Effective friction of the sheared bed used only to estimate the sliding torque for the
#: spring-range guard (glass beads, tan ~22 degrees; assumption).
EFFECTIVE_BED_FRICTION = 0.4


def rayleigh_time(grains: Grains) -> float:
    """Rayleigh time step (s) of the grains: pi r sqrt(rho/G) / (0.1631 nu + 0.8766)."""
    shear_modulus = grains.youngs_modulus / (2 * (1 + grains.poisson_ratio))
    r = grains.diameter / 2
    return math.pi * r * math.sqrt(grains.density / shear_modulus) / (0.1631 * grains.poisson_ratio + 0.8766)


#: Time steps per spring period when there are no grains (no contacts limit the step): the
#: velocity-Verlet oscillator then keeps its period to ~1e-7 and its amplitude to ~1e-6.
STEPS_PER_SPRING_PERIOD = 2000


def base_timestep(scene: Scene) -> float:
    """Time step asked for (s): the explicit one, else a fraction of the Rayleigh time of the
    grains, else (no grains) a 2000th of the spring period."""
    n = scene.numerics
    if n.timestep is not None:
        return n.timestep
    if scene.cell.fill_height <= 0:
        return spring_period(scene) / STEPS_PER_SPRING_PERIOD
    return n.timestep_fraction * rayleigh_time(scene.grains)


def timestep(scene: Scene) -> float:
    """Time step (s): :func:`base_timestep` rounded *down* so that a whole number of steps makes
    one sample interval 1/sample_rate."""
    base = base_timestep(scene)
    interval = 1.0 / scene.run.sample_rate
    steps = max(1, math.ceil(interval / base - 1e-9))
    return interval / steps


def sample_every(scene: Scene) -> int:
    """Time steps per sample."""
    return max(1, round(1.0 / (scene.run.sample_rate * timestep(scene))))


@lru_cache(maxsize=32)
def _layer(inner: float, outer: float, clearance: float, bead: float) -> geometry.PlateLayer:
    return geometry.plate_layer(inner, outer, clearance, bead)


def plate_layer(scene: Scene) -> geometry.PlateLayer:
    """The plate's glued bead layer (:class:`geometry.PlateLayer`)."""
    c, p = scene.cell, scene.plate
    return _layer(c.inner_radius, c.outer_radius, p.radial_clearance, p.bead_diameter)


def moment_of_inertia(scene: Scene) -> float:
    """Plate moment of inertia about the axis (kg m2): given, or M (Ri^2 + Ro^2) / 2."""
    p, c = scene.plate, scene.cell
    if p.moment_of_inertia is not None:
        return p.moment_of_inertia
    return 0.5 * p.mass * (c.inner_radius**2 + c.outer_radius**2)


def inertia_bounds(scene: Scene) -> tuple[float, float]:
    """Open range (kg m2) of moments of inertia this bead layer can take at the plate's mass."""
    return geometry.inertia_bounds(plate_layer(scene), scene.plate.mass)


def spring_period(scene: Scene) -> float:
    """Period (s) of the free plate on its spring, 2 pi sqrt(I / kappa)."""
    return 2 * math.pi * math.sqrt(moment_of_inertia(scene) / scene.drive.spring_constant)


def effective_radius(scene: Scene) -> float:
    """Load-weighted radius r_eff (m) of the annulus, (2/3) (Ro^3 - Ri^3) / (Ro^2 - Ri^2): the
    torque of a uniform shear stress tau on the annulus is tau * area * r_eff, so that
    mu_eff = |torque| / (M g r_eff). 0.142 m for the paper's cell."""
    ri, ro = scene.cell.inner_radius, scene.cell.outer_radius
    return (2.0 / 3.0) * (ro**3 - ri**3) / (ro**2 - ri**2)


def expected_torque(scene: Scene) -> float:
    """Rough sliding torque (N m): mu_eff M g r_eff with mu_eff = :data:`EFFECTIVE_BED_FRICTION`."""
    return EFFECTIVE_BED_FRICTION * scene.plate.mass * GRAVITY * effective_radius(scene)


def floor_height(scene: Scene) -> float:
    """Top of the floor grains' centres plus a radius (m): 0 for a smooth floor."""
    return scene.grains.diameter if scene.cell.rough_bottom else 0.0


def n_floor_grains(scene: Scene) -> int:
    """Number of grains glued to the floor."""
    if not scene.cell.rough_bottom or scene.cell.fill_height <= 0:
        return 0
    c, g = scene.cell, scene.grains
    return len(geometry.rough_floor(c.inner_radius, c.outer_radius, g.diameter, scene.run.seed))


def n_grains(scene: Scene) -> int:
    """Number of free grains poured into the channel."""
    c, g = scene.cell, scene.grains
    return geometry.bed_grain_count(c.inner_radius, c.outer_radius, c.fill_height, g.diameter,
                                    SETTLED_PACKING_FRACTION, floor_height(scene))


def stage_steps(scene: Scene) -> dict[str, int]:
    """Time steps of each stage, in order: 'settle', 'lay', 'spinup', 'measure' (0 where skipped)."""
    dt = timestep(scene)
    every = sample_every(scene)
    r = scene.run
    grains = scene.cell.fill_height > 0
    measure = every * max(1, round(r.measure_time / (every * dt)))
    return {
        "settle": int(math.ceil(r.settle_time / dt)) if grains else 0,
        "lay": int(math.ceil(r.lay_time / dt)) if grains else 0,
        "spinup": int(round(r.spinup_time / dt)),
        "measure": int(measure),
    }


def restart_every(scene: Scene) -> int:
    """Time steps between restart files while measuring (a multiple of the sample interval)."""
    every = sample_every(scene)
    interval = scene.run.restart_interval or scene.run.measure_time / 10
    return every * max(1, round(interval / (every * timestep(scene))))
