"""The plate's glued bead layer: :class:`PlateLayer`, on concentric rings (:func:`plate_layer`) or
at random with rim rows and no hole a grain passes (:func:`random_plate_layer`), and its coverage
(:func:`layer_coverage`). Lengths in m."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from couette_dem.common.errors import ConfigError

from .constants import PASSAGE_MARGIN, PLATE_COVERAGE, PLATE_COVERAGE_MAX, RING_SPACING, RSA_DISC_SATURATION
from .packing import _check_margin, _fill_holes, _Packer, _rsa_annulus

# Tuning of the algorithms (not physics)
_RIM_SPREAD_MIN = 0.05  # rim rows need gaps that may vary by at least 5 %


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
    def n(self) -> int:
        return len(self.xy)

    @property
    def radius2(self) -> np.ndarray:
        """Squared distance of each bead from the axis (m2)."""
        return np.einsum("ij,ij->i", self.xy, self.xy)


def plate_layer(inner_radius: float, outer_radius: float, clearance: float, bead_diameter: float) -> PlateLayer:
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
    return PlateLayer(
        xy=xy, marker=int(drive_start), drivers=drivers, driver_radius=float(radii[k_drive]), bead_diameter=d
    )


# ------------------------------------------------------------------ the random plate layer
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


def random_plate_layer(
    inner_radius: float,
    outer_radius: float,
    clearance: float,
    bead_diameter: float,
    *,
    coverage: float = PLATE_COVERAGE,
    seed: int,
    grain_diameter: float | None = None,
    margin: float = PASSAGE_MARGIN,
    rim_margin: float | None = None,
) -> PlateLayer:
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
    rim_margin : float, optional
        The margin at the two rims, between the rim rows and the walls, where a grain wedged
        against the wall overlaps a bead and the wall at once (default ``margin``).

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
        raise ConfigError(
            "plate.coverage",
            coverage,
            f"must be in [0, {PLATE_COVERAGE_MAX}] (area fraction of the band covered by beads before hole "
            f"filling; random sequential addition saturates at {RSA_DISC_SATURATION})",
        )
    _check_margin(margin, "plate.passage_margin")
    rim_margin = margin if rim_margin is None else rim_margin
    _check_margin(rim_margin, "plate.rim_margin")
    R = dg / 2
    reach = (1 - margin) * (a + R)
    rim_reach = (1 - rim_margin) * (a + R)
    rims = _rims_gaps(inner_radius, outer_radius, clearance, a, R, rim_reach)
    if rims is None:
        lo, hi = 0.0, dg
        for _ in range(60):  # the largest clearance whose rims hold grains back
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _rims_gaps(inner_radius, outer_radius, mid, a, R, rim_reach) else (lo, mid)
        raise ConfigError(
            "plate.radial_clearance",
            clearance,
            f"with beads of {d:g} m and grains of {dg:g} m the random layer holds grains back at the walls "
            f"only for 0 <= clearance < {lo:.4g} m",
        )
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
        raise ConfigError(
            "plate.coverage",
            coverage,
            f"random sequential addition saturates at {reached:.4f} in this band; allowed: "
            f"0 <= coverage < {reached:.4f}",
        )
    xy = _fill_holes(
        packer.pos[: packer.n].copy(),
        (r_lo, r_hi),
        (inner_radius + R, outer_radius - R),
        reach,
        d,
        rng,
        "random plate layer",
    )
    return PlateLayer(xy=xy, marker=0, drivers=np.arange(3), driver_radius=float(r_drive), bead_diameter=d)


def layer_coverage(layer: PlateLayer, inner_radius: float, outer_radius: float, clearance: float) -> float:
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
