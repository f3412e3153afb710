"""How the engine splits the cell among MPI ranks, and what the split costs.

The engine cuts its box into a grid of equal bricks, one per rank (LIGGGHTS-PUBLIC 3.8 has no
``balance`` command to move the cuts), and the slowest rank sets the pace. The cell is an
annulus in a square box: bricks over the empty core hold few grains, bricks over the ring
many. Left to itself (``processors * * 1``) the engine picks the grid of least brick surface
(``ProcMap::best_factors`` of its source), which on the annulus is uneven from 16 ranks on
(4 x 4: the busiest brick holds 1.6x the mean). Two columns of ranks / 2 bricks keep every
brick on the ring, at the price of thinner bricks and so a larger halo of ghost atoms.

* :func:`engine_grid`: the grid the engine would choose for ``processors * * 1``;
* :func:`imbalance`: the busiest brick's share of the grains over the mean (1 is even);
* :func:`halo`: ghost atoms over owned atoms;
* :func:`load`: the busiest brick's owned and ghost atoms over the mean owned, the pace of a
  step when a ghost costs as much as an owned atom;
* :func:`decomposition`: the grid the deck asks for (the least load; the engine's own when it is
  as light), with its figures and the engine's.

The bed is taken as uniform over the annulus (grains, floor grains, plate beads and the still
base alike): the load of a brick is the area of the ring it covers. ``tests/engine/test_decomposition.py``
checks the areas against an exact integral and the grids, atoms and ghosts per rank against the
engine's own (its ``Nlocal`` and ``Nghost`` on 16 ranks).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from couette_dem.scene.plan import Plan

#: sampling points per side of the box when measuring the ring's area in each brick
SAMPLES = 800
#: an imbalance this close to the engine grid's counts as equal (the engine's grid is kept)
TOLERANCE = 1e-3


def _factors(ranks: int) -> list[tuple[int, int, int]]:
    """The engine's list of 3-factorisations of ``ranks`` (``ProcMap::factor``), culled to
    pz = 1 the way ``ProcMap::cull_user`` culls (the last entry moves into a culled one's
    place), so that ties break as the engine breaks them."""
    factors = [
        (i, j, ranks // i // j)
        for i in range(1, ranks + 1)
        if ranks % i == 0
        for j in range(1, ranks // i + 1)
        if (ranks // i) % j == 0
    ]
    n, k = len(factors), 0
    while k < n:
        if factors[k][2] != 1:
            factors[k] = factors[n - 1]
            n -= 1
        else:
            k += 1
    return factors[:n]


def engine_grid(ranks: int, box: tuple) -> tuple[int, int]:
    """(px, py): the grid the engine chooses for ``processors * * 1`` on ``ranks`` ranks in the
    box ``box`` (xlo, xhi, ylo, yhi, zlo, zhi, m): the least brick surface, the first of equals."""
    lx, ly, lz = box[1] - box[0], box[3] - box[2], box[5] - box[4]
    areas = (lx * ly, lx * lz, ly * lz)
    best, best_surf = (1, 1), 2.0 * sum(areas)
    for px, py, pz in _factors(ranks):
        surf = areas[0] / px / py + areas[1] / px / pz + areas[2] / py / pz
        if surf < best_surf:
            best, best_surf = (px, py), surf
    return best


def _ring_points(box: tuple, inner: float, outer: float) -> tuple[np.ndarray, np.ndarray]:
    """(x, y), m: the points of a :data:`SAMPLES` x :data:`SAMPLES` grid over the box (m) that
    lie on the ring inner <= r <= outer (m)."""
    x = box[0] + (np.arange(SAMPLES) + 0.5) / SAMPLES * (box[1] - box[0])
    y = box[2] + (np.arange(SAMPLES) + 0.5) / SAMPLES * (box[3] - box[2])
    xx, yy = np.meshgrid(x, y, indexing="ij")
    r = np.hypot(xx, yy)
    ring = (r >= inner) & (r <= outer)
    return xx[ring], yy[ring]


def _counts(px: int, py: int, box: tuple, points: tuple, cutoff: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(owned, ghosts): the ring's sample ``points`` (:func:`_ring_points`) in each of the
    px x py bricks of the box (m), and within ``cutoff`` (m) outside it (the brick's halo)."""
    rx, ry = points
    ix = np.minimum(((rx - box[0]) / (box[1] - box[0]) * px).astype(int), px - 1)
    iy = np.minimum(((ry - box[2]) / (box[3] - box[2]) * py).astype(int), py - 1)
    owned = np.bincount(ix * py + iy, minlength=px * py)
    if cutoff <= 0.0:
        return owned, np.zeros_like(owned)
    xs, ys = np.linspace(box[0], box[1], px + 1), np.linspace(box[2], box[3], py + 1)
    near = np.zeros_like(owned)
    for i in range(px):
        in_x = (rx >= xs[i] - cutoff) & (rx < xs[i + 1] + cutoff)
        for j in range(py):
            near[i * py + j] = np.count_nonzero(in_x & (ry >= ys[j] - cutoff) & (ry < ys[j + 1] + cutoff))
    return owned, near - owned


