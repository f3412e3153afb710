"""The benchmarks' pure parts: presets, the monitor's checks, errors against noise, the tables."""

import math
import shutil
from pathlib import Path

import pytest

from couette_dem.bench import speed_error, stability_map
from couette_dem.common.errors import ConfigError
from couette_dem.engine.watch import Watch
from couette_dem.scene import config, presets, stability
from couette_dem.scene import library as shipped
from couette_dem.scene.plan import make_plan
from tests import scenes


# ------------------------------------------------------------------ presets
def test_a_preset_fills_only_what_the_scene_leaves_out():
    base = shipped.data("calibration")
    base.get("grains", {}).pop("youngs_modulus", None)
    fast = config.scene_from_dict(shipped.with_overrides(base, numerics__preset="fast"))
    assert (fast.grains.youngs_modulus, fast.numerics.timestep_fraction, fast.numerics.soft_particles) == (
        3e6,
        0.35,
        True,
    )
    # an explicit key wins over the preset
    mine = config.scene_from_dict(
        shipped.with_overrides(base, numerics__preset="reference", grains__youngs_modulus=2e7)
    )
    assert mine.grains.youngs_modulus == 2e7 and mine.numerics.timestep_fraction == 0.1
    none = config.scene_from_dict(base)
    assert none.numerics.preset == "none" and none.grains.youngs_modulus == config.Grains().youngs_modulus
    with pytest.raises(config.ConfigError, match=r"numerics.preset = 'quick' is invalid: must be one of 'none'"):
        config.scene_from_dict(shipped.with_overrides(base, numerics__preset="quick"))
    # the input dict is not changed
    data = shipped.with_overrides(base, numerics__preset="fast")
    presets.apply_preset(data)
    assert "youngs_modulus" not in data.get("grains", {})


def test_presets_order_cost_as_named():
    """Cost per simulated second ~ 1 / time step ~ sqrt(E) / fraction: reference > balanced > fast."""

    def steps_per_second(name):
        scene, _ = scenes.scene(
            shipped.with_overrides(speed_error.QUICK_REFERENCE),
            numerics__preset=name,
            grains__youngs_modulus=presets.PRESETS[name][("grains", "youngs_modulus")],
            numerics__soft_particles=True,
        )
        return 1.0 / make_plan(scene).timestep

    ref, bal, fast = (steps_per_second(n) for n in ("reference", "balanced", "fast"))
    assert ref > bal > fast
    assert ref / fast == pytest.approx(math.sqrt(1e8 / 3e6) * 3.5, rel=0.1)


# ------------------------------------------------------------------ the monitor's checks
LIMITS = stability.Limits(n_grains=100, max_overlap=2e-4, max_rms_speed=1.0, timestep=1e-5)


@pytest.mark.parametrize(
    "line,fragment",
    [
        ("COUETTE_MONITOR 500 99 0.1 1e-5", "1 of 100 free grains were lost at step 500 (t = 0.005 s)"),
        ("COUETTE_MONITOR 500 100 0.1 3e-4", "largest overlap reached 0.0003 m"),
        ("COUETTE_MONITOR 500 100 2.5 1e-5", "rms speed reached 2.5 m/s"),
        ("COUETTE_MONITOR 500 100 nan 1e-5", "no longer finite"),
    ],
)
def test_monitor_lines_beyond_the_limits_give_the_reason(line, fragment):
    watch = Watch(LIMITS, hint="lower the step")
    reason = watch(line)
    assert reason is not None and fragment in reason
    assert watch.samples == 1


def test_monitor_lines_within_the_limits_pass_and_the_worst_is_kept():
    watch = Watch(LIMITS)
    assert watch("COUETTE_MONITOR 10 100 0.2 5e-5") is None
    assert watch("COUETTE_MONITOR 20 100 0.1 -1e+20") is None  # no contact: the engine's max of nothing
    assert watch("Step Atoms KinEng") is None and watch("COUETTE_PROGRESS measure 20") is None
    assert watch.summary() == {
        "samples": 2,
        "max_overlap": 5e-5,
        "max_rms_speed": 0.2,
        "overlap_limit": 2e-4,
        "speed_limit": 1.0,
    }


