"""The still base's paired equivalence analysis (couette_dem.bench.still_equivalence) on
synthetic pairs of known effect, its tables, and the stick-slip cell of the bench."""

import math
from pathlib import Path

import numpy as np
import pytest
import tomllib
from scipy import stats as sps

from couette_dem.beds.store import bed_key
from couette_dem.bench import still_base, still_pairs
from couette_dem.bench import still_equivalence as eq
from couette_dem.common.errors import ConfigError, ReadError
from couette_dem.presentation import bench_tables
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan

ROOT = Path(__file__).resolve().parents[2]


def _pairs(n, effect, noise, seed=0, skew_effect=0.0):
    """``n`` seeds of unfrozen statistics spread from bed to bed by 30 % (the spread the pairing
    removes), and frozen ones off by ``effect`` (relative) with ``noise`` of their own."""
    rng = np.random.default_rng(seed)
    unfrozen, frozen = {}, {}
    for s in range(1, n + 1):
        bed = 1.0 + 0.3 * rng.standard_normal()
        u = {"std": 0.002 * bed, "mean": 0.04 * bed, "fs_std": 0.0005 * bed, "skewness": -0.5 + 0.5 * (bed - 1)}
        unfrozen[s] = u
        frozen[s] = {
            k: (v + skew_effect + noise * rng.standard_normal() if k == "skewness" else
                v * (1 + effect) * (1 + noise * rng.standard_normal()))
            for k, v in u.items()
        }  # fmt: skip
    return unfrozen, frozen


def test_no_effect_with_small_noise_is_equivalent_at_every_statistic():
    unfrozen, frozen = _pairs(8, 0.0, 0.02)
    table = eq.equivalence(unfrozen, {5.0: frozen})
    tests = table["depths"][0]["tests"]
    assert {name: t["verdict"] for name, t in tests.items()} == dict.fromkeys(eq.STATISTICS, "equivalent")
    assert eq.verdicts(table)["5"]["all"] is True
    for t in tests.values():
        assert t["n"] == 8 and t["seeds"] == tuple(range(1, 9))
        low, high = t["tost_interval"]
        assert -t["margin"] < low < t["mean"] < high < t["margin"]
        assert t["interval"][0] < low and t["interval"][1] > high  # the 95 % interval holds the 90 %
        assert t["seeds_needed"] <= 8 and t["seeds_needed_at_zero"] <= t["seeds_needed"]
    # the pairing removes the beds' 30 % spread: the differences spread by the runs' 2 % only
    assert tests["std"]["sd"] < 0.05 < table["noise"]["std"]["noise"]


def test_a_thirty_percent_std_effect_is_different_and_beyond_the_margin():
    unfrozen, frozen = _pairs(8, 0.30, 0.02, seed=1)
    test = eq.equivalence(unfrozen, {5.0: frozen})["depths"][0]["tests"]["std"]
    assert test["verdict"] == "different" and test["beyond_margin"]
    assert test["interval"][0] > 0.2 and abs(test["mean"] - 0.3) < 0.05
    assert test["seeds_needed"] is None  # no number of seeds brings a 30 % effect inside +-10 %


def test_too_few_seeds_is_undecided_and_says_how_many_are_needed():
    test = eq.paired_test("std", [0.08, -0.05, 0.02], 0.1)  # mean +1.7 %, spread 6.5 %: three seeds
    assert test.verdict == "undecided" and not test.beyond_margin
    assert test.interval[0] < 0 < test.interval[1] and test.tost_interval[1] > 0.1

    # the rule: |mean| + t(0.95, n - 1) sd / sqrt(n) < margin first holds at seeds_needed
    def fits(n, mean):
        return mean + sps.t.ppf(0.95, n - 1) * test.sd / math.sqrt(n) < 0.1

    assert test.seeds_needed > 3 and fits(test.seeds_needed, test.mean) and not fits(test.seeds_needed - 1, test.mean)
    assert fits(test.seeds_needed_at_zero, 0.0) and not fits(test.seeds_needed_at_zero - 1, 0.0)
    # two pairs 3 % either side of no effect: t(0.95, 1) = 6.3 widens the interval past the margin
    two = eq.paired_test("std", [0.03, -0.03], 0.1)
    assert two.verdict == "undecided" and two.tost_interval[1] > 0.15


