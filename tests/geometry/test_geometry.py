"""Generated geometry: plate layers (rings and random), bead masses, floors, pours, spectra."""

import math
import time

import numpy as np
import pytest
from scipy.spatial import Delaunay, cKDTree

from couette_dem import geometry

D = 0.002  # bead and grain diameter of the paper (m)
PAPER = (0.10, 0.18)  # wall radii of the paper's cell (m)
SCALED = (0.03, 0.05)  # the demo's scaled cell (m)
CLEARANCE = 0.001


@pytest.fixture(scope="module")
def paper_random():
    return geometry.random_plate_layer(*PAPER, CLEARANCE, D, seed=1)


@pytest.fixture(scope="module")
def scaled_random():
    return geometry.random_plate_layer(*SCALED, CLEARANCE, D, seed=1)


@pytest.fixture(scope="module")
def paper_rings():
    return geometry.plate_layer(*PAPER, CLEARANCE, D)


def _circumcircles(xy):
    """Centres and radii of the Delaunay triangles' circumcircles (empty circles)."""
    p = xy[Delaunay(xy).simplices]
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    den = 2 * ((a[:, 0] - c[:, 0]) * (b[:, 1] - c[:, 1]) - (b[:, 0] - c[:, 0]) * (a[:, 1] - c[:, 1]))
    ok = np.abs(den) > 1e-18
    a2, b2, c2 = (np.sum(q**2, axis=1) for q in (a, b, c))
    ux = ((a2 - c2) * (b[:, 1] - c[:, 1]) - (b2 - c2) * (a[:, 1] - c[:, 1])) / np.where(ok, den, 1)
    uy = ((b2 - c2) * (a[:, 0] - c[:, 0]) - (a2 - c2) * (b[:, 0] - c[:, 0])) / np.where(ok, den, 1)
    centre = np.column_stack([ux, uy])[ok]
    return centre, np.linalg.norm(centre - c[ok], axis=1)


def _largest_hole(xy, r_in, r_out):
    """Largest distance from a point of the annulus r_in <= r <= r_out to its nearest centre:
    empty circumcircles centred inside it, and its two edge circles sampled every d / 500."""
    centre, radius = _circumcircles(xy)
    rc = np.hypot(centre[:, 0], centre[:, 1])
    inside = radius[(rc >= r_in) & (rc <= r_out)]
    step = D / 500
    tree = cKDTree(xy)
    edge = 0.0
    for r in (r_in, r_out):
        phi = np.linspace(0, 2 * math.pi, int(2 * math.pi * r / step), endpoint=False)
        dist, _ = tree.query(np.column_stack([r * np.cos(phi), r * np.sin(phi)]))
        edge = max(edge, dist.max() + step / 2)  # the distance is 1-Lipschitz along the circle
    return max(inside.max(initial=0.0), edge)


# ------------------------------------------------------------------ ring layer (kept as an option)
def test_plate_layer_fits_and_marks(paper_rings):
    layer = paper_rings
    r = np.sqrt(layer.radius2)
    assert r.min() - 0.001 >= 0.10 + 0.001 - 1e-12  # bead surface keeps the clearance
    assert r.max() + 0.001 <= 0.18 - 0.001 + 1e-12
    assert layer.xy[layer.marker, 1] == pytest.approx(0.0, abs=1e-15)
    assert layer.xy[layer.marker, 0] > 0
    ang = np.sort(np.arctan2(layer.xy[layer.drivers, 1], layer.xy[layer.drivers, 0]) % (2 * math.pi))
    assert np.allclose(np.diff(ang), 2 * math.pi / 3)
    assert np.allclose(r[layer.drivers], layer.driver_radius)
    assert 1.5e4 < layer.n < 2.2e4


