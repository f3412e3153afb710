"""Quantities derived from a scene: its grains, plate, floor, pour and box; counts, masses,
periods, torques.

Pure formulas of a :class:`~couette_dem.scene.sections.Scene` (its time step and the stages in
steps are :mod:`couette_dem.scene.time_steps`').
:func:`couette_dem.scene.plan.make_plan` evaluates them once into the plan of a run, checks
them there (:mod:`couette_dem.scene.checks`), and the plan is what ``couette-dem check``
prints, the deck writer renders and the bed preparation reads, so that they can never disagree.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from couette_dem import geometry
from couette_dem.common.errors import ConfigError
from couette_dem.geometry import constants as geometry_constants
from couette_dem.geometry.constants import GRAVITY
from couette_dem.scene.apparatus import Grains
from couette_dem.scene.sections import Scene

#: Volume fraction assumed for the settled bed when converting ``fill_height`` to a grain count
#: (random packing of mono-disperse spheres against walls; assumption).
SETTLED_PACKING_FRACTION = 0.60

#: Effective friction of the sheared bed used only to estimate the sliding torque for the
#: spring-range guard (glass beads, tan ~22 degrees; assumption).
EFFECTIVE_BED_FRICTION = 0.4


def bed_seed(scene: Scene) -> int:
    """The seed of the bed's random placements: ``run.seed + prepare.seed_offset``."""
    return scene.run.seed + scene.prepare.seed_offset


def smallest_grain(grains: Grains) -> float:
    """Diameter of the smallest grain, m: d (1 - p)."""
    return grains.diameter * (1.0 - grains.polydispersity)


#: Filled coverage of the random plate layer (see :func:`geometry.layer_coverage`), used only to
#: estimate the beads' count, hence the load per bead, before the layer is built.
FILLED_PLATE_COVERAGE = 0.58

#: Contact force of :func:`passage_margin`, in units of the plate's weight per bead: the strong
#: chains under the plate carry several times the mean load (exponential tail of the loads).
PASSAGE_FORCE_FACTOR = 10.0


def hertz_overlap(force: float, grains: Grains, radius_a: float, radius_b: float) -> float:
    """Overlap (m) of a Hertz contact between two spheres of the grains' material carrying
    ``force`` (N): delta = (3 F / (4 E* sqrt(R*)))^(2/3), E* = E / (2 (1 - nu^2)),
    R* = a b / (a + b)."""
    e_star = grains.youngs_modulus / (2 * (1 - grains.poisson_ratio**2))
    r_star = radius_a * radius_b / (radius_a + radius_b)
    return (3 * force / (4 * e_star * math.sqrt(r_star))) ** (2.0 / 3.0)


def layer_beads(inner: float, outer: float, diameter: float) -> float:
    """Estimated count of beads of ``diameter`` (m) in a random layer between radii ``inner``
    and ``outer`` (m), at :data:`FILLED_PLATE_COVERAGE` (the plate's, and the rough floor's):
    the band's area over a bead's disc, as ratios, so that absurd sizes give inf, not an error."""
    a = diameter / 2
    out, into = (outer - a) / a, max(inner + a, 0.0) / a
    return FILLED_PLATE_COVERAGE * max(out * out - into * into, 0.0)


def grain_estimate(scene: Scene) -> float:
    """:func:`n_grains` as a float computed from ratios (inf for absurd sizes, never an error):
    6 phi (Ro^2 - Ri^2) h / (d^3 (1 + p^2)) over the bed's height h above the floor."""
    c, g = scene.cell, scene.grains
    if c.fill_height <= 0:
        return 0.0
    out, into = c.outer_radius / g.diameter, c.inner_radius / g.diameter
    height = max(c.fill_height - floor_height(scene), 0.0) / g.diameter
    return 6 * SETTLED_PACKING_FRACTION * (out * out - into * into) * height / (1 + g.polydispersity**2)


def rim_margin(scene: Scene) -> float:
    """Safety margin of the random plate layer's rims (fraction of the contact distance a + R):
    ``plate.rim_margin``, else twice the Hertz overlap of a grain-bead contact carrying
    :data:`PASSAGE_FORCE_FACTOR` times the plate's weight per bead, over a + R (a grain wedged
    between a rim bead and the wall overlaps both), and at least ``plate.passage_margin``.
    0.089 for the demo (E = 10 MPa); for glass, ``passage_margin``."""
    p, c = scene.plate, scene.cell
    if p.rim_margin is not None:
        return p.rim_margin
    a, big_r = p.bead_diameter / 2, smallest_grain(scene.grains) / 2
    band = math.pi * ((c.outer_radius - p.radial_clearance - a) ** 2 - (c.inner_radius + p.radial_clearance + a) ** 2)
    beads = max(1.0, FILLED_PLATE_COVERAGE * band / (math.pi * a * a))
    force = PASSAGE_FORCE_FACTOR * p.mass * GRAVITY / beads
    margin = 2 * hertz_overlap(force, scene.grains, a, big_r) / (a + big_r)
    return min(max(p.passage_margin, margin), 0.49)


