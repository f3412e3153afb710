"""The apparatus sections of a scene: the channel (``cell``), the grains, the driven top plate and
the drive; typed dataclasses, in SI units, each field with its unit, meaning, source and check
(see :mod:`couette_dem.scene.sections`).
"""

from __future__ import annotations

from dataclasses import dataclass

from couette_dem.geometry import constants as geometry_constants
from couette_dem.scene.fields import (
    FRICTION,
    NON_NEGATIVE,
    POISSON,
    POSITIVE,
    PRELOAD,
    RESTITUTION,
    ROLLING_COEFFICIENT,
    ROLLING_DAMPING,
    ROLLING_MODELS,
    _f,
)


@dataclass
class Cell:
    """The annular channel. The axis is the z axis, the floor at z = 0."""

    inner_radius: float = _f(0.10, "m", "radius of the inner channel wall", "paper (20 cm diameter)", POSITIVE)
    outer_radius: float = _f(0.18, "m", "radius of the outer channel wall", "paper (36 cm diameter)", POSITIVE)
    fill_height: float = _f(
        0.05,
        "m",
        "bed height before the plate is laid; 0 means no grains (the plate on its spring alone: the calibration case)",
        "paper ('typically 5 cm deep')",
        NON_NEGATIVE,
    )
    rough_bottom: bool = _f(
        True,
        "-",
        "glue a random layer of grains to the floor (a rough bottom), so that "
        "the bed shears in its bulk instead of sliding on the floor",
        "assumption (the paper's floor is not described; on a smooth floor a thin bed slides as a block)",
        None,
        (bool,),
    )
    walls: str = _f(
        "primitive",
        "-",
        "channel walls as analytic cylinders ('primitive') or as triangle meshes written with meshio ('mesh')",
        "assumption",
        None,
        (str,),
        choices=("primitive", "mesh"),
    )
    frozen_below: float | None = _f(
        None,
        "grain diameters",
        "a still base: when measuring (from the prepared bed), the grains whose centres lie "
        "below this height above the floor (z = 0) join the floor grains: no longer integrated, "
        "their pairs with each other and with the floor left out of the neighbour list; they "
        "still touch the moving grains as grains do. It must leave 2 grain diameters of the "
        "bed moving; none or 0: nothing frozen (not part of the prepared bed)",
        "assumption (in the demo the bed below ~1.8 d hardly moves)",
        NON_NEGATIVE,
    )


@dataclass
class Grains:
    """The glass beads: mono-disperse unless ``polydispersity`` is given, smooth unless a rolling resistance is."""

    diameter: float = _f(0.002, "m", "grain diameter", "paper (2 mm glass beads)", POSITIVE)
    density: float = _f(2500.0, "kg/m3", "grain material density", "literature (glass 2500-2520)", POSITIVE)
    youngs_modulus: float = _f(
        7.0e10,
        "Pa",
        "Young's modulus of the grains (softer grains allow larger time steps; measure the effect)",
        "literature (glass 63-72 GPa)",
        POSITIVE,
    )
    poisson_ratio: float = _f(0.22, "-", "Poisson ratio", "literature (glass 0.22-0.24)", POISSON)
    restitution: float = _f(
        0.9,
        "-",
        "normal coefficient of restitution, grain-grain and grain-wall",
        "literature (glass 0.9-0.97)",
        RESTITUTION,
    )
    friction: float = _f(
        0.3,
        "-",
        "Coulomb friction coefficient grain-grain and grain-plate bead",
        "literature (glass 0.16-0.5)",
        FRICTION,
    )
    wall_friction: float = _f(
        0.3,
        "-",
        "Coulomb friction coefficient grain-wall (channel walls, floor)",
        "assumption (same as grain-grain)",
        FRICTION,
    )
    polydispersity: float = _f(
        0.0,
        "-",
        "relative half-width p of the grains' diameters, uniform in "
        "[d (1 - p), d (1 + p)] (mean d); a little (0.05-0.1) keeps a mono-disperse "
        "bed from crystallising against the walls and floor, at the price of a "
        "smaller time step (set by the smallest grain)",
        "paper (mono-disperse beads: 0)",
        (lambda v: 0 <= v <= 0.2, "must lie in [0, 0.2]"),
    )
    rolling_friction: str = _f(
        "off",
        "-",
        "rolling resistance of every contact (grain, plate bead, floor grain, wall), the engine's "
        "rolling_friction model: 'off'; 'cdt' (a constant torque mu_r F_n R* against the relative "
        "rotation); 'epsd2' (an elastic rolling spring k_t R*^2 capped at mu_r F_n R*); 'epsd' (a "
        "rolling spring 2.25 k_n mu_r^2 R*^2 capped likewise, with a viscous damper below the cap). "
        "A model needs grains.rolling_friction_coefficient (see couette_dem.scene.rolling)",
        "assumption (the paper's beads are glass spheres: none)",
        None,
        (str,),
        choices=ROLLING_MODELS,
    )
    rolling_friction_coefficient: float | None = _f(
        None,
        "-",
        "coefficient of rolling friction mu_r of every contact: the lever arm of the largest "
        "rolling torque, mu_r F_n R*, as a fraction of the effective radius R*; given with a "
        "grains.rolling_friction model, and only then",
        "literature (DEM values for glass beads of order 0.001-0.1; larger ones stand for non-spherical grains)",
        ROLLING_COEFFICIENT,
    )
    rolling_viscous_damping: float | None = _f(
        None,
        "-",
        "with grains.rolling_friction = 'epsd' (and only then, which needs it): the rolling "
        "damper eta_r, a fraction of the critical damping 2 sqrt(I_r k_r) of the rolling spring",
        "assumption (0: no damper, 1: the critically damped rolling spring)",
        ROLLING_DAMPING,
    )