def test_tost_p_value_is_the_larger_one_sided_one_and_matches_the_interval():
    d = [0.03, -0.02, 0.05, 0.01, 0.04, -0.01]
    t = eq.paired_test("std", d, 0.1)
    se = np.std(d, ddof=1) / math.sqrt(len(d))
    p_low = 1 - sps.t.cdf((np.mean(d) + 0.1) / se, len(d) - 1)
    p_high = sps.t.cdf((np.mean(d) - 0.1) / se, len(d) - 1)
    assert t.p_equivalence == pytest.approx(max(p_low, p_high))
    assert t.verdict == "equivalent" and t.tost_interval[1] < 0.1
    # the same data against a margin its 90 % interval reaches: undecided (it holds 0)
    assert eq.paired_test("std", d, 0.03).verdict == "undecided"


def test_the_seed_noise_interval_of_two_seeds_spans_two_orders_of_magnitude():
    noise = eq.seed_noise("std", [0.00206, 0.00192, None], relative=True)
    assert noise.n == 2
    low, high = noise.noise_interval
    assert low < noise.noise < high and high / low > 70  # chi-square with one degree of freedom
    assert noise.noise == pytest.approx(np.std([0.00206, 0.00192], ddof=1) / np.mean([0.00206, 0.00192]))
    eight = eq.seed_noise("std", list(np.linspace(0.0019, 0.0021, 8)), relative=True)
    assert eight.noise_interval[1] / eight.noise_interval[0] < 4


def test_a_statistic_undefined_in_a_run_drops_that_pair_only():
    unfrozen, frozen = _pairs(6, 0.0, 0.02, seed=3)
    unfrozen[2]["fs_std"] = None  # too few slips in that run
    frozen[4]["fs_std"] = None
    tests = eq.equivalence(unfrozen, {5.0: frozen, 10.0: frozen})["depths"]
    assert [d["moving"] for d in tests] == [5.0, 10.0]
    assert tests[0]["tests"]["fs_std"]["seeds"] == (1, 3, 5, 6) and tests[0]["tests"]["std"]["n"] == 6
    empty = eq.paired_test("fs_std", [], 0.1)
    assert empty.verdict == "undecided" and empty.mean is None and empty.interval is None


@pytest.mark.parametrize(
    ("margins", "alpha", "field"),
    [({"std": -0.1}, 0.05, "margin of std"), ({"kurtosis": 0.1}, 0.05, "margin"), ({}, 0.7, "alpha")],
)
def test_bad_margins_and_levels_are_refused_naming_the_field(margins, alpha, field):
    with pytest.raises(ConfigError) as err:
        eq.equivalence({}, {}, margins=margins, alpha=alpha)
    assert err.value.field == field


def test_the_tables_show_every_depth_and_statistic_with_its_margin():
    unfrozen, frozen = _pairs(8, 0.0, 0.02)
    res = {"layers": 15.0, "equivalence": eq.equivalence(unfrozen, {5.0: frozen, 10.0: frozen}, margins={"std": 0.05})}
    head, rows = bench_tables.equivalence_rows(res)
    assert len(rows) == 2 * len(eq.STATISTICS) and rows[0][0] == "5 d (10 d)" and rows[4][0] == "10 d (5 d)"
    assert [r[2] for r in rows[:4]] == ["±5.0%", "±0.25", "±10.0%", "±10.0%"]
    assert all(r[8] == "equivalent" for r in rows) and "90 % interval (TOST)" in head
    head, rows = bench_tables.noise_rows(res)
    assert len(rows) == len(eq.STATISTICS) and head[-1] == "paired spread, 10 d moving"
    page = bench_tables.still_equivalence(res)
    assert page[-len(eq.STATISTICS) * 2 - 2].startswith("| 5 d (10 d) | std | ±5.0%")
    assert page[-1] == (
        "**Safe for a study of fluctuations** (every statistic equivalent): 5 d, 10 d moving. "
        "**Safe for the mean torque** (and so mu_eff): 5 d, 10 d moving."
    )
    # a depth is safe for fluctuations only if every statistic is equivalent there
    res["equivalence"]["depths"][0]["tests"]["skewness"]["verdict"] = "undecided"
    res["equivalence"]["depths"][1]["tests"]["mean"]["verdict"] = "different"
    assert bench_tables.still_equivalence(res)[-1] == (
        "**Safe for a study of fluctuations** (every statistic equivalent): no depth. "
        "**Safe for the mean torque** (and so mu_eff): 5 d moving."
    )


