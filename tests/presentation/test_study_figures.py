"""The regimes of a study (Mohr-Coulomb line, omega_c) against independent references, and the
study figures written as readable PNGs."""

import math

import numpy as np
import pytest
from scipy import optimize
from scipy import stats as sps

from couette_dem.analysis.torque.friction import friction_law
from couette_dem.analysis.torque.regimes import PAPER_EDGE_VELOCITY_C, mohr_coulomb, omega_c_estimate
from couette_dem.common.errors import ConfigError
from couette_dem.geometry.constants import GRAVITY
from couette_dem.presentation.study_figures import plot_fig1, plot_fig2, plot_friction, plot_mohr_coulomb

R_EFF = 0.07  # m
MU = 0.4
SLOPE = MU * R_EFF  # m
MASSES = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]  # kg
SE = 0.02  # N m


def _mc_rows(rng, *, intercept=0.0, se=SE, with_interval=True, masses=MASSES):
    rows = []
    for m in masses:
        f = SLOPE * m * GRAVITY + intercept + rng.normal(0.0, se)
        row = {"point": f"m{m:g}", "plate_mass": m, "effective_radius": R_EFF, "status": "done"}
        row["static_torque_mean"] = f
        row["static_torque_mean_low"] = f - 1.96 * se if with_interval else None
        row["static_torque_mean_high"] = f + 1.96 * se if with_interval else None
        rows.append(row)
    return rows


def test_weighted_fit_matches_curve_fit_and_recovers_the_line():
    rows = _mc_rows(np.random.default_rng(1))
    fit = mohr_coulomb(rows)
    w = np.array(MASSES) * GRAVITY
    f = np.array([r["static_torque_mean"] for r in rows])
    popt, pcov = optimize.curve_fit(lambda x, a, b: a * x + b, w, f, sigma=np.full(w.size, SE), absolute_sigma=True)
    red = fit["reduced_chi2"]
    scale = max(red, 1.0)
    assert fit["method"] == "weighted" and fit["n_points"] == 6 and fit["skipped"] == 0
    assert fit["slope"] == pytest.approx(popt[0], rel=1e-6)
    assert fit["intercept"] == pytest.approx(popt[1], abs=1e-7)
    assert fit["slope_std"] == pytest.approx(math.sqrt(pcov[0, 0] * scale), rel=1e-6)
    assert fit["slope_low"] <= SLOPE <= fit["slope_high"]
    assert fit["intercept_low"] <= 0.0 <= fit["intercept_high"] and fit["intercept_is_zero"]
    assert fit["mu_eff"] == pytest.approx(fit["slope"] / R_EFF) and fit["mu_eff_low"] < MU < fit["mu_eff_high"]
    assert fit["points"]["se"] == pytest.approx([SE] * 6)


def test_ordinary_fit_without_intervals_matches_linregress():
    rows = _mc_rows(np.random.default_rng(2), with_interval=False)
    fit = mohr_coulomb(rows)
    ref = sps.linregress(np.array(MASSES) * GRAVITY, [r["static_torque_mean"] for r in rows])
    t = sps.t.ppf(0.975, len(MASSES) - 2)
    assert fit["method"] == "ordinary" and fit["reduced_chi2"] is None
    assert fit["slope"] == pytest.approx(ref.slope, rel=1e-9)
    assert fit["slope_std"] == pytest.approx(ref.stderr, rel=1e-6)
    assert fit["intercept_std"] == pytest.approx(ref.intercept_stderr, rel=1e-6)
    assert fit["slope_high"] - fit["slope"] == pytest.approx(t * ref.stderr, rel=1e-6)


def test_slope_interval_covers_the_truth_at_its_level():
    rng = np.random.default_rng(3)
    reps = 200
    hits = sum((fit := mohr_coulomb(_mc_rows(rng)))["slope_low"] <= SLOPE <= fit["slope_high"] for _ in range(reps))
    assert 0.90 <= hits / reps <= 0.99


def test_intercept_zero_or_not():
    assert mohr_coulomb(_mc_rows(np.random.default_rng(4)))["intercept_is_zero"]
    fit = mohr_coulomb(_mc_rows(np.random.default_rng(4), intercept=0.5))
    assert not fit["intercept_is_zero"] and fit["intercept_low"] > 0.3
    assert fit["slope_low"] <= SLOPE <= fit["slope_high"]


