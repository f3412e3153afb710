"""LIGGGHTS input files of a run, rendered from its :class:`~couette_dem.scene.plan.Plan`.

:func:`render_inputs` turns a plan into an :class:`~couette_dem.engine.templates.InputSet` (file
name -> content, in memory), written to a run folder by its ``write``; :func:`render_resume_inputs`
gives the deck that continues a killed run from a restart file. The deck is assembled from the
templates in ``liggghts_inputs/``, each filled strictly (:mod:`couette_dem.engine.templates`: a
placeholder without a value is an error, never silently left in the deck); the data file and
the meshes are :mod:`couette_dem.engine.data_file`'s. Only the blocks a scene needs are written:
no walls, fill or landing stage for the calibration case (no grains), meshes only when the scene
asks for them.

Atom types: 1 plate bead, 2 free grain, 3 floor grain (glued, or a still base's frozen grain), 4 wall material.
Atom IDs: plate beads first (1..n_plate), then floor grains, then free grains.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from couette_dem.common.files import (
    CONTACTS_FILE,
    DATA_FILE,
    DECK_FILE,
    MESH_FILES,
    PARTICLES_FILE,
    PREPARE_DECK_FILE,
    RESTART_ROOT,
    RESUME_DECK_FILE,
    TRACE_TEXT,
    WALL_CONTACTS_FILE,
)
from couette_dem.engine import trace
from couette_dem.engine.data_file import data_file_text, mesh_texts
from couette_dem.engine.decomposition import processors_line
from couette_dem.engine.neighbours import neighbour_values
from couette_dem.engine.templates import InputSet, fmt_number, render
from couette_dem.scene.apparatus import Grains
from couette_dem.scene.plan import Plan
from couette_dem.scene.rolling import DAMPED_MODELS, rolling_on

if TYPE_CHECKING:
    from couette_dem.engine.state import Bed


#: Largest Young's modulus (Pa) the engine accepts in SI units without 'hard_particles yes'
ENGINE_MAX_YOUNGS_MODULUS = 1.0e9


# ---------------------------------------------------------------- placeholder values
def _pair_matrix(grain_grain: float, grain_wall: float) -> str:
    """4x4 per-type-pair values: glass everywhere except pairs with the wall material (type 4)."""
    m = np.full((4, 4), grain_grain, dtype=float)
    m[3, :] = m[:, 3] = grain_wall
    return " ".join(fmt_number(v) for v in m.ravel())


def _rolling_values(grains: Grains) -> dict:
    """The rolling resistance's words (:mod:`couette_dem.scene.rolling`): the model after each
    ``model hertz tangential history`` (pair style and wall fixes) and its per-type-pair
    coefficients after the friction's; both empty with the model 'off', so that the deck is
    the one written before rolling resistance existed."""
    if not rolling_on(grains):
        return {"rolling_model": "", "rolling_lines": ""}
    properties = [("coefficientRollingFriction", grains.rolling_friction_coefficient)]
    if grains.rolling_friction in DAMPED_MODELS:
        properties.append(("coefficientRollingViscousDamping", grains.rolling_viscous_damping))
    lines = "".join(
        f"\nfix             m{n} all property/global {name} peratomtypepair 4 {_pair_matrix(value, value)}"
        for n, (name, value) in enumerate(properties, start=5)
        if value is not None  # (checked with the scene: a model has its coefficients)
    )
    return {"rolling_model": f" rolling_friction {grains.rolling_friction}", "rolling_lines": lines}


def _stiffness_guard(plan: Plan) -> str:
    """The engine refuses E outside [5e6, 1e9] Pa (a guard against unit mistakes). Below, the
    scene must say ``soft_particles`` (validated in config); above, real glass (~70 GPa) is
    meant, so 'hard_particles yes' is written."""
    if plan.scene.numerics.soft_particles:
        return "soft_particles  yes"
    if plan.scene.grains.youngs_modulus > ENGINE_MAX_YOUNGS_MODULUS:
        return "hard_particles  yes"
    return ""


def _spring_lines(plan: Plan) -> str:
    """The spring's three force fixes (see ``plate.in``), of the spring constant ``v_kappa``.

    Driver bead k sat at angle phi_k at plate angle 0; its deflection is the angle from the
    motor's direction a + phi_k to its own position, an atom-style variable of its own x, y.
    """
    xy = np.asarray(plan.layer.xy)[list(plan.layer.drivers)]
    r_d, k = fmt_number(plan.driver_radius), "v_kappa"
    lines = []
    for n, (x, y) in enumerate(xy, start=1):
        ph = fmt_number(math.atan2(y, x))
        c, s = f"cos(v_a+{ph})", f"sin(v_a+{ph})"
        lines += [
            f"variable        d{n} atom atan2({s}*x-{c}*y,{c}*x+{s}*y)",
            f"variable        fx{n} atom -{k}*v_d{n}*y/(3.0*{r_d}*{r_d})",
            f"variable        fy{n} atom {k}*v_d{n}*x/(3.0*{r_d}*{r_d})",
            f"fix             spring{n} driver{n} addforce v_fx{n} v_fy{n} 0.0",
        ]
    return "\n".join(lines)


def common_values(plan: Plan) -> dict:
    """Placeholder values shared by the blocks (all SI): the plan's values, formatted."""
    scene = plan.scene
    g, c, d = scene.grains, scene.cell, scene.drive
    dt = plan.timestep
    return {
        "processors": processors_line(plan),
        "data_file": DATA_FILE,
        "stiffness_guard_line": _stiffness_guard(plan),
        "skin": fmt_number(plan.neighbor_skin),
        **neighbour_values(scene.numerics),
        "E": fmt_number(g.youngs_modulus),
        "nu": fmt_number(g.poisson_ratio),
        "restitution_matrix": _pair_matrix(g.restitution, g.restitution),
        "friction_matrix": _pair_matrix(g.friction, g.wall_friction),
        **_rolling_values(g),
        "dt": fmt_number(dt),
        "gravity": fmt_number(plan.gravity),
        "inner_radius": fmt_number(c.inner_radius),
        "outer_radius": fmt_number(c.outer_radius),
        "progress_every": plan.progress_every,
        "settle_chunk": plan.settle_chunk,
        "settle_chunks": plan.settle_checks,
        "settle_speed": fmt_number(plan.settle_speed),
        "lay_chunk": plan.lay_chunk,
        "lay_chunks": plan.lay_checks,
        "lay_speed": fmt_number(plan.lay_speed),
        "landed_speed": fmt_number(plan.landed_speed),
        "lay_drag": fmt_number(plan.lay_drag),
        "grain_diameter": fmt_number(g.diameter),
        "grain_radius": fmt_number(g.diameter / 2),
        "bead_radius": fmt_number(scene.plate.bead_diameter / 2),
        "gap": fmt_number(plan.plate_gap),
        "vertical": "on" if plan.has_grains else "off",
        "vertical_text": " and moving vertically" if plan.has_grains else " (vertical motion held: no grains)",
        "driver1": plan.driver_ids[0],
        "driver2": plan.driver_ids[1],
        "driver3": plan.driver_ids[2],
        "marker": plan.marker_id,
        "kappa": fmt_number(d.spring_constant),
        "driver_radius": fmt_number(plan.driver_radius),
        "spring_lines": _spring_lines(plan),
        "motor_angle": f"{fmt_number(d.omega)}*(step-{plan.motor_start_step})*{fmt_number(dt)}",
        # theta's origin: deflection = omega0 t - theta with t = 0 when measuring starts
        "theta_offset": fmt_number(plan.spinup_angle),
        "spinup_steps": plan.steps["spinup"],
        "sample_every": plan.sample_every,
        "trace_file": TRACE_TEXT,
        "trace_line": trace.print_line(),
        # restart files while measuring, so that a killed run resumes
        "restart_line": f"restart         {plan.restart_every} {RESTART_ROOT}",
        "measure_end": plan.measure_end_step,
        "mesh_inner": MESH_FILES["inner"],
        "mesh_outer": MESH_FILES["outer"],
        "mesh_floor": MESH_FILES["floor"],
    }


