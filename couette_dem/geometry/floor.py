"""Grains glued to the floor: a jittered hexagonal layer (:func:`rough_floor`) or a random layer
that no free grain passes to touch the floor plane (:func:`random_rough_floor`). Lengths in m."""

from __future__ import annotations

import math

import numpy as np

from .constants import FLOOR_COVERAGE, PASSAGE_MARGIN, PLATE_COVERAGE_MAX
from .packing import _annulus_grid, _annulus_points, _check_margin, _fill_holes, _Packer, _rsa_annulus


def rough_floor(inner_radius: float, outer_radius: float, diameter: float, seed: int) -> np.ndarray:
    """Grains glued to the floor: a jittered hexagonal layer touching z = 0 (positions in m)."""
    rng = np.random.default_rng([seed, 1])
    a = diameter / 2
    xy = _annulus_grid(inner_radius + a, outer_radius - a, 1.02 * diameter, rng, hexagonal=True)
    z = np.full(len(xy), a)
    return np.column_stack([xy, z])


def random_rough_floor(
    inner_radius: float,
    outer_radius: float,
    diameter: float,
    seed: int,
    coverage: float | None = None,
    *,
    grain_diameter: float | None = None,
    margin: float = PASSAGE_MARGIN,
) -> np.ndarray:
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
        raise ValueError(
            f"floor coverage = {cov!r} is invalid: random sequential addition saturates "
            f"at {reached:.4f} in this channel; allowed: 0 <= coverage < {reached:.4f}"
        )
    xy = packer.pos[: packer.n].copy()
    if len(xy) < 3:
        xy = np.vstack([xy, _annulus_points(rng, 3, r_lo, r_hi)])
    _check_margin(margin, "floor margin")
    reach = (1 - margin) * 2 * math.sqrt(a * R)
    domain = (inner_radius + R, outer_radius - R)
    xy = _fill_holes(xy, (r_lo, r_hi), domain, reach, d, rng, "random rough floor")
    return np.column_stack([xy, np.full(len(xy), a)])
