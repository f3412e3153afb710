"""Generated geometry: the plate's glued bead layer, the poured bed, the rough floor, wall meshes.

All functions are pure: they take numbers (SI units) and return arrays; writing files is left to
:mod:`couette_dem.deck` (data files) and :func:`write_wall_meshes` (STL via meshio).

Coordinates: the cell axis is the z axis, the floor is z = 0.

Two families of arrangements:

- ordered (the first version, kept as an option): the plate's beads on concentric rings
  (:func:`plate_layer`), the pour on a jittered square lattice in layers (:func:`pour_positions`),
  the rough floor a jittered hexagonal layer (:func:`rough_floor`). Adjacent rings hold
  different numbers of beads, so they drift in and out of registry: the roughness under the
  plate repeats n_{k+1} - n_k ~ 5-6 times a turn. The lattice pour settles into layers.
- random (the faithful arrangement, meant as the scenes' default): beads glued at random (:func:`random_plate_layer`), a random loose pour
  of mono- or polydisperse grains (:func:`random_pour_positions`, :func:`grain_diameters`),
  a random rough floor (:func:`random_rough_floor`). The glued layers are made by random
  sequential addition (RSA) of non-overlapping discs, then hole filling, so that no grain passes
  through the plate's layer and none touches the bare floor.

:func:`angular_density_spectrum` and :func:`angular_roughness_spectrum` measure periodicity in
theta; :func:`largest_gaps` finds the largest holes of a layer; :func:`bead_masses` gives the
per-bead masses of a plate of any layout with its centre of mass on the axis.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.spatial import Delaunay, cKDTree

#: Radial spacing of the rings of the glued layer, in bead diameters: that of a hexagonal layer,
#: so that no grain fits between two rings.
RING_SPACING = math.sqrt(3.0) / 2.0

#: Lattice spacing of the poured bed, in grain diameters: loose enough that no two grains touch
#: at insertion, dense enough that the pour is short.
POUR_SPACING = 1.08

#: Saturation coverage of random sequential addition of equal discs in the plane (Hinrichsen,
#: Feder & Jossang 1986: 0.5472).
RSA_DISC_SATURATION = 0.5472

#: Largest ``plate.coverage`` (and floor coverage) accepted: RSA slows as it nears saturation.
PLATE_COVERAGE_MAX = 0.54

#: Default coverage of the random plate layer before hole filling (filled: ~0.58, see
#: :func:`layer_coverage`).
PLATE_COVERAGE = 0.5

#: Default coverage of the random rough floor before hole filling.
FLOOR_COVERAGE = 0.5

#: Safety margin of the impassability rule, relative to the contact distance: every point a
#: grain centre can reach lies closer than (1 - margin) x contact distance to a bead centre, so
#: a grain cannot pass a hole even when squeezed by a contact overlap of up to the margin (soft
#: grains under the plate's load overlap by ~1 % of d at E = 10 MPa).
PASSAGE_MARGIN = 0.02

#: Upper bound of the relative half-width of the grain diameter range (grains.polydispersity).
POLYDISPERSITY_MAX = 0.2

#: Default volume fraction of the random loose pour (the column is 0.6 / 0.3 = 2 x the settled bed).
POUR_PACKING = 0.3

#: Largest volume fraction of the random pour accepted (RSA of spheres saturates at 0.38).
POUR_PACKING_MAX = 0.35

#: Relative gap kept between poured grains, and between grains and walls: no contact at t = 0.
POUR_GAP = 0.02

# Tuning of the algorithms (not physics)
_RSA_MAX_ATTEMPTS = 200  # candidate discs per disc asked for, before a band counts as saturated
_VOID_SQUARE = 0.25  # side of the squares that track the area still open to RSA, in diameters
_HOLE_SEARCH_SPACING = 0.02  # step along the edge circles when looking for holes, in diameters
_HOLE_FILL_ROUNDS = 60
_HOLE_TRIALS = 48  # trial positions around a hole for the bead that fills it
_EDGE_REACH = 0.9  # a hole off the band takes a bead within this fraction of the reach
_RIM_SPREAD_MIN = 0.05  # rim rows need gaps that may vary by at least 5 %
_COM_TOLERANCE = 1e-14  # centre of mass on the axis, relative to the layer's radius
_POUR_RSA_MIN_RATE = 0.05  # the pour's RSA stops when fewer candidates than this are kept
_POUR_TRIES = 16  # random draws per remaining grain; the roomiest is kept
_PUSH_ROUNDS = 500
_PUSH_SKIN = 0.3  # neighbour-list skin of the push, in largest diameters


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


# ------------------------------------------------------------------ random sequential addition
class _CellGrid:
    """Cell grid for random sequential addition: at most one centre per cell.

    The cell side h is such that two centres in one cell are closer than the smallest exclusion
    distance; ``offsets`` are the flat offsets of every cell that can hold a centre closer than
    the largest exclusion distance.
    """

    def __init__(self, lo, hi, smallest, largest):
        dim = len(lo)
        self.lo = np.asarray(lo, dtype=float)
        self.h = smallest / math.sqrt(dim) * (1 - 1e-9)
        reach = int(math.ceil(largest / self.h))
        self.reach = reach
        shape = np.floor((np.asarray(hi, dtype=float) - self.lo) / self.h).astype(np.int64) + 1 + 2 * reach
        self.strides = np.cumprod(np.concatenate([[1], shape[:0:-1]]))[::-1].astype(np.int64)
        self.cells = np.full(int(np.prod(shape)), -1, dtype=np.int32)
        steps = np.arange(-reach, reach + 1)
        mesh = np.stack(np.meshgrid(*([steps] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
        # closest approach of two points in cells ``o`` apart: h * |max(|o| - 1, 0)|
        gap = self.h * np.sqrt(np.sum(np.maximum(np.abs(mesh) - 1, 0) ** 2, axis=1))
        keep = gap < largest
        order = np.argsort(gap[keep], kind="stable")  # nearest cells first
        self.offsets = (mesh[keep] @ self.strides)[order]
        self.n_near = int(np.sum(gap[keep] == 0))  # the cells touching the candidate's own

    def flat(self, points):
        idx = np.floor((points - self.lo) / self.h).astype(np.int64) + self.reach
        return idx @ self.strides


class _Packer:
    """Non-overlapping spheres (or discs) added one batch of candidates at a time.

    A candidate is accepted if it keeps a distance of at least ``scale`` (r_i + r_j) from every
    centre already placed and from every earlier accepted candidate of its batch, in the order
    of the candidates: the same outcome as adding them one by one.
    """

    #: bound on candidates x stencil cells per batch (memory of the distance test)
    WORK = 2_000_000

    def __init__(self, lo, hi, r_min, r_max, scale, capacity):
        self.scale = scale
        self.grid = _CellGrid(lo, hi, 2 * r_min * scale, 2 * r_max * scale)
        self.pos = np.zeros((capacity, len(lo)))
        self.rad = np.zeros(capacity)
        self.n = 0

    @property
    def batch_limit(self):
        return max(64, self.WORK // len(self.grid.offsets))

    def clear(self, cand, crad):
        """Mask of the candidates that keep clear of every centre already placed."""
        ok = np.ones(len(cand), dtype=bool)
        if self.n == 0 or len(cand) == 0:
            return ok
        cells = self.grid.flat(cand)
        # the nearest cells reject most candidates: the farther ones only for the survivors
        near, far = self.grid.offsets[:self.grid.n_near], self.grid.offsets[self.grid.n_near:]
        for offsets in (near, far):
            idx = np.flatnonzero(ok)
            for start in range(0, len(idx), self.batch_limit):
                sel = idx[start:start + self.batch_limit]
                nb = self.grid.cells[cells[sel, None] + offsets[None, :]]
                occupied = nb >= 0
                j = np.where(occupied, nb, 0)
                d2 = np.sum((self.pos[j] - cand[sel, None, :]) ** 2, axis=-1)
                reach = (crad[sel, None] + self.rad[j]) * self.scale
                ok[sel] = ~np.any(occupied & (d2 < reach * reach), axis=1)
        return ok

    def add(self, cand, crad):
        """Add, in order, the candidates that fit; returns the indices (into ``cand``) accepted."""
        keep = np.flatnonzero(self.clear(cand, crad))
        if len(keep) > 1:
            pts, r = cand[keep], crad[keep]
            pairs = cKDTree(pts).query_pairs(2 * r.max() * self.scale, output_type="ndarray")
            if len(pairs):
                d = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
                pairs = pairs[d < (r[pairs[:, 0]] + r[pairs[:, 1]]) * self.scale]
            if len(pairs):
                first, second = pairs.min(axis=1), pairs.max(axis=1)
                order = np.lexsort((first, second))
                alive = np.ones(len(keep), dtype=bool)
                # sorted by the later candidate: the earlier one's fate is settled when it is read
                for i, j in zip(first[order].tolist(), second[order].tolist()):
                    if alive[i] and alive[j]:
                        alive[j] = False
                keep = keep[alive]
        self.place(cand[keep], crad[keep])
        return keep

    def truncate(self, n):
        """Forget every centre after the first ``n`` (the last batch may overshoot a count)."""
        if n < self.n:
            self.grid.cells[self.grid.flat(self.pos[n:self.n])] = -1
            self.n = n

    def place(self, pts, r):
        """Place centres that are known to keep clear of each other (the plate's drivers)."""
        k = len(pts)
        if self.n + k > len(self.pos):
            grow = max(k, len(self.pos))
            self.pos = np.vstack([self.pos, np.zeros((grow, self.pos.shape[1]))])
            self.rad = np.concatenate([self.rad, np.zeros(grow)])
        self.pos[self.n:self.n + k] = pts
        self.rad[self.n:self.n + k] = r
        cells = self.grid.flat(pts)
        if np.any(self.grid.cells[cells] >= 0) or len(np.unique(cells)) < k:
            raise AssertionError("two centres in one cell: they overlap")
        self.grid.cells[cells] = np.arange(self.n, self.n + k)
        self.n += k


# ------------------------------------------------------------------ the random plate layer
def _annulus_points(rng, n, r_lo, r_hi):
    """``n`` points (m) uniform in area in the annulus r_lo <= r <= r_hi (arrays allowed)."""
    r = np.sqrt(rng.uniform(np.square(r_lo), np.square(r_hi), size=n))
    phi = rng.uniform(0.0, 2 * math.pi, size=n)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi)])


