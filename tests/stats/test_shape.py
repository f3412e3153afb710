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
from couette_dem.stats import shape, shape_rule, timeseries

N = 30_000


def ar1(n, tau, rng):
    """Unit-variance Gaussian AR(1) series of integrated autocorrelation time ``tau``."""
    rho = (tau - 1.0) / (tau + 1.0)
    burn = int(20 * tau) + 100
    x = lfilter([1.0], [1.0, -rho], rng.standard_normal(n + burn))[burn:]
    return x * math.sqrt(1.0 - rho * rho)


@pytest.mark.parametrize("tau", [1, 10, 99])
def test_gaussian_series_are_called_skewed_at_most_at_the_nominal_rate(tau):
    rng = np.random.default_rng(tau)
    res = [shape.compare_fits(0.63 + 0.05 * ar1(N, tau, rng), bootstrap=0) for _ in range(30)]
    verdicts = [r["preferred"] for r in res]
    # level 1 % per skewed law: 30 draws hold 0 or 1 false calls of a law with probability 0.96;
    # the raw-n BIC rule called 7 of 30 log-normal at tau = 99
    assert verdicts.count("lognormal") <= 1, verdicts
    assert verdicts.count("reflected_lognormal") <= 1, verdicts
    signs = [r["skew_sign"]["sign"] for r in res]
    assert signs.count("positive") <= 1 and signs.count("negative") <= 1, signs


@pytest.mark.parametrize("sign", [1, -1])
def test_skewed_series_of_300_effective_samples_are_called_by_their_own_sign(sign):
    """A log-normal AR(1) series (f > f0) and its mirror (f < f_max) of sigma 0.5."""
    rng = np.random.default_rng(5)
    res = [shape.compare_fits(0.63 + sign * 0.33 * np.exp(0.5 * ar1(N, 99, rng)), bootstrap=0) for _ in range(30)]
    want = "lognormal" if sign > 0 else "reflected_lognormal"
    assert sum(r["preferred"] == want for r in res) >= 27
    assert sum(r["skew_sign"]["sign"] == ("positive" if sign > 0 else "negative") for r in res) >= 27
    assert not any(r["skew_sign"]["sign"] == ("negative" if sign > 0 else "positive") for r in res)
    assert 250 < np.median([r["effective_sample_size"] for r in res]) < 400


@pytest.mark.parametrize(
    ("case", "law"),
    [("gaussian", 0.0), ("bounded below", 1.0), ("bounded above", -1.0)],
)
def test_fit_command_on_correlated_series_of_known_law(case, law, tmp_path, capsys):
    """``couette-dem fit FILE --json`` as a user runs it, on 10 AR(1) series (tau 99, 30,000
    values, ~300 effective) of each law: the skewed ones called by their own law in at least 9,
    Gaussians called skewed in at most 1."""
    from couette_dem.cli import main

    rng = np.random.default_rng(20 + int(law))
    verdicts = []
    for k in range(10):
        z = ar1(N, 99, rng)
        x = 0.63 + 0.05 * z if law == 0 else 0.63 + law * 0.33 * np.exp(0.5 * z)
        path = tmp_path / f"{k}.txt"
        np.savetxt(path, x)
        assert main(["fit", str(path), "--json", "--bootstrap", "0"]) == 0
        verdicts.append(json.loads(capsys.readouterr().out)["preferred"])
    if law == 0:
        assert verdicts.count("lognormal") + verdicts.count("reflected_lognormal") <= 1, verdicts
    else:
        assert verdicts.count(shape_rule.correct_verdict(law)) >= 9, verdicts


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
    """Each likelihood ratio at the boundary is half chi-square(1): P(D > c) = level per skewed
    law, not less."""
    rates = shape_rule.power(0.0, 300, reps=3000, seed=11)
    se = math.sqrt(shape.LEVEL * (1 - shape.LEVEL) / 3000)
    assert abs(rates["lognormal"] - shape.LEVEL) < 4 * se
    assert abs(rates["reflected_lognormal"] - shape.LEVEL) < 4 * se
    assert rates["gaussian"] > 0.7


@pytest.mark.parametrize(
    "draw",
    [
        lambda rng, m, n: rng.standard_normal((m, n)),
        lambda rng, m, n: rng.uniform(size=(m, n)),  # a sawtooth's samples: light tails
        lambda rng, m, n: rng.beta(2.0, 2.0, size=(m, n)),  # bounded, between the two
    ],
    ids=["gaussian", "uniform", "beta22"],
)
def test_the_sign_test_is_calibrated_on_symmetric_laws(draw):
    """Symmetric laws of Gaussian or lighter tails: a sign is called at most at its level on
    each side (binomial 4 sigma)."""
    rng = np.random.default_rng(12)
    x = draw(rng, 2000, 200)
    calls = [shape.skew_sign(row, 200.0)["sign"] for row in x]
    se = math.sqrt(shape.LEVEL * (1 - shape.LEVEL) / 2000)
    for sign in ("positive", "negative"):
        assert calls.count(sign) / 2000 < shape.LEVEL + 4 * se, (sign, calls.count(sign))