# ---------------------------------------------------------------- decks
def _walls(plan: Plan, values: dict) -> str:
    return render("walls_mesh" if plan.scene.cell.walls == "mesh" else "walls_primitive", values)


def _motor(omega: float, start_angle: float, start_step: int, dt: float) -> str:
    """The motor angle (rad) as an engine formula: ``start_angle`` at ``start_step``, then omega0 t."""
    return f"{fmt_number(start_angle)}+{fmt_number(omega)}*(step-{start_step})*{fmt_number(dt)}"


def _from_restart(
    plan: Plan, v: dict, restart_file: str | Path, *, measuring: bool = True, freeze: bool = False
) -> list[str]:
    """Blocks that rebuild a cell from a restart file: every fix is defined again (the engine
    stores none of them), the grains integrated, lost atoms an error; with ``freeze`` (a
    measuring run from its bed) the still base (``freeze.in``) is made first, if the plan has one."""
    v = {**v, "restart_file": str(restart_file)}
    blocks = [render("init_restart", v), render("physics", v)]
    if freeze and plan.frozen_height > 0:
        blocks.append(render("freeze", {**v, "frozen_height": fmt_number(plan.frozen_height)}))
    if plan.has_grains:
        blocks += [_walls(plan, v), render("integrate", v), *_monitor_blocks(plan, v, measuring=measuring)]
    return blocks


