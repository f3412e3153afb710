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


def test_a_large_bundle_is_matched_inside_the_grown_scan():
    """f_s that are RFBM strengths of N = 3000 (300 slips, another seed), against a scan that
    starts at 10..160 fibers: the scan grows just past the DEM CV's interval (its last CV below
    the interval's lower end, the one before not), N and both ends of its interval are
    interpolated, the interval holds 3000, neither test rejects, and the RFBM side's intervals
    are the narrower."""
    f_s = 0.03 * run_bundles(3000, 300, "exponential:scale=1", "random", seed=97).strength  # N m
    res = compare_yield_with_rfbm(f_s, sizes=SIZES, scan_bundles=2000, bundles=3000, seed=1, bootstrap=1000)
    json.dumps(res)
    m = res["match"]
    assert res["note"] is None and m["bracketed"] and m["n_fibers_extrapolated"] is None
    scan = m["scan"]
    assert scan["sizes"][: len(SIZES)] == list(SIZES) and scan["sizes"][-1] > 3000
    low = res["dem"]["cv_ci"][0]
    assert scan["cv"][-1] < low <= min(scan["cv"][:-1])
    assert scan["bundles"][-1] < 2000  # fewer bundles where they are large
    lo, hi = m["n_fibers_ci"]
    assert lo < 3000 < hi and hi / lo < 2
    assert m["n_fibers_used"] == round(m["n_fibers"])
    assert res["tests"]["anderson_darling"]["p_value"] > 0.01
    assert res["tests"]["ks"]["p_value"] > 0.01
    assert abs(res["difference"]["cv"]) < 0.1 * res["dem"]["cv"]
    for key in ("skewness", "cv", "lognormal_sigma"):
        assert res["width_ratio"][key] > 2, key


def test_a_uniform_law_of_a_large_bundles_cv_is_rejected():
    """1000 uniform f_s of the CV of a 3000-fiber bundle: the scan matches N ~ 3000 as well,
    but both two-sample tests reject the flat law against the bundles' near-Gaussian one."""
    cv = 0.0345  # the CV of S/<S> at N = 3000 (exponential thresholds), as measured above
    f_s = np.random.default_rng(3).uniform(1 - cv * 3**0.5, 1 + cv * 3**0.5, 1000)
    res = compare_yield_with_rfbm(f_s, sizes=SIZES, scan_bundles=2000, bundles=3000, seed=1, bootstrap=500)
    assert res["match"]["bracketed"]
    assert 2000 < res["match"]["n_fibers"] < 4500
    assert res["tests"]["anderson_darling"]["p_value"] < 0.01
    assert res["tests"]["ks"]["p_value"] < 0.01


def test_gaussian_torques_below_the_cv_at_the_cap_are_told_apart():
    """Gaussian f_s of CV 0.01 against a scan capped at 160 fibers (CV ~0.12 there): no N
    matches, the note says the scan stopped at its cap, and nothing is compared."""
    f_s = np.random.default_rng(2).normal(0.03, 0.0003, 200)
    res = compare_yield_with_rfbm(f_s, sizes=SIZES, max_fibers=160, bundles=BUNDLES, seed=1, bootstrap=500)
    assert res["match"]["n_fibers"] is None and not res["match"]["bracketed"]
    assert "more than scanned" in res["note"] and "stops at 160 fibers" in res["note"]
    assert res["rfbm"] is None and res["tests"] is None and res["bundles"] is None


def test_an_interval_past_the_cap_is_open_above():
    """Ten f_s of a 60-fiber bundle, a scan capped at 160: N is matched, but the lower end of
    the DEM CV's wide interval lies below the CV at the cap, so N's interval is open above."""
    f_s = run_bundles(60, 10, "exponential:scale=1", "random", seed=95).strength
    res = compare_yield_with_rfbm(f_s, sizes=SIZES, max_fibers=160, bundles=BUNDLES, seed=1, bootstrap=500)
    m = res["match"]
    assert m["n_fibers"] is not None and not m["bracketed"]
    assert m["n_fibers_ci"][0] is not None and m["n_fibers_ci"][1] is None
    assert "open end" in res["note"] and res["rfbm"] is not None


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
    """RFBM strengths of N = 640 against a scan capped at 160: no N is compared, but the
    scan's own CV power law carried on finds ~640 (within the extrapolation's ~35 %)."""
    f_s = 0.03 * run_bundles(640, 2000, "exponential:scale=1", "random", seed=98).strength
    res = compare_yield_with_rfbm(f_s, sizes=SIZES, max_fibers=160, bundles=BUNDLES, seed=1, bootstrap=200)
    assert res["match"]["n_fibers"] is None and "more than scanned" in res["note"]
    assert 640 / 1.35 < res["match"]["n_fibers_extrapolated"] < 640 * 1.35


def test_the_one_line_reading_says_why_nothing_was_compared():
    from couette_dem.presentation.torque_text import yield_text

    small = np.random.default_rng(2).normal(0.03, 0.0003, 50)
    beyond = compare_yield_with_rfbm(small, sizes=SIZES, max_fibers=160, bundles=500)
    assert "more than scanned" in yield_text(beyond)
    assert "at least 5" in yield_text(compare_yield_with_rfbm([0.03, 0.031, 0.029]))


def test_the_scan_stops_at_its_budget_and_says_so(monkeypatch):
    """A CV of 0.003 (a tight ceiling of regular slips) would need ~1e6 fibers: with a budget of
    5e6 fibers loaded, the scan grows once (160 -> 1600 fibers, 4e6 fibers loaded), stops before
    the next size, and the note says why instead of comparing."""
    from couette_dem.analysis import yield_fbm

    monkeypatch.setattr(yield_fbm, "SCAN_BUDGET", 5_000_000)
    f_s = np.random.default_rng(5).normal(0.7, 0.0021, 60)
    res = compare_yield_with_rfbm(f_s, sizes=SIZES, scan_bundles=3000, seed=1, bootstrap=300)
    scan = res["match"]["scan"]
    assert scan["stop"] == "budget" and scan["sizes"][-1] == 1600 and scan["bundles"][-1] == 2500
    assert res["match"]["n_fibers"] is None and res["rfbm"] is None
    assert "budget of 5e+06 fibers" in res["note"]
