"""Between-unit variance: against closed forms and against simulated estimates with a known tau^2."""

import numpy as np
import pytest
from scipy import stats

from couette_dem.common.errors import CouetteError
from couette_dem.stats.heterogeneity import generalised_q, heterogeneity


def test_equal_errors_give_the_closed_forms_of_q_tau2_and_its_profile_interval():
    # With s_i = 1, Q(tau^2) = Q0 / (1 + tau^2) and DerSimonian-Laird reads (Q - (k-1)) / (k - 1).
    y, s = np.array([0.0, 2.0, 4.0]), np.ones(3)
    h = heterogeneity(y, s)
    assert h.q == pytest.approx(8.0)
    assert h.tau2 == pytest.approx(3.0)
    assert h.p_value == pytest.approx(np.exp(-4.0))  # chi^2 with 2 d.o.f.: sf(q) = exp(-q / 2)
    assert h.tau2_low == pytest.approx(8.0 / stats.chi2.ppf(0.975, 2) - 1.0, rel=1e-9)
    assert h.tau2_high == pytest.approx(8.0 / stats.chi2.ppf(0.025, 2) - 1.0, rel=1e-9)
    assert h.i2 == pytest.approx(0.75)
    assert h.mean == pytest.approx(2.0)
    assert h.mean_high - h.mean == pytest.approx(1.959964 * np.sqrt(4.0 / 3.0), rel=1e-5)


def test_estimates_scattered_about_as_their_errors_say_have_no_between_unit_variance_but_an_upper_bound():
    y, s = np.array([0.3, -0.2, 0.1, -0.4]), np.array([0.5, 0.5, 0.4, 0.6])
    h = heterogeneity(y, s)
    assert h.q < 3  # below its degrees of freedom
    assert h.tau2 == 0.0 and h.tau2_low == 0.0 and h.i2 == 0.0 and not h.closer_than_errors
    assert h.tau2_high > 0.0  # the data do not rule out a between-unit variance
    assert generalised_q(y, s, h.tau2_high) == pytest.approx(stats.chi2.ppf(0.025, 3))


def test_estimates_closer_than_their_errors_say_are_flagged_and_bound_tau2_at_zero():
    h = heterogeneity([0.1, 0.0, -0.1, 0.05], [0.5, 0.5, 0.4, 0.6])
    assert h.q < stats.chi2.ppf(0.025, 3)
    assert h.closer_than_errors and h.tau2_high == 0.0


def test_the_profile_interval_covers_a_known_between_unit_variance_as_often_as_its_level():
    rng = np.random.default_rng(7)
    tau2, k, trials, covered = 0.09, 8, 400, 0
    for _ in range(trials):
        s = rng.uniform(0.2, 0.4, k)
        y = 0.3 + rng.normal(0.0, np.sqrt(tau2), k) + rng.normal(0.0, s)
        h = heterogeneity(y, s)
        covered += h.tau2_low <= tau2 <= h.tau2_high
    assert 0.91 <= covered / trials <= 0.99


def test_q_raises_few_false_alarms_when_units_differ_by_their_errors_alone():
    rng = np.random.default_rng(11)
    alarms = 0
    for _ in range(1000):
        s = rng.uniform(0.2, 0.4, 6)
        alarms += heterogeneity(rng.normal(0.0, s), s).p_value < 0.05
    assert 0.03 <= alarms / 1000 <= 0.07


def test_a_between_unit_variance_twice_the_errors_is_found():
    rng = np.random.default_rng(3)
    s = np.full(8, 0.3)
    found = sum(heterogeneity(rng.normal(0, 0.6, 8) + rng.normal(0, s), s).p_value < 0.05 for _ in range(200))
    assert found / 200 > 0.8


@pytest.mark.parametrize(
    ("values", "errors", "level"),
    [
        ([1.0], [0.1], 0.95),
        ([1.0, 2.0], [0.1, 0.0], 0.95),
        ([1.0, np.nan], [0.1, 0.1], 0.95),
        ([1.0, 2.0], [0.1, 0.1], 1.0),
    ],
)
def test_bad_estimates_are_refused_with_what_is_wrong(values, errors, level):
    with pytest.raises(CouetteError, match="heterogeneity"):
        heterogeneity(values, errors, level=level)
