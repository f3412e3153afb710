"""Seed ensembles: pooling slips, bootstrap intervals, refusals before any engine starts."""

import numpy as np
import pytest

from couette_dem import ensemble
from couette_dem.errors import ConfigError

from .scenes import TINY_BED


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


def test_pool_joins_runs_and_compare_reads_the_intervals():
    a = {"static_torque": np.array([1.0, 2.0, 3.0]), "analysed_s": 2.0, "n_slips": 3}
    b = {"static_torque": np.array([4.0, 5.0]), "analysed_s": 1.5, "n_slips": 2}
    p = ensemble.pool([a, b])
    assert p["n_slips"] == 5 and p["analysed_s"] == 3.5 and p["mean"] == 3.0
    assert p["std"] == pytest.approx(np.std([1, 2, 3, 4, 5], ddof=1))
    ref = {"mean": [2.5, 3.5], "std": [1.0, 1.2], "skewness": [-1.0, 1.0]}
    out = ensemble.compare(p, ref)
    assert out["mean"] and not out["std"] and out["skewness"] and not out["all"]
    assert ensemble.slips_per_core_hour(30, 1800.0) == 60.0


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
def test_an_ensemble_member_is_the_lone_serial_run_of_its_seed(tmp_path):
    """Two seeds side by side, one core each: each member's trace equals the same scene run
    alone on one rank (runs are deterministic), and the two seeds give different beds."""
    from couette_dem import config, storage
    from couette_dem.scenes import with_overrides
    from couette_dem.simulation import run_scene

    # a stiffer spring (period 0.1 s) gives the torque fits enough windows in the tiny bed's 0.3 s
    base = with_overrides(TINY_BED, drive__spring_constant=2.0)
    runs = ensemble.run_ensemble(base, [12345, 7], tmp_path / "ens", jobs=2, say=lambda s: None)
    assert [r["seed"] for r in runs] == [12345, 7]
    assert all(r["total_time"] >= r["measure_time"] > 0 for r in runs)
    lone = tmp_path / "lone"
    run_scene(config.scene_from_dict(base), lone, scene_text=config.dumps_toml(base), ranks=1,
              progress=False, plot=False)
    a, b = (storage.read_trace(r["folder"])["deflection"] for r in runs)
    alone = storage.read_trace(lone)["deflection"]
    np.testing.assert_allclose(a, alone, rtol=0, atol=1e-12 * np.abs(alone).max())
    assert np.abs(a - b).max() > 1e-3 * np.abs(a).max()
    members = [ensemble.slips(r["folder"]) for r in runs]
    assert ensemble.pool(members)["n_slips"] == sum(m["n_slips"] for m in members)
