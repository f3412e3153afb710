"""The demo's bed shipped with the package: found by its key, used only by the engine build
that wrote it, and a real run starts from it."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from couette_dem.beds import store
from couette_dem.beds.prepare import ensure_bed
from couette_dem.common.files import BED_JSON
from couette_dem.engine.runner import EngineProfile
from couette_dem.runs.run import run_scene
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scripts" / "demo.toml"


def demo_data() -> tuple[dict, str]:
    return config.read_scene_file(DEMO)


def test_the_demo_bed_is_shipped_under_its_key():
    key = store.bed_key(make_plan(config.load_scene(DEMO)))
    folder = store.SHIPPED / key
    assert store.load_bed(folder) is not None, (
        f"no shipped bed {key} for scripts/demo.toml: run python3 scripts/ship_demo_bed.py and "
        "delete the stale folder in couette_dem/beds/shipped"
    )
    meta = json.loads((folder / BED_JSON).read_text())
    assert meta["key"] == key
    assert meta["inputs"] == json.loads(json.dumps(store.bed_inputs(make_plan(config.load_scene(DEMO))), default=float))
    assert meta["engine_version"].startswith("LIGGGHTS")
    # pre-sheared to a steady height, and a torque whose drift between the last two chunks is
    # inside the tolerance (the equivalence test itself may be undecided: bed.json says so)
    pre = meta["report"]["preshear"]
    assert pre["height_verdict"] == "stationary"
    assert abs(pre["torque_drift"]) < pre["torque_test"]["rtol"]
    # only the demo's bed is shipped, and nothing but its two files
    assert sorted(p.name for p in store.SHIPPED.iterdir()) == [key]
    assert sorted(p.name for p in folder.iterdir()) == sorted(store.SHIPPED_FILES)


def test_a_shipped_bed_is_refused_by_another_engine_build():
    key = store.bed_key(make_plan(config.load_scene(DEMO)))
    made_by = json.loads((store.SHIPPED / key / BED_JSON).read_text())["engine_version"]
    folder, why = store.shipped_bed(key, made_by)
    assert folder == store.SHIPPED / key and why == ""
    folder, why = store.shipped_bed(key, "LIGGGHTS-PUBLIC 3.8.0, compiled another day")
    assert folder is None
    assert key in why and made_by in why and "prepared afresh" in why
    assert store.shipped_bed("0" * 20, made_by) == (None, "")


@pytest.mark.engine
def test_this_engine_wrote_the_shipped_bed():
    key = store.bed_key(make_plan(config.load_scene(DEMO)))
    made_by = json.loads((store.SHIPPED / key / BED_JSON).read_text())["engine_version"]
    assert EngineProfile().version() == made_by, (
        "the installed liggghts is not the build that wrote the shipped demo bed, so the demo "
        "prepares its bed afresh: run python3 scripts/ship_demo_bed.py"
    )


@pytest.mark.engine
def test_a_run_starts_from_the_shipped_bed(tmp_path):
    data, _ = demo_data()
    # the measuring schedule is not part of the bed's key: a few ms from the same bed
    data["run"].update(spinup_time=0.0, measure_time=0.01)
    data["output"] = {}
    data["numerics"]["ranks"] = 1
    text = config.dumps_toml(data)
    scene = config.scene_from_dict(data)
    plan = make_plan(scene)
    key = store.bed_key(plan)
    beds = tmp_path / "beds"
    bed = ensure_bed(plan, store=beds, progress=False)
    assert bed.origin == "shipped" and bed.key == key
    assert (beds / key / "bed.restart").read_bytes() == (store.SHIPPED / key / "bed.restart").read_bytes()
    out = run_scene(scene, tmp_path / "run", scene_text=text, progress=False, plot=False, beds=beds)
    prov = json.loads((out.folder / "provenance.json").read_text())
    assert prov["bed"]["origin"] == "shipped" and prov["bed"]["key"] == key
    with h5py.File(out.trace_path) as f:
        time = np.asarray(f["trace/time"])
        height = np.asarray(f["trace/plate_height"])
    assert len(time) >= 9  # 1 kHz over 10 ms
    # the plate rests where the shipped bed's preparation left it: no jump at the restart
    assert np.ptp(height) < 0.05 * scene.grains.diameter, height
    shutil.rmtree(beds)
