"""LIGGGHTS input decks for a scene, from the templates in ``liggghts_inputs/``.

A deck is assembled from blocks, each a template filled by strict substitution: a placeholder
``@{name}`` without a value is an error (:class:`DeckTemplateError`), never silently left in the
deck. ``@`` is used as delimiter because LIGGGHTS itself expands ``$name`` and ``${name}``.
Only the blocks a scene needs are written: no walls, fill or landing stage for the calibration
case (no grains), meshes only when the scene asks for them.

Atom types: 1 plate bead, 2 free grain, 3 floor grain (glued), 4 wall material.
Atom IDs: plate beads first (1..n_plate), then floor grains, then free grains.
"""

import math
import string
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from . import derived, geometry

DATA_FILE = "cell.data"
DECK_FILE = "in.couette"
RESUME_DECK_FILE = "in.couette.resume"
TRACE_TEXT = "trace.txt"
RESTART_DIR = "restart"
RESTART_ROOT = "restart/state.*.restart"

#: trace.txt columns, as printed by the measure block
TRACE_COLUMNS = ("step", "theta", "omega", "deflection", "contact_torque", "plate_height")


class DeckTemplateError(KeyError):
    """A template placeholder has no value (a bug in the deck writer, never a user error)."""


class _AtTemplate(string.Template):
    delimiter = "@"


def template_text(name):
    """Text of the template ``liggghts_inputs/<name>.in``."""
    return resources.files("couette_dem.liggghts_inputs").joinpath(f"{name}.in").read_text()


def render(name, values):
    """Fill template ``name`` strictly: every ``@{key}`` must be in ``values``."""
    try:
        return _AtTemplate(template_text(name)).substitute(values)
    except KeyError as err:
        raise DeckTemplateError(f"template {name}.in needs a value for @{{{err.args[0]}}}") from None


@dataclass
class CellData:
    """What the data file holds, for the deck and for provenance.

    Attributes
    ----------
    n_plate, n_floor, n_grains : int
        Atom counts by kind.
    marker_id : int
        Atom ID of the plate's marker bead (on the +x axis at the start).
    driver_ids : tuple of int
        Atom IDs of the three beads carrying the spring force.
    driver_radius : float
        Their distance from the axis (m).
    plate_z : float
        Height of the plate bead centres as written (m).
    box : tuple of float
        xlo, xhi, ylo, yhi, zlo, zhi (m).
    """

    n_plate: int
    n_floor: int
    n_grains: int
    marker_id: int
    driver_ids: tuple
    driver_radius: float
    plate_z: float
    box: tuple = field(default=())


def _fmt(x):
    return repr(float(x))


def cell_layout(scene):
    """Counts, IDs, plate height and box of the scene's initial state, without writing a file."""
    c, g, p = scene.cell, scene.grains, scene.plate
    layer = derived.plate_layer(scene)
    n_grains = derived.n_grains(scene)
    gap = p.gap if p.gap is not None else g.diameter
    if n_grains:
        top = geometry.pour_height(c.inner_radius, c.outer_radius, n_grains, g.diameter, derived.floor_height(scene))
        plate_z = top + gap + p.bead_diameter / 2
    else:
        plate_z = p.bead_diameter
    margin = 2 * max(g.diameter, p.bead_diameter)
    box = (-c.outer_radius - margin, c.outer_radius + margin, -c.outer_radius - margin,
           c.outer_radius + margin, -margin, plate_z + max(0.5 * plate_z, 20 * g.diameter))
    return CellData(
        n_plate=layer.n, n_floor=derived.n_floor_grains(scene), n_grains=n_grains,
        marker_id=layer.marker + 1, driver_ids=tuple(int(i) + 1 for i in layer.drivers),
        driver_radius=layer.driver_radius, plate_z=plate_z, box=box,
    )


def write_data_file(path, scene):
    """Write the LIGGGHTS data file (atom_style granular) of the scene's initial state.

    Plate beads carry per-bead densities chosen so that the rigid body has exactly the scene's
    mass and moment of inertia (:func:`geometry.bead_masses`).

    Returns
    -------
    CellData
    """
    c, g, p = scene.cell, scene.grains, scene.plate
    info = cell_layout(scene)
    layer = derived.plate_layer(scene)
    masses = geometry.bead_masses(layer, p.mass, derived.moment_of_inertia(scene))
    bead_volume = math.pi * p.bead_diameter**3 / 6
    floor = (geometry.rough_floor(c.inner_radius, c.outer_radius, g.diameter, scene.run.seed)
             if info.n_floor else np.zeros((0, 3)))
    grains = geometry.pour_positions(c.inner_radius, c.outer_radius, info.n_grains, g.diameter, scene.run.seed,
                                     derived.floor_height(scene))
    box = info.box
    lines = [
        "couette_dem cell: plate beads, floor grains, free grains (SI units)",
        "",
        f"{layer.n + len(floor) + len(grains)} atoms",
        "4 atom types",
        "",
        f"{_fmt(box[0])} {_fmt(box[1])} xlo xhi",
        f"{_fmt(box[2])} {_fmt(box[3])} ylo yhi",
        f"{_fmt(box[4])} {_fmt(box[5])} zlo zhi",
        "",
        "Atoms",
        "",
    ]
    rows = []
    atom_id = 1
    for (x, y), m in zip(layer.xy, masses):
        rows.append(f"{atom_id} 1 {_fmt(p.bead_diameter)} {_fmt(m / bead_volume)} {_fmt(x)} {_fmt(y)} "
                    f"{_fmt(info.plate_z)}")
        atom_id += 1
    for kind, pts in ((3, floor), (2, grains)):
        for x, y, z in pts:
            rows.append(f"{atom_id} {kind} {_fmt(g.diameter)} {_fmt(g.density)} {_fmt(x)} {_fmt(y)} {_fmt(z)}")
            atom_id += 1
    Path(path).write_text("\n".join(lines + rows) + "\n")
    return info


