"""Shifted log-normal and Gaussian fits against synthetic samples of known parameters."""

import json
import math

import numpy as np
import pytest
from scipy import stats as sps

from couette_dem.common.errors import InputDataError
from couette_dem.stats import fits as stats
from couette_dem.stats import lognormal_rows, shape, timeseries

TRUTH = {"sigma": 0.5, "f0": 0.30, "fbar": 0.63}  # N m, the order of the paper's torques


def lognormal_samples(n, sigma=TRUTH["sigma"], f0=TRUTH["f0"], fbar=TRUTH["fbar"], seed=0):
    return sps.lognorm(sigma, loc=f0, scale=fbar - f0).rvs(n, random_state=seed)


@pytest.mark.parametrize("sigma", [0.2, 0.5, 1.0])
def test_recovers_parameters(sigma):
    n = 5000
    x = lognormal_samples(n, sigma=sigma, seed=1)
    fit = stats.fit_shifted_lognormal(x)
    print(f"\nsigma {sigma}: fitted sigma {fit['sigma']:.4f}, f0 {fit['f0']:.4f}, fbar {fit['fbar']:.4f}")
    # tolerances: ~4 asymptotic standard errors of the 3-parameter MLE at this n
    assert fit["sigma"] == pytest.approx(sigma, rel=0.08)
    assert fit["fbar"] == pytest.approx(TRUTH["fbar"], abs=0.04 * (TRUTH["fbar"] - TRUTH["f0"]))
    assert fit["f0"] == pytest.approx(TRUTH["f0"], abs=0.1 * (TRUTH["fbar"] - TRUTH["f0"]))
    assert fit["f0"] < x.min()
    # the skewness of the fitted law, against scipy's moments of that law
    assert fit["skewness"] == pytest.approx(float(sps.lognorm(fit["sigma"]).stats(moments="s")), rel=1e-9)


def test_is_a_local_maximum_of_scipys_likelihood():
    """Independent check: scipy's log-pdf at the fit beats every nearby parameter set."""
    x = lognormal_samples(800, seed=2)
    fit = stats.fit_shifted_lognormal(x)

    def loglik(sigma, f0, fbar):
        return np.sum(sps.lognorm.logpdf(x, sigma, loc=f0, scale=fbar - f0))

    best = loglik(fit["sigma"], fit["f0"], fit["fbar"])
    assert best == pytest.approx(fit["loglik"], rel=1e-9)
    gap = x.min() - fit["f0"]
    for ds, df0, dfb in [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (0, 1, -1)]:
        for sign in (-1, 1):
            h = sign * 0.02
            trial = loglik(fit["sigma"] * (1 + h * ds), fit["f0"] - h * df0 * gap, fit["fbar"] * (1 + h * dfb))
            assert trial < best


def test_gaussian_limit_is_smooth():
    """Gaussian data: sigma -> 0, f0 -> -inf, and the log-normal pdf is the Gaussian one."""
    x = np.random.default_rng(3).normal(0.63, 0.05, 3000)
    logn = stats.fit_shifted_lognormal(x)
    gauss = stats.fit_gaussian(x)
    assert logn["loglik"] >= gauss["loglik"] - 1e-3  # O(n sigma skew) at the grid end
    assert logn["loglik"] - gauss["loglik"] < 3.0  # one extra parameter, no real skew
    grid = np.linspace(0.5, 0.76, 50)
    p_ln = sps.lognorm.pdf(grid, logn["sigma"], loc=logn["f0"], scale=logn["fbar"] - logn["f0"])
    p_g = sps.norm.pdf(grid, gauss["mean"], gauss["std"])
    np.testing.assert_allclose(p_ln, p_g, rtol=0.1, atol=0.05)
    assert gauss["mean"] == pytest.approx(np.mean(x))
    assert gauss["std"] == pytest.approx(np.std(x))


def test_gaussian_limit_is_flagged():
    """A left-skewed sample has no interior maximum: the fit says it sits at the Gaussian limit."""
    rng = np.random.default_rng(4)
    left = 2.0 - np.exp(rng.normal(-1.0, 0.3, 2000))  # skewness < 0: eq. 2 cannot bend that way
    fit = stats.fit_shifted_lognormal(left)
    assert fit["gaussian_limit"] is True
    assert fit["sigma"] < 1e-4 and fit["f0"] < left.min() - 1e3 * left.std()
    right = 0.5 + np.exp(rng.normal(-1.0, 0.5, 2000))
    fit = stats.fit_shifted_lognormal(right)
    assert fit["gaussian_limit"] is False
    assert fit["sigma"] == pytest.approx(0.5, abs=0.05)


