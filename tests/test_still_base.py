"""A still base (``cell.frozen_below``) with the real engine: the frozen grains stay where the
prepared bed left them, the moving grains rest on them, the run completes, and a resumed run
keeps the same base."""

from dataclasses import replace

import numpy as np
import pytest

from couette_dem.analysis import storage
from couette_dem.bench import still_base
from couette_dem.common.files import PARTICLES_FILE, RESTART_DIR
from couette_dem.engine import dumps, readers
from couette_dem.engine.job import EngineJob
from couette_dem.engine.runner import EngineProfile
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.run import run_scene
from couette_dem.scene.plan import make_plan

from . import scenes

pytestmark = pytest.mark.engine


def test_frozen_grains_do_not_move_and_the_run_completes(tmp_path):
    scene, text = scenes.scene(
        scenes.TINY_BED,
        cell__fill_height=0.006,
        cell__frozen_below=1.0,
        run__settle_time=0.2,
        run__lay_time=0.15,
        run__spinup_time=0.0,
        run__measure_time=0.1,
        output__particles_every=0.05,
    )
    plan = make_plan(scene)
    out = tmp_path / "run"
    run_scene(scene, out, scene_text=text, progress=False, plot=False)
    assert len(storage.read_trace(out)) == plan.n_samples
    frozen = RunFolder(out).record().provenance.frozen_base
    assert frozen["n_frozen"] + frozen["n_moving"] == plan.n_grains
    # the bottom layer (centres below one diameter): near the plan's estimate
    assert 0.5 * plan.n_frozen_grains < frozen["n_frozen"] < 1.5 * plan.n_frozen_grains
    snaps = list(dumps.iter_snapshots(out / PARTICLES_FILE))
    assert len(snaps) >= 2
    first, last = (dict(zip(s.columns, s.data[np.argsort(s.data[:, 0])].T)) for s in (snaps[0], snaps[-1]))
    free = first["id"] > plan.n_plate + plan.n_floor
    base = free & (first["type"] == 3)
    assert base.sum() == frozen["n_frozen"] and np.all(first["z"][base] < plan.frozen_height)
    for key in ("x", "y", "z", "vx", "vy", "vz"):
        assert np.array_equal(first[key][base], last[key][base]), key
    assert not np.any(np.abs(last["vz"][base]) > 0)
    # the moving grains rest on the base: none below it, and the bed does not sink
    moving = free & (first["type"] == 2)
    assert moving.sum() == frozen["n_moving"]
    assert abs(last["z"][moving].mean() - first["z"][moving].mean()) < 0.01 * scene.grains.diameter
    # the still-base benchmark's check of the base (couette_dem.bench.still_base) says the same
    check = still_base.base_check(out, plan.n_plate + plan.n_floor)
    assert (check["n_frozen"], check["n_moving"]) == (frozen["n_frozen"], frozen["n_moving"])
    assert check["frozen_max_displacement"] == check["frozen_max_speed"] == 0.0
    assert check["lowest_moving_centre"] >= 0.5 * scene.grains.diameter
    # and its profile, the package's: one-diameter bands of the moving grains, faster toward the plate
    bands = still_base.velocity_profile(out)
    d = scene.grains.diameter
    assert len(bands) >= 2 and [round(b["z_low"] / d, 9) for b in bands] == list(range(len(bands)))
    assert bands[0]["fraction_of_plate"] < bands[-1]["fraction_of_plate"] and 0.5 < bands[-1]["fraction_of_plate"] < 1.5
    # a resumed run keeps the same grains frozen (types and groups come from its restart file)
    # and counts them with the moving ones (its watch stops a run that lost grains)
    step, restart = readers.restart_files(out / RESTART_DIR)[-1]
    bed = RunFolder(out).record().bed.bed()
    longer = make_plan(replace(scene, run=replace(scene.run, measure_time=0.11)))
    job = EngineJob.resume(longer, restart.relative_to(out), step, bed)
    result = job.run(out, EngineProfile(), progress=False)
    assert "COUETTE_DONE" in result.markers and "COUETTE_FROZEN" not in result.markers
    assert f"{frozen['n_moving']} atoms in group grains" in result.launch.output
    assert result.monitor["samples"] > 0
