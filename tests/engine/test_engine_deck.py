"""Faults of the deck that change results silently, each checked with the real engine; and the
stability monitor that stops a run going bad.

- Lost atoms: a later ``thermo_style`` drops ``thermo_modify lost error``, and the engine's
  default ignores lost atoms; a grain that leaves the box must stop the run.
- Fix order: fixes are set up in the order they are defined and ``fix rigid`` sums the forces
  on its beads in its setup, so a spring force fix defined after it is missing from the first
  half-step of every ``run`` command. A run split in two, and a run resumed from a restart
  file, must then equal the uninterrupted run to round-off.
"""

import json

import numpy as np
import pytest

from couette_dem.analysis import storage
from couette_dem.beds.prepare import ensure_bed
from couette_dem.beds.store import bed_key
from couette_dem.common.errors import EngineError, UnstableRunError
from couette_dem.common.files import PROVENANCE, RESTART_DIR
from couette_dem.engine import deck, readers
from couette_dem.engine.job import read_trace
from couette_dem.engine.runner import EngineProfile, launch
from couette_dem.runs.run import run_scene
from couette_dem.scene.plan import make_plan
from tests import scenes

pytestmark = pytest.mark.engine


def _run_deck(folder, plan, edit):
    """Write the plan's inputs into ``folder`` with ``edit(deck_text)`` applied, run, read the trace.
    A scene with grains is measured from its prepared bed (made first, in the session's store)."""
    folder.mkdir(parents=True)
    (folder / RESTART_DIR).mkdir()
    bed = ensure_bed(plan, progress=False) if plan.has_grains else None
    inputs = deck.render_inputs(plan, bed)
    inputs.files[deck.DECK_FILE] = edit(inputs.files[deck.DECK_FILE])
    inputs.write(folder)
    launch(EngineProfile(), deck.DECK_FILE, folder, progress=False, timeout=300)
    return read_trace(plan, folder / deck.TRACE_TEXT, start_step=plan.measure_start_step)


def _measure_line(plan):
    return f"run             {plan.steps['measure']}\n"


@pytest.mark.filterwarnings("ignore:the bed was still moving")  # a short settle: the test is the loss
def test_a_grain_leaving_the_box_mid_run_stops_the_run(tmp_path):
    scene, _ = scenes.scene(
        scenes.TINY_BED, run__settle_time=0.05, run__lay_time=0.01, run__spinup_time=0.0, run__measure_time=0.02
    )
    plan = make_plan(scene)
    n = plan.steps["measure"]
    # the last grain is thrown down through the floor half-way through the measuring stage:
    # 500 m/s carries it past the floor wall and out of the box within one step
    throw = f"run             {n // 2}\nset             atom {plan.n_atoms} vz -500.0\nrun             {n - n // 2}\n"
    with pytest.raises(EngineError) as info:
        _run_deck(tmp_path / "run", plan, lambda text: text.replace(_measure_line(plan), throw))
    err = info.value
    assert "Lost atoms" in err.engine_message and "left the simulation box" in str(err)
    assert err.deck_line == f"run             {n - n // 2}"


def test_a_run_split_in_two_equals_the_uninterrupted_run(tmp_path):
    scene, _ = scenes.scene(scenes.CALIBRATION, run__measure_time=0.6)
    plan = make_plan(scene)
    n = plan.steps["measure"]
    whole = _run_deck(tmp_path / "whole", plan, lambda text: text)
    split = _run_deck(
        tmp_path / "split",
        plan,
        lambda text: text.replace(_measure_line(plan), f"run             {n // 2}\nrun             {n - n // 2}\n"),
    )
    assert len(split["deflection"]) == len(whole["deflection"]) == plan.n_samples
    amplitude = np.max(np.abs(whole["deflection"]))
    # the plate oscillates with the analytic amplitude omega0 sqrt(I / kappa)
    assert amplitude == pytest.approx(scene.drive.omega * (plan.inertia / scene.drive.spring_constant) ** 0.5, rel=0.01)
    assert np.max(np.abs(split["deflection"] - whole["deflection"])) <= 1e-12 * amplitude
    assert np.max(np.abs(split["omega"] - whole["omega"])) <= 1e-12 * np.max(np.abs(whole["omega"]))


