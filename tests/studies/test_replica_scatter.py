"""A point's replicas against their own bootstrap errors: honest errors give an inflation near 1,
and the bootstrap of a sample skewness falls short on a skewed law, as the module says."""

import json

import numpy as np
import pytest

from couette_dem.common import files
from couette_dem.studies import pooling, replica_scatter
from couette_dem.studies.replica_scatter import calibration, point_scatter, replica_skewness


def _rep(x, tau=1.0):
    return {"torque": np.asarray(x, dtype=float), "tau": tau}


def _shortfall(rng, n, trials=200):
    values, variances = [], []
    for _ in range(trials):
        y, s = replica_skewness(_rep(rng.gamma(2.0, 1.0, n)), 200, int(rng.integers(2**31)))
        values.append(y)
        variances.append(s * s)
    return np.var(values, ddof=1) / np.mean(variances)


def test_the_bootstrap_of_a_sample_skewness_falls_short_on_a_skewed_law_and_less_so_on_long_samples():
    rng = np.random.default_rng(2)
    short, long = _shortfall(rng, 100), _shortfall(rng, 2000)
    assert short > 1.3  # the module's 1.6x at n = 100
    assert 0.8 < long < 1.3 and long < short


def test_replicas_of_a_symmetric_law_scatter_as_their_errors_say():
    rng = np.random.default_rng(4)
    q = df = 0.0
    for _ in range(100):
        s = point_scatter([_rep(rng.normal(size=400)) for _ in range(4)], bootstrap=200, seed=1)
        q, df = q + s["q"], df + s["k"] - 1
    assert 0.8 < q / df < 1.25


def test_replicas_that_differ_beyond_their_errors_show_an_inflation():
    rng = np.random.default_rng(5)
    reps = [_rep(rng.normal(size=400) + shape * rng.exponential(size=400)) for shape in (0.0, 2.0, 0.0, 2.0)]
    s = point_scatter(reps, bootstrap=200, seed=1)
    assert s["q"] / (s["k"] - 1) > 5 and s["p_value"] < 1e-3
    assert point_scatter(reps[:1]) is None and replica_skewness(_rep(np.ones(5))) is None


def test_calibration_sums_the_points_of_sweep_folders_and_leaves_out_undecorrelated_ones(tmp_path, monkeypatch):
    rng = np.random.default_rng(6)
    study = tmp_path / "study"
    folders = {"a": 3, "b": 5, "c": 1, "d": 2}  # finished replicas per point
    for name in folders:
        (study / name).mkdir(parents=True)
    (study / files.SWEEP_SPEC).write_text(json.dumps({"branch": None}))

    def finished(point):
        return [(i + 1, point / f"seed_{i + 1}") for i in range(folders[point.name])]

    def replica(path):
        if path.parent.name == "d":
            raise pooling.UndecorrelatedBranches("they keep a part in common")
        return _rep(rng.normal(size=300))

    monkeypatch.setattr(replica_scatter.pooling, "finished_replicas", finished)
    monkeypatch.setattr(replica_scatter.pooling, "replica", replica)
    out = calibration([study], bootstrap=100)
    assert [p["point"] for p in out["points"]] == ["a", "b"] and out["df"] == 2 + 4
    assert out["q"] == pytest.approx(sum(p["q"] for p in out["points"]))
    assert out["inflation"] == pytest.approx(out["q"] / 6)
    assert out["inflation_low"] < out["inflation"] < out["inflation_high"]
    assert [x["point"] for x in out["left_out"]] == ["d"]
