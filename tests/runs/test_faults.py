"""Faults on one machine, each with the real engine on a tiny scene: a full disk, damaged files,
two writers of one folder, two sweeps needing one bed, a killed engine, a failed sweep point.

The table "Faults on one machine" of docs/runs.md names, per fault, what the user saw, what
was lost and how it resumed, and the test of this module that shows it: every phrase the table
quotes in double quotes is asserted here in what the test saw (:func:`seen`).
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from couette_dem.analysis import storage
from couette_dem.beds import store
from couette_dem.cli import main
from couette_dem.common import locks
from couette_dem.common.errors import CouetteError, EngineError, ReadError
from couette_dem.engine import dumps, readers
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.run import run_scene
from couette_dem.scene.plan import make_plan
from tests import scenes

RUNS_PAGE = Path(__file__).resolve().parents[2] / "docs" / "runs.md"
DATA = Path(__file__).parents[1] / "data"

#: the plate on its spring, restart files every 0.1 s: ~1,000 atoms, seconds a run
OSCILLATOR = {"run": {"measure_time": 1.0, "restart_interval": 0.1}}
#: the same, long enough (tens of seconds) to be still running while other commands are tried on it
LONG_OSCILLATOR = {"run": {"measure_time": 4.0, "restart_interval": 0.1}}
#: the smallest bed that prepares and measures (grains still falling: only the faults matter)
TINIEST_BED = {"run": {"settle_time": 0.02, "lay_time": 0.01, "spinup_time": 0.0, "measure_time": 0.02}}


def faults_table() -> dict[str, list[str]]:
    """The phrases quoted in the table of docs/runs.md, by the test each row names."""
    text = RUNS_PAGE.read_text()
    section = text.split("## Faults on one machine", 1)[1].split("\n## ", 1)[0]
    out: dict[str, list[str]] = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[4].startswith("`test_"):
            out.setdefault(cells[4].strip("`"), []).extend(re.findall(r'"([^"]+)"', cells[1] + cells[3]))
    return out


def seen(test: str, text: str) -> None:
    """Every phrase the table quotes for ``test`` is in ``text`` (what the test saw)."""
    missing = [p for p in faults_table()[test] if p not in text]
    assert not missing, f"not seen: {missing}\n--- seen:\n{text}"


def _scene(tmp_path, base, extra, name="scene.toml"):
    merged = {k: dict(v) for k, v in base.items()}
    for section, values in extra.items():
        merged.setdefault(section, {}).update(values)
    path = scenes.write(tmp_path, merged, name=name)
    scene, text = scenes.scene(merged)
    return path, scene, text


def _cli(*argv, env=None):
    """Run couette-dem in a process of its own; (return code, stderr + stdout)."""
    proc = subprocess.run(
        [sys.executable, "-m", "couette_dem", *map(str, argv)], capture_output=True, text=True, env=env, timeout=600
    )
    return proc.returncode, proc.stderr + proc.stdout


def _start(*argv, env=None):
    return subprocess.Popen(
        [sys.executable, "-m", "couette_dem", *map(str, argv)],
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _wait_for_restarts(folder, count, proc, deadline=300):
    end = time.monotonic() + deadline
    while time.monotonic() < end:
        assert proc.poll() is None, proc.communicate()
        if len(readers.restart_files(Path(folder) / "restart")) >= count:
            return
        time.sleep(0.05)
    raise AssertionError("no restart files in time")


def _engine_in(folder):
    """The pid of the engine (liggghts) whose working folder is ``folder``: this test's own."""
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if os.readlink(f"/proc/{pid}/cwd") == str(folder) and "liggghts" in Path(f"/proc/{pid}/comm").read_text():
                return int(pid)
        except OSError:
            continue
    return None


def _whole_trace(scene, folder):
    tr = storage.read_trace(folder)
    assert len(tr) == make_plan(scene).n_samples
    assert np.allclose(np.diff(tr["time"]), 1.0 / scene.run.sample_rate, rtol=1e-9)  # no gap, no duplicate
    return tr


def _rows(path):
    return [ln for ln in Path(path).read_text().splitlines() if ln.strip()]


