"""Friction laws of the dynamic torque: the power law above omega_c is of f_d - f0, and omega_c
scales with the cell."""

import numpy as np
import pytest

from couette_dem.analysis.torque import friction
from couette_dem.geometry.constants import effective_radius

#: the paper's eq. 3 (N m, N m s/rad, rad/s) and a prefactor of the v^1.9 rise (N m (s/rad)^1.9)
F0, GAMMA, W_F, C = 0.63, 0.19, 0.043, 0.8


def _paper_like(seed, noise=0.003):
    """Dynamic points like the paper's inset: eq. 3 over two decades below omega_c = 0.1 rad/s,
    f0 + C v^1.9 above it, with a relative noise ``noise`` on f_d."""
    rng = np.random.default_rng(seed)
    v = np.r_[10 ** rng.uniform(-3, -1, 150), 10 ** rng.uniform(-1, 0.5, 150)]
    f_d = np.where(v <= 0.1, friction.friction_law(v, F0, GAMMA, W_F), F0 + C * v**1.9)
    return v, f_d * np.exp(rng.normal(0.0, noise, v.size))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_power_law_of_the_torque_above_the_yield_offset(seed):
    """The exponent of f_d - f0 is the law's 1.9; the total torque's, with the offset in it,
    comes out near 0.7 (measured 0.66-0.73 over these seeds)."""
    v, f_d = _paper_like(seed)
    fit = friction.fit_power_law(v, f_d, 0.1)  # positional, as analysis.py calls it
    assert fit["exponent"] == pytest.approx(1.9, abs=0.01)
    assert fit["prefactor"] == pytest.approx(C, rel=0.02)
    assert fit["f0"] == pytest.approx(F0, abs=0.002)
    assert fit["f0_source"].startswith("eq. 3") and fit["n_points"] == 150 and fit["n_below_offset"] == 0
    total = friction.fit_power_law(v, f_d, 0.1, f0=0.0)
    assert total["exponent"] < 1.0 and total["f0_source"] == "given"


def test_eq3_fitted_to_all_points_overestimates_the_offset():
    """Why f0 comes from the points at and below omega_c: over all points, eq. 3 (linear at large
    v) is pulled up by the v^1.9 rise, past f_d just above omega_c."""
    v, f_d = _paper_like(0)
    everywhere = friction.fit_friction_law(v, f_d)["f0"]
    assert everywhere > F0 + 0.05
    assert np.mean(f_d[(v > 0.1) & (v < 0.2)] < everywhere) > 0.5


def test_a_given_offset_is_subtracted():
    v, f_d = _paper_like(3)
    fit = friction.fit_power_law(v, f_d, omega_c=0.1, f0=F0)
    assert fit["f0"] == F0 and fit["f0_source"] == "given"
    assert fit["exponent"] == pytest.approx(1.9, abs=0.01)
    # without points below omega_c, eq. 3 cannot give the offset: no fit unless it is given
    above = v > 0.1
    assert friction.fit_power_law(v[above], f_d[above], 0.1) is None
    assert friction.fit_power_law(v[above], f_d[above], 0.1, f0=F0)["exponent"] == pytest.approx(1.9, abs=0.01)
    # points at or under the offset cannot enter a log: left out and counted
    f_low = f_d.copy()
    f_low[np.flatnonzero(above)[:5]] = F0 - 0.01
    assert friction.fit_power_law(v, f_low, 0.1, f0=F0)["n_below_offset"] == 5


def test_omega_c_scales_with_the_effective_radius():
    """Equal velocity at the effective radius: the paper's 0.1 rad/s at r_eff = 0.1438 m, twice
    that in a cell of half the radii."""
    assert friction.PAPER_EFFECTIVE_RADIUS == pytest.approx(2 / 3 * (0.18**3 - 0.10**3) / (0.18**2 - 0.10**2))
    assert friction.PAPER_EFFECTIVE_RADIUS == pytest.approx(0.1438, abs=5e-5)
    assert friction.scaled_omega_c(friction.PAPER_EFFECTIVE_RADIUS) == pytest.approx(friction.OMEGA_C)
    half = effective_radius(0.05, 0.09)
    assert friction.scaled_omega_c(half) == pytest.approx(0.2)
    assert friction.scaled_omega_c(half, omega_c=0.12) == pytest.approx(0.24)
    for bad in (0.0, -0.1, float("nan")):
        with pytest.raises(ValueError, match="effective_radius"):
            friction.scaled_omega_c(bad)


def test_eq3_intervals_respect_correlated_residuals():
    """Dynamic points come in time order with correlated scatter (AR(1), tau = 19): the
    intervals widen by ~sqrt(tau) and cover the truth near the nominal 95 %."""
    from scipy.signal import lfilter

    truth = dict(f0=0.63, gamma=0.19, w_f=0.043)
    rho, covered, taus = 0.9, 0, []
    for seed in range(100):
        rng = np.random.default_rng(seed)
        v = np.sort(10 ** rng.uniform(-3, -0.5, 400))
        noise = lfilter([1.0], [1.0, -rho], rng.normal(0.0, 0.01 * np.sqrt(1 - rho**2), 400 + 100))[100:]
        fit = friction.fit_friction_law(v, friction.friction_law(v, **truth) + noise)
        lo, hi = fit["ci"]["f0"]
        covered += lo <= truth["f0"] <= hi
        taus.append(fit["residual_autocorrelation_time"])
    assert np.median(taus) == pytest.approx((1 + rho) / (1 - rho), rel=0.3)
    assert covered >= 85  # the covariance alone, ignoring the correlation, covered 38 of 100
