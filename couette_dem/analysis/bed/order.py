"""Packing and order of a bed of spheres: the volume of spheres sliced by horizontal slabs (a
packing-fraction profile), the layering of that profile, the Steinhardt bond-orientational
order Q6. Is the bed a crystal?

A poured bed of mono-disperse spheres must come out disordered (random loose / close packing,
packing fraction ~0.58-0.64); a pour from a lattice that is too regular, or too gentle, can
leave layers parallel to the floor or crystallites, which change the bed's strength.

Layering
    ``a / c`` of the least-squares fit phi(z) = c + a cos(2 pi z / lambda + p) of a density
    profile, the largest over periods lambda in [0.7, 1.3] d (fcc (111) layers: 0.816 d). For
    perfect layers of spheres of radius R sliced into bins of height h the amplitude is
    6 (sin x - x cos x) / x^3 times sin(pi h / lambda) / (pi h / lambda), x = 2 pi R / lambda
    (0.205 for fcc (111) in bins of d / 4); a flat profile gives ~0.
Q6
    Bonds join points closer than the cut-off (1.2 d for spheres of diameter d). With
    q6m = mean over bonds of Y6m(bond direction), Q6 = sqrt(4 pi / 13 sum_{m=-6..6} |q6m|^2).
    ``global`` averages over every bond of the chosen centres: 0.5745 for fcc, 0.4848 for hcp,
    ~1/sqrt(bonds) for random points, smaller for a polycrystal whose grains are oriented
    differently. ``local`` is the mean over centres of each one's own q6 (from its bonds only):
    0.5745 for fcc and 0.4848 for hcp too, but for disorder it depends on the number of
    neighbours (0.54 for sparse random points, about 4 neighbours), so read it against a
    reference. Y6m is even, so a bond's direction does not matter.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike
from scipy import special
from scipy.spatial import cKDTree

#: neighbour cut-off of the bond-orientational order, grain diameters
Q6_CUTOFF = 1.2

#: periods searched for the layering of phi(z), grain diameters
LAYER_PERIODS = np.linspace(0.7, 1.3, 61)


def _volume_below(t: np.ndarray, radius: float | np.ndarray) -> np.ndarray:
    """Volume of a sphere of ``radius`` below a plane at height ``t`` above its centre, m3."""
    t = np.clip(t, -radius, radius)
    return math.pi * (radius + t) ** 2 * (2.0 * radius - t) / 3.0


def slab_volume(zc: ArrayLike, radius: float | np.ndarray, z_lo: ArrayLike, z_hi: ArrayLike) -> np.ndarray:
    """Volume of the spheres (centre heights ``zc``, radii ``radius``, m) between the planes
    ``z_lo`` and ``z_hi`` (m), exactly (spherical caps); m3, broadcast."""
    zc = np.asarray(zc, float)
    return _volume_below(np.asarray(z_hi) - zc, radius) - _volume_below(np.asarray(z_lo) - zc, radius)


def packing_fraction_profile(z: ArrayLike, radius: ArrayLike, edges: ArrayLike, area: float) -> np.ndarray:
    """Packing fraction in each horizontal slab of one configuration.

    Parameters
    ----------
    z, radius : array_like
        Sphere centre heights and radii, m.
    edges : array_like
        Slab edges, m, increasing (n + 1 values for n slabs).
    area : float
        Cross-section of the container, m2.

    Returns
    -------
    numpy.ndarray
        Volume of the spheres inside each slab over the slab's volume (n values).
    """
    edges = np.asarray(edges, float)
    z = np.asarray(z, float)[:, None]
    r = np.broadcast_to(np.asarray(radius, float), z.shape[:1])[:, None]
    vol = slab_volume(z, r, edges[None, :-1], edges[None, 1:]).sum(axis=0)
    return vol / (area * np.diff(edges))


def _y6(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Y_6^m(theta polar, phi azimuth) for m = 0..6, shape (7, n)."""
    m = np.arange(7)[:, None]
    if hasattr(special, "sph_harm_y"):  # scipy >= 1.15: sph_harm_y(n, m, polar, azimuth)
        return special.sph_harm_y(6, m, theta[None, :], phi[None, :])
    return special.sph_harm(m, 6, phi[None, :], theta[None, :])  # older: (m, n, azimuth, polar)