#: The contact dump's compute: its columns, in the engine's fixed order (the overlap is the 16th).
CONTACTS_COMPUTE = "compute         contacts all pair/gran/local pos id force torque delta"


def _monitor_blocks(plan: Plan, v: dict, *, measuring: bool = False) -> list[str]:
    """The stability monitor (``monitor.in``), unless the scene turns it off or has no grains.

    The engine takes one ``compute pair/gran/local`` only: in a measuring deck with contact
    dumps the monitor defines theirs and reads its columns, else one of the centres, ids and overlap.
    """
    if not plan.monitor_every:
        return []
    # the poured grains are counted, moving or (in a measuring run's still base) frozen
    frozen = measuring and plan.frozen_height > 0
    v = {**v, "monitor_count": "count(grains)+count(frozen)" if frozen else "count(grains)"}
    if measuring and plan.contacts_every:
        pairs = {"pairs_compute_line": CONTACTS_COMPUTE, "pairs_compute": "contacts", "overlap_column": 16}
    else:
        pairs = {
            "pairs_compute_line": "compute         monitor_pairs all pair/gran/local pos id delta",
            "pairs_compute": "monitor_pairs",
            "overlap_column": 10,
        }
    return [render("monitor", {**v, **pairs, "monitor_every": plan.monitor_every})]


def _contact_blocks(plan: Plan, v: dict) -> list[str]:
    """Contact computes and dumps, if the scene asks, dumped from the measuring stage on. The
    engine accepts ``compute pair/gran/local`` only before a deck's first run, and the dumps'
    'every' variable only after a ``reset_timestep``."""
    if not plan.contacts_every:
        return []
    cv = {
        **v,
        "contacts_every": plan.contacts_every,
        "contacts_after_step": plan.measure_start_step,
        "contacts_file": CONTACTS_FILE,
        "wall_contacts_file": WALL_CONTACTS_FILE,
        # defined by the stability monitor when it runs (one pair/gran/local compute only)
        "contacts_compute_line": "" if plan.monitor_every else CONTACTS_COMPUTE,
    }
    blocks = [render("contacts", cv)]
    if plan.scene.cell.walls == "mesh":
        blocks.append(render("wall_contacts", cv))
    return blocks


def _particle_blocks(plan: Plan, v: dict) -> list[str]:
    """The particle dump, if the scene asks (defined where measuring starts)."""
    if not plan.particles_every:
        return []
    return [render("particles", {**v, "particles_every": plan.particles_every, "particles_file": PARTICLES_FILE})]


def build_prepare_deck(plan: Plan, bed_restart: str) -> str:
    """Text of the deck that prepares a bed: fill and settle, lay the plate, keep the state."""
    v = {**common_values(plan), "motor_angle": "0.0", "bed_restart": bed_restart}
    return "\n".join(
        [
            f"# couette_dem bed: {plan.n_grains} grains, {plan.n_plate} plate beads\n",
            render("init_data", v),
            render("physics", v),
            _walls(plan, v),
            *_monitor_blocks(plan, v),
            render("fill", v),
            render("plate", v),
            render("lay", v),
            render("bed_out", v),
        ]
    )


def build_preshear_deck(
    plan: Plan,
    restart_file: str,
    *,
    start_step: int,
    motor_angle: float,
    chunk_steps: int,
    trace_file: str,
    bed_restart: str,
) -> str:
    """Text of one pre-shear chunk: from a bed's restart file, the motor turns at
    ``prepare.omega`` through ``prepare.spring_constant`` for ``chunk_steps`` steps, the trace
    is appended to ``trace_file`` and the state kept in ``bed_restart``."""
    v = {
        **common_values(plan),
        "kappa": fmt_number(plan.preshear_spring_constant),
        "bed_restart": bed_restart,
        "trace_file": trace_file,
        "motor_angle": _motor(plan.preshear_omega, motor_angle, start_step, plan.timestep),
        "theta_offset": "0.0",
        "restart_line": "restart         0",
        "run_steps": chunk_steps,
        "run_upto": "",
        "reset_line": "",
    }
    return "\n".join(
        [
            "# couette_dem pre-shear chunk\n",
            *_from_restart(plan, v, restart_file, measuring=False),
            render("plate", v),
            render("measure", v),
            render("bed_out", v),
        ]
    )


