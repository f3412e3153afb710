"""What a sweep point runs next, on synthetic replicas of known law: a point that reaches its
target stops early, one that cannot says so within its budget; branches wait for their trunk;
pooling sums the replicas' effective samples; replicas that are one run are refused."""

import numpy as np
import pytest

from couette_dem.analysis.torque import slip_records
from couette_dem.common.errors import CouetteError
from couette_dem.runs.record import RunCost
from couette_dem.studies import pooling
from couette_dem.studies.points import PointState
from couette_dem.studies.replica_tables import Branch, Until
from couette_dem.studies.spec import expand
from tests import scenes

BASE = {k: dict(v) for k, v in scenes.CALIBRATION.items()}
BASE["run"]["measure_time"] = 4.0
BASE["run"]["spinup_time"] = 1.0


def _slips(f_s):
    """Slip records whose onsets are ``f_s`` over arrests at 0.8 of them (N m)."""
    f_s = np.asarray(f_s, dtype=float)
    columns = {k: np.zeros(f_s.size) for k in slip_records.SLIP_COLUMNS}
    columns.update(onset_torque=f_s, arrest_torque=0.8 * f_s, drop=0.2 * f_s)
    return slip_records.records_from_columns(columns)


def _replica(seed, torque, *, f_s=(), tau=1.0, branch=None, bed=None, wall=100.0):
    return {
        "slip_records": _slips(f_s),
        "folder": f"/x/seed_{seed}",
        "seed": seed,
        "bed": bed if bed is not None else f"bed{seed}",
        "branch": branch,
        "torque": np.asarray(torque, dtype=float),
        "tau": tau,
        "static_torque": np.asarray(f_s, dtype=float),
        "dynamic_torque": np.empty(0),
        "dynamic_velocity": np.empty(0),
        "contact_torque": np.asarray(torque, dtype=float),
        "dt": 1e-3,
        "skipped_s": 0.0,
        "analysed_s": 4.0,
        "wall_time_s": wall,
        "bed_core_seconds": 50.0,
        "ranks": 1,
        "cost": RunCost(wall, 1, wall, 1e4 * wall, None if branch else (bed or f"bed{seed}"), 50.0, 50.0),
        "omega": 0.05,
        "spring_constant": 0.5,
        "plate_mass": 1.0,
        "radii": (0.03, 0.05),
        "work_rate": 1e8 + seed,
    }


def _state(until=None, branch=None, seeds=(1,)):
    spec = expand(BASE, {"run.seed": list(seeds)}, until=until, branch=branch)
    point = spec.points[0]
    return PointState(point.name, spec.points[0].name, list(point.seeds), until, branch, point.scene_for)


def test_a_point_that_reaches_its_target_stops_early():
    rng = np.random.default_rng(0)
    state = _state(Until(target="shape", budget_simulated_seconds=50.0, max_replicas=10))
    assert state.decide(0, 0) == [1]  # the listed seed first
    state.queued.clear()
    state.finished[1] = _replica(1, 1.0 + 0.01 * rng.standard_normal(4000))  # Gaussian, decided
    assert state.decide(0, 0) == []
    assert state.stop_reason == "target reached" and state.row["preferred"] == "gaussian"


def test_a_point_that_cannot_reach_its_target_says_so_within_its_budget():
    rng = np.random.default_rng(1)
    # 10 simulated s: two replicas of 4 s measured + 1 s spin-up each
    state = _state(Until(target="shape", budget_simulated_seconds=10.0, max_replicas=10))
    state.decide(0, 0)
    state.queued.clear()
    # 12 values of no skew: too few to call them Gaussian, and no skewed law fits them
    undecided = lambda: 1.0 + 0.01 * rng.permutation(np.linspace(-1.0, 1.0, 12))  # noqa: E731
    state.finished[1] = _replica(1, undecided())
    assert state.decide(0, 0) == [2] and state.stop_reason is None  # a second replica fits
    state.finished[2] = _replica(2, undecided())
    assert state.decide(0, 0) == []
    assert state.stop_reason == "budget spent, target (shape) not reached"
    assert state.row["preferred"] == "undecided" and state.row["replicas"] == 2


def test_an_f_s_target_and_a_core_second_budget():
    rng = np.random.default_rng(2)
    until = Until(target="f_s", f_s_relative_half_width=0.01, budget_core_seconds=250.0)
    state = _state(until)
    state.decide(200, 0)
    state.queued.clear()
    state.finished[1] = _replica(1, 1 + 0.01 * rng.standard_normal(500), f_s=1 + 0.2 * rng.standard_normal(8))
    assert state.decide(200, 0) == [2]  # 100 core-s spent, 100 more expected: within 250
    state.finished[2] = _replica(2, 1 + 0.01 * rng.standard_normal(500), f_s=1 + 0.2 * rng.standard_normal(8))
    assert state.decide(200, 0) == []  # a third would bring 300 > 250
    assert state.stop_reason.startswith("budget spent") and pooling.relative_half_width(state.row) > 0.01
    # both replicas' slips pooled: arrests at 0.8 of the onsets spread 0.8 as much, a ratio of 1.25
    row = state.row
    assert row["core_seconds"] == pytest.approx(200.0) and row["atom_steps"] == pytest.approx(2e6)  # summed
    assert row["atom_steps_per_simulated_s"] == pytest.approx(1e8 + 1.5)  # the replicas' mean
    assert row["n_slips"] == 16 and row["spread_ratio"] == pytest.approx(1.25)
    assert row["spread_ratio_low"] <= 1.25 <= row["spread_ratio_high"] and row["skew_expected"].startswith("right")
    assert row["arrest_torque_mean"] == pytest.approx(0.8 * row["static_torque_mean"])
    wide = _state(Until(target="f_s", f_s_relative_half_width=0.5, budget_core_seconds=1e6))
    wide.decide(200, 0)
    wide.finished[1] = _replica(1, 1 + 0.01 * rng.standard_normal(500), f_s=1 + 0.05 * rng.standard_normal(30))
    wide.queued.clear()
    assert wide.decide(200, 0) == [] and wide.stop_reason == "target reached"


