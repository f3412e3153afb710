"""The data file and the wall meshes of a plan's initial state (SI units).

Atom types: 1 plate bead, 2 free grain, 3 floor grain (glued, or a still base's frozen grain).
Atom IDs: plate beads first (1..n_plate), then floor grains, then free grains.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from couette_dem import geometry
from couette_dem.common.files import MESH_FILES
from couette_dem.engine.templates import fmt_number

if TYPE_CHECKING:
    from couette_dem.scene.plan import Plan


def data_file_text(plan: Plan) -> str:
    """The LIGGGHTS data file (atom_style granular) of the plan's initial state.

    Plate beads carry per-bead densities chosen so that the rigid body has exactly the scene's
    mass and moment of inertia (:func:`geometry.bead_masses`).
    """
    g, p = plan.scene.grains, plan.scene.plate
    box = plan.box
    bead_volume = math.pi * p.bead_diameter**3 / 6
    header = [
        "couette_dem cell: plate beads, floor grains, free grains (SI units)",
        "",
        f"{plan.n_atoms} atoms",
        "4 atom types",
        "",
        f"{fmt_number(box[0])} {fmt_number(box[1])} xlo xhi",
        f"{fmt_number(box[2])} {fmt_number(box[3])} ylo yhi",
        f"{fmt_number(box[4])} {fmt_number(box[5])} zlo zhi",
        "",
        "Atoms",
        "",
    ]
    rows = []
    atom_id = 1
    for (x, y), m in zip(plan.layer.xy, plan.bead_masses):
        numbers = (p.bead_diameter, m / bead_volume, x, y, plan.plate_z)
        rows.append(f"{atom_id} 1 " + " ".join(fmt_number(v) for v in numbers))
        atom_id += 1
    floor_diameters = np.full(plan.n_floor, g.diameter)
    for kind, pts, diameters in ((3, plan.floor, floor_diameters), (2, plan.grains, plan.grain_diameters)):
        for (x, y, z), d in zip(pts, diameters):
            numbers = (d, g.density, x, y, z)
            rows.append(f"{atom_id} {kind} " + " ".join(fmt_number(v) for v in numbers))
            atom_id += 1
    return "\n".join(header + rows) + "\n"


def mesh_texts(plan: Plan) -> dict[str, str]:
    """The channel's wall meshes (ASCII STL written by meshio), file name -> text."""
    c = plan.scene.cell
    with tempfile.TemporaryDirectory(prefix="couette_mesh_") as tmp:
        paths = geometry.write_wall_meshes(Path(tmp), c.inner_radius, c.outer_radius, plan.box[5])
        return {MESH_FILES[name]: path.read_text() for name, path in paths.items()}
