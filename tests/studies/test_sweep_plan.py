"""The planned cost of a sweep (``sweep --plan``): replicas, beds counted once, simulated
seconds, core-hours from the cost model with its range, the wall time on an allocation, the
worst and expected cases of run-until-decided; and the plan against measured sweeps (their
tables under tests/data/plan_check). No engine runs: the engine is pointed at a missing file."""

import json
import re
from pathlib import Path

import pytest

from couette_dem.beds.store import bed_key
from couette_dem.cli import main
from couette_dem.common.errors import ConfigError
from couette_dem.engine.resources import cost_range, predict
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan
from couette_dem.studies import sweep
from couette_dem.studies.allocation import allocation
from couette_dem.studies.plan_check import check_study
from couette_dem.studies.sweep_file import read_sweep_file
from couette_dem.studies.sweep_plan import plan_sweep
from tests import scenes

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).parents[1] / "data" / "plan_check"
RATES = {1: 2.0e6, 2: 3.6e6}
#: kept runs whose spread is 1.6e6 .. 2.5e6 about the 2.0e6 median
RUNS = {1: [1.6e6, 2.0e6, 2.5e6]}
BASE = {k: dict(v) for k, v in scenes.TINY_BED.items()}
BASE["numerics"] = {**BASE.get("numerics", {}), "ranks": 1}


@pytest.fixture(autouse=True)
def no_engine(monkeypatch, tmp_path):
    """Any engine start would fail: the plan must need none."""
    monkeypatch.setenv("COUETTE_DEM_LIGGGHTS", str(tmp_path / "no-liggghts"))
    monkeypatch.setenv("COUETTE_DEM_BEDS", str(tmp_path / "beds"))


def _sweep(tmp_path, body, name="sweep.toml"):
    (tmp_path / "base.toml").write_text(config.dumps_toml(BASE))
    path = tmp_path / name
    path.write_text('base = "base.toml"\n' + body)
    return path


def _plan(path, **kw):
    return plan_sweep(read_sweep_file(path), rates=RATES, runs=RUNS, **kw).as_dict()


def test_beds_are_counted_once_and_branches_measure_only(tmp_path):
    body = '[sweep]\n"drive.omega" = [0.1, 0.2]\n"plate.mass" = [0.3, 0.35]\n"run.seed" = [1, 2]\n'
    plan = _plan(_sweep(tmp_path, body + "[branch]\nskip = 0.0\n"))
    total = plan["total"]
    # two omegas share a bed (the drive is not part of it), two masses do not: 2 beds, 4 trunks, 4 branches
    assert (total["replicas"], total["branches"], total["beds"], total["beds_shared"]) == (8, 4, 2, 2)
    scene = config.scene_from_dict(read_sweep_file(tmp_path / "sweep.toml").points[0].scene_for(1))
    plan0 = make_plan(scene)
    cost = predict(plan0, rates=RATES)
    run = scene.run
    assert total["simulated_measure_s"] == pytest.approx(
        4 * (run.spinup_time + run.measure_time) + 4 * run.measure_time
    )
    assert total["simulated_bed_s"] == pytest.approx(2 * (run.settle_time + run.lay_time))
    first = plan["points"][0]
    branch = cost["measure"] * plan0.steps["measure"] / plan0.measure_run_steps
    assert first["replica_core_hours"]["first"] * 3600 == pytest.approx(cost["measure"])
    assert first["replica_core_hours"]["later"] * 3600 == pytest.approx(branch)
    assert first["predicted_bed_core_hours"] * 3600 == pytest.approx(cost["bed"])
    assert plan["points"][2]["beds"] == 0 and plan["points"][2]["beds_shared"] == 1  # omega 0.2 reuses 0.1's bed
    low, high = total["predicted_core_hours_range"]
    assert low == pytest.approx(total["predicted_core_hours"] * 2.0 / 2.5)
    assert high == pytest.approx(total["predicted_core_hours"] * 2.0 / 1.6)
    # independent replicas each get a bed of their own and spin up
    plain = _plan(_sweep(tmp_path, body, "plain.toml"))["total"]
    assert (plain["beds"], plain["branches"]) == (4, 0) and plain["predicted_core_hours"] > total[
        "predicted_core_hours"
    ]