def test_the_stick_slip_cell_is_scripts_stickslip_fast():
    shipped = tomllib.loads((ROOT / "scripts" / "stickslip_fast.toml").read_text())
    assert still_base.STICK_SLIP == shipped
    scene = still_base.StillBase(layers=15, stick_slip=True).scene(3, 10.0)
    assert scene["cell"]["fill_height"] == pytest.approx(0.03) and scene["cell"]["frozen_below"] == 10.0
    assert scene["drive"]["spring_constant"] == 0.5 and scene["run"]["seed"] == 3
    assert "frozen_below" not in still_base.StillBase(stick_slip=True).scene(3, None)["cell"]


def test_the_bench_refuses_bad_depths_and_margins_before_any_run(tmp_path):
    for setup, field in (
        (still_base.StillBase(layers=15, moving=(1.0,), seeds=2), "moving"),
        (still_base.StillBase(layers=15, moving=(15.0,), seeds=2), "moving"),
        (still_base.StillBase(seeds=1), "seeds"),
    ):
        with pytest.raises(ConfigError) as err:
            still_pairs.still_equivalence(setup, tmp_path / "out")
        assert err.value.field == field
    with pytest.raises(ConfigError):
        still_pairs.still_equivalence(still_base.StillBase(seeds=2), tmp_path / "out", margins={"mean": 0})
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("stick_slip", [False, True])
def test_the_bench_pairs_each_seeds_runs_on_one_bed_and_seeds_on_different_beds(stick_slip):
    # the pairing the equivalence rests on: the still base is no part of the prepared bed
    setup = still_base.StillBase(layers=15, moving=(5.0, 10.0), seeds=3, stick_slip=stick_slip)

    def key(seed, frozen_below):
        return bed_key(make_plan(config.scene_from_dict(setup.scene(seed, frozen_below))))

    per_seed = [{key(seed, None), key(seed, 10.0), key(seed, 5.0)} for seed in (1, 2, 3)]
    assert all(len(keys) == 1 for keys in per_seed) and len(set.union(*per_seed)) == 3


def test_the_bench_hands_over_its_result_as_each_seed_ends(tmp_path, monkeypatch):
    """The orchestration alone (each seed's runs stood in by their statistics): the result of
    the seeds finished so far after each seed from the second on, in seed order, and the whole
    one at the end; the same analysis as of the seeds given at once."""
    unfrozen, frozen = _pairs(4, 0.0, 0.02, seed=5)

    def run(stats, seed, frozen_below):
        wall = 10.0 if frozen_below is None else 4.0 if seed != 2 else 1.0  # seed 2's frozen run: resumed
        return {"seed": seed, "frozen_below": frozen_below, "wall_time": wall, "bed_key": f"bed{seed}"} | {
            "stats": stats,
            "n_grains": 1234,
            "resumed": seed == 2 and frozen_below is not None,
        }

    def seed_pairs(setup, seed, out, beds):
        return {
            "unfrozen": run(unfrozen[seed], seed, None),
            "frozen": {m: run(frozen[seed], seed, setup.layers - m) for m in setup.moving},
        }

    monkeypatch.setattr(still_pairs, "_seed_pairs", seed_pairs)
    setup = still_base.StillBase(layers=15, moving=(5.0,), seeds=4)
    seen = []
    res = still_pairs.still_equivalence(setup, tmp_path / "out", jobs=2, on_seeds=seen.append)
    assert [r["seeds_done"] for r in seen] == [2, 3] and res["seeds_done"] == 4 and res["seeds"] == 4
    for partial in seen:
        seeds = [r["unfrozen"]["seed"] for r in partial["runs"]]
        assert seeds == sorted(seeds) and partial["n_grains"] == 1234
        n = partial["seeds_done"]
        first = {s: unfrozen[s] for s in seeds}
        again = eq.equivalence(first, {5.0: {s: frozen[s] for s in seeds}})
        assert partial["equivalence"] == again and partial["equivalence"]["depths"][0]["tests"]["std"]["n"] == n
    assert res["equivalence"] == eq.equivalence(unfrozen, {5.0: frozen})
    assert res["paired_beds"] == {"one_bed_per_seed": True, "beds_differ_between_seeds": True}
    # the resumed run recorded only its last invocation's time: its pair is no wall-time ratio
    assert res["wall_time_ratio"]["5"] == pytest.approx({"mean": 0.4, "min": 0.4, "max": 0.4})
    assert res["wall_time_pairs_left_out"] == 1
    assert "(1 pair(s) left out: a run of theirs was resumed" in bench_tables.still_equivalence(res)[0]
    page = bench_tables.still_equivalence(seen[0])[0]
    assert "2 (of 4 planned) seeds" in page and ", 4 seeds," in bench_tables.still_equivalence(res)[0]