@lru_cache(maxsize=32)
def _layer(
    inner: float,
    outer: float,
    clearance: float,
    bead: float,
    arrangement: str,
    coverage: float,
    seed: int,
    grain: float,
    margin: float,
    rim: float,
) -> geometry.PlateLayer:
    if arrangement == "rings":
        return geometry.plate_layer(inner, outer, clearance, bead)
    return geometry.random_plate_layer(
        inner, outer, clearance, bead, coverage=coverage, seed=seed, grain_diameter=grain, margin=margin, rim_margin=rim
    )


def plate_layer(scene: Scene) -> geometry.PlateLayer:
    """The plate's glued bead layer (:class:`geometry.PlateLayer`), computed once per geometry.

    Raises
    ------
    ConfigError
        When the layer cannot be built; a clearance the rims cannot close names the rim
        margin and the plate's load that set it.
    """
    p = scene.plate
    try:
        return _plate_layer(scene)
    except ConfigError as err:  # the geometry names the field; a clearance also its cause
        if err.field != "plate.radial_clearance":
            raise
        hint = (
            f"at the rim margin {rim_margin(scene):.3g}, which grows with the plate's load (plate.mass = "
            f"{p.mass:g} kg) and the grains' softness (grains.youngs_modulus): lower plate.radial_clearance "
            "or plate.mass"
        )
        raise ConfigError(err.field, err.value, err.allowed, hint) from None
    except ValueError as err:  # a layer that does not fit, or a band of no area
        raise ConfigError("plate.radial_clearance", p.radial_clearance, str(err)) from None


def _plate_layer(scene: Scene) -> geometry.PlateLayer:
    c, p = scene.cell, scene.plate
    return _layer(
        c.inner_radius,
        c.outer_radius,
        p.radial_clearance,
        p.bead_diameter,
        p.arrangement,
        p.coverage,
        bed_seed(scene),
        smallest_grain(scene.grains),
        p.passage_margin,
        rim_margin(scene),
    )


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
    """Load-weighted radius r_eff (m) of the scene's annulus
    (:func:`couette_dem.geometry.constants.effective_radius`)."""
    return geometry_constants.effective_radius(scene.cell.inner_radius, scene.cell.outer_radius)


def expected_torque(scene: Scene) -> float:
    """Rough sliding torque (N m): mu_eff M g r_eff with mu_eff = :data:`EFFECTIVE_BED_FRICTION`."""
    return EFFECTIVE_BED_FRICTION * scene.plate.mass * GRAVITY * effective_radius(scene)


def preload_angle(scene: Scene) -> float:
    """Spring deflection (rad) when the motor starts: ``drive.preload`` x :func:`expected_torque`
    / kappa (0 without grains, where there is no sliding torque)."""
    if scene.cell.fill_height <= 0:
        return 0.0
    return scene.drive.preload * expected_torque(scene) / scene.drive.spring_constant


def floor_height(scene: Scene) -> float:
    """Top of the floor grains' centres plus a radius (m): 0 for a smooth floor."""
    return scene.grains.diameter if scene.cell.rough_bottom else 0.0


@lru_cache(maxsize=32)
def _floor(inner: float, outer: float, diameter: float, seed: int, grain: float) -> np.ndarray:
    floor = geometry.random_rough_floor(inner, outer, diameter, seed, grain_diameter=grain)
    floor.setflags(write=False)
    return floor


def rough_floor(scene: Scene) -> np.ndarray:
    """Centres (m) of the grains glued to the floor at random, shape (n, 3); none without a rough
    bottom or without grains."""
    c, g = scene.cell, scene.grains
    if not c.rough_bottom or c.fill_height <= 0:
        return np.zeros((0, 3))
    return _floor(c.inner_radius, c.outer_radius, g.diameter, bed_seed(scene), smallest_grain(g))


def n_floor_grains(scene: Scene) -> int:
    """Number of grains glued to the floor."""
    return len(rough_floor(scene))


def pour(scene: Scene, diameters: np.ndarray) -> tuple[np.ndarray, float]:
    """The random loose pour of grains of these ``diameters`` into the scene's channel
    (:func:`geometry.random_pour_positions`, seeded by :func:`bed_seed`): (centres in m, shape
    (n, 3); top of the pour's column in m). Read through
    :attr:`couette_dem.scene.plan.Plan.grains`, which pours once."""
    c = scene.cell
    if not len(diameters):
        return np.zeros((0, 3)), 0.0
    return geometry.random_pour_positions(
        c.inner_radius, c.outer_radius, len(diameters), diameters, bed_seed(scene), floor_height(scene)
    )