def test_ring_bead_masses_unchanged(paper_rings):
    """Rings keep the one-parameter masses: equal on a ring, and the old bounds exactly."""
    layer = paper_rings
    s = layer.radius2 + 0.4 * (D / 2) ** 2
    assert geometry.inertia_bounds(layer, 1.3) == (1.3 * s.min(), 1.3 * s.max())
    m = geometry.bead_masses(layer, 1.3, 0.020)
    ring = np.round(np.sqrt(layer.radius2), 9)
    for r in np.unique(ring)[::7]:
        on = m[ring == r]
        assert np.ptp(on) <= 1e-12 * on.max()
    assert m.sum() == pytest.approx(1.3, rel=1e-12)
    assert np.sum(m * s) == pytest.approx(0.020, rel=1e-9)


# ------------------------------------------------------------------ random plate layer
@pytest.mark.parametrize("cell", [PAPER, SCALED])
def test_random_layer_fits_marks_and_drives(cell):
    ri, ro = cell
    layer = geometry.random_plate_layer(ri, ro, CLEARANCE, D, seed=3)
    r = np.sqrt(layer.radius2)
    assert r.min() - D / 2 >= ri + CLEARANCE - 1e-12
    assert r.max() + D / 2 <= ro - CLEARANCE + 1e-12
    # the marker exactly on the +x axis, and one of three drivers 120 degrees apart on one radius
    assert layer.xy[layer.marker, 1] == 0.0 and layer.xy[layer.marker, 0] > 0
    assert layer.marker in layer.drivers and len(set(layer.drivers.tolist())) == 3
    ang = np.sort(np.arctan2(layer.xy[layer.drivers, 1], layer.xy[layer.drivers, 0]) % (2 * math.pi))
    assert np.allclose(np.diff(ang), 2 * math.pi / 3, atol=1e-12, rtol=0)
    assert np.allclose(r[layer.drivers], layer.driver_radius, rtol=1e-13, atol=0)
    assert layer.bead_diameter == D


@pytest.mark.parametrize("fixture, cell", [("paper_random", PAPER), ("scaled_random", SCALED)])
def test_random_layer_holds_grains_back(request, fixture, cell):
    """No point a grain centre can reach in the plane of the beads, the clearance gaps at the
    walls included, is as far as (d + d_grain) / 2 from every bead centre."""
    layer = request.getfixturevalue(fixture)
    ri, ro = cell
    hole = _largest_hole(layer.xy, ri + D / 2, ro - D / 2)
    assert hole < (1 - geometry.PASSAGE_MARGIN) * D + 1e-9
    # random points of the annulus as a third witness
    rng = np.random.default_rng(0)
    r = np.sqrt(rng.uniform((ri + D / 2) ** 2, (ro - D / 2) ** 2, 200_000))
    phi = rng.uniform(0, 2 * math.pi, len(r))
    dist, _ = cKDTree(layer.xy).query(np.column_stack([r * np.cos(phi), r * np.sin(phi)]))
    assert dist.max() < D


def test_hole_check_finds_holes_in_a_thinned_layer(scaled_random):
    """The check above fails where it should: take out 3 % of the beads and grains get through."""
    rng = np.random.default_rng(5)
    keep = rng.uniform(size=scaled_random.n) > 0.03
    assert _largest_hole(scaled_random.xy[keep], SCALED[0] + D / 2, SCALED[1] - D / 2) > D


def test_random_layer_for_smaller_grains():
    grain = 0.8 * D  # the smallest grain of a bed with polydispersity 0.2
    layer = geometry.random_plate_layer(*SCALED, CLEARANCE, D, seed=2, grain_diameter=grain)
    reach = (D + grain) / 2
    assert _largest_hole(layer.xy, SCALED[0] + grain / 2, SCALED[1] - grain / 2) < reach
    default = geometry.random_plate_layer(*SCALED, CLEARANCE, D, seed=2)
    assert layer.n > default.n  # smaller grains need a denser layer


def test_random_layer_wider_margin():
    """A larger margin (softer grains) closes the holes further, with more overlapping beads."""
    layer = geometry.random_plate_layer(*SCALED, CLEARANCE, D, seed=1, margin=0.1)
    assert _largest_hole(layer.xy, SCALED[0] + D / 2, SCALED[1] - D / 2) < 0.9 * D
    dist, _ = cKDTree(layer.xy).query(layer.xy, k=2)
    assert dist[:, 1].min() >= 0.9 * D * (1 - 1e-9)
    with pytest.raises(ValueError, match=r"plate.passage_margin = 0.5 is invalid: must be in \[0, 0.5\)"):
        geometry.random_plate_layer(*SCALED, CLEARANCE, D, seed=1, margin=0.5)


