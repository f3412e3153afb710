"""The split of the annulus among MPI ranks: the ring's area per brick against an exact
integral, and the grid and the atoms per rank against the engine's own decomposition."""

import math
import re
import subprocess

import numpy as np
import pytest
from scipy import integrate

from couette_dem.engine import decomposition
from couette_dem.engine.runner import EngineProfile
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan

BOX = (-0.054, 0.054, -0.054, 0.054, -0.004, 0.02)
INNER, OUTER = 0.03, 0.05


def _disc_in_rectangle(radius, x0, x1, y0, y1):
    """Exact area (m2) of the disc of ``radius`` about the origin inside a rectangle."""

    def height(x):
        s = math.sqrt(max(radius * radius - x * x, 0.0))
        return max(0.0, min(y1, s) - max(y0, -s))

    lo, hi = max(x0, -radius), min(x1, radius)
    if hi <= lo:
        return 0.0
    return integrate.quad(height, lo, hi, limit=200, points=[p for p in (0.0,) if lo < p < hi])[0]


def _exact_imbalance(px, py):
    xs = np.linspace(BOX[0], BOX[1], px + 1)
    ys = np.linspace(BOX[2], BOX[3], py + 1)
    areas = [
        _disc_in_rectangle(OUTER, xs[i], xs[i + 1], ys[j], ys[j + 1])
        - _disc_in_rectangle(INNER, xs[i], xs[i + 1], ys[j], ys[j + 1])
        for i in range(px)
        for j in range(py)
    ]
    return max(areas) / np.mean(areas)


@pytest.mark.parametrize("grid", [(1, 1), (2, 2), (4, 4), (2, 8), (8, 2), (1, 16), (3, 5)])
def test_the_rings_share_per_brick_is_the_exact_areas(grid):
    assert decomposition.imbalance(*grid, BOX, INNER, OUTER) == pytest.approx(_exact_imbalance(*grid), rel=5e-3)


def test_the_engines_own_grid_is_the_least_surface_with_pz_one():
    # a square, flat box: the squarest grid of the plane; a box twice as long in x: more cuts in x
    assert decomposition.engine_grid(16, BOX) == (4, 4)
    assert decomposition.engine_grid(8, BOX) in {(2, 4), (4, 2)}
    long_box = (-0.2, 0.2, -0.1, 0.1, 0.0, 0.02)
    assert decomposition.engine_grid(8, long_box) == (4, 2)
    assert decomposition.engine_grid(1, BOX) == (1, 1)


def test_the_deck_keeps_the_engines_grid_up_to_eight_ranks_and_takes_two_columns_beyond():
    data, _ = config.read_scene_file("scripts/paper_cell.toml")
    lines = {}
    for ranks in (1, 2, 4, 8, 16, 32):
        data["numerics"]["ranks"] = ranks
        plan = make_plan(config.scene_from_dict(data))
        lines[ranks] = decomposition.processors_line(plan)
        split = decomposition.decomposition(plan)
        assert split["imbalance"] <= split["engine_imbalance"] + 1e-9
        assert split["atoms_busiest_rank"] == pytest.approx(split["atoms_per_rank"] * split["imbalance"])
    # two columns (or rows: the ring is symmetric) of ranks / 2 bricks
    assert {k: v for k, v in lines.items() if k <= 8} == {1: "1 1 1", 2: "* * 1", 4: "* * 1", 8: "* * 1"}
    assert lines[16] in {"2 8 1", "8 2 1"} and lines[32] in {"2 16 1", "16 2 1"}


def _engine_split(tmp_path, grid: str, ranks: int) -> tuple[tuple[int, int], float, float]:
    """Run the engine on ``ranks`` ranks with 200,003 atoms spread at random over the ring: its
    processor grid, its busiest rank's atoms over the mean (the log's Nlocal line) and its
    ghost atoms over the owned ones (Nghost over Nlocal)."""
    deck = tmp_path / "in.split"
    deck.write_text(
        "units si\natom_style granular\natom_modify map array\nboundary f f f\nnewton off\n"
        "communicate single vel yes\n"
        f"processors {grid}\n"
        f"region box block {' '.join(str(v) for v in BOX)} units box\ncreate_box 1 box\n"
        f"region outer cylinder z 0 0 {OUTER} 0 0.01 units box\n"
        f"region inner cylinder z 0 0 {INNER} 0 0.01 side out units box\n"
        "region ring intersect 2 outer inner\n"
        # this build reads one number as both the count and the seed (a prime above 10,000)
        "create_atoms 1 random 200003 200003 ring\nset group all diameter 0.002\n"
        "neighbor 0.0005 bin\natom_modify sort 0 0.0\npair_style none\nrun 0\n"
    )
    profile = EngineProfile()
    out = subprocess.run(
        profile.argv(deck, ranks, log=str(tmp_path / "log.split")),
        cwd=tmp_path,
        env=profile.environment(ranks),
        capture_output=True,
        text=True,
        timeout=240,
    ).stdout
    px, py = (int(n) for n in re.search(r"(\d+) by (\d+) by 1 MPI processor grid", out).groups())
    ave, most = (float(v) for v in re.search(r"Nlocal:\s+(\S+) ave (\S+) max", out).groups())
    ghosts = float(re.search(r"Nghost:\s+(\S+) ave", out).group(1))
    return (px, py), most / ave, ghosts / ave


@pytest.mark.engine
def test_the_engine_splits_the_ring_as_predicted(tmp_path):
    # the engine's own choice, and the two-column grid the deck asks for beyond 8 ranks
    own, own_imbalance, own_halo = _engine_split(tmp_path, "* * 1", 16)
    assert own == decomposition.engine_grid(16, BOX)
    columns, columns_imbalance, columns_halo = _engine_split(tmp_path, "2 8 1", 16)
    assert columns == (2, 8)
    # 12,500 atoms a rank: the busiest of 16 lies ~2 % above its share by chance
    assert own_imbalance == pytest.approx(decomposition.imbalance(*own, BOX, INNER, OUTER), rel=0.04)
    assert columns_imbalance == pytest.approx(decomposition.imbalance(2, 8, BOX, INNER, OUTER), rel=0.04)
    assert columns_imbalance < own_imbalance / 1.08
    # the halo: without a pair style the engine's ghost cut-off is not the granular one, so
    # compare how it grows from one grid to the other (1.22-1.27 for cut-offs of 0.5-2.5 mm)
    predicted = [decomposition.halo(*g, BOX, INNER, OUTER, 0.0012) for g in (own, (2, 8))]
    assert columns_halo / own_halo == pytest.approx(predicted[1] / predicted[0], rel=0.05)
