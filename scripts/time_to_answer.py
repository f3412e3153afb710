"""Time to a statistical answer: slips per core-hour of a seed ensemble against a reference run
(:mod:`couette_dem.bench.time_to_answer` says how).

    python scripts/time_to_answer.py --reference stickslip_run --scene scripts/stickslip_fast.toml \\
        --seeds 1 2 --jobs 2 --out tta_run [--json] [--skip S|auto] [--analyse-only]
    python scripts/time_to_answer.py --reference-scene scripts/stickslip_deep.toml \\
        --reference tta_deep/before --scene scripts/stickslip_deep_frozen.toml --seeds 1 --jobs 1 \\
        --out tta_deep/after --skip 1 --result docs/data/bench/time_to_answer_deep.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from couette_dem.bench import record
from couette_dem.bench import time_to_answer as tta
from couette_dem.cli.args import add_result
from couette_dem.scene import config


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reference", required=True, help="run folder of the reference stick-slip run")
    ap.add_argument(
        "--reference-scene",
        default=None,
        help="run this scene as the reference, beside the ensemble, into --reference (its first seed)",
    )
    ap.add_argument("--scene", required=True, help="scene file of the ensemble")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2], help="run.seed of each member")
    ap.add_argument("--jobs", type=int, default=2, help="members run at a time, one core each")
    ap.add_argument("--out", required=True, help="folder of the ensemble (new or empty)")
    ap.add_argument("--beds", default=None, help="store of prepared beds (default the user's)")
    ap.add_argument("--analyse-only", action="store_true", help="read the ensemble already in --out")
    ap.add_argument(
        "--skip",
        type=lambda s: s if s == "auto" else float(s),
        default="auto",
        help="each run's transient: 'auto' (MSER-5, the default) or seconds, the same for every run",
    )
    ap.add_argument("--json", action="store_true", help="print JSON")
    add_result(ap, "docs/data/bench/time_to_answer.json")
    args = ap.parse_args(argv)
    started = record.stamp(engine=True)  # the load average before the runs
    out, reference = Path(args.out), Path(args.reference)
    base = config.parse_toml(Path(args.scene).read_text(), source=args.scene)
    if args.analyse_only:  # the machine and the date of the runs, not of this analysis (the command stays this one)
        runs, ran = tta.read_members(out)
        started = record.with_stamp(ran, started)
    else:
        options = {"jobs": args.jobs, "beds": args.beds, "reference_scene": args.reference_scene}
        runs = tta.run_members(
            base, args.seeds, out, reference=reference, say=lambda s: print(s, file=sys.stderr), **options
        )
        tta.write_members(out, runs, started)
    res = tta.answer(runs, reference, args.scene, skip=args.skip, jobs=args.jobs)
    res = record.write_result(res, args.result, started)
    print(json.dumps(res, indent=2) if args.json else tta.format_answer(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
