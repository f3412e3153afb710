"""Run time against error: the speed-error benchmark of ``couette-dem bench speed-error``.

A reference scene is run with a few seeds (their spread is the reference's *noise*), then one
variant per value of each knob (Young's modulus, time-step fraction, bed depth, plate coverage,
neighbour skin, MPI ranks), each from its own prepared bed. For every run: the wall time of the
measuring run, its atom-steps per second, and the torque statistics (:func:`statistics`); for
every variant, its *error* against the reference's seed mean beside the reference's *noise*, so
that an error below the noise reads as such (:func:`compare`). The presets of
``numerics.preset`` are run the same way, against the ``reference`` preset.

Errors and noise are relative (variant / reference - 1) for the mean, std, mu_eff, f0 and mean
slip size of the torque, absolute for its skewness. ``error_in_noise`` is the largest ratio
|error| / noise over the statistics both define: below ~1-2 the variant cannot be told from a
change of seed.
"""

from __future__ import annotations

import math
import statistics as pystats
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from couette_dem.analysis.torque import analyze as analysis
from couette_dem.bench.deck_cost import deck_speedup
from couette_dem.bench.record import stamp
from couette_dem.common import jsonio
from couette_dem.common.errors import ConfigError, InputDataError
from couette_dem.common.files import SPEED_ERROR_JSON
from couette_dem.common.machine import describe
from couette_dem.engine import resources
from couette_dem.runs.folder import RunFolder
from couette_dem.scene import config
from couette_dem.scene.library import with_overrides
from couette_dem.scene.presets import PRESETS

#: Statistics compared, and whether their error is relative (True) or absolute.
STATISTICS = {"mean": True, "std": True, "skewness": False, "mu_eff": True, "f0": True, "slip_size": True}


@dataclass(frozen=True)
class Knob:
    """One knob of the benchmark: scene key ``section__key``, values of the quick and full runs."""

    name: str
    key: str
    quick: tuple
    full: tuple
    unit: str


#: The knobs (values are set on the reference scene; bed depth in grain layers of the fill):
#: the quick run takes one value of each, the full run two or three.
KNOBS = (
    Knob("youngs_modulus", "grains__youngs_modulus", (3e6,), (3e6, 3e7), "Pa"),
    Knob("timestep_fraction", "numerics__timestep_fraction", (0.35,), (0.1, 0.3, 0.35), "-"),
    Knob("bed_layers", "cell__fill_height", (3,), (3, 4), "layers"),
    Knob("plate_coverage", "plate__coverage", (0.3,), (0.2, 0.4), "-"),
    Knob("neighbor_skin", "numerics__neighbor_skin", (0.5,), (0.1, 0.5), "d"),
    Knob("neighbor_every", "numerics__neighbor_every", (4,), (2, 4), "steps"),
    Knob("neighbor_check", "numerics__neighbor_check", (False,), (False,), "1=yes"),
    Knob("sort_every", "numerics__sort_every", (0,), (0, 100), "steps"),
    Knob("ranks", "numerics__ranks", (2,), (2,), "-"),
)


def select_knobs(names: Sequence[str] | None) -> tuple[Knob, ...]:
    """The knobs named in ``names`` (all of :data:`KNOBS` for None), in :data:`KNOBS`' order;
    raises :class:`ConfigError` naming an unknown one and the known ones."""
    if names is None:
        return KNOBS
    known = [k.name for k in KNOBS]
    for name in names:
        if name not in known:
            raise ConfigError("--knobs", name, "must be one of " + ", ".join(known))
    return tuple(k for k in KNOBS if k.name in names)


#: The benchmark's reference cell: the tiny sheared bed of the engine tests (2,880 grains).
QUICK_REFERENCE = {
    "cell": {"inner_radius": 0.03, "outer_radius": 0.05, "fill_height": 0.004, "rough_bottom": False},
    "grains": {"youngs_modulus": 1.0e7},
    "plate": {"mass": 0.3, "moment_of_inertia": 5.0e-4},
    "drive": {"omega": 0.2, "spring_constant": 0.5},
    "run": {"settle_time": 0.15, "lay_time": 0.1, "spinup_time": 0.03, "measure_time": 0.5},
    # its 1 mm rim clearance is in the rim-wedge range, accepted like the tiny bed's (see there)
    "numerics": {"monitor_interval": 0.01},
}