class _Voids:
    """Squares of the plane not yet known to be unavailable to a new disc centre.

    A square is unavailable once its four corners lie within the exclusion distance of one
    centre (a disc is convex). Candidates drawn uniformly in the remaining squares, then tested
    exactly, are uniform over the available area: random sequential addition, with few wasted
    draws near saturation.
    """

    def __init__(self, r_lo, r_hi, exclusion, side):
        self.side = side
        self.exclusion = exclusion
        self.m = int(math.ceil(2 * r_hi / side)) + 2
        self.lo = -0.5 * self.m * side
        edges = self.lo + side * np.arange(self.m + 1)
        # a square is kept if it meets the band: its radial extent overlaps [r_lo, r_hi]
        x0, y0 = np.meshgrid(edges[:-1], edges[:-1], indexing="ij")
        x1, y1 = x0 + side, y0 + side
        near = np.hypot(np.clip(0.0, x0, x1), np.clip(0.0, y0, y1))
        far = np.hypot(np.maximum(np.abs(x0), np.abs(x1)), np.maximum(np.abs(y0), np.abs(y1)))
        self.open = ((far >= r_lo) & (near <= r_hi)).ravel()
        reach = int(math.ceil(exclusion / side)) + 1
        self.reach = reach
        steps = np.arange(-reach, reach + 2)  # corner offsets from the centre's own square
        self.stencil = np.stack(np.meshgrid(steps, steps, indexing="ij"), axis=-1).reshape(-1, 2)

    def draw(self, rng, k):
        """``k`` points uniform in the open squares (m); None when none is left."""
        idx = np.flatnonzero(self.open)
        if len(idx) == 0:
            return None
        pick = idx[rng.integers(0, len(idx), size=k)]
        corner = self.lo + self.side * np.column_stack([pick // self.m, pick % self.m])
        return corner + self.side * rng.uniform(0.0, 1.0, size=(k, 2))

    def close(self, centres):
        """Close the squares that the exclusion discs of ``centres`` cover entirely."""
        if len(centres) == 0:
            return
        own = np.floor((centres - self.lo) / self.side).astype(np.int64)
        corner = own[:, None, :] + self.stencil[None, :, :]  # corner (i, j) of square (i, j)
        d2 = np.sum((self.lo + self.side * corner - centres[:, None, :]) ** 2, axis=-1)
        w = 2 * self.reach + 2
        inside = (d2 < self.exclusion**2).reshape(-1, w, w)
        covered = inside[:, :-1, :-1] & inside[:, 1:, :-1] & inside[:, :-1, 1:] & inside[:, 1:, 1:]
        cells = corner.reshape(-1, w, w, 2)[:, :-1, :-1]
        ok = covered & np.all((cells >= 0) & (cells < self.m), axis=-1)
        self.open[cells[ok][:, 0] * self.m + cells[ok][:, 1]] = False


def _rsa_annulus(packer, rng, r_lo, r_hi, n_target, radius):
    """Random sequential addition of discs of ``radius`` in the annulus until ``n_target``.

    Returns False (the centres placed so far kept) if the attempts run out first: the band is
    saturated below the target.
    """
    voids = _Voids(r_lo, r_hi, 2 * radius, _VOID_SQUARE * 2 * radius)
    voids.close(packer.pos[:packer.n])
    rate, attempts = 1.0, 0
    while packer.n < n_target:
        if attempts > _RSA_MAX_ATTEMPTS * n_target:
            return False
        need = n_target - packer.n
        cap = packer.batch_limit if rate < 0.5 else max(256, n_target // 4)
        k = int(min(cap, max(256, 1.2 * need / rate)))
        cand = voids.draw(rng, k)
        if cand is None:
            return False
        attempts += k
        r = np.hypot(cand[:, 0], cand[:, 1])
        cand = cand[(r >= r_lo) & (r <= r_hi)]
        before = packer.n
        got = packer.add(cand, np.full(len(cand), radius))
        voids.close(packer.pos[before:packer.n])
        rate = max(len(got) / k, 1e-4)
    packer.truncate(n_target)
    return True


def _rim_gaps(radius, wall_side, a, reach):
    """Smallest and largest angular gap (rad) between the beads of a rim row at ``radius``.

    Beads of radius ``a`` on the circle do not overlap if they are at least 2 asin(a / radius)
    apart; a grain centre at ``wall_side`` (between the row and the wall) midway between two of
    them stays closer than ``reach`` to both if the gap is below the largest value returned.
    None if no gap satisfies both.
    """
    if radius <= a:
        return None
    smallest = 2 * math.asin(min(1.0, a / radius)) * (1 + 1e-9)
    cos_half = (wall_side**2 + radius**2 - reach**2) / (2 * wall_side * radius)
    if cos_half >= 1.0:
        return None
    largest = 2 * math.acos(max(-1.0, cos_half)) * (1 - 1e-9)
    if largest <= smallest * (1 + _RIM_SPREAD_MIN):
        return None
    return smallest, largest


def _rims_gaps(inner_radius, outer_radius, clearance, a, R, reach):
    """Gap ranges of the inner and outer rim rows (see :func:`_rim_gaps`), or None."""
    inner = _rim_gaps(inner_radius + clearance + a, inner_radius + R, a, reach)
    outer = _rim_gaps(outer_radius - clearance - a, outer_radius - R, a, reach)
    return None if inner is None or outer is None else (inner, outer)


def _rim(rng, radius, smallest, largest):
    """A closed row of bead centres (m) on a circle with random gaps in [smallest, largest] (rad).

    The gaps are smallest + lam u_i (u_i uniform in [0, 1]) with lam scaled so that they close the
    circle; their mean sits a little below the middle of the range. A renewal process of this kind
    has no long-range order in angle.
    """
    target = smallest + 0.45 * (largest - smallest)
    n = max(3, int(math.ceil(2 * math.pi / target)))
    n = min(n, int(math.floor(2 * math.pi / smallest)))
    for _ in range(1000):
        u = rng.uniform(0.0, 1.0, n)
        lam = (2 * math.pi - n * smallest) / u.sum()
        if lam * u.max() <= largest - smallest:
            break
    else:  # the mean gap leaves room: a draw fits at once in practice
        raise ValueError("no closed rim row with these gaps")
    phi = rng.uniform(0.0, 2 * math.pi) + np.concatenate([[0.0], np.cumsum(smallest + lam * u)[:-1]])
    return np.column_stack([radius * np.cos(phi), radius * np.sin(phi)])


def _circumcentres(xy):
    """Circumcentres (m) of the Delaunay triangles of ``xy`` (degenerate ones left out)."""
    tri = Delaunay(xy)
    p = xy[tri.simplices]
    b = p[:, 1] - p[:, 0]
    c = p[:, 2] - p[:, 0]
    den = 2 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    bb, cc = np.einsum("ij,ij->i", b, b), np.einsum("ij,ij->i", c, c)
    good = np.abs(den) > 1e-12 * (bb + cc)
    ux = (c[good, 1] * bb[good] - b[good, 1] * cc[good]) / den[good]
    uy = (b[good, 0] * cc[good] - c[good, 0] * bb[good]) / den[good]
    return p[good, 0] + np.column_stack([ux, uy])


def largest_gaps(xy, inner_radius, outer_radius, spacing):
    """Points of the annulus farthest from every centre of ``xy``, and their distances (m).

    The distance to the nearest centre, f(p), is largest over the annulus
    inner_radius <= r <= outer_radius either at a Voronoi vertex (a Delaunay circumcentre) inside
    it or on its two circles; the circles are sampled every ``spacing`` and, f being 1-Lipschitz,
    the true maximum on them exceeds the sampled one by at most ``spacing / 2``.

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Centres (m), at least 3 of them not on one line.
    inner_radius, outer_radius : float
        The annulus searched (m).
    spacing : float
        Sampling step along the two circles (m).

    Returns
    -------
    points : ndarray, shape (m, 2)
        Circumcentres inside the annulus, then the samples of the circles (m).
    distance : ndarray, shape (m,)
        f at each point (m).
    on_edge : ndarray of bool, shape (m,)
        True for the samples of the circles.
    """
    cc = _circumcentres(xy)
    rc = np.hypot(cc[:, 0], cc[:, 1])
    cc = cc[(rc >= inner_radius) & (rc <= outer_radius)]
    edges = []
    for radius in (inner_radius, outer_radius):
        m = max(16, int(math.ceil(2 * math.pi * radius / spacing)))
        phi = 2 * math.pi * np.arange(m) / m
        edges.append(np.column_stack([radius * np.cos(phi), radius * np.sin(phi)]))
    points = np.vstack([cc] + edges)
    distance, _ = cKDTree(xy).query(points)
    on_edge = np.zeros(len(points), dtype=bool)
    on_edge[len(cc):] = True
    return points, distance, on_edge


def _fill_holes(xy, band, domain, reach, diameter, rng, what):
    """Add centres in ``band`` until every point of ``domain`` is closer than ``reach`` to one.

    A hole is a point of the domain at least ``reach`` from every centre (see
    :func:`largest_gaps`). Each round keeps the deepest hole of every cell of side
    reach + diameter and fills the cells in four interleaved classes, so that the beads added
    together are at least a diameter apart: a hole still open gets a bead within reach / 2 of it
    (within :data:`_EDGE_REACH` reach for a hole outside the band), at the trial position
    farthest from every bead. Returns the centres, the new ones appended.
    """
    spacing = _HOLE_SEARCH_SPACING * diameter
    trial = np.vstack([[0.0, 0.0], _annulus_points(rng, _HOLE_TRIALS, 0.0, _EDGE_REACH * reach)])
    side = reach + diameter
    for _ in range(_HOLE_FILL_ROUNDS):
        points, dist, on_edge = largest_gaps(xy, domain[0], domain[1], spacing)
        # on the circles the true distance may exceed the sampled one by spacing / 2
        slack = np.where(on_edge, 0.5 * spacing, 0.0)
        open_ = dist + slack >= reach
        if not open_.any():
            return xy
        holes, depth, slack = points[open_], dist[open_], slack[open_]
        key = np.floor(holes / side).astype(np.int64)
        order = np.lexsort((-depth, key[:, 1], key[:, 0]))
        first = np.ones(len(order), dtype=bool)
        first[1:] = np.any(np.diff(key[order], axis=0) != 0, axis=1)
        pick = order[first]
        holes, key, slack = holes[pick], key[pick], slack[pick]
        for colour in range(4):
            mine = (key[:, 0] % 2) * 2 + key[:, 1] % 2 == colour
            h, sl = holes[mine], slack[mine]
            tree = cKDTree(xy)
            still, _ = tree.query(h)
            h = h[still + sl >= reach] if len(h) else h
            if len(h) == 0:
                continue
            cand = h[:, None, :] + trial[None, :, :]
            r = np.hypot(cand[..., 0], cand[..., 1])
            cand *= (np.clip(r, band[0], band[1]) / np.maximum(r, 1e-300))[..., None]
            room, _ = tree.query(cand.reshape(-1, 2))
            room = room.reshape(cand.shape[:2])
            # close to the hole where the band allows it; an edge hole takes what the band offers
            off = np.linalg.norm(cand - h[:, None, :], axis=-1)
            near = off <= 0.5 * reach
            far_only = ~near.any(axis=1)
            near[far_only] = off[far_only] <= _EDGE_REACH * reach
            room[~near] = -np.inf
            new = cand[np.arange(len(h)), np.argmax(room, axis=1)]
            if far_only.any() and len(new) > 1:  # edge holes may sit closer than a cell apart
                pairs = cKDTree(new).query_pairs(diameter, output_type="ndarray")
                drop = np.zeros(len(new), dtype=bool)
                for i, j in sorted(map(tuple, np.sort(pairs, axis=1).tolist()), key=lambda t: t[1]):
                    drop[j] |= not drop[i]
                new = new[~drop]
            xy = np.vstack([xy, new])
    raise ValueError(f"{what}: holes remain after {_HOLE_FILL_ROUNDS} rounds of filling")


def random_plate_layer(inner_radius, outer_radius, clearance, bead_diameter, *,
                       coverage=PLATE_COVERAGE, seed, grain_diameter=None, margin=PASSAGE_MARGIN):
    """A plate layer of beads glued at random: no periodicity in theta, no hole a grain passes.

    Three driver beads are placed first, on the middle radius of the band, 120 degrees apart,
    the first of them (the marker) exactly on the +x axis. Then beads are added by random
    sequential addition (RSA: uniform random centres, rejected if they overlap a bead) in the band
    of centres r_lo = Ri + clearance + a <= r <= Ro - clearance - a = r_hi (a = bead radius) up to
    ``coverage``. Then holes are filled: wherever a grain's centre could sit in the plane of the
    bead centres (Ri + R <= r <= Ro - R, R = grain radius) at least
    (1 - :data:`PASSAGE_MARGIN`) (a + R) from every bead, a bead is added nearby in the band,
    until no such point remains (checked at Delaunay circumcentres and along the two edge circles,
    see :func:`largest_gaps`).

    Parameters
    ----------
    inner_radius, outer_radius : float
        Channel wall radii Ri, Ro (m).
    clearance : float
        Gap between the bead surfaces and each wall (m); must be smaller than a grain.
    bead_diameter : float
        Bead diameter d = 2 a (m).
    coverage : float
        Area fraction of the band covered by bead discs before the holes are filled,
        n pi a^2 / (pi (r_hi^2 - r_lo^2)); 0 <= coverage <= :data:`PLATE_COVERAGE_MAX` (RSA
        saturates at 0.547). Hole filling adds beads: see :func:`layer_coverage` for the
        achieved value. Default :data:`PLATE_COVERAGE`.
    seed : int
        Seed of the random placement: the same seed gives the same layer.
    grain_diameter : float, optional
        Diameter of the smallest grain the layer must hold back (m); default ``bead_diameter``.
    margin : float
        Safety margin m of the impassability rule, 0 <= m < 0.5, relative to (a + R): a grain
        must overlap the beads round a hole by m (a + R) to pass it. Default
        :data:`PASSAGE_MARGIN`; take a few times the largest contact overlap expected (soft
        grains: delta / d ~ (F / (E* sqrt(d / 4) d^1.5))^(2/3) for a contact force F).

    Returns
    -------
    PlateLayer
        Drivers are beads 0, 1, 2; the marker is bead 0.

    Raises
    ------
    ValueError
        If the layer does not fit, ``coverage`` is out of range, or the clearance lets grains
        pass at the walls; the message names the scene field, its value and what is allowed.

    Notes
    -----
    Guarantee: every point of the annulus a grain centre can reach is closer than
    (1 - margin) (d + d_grain) / 2 to a bead centre, so no grain of diameter at least
    ``grain_diameter`` passes through the layer, nor round its edges. RSA beads never overlap.
    A bead added in a hole overlaps its neighbours only where the hole is too narrow for a whole
    bead: by at most d - (1 - margin) (d + d_grain) / 2 (2 % of d for grains as large as the
    beads and the default margin). The edges are closed by two rim rows, at r_lo and r_hi, with
    random gaps (see :func:`_rim`): the model's plate is its beads only, so the rims stand for
    its solid edge. In a band narrower than a few beads the rims crowd the drivers and the
    filling beads overlap more.

    The filled layer covers ~0.58 of the band (ring layers ~0.91): a grain in the deepest pocket
    sits with its centre only sqrt(1 - (1 - margin)^2) (a + R) above the beads' plane.
    """
    d = float(bead_diameter)
    a = d / 2
    dg = d if grain_diameter is None else float(grain_diameter)
    r_lo = inner_radius + clearance + a
    r_hi = outer_radius - clearance - a
    if r_hi < r_lo - 1e-12:
        raise ValueError("the bead layer does not fit between the walls")
    r_hi = max(r_hi, r_lo)
    if not 0.0 <= coverage <= PLATE_COVERAGE_MAX:
        raise ValueError(f"plate.coverage = {coverage!r} is invalid: must be in [0, {PLATE_COVERAGE_MAX}] "
                         f"(area fraction of the band covered by beads before hole filling; random "
                         f"sequential addition saturates at {RSA_DISC_SATURATION})")
    _check_margin(margin, "plate.passage_margin")
    R = dg / 2
    reach = (1 - margin) * (a + R)
    rims = _rims_gaps(inner_radius, outer_radius, clearance, a, R, reach)
    if rims is None:
        lo, hi = 0.0, dg
        for _ in range(60):  # the largest clearance whose rims hold grains back
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _rims_gaps(inner_radius, outer_radius, mid, a, R, reach) else (lo, mid)
        raise ValueError(f"plate.radial_clearance = {clearance!r} is invalid: with beads of {d:g} m and "
                         f"grains of {dg:g} m the random layer holds grains back at the walls only for "
                         f"0 <= clearance < {lo:.4g} m")
    rng = np.random.default_rng([seed, 3])
    r_drive = 0.5 * (r_lo + r_hi)
    phi = 2 * math.pi * np.arange(3) / 3
    drivers = np.column_stack([r_drive * np.cos(phi), r_drive * np.sin(phi)])
    drivers[0] = (r_drive, 0.0)
    n_target = int(round(coverage * (r_hi**2 - r_lo**2) / a**2))
    box = r_hi + d
    packer = _Packer((-box, -box), (box, box), a, a, 1.0, n_target + 4 * int(r_hi / a) + 16)
    packer.place(drivers, np.full(3, a))
    for radius, gaps in zip((r_lo, r_hi), rims):
        rim = _rim(rng, radius, *gaps)
        packer.add(rim, np.full(len(rim), a))
    if not _rsa_annulus(packer, rng, r_lo, r_hi, max(n_target, packer.n), a):
        reached = packer.n * a**2 / (r_hi**2 - r_lo**2)
        raise ValueError(f"plate.coverage = {coverage!r} is invalid: random sequential addition "
                         f"saturates at {reached:.4f} in this band; allowed: 0 <= coverage < {reached:.4f}")
    xy = _fill_holes(packer.pos[:packer.n].copy(), (r_lo, r_hi), (inner_radius + R, outer_radius - R),
                     reach, d, rng, "random plate layer")
    return PlateLayer(xy=xy, marker=0, drivers=np.arange(3), driver_radius=float(r_drive), bead_diameter=d)


def _check_margin(margin, name):
    if not 0.0 <= margin < 0.5:
        raise ValueError(f"{name} = {margin!r} is invalid: must be in [0, 0.5) (fraction of the "
                         "contact distance a grain must squeeze to pass a hole)")


def layer_coverage(layer, inner_radius, outer_radius, clearance):
    """Area fraction of the band of bead centres covered by bead discs, n pi a^2 / band area.

    The band is r_lo = Ri + clearance + a <= r <= Ro - clearance - a = r_hi; overlaps of hole
    filling beads are counted twice (it is a number density times a disc's area), and the discs
    of beads on the band's edges reach a radius beyond it, so narrow bands read high.

    Parameters
    ----------
    layer : PlateLayer
    inner_radius, outer_radius : float
        Channel wall radii (m).
    clearance : float
        Gap between the bead surfaces and each wall (m).

    Returns
    -------
    float
        Coverage (dimensionless); RSA saturates at :data:`RSA_DISC_SATURATION`.
    """
    a = layer.bead_diameter / 2
    r_lo = inner_radius + clearance + a
    r_hi = outer_radius - clearance - a
    if r_hi <= r_lo:
        raise ValueError("the band of bead centres has no area: coverage is undefined")
    return layer.n * a**2 / (r_hi**2 - r_lo**2)


# ------------------------------------------------------------------ bead masses
def _second_moment(layer):
    """s_i = r_i^2 + 0.4 a^2 (m2): each bead's moment of inertia about the axis per unit mass."""
    return layer.radius2 + 0.4 * (layer.bead_diameter / 2) ** 2


def _balanced(xy):
    """True if the origin lies strictly inside the convex hull of ``xy`` (positive weights put
    their centre of mass on the axis): no angular gap between the points reaches pi."""
    if len(xy) < 2:
        return False
    phi = np.sort(np.arctan2(xy[:, 1], xy[:, 0]))
    gaps = np.diff(np.concatenate([phi, [phi[0] + 2 * math.pi]]))
    return bool(gaps.max() < math.pi * (1 - 1e-12))


def _extreme_second_moment(layer, sign):
    """Smallest (sign +1) or largest (sign -1) mean of s over positive weights centred on the axis.

    A linear programme in the weights (3 equality constraints); its optimum uses at most three
    beads, whose weights are then solved exactly. Where the innermost (outermost) beads balance
    by themselves, the extreme is their s exactly.
    """
    s = _second_moment(layer)
    edge = s.min() if sign > 0 else s.max()
    group = np.abs(s - edge) <= 1e-12 * edge
    if _balanced(layer.xy[group]):
        return float(edge)
    from scipy.optimize import linprog

    scale = float(np.sqrt(layer.radius2.max()))
    a_eq = np.vstack([np.ones(layer.n), layer.xy[:, 0] / scale, layer.xy[:, 1] / scale])
    cost = sign * (s - edge) / max(float(np.ptp(s)), 1e-300)
    res = linprog(cost, A_eq=a_eq, b_eq=[1.0, 0.0, 0.0], bounds=(0, None), method="highs")
    if res.status != 0:
        return float("nan")  # the beads cannot centre any mass on the axis
    basis = np.flatnonzero(res.x > 1e-9)
    if 1 <= len(basis) <= 3:
        # the basis' weights exactly: sum w = 1, sum w x = sum w y = 0 (least squares for < 3)
        w = np.linalg.lstsq(a_eq[:, basis], np.array([1.0, 0.0, 0.0]), rcond=None)[0]
        if np.all(w > 0) and np.allclose(a_eq[:, basis] @ w, [1.0, 0.0, 0.0], atol=1e-12):
            return float(w @ s[basis])
    return float(res.x @ s)


def inertia_bounds(layer, mass):
    """Open range of moments of inertia (kg m2) reachable with positive bead masses, the centre of
    mass on the axis.

    Each bead of mass m_i at distance r_i contributes m_i (r_i^2 + 0.4 a^2) (a = bead radius). On
    a layer whose innermost and outermost beads balance by themselves (rings, or the random
    layer's rim rows) the range is M (r_i^2 + 0.4 a^2) of those beads; otherwise its ends come
    from a linear programme (:func:`_extreme_second_moment`).

    Parameters
    ----------
    layer : PlateLayer
    mass : float
        Plate mass M (kg).

    Returns
    -------
    (float, float)
        Lower and upper bound (kg m2), both excluded.
    """
    return (mass * _extreme_second_moment(layer, +1), mass * _extreme_second_moment(layer, -1))


def bead_masses(layer, mass, moment_of_inertia):
    """Per-bead masses (kg) summing to ``mass`` whose moment of inertia is ``moment_of_inertia``,
    with the centre of mass on the axis.

    The masses are m_i proportional to exp(c s_i + b_x x_i + b_y y_i), s_i = r_i^2 + 0.4 a^2: the
    maximum-entropy weights with the four constraints sum m = M, sum m s = I,
    sum m x = sum m y = 0. They are positive, and they reach every I of :func:`inertia_bounds`.
    On a layer whose one-parameter weights (b = 0, c by root finding: equal masses at equal
    radius) already centre the mass on the axis (a ring layer), those are returned as they are;
    otherwise (c, b_x, b_y) minimise the convex dual log sum exp(...) - c I / M by Newton's
    method.

    Parameters
    ----------
    layer : PlateLayer
    mass : float
        Plate mass M (kg).
    moment_of_inertia : float
        Moment of inertia I about the axis (kg m2), each bead's own 0.4 m a^2 included.

    Returns
    -------
    ndarray, shape (n,)
        Masses (kg): sum to M to round-off, moment of inertia I to ~1e-14 relative, centre of
        mass within ~1e-16 m of the axis.

    Raises
    ------
    ValueError
        If the target lies outside the reachable range (the message gives the range).
    """
    s = _second_moment(layer)
    target = moment_of_inertia / mass
    if not s.min() < target < s.max():
        if np.ptp(s) < 1e-15 * s.max() and math.isclose(target, s[0], rel_tol=1e-9):
            return np.full(layer.n, mass / layer.n)
        raise ValueError(_out_of_reach(layer, mass, moment_of_inertia))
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
    if not w.all():  # underflow far from the target: keep every mass positive
        w = np.maximum(w, np.finfo(float).tiny)
    r_max = math.sqrt(float(layer.radius2.max()))
    com = (w @ layer.xy) / w.sum()
    if math.hypot(*com) <= _COM_TOLERANCE * r_max:
        return mass * w / w.sum()
    lo_i, hi_i = inertia_bounds(layer, mass)
    if not lo_i < moment_of_inertia < hi_i:
        raise ValueError(_out_of_reach(layer, mass, moment_of_inertia))
    return mass * _balanced_weights(layer, s, target, c, mass, moment_of_inertia)


def _out_of_reach(layer, mass, moment_of_inertia):
    lo, hi = inertia_bounds(layer, mass)
    return (f"moment of inertia out of reach: I = {moment_of_inertia:.6g} kg m2, but a plate of "
            f"{mass:g} kg made of these beads, its centre of mass on the axis, has "
            f"{lo:.6g} < I < {hi:.6g} kg m2")


def _balanced_weights(layer, s, target, c0, mass, moment_of_inertia):
    """Normalised weights exp(c u + b . xy / r_max) with mean s = target and mean xy = 0.

    u = (s - min s) / ptp(s) and xy / r_max are the scaled statistics F. Newton's method with
    backtracking on the convex dual g(l) = log sum exp(F l) - l . t, t = (u_target, 0, 0),
    started from the one-parameter solution c0; the dual's gradient is the moment error, its
    Hessian the weighted covariance of F.
    """
    r_max = math.sqrt(float(layer.radius2.max()))
    u = (s - s.min()) / np.ptp(s)
    u_target = (target - s.min()) / np.ptp(s)
    f = np.column_stack([u, layer.xy / r_max])
    t = np.array([u_target, 0.0, 0.0])

    def dual(lam):
        e = f @ lam
        top = e.max()
        w = np.exp(e - top)
        z = w.sum()
        return top + math.log(z) - lam @ t, w / z

    lam = np.array([c0, 0.0, 0.0])
    g, w = dual(lam)
    for _ in range(200):
        mean = w @ f
        grad = mean - t
        if np.abs(grad).max() < 1e-15:
            break
        dev = f - mean
        hess = (dev * w[:, None]).T @ dev
        try:
            step = np.linalg.solve(hess, grad)
        except np.linalg.LinAlgError:
            break
        k = 1.0
        while k > 1e-10:
            g_new, w_new = dual(lam - k * step)
            if g_new <= g - 1e-4 * k * (grad @ step):
                break
            k *= 0.5
        else:
            break  # no descent left: the round-off floor of the dual
        lam, g, w = lam - k * step, g_new, w_new
    err = w @ f - t
    # inertia to 1e-11 relative, centre of mass to 1e-13 m
    if not (abs(err[0]) * np.ptp(s) < 1e-11 * target and np.abs(err[1:]).max() * r_max < 1e-13):
        raise ValueError(_out_of_reach(layer, mass, moment_of_inertia))
    w = np.maximum(w, np.finfo(float).tiny)  # underflow far from the target: keep every mass positive
    return w / w.sum()


# ------------------------------------------------------------------ floors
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


def random_rough_floor(inner_radius, outer_radius, diameter, seed, coverage=None, *, grain_diameter=None,
                       margin=PASSAGE_MARGIN):
    """Grains glued to the floor at random, touching z = 0 (centres at z = a), as (n, 3) (m).

    Random sequential addition of non-overlapping grains in the annulus Ri + a <= r <= Ro - a
    up to ``coverage``, then hole filling (as for :func:`random_plate_layer`): wherever a free
    grain of radius R could touch the floor plane, that is wherever its centre would lie at least
    (1 - margin) 2 sqrt(a R) from every floor grain in the plane, a floor grain is added.

    Parameters
    ----------
    inner_radius, outer_radius : float
        Channel wall radii (m).
    diameter : float
        Floor grain diameter d = 2 a (m).
    seed : int
        Seed: the same seed gives the same floor.
    coverage : float, optional
        Area fraction covered before hole filling, 0 <= coverage <= :data:`PLATE_COVERAGE_MAX`;
        default :data:`FLOOR_COVERAGE`.
    grain_diameter : float, optional
        Diameter of the smallest free grain (m); default ``diameter``.
    margin : float
        Safety margin of the rule, 0 <= margin < 0.5, as for :func:`random_plate_layer`.

    Returns
    -------
    ndarray, shape (n, 3)

    Notes
    -----
    Guarantee: no free grain of diameter ``grain_diameter`` or more can touch the floor plane
    z = 0; every grain that reaches the bottom rests on floor grains, so the bed sees a random
    rough boundary everywhere and no flat patch that could template a crystal. Floor grains
    placed by addition never overlap; those added in holes overlap their neighbours by at most
    d - (1 - margin) 2 sqrt(a R) + 0.01 d (3 % of d for grains of the floor's size; the
    0.01 d is the tolerance of the search along the walls, see :func:`largest_gaps`). Nothing stops
    a grain smaller than ``grain_diameter`` from reaching the floor plane, which is harmless: the
    floor wall is there.
    """
    d = float(diameter)
    a = d / 2
    R = a if grain_diameter is None else float(grain_diameter) / 2
    cov = FLOOR_COVERAGE if coverage is None else float(coverage)
    if not 0.0 <= cov <= PLATE_COVERAGE_MAX:
        raise ValueError(f"floor coverage = {cov!r} is invalid: must be in [0, {PLATE_COVERAGE_MAX}]")
    r_lo, r_hi = inner_radius + a, outer_radius - a
    if r_hi < r_lo:
        raise ValueError("the channel is too narrow for one floor grain")
    rng = np.random.default_rng([seed, 6])
    n_target = int(round(cov * (r_hi**2 - r_lo**2) / a**2))
    box = r_hi + d
    packer = _Packer((-box, -box), (box, box), a, a, 1.0, n_target + 16)
    if not _rsa_annulus(packer, rng, r_lo, r_hi, n_target, a):
        reached = packer.n * a**2 / (r_hi**2 - r_lo**2)
        raise ValueError(f"floor coverage = {cov!r} is invalid: random sequential addition saturates "
                         f"at {reached:.4f} in this channel; allowed: 0 <= coverage < {reached:.4f}")
    xy = packer.pos[:packer.n].copy()
    if len(xy) < 3:
        xy = np.vstack([xy, _annulus_points(rng, 3, r_lo, r_hi)])
    _check_margin(margin, "floor margin")
    reach = (1 - margin) * 2 * math.sqrt(a * R)
    domain = (inner_radius + R, outer_radius - R)
    xy = _fill_holes(xy, (r_lo, r_hi), domain, reach, d, rng, "random rough floor")
    return np.column_stack([xy, np.full(len(xy), a)])


# ------------------------------------------------------------------ the poured bed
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


def grain_diameters(n, diameter, polydispersity, seed):
    """Diameters (m) of ``n`` grains, uniform in [d (1 - p), d (1 + p)].

    The mean diameter is ``diameter`` (the scene's grain diameter); the mean volume is then
    pi d^3 (1 + p^2) / 6 (see :func:`mean_grain_volume`). The draw is stratified (one diameter in
    each of n equal slices of the range, in random order), so the sample's spread is the
    distribution's, p d / sqrt(3), to O(1/n).

    Parameters
    ----------
    n : int
        Number of grains.
    diameter : float
        Mean diameter d (m).
    polydispersity : float
        Relative half-width p of the range, 0 <= p <= :data:`POLYDISPERSITY_MAX`; 0 gives equal
        grains.
    seed : int
        Seed: the same seed gives the same diameters.

    Returns
    -------
    ndarray, shape (n,)
    """
    if not 0.0 <= polydispersity <= POLYDISPERSITY_MAX:
        raise ValueError(f"grains.polydispersity = {polydispersity!r} is invalid: must be in "
                         f"[0, {POLYDISPERSITY_MAX}] (relative half-width of the diameter range)")
    if polydispersity == 0.0:
        return np.full(n, float(diameter))
    rng = np.random.default_rng([seed, 5])
    u = (rng.permutation(n) + rng.uniform(0.0, 1.0, n)) / n
    return diameter * (1.0 + polydispersity * (2.0 * u - 1.0))


def mean_grain_volume(diameter, polydispersity=0.0):
    """Mean volume (m3) of grains with diameters uniform in [d (1 - p), d (1 + p)]:
    pi d^3 (1 + p^2) / 6 (d in m, p dimensionless)."""
    return math.pi * diameter**3 * (1.0 + polydispersity**2) / 6.0


def polydisperse_grain_count(inner_radius, outer_radius, fill_height, diameter, packing, *,
                             polydispersity=0.0, floor_height=0.0):
    """Expected number of grains (mean diameter d, relative half-width p) that fill the annulus
    from ``floor_height`` to ``fill_height`` (m) at volume fraction ``packing``.

    packing x annulus volume / :func:`mean_grain_volume`; for p = 0 the same as
    :func:`bed_grain_count`.

    Parameters
    ----------
    inner_radius, outer_radius : float
        Channel wall radii (m).
    fill_height : float
        Height the bed fills to (m); 0 or less: no grains.
    diameter : float
        Mean grain diameter d (m).
    packing : float
        Volume fraction of the settled bed.
    polydispersity : float
        Relative half-width p of the diameter range (:func:`grain_diameters`).
    floor_height : float
        Height the bed starts from (m).

    Returns
    -------
    int
    """
    if fill_height <= 0:
        return 0
    volume = math.pi * (outer_radius**2 - inner_radius**2) * max(fill_height - floor_height, 0.0)
    return int(round(packing * volume / mean_grain_volume(diameter, polydispersity)))


def _diameter_array(n_grains, diameters_or_diameter):
    d = np.asarray(diameters_or_diameter, dtype=float)
    if d.ndim == 0:
        return np.full(n_grains, float(d))
    if d.shape != (n_grains,):
        raise ValueError(f"{len(d)} diameters given for {n_grains} grains")
    return d


def random_pour_height(inner_radius, outer_radius, diameters, packing=POUR_PACKING, floor_height=0.0):
    """Top (m) of the column that holds grains of these ``diameters`` at volume fraction
    ``packing`` over the annulus, from ``floor_height``: the box of :func:`random_pour_positions`
    (the random pour's counterpart of :func:`pour_height`).

    Parameters
    ----------
    inner_radius, outer_radius : float
        Channel wall radii (m).
    diameters : array_like
        Grain diameters (m).
    packing : float
        Volume fraction of the column.
    floor_height : float
        Bottom of the column (m).

    Returns
    -------
    float
        floor_height + sum(pi d^3 / 6) / (packing pi (Ro^2 - Ri^2)), at least one largest grain
        (and its gaps) high.
    """
    d = np.asarray(diameters, dtype=float)
    if d.size == 0:
        return float(floor_height)
    volume = float(np.sum(np.pi * d**3 / 6))
    top = float(floor_height) + volume / (packing * math.pi * (outer_radius**2 - inner_radius**2))
    # at least one largest grain, with its gaps, fits under the top
    return max(top, float(floor_height) + float(d.max()) * (1 + POUR_GAP) * (1 + 1e-9))


def random_pour_positions(inner_radius, outer_radius, n_grains, diameters_or_diameter, seed,
                          floor_height=0.0, packing=POUR_PACKING):
    """Grain centres (m) at random, not touching, filling a column of the channel loosely.

    The column is the annulus from ``floor_height`` up to the height at which the grains' volume
    makes the volume fraction ``packing`` (:func:`random_pour_height`). Grains are placed largest
    first by random sequential addition: a uniform random centre inside the column is kept if it
    stays at least (1 + :data:`POUR_GAP`) (r_i + r_j) from every grain placed, and a rejected
    grain is tried again, while at least 5 % of the tries succeed (RSA of spheres slows sharply
    above a volume fraction of ~0.2). Each grain left then takes the roomiest of 16 random
    positions, and overlapping pairs are pushed apart along their line of centres until none is
    left. No layers, no lattice: the bed settles from a random loose pour.

    Guarantees: exactly ``n_grains`` grains; every pair at least (1 + POUR_GAP) (r_i + r_j)
    apart; every centre at least r_i + POUR_GAP r_max from both walls, the floor and the top.

    Parameters
    ----------
    inner_radius, outer_radius : float
        Channel wall radii (m).
    n_grains : int
        Number of grains; exactly that many are placed.
    diameters_or_diameter : float or array of shape (n_grains,)
        One diameter for all, or each grain's (m; :func:`grain_diameters`). Row i of the result
        is the grain of diameter ``diameters[i]``.
    seed : int
        Seed: the same seed gives the same pour.
    floor_height : float
        Height of the floor the pour rests on (m): 0, or the top of the rough floor.
    packing : float
        Volume fraction of the column, 0 < packing <= :data:`POUR_PACKING_MAX` (random
        addition of spheres saturates at 0.38; walls and the gap lower that).

    Returns
    -------
    positions : ndarray, shape (n_grains, 3)
    top : float
        Top of the column (m): no grain reaches above it; lay the plate above it.

    Raises
    ------
    ValueError
        If ``packing`` is out of range or the grains do not fit.
    """
    d = _diameter_array(n_grains, diameters_or_diameter)
    if not 0.0 < packing <= POUR_PACKING_MAX:
        raise ValueError(f"pour packing = {packing!r} is invalid: must be in (0, {POUR_PACKING_MAX}] "
                         "(volume fraction of the loose random pour)")
    if n_grains == 0:
        return np.zeros((0, 3)), float(floor_height)
    top = random_pour_height(inner_radius, outer_radius, d, packing, floor_height)
    r = d / 2
    gap = POUR_GAP * float(r.max())
    if inner_radius + 2 * (r.max() + gap) > outer_radius:
        raise ValueError("the channel is too narrow for one grain")
    rng = np.random.default_rng([seed, 4])
    order = np.argsort(-d, kind="stable")
    lo = (-outer_radius, -outer_radius, floor_height)
    hi = (outer_radius, outer_radius, top)
    packer = _Packer(lo, hi, float(r.min()), float(r.max()), 1.0 + POUR_GAP, n_grains)
    placed = np.full(n_grains, -1, dtype=np.int64)  # packer slot of each grain
    queue = order.copy()  # grains still to place, largest first

    def draw(who):
        rr = r[who] + gap
        rad = np.sqrt(rng.uniform((inner_radius + rr) ** 2, (outer_radius - rr) ** 2))
        phi = rng.uniform(0.0, 2 * math.pi, len(who))
        z = rng.uniform(floor_height + rr, top - rr)
        return np.column_stack([rad * np.cos(phi), rad * np.sin(phi), z])

    # random sequential addition while it is cheap
    while len(queue):
        k = min(len(queue), packer.batch_limit)
        who = queue[:k]
        before = packer.n
        got = packer.add(draw(who), r[who])
        placed[who[got]] = before + np.arange(len(got))
        done = np.zeros(k, dtype=bool)
        done[got] = True
        queue = np.concatenate([who[~done], queue[k:]])
        if len(got) < _POUR_RSA_MIN_RATE * k:
            break
    pos = np.zeros((n_grains, 3))
    pos[placed >= 0] = packer.pos[placed[placed >= 0]]
    if len(queue):
        # the rest where the best of a few random draws leaves most room; overlaps pushed apart
        tree = cKDTree(pos[placed >= 0])
        tries = np.stack([draw(queue) for _ in range(_POUR_TRIES)], axis=1)
        dist, _ = tree.query(tries.reshape(-1, 3))
        best = np.argmax(dist.reshape(len(queue), _POUR_TRIES), axis=1)
        pos[queue] = tries[np.arange(len(queue)), best]
        pos = _push_apart(pos, r, gap, (inner_radius, outer_radius, floor_height, top), rng)
    return pos, float(top)


def _push_apart(pos, r, gap, walls, rng):
    """Move overlapping spheres apart until every pair keeps (1 + POUR_GAP) (r_i + r_j).

    Each round moves both spheres of every pair closer than (1 + POUR_GAP) (r_i + r_j) apart
    along their line of centres to (1 + 1.5 POUR_GAP) (r_i + r_j) (all pairs at once), then puts
    every centre back inside the walls (a radius plus ``gap`` from each). Pairs come from a
    neighbour list with a skin, rebuilt when a sphere has moved half the skin.
    """
    ri, ro, zlo, zhi = walls
    lo_r, hi_r = ri + r + gap, ro - r - gap
    lo_z, hi_z = zlo + r + gap, zhi - r - gap
    target = 1.0 + 1.5 * POUR_GAP
    skin = _PUSH_SKIN * 2 * float(r.max())
    cutoff = 2 * float(r.max()) * target + skin
    pairs, ref = None, None
    pos = pos.copy()
    for _ in range(_PUSH_ROUNDS):
        if pairs is None or np.max(np.sum((pos - ref) ** 2, axis=1)) > (0.5 * skin) ** 2:
            pairs = cKDTree(pos).query_pairs(cutoff, output_type="ndarray")
            ref = pos.copy()
        i, j = pairs[:, 0], pairs[:, 1]
        diff = pos[j] - pos[i]
        dist = np.sqrt(np.einsum("ij,ij->i", diff, diff))
        s = r[i] + r[j]
        near = dist < s * (1.0 + POUR_GAP)
        if not near.any():
            return pos
        i, j, diff, dist, s = i[near], j[near], diff[near], dist[near], s[near]
        tiny = dist < 1e-12 * s
        if tiny.any():  # coincident centres: any direction
            diff[tiny] = rng.normal(size=(int(tiny.sum()), 3))
            dist[tiny] = np.linalg.norm(diff[tiny], axis=1)
        push = (0.5 * (s * target - dist) / dist)[:, None] * diff
        moved = np.unique(np.concatenate([i, j]))
        move = np.zeros((len(pos), 3))
        for axis in range(3):
            move[:, axis] = (np.bincount(j, push[:, axis], minlength=len(pos))
                             - np.bincount(i, push[:, axis], minlength=len(pos)))
        pos[moved] += move[moved]
        rad = np.hypot(pos[moved, 0], pos[moved, 1])
        scale = np.clip(rad, lo_r[moved], hi_r[moved]) / np.maximum(rad, 1e-300)
        pos[moved, 0] *= scale
        pos[moved, 1] *= scale
        pos[moved, 2] = np.clip(pos[moved, 2], lo_z[moved], hi_z[moved])
    raise ValueError("the poured grains could not be pushed apart: lower the packing")


# ------------------------------------------------------------------ periodicity of the roughness
def angular_density_spectrum(xy, n_bins, weights=None):
    """Power of the Fourier modes in theta of the bead density, normalised to 1 for random angles.

    The beads' angles are binned into ``n_bins`` equal bins; P_k = |sum_j (h_j - mean h)
    exp(-2 pi i j k / n_bins)|^2 / sum_i w_i^2 for k = 0 .. n_bins // 2, with h_j the (weighted)
    count of bin j. For independent uniform angles P_k averages 1 (an exponential variable) for
    every k >= 1; a layer periodic in theta with n beads per turn shows P_n of order n^2 / N. The
    bins average the modes near n_bins / 2 down (a sinc).

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Bead centres (m).
    n_bins : int
        Number of angular bins (even).
    weights : ndarray, shape (n,), optional
        Weight of each bead (default 1).

    Returns
    -------
    ndarray, shape (n_bins // 2 + 1,)
        P_k; P_0 = 0.
    """
    w = np.ones(len(xy)) if weights is None else np.asarray(weights, dtype=float)
    theta = np.mod(np.arctan2(xy[:, 1], xy[:, 0]), 2 * math.pi)
    h, _ = np.histogram(theta, bins=n_bins, range=(0.0, 2 * math.pi), weights=w)
    power = np.abs(np.fft.rfft(h - h.mean())) ** 2 / np.sum(w**2)
    power[0] = 0.0
    return power


def angular_roughness_spectrum(xy, inner_radius, outer_radius, bead_diameter, grain_diameter=None,
                               n_bins=128, spacing=None):
    """Power of the Fourier modes in theta of the surface a grain slides on, relative to its
    median mode (the noise floor).

    A grain of radius R in contact with the layer at plane position p has its centre at height
    z(p) = sqrt((a + R)^2 - f(p)^2) from the plane of bead centres (f(p): distance to the nearest
    bead; z = 0 where the grain would pass). z is sampled on circles every ``spacing`` between
    ``inner_radius`` and ``outer_radius``, averaged into ``n_bins`` angular bins per circle; the
    power of each circle's profile is summed over the circles and divided by its median over
    k >= 1. Rings of different bead counts n_k drifting in and out of registry make the surface
    repeat n_{k+1} - n_k times a turn: a peak at that k, which a random layer does not have (ring
    layers also show their combs n_k aliased by the binning, at |n_k - m n_bins|).

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Bead centres (m).
    inner_radius, outer_radius : float
        Radii sampled (m), e.g. the band of bead centres.
    bead_diameter : float
        Bead diameter 2 a (m).
    grain_diameter : float, optional
        Grain diameter 2 R (m); default ``bead_diameter``.
    n_bins : int
        Angular bins per circle (even).
    spacing : float, optional
        Sampling step along and across the circles (m); default a quarter bead diameter.

    Returns
    -------
    ndarray, shape (n_bins // 2 + 1,)
        Power of mode k over the median power of modes 1 .. n_bins // 2; entry 0 is 0.
    """
    a = bead_diameter / 2
    R = a if grain_diameter is None else grain_diameter / 2
    step = 0.25 * bead_diameter if spacing is None else spacing
    tree = cKDTree(xy)
    n_circles = max(2, int(round((outer_radius - inner_radius) / step)) + 1)
    radii = np.linspace(inner_radius, outer_radius, n_circles)
    power = np.zeros(n_bins // 2 + 1)
    for radius in radii:
        per_bin = max(1, int(math.ceil(2 * math.pi * radius / step / n_bins)))
        phi = (np.arange(per_bin * n_bins) + 0.5) * 2 * math.pi / (per_bin * n_bins)
        f, _ = tree.query(np.column_stack([radius * np.cos(phi), radius * np.sin(phi)]))
        z = np.sqrt(np.clip((a + R) ** 2 - f**2, 0.0, None)).reshape(n_bins, per_bin).mean(axis=1)
        power += np.abs(np.fft.rfft(z - z.mean())) ** 2
    power[0] = 0.0
    return power / np.median(power[1:])


# ------------------------------------------------------------------ wall meshes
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
