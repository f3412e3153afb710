"""The poured bed: grain counts and diameters, the lattice pour (:func:`pour_positions`) and the
random loose pour of mono- or polydisperse grains (:func:`random_pour_positions`). Lengths in m,
volumes in m3."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from .constants import POLYDISPERSITY_MAX, POUR_GAP, POUR_PACKING, POUR_PACKING_MAX, POUR_SPACING
from .packing import _annulus_grid, _Packer

# Tuning of the algorithms (not physics)
_POUR_RSA_MIN_RATE = 0.05  # the pour's RSA stops when fewer candidates than this are kept
_POUR_TRIES = 16  # random draws per remaining grain; the roomiest is kept
_PUSH_ROUNDS = 500
_PUSH_SKIN = 0.3  # neighbour-list skin of the push, in largest diameters


def bed_grain_count(
    inner_radius: float,
    outer_radius: float,
    fill_height: float,
    diameter: float,
    packing: float,
    floor_height: float = 0.0,
) -> int:
    """Number of grains that fill the annulus to ``fill_height`` at volume fraction ``packing``."""
    if fill_height <= 0:
        return 0
    volume = math.pi * (outer_radius**2 - inner_radius**2) * max(fill_height - floor_height, 0.0)
    return int(round(packing * volume / (math.pi * diameter**3 / 6)))


def pour_positions(
    inner_radius: float, outer_radius: float, n_grains: int, diameter: float, seed: int, floor_height: float = 0.0
) -> np.ndarray:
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


def pour_height(
    inner_radius: float, outer_radius: float, n_grains: int, diameter: float, floor_height: float = 0.0
) -> float:
    """Height (m) of the top of the loose poured lattice of :func:`pour_positions`."""
    if n_grains == 0:
        return floor_height
    rng = np.random.default_rng(0)
    per_layer = len(
        _annulus_grid(
            inner_radius + 0.55 * diameter,
            outer_radius - 0.55 * diameter,
            POUR_SPACING * diameter,
            rng,
            hexagonal=False,
        )
    )
    n_layers = -(-n_grains // max(per_layer, 1))
    return floor_height + 0.55 * diameter + (n_layers - 1) * POUR_SPACING * diameter + 0.5 * diameter


def grain_diameters(n: int, diameter: float, polydispersity: float, seed: int) -> np.ndarray:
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
        raise ValueError(
            f"grains.polydispersity = {polydispersity!r} is invalid: must be in "
            f"[0, {POLYDISPERSITY_MAX}] (relative half-width of the diameter range)"
        )
    if polydispersity == 0.0:
        return np.full(n, float(diameter))
    rng = np.random.default_rng([seed, 5])
    u = (rng.permutation(n) + rng.uniform(0.0, 1.0, n)) / n
    return diameter * (1.0 + polydispersity * (2.0 * u - 1.0))


def mean_grain_volume(diameter: float, polydispersity: float = 0.0) -> float:
    """Mean volume (m3) of grains with diameters uniform in [d (1 - p), d (1 + p)]:
    pi d^3 (1 + p^2) / 6 (d in m, p dimensionless)."""
    return math.pi * diameter**3 * (1.0 + polydispersity**2) / 6.0


def polydisperse_grain_count(
    inner_radius: float,
    outer_radius: float,
    fill_height: float,
    diameter: float,
    packing: float,
    *,
    polydispersity: float = 0.0,
    floor_height: float = 0.0,
) -> int:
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


def random_pour_height(
    inner_radius: float,
    outer_radius: float,
    diameters: ArrayLike,
    packing: float = POUR_PACKING,
    floor_height: float = 0.0,
) -> float:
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


def random_pour_positions(
    inner_radius: float,
    outer_radius: float,
    n_grains: int,
    diameters_or_diameter: float | ArrayLike,
    seed: int,
    floor_height: float = 0.0,
    packing: float = POUR_PACKING,
) -> tuple[np.ndarray, float]:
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
        raise ValueError(
            f"pour packing = {packing!r} is invalid: must be in (0, {POUR_PACKING_MAX}] "
            "(volume fraction of the loose random pour)"
        )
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
            move[:, axis] = np.bincount(j, push[:, axis], minlength=len(pos)) - np.bincount(
                i, push[:, axis], minlength=len(pos)
            )
        pos[moved] += move[moved]
        rad = np.hypot(pos[moved, 0], pos[moved, 1])
        scale = np.clip(rad, lo_r[moved], hi_r[moved]) / np.maximum(rad, 1e-300)
        pos[moved, 0] *= scale
        pos[moved, 1] *= scale
        pos[moved, 2] = np.clip(pos[moved, 2], lo_z[moved], hi_z[moved])
    raise ValueError("the poured grains could not be pushed apart: lower the packing")
