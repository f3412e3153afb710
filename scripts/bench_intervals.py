"""Do a point's replicas scatter as their skewness intervals say? Every point with two or more
replicas in the given sweep folders, its replicas' skewness of |f_r| against their own
moving-block bootstrap errors, and the bootstrap's variance shortfall over all of them
(:mod:`couette_dem.studies.replica_scatter`). Runs no engine; reads the run folders.

    python3 scripts/bench_intervals.py SWEEP_DIR [SWEEP_DIR ...] [--bootstrap 300]
        [--result docs/data/bench/replica_scatter.json]
"""

from __future__ import annotations

import argparse

from couette_dem.bench.record import stamp, write_result
from couette_dem.cli.args import add_result
from couette_dem.studies.replica_scatter import calibration


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+", metavar="SWEEP_DIR")
    p.add_argument("--bootstrap", type=int, default=300, help="resamples of each replica's bootstrap")
    add_result(p, "docs/data/bench/replica_scatter.json")
    args = p.parse_args()
    started = stamp()
    result = write_result(calibration(args.folders, bootstrap=args.bootstrap), args.result, started)
    for pt in result["points"]:
        spread = f"sd {pt['sd']:.3g}, rms s.e. {pt['rms_se']:.3g}"
        print(f"{pt['study']} {pt['point']}: k {pt['k']}, {spread}, q {pt['q']:.3g}")
    print(
        f"over {result['df']} degrees of freedom: variance inflation {result['inflation']:.3g} "
        f"[{result['inflation_low']:.3g}, {result['inflation_high']:.3g}], p = {result['p_value']:.2g}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
