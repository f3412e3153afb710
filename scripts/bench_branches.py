"""Branched against independent replicas on the stick-slip cell: slips per core-hour and f_s
(:mod:`couette_dem.studies.branch_bench` says what is compared), for two sweeps of one point of
``scripts/stickslip_fast.toml`` (5 s measured per replica). The result is written as JSON
(``DIR/bench_branches.json``, and ``--result FILE``) with the machine, the UTC date and the
command line (:func:`couette_dem.bench.record.stamp`).

    python scripts/bench_branches.py --out DIR [--independent 3] [--branches 4] [--jobs 2]
        [--result docs/data/bench_branches.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from couette_dem.bench.record import stamp, write_result
from couette_dem.cli.args import add_result
from couette_dem.common import jsonio
from couette_dem.common.files import BENCH_BRANCHES_JSON
from couette_dem.scene import config
from couette_dem.studies.branch_bench import branch_bench

SCENE = Path(__file__).with_name("stickslip_fast.toml")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True)
    p.add_argument("--independent", type=int, default=3, help="independent replicas (seeds 1..N)")
    p.add_argument("--branches", type=int, default=4, help="branches of seed 1")
    p.add_argument("--perturbation", type=float, default=1e-3)
    p.add_argument("--measure-time", type=float, default=5.0)
    p.add_argument("--jobs", type=int, default=2)
    add_result(p, "docs/data/bench_branches.json")
    args = p.parse_args()
    started = stamp(engine=True)  # the load average before the runs
    base, _ = config.read_scene_file(SCENE)
    base["run"]["measure_time"] = args.measure_time
    options = {k: getattr(args, k) for k in ("independent", "branches", "perturbation", "jobs")}
    results = write_result(branch_bench(base, args.out, **options), args.result, started)
    jsonio.write_json(Path(args.out) / BENCH_BRANCHES_JSON, results)
    print(json.dumps(jsonio.jsonable(results), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