def _pair_matrix(grain_grain, grain_wall):
    """4x4 per-type-pair values: glass everywhere except pairs with the wall material (type 4)."""
    m = np.full((4, 4), grain_grain, dtype=float)
    m[3, :] = m[:, 3] = grain_wall
    return " ".join(_fmt(v) for v in m.ravel())


#: Largest Young's modulus (Pa) the engine accepts in SI units without 'hard_particles yes'
ENGINE_MAX_YOUNGS_MODULUS = 1.0e9


def _stiffness_guard(scene):
    """The engine refuses E outside [5e6, 1e9] Pa (a guard against unit mistakes). Below, the
    scene must say ``soft_particles`` (validated in config); above, real glass (~70 GPa) is
    meant, so 'hard_particles yes' is written."""
    if scene.numerics.soft_particles:
        return "soft_particles  yes"
    if scene.grains.youngs_modulus > ENGINE_MAX_YOUNGS_MODULUS:
        return "hard_particles  yes"
    return ""


def _processors(ranks):
    # split the annulus in the plane only: the bed is shallow compared with its width
    if ranks == 1:
        return "1 1 1"
    return "* * 1"


def common_values(scene, data):
    """Placeholder values shared by the blocks (all SI)."""
    g, c, d = scene.grains, scene.cell, scene.drive
    steps = derived.stage_steps(scene)
    dt = derived.timestep(scene)
    motor_start = derived.motor_start_step(scene)
    grains = data.n_grains > 0
    total = derived.measure_end_step(scene)
    return {
        "processors": _processors(scene.numerics.ranks),
        "data_file": DATA_FILE,
        "stiffness_guard_line": _stiffness_guard(scene),
        "skin": _fmt(scene.numerics.neighbor_skin or 0.25 * g.diameter),
        "E": _fmt(g.youngs_modulus),
        "nu": _fmt(g.poisson_ratio),
        "restitution_matrix": _pair_matrix(g.restitution, g.restitution),
        "friction_matrix": _pair_matrix(g.friction, g.wall_friction),
        "dt": _fmt(dt),
        "inner_radius": _fmt(c.inner_radius),
        "outer_radius": _fmt(c.outer_radius),
        "progress_every": max(1, total // 200),
        "settle_steps": steps["settle"],
        "lay_steps": steps["lay"],
        "gap": _fmt(scene.plate.gap if scene.plate.gap is not None else g.diameter),
        "vertical": "on" if grains else "off",
        "vertical_text": " and moving vertically" if grains else " (vertical motion held: no grains)",
        "driver1": data.driver_ids[0],
        "driver2": data.driver_ids[1],
        "driver3": data.driver_ids[2],
        "marker": data.marker_id,
        "kappa": _fmt(d.spring_constant),
        "driver_radius": _fmt(data.driver_radius),
        "motor_angle_lay": "0.0",
        "motor_angle": f"{_fmt(d.omega)}*(step-{motor_start})*{_fmt(dt)}",
        # theta's origin: deflection = omega0 t - theta with t = 0 when measuring starts
        "theta_offset": _fmt(d.omega * steps["spinup"] * dt),
        "spinup_steps": steps["spinup"],
        "sample_every": derived.sample_every(scene),
        "trace_file": TRACE_TEXT,
        "restart_every": derived.restart_every(scene),
        "restart_root": RESTART_ROOT,
        "measure_end": derived.measure_end_step(scene),
        "mesh_inner": "wall_inner.stl",
        "mesh_outer": "wall_outer.stl",
        "mesh_floor": "wall_floor.stl",
    }


def _walls(scene, values):
    if scene.cell.walls == "mesh":
        return render("walls_mesh", values)
    return render("walls_primitive", values)


def build_deck(scene, data):
    """Text of the deck of a fresh run: fill, lay, shear and measure (only the stages needed)."""
    v = common_values(scene, data)
    grains = data.n_grains > 0
    blocks = [f"# couette_dem deck: {data.n_grains} grains, {data.n_plate} plate beads\n",
              render("init_data", v), render("physics", v)]
    if grains:
        blocks.append(_walls(scene, v))
        blocks.append(render("fill", v))
        blocks.append(render("plate", {**v, "motor_angle": v["motor_angle_lay"]}))
        blocks.append(render("lay", v))
        # the motor starts: redefine the angle (equal-style variables can be redefined)
        blocks.append(f"variable        a equal {v['motor_angle']}\n")
    else:
        blocks.append(render("plate", v))
    steps = derived.stage_steps(scene)
    if steps["spinup"]:
        blocks.append(render("spinup", v))
    blocks.append(render("measure", {**v, "run_steps": steps["measure"], "run_upto": ""}))
    return "\n".join(blocks)


def build_resume_deck(scene, data, restart_file):
    """Text of a deck that continues the measuring stage from ``restart_file`` up to its end.

    ``fix rigid`` and every other fix write nothing to restart files, so all are defined again;
    the body is rebuilt from the restored bead positions and velocities.
    """
    v = common_values(scene, data)
    v["restart_file"] = str(restart_file)
    grains = data.n_grains > 0
    blocks = ["# couette_dem resume deck\n", render("init_restart", v), render("physics", v)]
    if grains:
        blocks.append(_walls(scene, v))
        blocks.append("fix             integrate grains nve/sphere\n")
        blocks.append("thermo_modify   lost error norm no\n")
    blocks.append(render("plate", v))
    blocks.append(render("measure", {**v, "run_steps": v["measure_end"], "run_upto": " upto"}))
    return "\n".join(blocks)