@pytest.mark.parametrize("fixture", ["paper_random", "scaled_random"])
def test_random_layer_overlaps_at_most_the_margin(request, fixture):
    layer = request.getfixturevalue(fixture)
    dist, _ = cKDTree(layer.xy).query(layer.xy, k=2)
    assert dist[:, 1].min() >= (1 - geometry.PASSAGE_MARGIN) * D * (1 - 1e-9)
    # most beads come from random addition and do not touch at all
    assert np.mean(dist[:, 1] >= D * (1 - 1e-9)) > 0.75


def test_random_layer_coverage_and_count(paper_random, scaled_random):
    cov = geometry.layer_coverage(paper_random, *PAPER, CLEARANCE)
    assert 0.55 < cov < 0.60  # RSA saturates at 0.547; hole filling and the rims add a little
    band = math.pi * ((PAPER[1] - 0.002) ** 2 - (PAPER[0] + 0.002) ** 2)
    assert paper_random.n == pytest.approx(cov * band / (math.pi * 0.001**2), rel=1e-12)
    assert 1.1e4 < paper_random.n < 1.3e4
    # in a band 8 beads wide the two rim rows weigh more
    assert 0.60 < geometry.layer_coverage(scaled_random, *SCALED, CLEARANCE) < 0.68


def test_random_layer_is_fast():
    start = time.process_time()
    geometry.random_plate_layer(*PAPER, CLEARANCE, D, seed=11)
    assert time.process_time() - start < 8.0  # ~1.5 s of CPU on the 2-core test machine


def test_random_layer_deterministic(scaled_random):
    again = geometry.random_plate_layer(*SCALED, CLEARANCE, D, seed=1)
    assert np.array_equal(again.xy, scaled_random.xy)
    other = geometry.random_plate_layer(*SCALED, CLEARANCE, D, seed=2)
    assert other.n != scaled_random.n or not np.array_equal(other.xy, scaled_random.xy)


def test_random_layer_coverage_changes_the_random_part():
    low = geometry.random_plate_layer(*SCALED, CLEARANCE, D, seed=4, coverage=0.3)
    high = geometry.random_plate_layer(*SCALED, CLEARANCE, D, seed=4, coverage=0.54)
    dl, _ = cKDTree(low.xy).query(low.xy, k=2)
    dh, _ = cKDTree(high.xy).query(high.xy, k=2)
    # filling does more of the work at low coverage: more beads end up touching a neighbour
    assert np.mean(dl[:, 1] < D) > np.mean(dh[:, 1] < D)


@pytest.mark.parametrize("coverage", [-0.1, 0.55, 0.7])
def test_random_layer_refuses_coverage(coverage):
    with pytest.raises(ValueError, match=rf"plate.coverage = {coverage} is invalid: must be in \[0, 0.54\]"):
        geometry.random_plate_layer(*SCALED, CLEARANCE, D, seed=1, coverage=coverage)


def test_random_layer_refuses_wide_clearance():
    refusal = r"plate.radial_clearance = 0.0019 is invalid: .* 0 <= clearance < 0.00"
    with pytest.raises(ValueError, match=refusal):
        geometry.random_plate_layer(*SCALED, 0.0019, D, seed=1)
    with pytest.raises(ValueError, match="does not fit"):
        geometry.random_plate_layer(0.03, 0.033, 0.001, D, seed=1)


# ------------------------------------------------------------------ periodicity in theta
def test_rings_repeat_in_theta_random_layer_does_not(paper_rings, paper_random):
    """Adjacent rings differ by 5 or 6 beads: the surface under the plate repeats 5-6 times a
    turn. The random layer's surface has no mode above the noise."""
    band = (PAPER[0] + 0.002, PAPER[1] - 0.002)
    rings = geometry.angular_roughness_spectrum(paper_rings.xy, *band, D)
    rand = geometry.angular_roughness_spectrum(paper_random.xy, *band, D)
    assert max(rings[5], rings[6]) > 50  # the registry peak, in noise-floor units
    assert np.argmax(rings[1:21]) + 1 in (5, 6)
    assert rand[1:].max() < 4


