"""A scene's time step and its stages counted in steps: the Rayleigh time, the step asked for
and the one taken, the steps per sample, the chunks of the settling, laying and pre-shear, each
stage's length, the snapshot and restart intervals.

Pure formulas of a :class:`~couette_dem.scene.sections.Scene`, as :mod:`couette_dem.scene.derived`'s
(the grain, plate and geometry numbers, of which the spring period sets the step without
grains); :func:`couette_dem.scene.plan.make_plan` evaluates them once into the plan of a run.
"""

from __future__ import annotations

import math

from couette_dem.scene.apparatus import Grains
from couette_dem.scene.derived import smallest_grain, spring_period
from couette_dem.scene.sections import Scene


def rayleigh_time(grains: Grains) -> float:
    """Rayleigh time step (s) of the smallest grain: pi r sqrt(rho/G) / (0.1631 nu + 0.8766)."""
    shear_modulus = grains.youngs_modulus / (2 * (1 + grains.poisson_ratio))
    r = smallest_grain(grains) / 2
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


#: settling is checked this many times at most, evenly over ``run.settle_time``
SETTLE_CHECKS = 20


def settle_chunk(scene: Scene) -> int:
    """Time steps between two checks of the settling bed's rms speed."""
    return max(1, int(math.ceil(scene.run.settle_time / timestep(scene) / SETTLE_CHECKS)))


def lay_chunk(scene: Scene) -> int:
    """Time steps between two checks of whether the laid plate has landed (``run.lay_time``,
    the longest landing, over :data:`SETTLE_CHECKS`)."""
    return max(1, int(math.ceil(scene.run.lay_time / timestep(scene) / SETTLE_CHECKS)))


def preshear_chunk(scene: Scene) -> int:
    """Time steps of one pre-shear chunk (a whole number of sample intervals)."""
    every = sample_every(scene)
    return every * max(1, round(scene.prepare.chunk_time / (every * timestep(scene))))


def preshear_chunks(scene: Scene) -> int:
    """Most pre-shear chunks: ``prepare.preshear_time`` over the chunk, rounded up (0: none)."""
    if scene.prepare.preshear_time <= 0 or scene.cell.fill_height <= 0:
        return 0
    return int(math.ceil(scene.prepare.preshear_time / (preshear_chunk(scene) * timestep(scene)) - 1e-9))


def stage_steps(scene: Scene) -> dict[str, int]:
    """Time steps of each stage, in order: 'settle' (at most), 'lay', 'preshear' (at most),
    'spinup', 'measure' (0 where skipped). The first three prepare the bed; the measuring run
    (spin-up and measure) starts its clock at 0."""
    dt = timestep(scene)
    every = sample_every(scene)
    r = scene.run
    grains = scene.cell.fill_height > 0
    measure = every * max(1, round(r.measure_time / (every * dt)))
    return {
        "settle": settle_chunk(scene) * SETTLE_CHECKS if grains else 0,
        "lay": lay_chunk(scene) * SETTLE_CHECKS if grains else 0,
        "preshear": preshear_chunk(scene) * preshear_chunks(scene),
        "spinup": int(round(r.spinup_time / dt)),
        "measure": int(measure),
    }


def snapshot_every(scene: Scene, interval: float | None) -> int:
    """Time steps between snapshots ``interval`` s apart (a whole number of sample intervals, at
    least one), or 0 for none."""
    if interval is None:
        return 0
    every = sample_every(scene)
    return every * max(1, round(interval / (every * timestep(scene))))


def restart_every(scene: Scene) -> int:
    """Time steps between restart files while measuring (a multiple of the sample interval)."""
    every = sample_every(scene)
    interval = scene.run.restart_interval or scene.run.measure_time / 10
    return every * max(1, round(interval / (every * timestep(scene))))
