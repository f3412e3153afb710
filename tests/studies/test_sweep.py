"""Sweeps: sweep files over dotted keys (no engine), and real sweeps of grainless scenes
(seconds each) whose every point is checked against the analytic torsional oscillator; local
processes against a Dask LocalCluster; a sweep killed and resumed."""

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from couette_dem.analysis import storage
from couette_dem.analysis.torque import checks
from couette_dem.cli import main
from couette_dem.common.errors import ConfigError, OutputExistsError
from couette_dem.runs.folder import RunFolder
from couette_dem.scene import config
from couette_dem.studies.spec import expand, point_name
from couette_dem.studies.sweep import run_sweep
from couette_dem.studies.sweep_file import grid, read_sweep_file
from tests import scenes

BASE = {k: dict(v) for k, v in scenes.CALIBRATION.items()}
BASE["run"]["measure_time"] = 0.8
OMEGAS = [0.05, 0.1]
KAPPAS = [0.15, 0.6]


def _name(omega, kappa):
    return point_name({"drive.omega": omega, "drive.spring_constant": kappa})


def _replica(out, omega, kappa, seed=1):
    return out / _name(omega, kappa) / f"seed_{seed}"


def _write_sweep(tmp_path, body, base=BASE, name="sweep.toml"):
    (tmp_path / "scenes").mkdir(exist_ok=True)
    (tmp_path / "scenes" / "base.toml").write_text(config.dumps_toml(base))
    path = tmp_path / name
    path.write_text('base = "scenes/base.toml"\n' + body)
    return path


# ---------------------------------------------------------------- sweep files, no engine
def test_a_sweep_file_crosses_dotted_keys_and_groups_seeds_into_replicas(tmp_path):
    path = _write_sweep(
        tmp_path,
        '[sweep]\n"drive.omega" = [0.05, 0.1]\nplate.mass = [0.3, 0.35]\n"run.seed" = [3, 4]\n',
    )
    spec = read_sweep_file(path)
    assert spec.mode == "grid" and spec.swept_keys == ["drive.omega", "plate.mass"]
    assert [p.values for p in spec.points] == [
        {"drive.omega": w, "plate.mass": m} for w in (0.05, 0.1) for m in (0.3, 0.35)
    ]
    assert all(p.seeds == [3, 4] for p in spec.points)
    point = spec.points[1]
    assert point.name == "omega0.05_mass0.35"
    assert point.scenes[4]["plate"]["mass"] == 0.35 and point.scenes[4]["run"]["seed"] == 4
    assert point.scenes[4]["drive"]["omega"] == 0.05
    assert point.scene_for(9)["run"]["seed"] == 9 and point.scene_for(9)["plate"]["mass"] == 0.35


def test_zip_mode_pairs_values_and_a_repeated_combination_is_two_replicas(tmp_path):
    path = _write_sweep(tmp_path, 'mode = "zip"\n[sweep]\n"drive.omega" = [0.05, 0.05, 0.1]\n"run.seed" = [1, 2, 1]\n')
    spec = read_sweep_file(path)
    assert [(p.values["drive.omega"], p.seeds) for p in spec.points] == [(0.05, [1, 2]), (0.1, [1])]
    with pytest.raises(ConfigError, match="same number of values"):
        expand(BASE, {"drive.omega": [0.05, 0.1], "run.seed": [1]}, "zip")
    with pytest.raises(ConfigError, match="distinct seeds"):
        expand(BASE, {"drive.omega": [0.05, 0.05], "run.seed": [1, 1]}, "zip")


