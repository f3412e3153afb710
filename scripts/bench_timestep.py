"""Time step against error: the cost and the accuracy of a run, fraction by fraction, in one run.

    python scripts/bench_timestep.py [SCENE.toml] [--fractions 0.05 0.1 0.2 0.3] [--seeds 1 2 3]
                                     [--measure-time 0.5] [--spinup-time 0.3]

Runs the scene (default: scripts/demo.toml, shortened) at each time step, given as a fraction of
the Rayleigh time, and for each seed (a seed changes the pour, so two seeds are two independent
beds). For every fraction it prints the median wall time and its ratio to the finest fraction's,
and the measured statistics of the sheared bed: mean and standard deviation of the contact
torque on the plate (N m) and the mean plate height (mm).

The error of a fraction is its mean torque minus the finest fraction's, seed by seed (same seed,
same pour). It only means something beside the *noise floor*: the spread of the mean torque
between seeds at one fraction, i.e. what a different but equivalent bed changes. A time step is
accurate enough when its error stays within that floor. Machine and engine are printed with the
figures.
"""

import argparse
import math
import os
import platform
import statistics
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from couette_dem.analysis import storage
from couette_dem.engine.runner import EngineProfile
from couette_dem.runs.run import run_scene
from couette_dem.scene import config, derived
from couette_dem.scene.plan import make_plan
from couette_dem.stats.timeseries import block_standard_error

HERE = Path(__file__).resolve().parent


def measure(scene, out):
    """Run ``scene`` in ``out``; return wall time (s), atom-steps/s and the trace statistics."""
    text = config.dumps_toml(scene.to_dict())
    outcome = run_scene(scene, out, scene_text=text, progress=False, plot=False)
    tr = storage.read_trace(out)
    torque = -np.asarray(tr["contact_torque"])  # magnitude: the grains resist the drive
    return {
        "wall": outcome.wall_time,
        "rate": outcome.atom_steps_per_second,
        "torque": float(torque.mean()),
        "torque_se": block_standard_error(torque),
        "torque_std": float(torque.std()),
        "height_mm": 1e3 * float(np.mean(tr["plate_height"])),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default=str(HERE / "demo.toml"))
    parser.add_argument(
        "--fractions",
        type=float,
        nargs="+",
        default=[0.05, 0.1, 0.2, 0.3],
        help="time steps, in Rayleigh times (finest first is the reference)",
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--measure-time", type=float, default=0.5, help="s measured per run")
    parser.add_argument("--spinup-time", type=float, default=0.3, help="s of spin-up per run")
    args = parser.parse_args(argv)
    fractions = sorted(args.fractions)
    base = config.load_scene(args.scene)
    scenes = {}
    for frac in fractions:  # validate every point before the first run
        for seed in args.seeds:
            s = replace(
                base,
                numerics=replace(base.numerics, timestep=None, timestep_fraction=frac),
                run=replace(base.run, measure_time=args.measure_time, spinup_time=args.spinup_time, seed=seed),
            )
            make_plan(s)  # checks the scene and its derived numbers
            scenes[frac, seed] = s
    first = scenes[fractions[0], args.seeds[0]]
    summary = make_plan(first).summary()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, {platform.platform()}")
    print(f"engine: {EngineProfile().version()}, {first.numerics.ranks} rank(s) per run")
    print(
        f"scene: {args.scene} ({summary['n_atoms']} atoms; Rayleigh time "
        f"{derived.rayleigh_time(first.grains):.3g} s; {args.measure_time:g} s measured)"
    )
    results = {}
    with tempfile.TemporaryDirectory(prefix="couette_dt_") as tmp:
        for seed in args.seeds:
            for frac in fractions:
                r = measure(scenes[frac, seed], Path(tmp) / f"f{frac:g}_s{seed}")
                r["dt"] = derived.timestep(scenes[frac, seed])
                results[frac, seed] = r
                print(
                    f"  ran fraction {frac:g}, seed {seed}: {r['wall']:.1f} s, mean torque "
                    f"{r['torque']:.6f} +- {r['torque_se']:.2g} N m",
                    file=sys.stderr,
                )
    ref = fractions[0]
    ref_wall = statistics.median(results[ref, s]["wall"] for s in args.seeds)
    print(
        f"{'fraction':>8} {'dt (s)':>10} {'wall s':>8} {'cost':>6} {'torque N m':>11} {'+-':>9} "
        f"{'std N m':>9} {'height mm':>9} {'error N m':>10} {'seed spread':>11}"
    )
    for frac in fractions:
        rows = [results[frac, s] for s in args.seeds]
        wall = statistics.median(r["wall"] for r in rows)
        torque = statistics.fmean(r["torque"] for r in rows)
        se = math.sqrt(sum(r["torque_se"] ** 2 for r in rows)) / len(rows)
        std = statistics.fmean(r["torque_std"] for r in rows)
        height = statistics.fmean(r["height_mm"] for r in rows)
        err = statistics.fmean(results[frac, s]["torque"] - results[ref, s]["torque"] for s in args.seeds)
        spread = statistics.stdev(r["torque"] for r in rows) if len(rows) > 1 else math.nan
        print(
            f"{frac:>8g} {rows[0]['dt']:>10.3g} {wall:>8.1f} {wall / ref_wall:>6.2f} {torque:>11.5f} "
            f"{se:>9.2g} {std:>9.3g} {height:>9.4f} {err:>+10.2g} {spread:>11.2g}"
        )
    print(
        "cost: median wall time over the finest fraction's; error: mean over seeds of the mean "
        "torque minus the finest fraction's (same seed); seed spread: std of the mean torque over seeds"
    )


if __name__ == "__main__":
    main()