def test_bootstrap_coverage():
    """95 % percentile intervals cover the truth in >= ~90 % of 200 synthetic replications.

    Cheaper than a run-sized sample (n = 300, with the default 200 resamples per interval) so that
    the 40 000 fits take seconds; the fits are the same code.
    """
    reps, n, boot = 200, 300, 200
    truth = dict(TRUTH, skewness=float(stats.lognormal_skewness(TRUTH["sigma"])))
    covered = {k: 0 for k in truth}
    rng = np.random.default_rng(11)
    for i in range(reps):
        x = lognormal_samples(n, seed=rng)
        fit = stats.fit_shifted_lognormal(x, bootstrap=boot, seed=i)
        for key, value in truth.items():
            lo, hi = fit["ci"][key]
            covered[key] += lo <= value <= hi
    rates = {k: v / reps for k, v in covered.items()}
    print(f"\n95 % bootstrap coverage over {reps} replications: {rates}")
    # binomial noise of a 95 % rate over 200 trials is 1.5 %: 0.88 allows ~4 sd of noise
    for rate in rates.values():
        assert rate >= 0.88, rates


def test_model_choice_on_independent_draws():
    n = 500
    gauss = sum(
        shape.compare_fits(np.random.default_rng(s).normal(0.63, 0.05, n), bootstrap=0, independent=True)["preferred"]
        == "gaussian"
        for s in range(20)
    )
    logn = sum(
        shape.compare_fits(lognormal_samples(n, sigma=0.2, seed=s), bootstrap=0, independent=True)["preferred"]
        == "lognormal"
        for s in range(20)
    )
    assert gauss >= 17  # the power table: ~0.95 at 500 effective samples
    assert logn >= 19  # sigma = 0.2 (skewness 0.6): ~0.97 at 500


def test_compare_fits_keys_and_json():
    res = shape.compare_fits(lognormal_samples(400, seed=5), bootstrap=30, seed=1, independent=True)
    assert set(res) == {
        "n_samples",
        "lognormal",
        "gaussian",
        "preferred",
        "effective_sample_size",
        "autocorrelation_time",
        "evidence",
        "rigidity",
        "resampling",
        "skew_sign",
        "reflected_lognormal",
        "ceiling",
    }
    assert res["n_samples"] == 400
    # right-skewed: the reflected law's fit is the Gaussian limit, with nothing to resample
    assert res["evidence"]["statistic_reflected"] == 0 and res["reflected_lognormal"]["ci"] == {}
    for key in ("sigma", "f0", "fbar", "loglik", "aic", "bic", "ks_pvalue", "ad_statistic"):
        assert type(res["lognormal"][key]) is float
    assert set(res["lognormal"]["ci"]) == {"sigma", "f0", "fbar", "skewness"}
    for key in ("mean", "std", "loglik", "aic", "bic", "ks_pvalue", "ad_statistic"):
        assert type(res["gaussian"][key]) is float
    json.dumps(res, allow_nan=False)
    assert stats.fit_shifted_lognormal(lognormal_samples(50))["ci"] == {}
    # same seed, same intervals
    again = shape.compare_fits(lognormal_samples(400, seed=5), bootstrap=30, seed=1, independent=True)
    assert again["lognormal"]["ci"] == res["lognormal"]["ci"]


def test_information_criteria_and_gof():
    x = lognormal_samples(300, seed=6)
    fit = stats.fit_shifted_lognormal(x)
    assert fit["aic"] == pytest.approx(6 - 2 * fit["loglik"])
    assert fit["bic"] == pytest.approx(3 * math.log(300) - 2 * fit["loglik"])
    dist = sps.lognorm(fit["sigma"], loc=fit["f0"], scale=fit["fbar"] - fit["f0"])
    assert fit["ks_pvalue"] == pytest.approx(sps.kstest(x, dist.cdf).pvalue)
    # the A^2 formula against scipy's implementation (which uses the ddof = 1 std)
    mine = stats._anderson_darling(x, sps.norm(np.mean(x), np.std(x, ddof=1)))
    ref = sps.anderson(x, dist="norm", method="interpolate").statistic
    assert mine == pytest.approx(ref, rel=1e-9)
    assert stats.fit_gaussian(x)["ad_statistic"] > 1.0  # log-normal data, sigma = 0.5