#: Measured time (s) of every run of the quick and of the full benchmark. The torque fits need
#: ten independent windows (a tenth of the spring's period each) after the transient; the
#: benchmark's spring (:data:`BENCH_SPRING`, period 0.1 s) makes 0.25 s enough for the quick one,
#: a check of a few minutes whose noise is large; the full one's noise is in the README.
MEASURE_TIME = {True: 0.25, False: 1.0}

#: Spring constant of the benchmark's reference (N m/rad): four times the engine tests' tiny bed.
BENCH_SPRING = 2.0


def benchmark_base(quick: bool) -> dict:
    """The reference scene dict of the quick (``quick=True``) or the full benchmark: the tiny
    bed of :data:`QUICK_REFERENCE` through the benchmark's spring, measured for
    :data:`MEASURE_TIME` seconds."""
    return with_overrides(
        QUICK_REFERENCE, drive__spring_constant=BENCH_SPRING, run__measure_time=MEASURE_TIME[bool(quick)]
    )


def knob_overrides(knob: Knob, value: float, base: dict) -> dict:
    """The ``section__key`` overrides that set ``knob`` to ``value`` on scene dict ``base``."""
    scene = config.scene_from_dict(base)
    d = scene.grains.diameter
    if knob.name in ("bed_layers", "neighbor_skin"):  # in grain diameters
        return {knob.key: float(value) * d}
    if knob.name == "youngs_modulus" and value < config.ENGINE_MIN_YOUNGS_MODULUS:
        return {knob.key: float(value), "numerics__soft_particles": True}
    return {knob.key: value}


def statistics(result: dict) -> dict:
    """The compared torque statistics of an :func:`analysis.analyze_trace` result: ``mean``,
    ``std``, ``skewness`` of |f_r| (N m, N m, -), ``mu_eff`` (-), ``f0`` (N m; None where the rigidity
    does not exist: :func:`couette_dem.stats.shape.rigidity`) and ``slip_size`` (mean slip, rad; None below 3 slips)."""
    rt = result["reaction_torque"]
    slips = result["slips"]["size"]
    return {
        "mean": rt["mean"],
        "std": rt["std"],
        "skewness": rt["skewness"],
        "mu_eff": (result.get("scaling") or {}).get("mu_eff"),
        "f0": (result.get("rigidity") or {}).get("f0"),
        "slip_size": slips["mean"] if slips["n"] >= 3 else None,
    }


def _spread(values: list) -> float | None:
    values = [v for v in values if v is not None]
    return pystats.stdev(values) if len(values) >= 2 else None


def reference_summary(runs: list[dict]) -> dict:
    """Seed mean and noise of each statistic over the reference runs: noise is the seeds' std,
    relative to the mean for relative statistics (:data:`STATISTICS`)."""
    mean: dict[str, float | None] = {}
    noise: dict[str, float | None] = {}
    for name, relative in STATISTICS.items():
        values = [r["stats"][name] for r in runs if r["stats"][name] is not None]
        if len(values) < len(runs) or not values:
            mean[name] = noise[name] = None
            continue
        m = float(np.mean(values))
        s = _spread(values)
        mean[name] = m
        noise[name] = None if s is None else (s / abs(m) if relative and m != 0 else s)
    return {"mean": mean, "noise": noise}


