"""The static torques against the RFBM bundle strengths (analysis.yield_fbm), and the count of
strong force chains it is set beside (analysis.contacts.network.count_strong_chains)."""

import json

import numpy as np

from couette_dem.analysis.contacts.network import count_strong_chains
from couette_dem.analysis.yield_fbm import compare_yield_with_rfbm
from couette_dem.fbm import run_bundles

#: a short scan and few bundles keep the tests fast; the CV of S/<S> is still resolved to ~1 %
SIZES = (10, 20, 40, 80, 160)
BUNDLES = 3000


def test_rfbm_strengths_match_their_own_size():
    """f_s that are themselves RFBM strengths of N = 40 (another seed): the matched N's interval
    holds 40, and neither two-sample test rejects."""
    f_s = 0.03 * run_bundles(40, 400, "exponential:scale=1", "random", seed=99).strength  # N m
    res = compare_yield_with_rfbm(f_s, sizes=SIZES, bundles=BUNDLES, seed=1, bootstrap=1000)
    json.dumps(res)  # plain numbers
    assert res["note"] is None
    lo, hi = res["match"]["n_fibers_ci"]
    assert lo <= 40 <= hi
    assert lo < res["match"]["n_fibers"] < hi
    assert res["tests"]["anderson_darling"]["p_value"] > 0.01
    assert res["tests"]["ks"]["p_value"] > 0.01
    for key in ("skewness", "cv", "lognormal_sigma"):
        d_lo, d_hi = res["difference"][f"{key}_ci"]
        assert d_lo <= 0.0 <= d_hi, key
        assert res["rfbm"][f"{key}_ci"][0] < res["rfbm"][key] < res["rfbm"][f"{key}_ci"][1]


def test_gaussian_torques_of_small_spread_are_told_apart():
    """Gaussian f_s of CV 0.01, far below the CV of any scanned bundle: no N matches."""
    f_s = np.random.default_rng(2).normal(0.03, 0.0003, 200)
    res = compare_yield_with_rfbm(f_s, sizes=SIZES, bundles=BUNDLES, seed=1, bootstrap=500)
    assert res["match"]["n_fibers"] is None
    assert "more than scanned" in res["note"]
    assert res["rfbm"] is None and res["tests"] is None


def test_gaussian_torques_of_a_matching_spread_are_rejected():
    """Gaussian f_s of the CV of a bundle in the scan: an N matches, but the shape does not
    (the bundles' strengths are skewed by ~0.45 at N = 40, these are not): the skewness'
    difference excludes 0 and the Anderson-Darling test rejects. With 2000 slips and 3000
    bundles its p-value is only ~0.015: these tests need thousands of slips, the skewness'
    interval far fewer."""
    s = run_bundles(40, 2000, "exponential:scale=1", "random", seed=5).strength
    cv = float(s.std() / s.mean())
    f_s = np.random.default_rng(4).normal(1.0, cv, 5000)
    res = compare_yield_with_rfbm(f_s, sizes=SIZES, bundles=10_000, seed=1, bootstrap=500)
    assert 20 < res["match"]["n_fibers"] < 80
    assert res["difference"]["skewness_ci"][1] < -0.2
    assert res["tests"]["anderson_darling"]["p_value"] < 0.01
    few = compare_yield_with_rfbm(f_s[:30], sizes=SIZES, bundles=BUNDLES, seed=1, bootstrap=500)
    assert few["tests"]["anderson_darling"]["p_value"] > 0.01  # 30 slips cannot tell


def test_too_few_slips_give_a_note():
    res = compare_yield_with_rfbm([0.031, 0.029, 0.033, 0.030], sizes=SIZES, bundles=100)
    assert res["n_slips"] == 4 and "at least 5" in res["note"]
    assert res["dem"] is None and res["match"] is None
    json.dumps(res)


def test_count_strong_chains_on_a_hand_made_network():
    """Mean force 2.5 N: strong contacts (f > 2.5) 1-2, 2-3, 3-4 (one chain of three), 7-8 (a
    lone strong contact, a cluster but no chain) and 10-11, 11-12 (a chain of two); the weak
    contacts 4-5 and 5-10 join nothing, the non-positive one is left out of the mean."""
    id1 = [1, 2, 3, 4, 5, 7, 10, 11, 20]
    id2 = [2, 3, 4, 5, 10, 8, 11, 12, 21]
    f = [3.0, 4.0, 3.5, 0.5, 0.5, 3.0, 3.0, 4.0, -1.0]
    mean = np.mean([v for v in f if v > 0])
    assert mean < 3.0
    res = count_strong_chains(id1, id2, f)
    assert res == {
        "chains": 2,
        "clusters": 3,
        "strong_contacts": 6,
        "largest": 3,
        "chain_contacts": 5,
        "min_contacts": 2,
    }
    assert count_strong_chains(id1, id2, f, min_contacts=1)["chains"] == 3
    assert count_strong_chains([1], [2], [0.0])["chains"] == 0


def test_a_cv_beyond_the_scan_gives_an_extrapolated_size():
    """RFBM strengths of N = 640 against a scan that stops at 160: no N is compared, but the
    scan's own CV power law carried on finds ~640 (within the extrapolation's ~35 %)."""
    f_s = 0.03 * run_bundles(640, 2000, "exponential:scale=1", "random", seed=98).strength
    res = compare_yield_with_rfbm(f_s, sizes=SIZES, bundles=BUNDLES, seed=1, bootstrap=200)
    assert res["match"]["n_fibers"] is None and "more than scanned" in res["note"]
    assert 640 / 1.35 < res["match"]["n_fibers_extrapolated"] < 640 * 1.35


def test_the_one_line_reading_says_why_nothing_was_compared():
    from couette_dem.presentation.torque_text import yield_text

    beyond = compare_yield_with_rfbm(np.random.default_rng(2).normal(0.03, 0.0003, 50), sizes=SIZES, bundles=500)
    assert "more than scanned" in yield_text(beyond)
    assert "at least 5" in yield_text(compare_yield_with_rfbm([0.03, 0.031, 0.029]))
