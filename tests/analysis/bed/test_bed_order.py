"""Packing and order measures against analytic references: exact slices of spheres, the
layering fit, Q6 of fcc and hcp lattices and of random points."""

import math

import numpy as np
import pytest
from scipy import integrate

from couette_dem.analysis.bed import order as bed_order

R = 0.001  # m, sphere radius


def test_slab_volume_is_the_integral_of_the_cross_section():
    def exact(zc, lo, hi):
        lo, hi = max(lo, zc - R), min(hi, zc + R)
        if hi <= lo:
            return 0.0
        return integrate.quad(lambda z: math.pi * (R * R - (z - zc) ** 2), lo, hi)[0]

    for zc, lo, hi in [
        (1e-3, 0.0, 5e-4),
        (1e-3, 5e-4, 1.2e-3),
        (1e-3, 1.9e-3, 3e-3),
        (1e-3, -1.0, 1.0),
        (1e-3, 2.5e-3, 3e-3),
        (3.3e-3, 2.6e-3, 2.9e-3),
    ]:
        assert bed_order.slab_volume(zc, R, lo, hi) == pytest.approx(exact(zc, lo, hi), rel=1e-12, abs=1e-24)
    edges = np.arange(0.0, 6e-3 + 1e-12, 5e-4)
    z = np.array([1e-3, 1.37e-3, 4.21e-3])
    total = bed_order.packing_fraction_profile(z, R, edges, 1.0).sum() * 5e-4
    assert total == pytest.approx(3 * 4.0 / 3.0 * math.pi * R**3, rel=1e-12)


def fcc(n, d=1.0):
    """fcc lattice, nearest neighbours at distance d, n^3 cubic cells."""
    a = d * math.sqrt(2.0)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    cells = np.array([[i, j, k] for i in range(n) for j in range(n) for k in range(n)])
    return (cells[:, None, :] + basis[None]).reshape(-1, 3) * a


def stacked(layers, order, d, size):
    """Close-packed triangular layers (spacing d sqrt(2/3)) stacked in the order given
    ('ABC' fcc, 'AB' hcp), each layer covering [-size, size]^2, the first at z = d / 2."""
    shift = {"A": (0.0, 0.0), "B": (0.5, math.sqrt(3) / 6), "C": (1.0, math.sqrt(3) / 3)}
    m = int(size / d) + 2
    j, i = np.mgrid[-2 * m : 2 * m, -m:m]
    pts = []
    for k in range(layers):
        sx, sy = shift[order[k % len(order)]]
        x = (i + 0.5 * (j % 2) + sx) * d
        y = (j * math.sqrt(3) / 2 + sy) * d
        z = np.full(x.shape, d / 2 + k * d * math.sqrt(2.0 / 3.0))
        pts.append(np.column_stack([x.ravel(), y.ravel(), z.ravel()]))
    pts = np.concatenate(pts)
    return pts[np.all(np.abs(pts[:, :2]) <= size, axis=1)]


def test_q6_of_lattices_and_random_points():
    rng = np.random.default_rng(4)
    pts = fcc(8)
    inner = np.all((pts > pts.min(0) + 1.5) & (pts < pts.max(0) - 1.5), axis=1)
    q = bed_order.bond_order_q6(pts, 1.2, centres=inner)
    assert q["global"] == pytest.approx(0.5745, abs=5e-4)
    assert q["local"] == pytest.approx(0.5745, abs=5e-4)
    assert q["n_bonds"] == 12 * inner.sum()
    rot, _ = np.linalg.qr(rng.normal(size=(3, 3)))  # rotation invariance
    assert bed_order.bond_order_q6(pts @ rot.T, 1.2, centres=inner)["global"] == pytest.approx(0.5745, abs=5e-4)
    hcp = stacked(8, "AB", 1.0, 6.0)
    inner = np.all((hcp > hcp.min(0) + 1.5) & (hcp < hcp.max(0) - 1.5), axis=1)
    assert bed_order.bond_order_q6(hcp, 1.2, centres=inner)["global"] == pytest.approx(0.4848, abs=5e-4)
    fcc_stack = stacked(8, "ABC", 1.0, 6.0)
    inner = np.all((fcc_stack > fcc_stack.min(0) + 1.5) & (fcc_stack < fcc_stack.max(0) - 1.5), axis=1)
    assert bed_order.bond_order_q6(fcc_stack, 1.2, centres=inner)["global"] == pytest.approx(0.5745, abs=5e-4)
    random = rng.uniform(0.0, 20.0, (4500, 3))
    inner = np.all((random > 1.5) & (random < 18.5), axis=1)
    q = bed_order.bond_order_q6(random, 1.2, centres=inner)
    assert q["n_bonds"] > 5000 and q["global"] < 0.04  # ~1/sqrt(bonds) from chance
    assert bed_order.bond_order_q6(random[:1], 1.2)["global"] is None


def test_layering_fit():
    z = np.linspace(0.0, 5 * 2 * R, 41)
    phi = 0.6 * (1.0 + 0.2 * np.cos(2 * math.pi * z / (0.9 * 2 * R) + 0.7))
    lay = bed_order.layering(z, phi, 2 * R)
    assert lay["amplitude"] == pytest.approx(0.2, rel=1e-6)
    assert lay["period"] == pytest.approx(0.9)
    assert bed_order.layering(z, np.full_like(z, 0.6), 2 * R)["amplitude"] == pytest.approx(0.0, abs=1e-12)