def _bed_motor(plan: Plan, bed: Bed) -> dict:
    """The motor of a run from ``bed``: it starts at the bed's plate angle plus the preload's
    deflection delta0 (``plan.preload_angle``). theta's origin absorbs delta0 and the spin-up's
    turn, so that the trace keeps deflection = omega0 t - theta, t = 0 when measuring starts,
    with or without a preload."""
    start = bed.plate_angle + plan.preload_angle
    return {
        "motor_angle": _motor(plan.scene.drive.omega, start, 0, plan.timestep),
        "theta_offset": fmt_number(start + plan.spinup_angle),
    }


def build_deck(plan: Plan, bed: Bed | None = None) -> str:
    """Text of the measuring deck: from the prepared ``bed`` (a scene with grains; the clock
    starts at 0), or from the data file (the calibration case), then spin-up and measure."""
    v = common_values(plan)
    spinup = plan.steps["spinup"]
    if bed is None:
        if plan.has_grains:
            raise ValueError("a scene with grains is measured from a prepared bed")
        blocks = [
            f"# couette_dem deck: {plan.n_plate} plate beads, no grains\n",
            render("init_data", v),
            render("physics", v),
        ]
    else:
        v = {**v, **_bed_motor(plan, bed)}
        blocks = [
            f"# couette_dem deck: {plan.n_grains} grains, {plan.n_plate} plate beads, from bed {bed.key}\n",
            *_from_restart(plan, v, bed.restart, freeze=True),
        ]
    blocks.append(render("plate", v))
    # a run from a bed starts its clock at 0: reset_timestep after the last fix and before the
    # first run, the contact dumps after it (their 'every' variable is evaluated there)
    reset = render("reset_clock", v).strip() if bed is not None else ""
    reset = "\n".join([reset, *_contact_blocks(plan, v)]).strip()
    if spinup:
        blocks.append(render("spinup", {**v, "reset_line": reset}))
        reset = ""
    blocks += _particle_blocks(plan, v)
    blocks.append(render("measure", {**v, "run_steps": plan.steps["measure"], "run_upto": "", "reset_line": reset}))
    return "\n".join(blocks)


def build_resume_deck(
    plan: Plan, restart_file: str | Path, bed: Bed | None = None, *, run_to: int | None = None, before: str = ""
) -> str:
    """Text of a deck that continues the measuring stage from ``restart_file`` up to its end
    (or up to step ``run_to``), with the block ``before`` just before the measuring run.

    ``fix rigid`` and every other fix write nothing to restart files, so all are defined again;
    the body is rebuilt from the restored bead positions and velocities. ``bed`` is the run's
    prepared bed (its plate angle sets the motor's phase), None for the calibration case.
    """
    v = common_values(plan)
    if bed is not None:
        v = {**v, **_bed_motor(plan, bed)}
    blocks = [
        "# couette_dem resume deck\n",
        *_from_restart(plan, v, restart_file),
        render("plate", v),
        *_contact_blocks(plan, v),
        *_particle_blocks(plan, v),
        *([before] if before else []),
    ]
    end = v["measure_end"] if run_to is None else run_to
    blocks.append(render("measure", {**v, "run_steps": end, "run_upto": " upto", "reset_line": ""}))
    return "\n".join(blocks)


def render_prepare_inputs(plan: Plan, bed_restart: str) -> InputSet:
    """The input files that prepare a bed: data file, deck and (for mesh walls) the meshes."""
    files = {DATA_FILE: data_file_text(plan), PREPARE_DECK_FILE: build_prepare_deck(plan, bed_restart)}
    if plan.scene.cell.walls == "mesh":
        files.update(mesh_texts(plan))
    return InputSet(files=files, deck=PREPARE_DECK_FILE)


def render_inputs(plan: Plan, bed: Bed | None = None) -> InputSet:
    """The input files of a fresh measuring run (from ``bed`` when the scene has grains)."""
    files = {DECK_FILE: build_deck(plan, bed)}
    if bed is None:
        files[DATA_FILE] = data_file_text(plan)
    if plan.scene.cell.walls == "mesh" and plan.has_grains:
        files.update(mesh_texts(plan))
    return InputSet(files=files, deck=DECK_FILE)


def render_resume_inputs(plan: Plan, restart_file: str | Path, bed: Bed | None = None) -> InputSet:
    """The deck that resumes a run from ``restart_file`` (relative to the run folder)."""
    return InputSet(files={RESUME_DECK_FILE: build_resume_deck(plan, restart_file, bed)}, deck=RESUME_DECK_FILE)
