"""The numbers of a plan, each computed once (:func:`couette_dem.scene.plan.make_plan` gathers them):
its schedule (time step, stage lengths, chunks and intervals, in steps), its plate, drive and lay
numbers (SI), with the defaults that are the plan's own, and the limits a run is watched against.
The formulas are :mod:`couette_dem.scene.time_steps`' (the schedule) and
:mod:`couette_dem.scene.derived`'s (the rest).
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from couette_dem.scene import derived, stability, time_steps
from couette_dem.scene.sections import Scene

#: Neighbour-list skin of the engine when the scene gives none (``numerics.neighbor_skin``), in
#: grain diameters (assumption).
NEIGHBOR_SKIN = 0.25

#: Clearance between the laid plate's beads and the bed's top layer when the scene gives none
#: (``plate.gap``), in grain diameters (assumption).
PLATE_GAP = 0.1

#: The laid plate counts as landed once its vertical speed is below this fraction of the lay
#: speed (:func:`derived.lay_speed`) (assumption: a twentieth, nearly at rest).
LANDED_SPEED_FRACTION = 0.05

#: Progress lines the engine prints over the longer of its preparing and measuring runs.
PROGRESS_LINES = 200


def schedule(scene: Scene, has_grains: bool) -> dict[str, Any]:
    """The plan's time step, stage lengths, chunks and intervals (steps), each computed once."""
    dt = time_steps.timestep(scene)
    steps = time_steps.stage_steps(scene)
    interval = scene.numerics.monitor_interval
    longest = max(steps["spinup"] + steps["measure"], steps["settle"] + steps["lay"])
    return {
        "rayleigh_time": time_steps.rayleigh_time(scene.grains),
        "timestep": dt,
        "sample_every": time_steps.sample_every(scene),
        "steps": MappingProxyType(steps),
        "restart_every": time_steps.restart_every(scene),
        "monitor_every": max(1, round(interval / dt)) if has_grains and interval > 0 else 0,
        "particles_every": time_steps.snapshot_every(scene, scene.output.particles_every),
        "contacts_every": time_steps.snapshot_every(scene, scene.output.contacts_every),
        "progress_every": max(1, longest // PROGRESS_LINES),
        "settle_chunk": time_steps.settle_chunk(scene),
        "settle_checks": time_steps.SETTLE_CHECKS,
        "settle_speed": derived.settle_speed(scene),
        "lay_chunk": time_steps.lay_chunk(scene),
        "lay_checks": time_steps.SETTLE_CHECKS,
        "preshear_chunk": time_steps.preshear_chunk(scene),
        "preshear_chunks": time_steps.preshear_chunks(scene),
        "spinup_angle": scene.drive.omega * steps["spinup"] * dt,
    }


def physics(scene: Scene) -> dict[str, Any]:
    """The plan's plate, drive, lay and contact numbers (SI), each computed once."""
    g, n, p, d, pre = scene.grains, scene.numerics, scene.plate, scene.drive, scene.prepare
    lay_speed = derived.lay_speed(scene)
    return {
        "inertia": derived.moment_of_inertia(scene),
        "spring_period": derived.spring_period(scene),
        "gravity": derived.GRAVITY,
        "normal_load": p.mass * derived.GRAVITY,
        "effective_radius": derived.effective_radius(scene),
        "expected_torque": derived.expected_torque(scene),
        "preload_angle": derived.preload_angle(scene),
        "neighbor_skin": n.neighbor_skin if n.neighbor_skin is not None else NEIGHBOR_SKIN * g.diameter,
        "rim_margin": derived.rim_margin(scene) if p.arrangement == "random" else None,
        "lay_speed": lay_speed,
        "landed_speed": LANDED_SPEED_FRACTION * lay_speed,
        "plate_gap": p.gap if p.gap is not None else PLATE_GAP * g.diameter,
        "preshear_omega": pre.omega if pre.omega is not None else d.omega,
        "preshear_spring_constant": pre.spring_constant if pre.spring_constant is not None else d.spring_constant,
        "frozen_height": derived.frozen_height(scene),
        "n_frozen_grains": derived.n_frozen_grains(scene),
    }


def limits(scene: Scene, n_grains: int, box: tuple, timestep: float, rayleigh_time: float) -> stability.Limits:
    """The limits a run of ``scene`` is watched against (see :class:`~couette_dem.scene.plan.Plan`)."""
    hint = (
        f"the step is {timestep / rayleigh_time:.3g} Rayleigh times ({timestep:.4g} s): lower "
        "numerics.timestep_fraction or numerics.timestep, or soften the grains (grains.youngs_modulus)"
    )
    return stability.Limits(
        n_grains=n_grains,
        max_overlap=scene.numerics.max_overlap * derived.smallest_grain(scene.grains),
        max_rms_speed=stability.speed_bound(
            box[5] - box[4], scene.drive.omega * scene.cell.outer_radius, derived.GRAVITY
        ),
        timestep=timestep,
        hint=hint,
    )
