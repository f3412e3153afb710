"""Branched replicas: the kick's seeds, the decorrelation measurement against a model whose
correlation is known, and real branches of a tiny bed (continuing the trunk's state, differing
by their kicks, pooled in a sweep with one bed's cost)."""

import json
import math

import numpy as np
import pytest

from couette_dem.common.errors import ConfigError
from couette_dem.engine.branch import kick_block, prime_seeds
from couette_dem.runs.folder import RunFolder
from couette_dem.scene import config
from couette_dem.studies import pooling, time_since_start
from couette_dem.studies.branching import decorrelation
from couette_dem.studies.sweep import run_sweep
from couette_dem.studies.sweep_file import read_sweep_file
from tests import scenes


def _is_prime(n):
    return n > 1 and all(n % d for d in range(2, math.isqrt(n) + 1))


def test_kick_seeds_are_distinct_primes_above_the_engines_floor():
    seen = set()
    for seed in (1, 2, 3, 1000, 2**31 - 1):
        three = prime_seeds(seed)
        assert len(set(three)) == 3 and all(s > 10000 and _is_prime(s) for s in three)
        assert prime_seeds(seed) == three  # a function of the seed alone
        assert not seen & set(three)
        seen |= set(three)
    with pytest.raises(ValueError):
        prime_seeds(0)
    block = kick_block(1e-5, 7, 100)
    assert "velocity        grains set v_kick_x v_kick_y v_kick_z sum yes units box" in block
    assert all(str(s) in block for s in prime_seeds(7))


def _ar1(rng, n, phi=0.9):
    e = rng.standard_normal(n)
    x = np.empty(n)
    x[0] = e[0]
    for i in range(1, n):
        x[i] = phi * x[i - 1] + math.sqrt(1 - phi**2) * e[i]
    return x


def test_decorrelation_finds_when_a_known_correlation_falls_into_noise():
    """Branches x_i = c(t) s + sqrt(1 - c^2) e_i share the component s with weight c = exp(-t/T):
    their correlation is c^2 = exp(-2 t / T), which falls below the band b at t = T ln(1/b) / 2."""
    rng = np.random.default_rng(3)
    n, dt, decay = 30000, 1e-3, 2.0
    c = np.exp(-np.arange(n) * dt / decay)
    shared = _ar1(rng, n)
    found = []
    for _ in range(5):
        xs = [c * shared + np.sqrt(1 - c**2) * _ar1(rng, n) for _ in range(2)]
        d = decorrelation(xs, dt)
        assert d["decorrelated"]
        truth = decay * math.log(1 / d["band"]) / 2
        found.append((d["time"] - truth) / d["window_s"])
    # never early by more than a window's noise, late by at most two windows (its resolution)
    assert min(found) > -1.0 and max(found) < 2.0, found
    independent = decorrelation([_ar1(rng, n), _ar1(rng, n)], dt)
    assert independent["time"] == pytest.approx(independent["window_s"])  # the first window is inside
    same = _ar1(rng, n)
    assert not decorrelation([same, same.copy()], dt)["decorrelated"]