def test_the_speed_bound_is_free_fall_over_the_box_plus_the_plate():
    assert stability.speed_bound(0.05, 0.01, 9.81) == pytest.approx(3.0 * (math.sqrt(2 * 9.81 * 0.05) + 0.01))
    plan = make_plan(scenes.scene(scenes.TINY_BED)[0])
    limits = plan.limits
    assert limits.n_grains == plan.n_grains
    assert limits.max_overlap == pytest.approx(0.2 * plan.scene.grains.diameter)


# ------------------------------------------------------------------ errors against noise
def _run(mean, std, skew, mu=0.3, f0=None, slip=None):
    return {"stats": {"mean": mean, "std": std, "skewness": skew, "mu_eff": mu, "f0": f0, "slip_size": slip}}


def test_errors_are_relative_except_skewness_and_read_against_the_noise():
    ref = speed_error.reference_summary([_run(1.0, 0.1, 0.0), _run(1.1, 0.12, 0.2), _run(0.9, 0.08, -0.2)])
    assert ref["mean"]["mean"] == pytest.approx(1.0) and ref["noise"]["mean"] == pytest.approx(0.1)
    assert ref["noise"]["skewness"] == pytest.approx(0.2)  # absolute: the seeds' std
    assert ref["mean"]["f0"] is None and ref["noise"]["slip_size"] is None
    error, score = speed_error.compare(_run(1.05, 0.1, 0.5)["stats"], ref)
    assert error["mean"] == pytest.approx(0.05) and error["skewness"] == pytest.approx(0.5)
    assert error["f0"] is None
    # skewness 0.5 is 2.5 noise units, the largest
    assert score == pytest.approx(2.5)


def test_statistics_take_f0_only_where_the_rigidity_exists():
    result = {
        "reaction_torque": {"mean": 0.1, "std": 0.01, "skewness": 0.3},
        "scaling": {"mu_eff": 0.3},
        "lognormal": {"f0": 0.05, "gaussian_limit": False},
        "preferred": "lognormal",
        "rigidity": {"f0": 0.05, "ci": [0.04, 0.06], "reason": None},
        "slips": {"size": {"n": 5, "mean": 0.02}},
    }
    assert speed_error.statistics(result) == {
        "mean": 0.1,
        "std": 0.01,
        "skewness": 0.3,
        "mu_eff": 0.3,
        "f0": 0.05,
        "slip_size": 0.02,
    }
    result.update(preferred="undecided", rigidity={"f0": None, "ci": None, "reason": "shape is undecided"})
    result["slips"]["size"]["n"] = 2
    stats = speed_error.statistics(result)
    assert stats["f0"] is None and stats["slip_size"] is None


def test_knob_overrides_set_the_scene_keys():
    base = speed_error.QUICK_REFERENCE
    knobs = {k.name: k for k in speed_error.KNOBS}
    assert speed_error.knob_overrides(knobs["bed_layers"], 3, base) == {"cell__fill_height": pytest.approx(0.006)}
    assert speed_error.knob_overrides(knobs["neighbor_skin"], 0.5, base) == {
        "numerics__neighbor_skin": pytest.approx(0.001)
    }
    assert speed_error.knob_overrides(knobs["youngs_modulus"], 3e6, base) == {
        "grains__youngs_modulus": 3e6,
        "numerics__soft_particles": True,
    }
    # every variant of the full benchmark is a valid scene
    for _knob, _value, scene_dict in speed_error._variants(base, quick=False):
        config.scene_from_dict(scene_dict)
    assert {k.name for k in speed_error.KNOBS} >= {
        "youngs_modulus",
        "timestep_fraction",
        "bed_layers",
        "plate_coverage",
        "neighbor_skin",
        "neighbor_every",
        "neighbor_check",
        "sort_every",
        "ranks",
    }
    # and passes the plan's checks (the neighbour knobs within the speed bound's limit)
    for _knob, _value, scene_dict in speed_error._variants(speed_error.benchmark_base(False), quick=False):
        make_plan(config.scene_from_dict(scene_dict))