def test_scaled_rings_repeat_in_theta(scaled_random):
    band = (SCALED[0] + 0.002, SCALED[1] - 0.002)
    rings = geometry.angular_roughness_spectrum(geometry.plate_layer(*SCALED, CLEARANCE, D).xy, *band, D)
    rand = geometry.angular_roughness_spectrum(scaled_random.xy, *band, D)
    assert max(rings[5], rings[6]) > 50
    assert rand[1:].max() < 4


def test_bead_density_spectrum(paper_rings, paper_random):
    """A ring of n beads is a comb in theta: the density has modes of order n^2 / N; a random
    layer's stay at the level of independent angles (mean 1, exponential)."""
    rings = geometry.angular_density_spectrum(paper_rings.xy, 16384)
    rand = geometry.angular_density_spectrum(paper_random.xy, 16384)
    assert rings[1:].max() > 30
    assert rand[1:].max() < 20
    assert 0.4 < np.mean(rand[1:]) < 1.2


def test_density_spectrum_normalisation():
    rng = np.random.default_rng(1)
    phi = rng.uniform(0, 2 * math.pi, 20000)
    xy = np.column_stack([np.cos(phi), np.sin(phi)])
    p = geometry.angular_density_spectrum(xy, 512)
    assert p[0] == 0.0
    assert np.mean(p[1:]) == pytest.approx(1.0, abs=0.15)
    comb = np.column_stack(
        [np.cos(2 * math.pi * np.arange(100) / 100 + 1e-3), np.sin(2 * math.pi * np.arange(100) / 100 + 1e-3)]
    )
    q = geometry.angular_density_spectrum(comb, 1000)
    assert q[100] == pytest.approx(100, rel=1e-9)  # N^2 / N; the histogram repeats every 10 bins
    k = np.arange(len(q))
    assert np.all(q[(k % 100 != 0)] < 1e-18)


def test_largest_gaps_of_a_square_lattice():
    s = 0.001
    g = np.arange(-60, 61) * s
    xy = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    _points, dist, on_edge = geometry.largest_gaps(xy, 0.02, 0.05, s / 50)
    inside = dist[~on_edge]
    assert inside.max() == pytest.approx(s / math.sqrt(2), rel=1e-9)
    assert dist[on_edge].max() <= s / math.sqrt(2) + 1e-12


# ------------------------------------------------------------------ bead masses of any layout
@pytest.mark.parametrize("inertia", [0.014, 0.0276, 0.040])
def test_random_bead_masses_exact(paper_random, inertia):
    layer = paper_random
    m = geometry.bead_masses(layer, 1.3, inertia)
    assert np.all(m > 0)
    assert m.sum() == pytest.approx(1.3, rel=1e-12)
    assert np.sum(m * (layer.radius2 + 0.4 * (D / 2) ** 2)) == pytest.approx(inertia, rel=1e-9)
    com = (m[:, None] * layer.xy).sum(axis=0) / m.sum()
    assert np.hypot(*com) < 1e-12