def test_block_bootstrap_runs_and_widens():
    rng = np.random.default_rng(8)
    # correlated series: each value repeated 20 times
    x = np.repeat(lognormal_samples(100, seed=rng), 20)
    iid = stats.fit_shifted_lognormal(x, bootstrap=100, seed=0)["ci"]["fbar"]
    blk = stats.fit_shifted_lognormal(x, bootstrap=100, seed=0, block=40)["ci"]["fbar"]
    assert blk[1] - blk[0] > 2.0 * (iid[1] - iid[0])  # sqrt(20) ~ 4.5 wider in theory


def test_block_standard_error_of_an_ar1_series():
    """AR(1) with phi = 0.9: the standard error of the mean is sigma/sqrt(n) * sqrt((1+phi)/(1-phi))."""
    rng = np.random.default_rng(8)
    phi, n = 0.9, 200_000
    e = rng.normal(size=n)
    x = np.empty(n)
    x[0] = e[0] / np.sqrt(1 - phi**2)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    exact = np.sqrt(1 / (1 - phi**2)) / np.sqrt(n) * np.sqrt((1 + phi) / (1 - phi))
    se = timeseries.block_standard_error(x, n_blocks=50)
    assert se == pytest.approx(exact, rel=0.35)  # 50 blocks: the estimate itself scatters by ~10 %
    assert se > 3 * x.std() / np.sqrt(n)  # the naive error is far too small here


def test_describe_matches_scipy():
    x = lognormal_samples(100, seed=9)
    d = stats.describe(x)
    assert d["n"] == 100
    assert d["mean"] == pytest.approx(np.mean(x))
    assert d["std"] == pytest.approx(np.std(x, ddof=1))
    assert d["skewness"] == pytest.approx(sps.skew(x, bias=False))
    assert all(math.isnan(v) for k, v in stats.describe([]).items() if k != "n")


@pytest.mark.parametrize(
    "values, fragment",
    [
        ([1.0, 2.0, 3.0], "too few samples"),
        ([1.0] * 20, "all 20 values are equal"),
        ([1.0, np.nan] + [2.0] * 20, "NaN or infinite"),
        (["a"] * 20, "not numbers"),
    ],
)
def test_bad_input(values, fragment):
    for fit in (stats.fit_shifted_lognormal, stats.fit_gaussian, shape.compare_fits):
        with pytest.raises(InputDataError, match=fragment):
            fit(values)


def test_fast_enough():
    import time

    x = lognormal_samples(2000, seed=10)
    start = time.perf_counter()
    stats.fit_shifted_lognormal(x, bootstrap=200, seed=0)
    assert time.perf_counter() - start < 10.0  # ~1 s on one core


def test_no_interior_maximum_uses_modified_estimator():
    """A small exponential sample whose profile likelihood rises all the way to f0 = min(x):
    the fallback puts min(x) at the 1/(n+1) quantile of the fitted law (Cohen & Whitten)."""
    from scipy import special

    x = np.random.default_rng(0).exponential(1.0, 12) + 1.0
    fit = stats.fit_shifted_lognormal(x)
    assert fit["f0"] < x.min() - 0.1
    mu = math.log(fit["fbar"] - fit["f0"])
    lhs = math.log(x.min() - fit["f0"])
    assert lhs == pytest.approx(mu + fit["sigma"] * special.ndtri(1.0 / 13), abs=1e-6)
    assert math.isfinite(fit["loglik"]) and 0.3 < fit["sigma"] < 3.0


@pytest.mark.parametrize("kind", ["lognormal", "gaussian", "exponential"])
def test_long_sample_fit_equals_the_full_grid_scan(kind, monkeypatch):
    """A single long sample is profiled only near the maximum that a subsample finds; the fit
    must be the full scan's (here forced by a subsample threshold above the sample size)."""
    rng = np.random.default_rng(11)
    n = 400_000
    x = {
        "lognormal": 1.0 + np.exp(rng.normal(0.0, 0.3, n)),
        "gaussian": rng.normal(3.0, 0.2, n),
        "exponential": rng.exponential(1.0, n),
    }[kind]
    climbed = stats.fit_shifted_lognormal(x)
    monkeypatch.setattr(lognormal_rows, "GRID_SAMPLE", 10 * n)
    full = stats.fit_shifted_lognormal(x)
    assert climbed["loglik"] == pytest.approx(full["loglik"], abs=1e-6)
    for key in ("sigma", "f0", "fbar"):
        assert climbed[key] == pytest.approx(full[key], rel=1e-6, abs=1e-9)