def compare(stats: dict, reference: dict) -> tuple[dict, float | None]:
    """Errors of ``stats`` against ``reference`` (:func:`reference_summary`) and the largest
    |error| / noise over the statistics both define (None if none)."""
    errors: dict[str, float | None] = {}
    ratios: list[float] = []
    for name, relative in STATISTICS.items():
        v, ref, noise = stats.get(name), reference["mean"][name], reference["noise"][name]
        if v is None or ref is None:
            errors[name] = None
            continue
        error = (v / ref - 1.0) if relative and ref != 0 else (v - ref)
        errors[name] = error
        if noise:
            ratios.append(abs(error) / noise)
    return errors, (max(ratios) if ratios else None)


def measure(
    scene_dict: dict, folder: Path, beds: str | Path | None, *, progress: bool = False, resume: bool = False
) -> dict:
    """Run one scene dict in ``folder`` from its prepared bed (made in the store ``beds`` if
    missing; None: the default store), replacing what the folder holds (with ``resume``: going
    on with the unfinished run of the same scene there, from its newest restart file). Returns
    ``wall_time`` (s, the measuring run's engine time), ``prepare_time`` (s, the bed's, 0 when
    it was in the store), ``atom_steps_per_s``, ``stats`` (:func:`statistics`) and the run's
    ``monitor`` summary."""
    from couette_dem.runs.run import run_scene

    scene, text = config.scene_from_dict(scene_dict), config.dumps_toml(scene_dict)
    start = time.monotonic()
    outcome = run_scene(
        scene, folder, scene_text=text, force=not resume, resume=resume, progress=progress, plot=False, beds=beds
    )
    total = time.monotonic() - start
    monitor = RunFolder(folder).record().invocations[-1].monitor
    wall = outcome.wall_time
    out = {
        "wall_time": wall,
        "prepare_time": max(0.0, total - wall),
        "atom_steps_per_s": outcome.atom_steps_per_second,
        "monitor": monitor.as_dict() if monitor is not None else {},
    }
    try:
        result = analysis.analyze_trace(RunFolder(folder).trace(), skip="auto", bootstrap=0)
    except InputDataError as err:  # a trace too short for the fits: its statistics are undefined
        return {**out, "stats": dict.fromkeys(STATISTICS), "analysis_error": str(err), "transient_s": None}
    return {**out, "stats": statistics(result), "transient_s": result.get("skipped_s")}


def _variants(base: dict, quick: bool, knobs: Sequence[str] | None = None) -> list[tuple[Knob, float, dict]]:
    out = []
    for knob in select_knobs(knobs):
        for value in knob.quick if quick else knob.full:
            out.append((knob, value, with_overrides(base, **knob_overrides(knob, value, base))))
    return out