@pytest.mark.parametrize("law", [sps.laplace, sps.t(5)], ids=["laplace", "student_t5"])
def test_the_sign_test_is_not_liberal_on_correlated_heavy_tailed_symmetric_series(law):
    """Symmetric series of heavy-tailed marginal law (a Gaussian AR(1) of tau = 30 mapped through
    the law's quantiles), with the effective sample size the fit itself estimates (about 135 of
    4000): the influence-function variance must carry the tails and the score's autocorrelation
    the correlation, so that a sign is called at most at its level on each side (binomial
    4 sigma over 150 series)."""
    rng = np.random.default_rng(31)
    calls = [
        shape.compare_fits(0.5 + 0.01 * law.ppf(sps.norm.cdf(ar1(4000, 30, rng))), bootstrap=0)["skew_sign"]["sign"]
        for _ in range(150)
    ]
    expected = 150 * shape.LEVEL
    for sign in ("positive", "negative"):
        assert calls.count(sign) <= expected + 4 * math.sqrt(expected), (sign, calls.count(sign))


def test_the_sign_test_finds_a_mild_skew_and_says_what_an_undecided_one_needs():
    rng = np.random.default_rng(13)
    right = shape.skew_sign(sps.skewnorm(4).rvs(2000, random_state=rng), 2000.0)  # skewness ~0.78
    left = shape.skew_sign(-sps.skewnorm(4).rvs(2000, random_state=rng), 2000.0)
    assert right["sign"] == "positive" and left["sign"] == "negative"
    assert right["p_value"] < 1e-6 and left["z"] < 0
    short = shape.skew_sign(sps.skewnorm(4).rvs(30, random_state=rng), 30.0)
    if short["sign"] == "undecided":
        assert short["needed_effective_samples"] > 30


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


def test_ceiling_exists_only_for_a_resolved_reflected_lognormal():
    x = 1.0 - sps.lognorm(0.5, loc=0.3, scale=0.33).rvs(2000, random_state=1)  # f_max = 0.7
    refl = shape.compare_fits(x, bootstrap=100, independent=True)
    assert refl["preferred"] == "reflected_lognormal" and refl["skew_sign"]["sign"] == "negative"
    assert refl["ceiling"]["f_max"] == pytest.approx(0.7, abs=0.05) and refl["ceiling"]["reason"] is None
    lo, hi = refl["ceiling"]["ci"]
    assert lo <= refl["ceiling"]["f_max"] <= hi
    assert refl["rigidity"]["f0"] is None and "reflected_lognormal" in refl["rigidity"]["reason"]
    assert refl["reflected_lognormal"]["skewness"] < 0 and refl["lognormal"]["gaussian_limit"]
    mirror = shape.compare_fits(1.0 - x, bootstrap=0, independent=True)
    assert mirror["preferred"] == "lognormal"
    assert mirror["evidence"]["statistic_lognormal"] == pytest.approx(refl["evidence"]["statistic_reflected"])
    assert mirror["rigidity"]["f0"] == pytest.approx(1.0 - refl["ceiling"]["f_max"])
    json.dumps(refl, allow_nan=False)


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


@pytest.mark.parametrize("sigma", [0.3, -0.3])
def test_the_shipped_power_table_matches_a_fresh_simulation(sigma):
    table = json.loads(shape_rule.POWER_TABLE.read_text())
    want = shape_rule.correct_verdict(sigma)
    i, j = table["sigmas"].index(sigma), table["sizes"].index(100)
    fresh = shape_rule.power(sigma, 100, reps=400, seed=77)[want]
    # binomial noise of both estimates: ~0.03
    assert fresh == pytest.approx(table[want][i][j], abs=0.08)
    need = shape_rule.needed_from_table(sigma, table)
    assert need["toward"] == want
    n = int(round(need["effective_samples"]))
    assert shape_rule.power(sigma, n, reps=400, seed=78)[want] == pytest.approx(shape_rule.POWER, abs=0.06)


def test_the_power_table_is_symmetric_in_the_sign_of_the_skew():
    """A law and its mirror image are decided alike: the two halves of the table, simulated
    apart, agree within their binomial noise (500 draws a cell: 4 sigma <= 0.09)."""
    table = json.loads(shape_rule.POWER_TABLE.read_text())
    sig = table["sigmas"]
    for i, s in enumerate(sig):
        if s > 0:
            k = sig.index(-s)
            right, left = np.array(table["lognormal"][i]), np.array(table["reflected_lognormal"][k])
            assert np.all(np.abs(right - left) <= 0.09), (s, right, left)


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
    need = shape_rule.decision_time(0.1, sigma=0.2)
    table = json.loads(shape_rule.POWER_TABLE.read_text())
    gauss = shape_rule.needed_from_table(0.0, table)["effective_samples"]
    logn = shape_rule.needed_from_table(0.2, table)["effective_samples"]
    assert need["effective_samples"] == max(gauss, logn)
    assert need["time"] == pytest.approx(max(gauss, logn) * shape_rule.TORQUE_CORRELATION_PERIODS * 0.1)
    assert 300 < gauss < 500 and 150 < logn < 300  # the table: 0.80 / 0.97 at 300 / 500, 0.88 / 0.94 at 200 / 300
