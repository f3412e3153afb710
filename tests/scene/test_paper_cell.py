"""The paper's cell (``scripts/paper_cell.toml``): planned without pouring its ~5e5 grains, its
counts, memory and core-hours with and without its still base in ``check``."""

import json
from pathlib import Path

import pytest

from couette_dem.cli import main
from couette_dem.engine import resources
from couette_dem.presentation.plan_text import plan_rows
from couette_dem.scene import config, derived
from couette_dem.scene.plan import make_plan

SCENE = Path(__file__).resolve().parents[2] / "scripts" / "paper_cell.toml"

#: what check adds to the plan's summary for the paper cell's question
NEW_KEYS = (
    "predicted_neighbor_pairs",
    "predicted_neighbor_pairs_unfrozen",
    "predicted_memory_per_rank",
    "predicted_memory_total",
    "predicted_memory_total_unfrozen",
    "predicted_core_hours",
    "predicted_measure_wall_time_unfrozen",
    "predicted_wall_time_unfrozen",
    "predicted_core_hours_unfrozen",
)


@pytest.fixture(scope="module")
def plan():
    return make_plan(config.load_scene(SCENE))


def test_the_paper_cell_is_the_papers(plan):
    s = plan.scene
    assert (s.cell.inner_radius, s.cell.outer_radius, s.cell.fill_height) == (0.10, 0.18, 0.05)
    assert s.grains.diameter == 0.002 and s.grains.youngs_modulus == 1.0e7  # the balanced preset
    assert s.plate.arrangement == "random" and 0 < s.plate.radial_clearance < s.grains.diameter
    assert s.drive.omega == 0.01 and s.run.sample_rate == 1000.0
    # frozen below 10 d: the top 15 d of the 25 d bed move
    assert plan.frozen_height == pytest.approx(10 * s.grains.diameter)


def test_the_paper_cell_plans_its_counts_without_pouring(plan):
    scene = plan.scene
    assert plan.n_grains == derived.n_grains(scene) == 483_840
    assert plan.n_frozen_grains == derived.n_frozen_grains(scene) == 181_440
    assert plan.n_atoms == plan.n_plate + plan.n_floor + plan.n_grains
    summary = plan.summary()
    assert summary["n_moving_grains_expected"] == 483_840 - 181_440
    assert summary["n_atoms"] == plan.n_atoms > 500_000
    assert "grains" not in vars(plan)  # not poured: no data file was asked for
    # the measuring time holds the shape decision of one Fig. 2 point
    from couette_dem.stats.shape_rule import decision_time

    assert scene.run.measure_time >= decision_time(plan.spring_period)["time"]


def test_the_paper_cells_memory_and_core_hours(plan):
    mem = resources.memory(plan)
    moving = plan.n_grains - plan.n_frozen_grains
    assert mem["pairs"] == round(resources.PAIRS_PER_MOVING_GRAIN * moving) < mem["pairs_unfrozen"]
    ranks = plan.scene.numerics.ranks
    expected = (
        ranks * resources.MEMORY_BASE_MB
        + (resources.MEMORY_PER_ATOM_KB * plan.n_atoms + resources.MEMORY_PER_PAIR_KB * mem["pairs"]) / 1024
    )
    assert mem["total"] == pytest.approx(expected) and mem["per_rank"] == pytest.approx(expected / ranks)
    assert mem["total"] < mem["total_unfrozen"]
    cost = resources.predict(plan, {1: 1.0e6})
    assert cost["core_hours"] == pytest.approx(cost["total"] * ranks / 3600)
    assert cost["core_hours_unfrozen"] == pytest.approx(cost["total_unfrozen"] * ranks / 3600)
    # the still base's grains are free in the measuring run, not in the bed's preparation
    assert cost["measure"] == pytest.approx(
        cost["measure_unfrozen"] * (plan.n_atoms - plan.n_frozen_grains) / plan.n_atoms
    )
    assert cost["total_unfrozen"] - cost["total"] == pytest.approx(cost["measure_unfrozen"] - cost["measure"])


def test_memory_formula_meets_its_calibration():
    """The fit reproduces the peak RSS it was fitted to (tiny bed and demo, serial)."""
    for atoms, pairs, rss in ((3713, 11833, 176.30), (7457, 28928, 181.26)):
        fit = (
            resources.MEMORY_BASE_MB
            + (resources.MEMORY_PER_ATOM_KB * atoms + resources.MEMORY_PER_PAIR_KB * pairs) / 1024
        )
        assert fit == pytest.approx(rss, abs=0.5)


def test_check_json_has_the_new_keys(capsys):
    assert main(["check", str(SCENE), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(NEW_KEYS) <= set(report)
    assert report["n_grains"] == 483_840 and report["n_frozen_grains_expected"] == 181_440
    assert report["predicted_core_hours"] < report["predicted_core_hours_unfrozen"]
    assert report["predicted_neighbor_pairs"] < report["predicted_neighbor_pairs_unfrozen"]
    rows = dict(plan_rows({k: report[k] for k in NEW_KEYS}))
    assert rows["predicted_memory_per_rank"].endswith(" MB") and rows["predicted_core_hours"].endswith(" core-h")
    assert main(["check", str(SCENE)]) == 0
    out = capsys.readouterr().out
    assert "predicted_core_hours_unfrozen" in out and "core-h" in out