def _q_from_qm(qm: np.ndarray) -> np.ndarray:
    """sqrt(4 pi / 13 sum_{m=-6..6} |q6m|^2) from the m >= 0 components (|q_-m| = |q_m|)."""
    power = np.abs(qm[0]) ** 2 + 2.0 * np.sum(np.abs(qm[1:]) ** 2, axis=0)
    return np.sqrt(4.0 * math.pi / 13.0 * power)


def bond_order_q6(points: ArrayLike, cutoff: float, centres: ArrayLike | None = None) -> dict:
    """Steinhardt bond-orientational order Q6 of a set of points (see the module docstring).

    Parameters
    ----------
    points : array_like, shape (n, 3)
        Positions, m (any length unit).
    cutoff : float
        Two points closer than this are bonded (neighbours), same unit as ``points``.
    centres : array_like of bool, shape (n,), optional
        The points whose bonds count (e.g. grains away from the walls); default all. Their
        neighbours may be any point.

    Returns
    -------
    dict
        ``global`` (Q6 of all bonds of the centres; a bond between two centres counts twice),
        ``local`` (mean over centres with a bond of their own q6), ``n_bonds`` (bonds counted,
        pairs times centres in them), ``n_centres`` (centres with a bond). None values without
        bonds.
    """
    points = np.asarray(points, float)
    n = len(points)
    centres = np.ones(n, bool) if centres is None else np.asarray(centres, bool)
    empty = {"global": None, "local": None, "n_bonds": 0, "n_centres": 0}
    if n < 2 or not centres.any():
        return empty
    pairs = cKDTree(points).query_pairs(cutoff, output_type="ndarray")
    weight = centres[pairs[:, 0]].astype(float) + centres[pairs[:, 1]] if len(pairs) else np.zeros(0)
    pairs, weight = pairs[weight > 0], weight[weight > 0]
    if len(pairs) == 0:
        return empty
    bond = points[pairs[:, 1]] - points[pairs[:, 0]]
    theta = np.arccos(np.clip(bond[:, 2] / np.linalg.norm(bond, axis=1), -1.0, 1.0))
    y = _y6(theta, np.arctan2(bond[:, 1], bond[:, 0]))  # (7, bonds)
    qm_global = (y * weight).sum(axis=1) / weight.sum()
    sums = np.zeros((7, n), complex)  # per point: sum of Y6m over its bonds (both ends)
    for idx in (pairs[:, 0], pairs[:, 1]):
        for m in range(7):
            sums[m] += np.bincount(idx, weights=y[m].real, minlength=n) + 1j * np.bincount(
                idx, weights=y[m].imag, minlength=n
            )
    nb = np.bincount(pairs.ravel(), minlength=n)
    own = centres & (nb > 0)
    q_local = _q_from_qm(sums[:, own] / nb[own])
    return {
        "global": float(_q_from_qm(qm_global[:, None])[0]),
        "local": float(q_local.mean()),
        "n_bonds": int(weight.sum()),
        "n_centres": int(own.sum()),
    }


def layering(z: ArrayLike, phi: ArrayLike, diameter: float, periods: Iterable[float] = LAYER_PERIODS) -> dict:
    """Relative amplitude of the density layering phi(z) = c + a cos(2 pi z / lambda + p).

    Parameters
    ----------
    z, phi : array_like
        Bin centres (m) and packing fractions of the bins to use (the bulk).
    diameter : float
        Grain diameter d, m.
    periods : array_like
        Periods lambda tried, grain diameters.

    Returns
    -------
    dict
        ``amplitude`` a / c of the least-squares fit, the largest over ``periods``;
        ``period`` (grain diameters) where it is found; None values with fewer than 5 bins.
    """
    z, phi = np.asarray(z, float), np.asarray(phi, float)
    if z.size < 5:
        return {"amplitude": None, "period": None}
    best: tuple[float, float | None] = (-1.0, None)
    for lam in periods:
        arg = 2.0 * math.pi * z / (lam * diameter)
        basis = np.column_stack([np.ones_like(z), np.cos(arg), np.sin(arg)])
        coef, *_ = np.linalg.lstsq(basis, phi, rcond=None)
        amp = math.hypot(coef[1], coef[2]) / coef[0] if coef[0] > 0 else math.nan
        if amp > best[0]:
            best = (amp, float(lam))
    return {"amplitude": float(best[0]), "period": best[1]}