def test_beds_distinct_by_a_swept_key_give_each_of_its_values_beds_of_their_own(tmp_path):
    """[beds] distinct_by = ["drive.spring_constant"]: each spring its own bed per seed, every
    drive of one spring the same bed, and the first spring the beds it had without the table."""
    from couette_dem.beds.store import bed_key
    from couette_dem.scene.plan import make_plan

    base = {k: dict(v) for k, v in scenes.CALIBRATION.items()}
    body = '[sweep]\n"drive.spring_constant" = [0.15, 0.6]\n"drive.omega" = [0.05, 0.1]\n"run.seed" = [1, 2]\n'
    spec = read_sweep_file(_write_sweep(tmp_path, body + '[beds]\ndistinct_by = ["drive.spring_constant"]\n', base))
    plain = read_sweep_file(_write_sweep(tmp_path, body, base, name="plain.toml"))

    def keys(sweep):
        return {
            (p.values["drive.spring_constant"], p.values["drive.omega"], seed): bed_key(
                make_plan(config.scene_from_dict(p.scene_for(seed)))
            )
            for p in sweep.points
            for seed in (1, 2, 3)  # 3: a replica the stop rule adds
        }

    ours, before = keys(spec), keys(plain)
    for seed in (1, 2, 3):
        assert ours[(0.15, 0.05, seed)] == ours[(0.15, 0.1, seed)] == before[(0.15, 0.05, seed)]
        assert ours[(0.6, 0.05, seed)] == ours[(0.6, 0.1, seed)] != ours[(0.15, 0.05, seed)]
        assert before[(0.6, 0.05, seed)] == before[(0.15, 0.05, seed)]  # shared without the table
    assert len(set(ours.values())) == 6
    with pytest.raises(ConfigError, match="beds.distinct_by"):
        read_sweep_file(_write_sweep(tmp_path, body + '[beds]\ndistinct_by = ["plate.mass"]\n', base, name="b.toml"))


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ('[sweep]\n"drive.omegaa" = [0.1]\n', ["drive.omegaa", "a key of [drive]"]),
        ('[sweep]\n"drve.omega" = [0.1]\n', ["drve.omega", "section one of"]),
        ('[sweep]\n"drive.omega" = []\n', ["drive.omega", "non-empty list"]),
        ('mode = "cross"\n[sweep]\n"drive.omega" = [0.1]\n', ["mode", "grid, zip"]),
        ('[sweep]\n"drive.spring_constant" = [0.15, -1.0]\n', ["spring_constant-1", "drive.spring_constant", "> 0"]),
        ('[sweep]\n"drive.omega" = [0.1]\n[until]\ntarget = "f0"\nbudget_core_seconds = 10\n', ["until.target"]),
        ('[sweep]\n"drive.omega" = [0.1]\n[until]\ntarget = "shape"\n', ["a budget"]),
        ('[swep]\n"drive.omega" = [0.1]\n', ["swep", "unknown key"]),
    ],
)
def test_a_bad_sweep_file_is_refused_naming_the_field(tmp_path, body, words):
    path = _write_sweep(tmp_path, body)
    with pytest.raises(ConfigError) as err:
        read_sweep_file(path)
    for word in words:
        assert word in str(err.value)


def test_bad_point_refused_before_anything_is_written(tmp_path):
    with pytest.raises(ConfigError) as err:
        run_sweep(grid(BASE, [0.05], [0.15, 0.0]), tmp_path / "s")
    assert "sweep point omega0.05_spring_constant0 (seed 1): drive.spring_constant" in str(err.value)
    assert "> 0" in str(err.value)
    assert not (tmp_path / "s").exists()
    with pytest.raises(ConfigError, match="--jobs"):
        run_sweep(grid(BASE, [0.05], [0.15]), tmp_path / "s", jobs=0)
    with pytest.raises(ConfigError, match="distinct"):
        grid(BASE, [0.05, 0.05], [0.15])
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "notes.txt").write_text("keep")
    with pytest.raises(OutputExistsError):
        run_sweep(grid(BASE, [0.05], [0.15]), tmp_path / "s")
    with pytest.raises(OutputExistsError, match="not a couette_dem sweep folder"):
        run_sweep(grid(BASE, [0.05], [0.15]), tmp_path / "s", force=True)
    assert (tmp_path / "s" / "notes.txt").read_text() == "keep"