class _Record:
    def __init__(self, scene, finished, first_step=0):
        self.scene, self.finished, self.bed = scene, finished, None
        self.provenance = type("P", (), {"wall_time_s": 12.0})()
        self.plan = type("Plan", (), {"n_grains": 99})()
        self.invocations = [type("I", (), {"first_step": first_step})()]


@pytest.mark.parametrize(
    ("found", "measured", "resumed"),
    [
        (None, {"resume": False}, False),  # nothing there: run from the start
        ("same, unfinished", {"resume": True}, True),  # a run stopped mid-way: continued
        ("same, finished", None, False),  # kept: nothing run twice
        ("other scene", {"resume": False}, False),  # not the bench's run: replaced
    ],
)
def test_a_paired_run_is_kept_continued_or_run(tmp_path, monkeypatch, found, measured, resumed):
    setup = still_base.StillBase(layers=15, moving=(5.0,), seeds=2)
    scene = config.scene_from_dict(setup.scene(1, None))
    other = config.scene_from_dict(setup.scene(2, None))
    records = {
        None: None,
        "same, unfinished": _Record(scene, False),
        "same, finished": _Record(scene, True),
        "other scene": _Record(other, False),
    }
    state = {"record": records[found]}
    calls = []

    class Folder:
        def __init__(self, path):
            pass

        def record(self):
            if state["record"] is None:
                raise ReadError("not a run folder")
            return state["record"]

    def measure(scene_dict, folder, beds, resume=False):
        calls.append({"resume": resume})
        state["record"] = _Record(scene, True, first_step=5000 if resume else 0)

    monkeypatch.setattr(still_pairs, "RunFolder", Folder)
    monkeypatch.setattr(still_pairs.speed_error, "measure", measure)
    monkeypatch.setattr(still_pairs, "paired_statistics", lambda folder, skip: {"stats": {}})
    row = still_pairs._paired_run(setup, 1, None, tmp_path / "run", None)
    assert calls == ([] if measured is None else [measured])
    assert row["kept"] == (measured is None) and row["resumed"] == resumed and row["n_grains"] == 99


def test_each_pair_is_compared_over_one_window_after_the_longer_transient(tmp_path, monkeypatch):
    """A deep unfrozen bed that settles for 3 s against a frozen one steady after 0.5 s: the
    frozen run is analysed again after 3 s, the unfrozen one keeps its statistics, and the
    table takes the pair's differences over that window (the seeds' noise keeps each run's own);
    a fixed --skip, or a run without a transient, leaves both as they are."""
    calls = []

    def again(folder, skip):
        calls.append((folder, skip))
        return {"stats": {"std": 2.0, "mean": 1.0}}

    monkeypatch.setattr(still_pairs, "paired_statistics", again)
    unfrozen = {"folder": "u", "transient_s": 3.0, "stats": {"std": 1.0, "mean": 1.0}}
    frozen = {"folder": "f", "transient_s": 0.5, "stats": {"std": 1.5, "mean": 1.0}}
    w = still_pairs.common_window(unfrozen, frozen, None)
    assert w == {"skip_s": 3.0, "unfrozen": unfrozen["stats"], "frozen": {"std": 2.0, "mean": 1.0}}
    assert calls == [("f", 3.0)]
    assert still_pairs.common_window(unfrozen, frozen, 1.0)["frozen"] is frozen["stats"]
    assert still_pairs.common_window(unfrozen, dict(frozen, transient_s=None), None)["skip_s"] is None

    def seed_pairs(setup, seed, out, beds):
        run = {"seed": seed, "wall_time": 10.0, "bed_key": f"bed{seed}", "n_grains": 9, "folder": f"u{seed}"}
        stats = {"std": 1.0 + 0.1 * seed, "mean": 1.0}
        return {
            "unfrozen": run | {"transient_s": 3.0, "stats": stats},
            "frozen": {5.0: run | {"folder": f"f{seed}", "transient_s": 0.5, "stats": {"std": 9.0, "mean": 1.0}}},
        }

    monkeypatch.setattr(still_pairs, "_seed_pairs", seed_pairs)
    res = still_pairs.still_equivalence(still_base.StillBase(layers=15, moving=(5.0,), seeds=3), tmp_path / "o")
    std = res["equivalence"]["depths"][0]["tests"]["std"]
    assert std["differences"] == pytest.approx([2.0 / 1.1 - 1, 2.0 / 1.2 - 1, 2.0 / 1.3 - 1])
    assert res["windows"] == {"5": {"1": 3.0, "2": 3.0, "3": 3.0}}
    assert res["equivalence"]["noise"]["std"]["n"] == 3
