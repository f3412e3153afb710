"""The shape decision against series whose law and correlation are known exactly.

References: Gaussian and log-normal AR(1) series (integrated autocorrelation time
tau = (1 + rho) / (1 - rho) exactly), independent draws, and the half chi-square(1) law of the
likelihood ratio at the Gaussian boundary of eq. 2.
"""

import json
import math

import numpy as np
import pytest
from scipy import stats as sps
from scipy.signal import lfilter

from couette_dem.common.errors import InputDataError
from couette_dem.stats import fits as stats
from couette_dem.stats import shape, timeseries

N = 30_000


def ar1(n, tau, rng):
    """Unit-variance Gaussian AR(1) series of integrated autocorrelation time ``tau``."""
    rho = (tau - 1.0) / (tau + 1.0)
    burn = int(20 * tau) + 100
    x = lfilter([1.0], [1.0, -rho], rng.standard_normal(n + burn))[burn:]
    return x * math.sqrt(1.0 - rho * rho)


@pytest.mark.parametrize("tau", [1, 10, 99])
def test_gaussian_series_are_called_lognormal_at_most_at_the_nominal_rate(tau):
    rng = np.random.default_rng(tau)
    verdicts = [shape.compare_fits(0.63 + 0.05 * ar1(N, tau, rng), bootstrap=0)["preferred"] for _ in range(30)]
    # level 1 %: 30 draws hold 0 or 1 false calls with probability 0.96; the raw-n BIC rule
    # called 7 of 30 log-normal at tau = 99
    assert verdicts.count("lognormal") <= 1, verdicts


def test_lognormal_series_of_300_effective_samples_are_called_lognormal():
    rng = np.random.default_rng(5)
    res = [shape.compare_fits(0.3 + 0.33 * np.exp(0.5 * ar1(N, 99, rng)), bootstrap=0) for _ in range(30)]
    assert sum(r["preferred"] == "lognormal" for r in res) >= 27
    assert 250 < np.median([r["effective_sample_size"] for r in res]) < 400


@pytest.mark.parametrize("tau", [1, 10, 99, 300])
def test_effective_sample_size_is_within_20_percent_of_the_true_one(tau):
    rng = np.random.default_rng(100 + tau)
    ess = np.array([shape.compare_fits(ar1(N, tau, rng), bootstrap=0)["effective_sample_size"] for _ in range(20)])
    ratio = ess / (N / tau)
    assert np.all(np.abs(ratio - 1.0) < 0.2), ratio
    assert abs(np.median(ratio) - 1.0) < 0.06


def test_autocorrelation_time_of_arma_and_oscillating_series():
    """tau = S(0) / variance, from the exact impulse response of each filter."""
    rng = np.random.default_rng(3)
    for b, a in (
        ([1.0, 0.5], [1.0, -0.9]),
        ([1.0], [1.0, -2 * math.exp(-1 / 30) * math.cos(2 * math.pi / 40), math.exp(-2 / 30)]),
    ):
        impulse = lfilter(b, a, np.r_[1.0, np.zeros(20_000)])
        truth = (np.sum(b) / np.sum(a)) ** 2 / np.sum(impulse**2)
        est = [timeseries.autocorrelation_time(lfilter(b, a, rng.standard_normal(N + 3000))[3000:]) for _ in range(10)]
        assert np.median(est) == pytest.approx(truth, rel=0.1)


def test_the_rule_is_calibrated_on_independent_gaussians():
    """The likelihood ratio at the boundary is half chi-square(1): P(D > c) = level, not less."""
    rates = shape.power(0.0, 300, reps=3000, seed=11)
    se = math.sqrt(shape.LEVEL * (1 - shape.LEVEL) / 3000)
    assert abs(rates["lognormal"] - shape.LEVEL) < 4 * se
    assert rates["gaussian"] > 0.7


def test_the_decision_does_not_depend_on_the_bootstrap():
    x = 0.3 + 0.33 * np.exp(0.3 * ar1(3000, 10, np.random.default_rng(2)))
    a = shape.compare_fits(x, bootstrap=0)
    b = shape.compare_fits(x, bootstrap=40, seed=3)
    assert a["preferred"] == b["preferred"]
    assert a["evidence"]["statistic"] == b["evidence"]["statistic"]
    assert a["resampling"]["scheme"] == "moving-block bootstrap" and a["resampling"]["block"] > 1
    lo, hi = b["evidence"]["lr_per_effective_sample_ci"]
    assert lo <= b["evidence"]["lr_per_effective_sample"] <= hi