# ---------------------------------------------------------------- the table itself, no engine
def test_every_fault_of_the_table_has_its_test_here():
    names = faults_table()
    assert len(names) >= 8
    here = {n for n, f in globals().items() if n.startswith("test_") and callable(f)}
    assert set(names) <= here, set(names) - here
    assert all(phrases for phrases in names.values())


# ---------------------------------------------------------------- a full disk
@pytest.fixture
def small_disk(tmp_path):
    """A 3 MB tmpfs at tmp_path/disk, unmounted afterwards (skipped where mounting is not allowed)."""
    where = tmp_path / "disk"
    where.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(where)], capture_output=True, text=True
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip() or 'not root'}): the full disk is not tested")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


@pytest.mark.engine
def test_disk_full_mid_run_keeps_what_was_written(tmp_path, small_disk):
    """The run's outputs fit the 3 MB disk (check_disk lets it start); a file filling the rest
    once two restart files are written stops it. After remounting the disk bigger, --resume
    finishes the run; the trace rows written before the disk filled are those of the end."""
    path, scene, text = _scene(tmp_path, scenes.CALIBRATION, OSCILLATOR)
    out = small_disk / "run"
    proc = _start("run", path, "--out", out, "--no-progress")
    _wait_for_restarts(out, 2, proc)
    with open(small_disk / "filler", "wb") as filler:  # another program fills the disk
        try:
            while True:
                filler.write(b"\0" * 65536)
                filler.flush()
        except OSError:
            pass
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 2, err
    assert "Traceback" not in err and "--resume" in err
    before = _rows(out / "trace.txt")
    assert (out / "scene.toml").read_text() == text and json.loads((out / "provenance.json").read_text())
    subprocess.run(["mount", "-o", "remount,size=16m", str(small_disk)], check=True)
    with pytest.warns(UserWarning) as caught:
        outcome = run_scene(scene, out, scene_text=text, resume=True, progress=False, plot=False)
    seen("test_disk_full_mid_run_keeps_what_was_written", " ".join(str(w.message) for w in caught) + err)
    _whole_trace(scene, out)
    kept = [r for r in before if int(r.split()[0]) <= outcome.resumed_from_step]
    assert kept and _rows(out / "trace.txt")[: len(kept)] == kept  # nothing written before was lost


# ---------------------------------------------------------------- damaged files
@pytest.fixture(scope="module")
def oscillator_run(tmp_path_factory):
    """A finished grainless run (0.3 s) and its scene."""
    tmp = tmp_path_factory.mktemp("oscillator")
    _path, scene, text = _scene(tmp, scenes.CALIBRATION, {"run": {"measure_time": 0.3, "restart_interval": 0.1}})
    run_scene(scene, tmp / "run", scene_text=text, progress=False, plot=False)
    return tmp / "run", scene, text


