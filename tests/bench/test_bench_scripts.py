"""The benchmark scripts' own arithmetic: the stiffness bench's extrapolation and its pooled
static torques, and the paper cell probe's cluster prediction."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def _script(name):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_stiffness_fit_is_least_squares_with_the_t_interval_of_the_mean_line():
    bench = _script("bench_stiffness")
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
    bench = _script("bench_stiffness")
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
    probe = _script("paper_cell_probe")
    main = {
        "ranks": 2,
        "atom_steps_per_s_per_core": 3.0e6,
        "full_scene": {"atom_steps": 3.0e6 * 3600.0 * 100.0},  # 100 core-hours at the probe's rate
    }
    split = probe.cluster(main)
    rows = {r["ranks"]: r for r in split["rows"]}
    assert rows[2]["efficiency"] == pytest.approx(1.0) and rows[2]["core_hours"] == pytest.approx(100.0)
    for r in split["rows"]:
        assert r["core_hours"] == pytest.approx(100.0 / r["efficiency"])
        assert r["wall_hours"] == pytest.approx(r["core_hours"] / r["ranks"])
    # the ring's empty core: past 8 ranks no grid is even, and the efficiency falls
    assert rows[32]["imbalance"] > 1.3 and rows[32]["efficiency"] < rows[8]["efficiency"] < 1.0
    assert split["stops_scaling_at"] == min(r["ranks"] for r in split["rows"] if r["efficiency"] < 0.5)
