"""Placement shared by the plate's random layer, the rough floors and the pour.

Points in an annulus, uniform (:func:`_annulus_points`) or on a rotated grid
(:func:`_annulus_grid`); random sequential addition (RSA) of non-overlapping discs or spheres on
a cell grid (:class:`_Packer`, :class:`_CellGrid`), with the squares still open to a new disc
(:class:`_Voids`) and the annulus filled to a count (:func:`_rsa_annulus`); the holes of a glued
layer, found (:func:`largest_gaps`) and filled (:func:`_fill_holes`) until no grain passes.
Lengths in m.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import Delaunay, cKDTree

from couette_dem.common.errors import ConfigError

from .constants import RING_SPACING

# Tuning of the algorithms (not physics)
_RSA_MAX_ATTEMPTS = 200  # candidate discs per disc asked for, before a band counts as saturated
_VOID_SQUARE = 0.25  # side of the squares that track the area still open to RSA, in diameters
_HOLE_SEARCH_SPACING = 0.02  # step along the edge circles when looking for holes, in diameters
_HOLE_FILL_ROUNDS = 60
_HOLE_TRIALS = 48  # trial positions around a hole for the bead that fills it
_EDGE_REACH = 0.9  # a hole off the band takes a bead within this fraction of the reach


# ------------------------------------------------------------------ points in the annulus
def _annulus_points(rng, n, r_lo, r_hi):
    """``n`` points (m) uniform in area in the annulus r_lo <= r <= r_hi (arrays allowed)."""
    r = np.sqrt(rng.uniform(np.square(r_lo), np.square(r_hi), size=n))
    phi = rng.uniform(0.0, 2 * math.pi, size=n)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi)])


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
        near, far = self.grid.offsets[: self.grid.n_near], self.grid.offsets[self.grid.n_near :]
        for offsets in (near, far):
            idx = np.flatnonzero(ok)
            for start in range(0, len(idx), self.batch_limit):
                sel = idx[start : start + self.batch_limit]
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
            self.grid.cells[self.grid.flat(self.pos[n : self.n])] = -1
            self.n = n

    def place(self, pts, r):
        """Place centres that are known to keep clear of each other (the plate's drivers)."""
        k = len(pts)
        if self.n + k > len(self.pos):
            grow = max(k, len(self.pos))
            self.pos = np.vstack([self.pos, np.zeros((grow, self.pos.shape[1]))])
            self.rad = np.concatenate([self.rad, np.zeros(grow)])
        self.pos[self.n : self.n + k] = pts
        self.rad[self.n : self.n + k] = r
        cells = self.grid.flat(pts)
        if np.any(self.grid.cells[cells] >= 0) or len(np.unique(cells)) < k:
            raise AssertionError("two centres in one cell: they overlap")
        self.grid.cells[cells] = np.arange(self.n, self.n + k)
        self.n += k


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
    voids.close(packer.pos[: packer.n])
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
        voids.close(packer.pos[before : packer.n])
        rate = max(len(got) / k, 1e-4)
    packer.truncate(n_target)
    return True


# ------------------------------------------------------------------ holes of a glued layer
def _check_margin(margin, name):
    if not 0.0 <= margin < 0.5:
        raise ConfigError(
            name, margin, "must be in [0, 0.5) (fraction of the contact distance a grain must squeeze to pass a hole)"
        )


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


def largest_gaps(
    xy: np.ndarray, inner_radius: float, outer_radius: float, spacing: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    on_edge[len(cc) :] = True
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