def run_benchmark(
    folder: str | Path,
    *,
    quick: bool = True,
    base: dict | None = None,
    seeds: int = 3,
    presets: bool = True,
    beds: str | Path | None = None,
    say: Callable[[str], None] = print,
    knobs: Sequence[str] | None = None,
) -> dict:
    """The speed-error benchmark (see the module's doc); every run is kept under ``folder``;
    only the knobs named in ``knobs`` when given (:func:`select_knobs`).

    Prepared beds come from the store ``beds`` (default :func:`couette_dem.beds.prepare.default_store`,
    the one the runs use), made there when missing: a second benchmark prepares none. Wall
    times and costs are those of the measuring runs; ``prepare_time`` says what each bed cost.

    Returns
    -------
    dict
        ``machine``, ``reference`` {``wall_time`` (median, s), ``atom_steps_per_s``, ``noise``,
        ``mean``, ``runs``}, ``variants`` (list of {``knob``, ``value``, ``unit``,
        ``wall_time``, ``atom_steps_per_s``, ``cost_ratio`` (wall over the reference's median),
        ``error``, ``noise``, ``error_in_noise``}), ``presets`` ({name: {``cost_ratio``,
        ``error``, ``error_in_noise``, ``wall_time``}}).
    """
    select_knobs(knobs)  # an unknown name is refused before any run
    started = stamp(engine=True)  # the load average before the runs
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    base = base if base is not None else benchmark_base(quick)
    ref_runs = []
    for k in range(seeds):
        say(f"reference, seed {k + 1}/{seeds}")
        ref_runs.append(measure(with_overrides(base, run__seed=k + 1), folder / f"reference_{k + 1}", beds))
    ref = reference_summary(ref_runs)
    ref_wall = float(np.median([r["wall_time"] for r in ref_runs]))
    variants = []
    for knob, value, scene_dict in _variants(base, quick, knobs):
        say(f"{knob.name} = {value:g} {knob.unit}")
        run = measure(scene_dict, folder / f"{knob.name}_{value:g}", beds)
        error, score = compare(run["stats"], ref)
        variants.append(
            {
                "knob": knob.name,
                "value": value,
                "unit": knob.unit,
                "wall_time": run["wall_time"],
                "atom_steps_per_s": run["atom_steps_per_s"],
                "cost_ratio": run["wall_time"] / ref_wall,
                "error": error,
                "noise": ref["noise"],
                "error_in_noise": score,
                "stats": run["stats"],
                "max_overlap": run["monitor"].get("max_overlap"),
            }
        )
    ref_rate = float(np.median([r["atom_steps_per_s"] for r in ref_runs]))
    rates = {int(config.scene_from_dict(base).numerics.ranks): ref_rate}
    rates.update({int(v["value"]): v["atom_steps_per_s"] for v in variants if v["knob"] == "ranks"})
    # the quick run's 0.25 s runs carry the engine's start-up in their throughput (2.1e6 against
    # the full run's 3.5e6 here): they calibrate the cost model only where nothing better is kept
    if not quick or not resources.load_rates()[1].startswith("calibrated"):
        calibration = resources.save_rates(rates, describe())
        say(f"throughput kept for the cost model of 'check': {calibration}")
    else:
        say("throughput of the quick run not kept: the cost model keeps its calibration")
    preset_out = {}
    if presets:
        preset_out = _run_presets(base, folder, beds, ref["noise"], say, PRESETS)
    return {
        **started,
        "quick": quick,
        "measure_time": config.scene_from_dict(base).run.measure_time,
        "calibrated_rates": rates,
        "reference": {
            "wall_time": ref_wall,
            "atom_steps_per_s": ref_rate,
            "noise": ref["noise"],
            "mean": ref["mean"],
            "runs": ref_runs,
        },
        "variants": variants,
        "presets": preset_out,
    }


def _run_presets(base: dict, folder: Path, beds: str | Path | None, noise: dict, say, presets: dict) -> dict:
    """Each preset once on the reference cell (seed 1), against the ``reference`` preset; the
    noise is the benchmark reference's seed-to-seed noise (relative, so it carries over)."""
    cell = {sec: {k: v for k, v in keys.items() if (sec, k) not in _PRESET_KEYS} for sec, keys in base.items()}
    runs = {}
    for name in presets:
        say(f"preset {name}")
        runs[name] = measure(with_overrides(cell, numerics__preset=name, run__seed=1), folder / f"preset_{name}", beds)
    ref = {"mean": runs["reference"]["stats"], "noise": noise}
    out = {}
    for name, run in runs.items():
        error, score = compare(run["stats"], ref)
        out[name] = {
            "wall_time": run["wall_time"],
            "cost_ratio": run["wall_time"] / runs["reference"]["wall_time"],
            "speedup": runs["reference"]["wall_time"] / run["wall_time"],
            "error": error,
            "error_in_noise": score,
            "noise": noise,
            "stats": run["stats"],
            "atom_steps_per_s": run["atom_steps_per_s"],
            "goal": preset_goal(error, noise),
        }
    return out


def preset_goal(error: dict, noise: dict) -> dict:
    """The presets' goal, read from a preset's errors against ``reference``: ``mean_within_5_percent``
    (|relative error of the mean torque| <= 5 %) and ``skewness_inside_95`` (|error of the
    skewness| <= 1.96 seed-to-seed noise, the reference's 95 % interval); None where undefined."""
    mean, skew, skew_noise = error.get("mean"), error.get("skewness"), noise.get("skewness")
    return {
        "mean_within_5_percent": None if mean is None else bool(abs(mean) <= 0.05),
        "skewness_inside_95": None if skew is None or not skew_noise else bool(abs(skew) <= 1.96 * skew_noise),
    }


