"""The heap-driven random load sharing kernel (fbm.rfbm_heap) against the scanning kernel
(fbm.rfbm.rfbm_bundle) and the plain-Python loop (fbm.reference): the same numbers."""

import numpy as np
import pytest

from couette_dem.common.errors import ConfigError
from couette_dem.fbm import parse_thresholds, rfbm_run, run_bundles
from couette_dem.fbm import reference as ref
from couette_dem.fbm.thresholds import STREAM_SHARING


def _both(x, seed, keep, check=True):
    heap = rfbm_run(x, np.uint64(seed), keep=keep, check=check, kernel="heap")
    scan = rfbm_run(x, np.uint64(seed), keep=keep, check=check, kernel="scan")
    return heap, scan


@pytest.mark.parametrize(
    ("spec", "n_fibers", "bundles", "seed"),
    [
        ("exponential", 2, 200, 1),
        ("exponential", 3, 200, 2),
        ("weibull:shape=2", 7, 300, 3),
        ("uniform", 64, 200, 4),
        ("lognormal:sigma=1", 500, 40, 5),
        ("gumbel:loc=0.3,scale=0.5", 300, 40, 6),  # a fifth of the fibers break at zero load
        ("weibull:shape=5", 3000, 6, 7),
    ],
)
def test_heap_kernel_equals_the_scan_bit_for_bit(spec, n_fibers, bundles, seed):
    """Strengths, final sizes, loads before the final rupture (in their order), bursts and the
    conservation errors: equal to the last bit, and every fiber accounted for."""
    x = parse_thresholds(spec).draw(seed, 0, bundles, n_fibers)
    heap, scan = _both(x, seed, keep=bundles)
    for a, b in zip(heap, scan):
        np.testing.assert_array_equal(a, b)
    _strength, n_final, error, loads, hist = heap
    assert hist @ np.arange(n_fibers + 1) + n_final.sum() == n_fibers * bundles
    assert error.max() < 1e-11
    assert np.isfinite(loads).sum() == n_final.sum()


def test_heap_kernel_equals_the_scan_where_thresholds_tie():
    """Thresholds on a lattice of eight values tie by the dozen: the steps that queue the tied
    fibers in position order give the scan's numbers too."""
    x = np.round(parse_thresholds("uniform").draw(11, 0, 300, 60) * 8) / 8 + 0.125
    assert np.mean([np.unique(row).size for row in x]) < 10
    heap, scan = _both(x, 11, keep=300)
    for a, b in zip(heap, scan):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(("n_fibers", "seed"), [(5, 21), (200, 22), (1500, 23)])
def test_heap_kernel_equals_plain_python(n_fibers, seed):
    """The plain-Python loop (explicit loads, no heap, no offset) gives the same strengths and
    loads up to round-off, and the same bursts."""
    bundles = 30 if n_fibers < 1000 else 3
    x = parse_thresholds("exponential").draw(seed, 0, bundles, n_fibers)
    s, k, _err, loads, hist = rfbm_run(x, np.uint64(seed), keep=bundles, kernel="heap")
    hist_py = np.zeros_like(hist)
    for b in range(bundles):
        s_py, before, bursts = ref.rfbm_bundle_py(list(x[b]), ref.stream_key_py(seed, STREAM_SHARING, b))
        assert s_py == pytest.approx(s[b], rel=1e-12)
        assert len(before) == k[b]
        np.testing.assert_allclose(np.sort(np.array(before) / (s_py / k[b])), np.sort(loads[b, : k[b]]), rtol=1e-9)
        np.add.at(hist_py, bursts, 1)
    np.testing.assert_array_equal(hist, hist_py)


def test_run_bundles_at_large_size_keeps_its_accounting():
    """Bundles of 20 000 fibers in chunks of three, two threads: every fiber breaks once, the
    loads average 1, the load is conserved, and a chunking of one gives the same numbers."""
    a = run_bundles(20_000, 7, "weibull:shape=2", "random", seed=3, chunk=3, check=True, threads=2)
    b = run_bundles(20_000, 7, "weibull:shape=2", "random", seed=3, chunk=1, keep_loads=2, threads=1)
    np.testing.assert_array_equal(a.strength, b.strength)
    np.testing.assert_array_equal(a.burst_hist, b.burst_hist)
    assert a.burst_hist @ np.arange(20_001) + a.n_final.sum() == 20_000 * 7
    assert a.conservation_error < 1e-11
    assert a.loads.mean() == pytest.approx(1.0, rel=1e-9)
    assert a.loads.size == a.n_final.sum()


def test_an_unknown_kernel_is_named():
    with pytest.raises(ConfigError, match="kernel"):
        rfbm_run(np.ones((1, 3)), 0, kernel="sorted")