def test_branches_with_a_part_in_common_to_their_ends_never_decorrelate():
    """x_i = a s + sqrt(1 - a^2) e_i with a constant weight a: a correlation of a^2 = 0.36 to the
    end (as branches keep when the plate meets the cell's glued layers at one angle at one time);
    one last window that falls inside the band by chance shows nothing for good."""
    rng = np.random.default_rng(5)
    n, dt, a = 30000, 1e-3, 0.6
    shared = _ar1(rng, n)
    xs = [a * shared + math.sqrt(1 - a**2) * _ar1(rng, n) for _ in range(4)]
    d = decorrelation(xs, dt)
    assert not d["decorrelated"] and d["time"] is None
    assert d["late_correlation"] == pytest.approx(a**2, abs=3 * d["band"] / 2.58)
    # correlated to the start of the last window only: inside the band there alone
    last = d["window"] * ((n - d["window"]) // d["window"])
    ys = [x.copy() for x in xs]
    for y in ys:
        y[last:] = _ar1(rng, n - last)
    cut = decorrelation(ys, dt, window=d["window"])
    assert abs(cut["correlation"][-1]) <= cut["band"] < abs(cut["correlation"][-2])  # inside at the last alone
    assert not cut["decorrelated"]
    branches = [{"contact_torque": x, "dt": dt, "folder": f"/sweep/point/seed_{i + 2}"} for i, x in enumerate(xs)]
    with pytest.raises(pooling.UndecorrelatedBranches, match="independent replicas"):
        pooling.branch_skip(branches, "auto")


def test_a_bad_branch_table_is_refused(tmp_path):
    (tmp_path / "base.toml").write_text(config.dumps_toml(scenes.TINY_BED))
    for body, field in (
        ("[branch]\nperturbation = 0.5\n", "branch.perturbation"),
        ("[branch]\nskip = -1\n", "branch.skip"),
        ("[branch]\nkick = 1\n", "branch.kick"),
    ):
        path = tmp_path / "s.toml"
        path.write_text(f'base = "base.toml"\n[sweep]\n"run.seed" = [1, 2]\n{body}')
        with pytest.raises(ConfigError, match=field):
            read_sweep_file(path)


@pytest.mark.engine
def test_branches_continue_the_trunk_differ_by_their_kicks_and_pool_with_one_beds_cost(tmp_path):
    base = {k: dict(v) for k, v in scenes.TINY_BED.items()}
    base["run"] = {**base["run"], "measure_time": 0.8, "restart_interval": 0.2}
    (tmp_path / "base.toml").write_text(config.dumps_toml(base))
    path = tmp_path / "s.toml"
    path.write_text('base = "base.toml"\n[sweep]\n"run.seed" = [1, 2, 3]\n[branch]\nperturbation = 0.01\nskip = 0.1\n')
    # one job: the branches one after the other, on one core (two at once is the sweep tests' matter)
    rows = run_sweep(read_sweep_file(path), tmp_path / "out", jobs=1, bootstrap=20, plot=False)
    (row,) = rows
    assert row["status"] == "done", row["error"]
    assert row["replicas"] == 3 and row["branches"] == 2 and row["branch_skip_s"] == 0.1
    point = tmp_path / "out" / row["point"]
    trunk = RunFolder(point / "seed_1")
    step = trunk.restart_files()[-1][0]
    t_trace = trunk.trace()
    every = trunk.plan().sample_every
    branches = []
    for seed in (2, 3):
        folder = RunFolder(point / f"seed_{seed}")
        record = folder.record()
        origin = record.branch
        assert origin.trunk == str(trunk.path) and origin.seed == seed and origin.start_step == step
        assert record.bed.key == trunk.record().bed.key and record.cost().bed_key is None
        branches.append(folder.trace())
    assert row["beds"] == trunk.record().bed.key  # the one bed the point measured on
    # one sample after the branch point, a branch is where the trunk was (the kick is 1 % of the
    # plate-edge speed): its plate angle agrees with the trunk's to a small part of one sample's turn
    k = (step - trunk.plan().measure_start_step) // every  # the trunk's sample at step + every
    turn = abs(t_trace["theta"][k] - t_trace["theta"][k - 1])
    for tr in branches:
        assert abs(tr["theta"][0] - t_trace["theta"][k]) < 0.05 * turn
    # the two kicks differ, and chaos makes the branches' torques differ by the end
    a, b = (tr["contact_torque"] for tr in branches)
    assert not np.array_equal(a, b)
    assert abs(a[-20:] - b[-20:]).mean() > 10 * abs(a[:2] - b[:2]).mean()
    # pooled: one bed's preparation, not three; every replica's samples counted
    reps = [json.loads((point / f"seed_{s}" / "analysis.json").read_text()) for s in (1, 2, 3)]
    assert row["bed_core_seconds"] > 0
    stages = trunk.record().bed.report
    cpu = stages["settle"]["cpu_time_s"] + stages["preshear"]["cpu_time_s"]  # the engines' CPU time, one rank
    assert row["bed_core_seconds"] == pytest.approx(cpu)
    assert 0 < cpu <= 1.05 * (stages["settle"]["wall_time_s"] + stages["preshear"]["wall_time_s"]) + 0.5
    assert row["bed_core_seconds"] == trunk.record().cost().bed_core_seconds
    assert row["n_samples"] <= sum(r["n_fit"] for r in reps)
    # read by the time since each run started: the trunk apart from its two branches, on one bed
    win = time_since_start.windows([point], 0.2, bootstrap=20)
    assert win["runs"] == 3 and win["beds"] == 1 and win["points"] == [f"out/{row['point']}"]
    first = win["windows"][0]
    assert first["branches"]["runs"] == 2 and first["independent"]["runs"] == 1
    whole = pooling.replica(trunk.path, skip=0.0)["torque"].size  # the trunk from its first sample
    assert 0.5 * whole < sum(w["independent"]["samples"] for w in win["windows"]) <= whole