def test_branches_wait_for_their_trunk_and_a_failed_trunk_fails_the_point():
    state = _state(branch=Branch(), seeds=(1, 2, 3))
    assert state.decide(0, 0) == [1]
    state.queued.clear()
    state.running.add(1)
    assert state.decide(0, 0) == []
    state.running.clear()
    state.failed[1] = "EngineError: boom"
    assert state.decide(0, 0) == [] and state.stop_reason == "trunk failed"
    ok = _state(branch=Branch(skip=0.0), seeds=(1, 2, 3))
    ok.decide(0, 0)
    ok.queued.clear()
    ok.finished[1] = _replica(1, np.linspace(1, 2, 100))
    assert ok.decide(0, 0) == [2, 3] and ok.is_branch(2) and not ok.is_branch(1)


def test_a_point_whose_branches_keep_a_common_part_stops_and_says_why():
    """Branches that never decorrelate (a shared part to their ends) stop the point: more of them
    could not help, and its row says to run independent replicas."""
    rng = np.random.default_rng(4)
    state = _state(Until(target="shape", max_replicas=8), Branch(), seeds=(1, 2, 3))
    state.decide(0, 0)
    state.queued.clear()
    shared = rng.standard_normal(4000)
    trunk = 1.0 + 0.01 * rng.standard_normal(4000)
    state.finished[1] = _replica(1, trunk)
    for seed in (2, 3):  # the branches: one common part and a little noise of their own
        torque = 1.0 + 0.01 * (shared + 0.3 * rng.standard_normal(4000))
        state.finished[seed] = _replica(seed, torque, branch={"trunk": "/x/seed_1"})
    assert state.decide(0, 0) == []
    assert state.stop_reason == "branches did not decorrelate: run the point with independent replicas"
    assert "independent replicas" in state.row["error"]


def test_pooling_sums_effective_samples_and_refuses_one_run_twice():
    rng = np.random.default_rng(4)
    a = _replica(1, 1 + 0.01 * rng.standard_normal(400), tau=4.0)
    b = _replica(2, 1 + 0.01 * rng.standard_normal(600), tau=2.0)
    row = pooling.pool([a, b], bootstrap=0)
    # n_eff = 400/4 + 600/2 = 400 of 1000 samples: the decision sees tau = 2.5
    assert row["n_samples"] == 1000
    assert row["effective_sample_size"] == pytest.approx(400.0, rel=1e-9)
    assert row["bed_core_seconds"] == 100.0 and row["replicas"] == 2
    with pytest.raises(CouetteError, match="same prepared bed"):
        pooling.pool([a, _replica(3, b["torque"] + 0.1, bed="bed1")])
    with pytest.raises(CouetteError, match="identical"):
        pooling.pool([a, {**a, "folder": "/x/other", "bed": "other"}])
    # a trunk and its branch share a bed on purpose; the bed is paid once
    branch = _replica(5, b["torque"], bed="bed1", branch={"seed": 5})
    assert pooling.pool([a, branch], bootstrap=0)["bed_core_seconds"] == 50.0


def test_the_sweep_runs_next_the_point_furthest_from_its_budget():
    """A base with four times a value's budget runs until it has spent the same fraction of its
    own; a running replica counts at its point's mean cost; a point without a core budget keeps
    the queue's order."""
    from couette_dem.studies.points import least_spent

    def next_in(queue):
        return least_spent([state.budget_spent() for state, _ in queue])

    base = _state(Until(target="skew_sign", budget_core_seconds=4000.0, max_replicas=32))
    value = _state(Until(target="skew_sign", budget_core_seconds=1000.0, max_replicas=32))
    value.finished[1] = _replica(1, np.ones(10), wall=100.0)  # 10 % of its budget
    base.finished[1] = _replica(1, np.ones(10), wall=100.0)  # 2.5 %
    assert value.budget_spent() == pytest.approx(0.1) and base.budget_spent() == pytest.approx(0.025)
    assert next_in([(value, 2), (base, 2)]) == 1
    base.finished.update({s: _replica(s, np.ones(10), wall=100.0) for s in (2, 3)})
    base.running.add(4)  # 300 spent and about 100 running: equal to the value's 10 %, which came first
    assert base.budget_spent() == pytest.approx(0.1) and next_in([(value, 2), (base, 5)]) == 0
    base.running.add(5)
    assert next_in([(base, 6), (value, 2)]) == 1
    listed = _state()
    assert listed.budget_spent() is None and next_in([(value, 2), (listed, 1), (base, 6)]) == 0
