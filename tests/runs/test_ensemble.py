"""Seed ensembles: pooling slips, bootstrap intervals, refusals before any engine starts."""

import numpy as np
import pytest

from couette_dem.common.errors import ConfigError
from couette_dem.runs import ensemble
from tests.scenes import TINY_BED


def test_bootstrap_interval_of_the_mean_has_the_normal_width():
    rng = np.random.default_rng(3)
    x = rng.normal(0.15, 0.005, 400)
    iv = ensemble.intervals(x, resamples=4000, seed=1)
    half = 1.96 * x.std(ddof=1) / np.sqrt(x.size)  # the normal-theory half width
    assert iv["mean"][0] < x.mean() < iv["mean"][1]
    assert (iv["mean"][1] - iv["mean"][0]) / 2 == pytest.approx(half, rel=0.1)
    # std's interval: relative half width ~1.96 / sqrt(2 (n - 1)) for a normal sample
    rel = (iv["std"][1] - iv["std"][0]) / 2 / x.std(ddof=1)
    assert rel == pytest.approx(1.96 / np.sqrt(2 * (x.size - 1)), rel=0.2)
    assert iv["skewness"][0] < 0 < iv["skewness"][1]


def test_pool_joins_runs():
    a = {"static_torque": np.array([1.0, 2.0, 3.0]), "analysed_s": 2.0, "n_slips": 3}
    b = {"static_torque": np.array([4.0, 5.0]), "analysed_s": 1.5, "n_slips": 2}
    p = ensemble.pool([a, b])
    assert p["n_slips"] == 5 and p["analysed_s"] == 3.5 and p["mean"] == 3.0
    assert p["std"] == pytest.approx(np.std([1, 2, 3, 4, 5], ddof=1))
    assert ensemble.slips_per_core_hour(30, 1800.0) == 60.0


def _f_s(rng, n, shift=0.0, spread=1.0):
    """Static torques like a slip sample's (N m): a shifted, mildly skewed log-normal (eq. 2)."""
    return 0.14 + shift + spread * 0.01 * rng.lognormal(0.0, 0.2, n)


def test_compare_flags_equal_laws_at_the_nominal_rate():
    """Two samples of the same law, many times over: a statistic is flagged as different about
    5 % of the time (95 % intervals of the difference), where asking whether one sample's
    estimate lies inside the other's own 95 % interval flags it ~17 % of the time."""
    rng = np.random.default_rng(2024)
    trials, n = 400, 50
    old = dict.fromkeys(ensemble.STATISTICS, 0)
    new = dict.fromkeys(ensemble.STATISTICS, 0)
    for i in range(trials):
        a, b = _f_s(rng, n), _f_s(rng, n)
        inside = ensemble.intervals(b, resamples=1000, seed=i)  # the rule this replaces
        est = ensemble.pool([{"static_torque": a, "analysed_s": 1.0}])
        out = ensemble.compare(a, b, resamples=1000, seed=i)
        for k in ensemble.STATISTICS:
            old[k] += not inside[k][0] <= est[k] <= inside[k][1]
            new[k] += not out[k]
    old_rate = {k: v / trials for k, v in old.items()}
    new_rate = {k: v / trials for k, v in new.items()}
    print("\nfalse flags, estimate in the other's interval:", old_rate, " difference interval:", new_rate)
    # binomial standard error ~0.011 at 5 % over 400 trials; over 1000 trials of this law the
    # difference interval flagged 5.0 % (mean), 6.6 % (std), 7.2 % (skewness): the percentile
    # bootstrap of a spread or a skewness is a little narrow at 50 slips
    assert all(r >= 0.12 for r in old_rate.values())
    assert all(r <= 0.08 for r in new_rate.values())


def test_compare_flags_a_real_shift_and_reports_the_difference():
    rng = np.random.default_rng(5)
    flagged = {"mean": 0, "std": 0}
    for i in range(40):
        ref = _f_s(rng, 50)
        flagged["mean"] += not ensemble.compare(_f_s(rng, 50, shift=0.002), ref, resamples=1000, seed=i)["mean"]
        flagged["std"] += not ensemble.compare(_f_s(rng, 50, spread=2.0), ref, resamples=1000, seed=i)["std"]
    # a mean shift of ~5 standard errors of the difference (f_s std ~0.002 N m), a std twice as large
    assert flagged["mean"] >= 38 and flagged["std"] >= 38
    a = {"static_torque": _f_s(rng, 60, shift=0.003)}
    b = {"static_torque": _f_s(rng, 60)}
    out = ensemble.compare(a, b)
    assert not out["mean"] and not out["all"]
    lo, hi = out["difference_intervals"]["mean"]
    assert 0 < lo < out["difference"]["mean"] < hi
    assert out["difference"]["mean"] == pytest.approx(a["static_torque"].mean() - b["static_torque"].mean())
    assert ensemble.compare(a, b) == out  # seeded
    with pytest.raises(ConfigError, match="at least 3 slips"):
        ensemble.compare(a, [0.1, 0.2])


def test_run_ensemble_refuses_before_any_engine_starts(tmp_path):
    with pytest.raises(ConfigError, match="seeds"):
        ensemble.run_ensemble(TINY_BED, [1, 1], tmp_path / "a")
    kept = tmp_path / "b"
    kept.mkdir()
    (kept / "old.txt").write_text("keep me")
    with pytest.raises(ConfigError, match="nothing on disk is overwritten"):
        ensemble.run_ensemble(TINY_BED, [1, 2], kept)
    assert (kept / "old.txt").read_text() == "keep me"
    bad = {**TINY_BED, "drive": {"omega": -1.0}}
    with pytest.raises(ConfigError, match="drive.omega"):
        ensemble.run_ensemble(bad, [1, 2], tmp_path / "c")
    assert not (tmp_path / "c").exists()


@pytest.mark.engine
@pytest.mark.cores(2)
def test_an_ensemble_member_is_the_lone_serial_run_of_its_seed(tmp_path):
    """Two seeds side by side, one core each: each member's trace equals the same scene run
    alone on one rank (runs are deterministic), and the two seeds give different beds."""
    from couette_dem.analysis import storage
    from couette_dem.runs.run import run_scene
    from couette_dem.scene import config
    from couette_dem.scene.library import with_overrides

    # a stiffer spring (period 0.1 s) gives the torque fits enough windows in the tiny bed's 0.3 s
    base = with_overrides(TINY_BED, drive__spring_constant=2.0)
    # seed 1's bed is the trunk bed of the branch test's sweep: prepared once for both
    runs = ensemble.run_ensemble(base, [12345, 1], tmp_path / "ens", jobs=2, say=lambda s: None)
    assert [r["seed"] for r in runs] == [12345, 1]
    assert all(r["total_time"] >= r["measure_time"] > 0 for r in runs)
    lone = tmp_path / "lone"
    run_scene(
        config.scene_from_dict(base), lone, scene_text=config.dumps_toml(base), ranks=1, progress=False, plot=False
    )
    a, b = (storage.read_trace(r["folder"])["deflection"] for r in runs)
    alone = storage.read_trace(lone)["deflection"]
    np.testing.assert_allclose(a, alone, rtol=0, atol=1e-12 * np.abs(alone).max())
    assert np.abs(a - b).max() > 1e-3 * np.abs(a).max()
    members = [ensemble.slips(r["folder"]) for r in runs]
    assert ensemble.pool(members)["n_slips"] == sum(m["n_slips"] for m in members)