def test_speed_error_runs_only_the_knobs_asked_for():
    base = speed_error.benchmark_base(True)
    names = ["sort_every", "neighbor_skin"]
    chosen = [knob.name for knob, _, _ in speed_error._variants(base, True, names)]
    assert chosen == ["neighbor_skin", "sort_every"]  # in KNOBS' order
    assert speed_error.select_knobs(None) == speed_error.KNOBS
    with pytest.raises(config.ConfigError, match="--knobs = 'skin' is invalid: must be one of youngs_modulus"):
        speed_error.select_knobs(["skin"])


def test_speed_error_cli_refuses_an_unknown_knob_before_any_run(tmp_path, capsys):
    from couette_dem.cli import main

    out = tmp_path / "bench"
    assert main(["bench", "speed-error", "--quick", "--knobs", "neighbor_skin", "skin", "--out", str(out)]) == 2
    assert "--knobs = 'skin' is invalid" in capsys.readouterr().err and not out.exists()


def test_quick_benchmark_takes_every_knob_once_on_a_shorter_run():
    quick, full = speed_error.benchmark_base(True), speed_error.benchmark_base(False)
    assert config.scene_from_dict(quick).run.measure_time < config.scene_from_dict(full).run.measure_time
    assert quick["cell"] == full["cell"] == speed_error.QUICK_REFERENCE["cell"]
    names = [knob.name for knob, _, _ in speed_error._variants(quick, quick=True)]
    assert sorted(names) == sorted(k.name for k in speed_error.KNOBS)
    assert len(speed_error._variants(full, quick=False)) > len(names)


def test_the_stability_map_points_are_valid_scenes_at_the_asked_step():
    for modulus in stability_map.MODULI:
        for fraction in stability_map.FRACTIONS:
            scene = config.scene_from_dict(stability_map.point_scene(modulus, fraction))
            plan = make_plan(scene)
            assert plan.timestep / plan.rayleigh_time == pytest.approx(fraction, rel=0.05)
            assert 1 <= plan.monitor_every <= stability_map.MONITOR_STEPS


def test_the_tables_print_every_run():
    noise = {k: 0.1 for k in speed_error.STATISTICS}
    res = {
        "reference": {"wall_time": 10.0, "atom_steps_per_s": 5e6, "noise": noise},
        "variants": [
            {
                "knob": "ranks",
                "value": 2,
                "wall_time": 6.0,
                "cost_ratio": 0.6,
                "atom_steps_per_s": 8e6,
                "error": {k: 0.01 for k in speed_error.STATISTICS},
                "error_in_noise": 0.1,
            }
        ],
        "presets": {
            "fast": {
                "wall_time": 1.0,
                "cost_ratio": 0.05,
                "error": dict.fromkeys(speed_error.STATISTICS),
                "error_in_noise": None,
            }
        },
    }
    text = speed_error.format_table(res)
    assert "ranks" in text and "0.60" in text and "preset fast" in text and "1.0%" in text
    smap = {
        "points": [
            {"youngs_modulus": 1e7, "fraction_asked": 0.2, "fraction": 0.2, "stable": True, "max_overlap_d": 0.03},
            {"youngs_modulus": 1e7, "fraction_asked": 0.6, "fraction": 0.6, "stable": False},
        ],
        "limits": {"1e+07": {"largest_stable": 0.2, "smallest_unstable": 0.6}},
    }
    text = stability_map.format_map(smap)
    assert "S  3.0%" in text and "U" in text and "0.2 / 0.6" in text