@pytest.mark.engine
def test_damaged_trace_is_refused_and_written_again(oscillator_run, tmp_path, capsys):
    run, scene, text = oscillator_run
    first = storage.read_trace(run)
    for damage in ("cut", "garbled"):
        out = tmp_path / damage
        shutil.copytree(run, out)
        raw = bytearray((run / "trace.h5").read_bytes())
        if damage == "cut":
            raw = raw[: len(raw) // 3]
        else:
            raw[2048:-64:5] = b"\x5a" * len(raw[2048:-64:5])
        (out / "trace.h5").write_bytes(bytes(raw))
        for command in ("analyze", "stationarity"):
            assert main([command, str(out)]) == 2
            err = capsys.readouterr().err
            assert "Traceback" not in err and "trace.h5" in err
            seen("test_damaged_trace_is_refused_and_written_again", err)
        with pytest.warns(UserWarning, match="written again from trace.txt"):
            run_scene(scene, out, scene_text=text, resume=True, progress=False, plot=False)
        again = storage.read_trace(out)
        assert all(np.array_equal(again[k], first[k]) for k in storage.TRACE_DATASETS)


@pytest.mark.engine
def test_damaged_restart_files_are_skipped(tmp_path):
    """A killed run's two newest restart files, one cut short and one zeroed inside: --resume
    names both and continues from the third. The killed invocation is in the run's record, its
    time within the time it ran, so that the run's cost counts it."""
    path, scene, text = _scene(tmp_path, scenes.CALIBRATION, {"run": {"measure_time": 1.0, "restart_interval": 0.05}})
    out = tmp_path / "run"
    started = time.time()
    proc = _start("run", path, "--out", out, "--no-progress")
    _wait_for_restarts(out, 3, proc)  # 0.15 s of 1 s measured: killed mid-run
    os.killpg(proc.pid, signal.SIGKILL)
    ran = time.time() - started
    proc.communicate()
    assert RunFolder(out).provenance().running["first_step"] == 0  # the measuring invocation was under way
    restarts = readers.restart_files(out / "restart")
    (_, _older), (_, cut), (_, zeroed) = restarts[-3:]
    cut.write_bytes(cut.read_bytes()[:2000])
    raw = bytearray(zeroed.read_bytes())
    raw[100:-100] = bytes(len(raw) - 200)
    zeroed.write_bytes(bytes(raw))
    with pytest.warns(UserWarning) as caught:
        outcome = run_scene(scene, out, scene_text=text, resume=True, progress=False, plot=False)
    said = " ".join(str(w.message) for w in caught)
    seen("test_damaged_restart_files_are_skipped", said)
    assert cut.name in said and zeroed.name in said
    assert outcome.resumed_from_step <= readers.restart_files(out / "restart")[-1][0]
    _whole_trace(scene, out)
    record = RunFolder(out).record()
    killed, resumed = record.invocations
    assert killed.killed and killed.first_step == 0 and not resumed.killed
    assert 0 < killed.wall_time_s < ran and resumed.first_step == outcome.resumed_from_step
    plan = make_plan(scene)
    assert plan.n_atoms * (3 * 0.05 / plan.timestep) * 0.9 < killed.atom_steps  # 3 restarts' steps at least
    assert record.provenance.wall_time_s == pytest.approx(killed.wall_time_s + resumed.wall_time_s)
    assert record.provenance.running is None
    # the resumed engine's CPU time, no more than its wall time on its ranks; the killed one's is unknown
    ranks = resumed.ranks or 1
    assert 0 < resumed.cpu_time_s <= resumed.wall_time_s * ranks * 1.05 + 0.5 and killed.cpu_time_s is None
    assert record.cost().core_seconds == pytest.approx(killed.wall_time_s * ranks + resumed.cpu_time_s)


def test_damaged_dumps_are_refused_naming_file_and_line(tmp_path, capsys):
    """A dump cut short and one with garbled numbers: the reader names the file and line; a
    cut last snapshot can be dropped. (The dumps of tests/data/contacts, a real run's.)"""
    source = DATA / "contacts" / "contacts.dump"
    raw = source.read_bytes()
    cut, garbled = tmp_path / "cut.dump", tmp_path / "garbled.dump"
    cut.write_bytes(raw[: len(raw) * 2 // 3])
    text = bytearray(raw)
    middle = len(text) // 2
    text[middle : middle + 400 : 3] = b"#" * len(text[middle : middle + 400 : 3])
    garbled.write_bytes(bytes(text))
    messages = []
    for path in (cut, garbled):
        with pytest.raises(ReadError) as err:
            dumps.read_snapshots(path)
        assert f"{path}:" in str(err.value)
        messages.append(str(err.value))
    seen("test_damaged_dumps_are_refused_naming_file_and_line", " ".join(messages))
    with pytest.warns(dumps.TruncatedTailWarning):
        kept = dumps.read_snapshots(cut, allow_truncated_tail=True)
    assert 0 < len(kept) < len(dumps.read_snapshots(source))


@pytest.mark.engine
@pytest.mark.filterwarnings("ignore:the bed was still moving", "ignore:the plate had not landed")
def test_a_corrupt_prepared_bed_is_never_used(tmp_path):
    _path, scene, text = _scene(tmp_path, scenes.TINY_BED, TINIEST_BED)
    beds = tmp_path / "beds"
    run_scene(scene, tmp_path / "first", scene_text=text, progress=False, plot=False, beds=beds)
    key = store.bed_key(make_plan(scene))
    folder = beds / key
    good = store.load_bed(folder)
    assert good is not None and json.loads((folder / "bed.json").read_text())["restart_sha256"]
    # bed.json cut short: refused on reading, and the store says it is to be prepared
    meta = (folder / "bed.json").read_text()
    (folder / "bed.json").write_text(meta[: len(meta) // 2])
    with pytest.raises(store.CorruptBedError, match="bed.json is not readable JSON"):
        store.load_bed(folder)
    assert store.bed_status(make_plan(scene), beds) == "prepare"
    (folder / "bed.json").write_text(meta)
    # bed.restart cut short: set aside and prepared afresh by the next run
    restart = (folder / "bed.restart").read_bytes()
    (folder / "bed.restart").write_bytes(restart[: len(restart) // 2])
    with pytest.warns(UserWarning) as caught:
        run_scene(scene, tmp_path / "second", scene_text=text, progress=False, plot=False, beds=beds)
    said = " ".join(str(w.message) for w in caught)
    assert (beds / f"{key}.corrupt" / "bed.restart").stat().st_size == len(restart) // 2
    assert store.load_bed(folder) is not None and (folder / "bed.restart").stat().st_size == len(restart)
    # a bed of before the checksums (bed.json without them), its restart cut: refused by the engine
    old = json.loads((folder / "bed.json").read_text())
    for k in ("restart_bytes", "restart_sha256"):
        old.pop(k)
    (folder / "bed.json").write_text(json.dumps(old))
    (folder / "bed.restart").write_bytes((folder / "bed.restart").read_bytes()[:5000])
    with pytest.raises(EngineError) as err:
        with pytest.warns(UserWarning):
            run_scene(scene, tmp_path / "third", scene_text=text, progress=False, plot=False, beds=beds)
    assert "read_restart" in str(err.value) and "--resume" in str(err.value)
    seen("test_a_corrupt_prepared_bed_is_never_used", said + " " + str(err.value))
    assert not folder.exists() and (beds / f"{key}.corrupt").is_dir()
    with pytest.warns(UserWarning, match="no usable restart file"):
        run_scene(scene, tmp_path / "third", scene_text=text, resume=True, progress=False, plot=False, beds=beds)
    assert store.load_bed(folder) is not None and RunFolder(tmp_path / "third").finished()


# ---------------------------------------------------------------- two writers, a killed engine
@pytest.mark.engine
def test_a_second_run_is_refused_and_a_killed_engine_resumes(tmp_path):
    path, scene, _text = _scene(tmp_path, scenes.CALIBRATION, LONG_OSCILLATOR)
    out = tmp_path / "run"
    proc = _start("run", path, "--out", out, "--no-progress")
    _wait_for_restarts(out, 2, proc)
    engine = _engine_in(out)
    assert engine is not None  # this test's engine, found by its folder
    os.kill(engine, signal.SIGSTOP)  # held, so that the first run cannot end while the others are refused
    for extra in ([], ["--force"], ["--resume"]):
        rc, said = _cli("run", path, "--out", out, "--no-progress", *extra)
        assert rc == 2 and "Traceback" not in said, said
        assert "is being written by another couette-dem run" in said and f"pid {proc.pid} " in said
    os.kill(engine, signal.SIGKILL)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and "Traceback" not in err, err
    assert re.search(r"offending input line \(.*in\.couette\): run\s+\d+", err)
    seen("test_a_second_run_is_refused_and_a_killed_engine_resumes", err + said)
    with locks.hold(out / ".lock", wait=False):  # the killed run's lock went with it
        pass
    rc, said = _cli("run", path, "--out", out, "--no-progress", "--resume")
    assert rc == 0, said
    _whole_trace(scene, out)
    killed, resumed = RunFolder(out).record().invocations  # the engine killed under its launcher is counted too
    assert killed.killed and killed.wall_time_s > 0 and not resumed.killed


# ---------------------------------------------------------------- two sweeps, one bed
@pytest.mark.engine
@pytest.mark.cores(2)
@pytest.mark.filterwarnings("ignore:the bed was still moving", "ignore:the plate had not landed")
def test_two_sweeps_share_one_prepared_bed(tmp_path):
    """Two sweeps at once over drives of one bed (no pre-shear: the drive is not in its key):
    one prepares it, the other waits for it and measures from the same bed."""
    base = {k: dict(v) for k, v in scenes.TINY_BED.items()}
    for section, values in TINIEST_BED.items():
        base[section].update(values)
    base["run"]["measure_time"] = 0.2
    base["drive"]["spring_constant"] = 8.0  # a short analysis window: enough samples in 0.2 s
    (tmp_path / "base.toml").write_text(scenes.scene(base)[1])
    beds = tmp_path / "beds"
    procs = []
    for name, omega in (("a", 0.2), ("b", 0.3)):
        sweep = tmp_path / f"{name}.toml"
        sweep.write_text(f'base = "base.toml"\n[sweep]\n"drive.omega" = [{omega}]\n')
        args = ("sweep", sweep, "--out", tmp_path / name, "--beds", beds, "--bootstrap", "0", "--no-progress")
        procs.append(_start(*args))
    said = [p.communicate(timeout=600) for p in procs]
    assert all(p.returncode == 0 for p in procs), said
    waited = [err for _, err in said if "waiting for the bed" in err]
    assert len(waited) == 1
    seen("test_two_sweeps_share_one_prepared_bed", waited[0])
    records = []
    for name in ("a", "b"):
        (point,) = json.loads((tmp_path / name / "sweep.json").read_text())["points"]
        assert point["status"] == "done"
        records.append(RunFolder(tmp_path / name / point["point"] / "seed_1").provenance().bed)
    assert records[0] == records[1]  # one bed, prepared once: the same report, wall times included
    assert [p.name for p in beds.iterdir() if p.is_dir()] == [records[0].key]


# ---------------------------------------------------------------- a failed point
@pytest.mark.engine
def test_a_failed_point_is_named_and_the_rest_analysed(tmp_path):
    """A two-drive sweep whose second point's engine is stopped by its run.timeout (0.5 s for a
    run of seconds): the table, the study and the report name it and why, and analyse the
    first (omega_c bracketed from it, Fig. 2 drawn)."""
    base = {k: dict(v) for k, v in scenes.CALIBRATION.items()}
    base["run"]["measure_time"] = 0.8
    (tmp_path / "base.toml").write_text(scenes.scene(base)[1])
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        'base = "base.toml"\nmode = "zip"\n[sweep]\n"drive.omega" = [0.05, 0.1]\n"run.timeout" = [600.0, 0.5]\n'
    )
    out = tmp_path / "s"
    rc, table = _cli("sweep", sweep, "--out", out, "--bootstrap", "20", "--no-progress")
    assert rc == 0, table
    rows = json.loads((out / "sweep.json").read_text())["points"]
    assert [r["status"] for r in rows] == ["done", "failed"]
    assert "timeout of 0.5 s" in rows[1]["error"] and rows[1]["point"] in table
    study = json.loads((out / "study.json").read_text())
    assert [f["point"] for f in study["failed"]] == [rows[1]["point"]]
    assert "timeout of 0.5 s" in study["failed"][0]["error"]
    assert study["omega_c"] is not None and "fig2.png" in study["figures"]
    rc, said = _cli("report", out, "--no-3d")
    assert rc == 0, said
    page = (out / "report.html").read_text()
    assert "does not vary" not in page + said and "Fig. 2: mean" in page  # its caption: the figure is on the page
    seen("test_a_failed_point_is_named_and_the_rest_analysed", table + page)


def test_a_held_lock_is_refused_with_its_holder(tmp_path):
    """The lock helper: a second holder in another process is refused at once, naming the first."""
    lock = tmp_path / ".lock"
    code = (
        "import sys, time; from couette_dem.common import locks\n"
        f"with locks.hold({str(lock)!r}, wait=False):\n    print('held', flush=True); time.sleep(30)\n"
    )
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(CouetteError, match=f"pid {holder.pid} on"):
            with locks.hold(lock, wait=False):
                pass
    finally:
        holder.kill()
        holder.wait()
    with locks.hold(lock, wait=False):  # the holder's exit let go of it
        pass
