"""The plan of a run: everything a scene implies, computed once and checked.

:func:`make_plan` turns a :class:`~couette_dem.scene.sections.Scene` into an immutable
:class:`Plan`: the derived numbers (time step, stage lengths, sample, snapshot and restart
intervals, moment of inertia, spring period, the speeds and drag of the plate's lay, the
preload), the generated geometry (the plate's bead layer and its per-bead masses, the rough
floor, the grains' diameters, the plate's starting height, the simulation box; the poured
grains themselves when first read, :attr:`Plan.grains`) and the step numbers of each stage.
It checks the scene on the way (:func:`couette_dem.scene.config.check_scene`, its size and step
counts, then :func:`couette_dem.scene.checks.check_numbers` on the numbers just computed), before
it builds any geometry, so that a bad scene is refused before any file is written or engine started.
``couette-dem check`` prints :meth:`Plan.summary`; :mod:`couette_dem.engine.deck` renders the
same plan into the engine's input files, :mod:`couette_dem.beds.prepare` reads its chunks and
speeds, and :mod:`couette_dem.runs.run` reads its steps and counts when it checks the run's
output. Nothing downstream recomputes a scene's numbers.

Atom IDs: plate beads first (1..n_plate), then floor grains, then free grains.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from couette_dem import geometry
from couette_dem.scene import checks, config, derived, stability, time_steps
from couette_dem.scene import numbers as plan_numbers
from couette_dem.scene.sections import Scene

#: unit of each key of :meth:`Plan.summary` that has one (the others are counts or ratios)
SUMMARY_UNITS = {
    "grain_mass": "kg",
    "rayleigh_time": "s",
    "timestep": "s",
    "plate_mass": "kg",
    "plate_moment_of_inertia": "kg m2",
    "plate_bead_mass_mean": "kg",
    "normal_load": "N",
    "spring_period": "s",
    "expected_sliding_torque": "N m",
    "effective_radius": "m",
    "plate_edge_velocity": "m/s",
    "plate_start_height": "m",
    "frozen_height": "m",
    "settle_speed": "m/s",
    "predicted_bed_wall_time": "s",
    "predicted_measure_wall_time": "s",
    "predicted_wall_time": "s",
    "shape_decision_time": "s (simulated)",
}


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class Plan:
    """What a scene implies, computed once and checked by :func:`make_plan` (SI units).

    Attributes
    ----------
    scene : Scene
        The scene.
    rayleigh_time : float
        Rayleigh time of the smallest grain, s.
    timestep : float
        Engine time step, s (a whole number of steps makes one sample interval).
    sample_every : int
        Time steps per trace sample.
    steps : Mapping[str, int]
        Time steps of each stage in order: ``settle`` (at most), ``lay`` (at most),
        ``preshear`` (at most), ``spinup``, ``measure`` (0 where skipped).
    restart_every : int
        Time steps between restart files while measuring.
    monitor_every : int
        Time steps between the running engine's stability checks (0: none; no grains, none).
    limits : stability.Limits
        What the running engine is watched against: its free grains, the largest overlap
        ``numerics.max_overlap`` smallest-grain diameters (m), the rms speed of
        :func:`stability.speed_bound` over the box's height (m/s), and what to change.
    particles_every, contacts_every : int
        Time steps between particle / contact snapshots while measuring (0: none).
    progress_every : int
        Time steps between the engine's progress lines
        (:data:`~couette_dem.scene.numbers.PROGRESS_LINES` over the longer of the bed's
        preparation and the measuring run).
    settle_chunk : int
        Time steps between two checks of the settling bed's rms speed.
    settle_checks : int
        Most checks of the settling bed (``settle_chunk`` x ``settle_checks`` = ``steps['settle']``
        with grains).
    settle_speed : float
        rms grain speed below which the poured bed counts as settled, m/s.
    lay_chunk : int
        Time steps between two checks of whether the laid plate has landed.
    lay_checks : int
        Most checks of the landing plate.
    lay_speed : float
        Terminal speed of the plate sinking onto the bed when laid, m/s.
    landed_speed : float
        Vertical speed below which the laid plate counts as landed, m/s
        (:data:`~couette_dem.scene.numbers.LANDED_SPEED_FRACTION` x ``lay_speed``).
    lay_drag : float
        Viscous drag on each plate bead while the plate is laid, kg/s: the plate's weight over
        ``n_plate`` x ``lay_speed``, so that it sinks at ``lay_speed``.
    plate_gap : float
        Clearance between the laid plate's beads and the bed's top layer, m (``plate.gap``, or
        :data:`~couette_dem.scene.numbers.PLATE_GAP` grain diameters).
    preshear_chunk : int
        Time steps of one pre-shear chunk.
    preshear_chunks : int
        Most pre-shear chunks (0: no pre-shear).
    preshear_omega : float
        Motor angular velocity while pre-shearing, rad/s (``prepare.omega``, or ``drive.omega``).
    preshear_spring_constant : float
        Spring constant while pre-shearing, N m/rad (``prepare.spring_constant``, or
        ``drive.spring_constant``).
    inertia : float
        Plate moment of inertia about the axis, kg m2.
    spring_period : float
        Period of the free plate on its spring, 2 pi sqrt(I / kappa), s.
    gravity : float
        Gravitational acceleration, m/s^2.
    normal_load : float
        Weight M g of the plate on the bed, N.
    effective_radius : float
        Load-weighted radius of the annulus, m.
    expected_torque : float
        Rough sliding torque of the bed (the spring-range check's estimate), N m.
    preload_angle : float
        Spring deflection when the motor starts from a prepared bed, rad (0 without grains).
    spinup_angle : float
        Angle the motor turns during the spin-up, rad.
    neighbor_skin : float
        The engine's neighbour-list skin, m (``numerics.neighbor_skin``, or
        :data:`~couette_dem.scene.numbers.NEIGHBOR_SKIN` grain diameters).
    rim_margin : float or None
        Safety margin of the random bead layer's rims (fraction of the contact distance; None
        for a ring layer).
    layer : geometry.PlateLayer
        The plate's glued bead layer.
    plate_coverage : float
        Area fraction of the channel's band covered by the layer's beads.
    bead_masses : numpy.ndarray
        Mass of each plate bead, kg (sums to the plate's mass, gives ``inertia``).
    floor : numpy.ndarray
        Centres of the grains glued to the floor, m, shape (n_floor, 3).
    grains : numpy.ndarray
        Centres of the poured grains before settling, m, shape (n_grains, 3): a cached property,
        poured (:func:`derived.pour`) the first time it is read (by the data file), not by
        :func:`make_plan`; every count and height of the plan comes without it.
    grain_diameters : numpy.ndarray
        Diameter of each poured grain, m, shape (n_grains,).
    grain_mass : float
        Mean mass of a grain, kg (of a grain of the mean diameter when none is poured).
    mpi_ghost_damping_error : float
        Relative error of the damping of plate-grain contacts across MPI rank boundaries
        (dimensionless; see :func:`derived.ghost_damping_error`).
    plate_z : float
        Height of the plate's bead centres as written in the data file, m.
    box : tuple of float
        xlo, xhi, ylo, yhi, zlo, zhi of the simulation box, m.
    frozen_height : float
        Height above the floor below which grain centres are frozen when measuring, m (0: none).
    n_frozen_grains : int
        Expected number of free grains frozen there (an estimate at the settled packing).
    """

    scene: Scene
    # time steps and intervals
    rayleigh_time: float
    timestep: float
    sample_every: int
    steps: Mapping[str, int]
    restart_every: int
    monitor_every: int
    particles_every: int
    contacts_every: int
    progress_every: int
    # preparing the bed
    settle_chunk: int
    settle_checks: int
    settle_speed: float
    lay_chunk: int
    lay_checks: int
    lay_speed: float
    landed_speed: float
    lay_drag: float
    plate_gap: float
    preshear_chunk: int
    preshear_chunks: int
    preshear_omega: float
    preshear_spring_constant: float
    # plate, drive and physics
    inertia: float
    spring_period: float
    gravity: float
    normal_load: float
    effective_radius: float
    expected_torque: float
    preload_angle: float
    spinup_angle: float
    neighbor_skin: float
    rim_margin: float | None
    # geometry
    layer: geometry.PlateLayer
    plate_coverage: float
    bead_masses: np.ndarray
    floor: np.ndarray
    grain_diameters: np.ndarray
    grain_mass: float
    mpi_ghost_damping_error: float
    plate_z: float
    box: tuple
    limits: stability.Limits
    frozen_height: float = 0.0
    n_frozen_grains: int = 0

    # -- counts and IDs
    @property
    def n_plate(self) -> int:
        """Plate beads."""
        return self.layer.n

    @property
    def n_floor(self) -> int:
        """Grains glued to the floor."""
        return len(self.floor)

    @property
    def n_grains(self) -> int:
        """Free grains (one diameter each: no pour needed)."""
        return len(self.grain_diameters)

    @functools.cached_property
    def grains(self) -> np.ndarray:
        """Centres of the poured grains before settling, m, shape (n_grains, 3): the random pour
        of :func:`derived.pour`, made the first time they are read (the deck's data file) and kept."""
        grains, top = derived.pour(self.scene, self.grain_diameters)
        if self.n_grains and derived.plate_height(self.scene, top) != self.plate_z:
            raise AssertionError(f"the pour's top {top!r} m is not the plan's ({self.plate_z!r} m)")
        return _frozen(grains)

    @property
    def n_atoms(self) -> int:
        """All atoms of the data file."""
        return self.n_plate + self.n_floor + self.n_grains

    @property
    def has_grains(self) -> bool:
        """False for the calibration case (the plate on its spring alone)."""
        return self.n_grains > 0

    @property
    def marker_id(self) -> int:
        """Atom ID of the marker bead (on the +x axis at the start)."""
        return int(self.layer.marker) + 1

    @property
    def driver_ids(self) -> tuple[int, int, int]:
        """Atom IDs of the three beads carrying the spring force."""
        first, second, third = (int(i) + 1 for i in self.layer.drivers)
        return first, second, third

    @property
    def driver_radius(self) -> float:
        """Distance of the driver beads from the axis, m."""
        return float(self.layer.driver_radius)

    # -- stage boundaries (step numbers of the measuring run, whose clock starts at 0)
    @property
    def motor_start_step(self) -> int:
        """Step at which the motor starts turning: 0 (the measuring run starts from a prepared
        bed with its clock reset, or, without grains, from the data file)."""
        return 0

    @property
    def measure_start_step(self) -> int:
        """Step at which the trace's time is 0 (the end of the spin-up)."""
        return self.motor_start_step + self.steps["spinup"]

    @property
    def measure_end_step(self) -> int:
        """Last step of the run."""
        return self.measure_start_step + self.steps["measure"]

    @property
    def n_samples(self) -> int:
        """Rows of the trace."""
        return self.steps["measure"] // self.sample_every

    @property
    def total_steps(self) -> int:
        """Steps of every stage at their longest: preparing the bed (settle, lay, pre-shear) and
        measuring it (spin-up, measure)."""
        return int(sum(self.steps.values()))

    @property
    def measure_run_steps(self) -> int:
        """Steps of the measuring run alone (spin-up and measure)."""
        return self.steps["spinup"] + self.steps["measure"]

    @property
    def atom_steps(self) -> int:
        """Atoms times steps of a run that also prepares its bed, at the stages' longest."""
        return int(self.n_atoms * self.total_steps)

    def summary(self) -> dict:
        """Derived quantities as a JSON-ready dict (SI units: see :data:`SUMMARY_UNITS`)."""
        s = self.scene
        return {
            "n_grains": self.n_grains,
            "n_floor_grains": self.n_floor,
            "frozen_height": self.frozen_height,
            "n_frozen_grains_expected": self.n_frozen_grains,
            "n_moving_grains_expected": self.n_grains - self.n_frozen_grains,
            "n_plate_beads": self.n_plate,
            "plate_coverage": self.plate_coverage,
            "plate_rim_margin": self.rim_margin,
            "n_atoms": self.n_atoms,
            "grain_mass": self.grain_mass,
            "rayleigh_time": self.rayleigh_time,
            "timestep": self.timestep,
            "timestep_fraction_of_rayleigh": self.timestep / self.rayleigh_time,
            "sample_every_steps": self.sample_every,
            "settle_steps": self.steps["settle"],
            "settle_check_steps": self.settle_chunk,
            "settle_speed": self.settle_speed,
            "lay_steps": self.steps["lay"],
            "preshear_steps": self.steps["preshear"],
            "preshear_chunk_steps": self.preshear_chunk if self.steps["preshear"] else 0,
            "spinup_steps": self.steps["spinup"],
            "measure_steps": self.steps["measure"],
            "motor_start_step": self.motor_start_step,
            "measure_start_step": self.measure_start_step,
            "measure_end_step": self.measure_end_step,
            "total_steps": self.total_steps,
            "particles_every_steps": self.particles_every,
            "contacts_every_steps": self.contacts_every,
            "restart_every_steps": self.restart_every,
            "monitor_every_steps": self.monitor_every,
            "n_samples": self.n_samples,
            "plate_mass": s.plate.mass,
            "plate_moment_of_inertia": self.inertia,
            "plate_bead_mass_mean": s.plate.mass / self.n_plate,
            "plate_start_height": self.plate_z,
            "normal_load": self.normal_load,
            "spring_period": self.spring_period,
            "effective_radius": self.effective_radius,
            "plate_edge_velocity": s.drive.omega * s.cell.outer_radius,
            "expected_sliding_torque": self.expected_torque if self.has_grains else 0.0,
            "atom_steps": self.atom_steps,
            "ranks": s.numerics.ranks,
            "mpi_ghost_damping_error": self.mpi_ghost_damping_error,
        }


def make_plan(scene: Scene) -> Plan:
    """The plan of ``scene`` (see :class:`Plan`); each quantity is computed once here.

    The scene is checked first (:func:`config.check_scene`, its size and step counts on estimates),
    then the numbers just computed (:func:`checks.check_numbers`), before any geometry is built.

    Raises
    ------
    ConfigError
        Naming the field, its value and what is allowed, for the first problem found.
    """
    config.check_scene(scene)
    checks.check_size(scene)  # on estimates: before any geometry is built or step counted
    checks.check_steps(scene)
    c, g, p = scene.cell, scene.grains, scene.plate
    n_grains = derived.n_grains(scene)
    numbers = {**plan_numbers.schedule(scene, n_grains > 0), **plan_numbers.physics(scene)}
    checks.check_numbers(
        scene,
        rayleigh_time=numbers["rayleigh_time"],
        base_timestep=time_steps.base_timestep(scene),
        timestep=numbers["timestep"],
        spring_period=numbers["spring_period"],
        inertia=numbers["inertia"],
        expected_torque=numbers["expected_torque"],
    )
    layer = derived.plate_layer(scene)
    checks.check_inertia(scene, numbers["inertia"], geometry.inertia_bounds(layer, p.mass))
    diameters = geometry.grain_diameters(n_grains, g.diameter, g.polydispersity, derived.bed_seed(scene))
    grain_diameters = _frozen(np.asarray(diameters, dtype=float))
    # the plate waits a grain above the loose pour, whose top needs no pour (Plan.grains pours)
    plate_z = derived.plate_height(scene, derived.pour_top(scene, grain_diameters)) if n_grains else p.bead_diameter
    grain_mass = float(g.density * math.pi * np.mean(grain_diameters**3 if n_grains else g.diameter**3) / 6)
    bead_masses = _frozen(geometry.bead_masses(layer, p.mass, numbers["inertia"]))
    box = derived.simulation_box(scene, plate_z)
    limits = plan_numbers.limits(scene, n_grains, box, numbers["timestep"], numbers["rayleigh_time"])
    checks.check_neighbour_lists(scene, limits, numbers["neighbor_skin"])
    return Plan(
        scene=scene,
        **numbers,
        lay_drag=numbers["normal_load"] / (layer.n * numbers["lay_speed"]),
        layer=layer,
        plate_coverage=geometry.layer_coverage(layer, c.inner_radius, c.outer_radius, p.radial_clearance),
        bead_masses=bead_masses,
        floor=_frozen(derived.rough_floor(scene)),
        grain_diameters=grain_diameters,
        grain_mass=grain_mass,
        mpi_ghost_damping_error=derived.ghost_damping_error(grain_mass, p.mass, bead_masses) if n_grains else 0.0,
        plate_z=plate_z,
        box=box,
        limits=limits,
    )