def test_sweep_cli_errors(tmp_path, capsys):
    path = scenes.write(tmp_path, BASE)
    rc = main(["sweep", str(path), "--omega", "0.05", "--spring-constant", "-1", "--out", str(tmp_path / "o")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "drive.spring_constant" in err and "-1.0" in err and "> 0" in err
    rc = main(["sweep", str(path), "--out", str(tmp_path / "o")])  # a scene is not a sweep file
    assert rc == 2 and "[sweep]" in capsys.readouterr().err
    rc = main(["sweep", str(path), "--omega", "0.05", "--out", str(tmp_path / "o")])
    assert rc == 2 and "--spring-constant" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------- real sweeps
def _oscillator_checks(out, rows):
    inertia = BASE["plate"]["moment_of_inertia"]
    for row in rows:
        assert row["status"] == "done" and row["replicas"] == 1
        tr = storage.read_trace(out / row["point"] / "seed_1")
        assert tr.attrs["drive_omega"] == row["drive.omega"] == row["omega"]
        assert tr.attrs["spring_constant"] == row["drive.spring_constant"]
        fig = checks.oscillator_figures(tr["time"], tr["deflection"], inertia, row["spring_constant"], row["omega"])
        assert abs(fig["period_relative_error"]) < 0.01
        # amplitude omega0 sqrt(I/kappa): the drive of this point, not of the base scene
        amp = np.max(np.abs(tr["deflection"]))
        assert amp == pytest.approx(row["omega"] * math.sqrt(inertia / row["spring_constant"]), rel=0.01)
        plan = RunFolder(out / row["point"] / "seed_1").record().plan  # the work of a simulated second
        assert row["atom_steps_per_simulated_s"] == pytest.approx(plan.n_atoms / plan.timestep)
        assert row["beds"] is None  # an oscillator has no prepared bed


def _same_table(a, b):
    timing = {"wall_time_s", "core_seconds"}
    assert [r["point"] for r in a] == [r["point"] for r in b]
    for ra, rb in zip(a, b):
        assert {k: v for k, v in ra.items() if k not in timing} == {k: v for k, v in rb.items() if k not in timing}


GRID_2X2 = '[sweep]\n"drive.omega" = [0.05, 0.1]\n"drive.spring_constant" = [0.15, 0.6]\n'


@pytest.fixture(scope="module")
def two_jobs(tmp_path_factory):
    """The 2 x 2 sweep file run by the command on two jobs: its file and its output folder
    (built under the lock of the first test that asks, both of which hold the two cores)."""
    folder = tmp_path_factory.mktemp("two_jobs")
    path = _write_sweep(folder, GRID_2X2)
    out = folder / "a"
    rc = main(["sweep", str(path), "--out", str(out), "--jobs", "2", "--bootstrap", "50", "--no-progress"])
    assert rc == 0
    return path, out


@pytest.mark.engine
@pytest.mark.cores(2)
def test_a_sweep_file_runs_every_point_against_the_oscillator_and_jobs_do_not_matter(two_jobs, tmp_path):
    path, out = two_jobs
    table = json.loads((out / "sweep.json").read_text())
    rows = table["points"]
    assert [r["point"] for r in rows] == [_name(w, k) for w in OMEGAS for k in KAPPAS]
    assert table["units"]["mean_torque"] == "N m" and table["units"]["drive.omega"] == "rad/s"
    _oscillator_checks(out, rows)
    header = (out / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["point", "drive.omega", "drive.spring_constant"]
    assert (out / "sweep.csv").read_text().count("\n") == 5 and (out / "sweep.png").stat().st_size > 0
    assert json.loads((out / rows[0]["point"] / "point.json").read_text())["stop_reason"] == "listed replicas run"
    # the study's figures and summary, from the folder (and again from the command)
    study = json.loads((out / "study.json").read_text())
    assert {"fig2.png", "fig1.png"} <= set(study["figures"]) and (out / "fig2.png").stat().st_size > 10_000
    assert [c["point"] for c in study["paper_comparison"]] == [r["point"] for r in rows]
    paper_r_eff = 2 / 3 * (0.18**3 - 0.10**3) / (0.18**2 - 0.10**2)  # the torque radius of the paper's annulus
    for c, r in zip(study["paper_comparison"], rows):  # the paper's drive at the same plate-edge velocity
        assert c["paper_omega"] == pytest.approx(r["omega"] * r["effective_radius"] / paper_r_eff, rel=1e-9)
    assert study["cost"]["core_hours"] > 0 and study["cost"]["reference_step_ratio"] == 1.0  # a fixed time step
    assert main(["study", str(out), "--json"]) == 0
    assert main(["study", str(tmp_path / "nowhere")]) == 2
    # one job at a time gives the same table: the serial engine is deterministic
    serial = run_sweep(read_sweep_file(path), tmp_path / "b", jobs=1, bootstrap=50, plot=False)
    _same_table(rows, json.loads(json.dumps(serial)))


@pytest.mark.engine
@pytest.mark.cores(2)
def test_a_dask_local_cluster_gives_the_same_table(two_jobs, tmp_path):
    """The 2 x 2 sweep file on a Dask LocalCluster gives the local processes' table and traces."""
    distributed = pytest.importorskip("dask.distributed")
    path, local_out = two_jobs
    spec = read_sweep_file(path)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        on_dask = run_sweep(spec, tmp_path / "d", scheduler=cluster.scheduler_address, bootstrap=50, plot=False)
    local = json.loads((local_out / "sweep.json").read_text())["points"]
    assert len(local) == 4 and all(r["status"] == "done" for r in local)
    _same_table(json.loads(json.dumps(on_dask)), local)
    for row in on_dask:
        a = storage.read_trace(tmp_path / "d" / row["point"] / "seed_1")["deflection"]
        b = storage.read_trace(local_out / row["point"] / "seed_1")["deflection"]
        assert np.array_equal(a, b)


@pytest.mark.engine
@pytest.mark.cores(2)
def test_repool_pools_the_finished_replicas_again_and_runs_nothing(two_jobs, tmp_path, capsys):
    """A folder whose table lacks a column (as one written by an older version) gets it back from
    its replicas, with the same statistics; no engine starts, and another sweep file is refused."""
    path, first = two_jobs
    out = tmp_path / "copy"
    shutil.copytree(first, out)
    table = json.loads((out / "sweep.json").read_text())
    for r in table["points"]:
        del r["atom_steps_per_simulated_s"]
        r["mean_torque"] = None
    (out / "sweep.json").write_text(json.dumps(table))
    traces = {p: p.stat().st_mtime_ns for p in out.glob("*/seed_*/trace.h5")}
    assert main(["sweep", str(path), "--out", str(out), "--repool", "--bootstrap", "50", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)) == 4
    again = json.loads((out / "sweep.json").read_text())["points"]
    _same_table(again, json.loads((first / "sweep.json").read_text())["points"])
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/seed_*/trace.h5")} == traces
    other = _write_sweep(tmp_path, '[sweep]\n"drive.omega" = [0.05, 0.3]\n', name="other.toml")
    assert main(["sweep", str(other), "--out", str(out), "--repool"]) == 2
    assert "same sweep" in capsys.readouterr().err
    assert main(["sweep", str(path), "--out", str(tmp_path / "none"), "--repool"]) == 2


def _finished_replicas(out):
    return sorted(p.parent.relative_to(out).as_posix() for p in out.glob("*/seed_*/trace.h5"))


@pytest.mark.engine
def test_a_sweep_killed_mid_way_resumes_every_replica_exactly_once(tmp_path):
    """SIGKILL to the sweep and its engines (the whole process group), then --resume: the
    finished replicas are not run again, the others are, and the table has every point once."""
    base = {k: dict(v) for k, v in BASE.items()}
    base["run"]["measure_time"] = 2.0
    path = _write_sweep(tmp_path, '[sweep]\n"drive.omega" = [0.05, 0.1, 0.2]\n', base=base)
    out = tmp_path / "s"
    cmd = [sys.executable, "-m", "couette_dem.cli", "sweep", str(path), "--out", str(out), "--bootstrap", "20"]
    proc = subprocess.Popen([*cmd, "--no-progress"], start_new_session=True, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and len(list(out.glob("*/point.json"))) < 1:
        assert proc.poll() is None, "the sweep ended before it was killed"
        time.sleep(0.2)
    time.sleep(1.0)  # the second replica's engine is running
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = _finished_replicas(out)
    assert 1 <= len(done) < 3, done
    stamps = {d: (out / d / "trace.h5").stat().st_mtime_ns for d in done}
    rc = main(["sweep", str(path), "--out", str(out), "--resume", "--bootstrap", "20", "--no-progress"])
    assert rc == 0
    assert {d: (out / d / "trace.h5").stat().st_mtime_ns for d in done} == stamps  # not run again
    rows = json.loads((out / "sweep.json").read_text())["points"]
    assert [r["point"] for r in rows] == [point_name({"drive.omega": w}) for w in (0.05, 0.1, 0.2)]
    assert all(r["status"] == "done" and r["replicas"] == 1 for r in rows)
    assert _finished_replicas(out) == [f"{r['point']}/seed_1" for r in rows]
    assert (out / "sweep.csv").read_text().count("\n") == 4
    # a resumed sweep must be the same sweep
    other = _write_sweep(tmp_path, '[sweep]\n"drive.omega" = [0.05, 0.3]\n', base=base, name="other.toml")
    with pytest.raises(ConfigError, match="same sweep"):
        run_sweep(read_sweep_file(other), out, resume=True)


def test_the_module_runs_as_a_script():
    """``python -m couette_dem.cli`` (used above to run a sweep in its own process group)."""
    out = subprocess.run([sys.executable, "-m", "couette_dem.cli", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "sweep" in out.stdout