# ------------------------------------------------------------------ the cost model
def test_the_cost_model_is_atom_steps_over_the_kept_throughput(tmp_path, monkeypatch):
    from couette_dem.engine import resources

    monkeypatch.setenv("COUETTE_DEM_CACHE", str(tmp_path))
    plan = make_plan(scenes.scene(scenes.TINY_BED)[0])
    default = resources.predict(plan)
    assert default["source"] == resources.UNCALIBRATED and default["rate"] == resources.DEFAULT_RATES[1]
    # uncalibrated: a range a factor 4 either way
    assert default["total_low"] * 4 == pytest.approx(default["total"]) == default["total_high"] / 4
    resources.save_rates({1: 5e6, 2: 9e6})
    resources.save_rates({2: 8e6})  # merged: the 1-rank figure is kept
    rates, source = resources.load_rates()
    assert rates == {1: 5e6, 2: 8e6} and source.startswith("calibrated")
    p = resources.predict(plan)
    s = plan.steps
    assert p["measure"] == pytest.approx(plan.n_atoms * (s["spinup"] + s["measure"]) / 5e6)
    assert p["bed"] == pytest.approx(plan.n_atoms * (s["settle"] + s["lay"] + s["preshear"]) / 5e6)
    assert "total_low" not in p  # calibrated: no range
    assert resources.rate_for(4, rates) == pytest.approx(8e6 * 1.8)
    # a finished run's rate joins the calibration: the median of the runs kept per rank count
    for rate in (4e6, 6e6, 3e6):
        resources.record_run(1, rate)
    assert resources.load_rates()[0] == {1: 4e6, 2: 8e6}
    for _ in range(9):
        resources.record_run(1, 7e6)
    assert resources.load_rates()[0][1] == 7e6  # only the last 9 are kept
    (tmp_path / resources.CALIBRATION_FILE).write_text("not json")
    assert resources.load_rates()[1] == resources.UNCALIBRATED


def test_the_disk_of_a_runs_outputs_is_predicted_and_a_run_that_would_not_fit_is_refused(tmp_path, monkeypatch):
    """Against the demo's run folder as measured (7,457 atoms with its rim beads 1 mm off the
    walls, 7,486 at today's 0.5 mm: 0.4 % more, within the 5 % asked; 2,000 trace rows, 21
    particle snapshots: trace.txt 200.6 kB + trace.h5 121.0 kB, particles.dump 15.67 MB, a restart
    file 2.81 MB, 11 written while measuring), and a scene asking for 3e4 s on a disk with 1 GB free
    refused before any file."""
    from couette_dem.engine import resources
    from couette_dem.runs.run import run_scene

    plan = make_plan(config.load_scene(Path(__file__).resolve().parents[2] / "scripts" / "demo.toml"))
    assert (plan.n_atoms, plan.n_samples) == (7486, 2000)
    need = resources.disk(plan)
    assert need["trace"] == pytest.approx(200_577 + 121_040, rel=0.05)
    assert need["particles"] == pytest.approx(15_674_144, rel=0.05)
    assert need["restarts"] == pytest.approx(11 * 2_813_280, rel=0.05)
    # what the folder keeps: the newest restart only
    assert need["final"] == pytest.approx(200_577 + 121_040 + 15_674_144 + 2_813_280, rel=0.05)
    # a long run (within the engine's 2^31 - 1 steps per command) on a disk with 1 GB free
    huge, text = scenes.scene(scenes.TINY_BED, run__measure_time=3e4)
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(resources.shutil, "disk_usage", lambda _: usage._replace(free=10**9))
    with pytest.raises(ConfigError) as err:
        run_scene(huge, tmp_path / "run", scene_text=text, progress=False)
    assert "outputs" in str(err.value) and "GB free" in str(err.value) and "run." in str(err.value)
    assert not (tmp_path / "run").exists()