def _imbalance(owned: np.ndarray) -> float:
    return float(owned.max() / owned.mean())


def _halo(owned: np.ndarray, ghosts: np.ndarray) -> float:
    return float(ghosts.sum() / owned.sum())


def _load(owned: np.ndarray, ghosts: np.ndarray) -> float:
    return float((owned + ghosts).max() / owned.mean())


def imbalance(px: int, py: int, box: tuple, inner: float, outer: float) -> float:
    """The busiest brick's share of the ring over the mean share, on a px x py grid of the box
    (m) for a ring of radii ``inner`` and ``outer`` (m): 1 when every rank holds as many grains."""
    owned, _ = _counts(px, py, box, _ring_points(box, inner, outer))
    return _imbalance(owned)


def halo(px: int, py: int, box: tuple, inner: float, outer: float, cutoff: float) -> float:
    """Ghost atoms over owned atoms, all ranks together, on a px x py grid of the box (m) for a
    ring of radii ``inner`` and ``outer`` (m): the ring's area within ``cutoff`` (m, the
    neighbour cut-off: a grain diameter and the skin) outside each brick, over its area inside.
    A rank exchanges its halo every step and computes the pairs that cross its faces again
    (``newton off``): the part of the work that grows with the ranks."""
    return _halo(*_counts(px, py, box, _ring_points(box, inner, outer), cutoff))


def load(px: int, py: int, box: tuple, inner: float, outer: float, cutoff: float) -> float:
    """The busiest brick's owned and ghost atoms over the mean owned (>= 1): the pace of a step
    when a ghost costs as much as an owned atom (an upper bound: ghosts are not integrated)."""
    return _load(*_counts(px, py, box, _ring_points(box, inner, outer), cutoff))


def decomposition(plan: Plan, ranks: int | None = None) -> dict:
    """The split of ``plan``'s cell among ``ranks`` ranks (default the scene's).

    Returns
    -------
    dict
        ``grid`` (px, py, 1) the deck asks for: the grid with pz = 1 of the least
        :func:`load`, the engine's own choice when that is as light (within
        :data:`TOLERANCE`); its ``imbalance`` (busiest rank's grains over the mean, >= 1),
        ``halo`` (ghost atoms over owned ones) and ``load``; ``engine_grid``,
        ``engine_imbalance`` and ``engine_load``, the same for ``processors * * 1``;
        ``atoms_per_rank`` (mean) and ``atoms_busiest_rank``; ``efficiency_bound`` = 1 /
        ``imbalance``, the parallel efficiency the split allows before any communication.
    """
    ranks = plan.scene.numerics.ranks if ranks is None else ranks
    cell, g = plan.scene.cell, plan.scene.grains
    box = plan.box
    points = _ring_points(box, cell.inner_radius, cell.outer_radius)
    cutoff = g.diameter * (1 + g.polydispersity) + plan.neighbor_skin if ranks > 1 else 0.0
    counts = {(px, py): _counts(px, py, box, points, cutoff) for px, py, _ in _factors(ranks)}
    own = engine_grid(ranks, box)
    grid = own
    for candidate, c in counts.items():  # in the engine's order: the first of equals stays
        if _load(*c) < _load(*counts[grid]) - TOLERANCE:
            grid = candidate
    mean = plan.n_atoms / ranks
    grid_imbalance = _imbalance(counts[grid][0])
    return {
        "ranks": ranks,
        "grid": (*grid, 1),
        "imbalance": grid_imbalance,
        "halo": _halo(*counts[grid]),
        "load": _load(*counts[grid]),
        "engine_grid": (*own, 1),
        "engine_imbalance": _imbalance(counts[own][0]),
        "engine_load": _load(*counts[own]),
        "atoms_per_rank": mean,
        "atoms_busiest_rank": mean * grid_imbalance,
        "efficiency_bound": 1.0 / grid_imbalance,
    }


def processors_line(plan: Plan) -> str:
    """The ``processors`` command's arguments for ``plan``: ``1 1 1`` serial, ``* * 1`` when the
    engine's own grid is as even as any, else the grid of :func:`decomposition`."""
    ranks = plan.scene.numerics.ranks
    if ranks == 1:
        return "1 1 1"
    split = decomposition(plan)
    if split["grid"] == split["engine_grid"]:
        return "* * 1"
    return " ".join(str(n) for n in split["grid"])
