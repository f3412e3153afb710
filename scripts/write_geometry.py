"""Write a scene's generated geometry for inspection (ParaView, pyvista):

    python scripts/write_geometry.py SCENE.toml OUT_DIR

writes OUT_DIR/plate_beads.vtp (bead centres with their diameter and mass, kg), the channel's
wall_inner.stl, wall_outer.stl and wall_floor.stl, and floor_grains.vtp when the scene has a
rough bottom. The files in geometry/ were written this way from the default (paper) scene.
"""

import argparse
import sys
from pathlib import Path

import numpy as np
import pyvista as pv

from couette_dem import geometry
from couette_dem.scene import config, derived


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default=None, help="scene file (default: the paper's cell)")
    parser.add_argument("out", help="output folder")
    args = parser.parse_args(argv)
    scene = config.load_scene(args.scene) if args.scene else config.scene_from_dict({})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    layer = derived.plate_layer(scene)
    masses = geometry.bead_masses(layer, scene.plate.mass, derived.moment_of_inertia(scene))
    z = np.full(layer.n, scene.cell.fill_height + scene.grains.diameter)
    cloud = pv.PolyData(np.column_stack([layer.xy, z]))
    cloud["diameter_m"] = np.full(layer.n, layer.bead_diameter)
    cloud["mass_kg"] = masses
    cloud["role"] = np.zeros(layer.n, dtype=np.int32)
    cloud["role"][layer.drivers] = 1
    cloud["role"][layer.marker] = 2
    cloud.save(out / "plate_beads.vtp")
    c = scene.cell
    height = max(c.fill_height, scene.grains.diameter) + 4 * scene.grains.diameter
    paths = geometry.write_wall_meshes(out, c.inner_radius, c.outer_radius, height)
    if c.rough_bottom:
        floor = geometry.rough_floor(c.inner_radius, c.outer_radius, scene.grains.diameter, scene.run.seed)
        pv.PolyData(floor).save(out / "floor_grains.vtp")
    print(
        f"{layer.n} plate beads (marker {layer.marker}, drivers {[int(i) for i in layer.drivers]}), "
        f"walls {', '.join(p.name for p in paths.values())} in {out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
