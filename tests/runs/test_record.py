"""A run folder opened as one typed record (:mod:`couette_dem.runs.record`), old folders
included (:mod:`couette_dem.runs.provenance`), and the trace's columns declared once by their
reader (:mod:`couette_dem.engine.trace`)."""

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from couette_dem.analysis import storage
from couette_dem.common.errors import ReadError
from couette_dem.engine import deck, trace
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.provenance import BedRecord, BranchRecord, Invocation, Preparation, Provenance
from couette_dem.runs.record import RunCost, RunRecord, beds_core_seconds, total_core_seconds
from couette_dem.scene.plan import make_plan
from tests import scenes

DATA = Path(__file__).parents[1] / "data"
#: a calibration run written before the record existed (tests/data/run_folder_v1/README)
V1 = DATA / "run_folder_v1"
#: an older run folder: no bed entry, no monitor or peak memory, stage markers as stages
OLDER = DATA / "contacts"


def _raw(folder: Path) -> dict:
    return json.loads((folder / "provenance.json").read_text())


def test_a_folder_of_today_opens_to_its_record():
    raw = _raw(V1)
    record = RunFolder(V1).record()
    assert isinstance(record, RunRecord) and record.path == V1 and record.finished
    assert record.scene == RunFolder(V1).scene() and record.scene.run.measure_time == 0.5
    prov = record.provenance
    assert prov.engine_version.startswith("LIGGGHTS-PUBLIC 3.8") and prov.scene_sha256 == raw["scene_sha256"]
    assert prov.extra == {} and record.bed is None and record.branch is None and prov.frozen_base is None
    plan = make_plan(record.scene)
    assert record.plan.timestep == plan.timestep and record.plan.n_atoms == plan.n_atoms == record.plan.n_plate
    assert record.plan.n_samples == plan.n_samples == 500 and record.plan.n_grains == 0
    (inv,) = record.invocations
    assert inv.argv[inv.argv.index("-in") + 1] == deck.DECK_FILE and inv.argv == tuple(raw["invocations"][0]["argv"])
    assert inv.wall_time_s == raw["invocations"][0]["wall_time_s"] > 0 and inv.first_step == 0
    assert inv.atom_steps == plan.n_atoms * plan.measure_run_steps and inv.peak_rss_mb > 0
    assert inv.ranks is None and inv.returncode is None  # stored since: None in a folder of before
    assert inv.monitor.samples == 0 and inv.monitor.overlap_limit > 0
    cost = record.cost()
    assert cost == RunCost(inv.wall_time_s, 1, inv.wall_time_s, float(inv.atom_steps))
    tr = record.trace()
    assert list(tr.data) == list(trace.UNITS) and len(tr) == 20
    np.testing.assert_array_equal(tr["spring_torque"], tr.attrs["spring_constant"] * tr["deflection"])


def test_an_older_folder_opens_with_what_it_lacks_none():
    raw = _raw(OLDER)
    record = RunFolder(OLDER).record()
    assert "bed" not in raw and record.bed is None and record.finished
    assert record.plan.n_grains == 445 == raw["cell_data"]["n_grains"] and record.plan.n_floor == 0
    assert record.provenance.stages["COUETTE_LAID"]["plate_z"] > 0
    (inv,) = record.invocations
    assert inv.monitor is None and inv.peak_rss_mb is None and inv.atom_steps == raw["invocations"][0]["atom_steps"]
    assert record.cost().core_seconds == raw["wall_time_s"] * raw["ranks"] and record.cost().bed_key is None


def test_the_bed_stages_read_typed():
    """A run's ``stages`` (its bed's report: the shipped demo bed's here) read as a
    :class:`Preparation`; an older folder's stage markers give None for each."""
    from couette_dem.beds.store import SHIPPED

    (bed_json,) = SHIPPED.glob("*/bed.json")
    report = json.loads(bed_json.read_text())["report"]
    prepared = Provenance(stages=report).preparation
    assert prepared.settled is report["settle"]["settled"] and prepared.plate_landed is report["lay"]["landed"]
    assert prepared.rms_speed == report["settle"]["rms_speed"] > 0
    assert prepared.settle_wall_time_s == report["settle"]["wall_time_s"] > 0
    assert RunFolder(OLDER).record().provenance.preparation == Preparation()


def test_provenance_written_again_keeps_every_key(tmp_path):
    raw = {**_raw(V1), "note": {"by": "hand"}}
    prov = Provenance.from_json(raw)
    assert prov.extra == {"note": {"by": "hand"}}
    assert json.loads(json.dumps(prov.to_json())) == raw  # nothing dropped, nothing added
    older = _raw(OLDER)
    back = Provenance.from_json(older).to_json()
    assert {k: v for k, v in back.items() if k != "bed"} == older and back["bed"] is None
    inv = Invocation.from_json(older["invocations"][0])
    assert inv.argv == tuple(older["invocations"][0]["argv"])


