"""The procedure sections of a scene: how it is simulated (``numerics``), how long it runs
(``run``), how its bed is prepared (``prepare``) and what it writes (``output``); typed
dataclasses, in SI units, each field with its unit, meaning, source and check (see
:mod:`couette_dem.scene.sections`).
"""

from __future__ import annotations

from dataclasses import dataclass

from couette_dem.scene import presets, stability
from couette_dem.scene.fields import (
    FRACTION,
    NON_NEGATIVE,
    POSITIVE,
    RANKS,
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