def test_rows_without_slips_are_skipped_and_too_few_points_refused():
    rows = _mc_rows(np.random.default_rng(5))
    rows[0]["static_torque_mean"] = None
    rows.append({"plate_mass": 9.0, "static_torque_mean": None, "status": "failed"})
    fit = mohr_coulomb(rows)
    assert fit["n_points"] == 5 and fit["skipped"] == 1
    few = _mc_rows(np.random.default_rng(5), masses=[1.0, 2.0]) + [{"plate_mass": 3.0, "static_torque_mean": None}]
    with pytest.raises(ConfigError, match="at least 3 plate weights with slips") as err:
        mohr_coulomb(few)
    assert err.value.field == "points" and err.value.value == 2 and "points = 2" in str(err.value)


OMEGAS = [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0]  # rad/s


def _regime_rows(kappa, last_in, *, r_eff=R_EFF):
    """Rows of one spring: log-normal, skewed and slipping up to omega index ``last_in``, Gaussian above;
    the skewness and f0 rise up to the transition and peak at its last point."""
    rows = []
    for i, w in enumerate(OMEGAS):
        inside = i <= last_in
        g = 0.8 + 0.2 * i if inside else 0.1
        rows.append(
            {
                "point": f"w{w:g}_k{kappa:g}",
                "omega": w,
                "spring_constant": kappa,
                "effective_radius": r_eff,
                "plate_edge_velocity": w * r_eff,
                "mean_torque": 0.3 + 0.1 * w,
                "mean_torque_low": 0.29 + 0.1 * w,
                "mean_torque_high": 0.31 + 0.1 * w,
                "std_torque": 0.05,
                "skewness": g,
                "skewness_low": g - 0.3 if inside else -0.2,
                "skewness_high": g + 0.3,
                "preferred": "lognormal" if inside else "gaussian",
                "lognormal_f0": 0.1 + 0.02 * i if inside else None,
                "lognormal_f0_low": 0.08 + 0.02 * i if inside else None,
                "lognormal_f0_high": 0.12 + 0.02 * i if inside else None,
                "n_slips": 30 if inside else 0,
                "status": "done",
            }
        )
    return rows


def test_omega_c_brackets_the_transition_per_spring_and_pooled():
    rows = _regime_rows(0.1, 3) + _regime_rows(0.5, 2)
    rows.append({"omega": 0.3, "spring_constant": 0.1, "status": "failed", "skewness": None})
    est = omega_c_estimate(rows)
    assert est["skipped"] == 1 and [g["spring_constant"] for g in est["springs"]] == [0.1, 0.5]
    for group, (lo, hi) in zip(est["springs"], [(0.1, 0.2), (0.05, 0.1)]):
        for name in ("f0", "skewness", "slips"):
            crit = group["criteria"][name]
            assert crit["transition"] and (crit["omega_low"], crit["omega_high"]) == (lo, hi), name
            assert crit["omega_c"] == pytest.approx(math.sqrt(lo * hi))
            assert crit["log10_half_width"] == pytest.approx(0.5 * math.log10(hi / lo))
            assert crit["plate_edge_velocity_c"] == pytest.approx(math.sqrt(lo * hi) * R_EFF)
            assert crit["monotone"]
        assert group["peak_skewness_omega"] == lo and group["peak_f0_omega"] == lo
    pooled = est["pooled"]["criteria"]["skewness"]
    # the largest omega in the regime over both springs is 0.1; the smallest above it out of it 0.2
    assert (pooled["omega_low"], pooled["omega_high"]) == (0.1, 0.2) and not pooled["monotone"]
    assert est["paper"]["plate_edge_velocity_c"] == pytest.approx(0.0144, rel=0.01) == PAPER_EDGE_VELOCITY_C


def test_omega_c_says_when_there_is_no_transition():
    all_in = omega_c_estimate(_regime_rows(0.1, len(OMEGAS) - 1))["springs"][0]["criteria"]
    for crit in all_in.values():
        assert not crit["transition"] and crit["omega_c"] is None and crit["omega_low"] == 1.0
        assert "no transition" in crit["note"] and "all points in the regime" in crit["note"]
    none_in = omega_c_estimate(_regime_rows(0.1, -1))["pooled"]["criteria"]["f0"]
    assert not none_in["transition"] and none_in["omega_high"] == 0.01 and "no point in the regime" in none_in["note"]