def _lopsided_layer(n=600, seed=0):
    """Beads at random, twice as many on the +x side: no two of them balance by chance."""
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(0.032**2, 0.048**2, n))
    phi = rng.uniform(-math.pi / 2, 1.5 * math.pi, n)
    phi[: n // 3] = rng.uniform(-math.pi / 2, math.pi / 2, n // 3)
    xy = np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    return geometry.PlateLayer(xy=xy, marker=0, drivers=np.arange(3), driver_radius=0.04, bead_diameter=D)


def _brute_force_bounds(layer):
    """Smallest and largest mean s over positive weights with their centre on the axis: the
    optimum of this linear programme sits on a pair or a triangle of beads around the origin."""
    s = layer.radius2 + 0.4 * (D / 2) ** 2
    xy = layer.xy
    n = len(xy)
    i, j, k = np.array([t for t in np.ndindex(n, n, n) if t[0] < t[1] < t[2]]).T
    # barycentric weights of the origin in triangle (i, j, k)
    a, b, c = xy[i], xy[j], xy[k]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    wb = ((-a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (-a[:, 1])) / det
    wc = ((b[:, 0] - a[:, 0]) * (-a[:, 1]) - (-a[:, 0]) * (b[:, 1] - a[:, 1])) / det
    wa = 1 - wb - wc
    ok = (wa >= 0) & (wb >= 0) & (wc >= 0)
    mean = wa * s[i] + wb * s[j] + wc * s[k]
    return mean[ok].min(), mean[ok].max()


def test_inertia_bounds_of_an_unbalanced_layer():
    layer = _lopsided_layer(n=60, seed=3)
    lo, hi = geometry.inertia_bounds(layer, 0.3)
    blo, bhi = _brute_force_bounds(layer)
    assert lo == pytest.approx(0.3 * blo, rel=1e-12)
    assert hi == pytest.approx(0.3 * bhi, rel=1e-12)
    s = layer.radius2 + 0.4 * (D / 2) ** 2
    assert 0.3 * s.min() < lo and hi < 0.3 * s.max()  # the centring costs range


def test_bead_masses_near_the_bounds_of_an_unbalanced_layer():
    layer = _lopsided_layer()
    lo, hi = geometry.inertia_bounds(layer, 0.3)
    s = layer.radius2 + 0.4 * (D / 2) ** 2
    for inertia in (lo * (1 + 1e-6), 0.5 * (lo + hi), hi * (1 - 1e-6)):
        m = geometry.bead_masses(layer, 0.3, inertia)
        assert np.all(m > 0)
        assert m.sum() == pytest.approx(0.3, rel=1e-12)
        assert np.sum(m * s) == pytest.approx(inertia, rel=1e-9)
        assert np.hypot(*((m[:, None] * layer.xy).sum(axis=0) / m.sum())) < 1e-12
    # beyond the bounds (though inside the range of r^2 + 0.4 a^2): refused, with the range
    for inertia in (lo * (1 - 1e-6), hi * (1 + 1e-6)):
        assert 0.3 * s.min() < inertia < 0.3 * s.max()
        with pytest.raises(ValueError, match="moment of inertia out of reach: .* < I < "):
            geometry.bead_masses(layer, 0.3, inertia)


def test_balanced_masses_differ_from_ring_masses():
    """On an unbalanced layer the masses depend on the direction, not on the radius alone."""
    layer = _lopsided_layer()
    m = geometry.bead_masses(layer, 0.3, 0.3 * 0.040**2)
    plus = layer.xy[:, 0] > 0
    assert m[plus].mean() < 0.75 * m[~plus].mean()  # twice the beads on +x: each one lighter


def test_random_layer_inertia_bounds(paper_random):
    """The rims put beads at the innermost and outermost radius all round: the bounds are
    those of those radii."""
    s = paper_random.radius2 + 0.4 * (D / 2) ** 2
    lo, hi = geometry.inertia_bounds(paper_random, 1.3)
    assert lo == pytest.approx(1.3 * s.min(), rel=1e-12) and hi == pytest.approx(1.3 * s.max(), rel=1e-12)
    with pytest.raises(ValueError, match="out of reach"):
        geometry.bead_masses(paper_random, 1.3, 0.99 * lo)
    with pytest.raises(ValueError, match="out of reach"):
        geometry.bead_masses(paper_random, 1.3, 1.01 * hi)


# ------------------------------------------------------------------ polydispersity
def test_grain_diameters_spread():
    n, p = 10000, 0.2
    d = geometry.grain_diameters(n, D, p, seed=3)
    assert d.shape == (n,)
    assert d.min() >= D * (1 - p) and d.max() <= D * (1 + p)
    assert d.mean() == pytest.approx(D, rel=1e-4)  # the mean diameter is kept
    assert d.std() == pytest.approx(p * D / math.sqrt(3), rel=1e-3)
    counts, _ = np.histogram(d, bins=10, range=(D * (1 - p), D * (1 + p)))
    assert counts.min() >= n / 10 - 1 and counts.max() <= n / 10 + 1  # stratified: flat
    assert np.mean(math.pi * d**3 / 6) == pytest.approx(geometry.mean_grain_volume(D, p), rel=1e-4)
    assert np.array_equal(d, geometry.grain_diameters(n, D, p, seed=3))
    assert not np.array_equal(d, geometry.grain_diameters(n, D, p, seed=4))
    assert np.all(geometry.grain_diameters(5, D, 0.0, seed=3) == D)


@pytest.mark.parametrize("p", [-0.01, 0.25])
def test_grain_diameters_refuse_spread(p):
    with pytest.raises(ValueError, match=rf"grains.polydispersity = {p} is invalid: must be in \[0, 0.2\]"):
        geometry.grain_diameters(10, D, p, seed=1)


def test_polydisperse_grain_count():
    for ri, ro, h in ((0.03, 0.05, 0.006), (0.1, 0.18, 0.05), (0.03, 0.05, 0.0)):
        assert geometry.polydisperse_grain_count(ri, ro, h, D, 0.6) == geometry.bed_grain_count(ri, ro, h, D, 0.6)
    mono = geometry.polydisperse_grain_count(0.03, 0.05, 0.01, D, 0.6)
    poly = geometry.polydisperse_grain_count(0.03, 0.05, 0.01, D, 0.6, polydispersity=0.2)
    assert poly == round(mono * 1.0 / 1.04) or abs(poly - mono / 1.04) <= 1
    floor = geometry.polydisperse_grain_count(0.03, 0.05, 0.01, D, 0.6, floor_height=0.002)
    assert floor == pytest.approx(0.8 * mono, abs=1)


# ------------------------------------------------------------------ the poured bed
def _check_pour(pos, top, diameters, ri, ro, floor):
    r = np.asarray(diameters) / 2
    gap = geometry.POUR_GAP * r.max()
    rad = np.hypot(pos[:, 0], pos[:, 1])
    assert np.all(rad - r >= ri + gap * (1 - 1e-9)) and np.all(rad + r <= ro - gap * (1 - 1e-9))
    assert np.all(pos[:, 2] - r >= floor + gap * (1 - 1e-9))
    assert np.all(pos[:, 2] + r <= top - gap * (1 - 1e-9))
    pairs = cKDTree(pos).query_pairs(2 * r.max() * 1.1, output_type="ndarray")
    dist = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    contact = r[pairs[:, 0]] + r[pairs[:, 1]]
    assert np.all(dist >= (1 + geometry.POUR_GAP) * contact * (1 - 1e-12))


@pytest.mark.parametrize("p", [0.0, 0.2])
def test_random_pour_count_no_overlap_inside(p):
    n = 6000
    d = geometry.grain_diameters(n, D, p, seed=2)
    pos, top = geometry.random_pour_positions(*SCALED, n, d, seed=2, floor_height=0.002)
    assert pos.shape == (n, 3)
    _check_pour(pos, top, d, *SCALED, 0.002)
    assert top == geometry.random_pour_height(*SCALED, d, geometry.POUR_PACKING, 0.002)
    volume = math.pi * (SCALED[1] ** 2 - SCALED[0] ** 2) * (top - 0.002)
    assert np.sum(math.pi * d**3 / 6) / volume == pytest.approx(geometry.POUR_PACKING, rel=1e-12)
    again, top2 = geometry.random_pour_positions(*SCALED, n, d, seed=2, floor_height=0.002)
    assert np.array_equal(pos, again) and top2 == top


def test_random_pour_scalar_diameter_and_edge_cases():
    pos, top = geometry.random_pour_positions(*SCALED, 500, D, seed=1, packing=0.35)
    _check_pour(pos, top, np.full(500, D), *SCALED, 0.0)
    empty, top0 = geometry.random_pour_positions(*SCALED, 0, D, seed=1, floor_height=0.004)
    assert empty.shape == (0, 3) and top0 == 0.004
    one, top1 = geometry.random_pour_positions(*SCALED, 1, D, seed=1)
    _check_pour(one, top1, [D], *SCALED, 0.0)  # a column lower than a grain grows to hold it
    with pytest.raises(ValueError, match="pour packing = 0.5 is invalid"):
        geometry.random_pour_positions(*SCALED, 10, D, seed=1, packing=0.5)
    with pytest.raises(ValueError, match="3 diameters given for 4 grains"):
        geometry.random_pour_positions(*SCALED, 4, [D, D, D], seed=1)


def _z_layering(pos, lo, hi):
    """Largest power of the grain density in z over wavelengths 0.8-3 d (a window's own
    transform taken out): ~1 for a random pour, ~N for layers."""
    z = pos[:, 2]
    z = z[(z > lo) & (z < hi)]
    k = 2 * math.pi / (np.linspace(0.8, 3.0, 300) * D)
    f = np.exp(1j * np.outer(k, z)).sum(axis=1)
    window = (np.exp(1j * k * hi) - np.exp(1j * k * lo)) / (1j * k * (hi - lo))
    return float(np.max(np.abs(f - len(z) * window) ** 2) / len(z))


def test_random_pour_has_no_layers():
    n = 8000
    old = geometry.pour_positions(*SCALED, n, D, seed=7)
    old_top = geometry.pour_height(*SCALED, n, D)
    new, top = geometry.random_pour_positions(*SCALED, n, D, seed=7)
    poly, ptop = geometry.random_pour_positions(*SCALED, n, geometry.grain_diameters(n, D, 0.2, 7), seed=7)
    assert _z_layering(old, 2 * D, old_top - 2 * D) > 1000  # the lattice pour is in layers
    assert _z_layering(new, 2 * D, top - 2 * D) < 15
    assert _z_layering(poly, 2 * D, ptop - 2 * D) < 15
    # nor a lattice in the plane: nearest neighbours at all distances, not at one spacing
    d_old, _ = cKDTree(old).query(old, k=2)
    d_new, _ = cKDTree(new).query(new, k=2)
    assert d_old[:, 1].std() < 0.015 * D and d_new[:, 1].std() > 0.03 * D


# ------------------------------------------------------------------ floors
@pytest.mark.parametrize("cell", [SCALED, (0.05, 0.08)])
def test_random_rough_floor(cell):
    ri, ro = cell
    floor = geometry.random_rough_floor(ri, ro, D, seed=5)
    assert floor.shape[1] == 3 and np.all(floor[:, 2] == D / 2)
    rad = np.hypot(floor[:, 0], floor[:, 1])
    assert rad.min() >= ri + D / 2 - 1e-12 and rad.max() <= ro - D / 2 + 1e-12
    dist, _ = cKDTree(floor[:, :2]).query(floor[:, :2], k=2)
    # filling beads overlap by the margin, at the edges by up to 1 % of d more
    assert dist[:, 1].min() >= (0.99 - geometry.PASSAGE_MARGIN) * D * (1 - 1e-9)
    # a free grain of the same size touching z = 0 would overlap a floor grain everywhere:
    # in-plane distance < 2 sqrt(a R) = d
    assert _largest_hole(floor[:, :2], ri + D / 2, ro - D / 2) < D
    assert np.array_equal(floor, geometry.random_rough_floor(ri, ro, D, seed=5))
    # not the lattice of the old floor: its grains all sit 1.02 d from a neighbour
    old = geometry.rough_floor(ri, ro, D, seed=5)
    d_old, _ = cKDTree(old[:, :2]).query(old[:, :2], k=2)
    assert d_old[:, 1].std() < 0.01 * D < 0.05 * D < dist[:, 1].std()


def test_random_rough_floor_for_smaller_grains():
    grain = 0.8 * D
    floor = geometry.random_rough_floor(*SCALED, D, seed=5, grain_diameter=grain)
    reach = 2 * math.sqrt(D / 2 * grain / 2)  # a grain of radius R touching z = 0
    assert _largest_hole(floor[:, :2], SCALED[0] + grain / 2, SCALED[1] - grain / 2) < reach
    with pytest.raises(ValueError, match="floor coverage = 0.6 is invalid"):
        geometry.random_rough_floor(*SCALED, D, seed=5, coverage=0.6)