def test_bench_arguments_are_refused_in_one_line(capsys):
    from couette_dem.cli import main

    assert main(["bench", "speed-error", "--seeds", "1"]) == 2
    err = capsys.readouterr().err
    assert "--seeds: 1 is invalid: must be an integer >= 2" in err and len(err.strip().splitlines()) == 1
    assert main(["bench"]) == 2
    assert "BENCH" in capsys.readouterr().err


def test_check_refuses_a_step_beyond_the_measured_stable_region_unless_told():
    assert [stability.stable_fraction(e) for e in (1e6, 3e6, 5e6, 1e7, 5e8, 1e9, 7e10)] == [
        0.8,
        0.8,
        0.8,
        1.0,
        1.2,
        1.7,
        1.7,
    ]
    with pytest.raises(
        config.ConfigError,
        match=r"numerics.timestep_fraction = 1.1 is invalid: the step is "
        r"1.1 Rayleigh times, beyond the 1.0 measured stable",
    ):
        make_plan(scenes.scene(scenes.TINY_BED, numerics__timestep_fraction=1.1)[0])  # the plan checks the step
    stiff, _ = scenes.scene(scenes.TINY_BED, numerics__timestep_fraction=1.1, grains__youngs_modulus=1e8)
    told, _ = scenes.scene(scenes.TINY_BED, numerics__timestep_fraction=1.1, numerics__allow_unmeasured_timestep=True)
    assert make_plan(stiff).scene.numerics.timestep_fraction == make_plan(told).scene.numerics.timestep_fraction == 1.1


def test_preset_goal_reads_the_errors_against_the_noise():
    noise = {"skewness": 0.2}
    assert speed_error.preset_goal({"mean": 0.049, "skewness": -0.39}, noise) == {
        "mean_within_5_percent": True,
        "skewness_inside_95": True,
    }
    assert speed_error.preset_goal({"mean": -0.051, "skewness": 0.40}, noise) == {
        "mean_within_5_percent": False,
        "skewness_inside_95": False,
    }
    assert speed_error.preset_goal({"mean": None, "skewness": 0.1}, {"skewness": None}) == {
        "mean_within_5_percent": None,
        "skewness_inside_95": None,
    }


# ------------------------------------------------------------------ bench engine, dumps, timestep
def _one_line_error(capsys, argv, *fragments):
    """``couette-dem ARGV`` is refused with exit code 2 and one line naming ``fragments``."""
    from couette_dem.cli import main

    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert all(f in err for f in fragments), err
    assert len(err.splitlines()) == 1 and not captured.out, err


