"""Quantities derived from a scene: time step, stage lengths, counts, masses, periods.

These are what ``couette-dem check`` prints before any run, and what the deck writer uses, so
the two can never disagree.
"""

import math
from functools import lru_cache

from . import geometry

GRAVITY = 9.81  # m/s2

#: Effective friction of the sheared bed used only to estimate the sliding torque for the
#: spring-range guard (glass beads, tan ~22 degrees; assumption).
EFFECTIVE_BED_FRICTION = 0.4


def rayleigh_time(grains):
    """Rayleigh time step (s) of the grains: pi r sqrt(rho/G) / (0.1631 nu + 0.8766)."""
    shear_modulus = grains.youngs_modulus / (2 * (1 + grains.poisson_ratio))
    r = grains.diameter / 2
    return math.pi * r * math.sqrt(grains.density / shear_modulus) / (0.1631 * grains.poisson_ratio + 0.8766)


#: Time steps per spring period when there are no grains (no contacts limit the step): the
#: velocity-Verlet oscillator then keeps its period to ~1e-7 and its amplitude to ~1e-6.
STEPS_PER_SPRING_PERIOD = 2000


def base_timestep(scene):
    """Time step asked for (s): the explicit one, else a fraction of the Rayleigh time of the
    grains, else (no grains) a 2000th of the spring period."""
    n = scene.numerics
    if n.timestep is not None:
        return n.timestep
    if scene.cell.fill_height <= 0:
        return spring_period(scene) / STEPS_PER_SPRING_PERIOD
    return n.timestep_fraction * rayleigh_time(scene.grains)


def timestep(scene):
    """Time step (s): :func:`base_timestep` rounded *down* so that a whole number of steps makes
    one sample interval 1/sample_rate."""
    base = base_timestep(scene)
    interval = 1.0 / scene.run.sample_rate
    steps = max(1, math.ceil(interval / base - 1e-9))
    return interval / steps


def sample_every(scene):
    """Time steps per sample."""
    return max(1, round(1.0 / (scene.run.sample_rate * timestep(scene))))


@lru_cache(maxsize=32)
def _layer(inner, outer, clearance, bead):
    return geometry.plate_layer(inner, outer, clearance, bead)


def plate_layer(scene):
    """The plate's glued bead layer (:class:`geometry.PlateLayer`)."""
    c, p = scene.cell, scene.plate
    return _layer(c.inner_radius, c.outer_radius, p.radial_clearance, p.bead_diameter)


def moment_of_inertia(scene):
    """Plate moment of inertia about the axis (kg m2): given, or M (Ri^2 + Ro^2) / 2."""
    p, c = scene.plate, scene.cell
    if p.moment_of_inertia is not None:
        return p.moment_of_inertia
    return 0.5 * p.mass * (c.inner_radius**2 + c.outer_radius**2)


def inertia_bounds(scene):
    """Open range (kg m2) of moments of inertia this bead layer can take at the plate's mass."""
    return geometry.inertia_bounds(plate_layer(scene), scene.plate.mass)


def spring_period(scene):
    """Period (s) of the free plate on its spring, 2 pi sqrt(I / kappa)."""
    return 2 * math.pi * math.sqrt(moment_of_inertia(scene) / scene.drive.spring_constant)


def expected_torque(scene):
    """Rough sliding torque (N m): mu_eff M g times the load-weighted radius of the annulus."""
    ri, ro = scene.cell.inner_radius, scene.cell.outer_radius
    r_eff = (2.0 / 3.0) * (ro**3 - ri**3) / (ro**2 - ri**2)
    return EFFECTIVE_BED_FRICTION * scene.plate.mass * GRAVITY * r_eff


def floor_height(scene):
    """Top of the floor grains' centres plus a radius (m): 0 for a smooth floor."""
    return scene.grains.diameter if scene.cell.rough_bottom else 0.0


def n_floor_grains(scene):
    """Number of grains glued to the floor."""
    if not scene.cell.rough_bottom or scene.cell.fill_height <= 0:
        return 0
    c, g = scene.cell, scene.grains
    return len(geometry.rough_floor(c.inner_radius, c.outer_radius, g.diameter, scene.run.seed))


