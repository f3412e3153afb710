"""Sweeps on a real Slurm: a one-node cluster on this machine (couette_dem.studies.slurm_local,
started once for the module), grainless scenes of seconds each. ``--slurm`` gives the local
run's table and bit-identical traces; a job cancelled mid-sweep, a job past its time limit and a
worker process killed mid-replica still end the sweep with every replica once, resumed from its
restart files."""

import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from couette_dem.analysis import storage
from couette_dem.cli import main
from couette_dem.scene import config
from couette_dem.studies import slurm_local
from couette_dem.studies.slurm import JOB_NAME, SlurmJobLost, SlurmOptions
from couette_dem.studies.sweep import run_sweep
from couette_dem.studies.sweep_file import read_sweep_file
from tests import scenes

BASE = {k: dict(v) for k, v in scenes.CALIBRATION.items()}
# twice the shortest the analysis takes, a restart file every 0.04 s: a replica's engine runs long
# enough after its first restart file for a fault to meet it mid-run
BASE["run"].update(measure_time=0.8, restart_interval=0.04)
GRID = '[sweep]\n"drive.omega" = [0.05, 0.1]\n"drive.spring_constant" = [0.15, 0.6]\n'
#: one point of GRID, for the faults
ONE = '[sweep]\n"drive.omega" = [0.05]\n"drive.spring_constant" = [0.15]\n'
ONE_JOB = SlurmOptions(jobs=1)
TIMING = {"wall_time_s", "core_seconds", "bed_core_seconds"}

#: the faults run one job of one engine beside other tests; only the first test (two jobs at once) holds
#: both cores. The local reference runs on one job, so it is right under either lock
pytestmark = [pytest.mark.engine]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A one-node Slurm for the module (``SLURM_CONF`` set)."""
    reason = slurm_local.unavailable()
    if reason:
        pytest.skip(reason)
    pytest.importorskip("dask_jobqueue")
    try:
        slurm = slurm_local.start(tmp_path_factory.mktemp("slurm") / "cluster")
    except slurm_local.SlurmStartError as err:  # installed, but it cannot run here: say why
        pytest.skip(f"the one-node Slurm did not start: {err}")
    before = os.environ.get("SLURM_CONF")
    os.environ["SLURM_CONF"] = str(slurm.conf)
    try:
        yield slurm
    finally:
        slurm_local.stop(slurm)
        if before is None:
            os.environ.pop("SLURM_CONF", None)
        else:
            os.environ["SLURM_CONF"] = before


def _write_sweep(folder: Path, body: str) -> Path:
    (folder / "scenes").mkdir(parents=True, exist_ok=True)
    (folder / "scenes" / "base.toml").write_text(config.dumps_toml(BASE))
    path = folder / "sweep.toml"
    path.write_text('base = "scenes/base.toml"\n' + body)
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The 2 x 2 sweep run locally: its folder and its rows by point."""
    folder = tmp_path_factory.mktemp("local")
    rows = run_sweep(read_sweep_file(_write_sweep(folder, GRID)), folder / "out", jobs=1, bootstrap=50, plot=False)
    return folder / "out", {r["point"]: r for r in json.loads(json.dumps(rows))}


def _rows(out: Path) -> list[dict]:
    return json.loads((out / "sweep.json").read_text())["points"]


def _traces(folder: Path) -> dict[str, np.ndarray]:
    return storage.read_trace(folder).data


@pytest.mark.cores(2)
def test_a_sweep_on_slurm_gives_the_local_table_and_bit_identical_traces(cluster, reference, tmp_path):
    ref_out, ref_rows = reference
    spec = read_sweep_file(_write_sweep(tmp_path, GRID + "[slurm]\njobs = 2\n"))
    out = tmp_path / "out"
    run_sweep(spec, out, slurm=spec.slurm, bootstrap=50, plot=False)
    rows = _rows(out)
    assert [r["point"] for r in rows] == list(ref_rows)
    for row in rows:
        assert row["status"] == "done" and row["replicas"] == 1
        assert {k: v for k, v in row.items() if k not in TIMING} == {
            k: v for k, v in ref_rows[row["point"]].items() if k not in TIMING
        }
        ours, local = _traces(out / row["point"] / "seed_1"), _traces(ref_out / row["point"] / "seed_1")
        assert ours.keys() == local.keys() and all(np.array_equal(ours[k], local[k]) for k in ours)
    assert len(list((out / "slurm").glob(f"{JOB_NAME}-*.out"))) == 2  # one per job


def _running_engine(out: Path, hold: bool = False, timeout: float = 120.0):
    """The engine (a psutil.Process) of the first replica under ``out`` seen running with a
    restart file of its measuring run written, and that replica's folder; held at once
    (SIGSTOP) with ``hold``, so that it cannot finish first."""
    import psutil

    deadline, root = time.monotonic() + timeout, out.resolve()
    while time.monotonic() < deadline:
        for proc in psutil.process_iter(["name", "cwd"]):
            cwd = proc.info["cwd"]
            if proc.info["name"] != "liggghts" or not cwd or Path(cwd).parent.parent != root:
                continue
            if any((Path(cwd) / "restart").glob("*")):
                if hold:
                    proc.suspend()
                return proc, Path(cwd)
        time.sleep(0.02)
    raise AssertionError("no replica's engine was seen running after its first restart file")


