"""Engine throughput, serial against MPI ranks, measured side by side in one run:

    python scripts/bench_engine.py [SCENE.toml] [--ranks 1 2] [--repeats 1] [--measure-time 0.5]

Runs the scene (default: scripts/demo.toml with a shorter measuring stage and no spin-up) once
per rank count and repeat, in alternation, and prints per rank count the median wall time,
the median atom-steps per second, the ratio to the first rank count, and the peak resident
memory of the engine processes. Machine and engine version are printed with the figures.
"""

import argparse
import os
import platform
import resource
import statistics
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from couette_dem.engine.runner import EngineProfile
from couette_dem.runs.run import run_scene
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan

HERE = Path(__file__).resolve().parent


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default=str(HERE / "demo.toml"))
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--measure-time", type=float, default=0.5, help="s of measuring per run")
    args = parser.parse_args(argv)
    scene = config.load_scene(args.scene)
    scene = replace(scene, run=replace(scene.run, measure_time=args.measure_time, spinup_time=0.0))
    text = config.dumps_toml(scene.to_dict())
    summary = make_plan(scene).summary()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, {platform.platform()}")
    print(f"engine: {EngineProfile().version()}")
    print(
        f"scene: {args.scene} ({summary['n_atoms']} atoms, {summary['total_steps']} steps, "
        f"{summary['atom_steps']:.3g} atom-steps per run)"
    )
    results = {n: [] for n in args.ranks}
    with tempfile.TemporaryDirectory(prefix="couette_bench_") as tmp:
        for rep in range(args.repeats):
            for n in args.ranks:  # alternate, so that a slow spell of the machine hits both
                before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
                outcome = run_scene(
                    scene, Path(tmp) / f"r{n}_{rep}", scene_text=text, ranks=n, progress=False, plot=False
                )
                peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
                results[n].append((outcome.wall_time, outcome.atom_steps_per_second, max(peak, before)))
    base = statistics.median(r[1] for r in results[args.ranks[0]])
    print(f"{'ranks':>5} {'wall s (median)':>16} {'atom-steps/s':>14} {'ratio':>7} {'peak RSS MB':>12}")
    for n in args.ranks:
        wall = statistics.median(r[0] for r in results[n])
        rate = statistics.median(r[1] for r in results[n])
        rss = max(r[2] for r in results[n]) / 1024
        print(f"{n:>5} {wall:>16.1f} {rate:>14.3g} {rate / base:>7.2f} {rss:>12.0f}")
    print("* largest resident set of any one engine process (rank), over all its runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