def n_grains(scene):
    """Number of free grains poured into the channel."""
    from .config import SETTLED_PACKING_FRACTION

    c, g = scene.cell, scene.grains
    return geometry.bed_grain_count(c.inner_radius, c.outer_radius, c.fill_height, g.diameter,
                                    SETTLED_PACKING_FRACTION, floor_height(scene))


def stage_steps(scene):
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


def motor_start_step(scene):
    """Step at which the motor starts turning (the end of the landing stage)."""
    steps = stage_steps(scene)
    return steps["settle"] + steps["lay"]


def measure_start_step(scene):
    """Step at which the trace's time is 0 (the end of the spin-up)."""
    return motor_start_step(scene) + stage_steps(scene)["spinup"]


def measure_end_step(scene):
    """Last step of the run."""
    return measure_start_step(scene) + stage_steps(scene)["measure"]


def restart_every(scene):
    """Time steps between restart files while measuring (a multiple of the sample interval)."""
    every = sample_every(scene)
    interval = scene.run.restart_interval or scene.run.measure_time / 10
    return every * max(1, round(interval / (every * timestep(scene))))


def mpi_ghost_damping_error(scene):
    """Relative error of the damping of plate-grain contacts across MPI rank boundaries.

    LIGGGHTS 3.8's pair_gran sends the rigid body's mass of ghost atoms as an int: the body
    mass M is truncated to floor(M), and where that is 0 (M < 1 kg) the bead's own mass is used.
    Damping scales as sqrt(m_eff), m_eff = m_g m / (m_g + m): this returns
    1 - sqrt(m_eff(truncated) / m_eff(M)) for the lightest bead (0 for serial-safe cases).
    """
    if n_grains(scene) == 0:
        return 0.0
    m_g = scene.grains.density * math.pi * scene.grains.diameter**3 / 6
    big = scene.plate.mass
    truncated = math.floor(big)
    if truncated < 1:
        truncated = float(geometry.bead_masses(plate_layer(scene), big, moment_of_inertia(scene)).min())

    def m_eff(m):
        return m_g * m / (m_g + m)

    return 1.0 - math.sqrt(m_eff(truncated) / m_eff(big))


def summary(scene):
    """Derived quantities as a JSON-ready dict (SI units; see the keys' names)."""
    layer = plate_layer(scene)
    steps = stage_steps(scene)
    ng, nf = n_grains(scene), n_floor_grains(scene)
    n_atoms = ng + nf + layer.n
    dt = timestep(scene)
    inertia = moment_of_inertia(scene)
    grain_mass = scene.grains.density * math.pi * scene.grains.diameter**3 / 6
    return {
        "n_grains": ng,
        "n_floor_grains": nf,
        "n_plate_beads": layer.n,
        "n_atoms": n_atoms,
        "grain_mass": grain_mass,
        "rayleigh_time": rayleigh_time(scene.grains),
        "timestep": dt,
        "timestep_fraction_of_rayleigh": dt / rayleigh_time(scene.grains),
        "sample_every_steps": sample_every(scene),
        "settle_steps": steps["settle"],
        "lay_steps": steps["lay"],
        "spinup_steps": steps["spinup"],
        "measure_steps": steps["measure"],
        "motor_start_step": motor_start_step(scene),
        "measure_start_step": measure_start_step(scene),
        "total_steps": measure_end_step(scene),
        "restart_every_steps": restart_every(scene),
        "n_samples": steps["measure"] // sample_every(scene),
        "plate_mass": scene.plate.mass,
        "plate_moment_of_inertia": inertia,
        "plate_bead_mass_mean": scene.plate.mass / layer.n,
        "normal_load": scene.plate.mass * GRAVITY,
        "spring_period": spring_period(scene),
        "expected_sliding_torque": expected_torque(scene) if ng else 0.0,
        "atom_steps": int(n_atoms * sum(steps.values())),
        "ranks": scene.numerics.ranks,
        "mpi_ghost_damping_error": mpi_ghost_damping_error(scene),
    }