def _in_background(fault) -> tuple[threading.Thread, dict]:
    done: dict = {}

    def run() -> None:
        try:
            done["replica"] = fault()
        except BaseException as err:  # told by the test, not lost in the thread
            done["error"] = err

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, done


def _every_replica_once(out: Path, reference, killed: Path) -> None:
    """Every point done with one replica; the killed one resumed from a restart file and its
    trace the uninterrupted one's (to round-off: a restart file does not keep every bit)."""
    ref_out, ref_rows = reference
    rows = _rows(out)
    assert [r["point"] for r in rows] == ["omega0.05_spring_constant0.15"]
    assert all(r["status"] == "done" and r["replicas"] == 1 for r in rows)
    assert sorted(p.relative_to(out).as_posix() for p in out.glob("*/seed_*")) == [f"{r['point']}/seed_1" for r in rows]
    invocations = json.loads((killed / "provenance.json").read_text())["invocations"]
    assert invocations[-1]["first_step"] > 0  # resumed, not started again
    ours, local = _traces(killed), _traces(ref_out / killed.relative_to(out))
    assert np.array_equal(ours["time"], local["time"])
    scale = np.abs(local["deflection"]).max()
    assert np.allclose(ours["deflection"], local["deflection"], rtol=0, atol=1e-9 * scale)
    for row in rows:
        assert row["mean_torque"] == pytest.approx(ref_rows[row["point"]]["mean_torque"], rel=1e-6)


def test_a_job_cancelled_mid_sweep_is_submitted_again_and_its_replica_resumes(cluster, reference, tmp_path):
    out = tmp_path / "out"

    def cancel() -> Path:
        _, replica = _running_engine(out)
        jobs = subprocess.run(["squeue", "-h", "-o", "%i", "-n", JOB_NAME], capture_output=True, text=True).stdout
        subprocess.run(["scancel", *jobs.split()], check=True)
        return replica

    path = _write_sweep(tmp_path, ONE)
    thread, done = _in_background(cancel)
    with pytest.warns(SlurmJobLost, match="another job is submitted"):  # what the user is told
        argv = ["sweep", str(path), "--out", str(out), "--slurm", "--jobs", "1", "--bootstrap", "50", "--no-progress"]
        assert main(argv) == 0
    thread.join(5)
    assert "error" not in done, done.get("error")
    _every_replica_once(out, reference, done["replica"])
    assert len(list((out / "slurm").glob(f"{JOB_NAME}-*.out"))) == 2  # the cancelled job and the next


def test_a_worker_killed_mid_replica_is_restarted_and_its_replica_resumes(cluster, reference, tmp_path):
    out = tmp_path / "out"

    def kill_worker() -> Path:
        engine, replica = _running_engine(out)
        os.kill(engine.ppid(), signal.SIGKILL)  # the Dask worker that runs it; its nanny starts another
        return replica

    thread, done = _in_background(kill_worker)
    run_sweep(read_sweep_file(_write_sweep(tmp_path, ONE)), out, slurm=ONE_JOB, bootstrap=50, plot=False)
    thread.join(5)
    assert "error" not in done, done.get("error")
    _every_replica_once(out, reference, done["replica"])
    assert len(list((out / "slurm").glob(f"{JOB_NAME}-*.out"))) == 1  # the job lived on
    assert "Restarting worker" in next((out / "slurm").glob(f"{JOB_NAME}-*.err")).read_text()


def test_a_job_past_its_time_limit_is_submitted_again_and_its_replica_resumes(cluster, reference, tmp_path):
    """An allocation that times out: once the replica has written a restart file its engine is
    held (SIGSTOP, so that it cannot finish first) and its job's time limit cut to one minute, the
    shortest Slurm has; Slurm ends the job itself at that limit (within its 30 s check), and the
    sweep goes on as after a scancel."""
    out = tmp_path / "out"

    def time_out() -> Path:
        _, replica = _running_engine(out, hold=True)
        jobs = subprocess.run(["squeue", "-h", "-o", "%i", "-n", JOB_NAME], capture_output=True, text=True).stdout
        for job in jobs.split():
            subprocess.run(["scontrol", "update", f"JobId={job}", "TimeLimit=1"], check=True)
        return replica

    path = _write_sweep(tmp_path, ONE)
    thread, done = _in_background(time_out)
    with pytest.warns(SlurmJobLost, match="another job is submitted"):
        argv = ["sweep", str(path), "--out", str(out), "--slurm", "--jobs", "1", "--bootstrap", "50", "--no-progress"]
        assert main(argv) == 0
    thread.join(5)
    assert "error" not in done, done.get("error")
    _every_replica_once(out, reference, done["replica"])
    errs = sorted((out / "slurm").glob(f"{JOB_NAME}-*.err"))
    assert len(errs) == 2 and any("DUE TO TIME LIMIT" in e.read_text() for e in errs)  # Slurm's own words