def test_a_broken_provenance_is_refused_naming_the_file(tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(V1, folder)
    (folder / "provenance.json").write_text(json.dumps({**_raw(V1), "bed": {"key": "k"}}))
    with pytest.raises(ReadError, match=r"provenance.json: an entry is not of the provenance's layout"):
        RunFolder(folder).record()
    (folder / "provenance.json").write_text("[1, 2]")
    with pytest.raises(ReadError, match="not a JSON object"):
        RunFolder(folder).record()
    with pytest.raises(ReadError, match="is not a run folder"):
        RunFolder(tmp_path / "nothing").record()


def test_the_cost_counts_a_bed_once_and_a_branch_pays_none():
    scene, _ = scenes.scene(scenes.TINY_BED)
    report = {"settle": {"wall_time_s": 30.0}, "lay": {}, "preshear": {"wall_time_s": 12.0}}
    bed = BedRecord("abc", Path("/beds/abc"), 1000, 0.1, report)
    prov = Provenance(ranks=2, derived={"n_atoms": 50}, bed=bed, wall_time_s=10.0, invocations=(Invocation(),))
    trunk = RunRecord(Path("/x/seed_1"), scene, prov).cost()
    assert bed.wall_time_s == 42.0 and bed.origin == "prepared"
    assert trunk.core_seconds == 20.0 and trunk.bed_core_seconds == 84.0 and trunk.bed_atom_steps == 50_000
    sibling = RunRecord(Path("/x/seed_2"), scene, replace(prov, wall_time_s=11.0)).cost()
    branch = RunRecord(Path("/x/seed_3"), scene, replace(prov, branch=_branch())).cost()
    assert branch.bed_key is None and branch.bed_core_seconds == 0.0
    assert beds_core_seconds([trunk, sibling, branch]) == 84.0
    assert total_core_seconds([trunk, sibling, branch]) == 20.0 + 22.0 + 20.0 + 84.0
    timed_bed = BedRecord(
        "abc", Path("/beds/abc"), 1000, 0.1, {**report, "settle": {"wall_time_s": 30.0, "cpu_time_s": 55.0}}
    )
    timed_bed = replace(timed_bed, report={**timed_bed.report, "preshear": {"wall_time_s": 12.0, "cpu_time_s": 20.0}})
    assert RunRecord(Path("/x/s"), scene, replace(prov, bed=timed_bed)).cost().bed_core_seconds == 75.0
    half = replace(timed_bed, report={**timed_bed.report, "preshear": {"wall_time_s": 12.0}})  # a stage without it
    assert RunRecord(Path("/x/s"), scene, replace(prov, bed=half)).cost().bed_core_seconds == 84.0
    resumed = replace(prov, invocations=(Invocation(ranks=2, wall_time_s=4.0), Invocation(ranks=4, wall_time_s=6.0)))
    assert RunRecord(Path("/x/r"), scene, resumed).cost().core_seconds == 4.0 * 2 + 6.0 * 4
    # the engines' CPU time where recorded (a shared machine's wall time overstates it), else wall x ranks
    timed = (Invocation(ranks=2, wall_time_s=4.0, cpu_time_s=3.1), Invocation(ranks=2, wall_time_s=6.0, killed=True))
    assert RunRecord(Path("/x/r"), scene, replace(prov, invocations=timed)).cost().core_seconds == 3.1 + 6.0 * 2


def _branch():
    return BranchRecord("/x/seed_1", 1, 3, 900, 0.01, 1e-4)


def test_the_trace_columns_are_declared_once_by_their_reader():
    assert storage.TRACE_DATASETS == trace.UNITS and tuple(trace.UNITS) == tuple(c.name for c in trace.COLUMNS)
    assert {c.name for c in trace.COLUMNS} == {c.name for c in trace.PRINTED if c is not trace.STEP} | {
        c.name for c in trace.DERIVED
    }
    assert all(c.variable for c in trace.PRINTED) and not any(c.variable for c in trace.DERIVED)
    plan = make_plan(scenes.scene(scenes.CALIBRATION)[0])
    text = deck.render_inputs(plan, None).files[deck.DECK_FILE]
    line = next(ln for ln in text.splitlines() if ln.startswith("fix             trace"))
    assert trace.print_line() in line


def test_the_pages_trace_schema_is_the_declaration():
    page = (Path(__file__).parents[2] / "docs" / "runs.md").read_text()
    table = page.split("## Trace schema")[1].split("\n\n")[2]
    rows = [ln.split("|")[1:3] for ln in table.splitlines()[2:]]
    assert {name.strip(" `"): unit.strip() for name, unit in rows} == trace.UNITS


def test_the_cost_model_learns_the_engines_own_time_not_the_machines_other_work():
    """An invocation that ran beside other work took longer on the clock than its engines ran:
    10 s of wall time on 2 ranks with 10 s of CPU time is 5 s of the engine's own; one that did
    not record CPU time (older folders, a killed invocation) counts its wall time."""
    from couette_dem.runs.run import engine_rate

    contended = Invocation(ranks=2, wall_time_s=10.0, cpu_time_s=10.0, atom_steps=6_000_000)
    older = Invocation(ranks=2, wall_time_s=4.0, atom_steps=3_000_000)
    assert engine_rate([contended], 2) == pytest.approx(6e6 / 5.0)
    assert engine_rate([contended, older], 2) == pytest.approx(9e6 / 9.0)
    assert engine_rate([Invocation(ranks=None, wall_time_s=3.0, cpu_time_s=6.0, atom_steps=6)], 2) == 2.0
    assert engine_rate([Invocation(argv=("liggghts",))], 1) is None
