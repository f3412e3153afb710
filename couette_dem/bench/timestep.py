"""Time step against error, the cost and the accuracy of a run fraction by fraction, in one run:
the benchmark of ``couette-dem bench timestep``.

The scene (the README's figures are of ``scripts/demo.toml``, shortened) is run at each time
step, given as a fraction of the Rayleigh time, and for each seed (a seed changes the pour, so
two seeds are two independent beds; each point is measured from its own prepared bed). For every
fraction the report gives the median wall time (s) and its ratio to the finest fraction's, and
the measured statistics of the sheared bed: mean and standard deviation of the contact torque on
the plate (N m, its magnitude: the grains resist the drive) and the mean plate height (mm).

The *error* of a fraction is its mean torque minus the finest fraction's, seed by seed (same
seed, same pour). It only means something beside the *noise floor*: the spread of the mean
torque between seeds at one fraction, i.e. what a different but equivalent bed changes. A time
step is accurate enough when its error stays within that floor.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from couette_dem.analysis import storage
from couette_dem.bench.record import keep, machine_line, num, stamp, work_folder
from couette_dem.common.errors import ConfigError
from couette_dem.common.files import TIMESTEP_JSON
from couette_dem.engine.runner import EngineProfile
from couette_dem.runs.run import run_scene
from couette_dem.scene import config, time_steps
from couette_dem.scene.config import Scene
from couette_dem.scene.plan import make_plan
from couette_dem.stats.timeseries import block_standard_error

#: time steps of the benchmark, in Rayleigh times (the finest is the reference), and its seeds
FRACTIONS = (0.05, 0.1, 0.2, 0.3)
SEEDS = (1, 2, 3)


def point_scenes(
    base: Scene, fractions: Sequence[float], seeds: Sequence[int], measure_time: float, spinup_time: float
) -> dict[tuple[float, int], Scene]:
    """{(fraction, seed): scene} of every point, each checked with its plan before any run.

    Parameters
    ----------
    base : Scene
        The scene; its time step is replaced by ``fraction`` Rayleigh times.
    fractions : sequence of float
        Time steps in Rayleigh times, each named once.
    seeds : sequence of int
        Seeds of the pour (``run.seed``), each named once.
    measure_time, spinup_time : float
        Simulated time measured and spun up per run (s).

    Raises
    ------
    ConfigError
        If a fraction or a seed repeats, or a point is not a valid scene (a step beyond the
        measured stable region, say).
    """
    for flag, values in (("--fractions", list(fractions)), ("--seeds", list(seeds))):
        if len(set(values)) != len(values):
            raise ConfigError(flag, values, "must name each value once")
    scenes = {}
    for frac in fractions:
        for seed in seeds:
            s = replace(
                base,
                numerics=replace(base.numerics, timestep=None, timestep_fraction=frac),
                run=replace(base.run, measure_time=measure_time, spinup_time=spinup_time, seed=seed),
            )
            make_plan(s)  # checks the scene and its derived numbers
            scenes[frac, seed] = s
    return scenes


def measure(scene: Scene, out: Path, beds: str | Path | None = None) -> dict:
    """Run ``scene`` in the run folder ``out``.

    Returns
    -------
    dict
        ``wall_time`` (s, the measuring run's), ``atom_steps_per_s``, the contact torque's
        magnitude ``torque`` (mean, N m), ``torque_se`` (its block standard error, N m) and
        ``torque_std`` (N m), and ``height_mm`` (mean plate height, mm).
    """
    text = config.dumps_toml(scene.to_dict())
    outcome = run_scene(scene, out, scene_text=text, force=True, progress=False, plot=False, beds=beds)
    tr = storage.read_trace(out)
    torque = -np.asarray(tr["contact_torque"])  # magnitude: the grains resist the drive
    return {
        "wall_time": outcome.wall_time,
        "atom_steps_per_s": outcome.atom_steps_per_second,
        "torque": float(torque.mean()),
        "torque_se": block_standard_error(torque),
        "torque_std": float(torque.std()),
        "height_mm": 1e3 * float(np.mean(tr["plate_height"])),
    }


def summarize(runs: list[dict], fractions: Sequence[float], seeds: Sequence[int]) -> list[dict]:
    """One row per fraction (finest first) of the ``runs`` ({``fraction``, ``seed``, ``timestep``
    and :func:`measure`'s keys}): ``fraction``, ``timestep`` (s), ``wall_time`` (median, s),
    ``cost`` (over the finest fraction's), ``torque`` (mean over seeds, N m), ``torque_se``
    (its standard error, N m), ``torque_std`` and ``height_mm`` (means over seeds), ``error``
    (mean over seeds of the torque minus the finest fraction's, same seed, N m) and
    ``seed_spread`` (std of the mean torque over seeds, N m; NaN with one seed)."""
    fractions = sorted(fractions)
    at = {(r["fraction"], r["seed"]): r for r in runs}
    ref = fractions[0]
    ref_wall = statistics.median(at[ref, s]["wall_time"] for s in seeds)
    table = []
    for frac in fractions:
        rows = [at[frac, s] for s in seeds]
        wall = statistics.median(r["wall_time"] for r in rows)
        table.append(
            {
                "fraction": frac,
                "timestep": rows[0]["timestep"],
                "wall_time": wall,
                "cost": wall / ref_wall,
                "torque": statistics.fmean(r["torque"] for r in rows),
                "torque_se": math.sqrt(sum(r["torque_se"] ** 2 for r in rows)) / len(rows),
                "torque_std": statistics.fmean(r["torque_std"] for r in rows),
                "height_mm": statistics.fmean(r["height_mm"] for r in rows),
                "error": statistics.fmean(at[frac, s]["torque"] - at[ref, s]["torque"] for s in seeds),
                "seed_spread": statistics.stdev(r["torque"] for r in rows) if len(rows) > 1 else math.nan,
            }
        )
    return table


def timestep_benchmark(
    scene_path: str | Path,
    *,
    fractions: Sequence[float] = FRACTIONS,
    seeds: Sequence[int] = SEEDS,
    measure_time: float = 0.5,
    spinup_time: float = 0.3,
    beds: str | Path | None = None,
    out: str | Path | None = None,
    say: Callable[[str], None] = print,
) -> dict:
    """Run the scene at every fraction and seed (every point checked first) and compare.

    Parameters
    ----------
    scene_path : str or Path
        Scene file (TOML).
    fractions : sequence of float
        Time steps in Rayleigh times; the finest is the reference.
    seeds : sequence of int
        Seeds of the pour, each run at every fraction.
    measure_time, spinup_time : float
        Simulated time measured and spun up per run (s).
    beds : str or Path, optional
        The store of prepared beds (default :func:`couette_dem.beds.store.default_store`).
    out : str or Path, optional
        Folder that keeps the runs (``f{fraction}_s{seed}``) and the result
        (:data:`couette_dem.common.files.TIMESTEP_JSON`); None: a temporary folder.
    say : callable
        Progress, one line per run.

    Returns
    -------
    dict
        ``machine``, ``date``, ``engine``, ``ranks`` (per run), ``scene``, ``n_atoms``,
        ``rayleigh_time`` (s), ``measure_time``, ``spinup_time`` (s), ``fractions`` (sorted),
        ``seeds``, ``runs`` (every point: ``fraction``, ``seed``, ``timestep`` (s) and
        :func:`measure`'s keys) and ``table`` (:func:`summarize`).
    """
    fractions, seeds = sorted(fractions), list(seeds)
    data, _ = config.read_scene_file(scene_path)
    scenes = point_scenes(
        config.scene_from_dict(data, source=str(scene_path)), fractions, seeds, measure_time, spinup_time
    )
    first = scenes[fractions[0], seeds[0]]
    version = EngineProfile().version()
    res = {
        **stamp(engine=version),
        "engine": version,
        "ranks": first.numerics.ranks,
        "scene": str(scene_path),
        "n_atoms": make_plan(first).summary()["n_atoms"],
        "rayleigh_time": time_steps.rayleigh_time(first.grains),
        "measure_time": measure_time,
        "spinup_time": spinup_time,
        "fractions": fractions,
        "seeds": seeds,
    }
    runs = []
    with work_folder(out, "couette_dt_") as folder:
        for seed in seeds:
            for frac in fractions:
                r = {"fraction": frac, "seed": seed, "timestep": time_steps.timestep(scenes[frac, seed])}
                r.update(measure(scenes[frac, seed], folder / f"f{frac:g}_s{seed}", beds))
                runs.append(r)
                say(
                    f"  ran fraction {frac:g}, seed {seed}: {r['wall_time']:.1f} s, mean torque "
                    f"{r['torque']:.6f} +- {r['torque_se']:.2g} N m"
                )
        res["runs"] = runs
        res["table"] = summarize(runs, fractions, seeds)
        return keep(res, out, TIMESTEP_JSON)


def format_report(res: dict) -> str:
    """The report of :func:`timestep_benchmark`: the machine, the engine and the scene, then one
    line per fraction (:func:`summarize`'s columns) and what the columns mean."""
    lines = [
        machine_line(res),
        f"engine: {res['engine']}, {res['ranks']} rank(s) per run",
        f"scene: {res['scene']} ({res['n_atoms']} atoms; Rayleigh time {num(res['rayleigh_time']):.3g} s; "
        f"{num(res['measure_time']):g} s measured)",
        f"{'fraction':>8} {'dt (s)':>10} {'wall s':>8} {'cost':>6} {'torque N m':>11} {'+-':>9} "
        f"{'std N m':>9} {'height mm':>9} {'error N m':>10} {'seed spread':>11}",
    ]
    for r in res["table"]:
        v = {k: num(x) for k, x in r.items()}
        lines.append(
            f"{v['fraction']:>8g} {v['timestep']:>10.3g} {v['wall_time']:>8.1f} {v['cost']:>6.2f} "
            f"{v['torque']:>11.5f} {v['torque_se']:>9.2g} {v['torque_std']:>9.3g} {v['height_mm']:>9.4f} "
            f"{v['error']:>+10.2g} {v['seed_spread']:>11.2g}"
        )
    lines.append(
        "cost: median wall time over the finest fraction's; error: mean over seeds of the mean "
        "torque minus the finest fraction's (same seed); seed spread: std of the mean torque over seeds"
    )
    return "\n".join(lines)
