"""Generated geometry: the plate's glued bead layer, the poured bed, the rough floor, wall meshes.

All functions are pure: they take numbers (SI units) and return arrays; writing files is left to
:mod:`couette_dem.deck` (data files) and :func:`write_wall_meshes` (STL via meshio).

Coordinates: the cell axis is the z axis, the floor is z = 0.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

#: Radial spacing of the rings of the glued layer, in bead diameters: that of a hexagonal layer,
#: so that no grain fits between two rings.
RING_SPACING = math.sqrt(3.0) / 2.0

#: Lattice spacing of the poured bed, in grain diameters: loose enough that no two grains touch
#: at insertion, dense enough that the pour is short.
POUR_SPACING = 1.08


@dataclass
class PlateLayer:
    """The glued bead layer of the plate.

    Attributes
    ----------
    xy : ndarray, shape (n, 2)
        Bead centres in the plane (m), relative to the cell axis.
    marker : int
        Index of the marker bead, at angle 0 (on the +x axis); the deck reads the plate angle
        from it.
    drivers : ndarray of int, shape (3,)
        Three beads of one ring, 120 degrees apart (the marker among them), which carry the
        spring's tangential forces.
    driver_radius : float
        Radius of the driver ring (m).
    bead_diameter : float
        Diameter of every bead (m).
    """

    xy: np.ndarray
    marker: int
    drivers: np.ndarray
    driver_radius: float
    bead_diameter: float

    @property
    def n(self):
        return len(self.xy)

    @property
    def radius2(self):
        """Squared distance of each bead from the axis (m2)."""
        return np.einsum("ij,ij->i", self.xy, self.xy)


def plate_layer(inner_radius, outer_radius, clearance, bead_diameter):
    """Lay the plate's beads on concentric rings that fill the channel less the clearance.

    Parameters
    ----------
    inner_radius, outer_radius : float
        Channel wall radii (m).
    clearance : float
        Gap between the outermost bead surface and each wall (m).
    bead_diameter : float
        Bead diameter (m).

    Returns
    -------
    PlateLayer
    """
    d = bead_diameter
    r_lo = inner_radius + clearance + d / 2
    r_hi = outer_radius - clearance - d / 2
    if r_hi < r_lo - 1e-12:
        raise ValueError("the bead layer does not fit between the walls")
    n_rings = int(math.floor((r_hi - r_lo) / (RING_SPACING * d) + 1e-9)) + 1
    radii = np.array([0.5 * (r_lo + r_hi)]) if n_rings == 1 else np.linspace(r_lo, r_hi, n_rings)
    k_drive = n_rings // 2
    blocks, start = [], 0
    for k, r in enumerate(radii):
        n_k = int(math.floor(2 * math.pi * r / d + 1e-9))
        if k == k_drive:
            n_k -= n_k % 3  # three drivers 120 degrees apart on this ring
            offset = 0.0  # the marker sits at angle 0
            drive_start, drive_n = start, n_k
        else:
            offset = 0.5 * (k % 2) * 2 * math.pi / n_k  # stagger neighbouring rings
        phi = offset + 2 * math.pi * np.arange(n_k) / n_k
        blocks.append(np.column_stack([r * np.cos(phi), r * np.sin(phi)]))
        start += n_k
    xy = np.vstack(blocks)
    drivers = drive_start + np.array([0, drive_n // 3, 2 * drive_n // 3])
    return PlateLayer(xy=xy, marker=int(drive_start), drivers=drivers,
                      driver_radius=float(radii[k_drive]), bead_diameter=d)


def inertia_bounds(layer, mass):
    """Open range of moments of inertia (kg m2) reachable with positive bead masses.

    Each bead of mass m_i at distance r_i contributes m_i (r_i^2 + 0.4 a^2) (a = bead radius).
    """
    s = layer.radius2 + 0.4 * (layer.bead_diameter / 2) ** 2
    return mass * float(s.min()), mass * float(s.max())


def bead_masses(layer, mass, moment_of_inertia):
    """Per-bead masses (kg) summing to ``mass`` whose moment of inertia is ``moment_of_inertia``.

    The masses are m_i proportional to exp(c s_i), s_i = r_i^2 + 0.4 a^2, with c found by root
    finding: positive for every c, equal on a ring (so the centre of mass stays on the axis), and
    spanning the whole reachable range of :func:`inertia_bounds`.

    Raises
    ------
    ValueError
        If the target lies outside the reachable range.
    """
    s = layer.radius2 + 0.4 * (layer.bead_diameter / 2) ** 2
    target = moment_of_inertia / mass
    if not s.min() < target < s.max():
        if np.ptp(s) < 1e-15 * s.max() and math.isclose(target, s[0], rel_tol=1e-9):
            return np.full(layer.n, mass / layer.n)
        raise ValueError("moment of inertia out of reach")
    scale = 1.0 / np.ptp(s)
    u = (s - s.min()) * scale

    def weights(c):
        e = c * u
        return np.exp(e - e.max())  # shifted: no overflow for large |c|

    def mean_s(c):
        w = weights(c)
        return float(np.sum(w * s) / np.sum(w)) - target

    lo, hi = -1.0, 1.0
    while mean_s(lo) > 0:
        lo *= 2
    while mean_s(hi) < 0:
        hi *= 2
    c = brentq(mean_s, lo, hi, xtol=1e-14, rtol=1e-14, maxiter=500)
    w = weights(c)
    return mass * w / w.sum()


def _annulus_grid(r_lo, r_hi, spacing, rng, hexagonal):
    """Points of a square or hexagonal grid (m) inside the annulus r_lo <= r <= r_hi."""
    dy = spacing * (RING_SPACING if hexagonal else 1.0)
    ys = np.arange(-r_hi, r_hi + 1e-12, dy)
    pts = []
    for j, y in enumerate(ys):
        shift = 0.5 * spacing * (j % 2) if hexagonal else 0.0
        xs = np.arange(-r_hi + shift, r_hi + 1e-12, spacing)
        pts.append(np.column_stack([xs, np.full_like(xs, y)]))
    pts = np.vstack(pts)
    # a random rotation of the grid, so that no direction of the cell is special
    a = rng.uniform(0, 2 * math.pi)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    pts = pts @ rot.T
    r = np.hypot(pts[:, 0], pts[:, 1])
    return pts[(r >= r_lo) & (r <= r_hi)]


def rough_floor(inner_radius, outer_radius, diameter, seed):
    """Grains glued to the floor: a jittered hexagonal layer touching z = 0 (positions in m)."""
    rng = np.random.default_rng([seed, 1])
    a = diameter / 2
    xy = _annulus_grid(inner_radius + a, outer_radius - a, 1.02 * diameter, rng, hexagonal=True)
    z = np.full(len(xy), a)
    return np.column_stack([xy, z])


def bed_grain_count(inner_radius, outer_radius, fill_height, diameter, packing, floor_height=0.0):
    """Number of grains that fill the annulus to ``fill_height`` at volume fraction ``packing``."""
    if fill_height <= 0:
        return 0
    volume = math.pi * (outer_radius**2 - inner_radius**2) * max(fill_height - floor_height, 0.0)
    return int(round(packing * volume / (math.pi * diameter**3 / 6)))


def pour_positions(inner_radius, outer_radius, n_grains, diameter, seed, floor_height=0.0):
    """Grain centres (m), shape (n_grains, 3), on a loose jittered lattice ready to settle.

    Layers of a square lattice of spacing :data:`POUR_SPACING` d are stacked from the floor up;
    the last layer is a random subset, so exactly ``n_grains`` grains are placed. Jitter of
    +-2 % of d breaks the lattice's symmetry without creating overlaps.
    """
    if n_grains == 0:
        return np.zeros((0, 3))
    rng = np.random.default_rng([seed, 2])
    d = diameter
    s = POUR_SPACING * d
    layer = _annulus_grid(inner_radius + 0.55 * d, outer_radius - 0.55 * d, s, rng, hexagonal=False)
    if len(layer) == 0:
        raise ValueError("the channel is too narrow for one grain")
    n_layers = -(-n_grains // len(layer))
    out = []
    for k in range(n_layers):
        take = min(len(layer), n_grains - k * len(layer))
        idx = np.sort(rng.choice(len(layer), size=take, replace=False)) if take < len(layer) else np.arange(take)
        z = floor_height + 0.55 * d + k * s
        xy = layer[idx]
        out.append(np.column_stack([xy, np.full(take, z)]))
    pos = np.vstack(out)
    pos += rng.uniform(-0.02 * d, 0.02 * d, size=pos.shape)
    return pos


def pour_height(inner_radius, outer_radius, n_grains, diameter, floor_height=0.0):
    """Height (m) of the top of the loose poured lattice of :func:`pour_positions`."""
    if n_grains == 0:
        return floor_height
    rng = np.random.default_rng(0)
    per_layer = len(_annulus_grid(inner_radius + 0.55 * diameter, outer_radius - 0.55 * diameter,
                                  POUR_SPACING * diameter, rng, hexagonal=False))
    n_layers = -(-n_grains // max(per_layer, 1))
    return floor_height + 0.55 * diameter + (n_layers - 1) * POUR_SPACING * diameter + 0.5 * diameter


def cylinder_mesh(radius, z_lo, z_hi, n_segments=96):
    """Triangulated open cylinder about z: (points (m), triangles) for meshio."""
    phi = 2 * math.pi * np.arange(n_segments) / n_segments
    ring = np.column_stack([radius * np.cos(phi), radius * np.sin(phi)])
    pts = np.vstack([np.column_stack([ring, np.full(n_segments, z_lo)]),
                     np.column_stack([ring, np.full(n_segments, z_hi)])])
    i = np.arange(n_segments)
    j = (i + 1) % n_segments
    tris = np.vstack([np.column_stack([i, j, i + n_segments]),
                      np.column_stack([j, j + n_segments, i + n_segments])])
    return pts, tris


def annulus_mesh(inner_radius, outer_radius, z, n_segments=96):
    """Triangulated flat annulus at height z: (points (m), triangles) for meshio."""
    phi = 2 * math.pi * np.arange(n_segments) / n_segments
    inner = np.column_stack([inner_radius * np.cos(phi), inner_radius * np.sin(phi), np.full(n_segments, z)])
    outer = np.column_stack([outer_radius * np.cos(phi), outer_radius * np.sin(phi), np.full(n_segments, z)])
    pts = np.vstack([inner, outer])
    i = np.arange(n_segments)
    j = (i + 1) % n_segments
    tris = np.vstack([np.column_stack([i, j, i + n_segments]),
                      np.column_stack([j, j + n_segments, i + n_segments])])
    return pts, tris


def write_wall_meshes(folder, inner_radius, outer_radius, height, n_segments=96):
    """Write the channel's inner wall, outer wall and floor as STL files (via meshio).

    Returns
    -------
    dict
        name ('inner', 'outer', 'floor') -> path of the STL file written.
    """
    import meshio

    paths = {}
    parts = {
        "inner": cylinder_mesh(inner_radius, 0.0, height, n_segments),
        "outer": cylinder_mesh(outer_radius, 0.0, height, n_segments),
        "floor": annulus_mesh(inner_radius, outer_radius, 0.0, n_segments),
    }
    for name, (pts, tris) in parts.items():
        path = folder / f"wall_{name}.stl"
        meshio.write(path, meshio.Mesh(pts, [("triangle", tris)]), file_format="stl", binary=False)
        paths[name] = path
    return paths