def test_a_short_series_is_undecided_and_says_what_it_needs():
    rng = np.random.default_rng(4)
    res = shape.compare_fits(0.63 + 0.05 * ar1(600, 20, rng), bootstrap=0)
    assert res["preferred"] == "undecided"
    ev = res["evidence"]
    assert ev["needed_effective_samples"] > 0
    assert ev["needed_samples"] == pytest.approx(
        ev["needed_effective_samples"] * max(res["autocorrelation_time"], ev["score_autocorrelation_time"])
    )


def test_independent_values_have_unit_autocorrelation_time():
    x = np.cumsum(np.random.default_rng(1).standard_normal(500))  # a random walk, read as draws
    res = shape.compare_fits(x, bootstrap=20, independent=True)
    assert res["autocorrelation_time"] == 1.0 and res["effective_sample_size"] == 500
    assert res["resampling"]["scheme"] == "i.i.d. bootstrap"
    assert shape.compare_fits(x, bootstrap=0)["effective_sample_size"] < 50


def test_rigidity_exists_only_for_a_resolved_lognormal():
    logn = shape.compare_fits(
        sps.lognorm(0.5, loc=0.3, scale=0.33).rvs(2000, random_state=1), bootstrap=100, independent=True
    )
    assert logn["preferred"] == "lognormal"
    assert logn["rigidity"]["f0"] == pytest.approx(0.3, abs=0.05) and logn["rigidity"]["reason"] is None
    gauss = shape.compare_fits(np.random.default_rng(0).normal(0.63, 0.05, 2000), bootstrap=100, independent=True)
    assert gauss["preferred"] == "gaussian"
    assert gauss["rigidity"]["f0"] is None and "gaussian" in gauss["rigidity"]["reason"]
    json.dumps(logn, allow_nan=False)


def test_lognormal_skewness_against_scipy():
    for sigma in (0.05, 0.3, 1.0):
        assert stats.lognormal_skewness(sigma) == pytest.approx(float(sps.lognorm(sigma).stats(moments="s")))


def test_the_shipped_power_table_matches_a_fresh_simulation():
    table = json.loads(shape.POWER_TABLE.read_text())
    i, j = table["sigmas"].index(0.3), table["sizes"].index(100)
    fresh = shape.power(0.3, 100, reps=400, seed=77)["lognormal"]
    # binomial noise of both estimates: ~0.03
    assert fresh == pytest.approx(table["lognormal"][i][j], abs=0.08)
    need = shape.needed_from_table(0.3, table)
    assert need["toward"] == "lognormal"
    assert shape.power(0.3, int(round(need["effective_samples"])), reps=400, seed=78)["lognormal"] == pytest.approx(
        shape.POWER, abs=0.06
    )


@pytest.mark.parametrize("values", [[1.0] * 20, [1.0, 2.0], [1.0, math.nan] * 10])
def test_bad_input(values):
    with pytest.raises(InputDataError):
        shape.compare_fits(values)


def test_block_length_is_one_for_white_noise_and_spans_the_correlation():
    rng = np.random.default_rng(9)
    assert timeseries.block_length(rng.standard_normal(5000), tau=1.0) == 1
    assert timeseries.block_length(rng.standard_normal(5000), tau=10.0) == 19
    assert timeseries.block_length(rng.standard_normal(50), tau=30.0) == 10  # a fifth of the series


def test_a_scenes_decision_time_is_the_power_tables_samples_over_the_torques_correlation():
    need = shape.decision_time(0.1, sigma=0.2)
    table = json.loads(shape.POWER_TABLE.read_text())
    gauss = shape.needed_from_table(0.0, table)["effective_samples"]
    logn = shape.needed_from_table(0.2, table)["effective_samples"]
    assert need["effective_samples"] == max(gauss, logn)
    assert need["time"] == pytest.approx(max(gauss, logn) * shape.TORQUE_CORRELATION_PERIODS * 0.1)
    assert 300 < gauss < 500 and 150 < logn < 300  # the table: 0.80 / 0.97 at 300 / 500, 0.88 / 0.94 at 200 / 300
