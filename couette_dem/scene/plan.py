"""The plan of a run: everything a validated scene implies, computed once.

:func:`make_plan` turns a :class:`~couette_dem.scene.config.Scene` into an immutable :class:`Plan`:
the derived numbers (time step, stage lengths, sample and restart intervals, moment of
inertia), the generated geometry (the plate's bead layer and its per-bead masses, the rough
floor, the poured grains, the plate's starting height, the simulation box) and the step
numbers at which each stage begins. ``couette-dem check`` prints :meth:`Plan.summary`;
:mod:`couette_dem.engine.deck` renders the same plan into the engine's input files, and
:mod:`couette_dem.runs.run` reads its steps and counts when it checks the run's output.
Nothing downstream recomputes a scene's numbers.

Atom IDs: plate beads first (1..n_plate), then floor grains, then free grains.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from couette_dem import geometry
from couette_dem.scene import derived, stability
from couette_dem.scene.config import Scene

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
    """What a validated scene implies, computed once by :func:`make_plan` (SI units).

    Attributes
    ----------
    scene : Scene
        The validated scene.
    rayleigh_time : float
        Rayleigh time of the grains, s.
    timestep : float
        Engine time step, s (a whole number of steps makes one sample interval).
    sample_every : int
        Time steps per trace sample.
    steps : Mapping[str, int]
        Time steps of each stage in order: ``settle``, ``lay``, ``spinup``, ``measure``.
    restart_every : int
        Time steps between restart files while measuring.
    inertia : float
        Plate moment of inertia about the axis, kg m2.
    layer : geometry.PlateLayer
        The plate's glued bead layer.
    bead_masses : numpy.ndarray
        Mass of each plate bead, kg (sums to the plate's mass, gives ``inertia``).
    floor : numpy.ndarray
        Centres of the grains glued to the floor, m, shape (n_floor, 3).
    grains : numpy.ndarray
        Centres of the poured grains before settling, m, shape (n_grains, 3).
    grain_diameters : numpy.ndarray
        Diameter of each poured grain, m, shape (n_grains,).
    plate_z : float
        Height of the plate's bead centres as written in the data file, m.
    box : tuple of float
        xlo, xhi, ylo, yhi, zlo, zhi of the simulation box, m.
    """

    scene: Scene
    rayleigh_time: float
    timestep: float
    sample_every: int
    steps: Mapping[str, int]
    restart_every: int
    inertia: float
    layer: geometry.PlateLayer
    bead_masses: np.ndarray
    floor: np.ndarray
    grains: np.ndarray
    grain_diameters: np.ndarray
    plate_z: float
    box: tuple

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
        """Free grains."""
        return len(self.grains)

    @property
    def n_atoms(self) -> int:
        """All atoms of the data file."""
        return self.n_plate + self.n_floor + self.n_grains

    @property
    def has_grains(self) -> bool:
        """False for the calibration case (the plate on its spring alone)."""
        return self.n_grains > 0

    # -- stability monitor
    @property
    def monitor_every(self) -> int:
        """Steps between the running engine's stability checks (0: none; no grains, none)."""
        interval = self.scene.numerics.monitor_interval
        if not self.has_grains or interval <= 0:
            return 0
        return max(1, round(interval / self.timestep))

    def stability_watch(self) -> stability.Watch:
        """A fresh :class:`stability.Watch` with this run's limits: its free grains, the largest
        overlap ``numerics.max_overlap`` smallest-grain diameters, the rms speed of
        :func:`stability.speed_bound` over the box's height."""
        s = self.scene
        limits = stability.Limits(
            n_grains=self.n_grains,
            max_overlap=s.numerics.max_overlap * derived.smallest_grain(s.grains),
            max_rms_speed=stability.speed_bound(
                self.box[5] - self.box[4], s.drive.omega * s.cell.outer_radius, derived.GRAVITY
            ),
            timestep=self.timestep,
        )
        fraction = self.timestep / self.rayleigh_time
        hint = (
            f"the step is {fraction:.3g} Rayleigh times ({self.timestep:.4g} s): lower "
            "numerics.timestep_fraction or numerics.timestep, or soften the grains (grains.youngs_modulus)"
        )
        return stability.Watch(limits, hint)

    @property
    def marker_id(self) -> int:
        """Atom ID of the marker bead (on the +x axis at the start)."""
        return int(self.layer.marker) + 1

    @property
    def driver_ids(self) -> tuple[int, int, int]:
        """Atom IDs of the three beads carrying the spring force."""
        return tuple(int(i) + 1 for i in self.layer.drivers)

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

    # -- what the bed preparation and the outputs need
    @property
    def settle_chunk(self) -> int:
        """Steps between checks of the settling bed's rms speed."""
        return derived.settle_chunk(self.scene)

    @property
    def lay_chunk(self) -> int:
        """Steps between checks of whether the laid plate has landed."""
        return derived.lay_chunk(self.scene)

    @property
    def settle_speed(self) -> float:
        """rms grain speed below which the bed counts as settled, m/s."""
        return derived.settle_speed(self.scene)

    @property
    def preshear_chunk(self) -> int:
        """Steps of one pre-shear chunk."""
        return derived.preshear_chunk(self.scene)

    @property
    def particles_every(self) -> int:
        """Steps between particle snapshots while measuring (0: none)."""
        return derived.snapshot_every(self.scene, self.scene.output.particles_every)

    @property
    def contacts_every(self) -> int:
        """Steps between contact snapshots while measuring (0: none)."""
        return derived.snapshot_every(self.scene, self.scene.output.contacts_every)

    # -- derived physics
    @property
    def grain_mass(self) -> float:
        """Mean mass of a grain, kg (of a grain of the mean diameter when none is poured)."""
        g = self.scene.grains
        if self.n_grains:
            return float(g.density * math.pi * np.mean(self.grain_diameters**3) / 6)
        return g.density * math.pi * g.diameter**3 / 6

    @property
    def spring_period(self) -> float:
        """Period of the free plate on its spring, 2 pi sqrt(I / kappa), s."""
        return 2 * math.pi * math.sqrt(self.inertia / self.scene.drive.spring_constant)

    def mpi_ghost_damping_error(self) -> float:
        """Relative error of the damping of plate-grain contacts across MPI rank boundaries.

        LIGGGHTS 3.8's pair_gran sends the rigid body's mass of ghost atoms as an int: the body
        mass M is truncated to floor(M), and where that is 0 (M < 1 kg) the bead's own mass is
        used. Damping scales as sqrt(m_eff), m_eff = m_g m / (m_g + m): this returns
        1 - sqrt(m_eff(truncated) / m_eff(M)) for the lightest bead (0 without grains).
        """
        if not self.has_grains:
            return 0.0
        m_g = self.grain_mass
        big = self.scene.plate.mass
        truncated = math.floor(big)
        if truncated < 1:
            truncated = float(self.bead_masses.min())

        def m_eff(m):
            return m_g * m / (m_g + m)

        return 1.0 - math.sqrt(m_eff(truncated) / m_eff(big))

    def summary(self) -> dict:
        """Derived quantities as a JSON-ready dict (SI units: see :data:`SUMMARY_UNITS`)."""
        s = self.scene
        return {
            "n_grains": self.n_grains,
            "n_floor_grains": self.n_floor,
            "n_plate_beads": self.n_plate,
            "plate_coverage": geometry.layer_coverage(
                self.layer, s.cell.inner_radius, s.cell.outer_radius, s.plate.radial_clearance
            ),
            "plate_rim_margin": derived.rim_margin(s) if s.plate.arrangement == "random" else None,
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
            "normal_load": s.plate.mass * derived.GRAVITY,
            "spring_period": self.spring_period,
            "effective_radius": derived.effective_radius(s),
            "plate_edge_velocity": s.drive.omega * s.cell.outer_radius,
            "expected_sliding_torque": derived.expected_torque(s) if self.has_grains else 0.0,
            "atom_steps": self.atom_steps,
            "ranks": s.numerics.ranks,
            "mpi_ghost_damping_error": self.mpi_ghost_damping_error(),
        }


def _box(scene: Scene, plate_z: float) -> tuple:
    """The simulation box (m): the channel with a margin, up to well above the plate."""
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


def make_plan(scene: Scene) -> Plan:
    """The plan of a validated scene (see :class:`Plan`); each quantity is computed once here."""
    c, g, p = scene.cell, scene.grains, scene.plate
    layer = derived.plate_layer(scene)
    inertia = derived.moment_of_inertia(scene)
    n_grains = derived.n_grains(scene)
    diameters = geometry.grain_diameters(n_grains, g.diameter, g.polydispersity, scene.run.seed)
    if n_grains:
        grains, top = geometry.random_pour_positions(
            c.inner_radius, c.outer_radius, n_grains, diameters, scene.run.seed, derived.floor_height(scene)
        )
        plate_z = top + g.diameter + p.bead_diameter / 2  # waits a grain above the loose pour
    else:
        grains, plate_z = np.zeros((0, 3)), p.bead_diameter
    return Plan(
        scene=scene,
        rayleigh_time=derived.rayleigh_time(g),
        timestep=derived.timestep(scene),
        sample_every=derived.sample_every(scene),
        steps=MappingProxyType(derived.stage_steps(scene)),
        restart_every=derived.restart_every(scene),
        inertia=inertia,
        layer=layer,
        bead_masses=_frozen(geometry.bead_masses(layer, p.mass, inertia)),
        floor=_frozen(derived.rough_floor(scene)),
        grains=_frozen(grains),
        grain_diameters=_frozen(np.asarray(diameters, dtype=float)),
        plate_z=plate_z,
        box=_box(scene, plate_z),
    )
