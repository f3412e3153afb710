"""Stiffness toward glass: the torque statistics of one small cell at 10 MPa, 100 MPa and 1 GPa,
side by side, extrapolated to glass (:mod:`couette_dem.bench.stiffness` says how).

    python3 scripts/bench_stiffness.py [--moduli 1e7 1e8 1e9] [--seeds 2] [--jobs 2] [--stick-slip]
                                       [--out bench_stiffness] [--result docs/data/bench/stiffness.json]
"""

from __future__ import annotations

import argparse

from couette_dem.bench import stiffness
from couette_dem.bench.record import stamp, write_result
from couette_dem.cli.args import add_result
from couette_dem.common import jsonio
from couette_dem.common.files import STIFFNESS_JSON


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--moduli", type=float, nargs="+", default=[1e7, 1e8, 1e9], help="Young's moduli, Pa")
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--jobs", type=int, default=2, help="runs at once (one rank each)")
    p.add_argument("--out", default="bench_stiffness", help="folder kept with every run and bed")
    p.add_argument(
        "--settle-time",
        type=float,
        default=None,
        help="longest settle, s (default the benchmark's 0.15, which stiff beds can outlast: the run warns)",
    )
    p.add_argument("--lay-time", type=float, default=None, help="longest landing of the plate, s (default 0.1)")
    p.add_argument("--stick-slip", action="store_true", help="the stick-slip drive, and the static torques f_s")
    p.add_argument("--measure-time", type=float, default=None, help="measured time, s (stick-slip default 3)")
    add_result(p, "docs/data/bench/stiffness.json")
    args = p.parse_args()
    started = stamp(engine=True)
    options = {k: getattr(args, k) for k in ("jobs", "settle_time", "lay_time", "stick_slip", "measure_time")}
    result = write_result(stiffness.stiffness(args.moduli, args.seeds, args.out, **options), args.result, started)
    jsonio.write_json(f"{args.out}/{STIFFNESS_JSON}", result)
    print(stiffness.format_table(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