#: Scene keys a preset sets, left out of the base scene when the presets are run.
_PRESET_KEYS = {key for keys in PRESETS.values() for key in keys}


def format_table(res: dict) -> str:
    """The benchmark as a text table: one line per run, errors in % (skewness absolute)."""
    names = list(STATISTICS)
    head = (
        f"{'knob':<20}{'value':>10}{'wall s':>9}{'x ref':>7}{'Matom-st/s':>11}"
        + "".join(f"{n:>10}" for n in names)
        + f"{'err/noise':>10}"
    )
    rows = [head]

    def fmt(name, v):
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return f"{'-':>10}"
        return f"{v:>10.3f}" if not STATISTICS[name] else f"{100 * v:>9.1f}%"

    r = res["reference"]
    rows.append(
        f"{'reference (noise)':<20}{'':>10}{r['wall_time']:>9.1f}{1.0:>7.2f}{r['atom_steps_per_s'] / 1e6:>11.2f}"
        + "".join(fmt(n, r["noise"][n]) for n in names)
        + f"{'':>10}"
    )
    for v in res["variants"]:
        score = "-" if v["error_in_noise"] is None else f"{v['error_in_noise']:.2f}"
        rows.append(
            f"{v['knob']:<20}{v['value']:>10g}{v['wall_time']:>9.1f}{v['cost_ratio']:>7.2f}"
            f"{v['atom_steps_per_s'] / 1e6:>11.2f}" + "".join(fmt(n, v["error"][n]) for n in names) + f"{score:>10}"
        )
    for name, p in res.get("presets", {}).items():
        score = "-" if p["error_in_noise"] is None else f"{p['error_in_noise']:.2f}"
        rows.append(
            f"{'preset ' + name:<20}{'':>10}{p['wall_time']:>9.1f}{p['cost_ratio']:>7.2f}{'':>11}"
            + "".join(fmt(n, p["error"][n]) for n in names)
            + f"{score:>10}"
        )
    return "\n".join(rows)


def speed_error_report(
    out: str | Path,
    *,
    quick: bool = True,
    seeds: int | None = None,
    presets: bool = True,
    beds: str | Path | None = None,
    plot: str | Path | None = None,
    say: Callable[[str], None] = print,
    knobs: Sequence[str] | None = None,
) -> dict:
    """What ``couette-dem bench speed-error`` gives: :func:`run_benchmark` (``seeds`` reference
    seeds, default 3, quick 2) and :func:`~couette_dem.bench.deck_cost.deck_speedup` (keys
    ``deck_speedup`` and ``deck``), every run kept under ``out`` with the result in
    ``out/speed_error.json``; the Pareto plot drawn to ``plot`` when asked."""
    out = Path(out)
    seeds = seeds or (2 if quick else 3)
    res = run_benchmark(out, quick=quick, seeds=seeds, presets=presets, beds=beds, say=say, knobs=knobs)
    deck = deck_speedup(benchmark_base(quick), out, repeats=1 if quick else 2, beds=beds, say=say)
    res["deck_speedup"], res["deck"] = deck["deck_speedup"], deck
    jsonio.write_json(out / SPEED_ERROR_JSON, res)
    if plot:
        from couette_dem.presentation.bench_figures import plot_speed_error

        plot_speed_error(res, plot)
    return res


def format_report(res: dict) -> str:
    """:func:`format_table` and the deck's line (speed-up, monitor cost in %, trace difference in rad)."""
    d = res["deck"]
    return (
        format_table(res) + f"\ndeck_speedup {d['deck_speedup']:.3f} (all outputs and diagnostics on / none), "
        f"monitor cost {100 * d['monitor_cost']:.1f} %, traces differ by {d['trace_max_difference']:.3g} rad"
    )
