"""Tests with the real LIGGGHTS engine on tiny scenes.

References: the analytic torsional oscillator (calibration), eq. 1 of Dalton et al. against the
directly summed contact torque (a second method), serial against MPI statistics, and an
uninterrupted time axis after a kill and a resume.
"""

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from couette_dem.analysis import storage
from couette_dem.analysis.torque import analyze as analysis
from couette_dem.analysis.torque import checks, smoothing
from couette_dem.common.errors import EngineError
from couette_dem.common.files import RESTART_DIR
from couette_dem.engine import deck, dumps, readers
from couette_dem.engine.runner import EngineProfile, launch
from couette_dem.runs.run import run_scene
from couette_dem.scene import derived
from couette_dem.scene.plan import make_plan
from couette_dem.stats.timeseries import block_standard_error
from tests import scenes

pytestmark = pytest.mark.engine


def _run(tmp_path, base, name, ranks=None, **overrides):
    scene, text = scenes.scene(base, **overrides)
    out = tmp_path / name
    run_scene(scene, out, scene_text=text, ranks=ranks, progress=False, plot=False)
    return scene, storage.read_trace(out)


def _check_oscillator(tr, inertia, kappa, omega0):
    """Deflection (omega0/w) sin(w t), w = sqrt(kappa/I), from rest: period within 1 %, amplitude
    steady within 1 % over five periods and equal to the analytic one within 1 %."""
    fig = checks.oscillator_figures(tr["time"], tr["deflection"], inertia, kappa, omega0)
    assert fig["half_periods"] >= 10  # five periods
    assert abs(fig["period_relative_error"]) < 0.01
    assert abs(fig["amplitude_drift"]) < 0.01  # the first and the tenth half period
    assert abs(fig["amplitude_vs_analytic"]) < 0.01
    # the stored inertia is the one asked for, and the plate did not move vertically: its height
    # (a mass-weighted mean over beads of unequal masses, summed in the order the engine holds
    # them) is constant to round-off
    assert tr.attrs["moment_of_inertia"] == pytest.approx(inertia)
    assert np.ptp(tr["plate_height"]) <= 1e-12 * np.max(tr["plate_height"])


@pytest.mark.parametrize("mass,inertia,kappa", [(0.3, 4e-4, 0.15), (0.2, 2.5e-4, 0.4)])
def test_calibration_oscillator_period_and_amplitude(tmp_path, mass, inertia, kappa):
    """No grains: the plate on its spring is a torsional oscillator."""
    period = 2 * math.pi * math.sqrt(inertia / kappa)
    scene, tr = _run(
        tmp_path,
        scenes.CALIBRATION,
        "cal",
        plate__mass=mass,
        plate__moment_of_inertia=inertia,
        drive__spring_constant=kappa,
        run__measure_time=round(5.3 * period, 3),
    )
    _check_oscillator(tr, inertia, kappa, scene.drive.omega)


def test_calibration_of_the_papers_plate(tmp_path):
    """The default (paper) cell without grains: 19k plate beads, I = M (Ri^2 + Ro^2) / 2, with the
    default time step for a grainless scene (a 2000th of the spring period)."""
    scene, text = scenes.scene({"cell": {"fill_height": 0.0}, "drive": {"omega": 0.05}, "run": {"measure_time": 4.0}})
    run_scene(scene, tmp_path / "paper", scene_text=text, progress=False, plot=False)
    tr = storage.read_trace(tmp_path / "paper")
    inertia = 0.5 * 1.3 * (0.10**2 + 0.18**2)
    assert derived.spring_period(scene) * 5.3 < 4.0
    _check_oscillator(tr, inertia, scene.drive.spring_constant, 0.05)


@pytest.fixture(scope="module")
def tiny_serial(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("serial"), scenes.TINY_BED, "bed")


