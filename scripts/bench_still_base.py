"""A deep bed with and without a still base (``cell.frozen_below``), side by side
(:mod:`couette_dem.bench.still_base` says what is run and compared). Runs and beds are kept
(``--out``, ``--beds``): a second call prepares nothing. About ten minutes on two cores with the
defaults, most of it the beds' preparation.

    python3 scripts/bench_still_base.py [--layers 15] [--moving 5 10] [--seeds 2] [--ranks 2] [--json]
        [--result docs/data/bench/still_base.json]
"""

from __future__ import annotations

import argparse
import json

from couette_dem.bench import record
from couette_dem.bench.still_base import StillBase, format_still_base, still_base
from couette_dem.cli.args import add_result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--layers", type=float, default=15.0, help="bed depth, grain diameters (default 15)")
    p.add_argument(
        "--moving",
        type=float,
        nargs="+",
        default=[5.0],
        help="diameters left moving on top, one or more (default 5)",
    )
    p.add_argument("--seeds", type=int, default=2, help="unfrozen runs, one bed each (default 2)")
    p.add_argument("--ranks", type=int, default=2, help="MPI ranks (default 2)")
    p.add_argument("--measure-time", type=float, default=0.25, help="s (default 0.25)")
    p.add_argument("--settle-time", type=float, default=0.4, help="longest settle, s (default 0.4)")
    p.add_argument("--out", default="still_base_bench", help="folder of the runs")
    p.add_argument("--beds", default=None, help="bed store (default: the machine's)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_result(p, "docs/data/bench/still_base.json")
    args = p.parse_args()
    started = record.stamp(engine=True)  # the load average before the runs
    setup = StillBase(args.layers, tuple(args.moving), args.seeds, args.ranks, args.measure_time, args.settle_time)
    res = record.write_result(still_base(setup, args.out, args.beds), args.result, started)
    print(json.dumps(res, indent=2, default=float) if args.json else format_still_base(res))


if __name__ == "__main__":
    main()