def test_a_bed_in_the_store_is_reused_and_costs_nothing(tmp_path):
    path = _sweep(tmp_path, '[sweep]\n"drive.omega" = [0.1, 0.2]\n')
    before = _plan(path, beds=tmp_path / "store")["total"]
    key = bed_key(make_plan(config.scene_from_dict(read_sweep_file(path).points[0].scene_for(1))))
    folder = tmp_path / "store" / key
    folder.mkdir(parents=True)
    (folder / "bed.json").write_text(json.dumps({"key": key, "step": 1, "plate_angle": 0.0, "report": {}}))
    (folder / "bed.restart").write_text("")
    after = _plan(path, beds=tmp_path / "store")["total"]
    assert (before["beds"], before["beds_reused"], after["beds"], after["beds_reused"]) == (1, 0, 0, 1)
    assert after["predicted_bed_core_hours"] == 0 and after["simulated_bed_s"] == 0
    assert after["predicted_core_hours"] == pytest.approx(before["predicted_measure_core_hours"])


def test_until_worst_case_binds_on_max_replicas_or_the_budget_and_expected_is_listed(tmp_path):
    body = '[sweep]\n"drive.omega" = [0.1, 0.2]\n[branch]\nskip = 0.0\n[until]\ntarget = "skew_sign"\n'
    loose = _plan(_sweep(tmp_path, body + "budget_core_seconds = 1e6\nmax_replicas = 5\n"))
    point = loose["points"][0]
    assert (point["worst_case"]["replicas"], point["worst_case"]["binds"]) == (5, "max_replicas")
    assert point["expected_case"]["replicas"] == 1 and point["decision"]["replicas"] >= 1
    assert loose["total"]["predicted_core_hours"] == loose["total"]["worst_case"]["predicted_core_hours"]
    # a budget of 2.5 trunks' core-seconds: the trunk (c1) and one branch (c2 < c1) fit, a third
    # is added only while spent + mean <= budget: c1 + c2 + (c1 + c2) / 2 > 2.5 c1
    c1 = point["replica_core_hours"]["first"] * 3600
    tight = _plan(_sweep(tmp_path, body + f"budget_core_seconds = {2.5 * c1}\nmax_replicas = 50\n", "t.toml"))
    worst = tight["points"][0]["worst_case"]
    assert (worst["replicas"], worst["binds"]) == (2, "budget_core_seconds")
    simulated = _plan(_sweep(tmp_path, body + "budget_simulated_seconds = 1.0\nmax_replicas = 50\n", "s.toml"))
    run = config.scene_from_dict(BASE).run
    n = simulated["points"][0]["worst_case"]["replicas"]
    assert run.spinup_time + n * run.measure_time <= 1.0 < run.spinup_time + (n + 1) * run.measure_time


def test_the_wall_time_follows_the_allocation(tmp_path):
    path = _sweep(tmp_path, '[sweep]\n"plate.mass" = [0.3, 0.32, 0.34, 0.36]\n')
    one = _plan(path)["total"]
    four = _plan(path, allocation_=allocation(cores=4, spec=read_sweep_file(path)))["total"]
    two = _plan(path, allocation_=allocation(jobs=1, ranks=1, replicas_per_job=2))["total"]
    assert one["wall_time_h"] == pytest.approx(one["predicted_core_hours"])  # one replica at a time, one rank
    assert four["wall_time_h"] < two["wall_time_h"] < one["wall_time_h"]
    assert four["wall_time_h"] == pytest.approx(max(p["wall_time_h"] for p in _plan(path)["points"]))
    with pytest.raises(ConfigError, match="--cores"):
        allocation(cores=4, jobs=2)
    with pytest.raises(ConfigError, match="--cores"):
        allocation(cores=1, ranks=2)


def test_the_cost_range_comes_from_the_kept_runs_or_the_uncalibrated_factor():
    spread = cost_range(1, RATES, "calibrated (x)", RUNS)
    assert (spread["low"], spread["high"]) == pytest.approx((2.0 / 2.5, 2.0 / 1.6))
    assert cost_range(1, RATES, "calibrated (x)", {1: [2e6]})["high"] == 4.0  # too few runs for a spread
    assert cost_range(2, RATES, "uncalibrated (defaults of another machine)", RUNS)["low"] == 0.25