def _inertia_figures(tr, inertia):
    """Eq. 1 of the analysis, run with moment of inertia ``inertia`` (kg m2), against the contact
    torque, on the fluctuations that I multiplies.

    The plate obeys I theta'' = contact torque + kappa * deflection (eq. 1, f_r the contact
    torque; deflection = omega0 t - theta). Integrated twice over time (trapezoids), the right
    side is I theta plus a line, which the cubic filter's second derivative removes: that
    derivative is I theta'' as the analysis sees it through its filter, with the engine's I and
    no I put in. The analysis's own I theta'' is its f_r + kappa * deflection. Returns ``slope``
    (least squares, analysis against contact torque: inertia / the engine's I), ``residual`` (std
    of the difference over the std of the contact side) and ``mean_bias`` (|mean f_r - mean
    contact torque| over |mean contact torque|), over the samples half a window from either end.
    """
    res = analysis.analyze_trace(tr, skip=0.0, inertia=inertia, keep_series=True, bootstrap=0)
    series, window = res["series"], res["derivative"]["window_samples"]
    t, kappa = tr["time"], tr.attrs["spring_constant"]
    assert np.array_equal(series["time"], t)
    rhs = tr["contact_torque"] + kappa * tr["deflection"]
    angle_torque = cumulative_trapezoid(cumulative_trapezoid(rhs, t, initial=0.0), t, initial=0.0)
    expected = smoothing.savgol_derivatives(angle_torque, t[1] - t[0], window)[2]
    got = series["reaction_torque"] + kappa * tr["deflection"]
    inner = slice(window // 2, -(window // 2))
    expected, got = expected[inner], got[inner]
    fr, ct = series["reaction_torque"][inner], tr["contact_torque"][inner]
    return {
        "slope": float(np.sum(expected * got) / np.sum(expected**2)),
        "residual": float(np.std(got - expected) / np.std(expected)),
        "mean_bias": float(abs(fr.mean() - ct.mean()) / abs(ct.mean())),
    }


def test_reconstruction_matches_contact_torque(tiny_serial):
    scene, tr = tiny_serial
    assert len(tr) == make_plan(scene).summary()["n_samples"]
    fr = checks.eq1_reaction_torque(tr)[1:-1]
    ct = tr["contact_torque"][1:-1]
    assert np.corrcoef(fr, ct)[0, 1] >= 0.98
    assert abs(fr.mean() - ct.mean()) <= 0.05 * abs(ct.mean())
    # the grains resist the drive: the mean reaction torque is negative
    assert ct.mean() < 0
    # the spring torque column is kappa times the deflection, the deflection omega0 t - theta
    assert np.allclose(tr["spring_torque"], scene.drive.spring_constant * tr["deflection"])
    assert np.allclose(tr["deflection"], scene.drive.omega * tr["time"] - tr["theta"], atol=1e-9)


def test_reconstruction_sees_the_moment_of_inertia(tiny_serial):
    """The analysis's I theta'' (from the plate angle) follows the contact torque's: slope 1
    within 3 %, difference under 5 % of its spread (measured: 1.004 and 1 %). The mean and the
    correlation of f_r cannot see I (the I theta'' term averages out and is ~5 % of the torque's
    spread on this bed): the negative control, the analysis run with 1.5 I, passes them but
    fails this one (measured: slope 1.506, difference 51 %, means within 0.7 %)."""
    _, tr = tiny_serial
    inertia = tr.attrs["moment_of_inertia"]
    right = _inertia_figures(tr, inertia)
    print("\nI:", right)
    assert right["slope"] == pytest.approx(1.0, abs=0.03)
    assert right["residual"] < 0.05
    assert right["mean_bias"] < 0.05
    wrong = _inertia_figures(tr, 1.5 * inertia)
    print("1.5 I:", wrong)
    assert wrong["mean_bias"] < 0.05  # the means agree all the same
    assert wrong["slope"] == pytest.approx(1.5, abs=0.05) and wrong["residual"] > 0.3


@pytest.mark.cores(2)
def test_mpi_two_ranks_matches_serial_statistics(tiny_serial, tmp_path):
    """Two ranks give a different trajectory but the same statistics.

    For this plate (0.3 kg, below 1 kg) the engine damps plate-grain contacts across rank
    boundaries with the bead's own mass instead of the body's (pair_gran casts the body mass of
    ghosts to int): ``check`` reports the size of that error, here a few per cent of the damping
    of a minority of contacts, well inside the statistical uncertainty compared below.
    """
    scene, ser = tiny_serial
    _, par = _run(tmp_path, scenes.TINY_BED, "mpi", ranks=2)
    summary = make_plan(scene).summary()
    assert summary["mpi_ghost_damping_error"] < 0.1
    for name in ("contact_torque", "spring_torque"):
        a, b = ser[name], par[name]
        tol = 3 * math.hypot(block_standard_error(a), block_standard_error(b))
        assert abs(a.mean() - b.mean()) < tol, name
    assert par["plate_height"].mean() == pytest.approx(ser["plate_height"].mean(), rel=0.02)


def test_kill_and_resume_gives_continuous_trace(tmp_path):
    scene, text = scenes.scene(scenes.TINY_BED, run__restart_interval=0.05)
    path = tmp_path / "scene.toml"
    path.write_text(text)
    out = tmp_path / "run"
    summary = make_plan(scene).summary()
    shear_start = summary["measure_start_step"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "couette_dem", "run", str(path), "--out", str(out), "--no-progress"],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 600
    killed_at = None
    while time.monotonic() < deadline and proc.poll() is None:
        restarts = readers.restart_files(out / RESTART_DIR)
        if len(restarts) >= 2:  # two restart files written while measuring: kill mid-stage
            killed_at = restarts[-1][0]
            os.killpg(proc.pid, signal.SIGKILL)
            break
        time.sleep(0.05)
    proc.wait()
    assert killed_at is not None and shear_start < killed_at < shear_start + summary["measure_steps"]
    assert not (out / "trace.h5").exists()
    outcome = run_scene(scene, out, scene_text=text, resume=True, progress=False, plot=False)
    assert outcome.resumed_from_step is not None and outcome.resumed_from_step >= killed_at
    tr = storage.read_trace(out)
    n = summary["n_samples"]
    assert len(tr) == n
    dt_sample = 1.0 / scene.run.sample_rate
    assert np.allclose(np.diff(tr["time"]), dt_sample, rtol=1e-9)  # no gap, no duplicate
    assert tr["time"][0] == pytest.approx(dt_sample)
    # the state carries over: no jump in the plate angle where the run was resumed
    k = int(round((outcome.resumed_from_step - shear_start) / summary["sample_every_steps"]))
    steps = np.abs(np.diff(tr["theta"]))
    assert steps[k - 1] < 3 * np.max(steps[max(0, k - 6) : k - 1]) + 1e-9


def test_engine_error_quotes_deck_line(tmp_path):
    bad = tmp_path / "in.bad"
    bad.write_text("units si\natom_style granular\nfix broken all no_such_style 1 2 3\n")
    with pytest.raises(EngineError) as info:
        launch(EngineProfile(), bad.name, tmp_path, progress=False, timeout=120)
    err = info.value
    assert err.deck_line is not None and "no_such_style" in err.deck_line
    assert err.engine_message  # the engine's own message survives the pipe
    assert "fix broken all no_such_style" in str(err)


def test_timeout_stops_the_engine(tmp_path):
    from couette_dem.common.errors import EngineTimeoutError

    scene, text = scenes.scene(scenes.CALIBRATION, run__measure_time=60.0, run__timeout=2.0)
    start = time.monotonic()
    with pytest.raises(EngineTimeoutError, match="timeout of 2 s"):
        run_scene(scene, tmp_path / "run", scene_text=text, progress=False, plot=False)
    assert time.monotonic() - start < 30
    time.sleep(0.5)
    assert _processes_in(tmp_path / "run") == []  # no engine left behind


def _processes_in(folder):
    """PIDs of processes whose working directory is ``folder``."""
    found = []
    for proc in os.listdir("/proc"):
        if proc.isdigit():
            try:
                if os.readlink(f"/proc/{proc}/cwd") == str(folder):
                    found.append(int(proc))
            except OSError:
                continue
    return found


@pytest.mark.filterwarnings("ignore:the bed was still moving")  # a short settle suffices for containment
def test_mesh_walls_and_rough_floor_hold_the_bed(tmp_path):
    """STL walls (meshio) hold the same bed as the analytic walls: every grain stays in the cell
    and the settled bed top agrees within half a grain. A rough floor keeps its glued grains in
    place and carries the bed: the free grains sit higher, on average, by half the floor layer
    that the grain count leaves out (a floor the grains fell through would not lift them)."""
    short = {
        "run__settle_time": 0.1,
        "run__lay_time": 0.02,
        "run__spinup_time": 0.0,
        "run__measure_time": 0.02,
        "output__particles_every": 0.02,
    }
    tops, heights = {}, {}
    for name, extra in (("primitive", {}), ("mesh", {"cell__walls": "mesh"}), ("rough", {"cell__rough_bottom": True})):
        scene, text = scenes.scene(scenes.TINY_BED, **short, **extra)
        out = tmp_path / name
        run_scene(scene, out, scene_text=text, progress=False, plot=False)
        prov = json.loads((out / "provenance.json").read_text())
        settled = prov["stages"]["settle"]
        assert int(settled["n_grains"]) == derived.n_grains(scene)  # none lost through a wall
        # every grain inside the channel, overlapping a wall by less than a tenth of a diameter
        assert settled["r_min"] > scene.cell.inner_radius + 0.4 * scene.grains.diameter
        assert settled["r_max"] < scene.cell.outer_radius - 0.4 * scene.grains.diameter
        tops[name] = settled["bed_top"]
        tr = storage.read_trace(out)
        assert np.all(np.isfinite(tr["contact_torque"]))
        if name == "mesh":
            assert (out / "wall_outer.stl").is_file()
        snap = dumps.read_snapshots(out / deck.PARTICLES_FILE)[-1]
        kind = snap["type"].astype(int)
        heights[name] = float(snap["z"][kind == 2].mean())
        if name == "rough":
            plan = make_plan(scene)
            floor = np.column_stack([snap[c] for c in "xyz"])[kind == 3][np.argsort(snap["id"][kind == 3])]
            assert plan.n_floor > 0 and len(floor) == plan.n_floor
            assert np.max(np.abs(floor - plan.floor)) < 1e-9  # glued: not moved by a nanometre
    d = scenes.TINY_BED.get("grains", {}).get("diameter", 0.002)
    assert abs(tops["mesh"] - tops["primitive"]) < 0.5 * d
    # the free grains fill [floor height, fill height] instead of [0, fill height]
    lift = heights["rough"] - heights["primitive"]
    assert 0.25 * d < lift < 0.75 * d, lift


@pytest.mark.filterwarnings("ignore:the bed was still moving", "ignore:the plate had not landed")
def test_the_engine_holds_a_polydisperse_bed_of_the_requested_sizes(tmp_path):
    """grains.polydispersity p: the grains the engine holds after the pour, the settle and the
    lay (its particle dump's radii, not the data file it was given) are uniform on
    [d (1 - p), d (1 + p)] (Kolmogorov-Smirnov: the sizes are stratified, so the statistic is
    far below its 1 % critical value), their mean d, each grain the size the plan gave it; the
    glued floor grains keep d."""
    from scipy import stats

    d, p = 0.002, 0.15
    scene, text = scenes.scene(
        scenes.TINY_BED,
        grains__polydispersity=p,
        cell__rough_bottom=True,
        run__settle_time=0.05,
        run__lay_time=0.01,
        run__spinup_time=0.0,
        run__measure_time=0.02,
        output__particles_every=0.02,
    )
    out = tmp_path / "poly"
    run_scene(scene, out, scene_text=text, progress=False, plot=False)
    snap = dumps.read_snapshots(out / deck.PARTICLES_FILE)[-1]
    kind = snap["type"].astype(int)
    sizes, floor = 2 * snap["radius"][kind == 2], 2 * snap["radius"][kind == 3]
    plan = make_plan(scene)
    assert len(sizes) == plan.n_grains > 1000 and len(floor) == plan.n_floor > 0  # none lost
    test = stats.kstest(sizes, stats.uniform(loc=d * (1 - p), scale=2 * p * d).cdf)
    assert test.statistic < 0.2 * 1.63 / math.sqrt(len(sizes)) and test.pvalue > 0.99
    assert sizes.mean() == pytest.approx(d, rel=1e-3) and np.allclose(floor, d, rtol=1e-5)
    # the sizes the plan drew, every one (the dump prints 6 significant digits)
    assert np.allclose(np.sort(sizes), np.sort(plan.grain_diameters), rtol=1e-5)


@pytest.mark.filterwarnings("ignore:the bed was still moving")
def test_contact_snapshots_of_a_run_balance_the_traced_torque(tmp_path, capsys):
    """A scene that asks for contact snapshots gets them at its measured times only, and the
    torque about the axis summed from the plate-grain contacts of each snapshot equals the
    trace's contact torque at that step (the same forces, summed another way). The dump
    re-evaluates each contact with the step's final velocities, the trace sums the forces of the
    step (velocities half a step older): they differ by the damping, so the grains here are
    elastic (restitution 1, no damping) and the two must agree to round-off."""
    from couette_dem.cli import main

    scene, text = scenes.scene(scenes.TINY_BED, output__contacts_every=0.1, grains__restitution=1.0)
    out = tmp_path / "run"
    run_scene(scene, out, scene_text=text, progress=False, plot=False)
    plan = make_plan(scene)
    snaps = dumps.read_snapshots(out / deck.CONTACTS_FILE)
    steps = [s.step for s in snaps]
    every = plan.contacts_every
    # at the multiples of the interval within the measuring stage, each one a trace sample
    first = (plan.measure_start_step // every + 1) * every
    assert steps == list(range(first, plan.measure_end_step + 1, every))
    assert all(step % plan.sample_every == 0 for step in steps)
    assert main(["contacts", str(out), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["n_snapshots"] == len(steps) == 3
    assert res["n_contacts_mean"] > plan.n_grains  # a bed under load: more contacts than grains
    assert abs(res["torque_check"]["relative_error"]) < 1e-9