def pour_top(scene: Scene, diameters: np.ndarray) -> float:
    """Top (m) of the pour's column, as :func:`pour` returns it, without pouring."""
    c = scene.cell
    return geometry.random_pour_height(c.inner_radius, c.outer_radius, diameters, floor_height=floor_height(scene))


def plate_height(scene: Scene, top: float) -> float:
    """Height (m) of the plate's bead centres in the data file: a grain above the loose pour's
    ``top`` (m)."""
    return top + scene.grains.diameter + scene.plate.bead_diameter / 2


def n_grains(scene: Scene) -> int:
    """Number of free grains poured into the channel: the bed to ``fill_height`` at
    :data:`SETTLED_PACKING_FRACTION`, above the rough floor if there is one."""
    c, g = scene.cell, scene.grains
    return geometry.polydisperse_grain_count(
        c.inner_radius,
        c.outer_radius,
        c.fill_height,
        g.diameter,
        SETTLED_PACKING_FRACTION,
        polydispersity=g.polydispersity,
        floor_height=floor_height(scene),
    )


def frozen_height(scene: Scene) -> float:
    """Height (m) above the floor below which grain centres are frozen when measuring
    (``cell.frozen_below`` grain diameters); 0: nothing frozen."""
    below = scene.cell.frozen_below
    return below * scene.grains.diameter if below and scene.cell.fill_height > 0 else 0.0


def n_frozen_grains(scene: Scene) -> int:
    """Expected number of free grains below :func:`frozen_height`: the bed from the floor to that
    height at :data:`SETTLED_PACKING_FRACTION` (an estimate; the measuring run prints the count
    of its settled bed), at most :func:`n_grains`."""
    height = frozen_height(scene)
    if height <= floor_height(scene):
        return 0
    c, g = scene.cell, scene.grains
    below = geometry.polydisperse_grain_count(
        c.inner_radius,
        c.outer_radius,
        height,
        g.diameter,
        SETTLED_PACKING_FRACTION,
        polydispersity=g.polydispersity,
        floor_height=floor_height(scene),
    )
    return min(below, n_grains(scene))


def settle_speed(scene: Scene) -> float:
    """rms grain speed (m/s) below which the poured bed counts as settled: ``prepare.settle_speed``,
    or 0.01 sqrt(g d)."""
    given = scene.prepare.settle_speed
    return given if given is not None else 0.01 * math.sqrt(GRAVITY * scene.grains.diameter)


def lay_speed(scene: Scene) -> float:
    """Terminal speed (m/s) of the plate sinking onto the bed when laid: 0.2 sqrt(g d), a
    seventh of its free fall from one grain diameter."""
    return 0.2 * math.sqrt(GRAVITY * scene.grains.diameter)


def ghost_damping_error(grain_mass: float, plate_mass: float, bead_masses: np.ndarray) -> float:
    """Relative error of the damping of plate-grain contacts across MPI rank boundaries.

    LIGGGHTS 3.8's pair_gran sends the rigid body's mass of ghost atoms as an int: the body
    mass M is truncated to floor(M), and where that is 0 (M < 1 kg) the bead's own mass is
    used. Damping scales as sqrt(m_eff), m_eff = m_g m / (m_g + m): this returns
    1 - sqrt(m_eff(truncated) / m_eff(M)) for the lightest bead (dimensionless).

    Parameters
    ----------
    grain_mass : float
        Mean mass m_g of a grain, kg.
    plate_mass : float
        Mass M of the plate, kg.
    bead_masses : numpy.ndarray
        Mass of each plate bead, kg.
    """
    truncated = float(math.floor(plate_mass))
    if truncated < 1:
        truncated = float(bead_masses.min())

    def m_eff(m: float) -> float:
        return grain_mass * m / (grain_mass + m)

    return 1.0 - math.sqrt(m_eff(truncated) / m_eff(plate_mass))


def simulation_box(scene: Scene, plate_z: float) -> tuple:
    """The simulation box (m), xlo, xhi, ylo, yhi, zlo, zhi: the channel with a margin, up to well
    above the plate's starting height ``plate_z`` (m)."""
    c, g, p = scene.cell, scene.grains, scene.plate
    margin = 2 * max(g.diameter * (1 + g.polydispersity), p.bead_diameter)
    return (
        -c.outer_radius - margin,
        c.outer_radius + margin,
        -c.outer_radius - margin,
        c.outer_radius + margin,
        -margin,
        plate_z + max(0.5 * plate_z, 20 * g.diameter),
    )