@dataclass
class Plate:
    """The annular top plate: a rigid layer of glued beads, free to rotate about z and move in z."""

    mass: float = _f(
        1.3,
        "kg",
        "plate mass; sets the normal load M g on the bed",
        "assumption (f0 = 0.63 N m of the paper with friction ~0.35 at 0.14 m)",
        POSITIVE,
    )
    moment_of_inertia: float | None = _f(
        None,
        "kg m2",
        "moment of inertia about the cell axis; default: a "
        "uniform annular disc of the plate's mass spanning the channel, "
        "M (Ri^2 + Ro^2) / 2",
        "assumption (not given in the paper)",
        POSITIVE,
    )
    bead_diameter: float = _f(
        0.002,
        "m",
        "diameter of the beads glued under the plate",
        "assumption (the grains themselves, as in the paper)",
        POSITIVE,
    )
    radial_clearance: float = _f(
        0.0005,
        "m",
        "gap between the glued bead layer and each channel wall; below the gaps at which a grain is wedged "
        "between a rim bead and the wall (refused: couette_dem.geometry.wedge), so that grains cannot jam there",
        "assumption (the paper: the layer does not reach the full width; a quarter of a 2 mm grain, "
        "below the wedge range [0.849, 2) mm of 2 mm grains and beads)",
        NON_NEGATIVE,
    )
    arrangement: str = _f(
        "random",
        "-",
        "how the beads are glued: 'random' (random sequential addition up to "
        "plate.coverage, holes a grain could pass filled; no periodicity in theta) or "
        "'rings' (concentric rings, whose registry repeats about every radian)",
        "paper (beads glued at random)",
        None,
        (str,),
        choices=("random", "rings"),
    )
    coverage: float = _f(
        0.5,
        "-",
        "with arrangement 'random': area fraction of the band covered by bead discs "
        "before the holes are filled (the achieved value is reported by check)",
        "assumption (random sequential addition saturates at 0.547)",
        (lambda v: 0 <= v <= 0.54, "must lie in [0, 0.54]"),
    )
    passage_margin: float = _f(
        geometry_constants.PASSAGE_MARGIN,
        "-",
        "with arrangement 'random': how far "
        "(fraction of the contact distance) a grain must overlap the beads round a hole "
        "of the layer to pass it",
        "assumption (soft grains overlap by ~1 % of d under the plate)",
        (lambda v: 0 <= v < 0.5, "must lie in [0, 0.5)"),
    )
    rim_margin: float | None = _f(
        None,
        "-",
        "with arrangement 'random': the same at the layer's rims, where a "
        "grain wedged between a rim bead and the wall overlaps both; default twice "
        "the Hertz overlap of a grain-bead contact carrying ten times the plate's "
        "weight per bead, and at least passage_margin",
        "assumption (a grain wedged at the rim of the demo's plate got over it with 0.02)",
        (lambda v: 0 <= v < 0.5, "must lie in [0, 0.5)"),
    )
    gap: float | None = _f(
        None,
        "m",
        "clearance between the bottom of the plate's beads and the top of the "
        "bed's top layer (mean height of the grains within one diameter of the highest, "
        "plus a radius) when the plate is laid; default a tenth of a grain diameter",
        "assumption",
        NON_NEGATIVE,
    )


@dataclass
class Drive:
    """Motor and torsion spring."""

    omega: float = _f(0.01, "rad/s", "motor angular velocity omega0", "paper (slow drive ~0.01 rad/s)", NON_NEGATIVE)
    spring_constant: float = _f(
        2.0,
        "N m/rad",
        "torsion spring constant kappa",
        "assumption (not given in the paper; 0.3 rad deflection at 0.63 N m)",
        POSITIVE,
    )
    preload: float = _f(
        0.0,
        "-",
        "spring torque when the motor starts (a run from a prepared bed), as a fraction "
        "of the expected sliding torque 0.4 M g r_eff: the plate starts nearly loaded instead of "
        "waiting f_s / (kappa omega0) for its first slip; 0: unloaded",
        "assumption",
        PRELOAD,
    )
