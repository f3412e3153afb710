"""Intervals of eq. 2 whose cost does not grow with resamples times samples (stats.intervals)."""

import numpy as np
import pytest

from couette_dem.fbm import run_bundles, summarize
from couette_dem.stats import fits, intervals, lognormal_rows, shape

TRUTH = {"sigma": 0.3, "f0": 0.5, "fbar": 0.5 + np.exp(-1.0)}
TRUTH["skewness"] = float(fits.lognormal_skewness(TRUTH["sigma"]))


def _sample(n, rng):
    return TRUTH["f0"] + np.exp(rng.normal(-1.0, TRUTH["sigma"], n))


def _fit_of_row(rows, i):
    """The fit of row ``i`` of a batch fitted at once (the code of fit_shifted_lognormal)."""
    return {k: float(v[i]) if k != "gaussian_limit" else bool(v[i]) for k, v in rows.items()}


def test_sandwich_intervals_cover_the_truth():
    """Nominal 95 % intervals from the likelihood cover the truth of 100 log-normal samples of
    2e4 values (sigma 0.3) about 95 % of the time: within [0.88, 0.99] (binomial sd 2.2 %)."""
    reps, n, batch = 100, 20_000, 10
    rng = np.random.default_rng(5)
    covered = dict.fromkeys(TRUTH, 0)
    for _ in range(reps // batch):
        x = _sample((batch, n), rng)
        rows = lognormal_rows.fit_rows(x)
        for i in range(batch):
            res = intervals.lognormal_ci(x[i], _fit_of_row(rows, i))
            assert res["method"] == "sandwich"
            for key, value in TRUTH.items():
                lo, hi = res["ci"][key]
                covered[key] += int(lo <= value <= hi)
    rates = {k: v / reps for k, v in covered.items()}
    print(f"\n95 % sandwich coverage over {reps} samples of {n}: {rates}")
    for rate in rates.values():
        assert 0.88 <= rate <= 0.99, rates


def test_sandwich_widths_agree_with_the_full_bootstrap():
    """At n = 3000 the likelihood's intervals are as wide as 400 refitted resamples' (25 %),
    and the m-out-of-n bootstrap's rescaled widths too (within 35 %: 200 resamples of 1000)."""
    rng = np.random.default_rng(1)
    x = _sample(3000, rng)
    fit = fits.fit_shifted_lognormal(x, bootstrap=400, seed=2)
    sandwich = intervals.information_intervals(x, fit)
    subsample = intervals.subsample_intervals(x, fit, 200, size=1000, seed=3)
    plain = intervals.information_intervals(x, fit, robust=False)
    for key in TRUTH:
        width = fit["ci"][key][1] - fit["ci"][key][0]
        assert sandwich[key][1] - sandwich[key][0] == pytest.approx(width, rel=0.25), key
        assert plain[key][1] - plain[key][0] == pytest.approx(width, rel=0.25), key
        assert subsample[key][1] - subsample[key][0] == pytest.approx(width, rel=0.35), key


def test_irregular_fits_fall_back_to_resampling():
    """A left-skewed sample fits at the Gaussian limit: no likelihood intervals, an m-out-of-n
    bootstrap whose f0 interval is not given and whose sigma starts at 0."""
    x = 2.0 - np.exp(np.random.default_rng(3).normal(-1.0, 0.3, 20_000))
    fit = fits.fit_shifted_lognormal(x)
    assert fit["gaussian_limit"]
    assert intervals.lognormal_covariance(x, fit) is None
    res = intervals.lognormal_ci(x, fit, reps=50, seed=1, subsample=2000)
    assert res["method"] == "m-out-of-n bootstrap" and res["subsample"] == 2000
    assert res["ci"]["f0"] == [None, None] and res["ci"]["sigma"][0] == 0.0
    lo, hi = res["ci"]["fbar"]
    assert lo < fit["fbar"] < hi and hi - lo < 0.02
    small = intervals.lognormal_ci(x[:500], fits.fit_shifted_lognormal(x[:500]), reps=50, seed=1)
    assert small["method"] == "bootstrap"


def test_summarize_intervals_by_size():
    """Few bundles: the plain bootstrap (as before); many: the likelihood's intervals, around
    the fit, with the rigidity read from them."""
    small = summarize(run_bundles(50, 500, "weibull:shape=1.5", "random", 3), bootstrap=50, seed=1)
    assert small["lognormal"]["ci_method"]["method"] == "bootstrap"
    big = summarize(run_bundles(50, 20_000, "weibull:shape=1.5", "random", 3), bootstrap=50, seed=1)
    ln = big["lognormal"]
    assert ln["ci_method"] == {"method": "sandwich"}
    for key in ("sigma", "f0", "fbar"):
        assert ln["ci"][key][0] < ln[key] < ln["ci"][key][1]
    if big["preferred"] == "lognormal":
        assert big["rigidity"]["ci"] == ln["ci"]["f0"]
    assert "lr_per_effective_sample_ci" in big["evidence"]
    assert "ci" not in summarize(run_bundles(50, 500, "uniform", "random", 3))["lognormal"]


def test_likelihood_ratio_interval_agrees_with_the_bootstrap():
    """The per-sample ratio's spread gives the interval of D / n_eff the bootstrap gave."""
    x = _sample(3000, np.random.default_rng(3))
    cmp = shape.compare_fits(x, bootstrap=300, seed=1, independent=True)
    lo, hi = intervals.likelihood_ratio_interval(x, cmp["lognormal"], cmp["gaussian"])
    b_lo, b_hi = cmp["evidence"]["lr_per_effective_sample_ci"]
    assert lo < cmp["evidence"]["lr_per_effective_sample"] < hi
    assert hi - lo == pytest.approx(b_hi - b_lo, rel=0.2)
    assert lo == pytest.approx(b_lo, rel=0.1) and hi == pytest.approx(b_hi, rel=0.1)