def test_bench_dumps_times_both_readers_on_a_tiny_written_dump(tmp_path, capsys):
    import json

    from couette_dem.bench import dump_reader
    from couette_dem.cli import main
    from couette_dem.common import files

    argv = ["bench", "dumps", "--snapshots", "3", "--rows", "40", "--repeats", "2", "--out", str(tmp_path)]
    assert main([*argv, "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    dump = tmp_path / files.CONTACTS_FILE
    assert res["written"] and res["file"] == str(dump) and res["size_bytes"] == dump.stat().st_size
    assert res["rows"] == dump_reader.read_with_dumps(dump) == dump_reader.read_with_loadtxt(dump)
    assert 3 * 36 <= res["rows"] <= 3 * 44  # 40 rows +- 10 % per snapshot
    assert set(res["readers"]) == set(dump_reader.READERS)
    assert all(len(t) == 2 for t in res["timings"].values())
    assert res["ratio"]["wall"] > 0 and res["machine"]["cpu_count"] and res["date"]
    assert json.loads((tmp_path / files.DUMP_READER_JSON).read_text()) == res
    # the same file given, and the text report
    assert main(["bench", "dumps", "--file", str(dump), "--repeats", "1"]) == 0
    text = capsys.readouterr().out
    assert f"file: {dump} (" in text and f"{res['rows']} rows)" in text and "(medians of 1)" in text
    assert "couette_dem.engine.dumps" in text and "numpy.loadtxt" in text and "(goal >= 5x)" in text


def test_the_dump_reader_report_prints_a_json_result_too():
    from couette_dem.bench import dump_reader
    from couette_dem.common import jsonio

    res = {
        "machine": {"processor": "cpu", "cpu_count": 2, "platform": "Linux", "load_average": None, "python": "3"},
        "date": "2026-01-01T00:00:00+00:00",
        "numpy": "2",
        "file": "d",
        "size_bytes": 2_000_000,
        "rows": 10,
        "repeats": 3,
        "readers": {
            "couette_dem.engine.dumps": {"wall_mb_per_s": 100.0, "cpu_mb_per_s": math.nan},
            "numpy.loadtxt": {"wall_mb_per_s": 20.0, "cpu_mb_per_s": 20.0},
        },
        "ratio": {"wall": 5.0, "cpu": math.nan},
        "goal": 5.0,
    }
    text = dump_reader.format_report(jsonio.jsonable(res))
    assert "load average -; date 2026-01-01" in text and "(2.0 MB, 10 rows)" in text
    assert "      100.0        nan" in text and "      5.0x       nanx" in text


def test_bench_arguments_of_engine_dumps_and_timestep_are_refused_naming_the_flag(tmp_path, capsys):
    path = str(scenes.write(tmp_path, scenes.TINY_BED))
    _one_line_error(capsys, ["bench", "dumps", "--rows", "0"], "--rows: 0 is invalid: must be an integer >= 1")
    _one_line_error(capsys, ["bench", "dumps", "--repeats", "x"], "--repeats: 'x' is invalid")
    missing = str(tmp_path / "none.dump")
    _one_line_error(capsys, ["bench", "dumps", "--file", missing], f"--file {missing}: no such file")
    _one_line_error(capsys, ["bench", "engine", path, "--ranks", "0"], "--ranks: 0 is invalid: must be an integer >= 1")
    _one_line_error(capsys, ["bench", "engine", path, "--ranks", "1", "1"], "--ranks = [1, 1] is invalid")
    _one_line_error(
        capsys, ["bench", "engine", path, "--measure-time", "0"], "--measure-time: 0.0 is invalid: must be a finite"
    )
    _one_line_error(capsys, ["bench", "engine", str(tmp_path / "no.toml")], "must be an existing TOML file")
    _one_line_error(capsys, ["bench", "engine"], "the following arguments are required: scene")
    _one_line_error(capsys, ["bench", "timestep", path, "--fractions", "0"], "--fractions: 0.0 is invalid")
    _one_line_error(capsys, ["bench", "timestep", path, "--seeds", "2", "2"], "--seeds = [2, 2] is invalid")
    _one_line_error(capsys, ["bench", "timestep", path, "--spinup-time", "-1"], "--spinup-time: -1.0 is invalid")
    # every point is checked before the first run: a step beyond the stable region stops it at once
    _one_line_error(
        capsys, ["bench", "timestep", path, "--fractions", "0.2", "1.5"], "numerics.timestep_fraction = 1.5 is invalid"
    )


def _timestep_run(fraction, seed, torque, wall):
    return {
        "fraction": fraction,
        "seed": seed,
        "timestep": fraction * 1e-4,
        "wall_time": wall,
        "atom_steps_per_s": 1e6,
        "torque": torque,
        "torque_se": 0.003,
        "torque_std": 0.01,
        "height_mm": 5.0 + fraction,
    }


def test_the_timestep_table_reads_errors_seed_by_seed_against_the_finest_step():
    from couette_dem.bench import record, timestep
    from couette_dem.common import jsonio

    runs = [
        _timestep_run(0.1, 1, 0.100, 20.0),
        _timestep_run(0.1, 2, 0.110, 22.0),
        _timestep_run(0.3, 1, 0.102, 7.0),
        _timestep_run(0.3, 2, 0.114, 8.0),
    ]
    fine, coarse = timestep.summarize(runs, [0.3, 0.1], [1, 2])
    assert fine["fraction"] == 0.1 and fine["error"] == 0.0 and fine["cost"] == 1.0
    assert coarse["cost"] == pytest.approx(7.5 / 21.0) and coarse["error"] == pytest.approx(0.003)
    assert coarse["torque"] == pytest.approx(0.108) and coarse["seed_spread"] == pytest.approx(0.012 / math.sqrt(2))
    assert coarse["torque_se"] == pytest.approx(math.sqrt(2) * 0.003 / 2)
    (one,) = timestep.summarize(runs[:1], [0.1], [1])
    assert math.isnan(one["seed_spread"])
    res = {
        **record.stamp(),
        "engine": "LIGGGHTS",
        "ranks": 1,
        "scene": "s.toml",
        "n_atoms": 100,
        "rayleigh_time": 8.5e-5,
        "measure_time": 0.5,
        "table": [one],
    }
    text = timestep.format_report(jsonio.jsonable(res))  # the JSON's null spread prints as nan
    assert "1 rank(s) per run" in text and "(100 atoms; Rayleigh time 8.5e-05 s; 0.5 s measured)" in text
    assert text.splitlines()[4].split() == ["0.1", "1e-05", "20.0", "1.00", "0.10000", "0.003", "0.01", "5.1000"] + [
        "+0",
        "nan",
    ]


def test_the_engine_report_gives_medians_and_the_ratio_to_the_first_rank_count():
    from couette_dem.bench import engine_throughput, record

    runs = [
        {"ranks": n, "repeat": k, "wall_time": w, "atom_steps_per_s": r, "peak_rss_mb": m}
        for n, k, w, r, m in [
            (2, 0, 10.0, 2e6, 90),
            (1, 0, 19.0, 1.0e6, 80),
            (2, 1, 12.0, 1.8e6, 95),
            (1, 1, 21.0, 1.1e6, 81),
        ]
    ]
    rows = engine_throughput.by_ranks(runs, [2, 1])
    assert [r["ranks"] for r in rows] == [2, 1] and rows[0]["ratio"] == 1.0
    assert rows[1]["wall_time"] == 20.0 and rows[1]["ratio"] == pytest.approx(1.05e6 / 1.9e6)
    assert rows[0]["peak_rss_mb"] == 95
    res = {
        **record.stamp(),
        "engine": "LIGGGHTS",
        "scene": "s.toml",
        "n_atoms": 10,
        "total_steps": 5,
        "atom_steps": 50,
        "by_ranks": rows,
    }
    lines = engine_throughput.format_report(res).splitlines()
    assert lines[2] == "scene: s.toml (10 atoms, 5 steps, 50 atom-steps per run)"
    assert lines[4].split() == ["2", "11.0", "1.9e+06", "1.00", "95"]


@pytest.mark.engine
def test_bench_engine_times_a_tiny_scene(tmp_path, capsys):
    import json

    from couette_dem.cli import main
    from couette_dem.common import files

    path = scenes.write(tmp_path, scenes.TINY_BED)
    out = tmp_path / "bench"
    assert (
        main(["bench", "engine", str(path), "--ranks", "1", "--measure-time", "0.02", "--out", str(out), "--json"]) == 0
    )
    res = json.loads(capsys.readouterr().out)
    assert res["ranks"] == [1] and res["measure_time"] == 0.02 and res["engine"].startswith("LIGGGHTS")
    (row,) = res["by_ranks"]
    assert row["ratio"] == 1.0 and row["wall_time"] > 0 and row["atom_steps_per_s"] > 0 and row["peak_rss_mb"] > 1
    assert json.loads((out / files.ENGINE_THROUGHPUT_JSON).read_text()) == res
    assert (out / "r1_0" / files.TRACE).is_file()
