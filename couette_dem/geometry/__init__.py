"""Generated geometry: the plate's glued bead layer, the poured bed, the rough floor, wall meshes.

All functions are pure: they take numbers (SI units) and return arrays; writing files is left to
:mod:`couette_dem.engine.deck` (data files) and :func:`write_wall_meshes` (STL via meshio).

Coordinates: the cell axis is the z axis, the floor is z = 0.

Two families of arrangements:

- ordered (the first version, kept as an option): the plate's beads on concentric rings
  (:func:`plate_layer`), the pour on a jittered square lattice in layers (:func:`pour_positions`),
  the rough floor a jittered hexagonal layer (:func:`rough_floor`). Adjacent rings hold
  different numbers of beads, so they drift in and out of registry: the roughness under the
  plate repeats n_{k+1} - n_k ~ 5-6 times a turn. The lattice pour settles into layers.
- random (the faithful arrangement, meant as the scenes' default): beads glued at random
  (:func:`random_plate_layer`), a random loose pour of mono- or polydisperse grains
  (:func:`random_pour_positions`, :func:`grain_diameters`), a random rough floor
  (:func:`random_rough_floor`). The glued layers are made by random sequential addition (RSA) of
  non-overlapping discs, then hole filling, so that no grain passes through the plate's layer
  and none touches the bare floor.

:func:`angular_density_spectrum` and :func:`angular_roughness_spectrum` measure periodicity in
theta; :func:`largest_gaps` finds the largest holes of a layer; :func:`bead_masses` gives the
per-bead masses of a plate of any layout with its centre of mass on the axis.

Modules (every public name is re-exported here: ``geometry.random_plate_layer`` etc.):

- :mod:`.constants`: defaults and limits (ring and lattice spacings, coverages, the passage
  margin, polydispersity, pour packing and gap), with their sources.
- :mod:`.packing`: placement shared by the plate, the floor and the pour: points in an annulus,
  random sequential addition on a cell grid, the hole search (:func:`largest_gaps`) and hole
  filling.
- :mod:`.layers`: :class:`PlateLayer`, the ring layer (:func:`plate_layer`), the random layer
  with its rim rows (:func:`random_plate_layer`), :func:`layer_coverage`.
- :mod:`.masses`: per-bead masses with exact mass, moment of inertia and centre of mass
  (:func:`bead_masses`), and the reachable range of inertia (:func:`inertia_bounds`).
- :mod:`.floor`: the glued rough floors (:func:`rough_floor`, :func:`random_rough_floor`).
- :mod:`.bed`: the poured bed: grain counts, diameters and volumes, the lattice and the random
  pour and their heights.
- :mod:`.spectra`: angular spectra of a layer's density and roughness.
- :mod:`.meshes`: triangulated walls and their STL files.
- :mod:`.wedge`: the rim clearances at which a grain can be wedged against a wall
  (:func:`rim_wedge`).

Dependencies run one way: constants <- packing <- layers, floor, bed; masses, spectra, meshes and
wedge stand alone.
"""

from .bed import (
    bed_grain_count,
    grain_diameters,
    mean_grain_volume,
    polydisperse_grain_count,
    pour_height,
    pour_positions,
    random_pour_height,
    random_pour_positions,
)
from .constants import (
    FLOOR_COVERAGE,
    PASSAGE_MARGIN,
    PLATE_COVERAGE,
    PLATE_COVERAGE_MAX,
    POLYDISPERSITY_MAX,
    POUR_GAP,
    POUR_PACKING,
    POUR_PACKING_MAX,
    POUR_SPACING,
    RING_SPACING,
    RSA_DISC_SATURATION,
)
from .floor import random_rough_floor, rough_floor
from .layers import PlateLayer, layer_coverage, plate_layer, random_plate_layer
from .masses import bead_masses, inertia_bounds
from .meshes import annulus_mesh, cylinder_mesh, write_wall_meshes
from .packing import largest_gaps
from .spectra import angular_density_spectrum, angular_roughness_spectrum
from .wedge import ClearanceRange, RimWedge, rim_wedge

__all__ = [
    # constants
    "FLOOR_COVERAGE",
    "PASSAGE_MARGIN",
    "PLATE_COVERAGE",
    "PLATE_COVERAGE_MAX",
    "POLYDISPERSITY_MAX",
    "POUR_GAP",
    "POUR_PACKING",
    "POUR_PACKING_MAX",
    "POUR_SPACING",
    "RING_SPACING",
    "RSA_DISC_SATURATION",
    # wedge
    "ClearanceRange",
    # layers
    "PlateLayer",
    "RimWedge",
    # spectra
    "angular_density_spectrum",
    "angular_roughness_spectrum",
    "annulus_mesh",
    # masses
    "bead_masses",
    # bed
    "bed_grain_count",
    # meshes
    "cylinder_mesh",
    "grain_diameters",
    "inertia_bounds",
    # packing
    "largest_gaps",
    "layer_coverage",
    "mean_grain_volume",
    "plate_layer",
    "polydisperse_grain_count",
    "pour_height",
    "pour_positions",
    "random_plate_layer",
    "random_pour_height",
    "random_pour_positions",
    "random_rough_floor",
    "rim_wedge",
    # floor
    "rough_floor",
    "write_wall_meshes",
]
