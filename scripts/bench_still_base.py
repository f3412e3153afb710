"""A deep bed with and without a still base (``cell.frozen_below``), paired: each seed's bed measured
unfrozen and frozen at each depth, and the equivalence of the torque's std, skewness and mean and of
the static torques' std tested against a stated margin (:func:`couette_dem.bench.still_pairs.still_equivalence`).
``--stick-slip``: the stick-slip cell, the only one with static torques f_s. Runs and beds are kept
(``--out``, ``--beds``): a second call runs nothing it finished. ``--result`` is written at each seed's
end from the second on (``seeds_done`` of ``seeds``). ``--single-frozen``: the older form.

    python3 scripts/bench_still_base.py --stick-slip [--layers 15] [--moving 5 10] [--seeds 8] [--jobs 2]
        [--margin-std 0.1] [--result docs/data/bench/still_equivalence.json]
"""

from __future__ import annotations

import argparse
import json

from couette_dem.bench import record
from couette_dem.bench import still_base as sb
from couette_dem.bench import still_pairs as sp
from couette_dem.bench.still_equivalence import MARGINS
from couette_dem.cli.args import add_result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--layers", type=float, default=15.0, help="bed depth, grain diameters (default 15)")
    p.add_argument("--moving", type=float, nargs="+", default=[5.0, 10.0], help="diameters left moving (5 10)")
    p.add_argument("--seeds", type=int, default=8, help="seeds, one prepared bed each (default 8)")
    p.add_argument("--ranks", type=int, default=1, help="MPI ranks of each run (default 1)")
    p.add_argument("--jobs", type=int, default=1, help="seeds run at once (default 1)")
    p.add_argument("--stick-slip", action="store_true", help="the stick-slip cell: slips, and f_s")
    p.add_argument("--measure-time", type=float, default=None, help="s (default 0.25; stick-slip 8)")
    p.add_argument("--settle-time", type=float, default=0.4, help="longest settle, s (default 0.4)")
    p.add_argument("--skip", type=float, default=None, help="transient left out, s (default: MSER-5 per run)")
    for name, margin in MARGINS.items():
        p.add_argument(f"--margin-{name.replace('_', '-')}", type=float, default=margin, help=f"(default {margin})")
    p.add_argument("--alpha", type=float, default=0.05, help="level of each test (default 0.05)")
    p.add_argument("--single-frozen", action="store_true", help="the older form (docs/data/bench/still_base.json)")
    p.add_argument("--out", default="still_base_bench", help="folder of the runs")
    p.add_argument("--beds", default=None, help="bed store (default: the machine's)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_result(p, "docs/data/bench/still_equivalence.json (--single-frozen: still_base.json)")
    args = p.parse_args()
    started = record.stamp(engine=True)  # the load average before the runs
    measure = args.measure_time or (8.0 if args.stick_slip else 0.25)
    keys = {"ranks": args.ranks, "settle_time": args.settle_time, "stick_slip": args.stick_slip, "skip": args.skip}
    setup = sb.StillBase(args.layers, tuple(args.moving), args.seeds, measure_time=measure, **keys)
    if args.single_frozen:
        res, show = sb.still_base(setup, args.out, args.beds), sb.format_still_base
    else:
        margins = {name: getattr(args, f"margin_{name}") for name in MARGINS}
        so_far = (lambda partial: record.write_result(partial, args.result, started)) if args.result else None
        options = {"jobs": args.jobs, "margins": margins, "alpha": args.alpha, "on_seeds": so_far}
        res, show = sp.still_equivalence(setup, args.out, args.beds, **options), sp.format_still_equivalence
    res = record.write_result(res, args.result, started)
    print(json.dumps(res, indent=2, default=float) if args.json else show(res))


if __name__ == "__main__":
    main()