def test_skewness_criterion_needs_both_the_interval_and_the_gaussian_limit():
    rows = _regime_rows(0.1, 4)
    rows[4].update(skewness=0.3, skewness_low=0.1)  # interval above 0 but under the Gaussian limit: out
    rows[2].update(skewness=None, skewness_low=None)  # undetermined
    crit = omega_c_estimate(rows)["pooled"]["criteria"]["skewness"]
    assert (crit["omega_low"], crit["omega_high"]) == (0.1, 0.2) and crit["n_undetermined"] == 1


# --- figures -------------------------------------------------------------------------------


def _png(path):
    assert path.exists() and path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fig2_with_missing_values(tmp_path):
    rows = _regime_rows(0.1, 3) + _regime_rows(0.5, 2)
    rows[1].update(mean_torque_low=None, mean_torque_high=None, skewness_low=None, lognormal_f0_low=None)
    rows.append({"omega": 0.3, "spring_constant": 0.1, "status": "failed"})
    rows.append({**_regime_rows(0.1, 0)[6], "plate_edge_velocity": None, "omega": 2.0, "skewness": None})
    _png(plot_fig2(rows, tmp_path / "fig2.png", omega_c=omega_c_estimate(rows)))
    _png(plot_fig2(rows[:3], tmp_path / "fig2b.png", title="three points"))


def _friction_points(rng):
    out = []
    for k, span in enumerate([(1e-3, 0.08), (0.02, 0.6)]):
        v = np.geomspace(*span, 120)
        f = friction_law(v, 0.63, 0.19, 0.043) + np.where(v > 0.1, 2.0 * v**1.9, 0.0)
        out.append({"dynamic_velocity": v, "dynamic_torque": f * rng.lognormal(0.0, 0.01, v.size), "label": f"run {k}"})
    return out


def test_friction_figure_with_and_without_fits(tmp_path):
    _png(plot_friction(_friction_points(np.random.default_rng(6)), tmp_path / "friction.png"))
    few = [{"dynamic_velocity": np.array([0.01, 0.02, np.nan]), "dynamic_torque": np.array([0.6, 0.61, 0.6])}]
    _png(plot_friction(few, tmp_path / "friction_few.png", omega_c=0.2))


def test_fig1_slow_and_fast(tmp_path):
    rng = np.random.default_rng(7)
    slow = {"reaction_torque": 0.2 + rng.lognormal(np.log(0.1), 0.6, 3000), "label": "omega 0.01 rad/s"}
    fast = {"reaction_torque": rng.normal(0.5, 0.03, 3000), "label": "omega 1 rad/s", "preferred": "gaussian"}
    _png(plot_fig1({**slow, "preferred": "lognormal"}, fast, tmp_path / "fig1.png"))
    _png(plot_fig1(slow, {"reaction_torque": [0.5], "label": "one sample"}, tmp_path / "fig1b.png"))


def test_mohr_coulomb_figure(tmp_path):
    rows = _mc_rows(np.random.default_rng(8), intercept=0.05)
    rows[2]["static_torque_mean"] = None
    _png(plot_mohr_coulomb(rows, mohr_coulomb(rows), tmp_path / "mc.png"))
    plain = _mc_rows(np.random.default_rng(8), with_interval=False)
    for r in plain:
        r["effective_radius"] = None
    _png(plot_mohr_coulomb(plain, mohr_coulomb(plain), tmp_path / "mc_plain.png"))


def test_decision_cost_counts_what_was_spent_and_what_is_still_needed():
    """An undecided point needs the fewer of the verdict's and the sign's missing effective
    samples at its own measuring cost per effective sample; a decided one needs nothing."""
    from couette_dem.studies.pooling import decision_cost

    row = {
        "core_seconds": 7200.0,
        "bed_core_seconds": 1800.0,
        "effective_sample_size": 40.0,
        "preferred": "undecided",
        "skew_sign": "undecided",
        "needed_effective_samples": 120.0,
        "sign_needed_effective_samples": 80.0,
    }
    cost = decision_cost(row)
    assert cost["core_hours"] == pytest.approx(2.5) and not cost["decided"]
    assert cost["core_hours_needed"] == pytest.approx(80.0 * 2.0 / 40.0)  # 2 measuring core-hours per 40
    for decided in ({"preferred": "reflected_lognormal"}, {"skew_sign": "negative"}):
        assert decision_cost(row | decided) == {"core_hours": 2.5, "decided": True, "core_hours_needed": None}
