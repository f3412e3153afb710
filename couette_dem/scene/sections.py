"""The sections of a scene file and their fields: typed dataclasses, in SI units.

A scene describes one Couette cell experiment: the channel, the grains, the driven top plate,
the drive, the numerics and the run schedule. Each field below carries, in its metadata, its
unit, what it means and where its default comes from: "paper" is Dalton et al., *Shear stress
fluctuations in the granular liquid and solid phases* (the cell of the experiment); "literature"
is a typical published value for glass beads; "assumption" is our choice, stated as such; and
its range check or set of choices, applied by :mod:`couette_dem.scene.config` when it reads a
scene. No formula here: what a scene implies is computed once, by :func:`~.plan.make_plan`.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import MISSING, asdict, dataclass, field, fields

from couette_dem.geometry import constants as geometry_constants
from couette_dem.scene import presets, stability
from couette_dem.scene.fields import (
    FRACTION,
    FRICTION,
    NON_NEGATIVE,
    POISSON,
    POSITIVE,
    PRELOAD,
    RANKS,
    RESTITUTION,
    SEED,
    _f,
)

#: docs of the two ``numerics.allow_*`` keys, which let through what the plan's checks refuse
_ALLOW_STEP = (
    "accept a time step beyond the stable region measured by "
    "'couette-dem bench stability' (docs/performance.md, 'Numerical stability')"
)
_ALLOW_WEDGE = "accept a plate.radial_clearance that can wedge a grain at a wall (couette_dem.geometry.wedge)"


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
    """The mono-disperse glass beads."""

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


@dataclass
class Numerics:
    """Time stepping and parallelism."""

    timestep_fraction: float = _f(
        0.2,
        "-",
        "time step as a fraction of the Rayleigh time (ignored when 'timestep' is given)",
        "literature (EDEM practice 0.2)",
        FRACTION,
    )
    timestep: float | None = _f(
        None,
        "s",
        "explicit time step; with grains it must not exceed "
        "the stable step measured at this stiffness (0.8 Rayleigh times at 3 MPa to 1.7 at "
        "1 GPa), unless allow_unmeasured_timestep; default: timestep_fraction of the Rayleigh "
        "time, or with no grains a 2000th of the spring period",
        "assumption (derived by default)",
        POSITIVE,
    )
    ranks: int = _f(1, "-", "MPI ranks (1: serial engine, no mpirun)", "assumption", RANKS, (int,))
    soft_particles: bool = _f(
        False,
        "-",
        "allow Young's moduli below the engine's 5 MPa limit (LIGGGHTS 'soft_particles yes')",
        "engine default",
        None,
        (bool,),
    )
    neighbor_skin: float | None = _f(
        None, "m", "neighbour list skin; default a quarter grain diameter", "assumption", POSITIVE
    )
    neighbor_every: int | None = _f(
        None,
        "steps",
        "LIGGGHTS 'neigh_modify every': steps between checks of the neighbour list (delay stays 0); with it or "
        "neighbor_check set, refused where a grain at the stability monitor's speed bound could travel more "
        "than half the skin in every x timestep, so that no rebuild misses a crossing; unset: not written (1)",
        "engine default",
        (lambda v: 1 <= v <= 1000, "must be an integer in [1, 1000]"),
        (int,),
    )
    neighbor_check: bool | None = _f(
        None,
        "-",
        "LIGGGHTS 'neigh_modify check': true rebuilds the list once a grain has moved half the skin, false at "
        "every check whatever the motion (the speed-bound refusal holds either way); default: not written (yes)",
        "engine default",
        None,
        (bool,),
    )
    sort_every: int | None = _f(
        None,
        "steps",
        "LIGGGHTS 'atom_modify sort' Nfreq: reorder the atoms spatially at the first rebuild after every this "
        "many steps; 0: no sorting; trajectories differ by round-off only; default: not written (1000)",
        "engine default",
        (lambda v: 0 <= v <= 10**9, "must be an integer in [0, 1e9]"),
        (int,),
    )
    sort_binsize: float | None = _f(
        None,
        "m",
        "LIGGGHTS 'atom_modify sort' bin size (needs sort_every); 0: half the neighbour cutoff; unset: 0",
        "engine default",
        NON_NEGATIVE,
    )
    preset: str = _f(
        presets.NO_PRESET,
        "-",
        "'fast', 'balanced' or 'reference': sets grains.youngs_modulus "
        "and numerics.timestep_fraction (and soft_particles for 'fast') where the scene does not; "
        "measured cost and error in docs/performance.md ('Run time against error'); 'none' sets nothing",
        "assumption",
        None,
        (str,),
        choices=(presets.NO_PRESET, *presets.PRESETS),
    )
    monitor_interval: float = _f(
        0.01,
        "s",
        "simulated time between stability checks of a running engine (grain count, rms speed, largest "
        "overlap and its pair; a failed check stops the run and says why); 0 turns them off",
        "assumption",
        NON_NEGATIVE,
    )
    max_overlap: float = _f(
        stability.MAX_OVERLAP,
        "-",
        "largest pair overlap a running engine may reach, in "
        "diameters of the smallest grain, before it is stopped as unstable",
        "assumption (Hertz contacts hold for small overlaps)",
        (lambda v: 0 < v < 1, "must lie in (0, 1)"),
    )
    allow_unmeasured_timestep: bool = _f(False, "-", _ALLOW_STEP, "assumption", None, (bool,))
    allow_rim_wedge: bool = _f(False, "-", _ALLOW_WEDGE, "assumption", None, (bool,))


@dataclass
class Run:
    """Schedule and output."""

    settle_time: float = _f(
        0.3, "s", "time for the poured bed to come to rest (plate held above)", "assumption", POSITIVE
    )
    lay_time: float = _f(
        0.2,
        "s",
        "longest time for the released plate to sink onto the bed and land, motor off (checked every twentieth of it)",
        "assumption",
        POSITIVE,
    )
    spinup_time: float = _f(
        0.0,
        "s",
        "time the motor runs before measuring starts (start-up transient of the spring, not recorded)",
        "assumption (the paper pre-shears for ~1000 turns)",
        NON_NEGATIVE,
    )
    measure_time: float = _f(2.0, "s", "duration of the sheared, measured stage", "assumption", POSITIVE)
    sample_rate: float = _f(1000.0, "Hz", "rate at which the trace is written", "paper (1 kHz)", POSITIVE)
    seed: int = _f(12345, "-", "seed of the random grain placement", "assumption", SEED, (int,))
    restart_interval: float | None = _f(
        None,
        "s",
        "simulated time between restart files while measuring; default a tenth of measure_time",
        "assumption",
        POSITIVE,
    )
    timeout: float | None = _f(None, "s", "wall-clock limit for the engine; none by default", "assumption", POSITIVE)


@dataclass
class Prepare:
    """Preparing the bed before it is measured: settling, landing the plate, pre-shear.

    A prepared bed depends on the cell, grains, plate, numerics, seed and these keys, not on the
    drive or the measuring schedule: runs and sweep points of the same cell start from the same
    prepared bed, made once and kept (see docs/model.md, "Prepared beds").
    """

    settle_speed: float | None = _f(
        None,
        "m/s",
        "the poured bed counts as settled once its grains' rms speed "
        "is below this (checked every twentieth of run.settle_time, which "
        "is the maximum); default 0.01 sqrt(g d)",
        "assumption",
        POSITIVE,
    )
    preshear_time: float = _f(
        0.0,
        "s",
        "longest pre-shear of the laid bed before it is kept: the motor "
        "turns at prepare.omega through prepare.spring_constant, in chunks of "
        "prepare.chunk_time, until plate height and mean torque stop drifting "
        "(prepare.tolerance); 0: no pre-shear",
        "assumption (the paper pre-shears ~1000 turns)",
        NON_NEGATIVE,
    )
    chunk_time: float = _f(
        0.5, "s", "length of one pre-shear chunk; the drift test compares the last two", "assumption", POSITIVE
    )
    omega: float | None = _f(
        None,
        "rad/s",
        "motor angular velocity while pre-shearing; default drive.omega "
        "(give a value to share one prepared bed between drives)",
        "assumption",
        POSITIVE,
    )
    spring_constant: float | None = _f(
        None,
        "N m/rad",
        "spring constant while pre-shearing (stiff: the plate "
        "follows the motor, as if driven kinematically); default "
        "drive.spring_constant",
        "assumption",
        POSITIVE,
    )
    tolerance: float = _f(
        0.02,
        "-",
        "largest relative drift of the mean torque between the last two "
        "chunks for the bed to count as steady (plate height: 1 % of a grain)",
        "assumption",
        (lambda v: 0 < v < 1, "must lie in (0, 1)"),
    )
    seed_offset: int = _f(
        0,
        "-",
        "added to run.seed for the bed's random placements (floor, plate layer, grain sizes, "
        "pour): scenes of one run.seed get beds of their own (a sweep's [beds] distinct_by sets it)",
        "assumption",
        (lambda v: 0 <= v < 2**30, "must be an integer in [0, 2^30)"),
        (int,),
    )


@dataclass
class Output:
    """What a run writes besides its trace; nothing by default (each costs engine time and disk)."""

    particles_every: float | None = _f(
        None,
        "s",
        "time between snapshots of every atom (id, type, position, "
        "velocity, radius) while measuring, in particles.dump; none: no "
        "snapshots (couette-dem profile needs them)",
        "assumption",
        POSITIVE,
    )
    contacts_every: float | None = _f(
        None,
        "s",
        "time between snapshots of the contact forces while measuring, "
        "in contacts.dump (and wall_contacts.dump with cell.walls = 'mesh'); "
        "none: no contacts computed (couette-dem contacts needs them)",
        "assumption",
        POSITIVE,
    )


SECTIONS = {
    "cell": Cell,
    "grains": Grains,
    "plate": Plate,
    "drive": Drive,
    "numerics": Numerics,
    "run": Run,
    "prepare": Prepare,
    "output": Output,
}


@dataclass
class Scene:
    """A whole scene, one dataclass per TOML section (all SI units)."""

    cell: Cell = field(default_factory=Cell)
    grains: Grains = field(default_factory=Grains)
    plate: Plate = field(default_factory=Plate)
    drive: Drive = field(default_factory=Drive)
    numerics: Numerics = field(default_factory=Numerics)
    run: Run = field(default_factory=Run)
    prepare: Prepare = field(default_factory=Prepare)
    output: Output = field(default_factory=Output)

    def to_dict(self) -> dict:
        """Plain nested dict (None values dropped), as a TOML file would hold it."""
        return {name: {k: v for k, v in asdict(getattr(self, name)).items() if v is not None} for name in SECTIONS}


def field_docs() -> Iterator[tuple]:
    """Yield (section, key, default, unit, doc, source) for every scene field (for the docs' scene reference)."""
    for sec_name, cls in SECTIONS.items():
        for f in fields(cls):
            default = f.default if f.default is not MISSING else None
            yield sec_name, f.name, default, f.metadata["unit"], f.metadata["doc"], f.metadata["source"]
