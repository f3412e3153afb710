"""A measured short run of the paper's cell: its real throughput and memory, and from them the
cost of one Fig. 2 point at paper scale (:mod:`couette_dem.bench.paper_cell` says how).

    python3 scripts/paper_cell_probe.py [--np 1 2] [--out DIR] [--beds DIR] [--run-dir DIR ...]
                                        [--result docs/data/bench/paper_cell.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from couette_dem.bench import paper_cell
from couette_dem.bench.record import stamp, with_stamp, write_result
from couette_dem.cli.args import add_result

SCENE = Path(__file__).with_name("paper_cell.toml")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--np", type=int, nargs="+", default=[2], help="MPI ranks of each probe")
    p.add_argument("--out", default="paper_cell_probe", help="the probes' folder (one run folder per rank count)")
    p.add_argument("--beds", default=None, help="bed store (default the machine's)")
    p.add_argument("--run-dir", nargs="+", default=None, help="summarise these probe run folders instead of running")
    p.add_argument(
        "--stamp-from",
        default=None,
        help="with --run-dir: a result JSON of the first probe, whose machine and date (load before the runs) are kept",
    )
    add_result(p, "docs/data/bench/paper_cell.json")
    args = p.parse_args()
    started = stamp(engine=True)
    if args.run_dir is None:
        run_dirs = paper_cell.run_probes(SCENE, args.np, args.out, beds=args.beds)
    else:
        run_dirs = [Path(d) for d in args.run_dir]
        if args.stamp_from:  # the machine and the date of the runs, not of this summary (the command stays this one)
            kept = json.loads(Path(args.stamp_from).read_text())
            started = with_stamp({k: kept[k] for k in ("machine", "date") if k in kept}, started)
    probes = [paper_cell.summarise(d, SCENE, "scripts/paper_cell.toml") for d in run_dirs]
    result = write_result(paper_cell.combine(probes, SCENE), args.result, started)
    print(json.dumps(result, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
