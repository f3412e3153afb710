"""Sub-commands ``bench speed-error`` (run time against error, presets, the deck's waste) and
``bench stability`` (the stable time steps across the stiffness range)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from couette_dem.common.files import SPEED_ERROR_JSON

from .args import count
from .fbm_cmds import _clean


def register(sub) -> None:
    bench = sub.add_parser("bench", help="benchmarks of the engine runs: speed against error, stability")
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
    p.add_argument(
        "--beds",
        default=None,
        metavar="DIR",
        help="store of prepared beds (default the runs' store: a second benchmark prepares none)",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--plot", metavar="PNG", help="write the Pareto plot (wall time against error)")
    p.set_defaults(func=cmd_speed_error)

    p = inner.add_parser("stability", help="map of the stable time steps against the grains' stiffness")
    p.add_argument("--quick", action="store_true", help="every other time step of the full map")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--plot", metavar="PNG", help="write the map as a figure")
    p.set_defaults(func=cmd_stability)


def _say(quiet: bool):
    return (lambda text: None) if quiet else (lambda text: print(text, file=sys.stderr))


def cmd_speed_error(args: argparse.Namespace) -> int:
    from couette_dem.bench import speed_error

    out = Path(args.out)
    seeds = args.seeds or (2 if args.quick else 3)
    res = speed_error.run_benchmark(
        out, quick=args.quick, seeds=seeds, presets=not args.no_presets, beds=args.beds, say=_say(False)
    )
    deck = speed_error.deck_speedup(
        speed_error.benchmark_base(args.quick), out, repeats=1 if args.quick else 2, beds=args.beds, say=_say(False)
    )
    res["deck_speedup"] = deck["deck_speedup"]
    res["deck"] = deck
    (out / SPEED_ERROR_JSON).write_text(json.dumps(_clean(res), indent=2, default=str) + "\n")
    if args.plot:
        from couette_dem.reports.bench_figures import plot_speed_error

        plot_speed_error(res, args.plot)
    if args.json:
        print(json.dumps(_clean(res), indent=2, default=str))
    else:
        print(speed_error.format_table(res))
        d = res["deck"]
        print(
            f"deck_speedup {d['deck_speedup']:.3f} (all outputs and diagnostics on / none), monitor cost "
            f"{100 * d['monitor_cost']:.1f} %, traces differ by {d['trace_max_difference']:.3g} rad"
        )
    return 0


def cmd_stability(args: argparse.Namespace) -> int:
    from couette_dem.bench import stability_map

    res = stability_map.stability_map(quick=args.quick, say=_say(args.json))
    if args.plot:
        from couette_dem.reports.bench_figures import plot_stability_map

        plot_stability_map(res, args.plot)
    if args.json:
        print(json.dumps(_clean(res), indent=2, default=str))
    else:
        print(stability_map.format_map(res))
        print(f"stable at every modulus up to {res['stable_everywhere']} Rayleigh times")
    return 0
