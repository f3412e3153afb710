"""Sub-commands ``bench speed-error`` (run time against error, presets, the deck's waste),
``bench stability`` (the stable time steps across the stiffness range), ``bench plan`` (the
planned cost of measured sweeps against what they spent) and ``bench fbm`` (the
fiber bundle kernel against plain Python; ``fbm-bench`` is the same command); ``bench engine``,
``bench dumps`` and ``bench timestep`` come from :mod:`couette_dem.cli.bench_engine_cmds`."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from . import bench_engine_cmds
from .args import add_beds, add_json, add_result, count
from .output import emit


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench`` (and ``fbm-bench``) to the ``couette-dem`` parser."""
    bench = sub.add_parser(
        "bench",
        help="benchmarks: engine speed against error, stability, fiber bundle kernel, engine throughput, "
        "dump reader, time step",
    )
    inner = bench.add_subparsers(dest="bench_command", metavar="BENCH")
    inner.required = True

    p = inner.add_parser("speed-error", help="wall time and error of the torque statistics along each knob")
    p.add_argument(
        "--quick",
        action="store_true",
        help="one value per knob, two seeds of noise, 0.25 s measured per run (a few minutes)",
    )
    p.add_argument("--out", default="bench_speed_error", help="folder kept with every run (default bench_speed_error)")
    p.add_argument("--seeds", type=count(2), default=None, help="reference seeds for the noise (default 3; quick 2)")
    p.add_argument("--no-presets", action="store_true", help="skip the presets")
    p.add_argument("--knobs", nargs="+", metavar="NAME", help="run only these knobs (default all)")
    add_beds(p, "the runs' store: a second benchmark prepares none")
    add_result(p, "docs/data/bench/speed_error.json, and neighbours.json for the neighbour knobs")
    add_json(p)
    p.add_argument("--plot", metavar="PNG", help="write the Pareto plot (wall time against error)")
    p.set_defaults(func=cmd_speed_error)

    p = inner.add_parser("stability", help="map of the stable time steps against the grains' stiffness")
    p.add_argument("--quick", action="store_true", help="every other time step of the full map")
    add_result(p, "docs/data/bench/stability.json")
    add_json(p)
    p.add_argument("--plot", metavar="PNG", help="write the map as a figure")
    p.set_defaults(func=cmd_stability)
    bench_engine_cmds.register(inner)

    p = inner.add_parser("plan", help="the planned cost of measured sweeps (sweep --plan) against what they spent")
    p.add_argument(
        "folders",
        nargs="*",
        metavar="FOLDER",
        help="measured sweeps: folders with published.json and sweep.json (default docs/data/studies/*)",
    )
    p.add_argument("--root", default=".", help="the folder the sweep files are relative to (default .)")
    p.add_argument(
        "--calibration",
        default=None,
        metavar="FILE",
        help="the cost model's calibration file where a folder has none (default this machine's)",
    )
    add_result(p, "docs/data/bench/plan_check.json")
    add_json(p)
    p.set_defaults(func=cmd_plan_check)

    fbm_help = "bundles/s of the compiled fiber bundle kernel against the plain-Python loop"
    for p in (inner.add_parser("fbm", help=fbm_help), sub.add_parser("fbm-bench", help=fbm_help + " (= bench fbm)")):
        p.add_argument("--fibers", type=count(2), default=100, help="fibers per bundle (default 100)")
        p.add_argument("--bundles", type=count(1), default=100_000, help="bundles for the compiled kernel")
        p.add_argument("--python-bundles", type=count(1), default=300, help="bundles for the plain-Python loop")
        p.add_argument("--thresholds", default="weibull:shape=2", metavar="SPEC", help="threshold SPEC")
        p.add_argument("--repeats", type=count(1), default=3, help="timings per figure (median reported)")
        p.add_argument("--threads", type=count(1), default=1, help="numba threads (default 1: one core)")
        p.add_argument("--els-bundles", type=count(1), default=100_000, help="bundles of the ELS timings")
        sizes, help_sizes = [100, 1000, 10_000, 30_000, 100_000, 300_000], "fibers a bundle at which the heap's and"
        help_sizes += " the scan's kernels are timed (default %(default)s; none: skip)"
        p.add_argument("--sizes", type=count(2), nargs="*", default=sizes, metavar="N", help=help_sizes)
        p.add_argument("--scan-max", type=count(2), default=30_000, help="largest N the scan's kernel is timed at")
        add_result(p, "docs/data/bench/fbm.json")
        add_json(p)
        p.set_defaults(func=cmd_fbm_bench)


def _say(quiet: bool) -> Callable[[str], None]:
    """Progress on stderr (nothing when ``quiet``)."""
    return (lambda text: None) if quiet else (lambda text: print(text, file=sys.stderr))


def cmd_speed_error(args: argparse.Namespace) -> int:
    from couette_dem.bench import record, speed_error

    res = speed_error.speed_error_report(
        args.out,
        quick=args.quick,
        seeds=args.seeds,
        presets=not args.no_presets,
        beds=args.beds,
        plot=args.plot,
        say=_say(False),
        knobs=args.knobs,
    )
    res = record.write_result(res, args.result)
    return emit(res, args.json, lambda _: speed_error.format_report(res))


def cmd_plan_check(args: argparse.Namespace) -> int:
    from pathlib import Path

    from couette_dem.bench import record
    from couette_dem.studies.plan_check import format_check, plan_check

    started = record.stamp()
    folders = args.folders or sorted(p.parent for p in (Path(args.root) / "docs/data/studies").glob("*/published.json"))
    res = record.write_result(plan_check(folders, args.root, args.calibration), args.result, started)
    return emit(res, args.json, lambda _: format_check(res))


def cmd_stability(args: argparse.Namespace) -> int:
    from couette_dem.bench import record, stability_map

    res = stability_map.stability_report(quick=args.quick, plot=args.plot, say=_say(args.json))
    res = record.write_result(res, args.result)
    return emit(res, args.json, lambda _: stability_map.format_report(res))


def cmd_fbm_bench(args: argparse.Namespace) -> int:
    from couette_dem.bench import record
    from couette_dem.fbm.bench import benchmark, format_benchmark

    started = record.stamp()
    res = benchmark(
        n_fibers=args.fibers,
        n_bundles=args.bundles,
        python_bundles=args.python_bundles,
        thresholds=args.thresholds,
        repeats=args.repeats,
        threads=args.threads,
        els_bundles=args.els_bundles,
        sizes=tuple(args.sizes),
        scan_max=args.scan_max,
    )
    # the machine as it was when the benchmark started (its load average), with the benchmark's numba threads
    res = record.write_result({**res, "machine": {**res["machine"], **started["machine"]}}, args.result, started)
    return emit(res, args.json, lambda _: format_benchmark(res))
