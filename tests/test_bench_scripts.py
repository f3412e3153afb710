"""The arithmetic of the benchmarks that scripts/ drives: the stiffness bench's extrapolation
and its pooled static torques (:mod:`couette_dem.bench.stiffness`), the paper cell probe's
cluster prediction (:mod:`couette_dem.bench.paper_cell`), the walk's layers
(:mod:`couette_dem.bench.walk`) and the time to an answer's cost accounting
(:mod:`couette_dem.bench.time_to_answer`)."""

from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

from couette_dem.bench import paper_cell, walk
from couette_dem.bench import stiffness as bench
from couette_dem.bench import time_to_answer as tta
from couette_dem.runs.record import RunCost

ROOT = Path(__file__).resolve().parents[1]
PAPER_CELL = ROOT / "scripts" / "paper_cell.toml"


def test_the_stiffness_fit_is_least_squares_with_the_t_interval_of_the_mean_line():
    rng = np.random.default_rng(3)
    x = np.linspace(0.0, 1.0, 8)
    y = 2.0 - 0.5 * x + rng.normal(0.0, 0.05, x.size)
    fit = bench.fit_line(x, y, 1.5)
    ref = sps.linregress(x, y)
    assert fit["slope"] == pytest.approx(ref.slope)
    assert fit["value"] == pytest.approx(ref.intercept + ref.slope * 1.5)
    # the interval of the line at x0: t(0.975, n-2) x s sqrt(1/n + (x0 - mean)^2 / Sxx)
    resid = y - (ref.intercept + ref.slope * x)
    s = np.sqrt(resid @ resid / (x.size - 2))
    half = sps.t.ppf(0.975, x.size - 2) * s * np.sqrt(1 / x.size + (1.5 - x.mean()) ** 2 / ((x - x.mean()) ** 2).sum())
    assert fit["high"] - fit["value"] == pytest.approx(half)
    assert bench.fit_line(x[:2], y[:2], 1.0) is None


def _rows(e, seeds, f_s):
    return [{"youngs_modulus": e, "seed": s, "static_torque": list(v)} for s, v in zip(seeds, f_s)]


def test_the_pooled_static_torques_tell_a_shifted_law_from_the_same_one():
    rng = np.random.default_rng(7)
    soft = _rows(1e7, (1, 2), [rng.normal(0.05, 0.002, 40) for _ in range(2)])
    same = _rows(1e8, (1, 2), [rng.normal(0.05, 0.002, 40) for _ in range(2)])
    shifted = _rows(1e9, (1, 2), [rng.normal(0.053, 0.002, 40) for _ in range(2)])
    out = bench.static_torques(soft + same + shifted)
    assert set(out) == {"1e+07", "1e+08", "1e+09"}
    assert out["1e+07"]["n_slips"] == 80 and "against_softest" not in out["1e+07"]
    assert out["1e+08"]["against_softest"]["mean"] is True
    assert out["1e+09"]["against_softest"]["mean"] is False
    assert out["1e+09"]["against_softest"]["difference"]["mean"] == pytest.approx(0.003, abs=0.001)
    lo, hi = out["1e+09"]["intervals_95"]["mean"]
    assert lo < out["1e+09"]["mean"] < hi


def test_the_cluster_prediction_slows_with_the_busiest_ranks_load():
    main = {
        "ranks": 2,
        "atom_steps_per_s_per_core": 3.0e6,
        "full_scene": {"atom_steps": 3.0e6 * 3600.0 * 100.0},  # 100 core-hours at the probe's rate
    }
    split = paper_cell.cluster(main, PAPER_CELL)
    rows = {r["ranks"]: r for r in split["rows"]}
    assert rows[2]["efficiency"] == pytest.approx(1.0) and rows[2]["core_hours"] == pytest.approx(100.0)
    for r in split["rows"]:
        assert r["core_hours"] == pytest.approx(100.0 / r["efficiency"])
        assert r["wall_hours"] == pytest.approx(r["core_hours"] / r["ranks"])
    # the ring's empty core: past 8 ranks no grid is even, and the efficiency falls
    assert rows[32]["imbalance"] > 1.3 and rows[32]["efficiency"] < rows[8]["efficiency"] < 1.0
    assert split["stops_scaling_at"] == min(r["ranks"] for r in split["rows"] if r["efficiency"] < 0.5)


def test_the_walk_knows_the_layers_of_the_contract():
    table = walk.layers(ROOT / "pyproject.toml")
    assert table[0] == ["couette_dem.api", "couette_dem.cli"] and table[-1] == ["couette_dem.common"]
    assert walk.layer_of("couette_dem.bench.walk", table) == walk.layer_of("couette_dem.studies.sweep", table) == 1
    assert walk.layer_of("numpy", table) is None
    calls = [
        ("couette_dem.cli.pipeline", "couette_dem.runs.run", "run_scene"),
        ("couette_dem.runs.run", "couette_dem.engine.job", "run"),
        ("couette_dem.engine.job", "couette_dem.runs.run", "callback"),  # climbs back up
    ]
    out = walk.summary(calls, table)
    assert out["modules"] == ["couette_dem.runs.run", "couette_dem.engine.job"]
    assert out["entries"] == {"couette_dem.runs.run": 2, "couette_dem.engine.job": 1} and out["calls"] == 3
    assert out["climbs"] == [{"from": "couette_dem.engine.job", "to": "couette_dem.runs.run", "function": "callback"}]
    assert "1 climbing back up a layer" in walk.format_walk(out)


def test_the_time_to_answer_counts_each_run_and_its_bed_once():
    costs = [
        RunCost(100.0, 1, 100.0, 1e9, "bed_a", 40.0, 40.0, 4e8),
        RunCost(120.0, 1, 120.0, 1.2e9, "bed_b", 50.0, 50.0, 5e8),
    ]
    # the first made its bed (total - measuring > half the bed's time), the second found it in the store
    runs = [{"total_time": 150.0, "measure_time": 100.0}, {"total_time": 125.0, "measure_time": 120.0}]
    assert tta.python_seconds(runs, costs) == pytest.approx((150.0 - 100.0 - 40.0) + (125.0 - 120.0))
    entry = tta.cost_entry(RunCost(100.0, 2, 200.0, 1e9, "bed", 30.0, 60.0, 3e8))
    assert entry == {
        "wall_time": 100.0,
        "ranks": 2,
        "atom_steps": 1e9,
        "bed_wall_time": 30.0,
        "bed_atom_steps": 3e8,
        "core_seconds": 260.0,
    }


def test_the_shape_checks_count_each_cases_verdicts():
    from couette_dem.bench.shape_checks import ar1, format_rows, shape_checks

    x = ar1(20_000, 10.0, np.random.default_rng(0))
    assert abs(x.mean()) < 0.2 and x.std() == pytest.approx(1.0, abs=0.1)
    rows = shape_checks(2, 3000, [1.0], 0.5)
    assert [r["case"] for r in rows] == ["gaussian_tau1", "lognormal_sigma0.5", "reflected_lognormal_sigma0.5"]
    for r in rows:
        assert sum(r["verdicts"].values()) == sum(r["signs"].values()) == 2
    # a right (left) skew at ~300 effective samples is never taken for the other sign
    assert "negative" not in rows[1]["signs"] and "positive" not in rows[2]["signs"]
    assert rows[0]["ess_ratio_median"] == pytest.approx(1.0, abs=0.3)
    assert "gaussian_tau1" in format_rows(rows)