def test_a_resumed_run_equals_the_uninterrupted_run(tmp_path):
    # restart files every 0.25 s of a 0.6 s run: the newest, at 0.5 s, is where a kill resumes
    scene, text = scenes.scene(scenes.CALIBRATION, run__measure_time=0.6, run__restart_interval=0.25)
    out = tmp_path / "run"
    run_scene(scene, out, scene_text=text, progress=False, plot=False)
    whole = storage.read_trace(out)
    # what a kill after the last restart file leaves behind: no trace.h5, an unfinished provenance
    (out / "trace.h5").unlink()
    prov = json.loads((out / PROVENANCE).read_text())
    del prov["finished"]
    (out / PROVENANCE).write_text(json.dumps(prov))
    restart_step = readers.restart_files(out / RESTART_DIR)[-1][0]
    plan = make_plan(scene)
    assert plan.measure_start_step < restart_step < plan.measure_end_step
    outcome = run_scene(scene, out, scene_text=text, resume=True, progress=False, plot=False)
    assert outcome.resumed_from_step == restart_step
    resumed = storage.read_trace(out)
    assert np.array_equal(resumed["time"], whole["time"])
    amplitude = np.max(np.abs(whole["deflection"]))
    assert np.max(np.abs(resumed["deflection"] - whole["deflection"])) <= 1e-9 * amplitude


#: the spring as it was: one force fix for the three drivers, reading the marker's position by
#: ID (a global sum over the ranks) twice per force component every step
GLOBAL_LOOKUP_SPRING = """group           drivers id {ids}
variable        fs equal v_kappa*v_delta/(3.0*{r_d})
variable        fx_spring atom -v_fs*y/{r_d}
variable        fy_spring atom v_fs*x/{r_d}
fix             spring drivers addforce v_fx_spring v_fy_spring 0.0
"""


def _global_lookup_spring(plan, text):
    lines = text.splitlines(keepends=True)
    first = next(i for i, ln in enumerate(lines) if ln.startswith("variable        d1 atom"))
    last = next(i for i, ln in enumerate(lines) if ln.startswith("fix             spring3 driver3"))
    old = GLOBAL_LOOKUP_SPRING.format(ids=" ".join(map(str, plan.driver_ids)), r_d=repr(plan.driver_radius))
    return "".join(lines[:first]) + old + "".join(lines[last + 1 :])


def test_each_driver_reads_its_own_deflection_as_the_marker_lookup_did(tmp_path):
    """The drivers' own positions give the spring force that the marker's looked-up position gave."""
    scene, _ = scenes.scene(scenes.CALIBRATION, run__measure_time=0.6)
    plan = make_plan(scene)
    own = _run_deck(tmp_path / "own", plan, lambda text: text)
    looked_up = _run_deck(tmp_path / "lookup", plan, lambda text: _global_lookup_spring(plan, text))
    amplitude = np.max(np.abs(own["deflection"]))
    assert amplitude == pytest.approx(scene.drive.omega * (plan.inertia / scene.drive.spring_constant) ** 0.5, rel=0.01)
    assert np.max(np.abs(own["deflection"] - looked_up["deflection"])) <= 1e-9 * amplitude


def test_a_step_beyond_the_stable_region_is_stopped_by_the_monitor(tmp_path):
    """1.6 Rayleigh times blows the pour up within ~100 steps: the monitor (every step here)
    stops the engine on the overlap, before the grains fly out of the box."""
    scene, _ = scenes.scene(
        scenes.TINY_BED,
        numerics__timestep_fraction=1.6,
        numerics__allow_unmeasured_timestep=True,
        numerics__monitor_interval=1e-6,
        run__sample_rate=500.0,
    )
    plan = make_plan(scene)
    assert plan.monitor_every == 1
    with pytest.raises(UnstableRunError) as info:
        ensure_bed(plan, store=tmp_path / "beds", progress=False)
    err = info.value
    assert "largest overlap reached" in str(err) and "numerics.max_overlap" in str(err)
    assert "1.57 Rayleigh times" in str(err) and "numerics.timestep_fraction" in str(err)
    limit = scene.numerics.max_overlap * scene.grains.diameter
    overlap = float(str(err).split("reached ")[1].split(" m")[0])
    assert overlap > limit
    assert not (tmp_path / "beds" / bed_key(plan)).exists()  # no bed is kept


@pytest.mark.filterwarnings("ignore:the bed was still moving")  # the tiny bed's short settle
def test_the_stable_default_step_passes_the_monitor_and_reports_its_overlaps(tmp_path):
    """At the default step the same pour settles; the largest overlap the monitor saw is that of
    soft grains (E = 10 MPa) landing: between 0.1 % of a diameter and the limit, 20 %."""
    scene, _ = scenes.scene(scenes.TINY_BED, numerics__monitor_interval=0.002)
    plan = make_plan(scene)
    bed = ensure_bed(plan, store=tmp_path / "beds", progress=False)
    monitor = bed.report["settle"]["monitor"]
    settle = bed.report["settle"]  # its engine's CPU time, within its wall time on one rank
    assert 0 < settle["cpu_time_s"] <= 1.05 * settle["wall_time_s"] + 0.5
    assert monitor["samples"] >= plan.steps["settle"] // plan.monitor_every // 2
    assert 1e-3 * scene.grains.diameter < monitor["max_overlap"] < scene.numerics.max_overlap * scene.grains.diameter
    assert 0 < monitor["max_rms_speed"] < monitor["speed_limit"]