def test_sweep_plan_cli_json_and_its_refusals(tmp_path, capsys):
    path = _sweep(tmp_path, '[sweep]\n"drive.omega" = [0.1]\n"run.seed" = [1, 2]\n')
    assert main(["sweep", str(path), "--plan", "--json", "--jobs", "2", "--np", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["allocation"]["slots"] == 2 and out["total"]["replicas"] == 2
    assert {"predicted_core_hours", "predicted_core_hours_range", "beds", "simulated_s", "wall_time_h"} <= set(
        out["total"]
    )
    assert main(["sweep", str(path), "--plan"]) == 0
    assert "wall time" in capsys.readouterr().out
    bad = _sweep(tmp_path, '[sweep]\n"drive.omegaa" = [0.1]\n', "bad.toml")
    for argv in (["sweep", str(bad), "--plan"], ["sweep", str(bad), "--out", str(tmp_path / "o")]):
        assert main(argv) == 2
        assert "'drive.omegaa'" in capsys.readouterr().err
    assert main(["sweep", str(path), "--cores", "2", "--out", str(tmp_path / "o")]) == 2
    assert "--cores" in capsys.readouterr().err
    assert main(["sweep", str(path)]) == 2  # no --out, no --plan
    assert "--out" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_plan_of_measured_sweeps():
    calibration = DATA / "calibration.json"
    tiny = check_study(DATA / "tiny", ROOT)  # planned with the calibration it had, then run
    assert tiny["compared"] == "measuring runs and beds"
    assert tiny["ratio"] == pytest.approx(1.0, abs=0.3)
    fig2 = check_study(DATA / "fig2", ROOT, calibration)  # an until-study, measured mid-sweep
    assert fig2["between_expected_and_worst"]
    assert fig2["expected_core_hours"] < fig2["measured"]["core_hours"] < fig2["worst_core_hours"]
    rows = json.loads((DATA / "fig2" / "sweep.json").read_text())["points"]
    assert len({r["bed_core_seconds"] for r in rows}) == 2  # one bed per spring, as planned
    mohr = check_study(DATA / "mohr_coulomb", ROOT, calibration)  # as run: the older 1 mm rim clearance
    assert mohr["compared"] == "measuring runs (the table has no bed costs)"
    assert mohr["measured"]["replicas"] == 8 and mohr["measured"]["branches"] == 0  # an older table: no column
    assert mohr["like_for_like_core_hours"] == pytest.approx(mohr["predicted_core_hours"])


def test_the_base_of_a_one_at_a_time_sweep_has_its_own_budget(tmp_path):
    """[until.base]: the base point's own max_replicas and budget (its other keys as [until]'s),
    in the plan and in the point states the sweep runs; refused elsewhere, or with a bad key."""
    body = (
        'mode = "one_at_a_time"\n[sweep]\n"drive.omega" = [0.2, 0.3]\n[branch]\nskip = 0.0\n'
        '[until]\ntarget = "skew_sign"\nbudget_core_seconds = 1e6\nmax_replicas = 5\n'
    )
    spec = read_sweep_file(_sweep(tmp_path, body + "[until.base]\nmax_replicas = 20\n"))
    base = spec.until_of("base")
    assert (base.max_replicas, base.budget_core_seconds, base.target, base.base) == (20, 1e6, "skew_sign", None)
    assert spec.until_of("omega0.3") is spec.until and spec.until.max_replicas == 5
    assert json.loads(json.dumps(spec.as_dict()))["until"]["base"]["max_replicas"] == 20  # sweep_spec.json keeps it
    rows = {p["point"]: p for p in plan_sweep(spec, rates=RATES, runs=RUNS).as_dict()["points"]}
    assert rows["base"]["worst_case"]["replicas"] == 20 and rows["omega0.3"]["worst_case"]["replicas"] == 5
    states = {s.name: s for s in sweep._states(spec, tmp_path / "out", resume=False)}  # what the sweep runs by
    assert states["base"].until is base and states["omega0.3"].until is spec.until
    for extra, field, allowed in (
        ("[until.base]\ntarget = 'shape'\n", "until.base.target", "unknown key"),
        ("[until.base]\nmax_replicas = 0\n", "until.base.max_replicas", "an integer in [1, 1000]"),
        ("[until.base]\nbudget_core_seconds = -1.0\n", "until.base.budget_core_seconds", "a number > 0"),
    ):
        with pytest.raises(ConfigError, match=re.escape(allowed)) as err:
            read_sweep_file(_sweep(tmp_path, body + extra, "bad.toml"))
        assert err.value.field.endswith(field)
    grid = body.replace('mode = "one_at_a_time"\n', "")
    with pytest.raises(ConfigError, match="only in a 'one_at_a_time' sweep") as err:
        read_sweep_file(_sweep(tmp_path, grid + "[until.base]\nmax_replicas = 20\n", "grid.toml"))
    assert err.value.field.endswith("until.base")
