"""Bad input, many examples: scene files and sweep files made from the shipped ones by one change
each (the strategies of :mod:`couette_dem.bench.bad_scenes` and :mod:`couette_dem.bench.bad_sweeps`,
the same that ``tests/bench/test_bad_input.py`` runs a few hundred of) judged by ``couette-dem
check``'s function and the sweep file's reader: how many were accepted, refused in one clear
line, escaped as a traceback (must be 0) or hung, and the slowest refusal. Needs the test extras
(hypothesis, tomli-w) and runs no engine.

    python3 scripts/bad_input_bench.py [--examples 5000] [--seed 0] [--hang-seconds 60]
        [--result docs/data/bench/bad_input.json]
"""

from __future__ import annotations

import argparse

from couette_dem.bench.bad_input import run_many
from couette_dem.bench.record import stamp, write_result
from couette_dem.cli.args import add_result, count, real
from couette_dem.common import jsonio
from couette_dem.studies.scene_plan import check_report
from couette_dem.studies.sweep_file import read_sweep_file


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--examples", type=count(1), default=5000, help="cases to generate and judge (default 5000)")
    ap.add_argument("--seed", type=count(0), default=0, help="hypothesis' seed (default 0)")
    ap.add_argument("--sweep-share", type=real(0.0), default=0.3, help="share of sweep files (default 0.3)")
    ap.add_argument(
        "--hang-seconds", type=real(0.0, strict=True), default=60.0, help="a case past this (s) is a hang (default 60)"
    )
    add_result(ap, "docs/data/bench/bad_input.json")
    args = ap.parse_args(argv)
    started = stamp()
    checks = {"scene": check_report, "sweep": read_sweep_file}
    result = run_many(args.examples, checks, args.seed, args.hang_seconds, args.sweep_share)
    result.update(seed=args.seed, hang_seconds=args.hang_seconds)
    full = write_result(result, args.result, started)
    print(jsonio.dumps({k: v for k, v in full.items() if k != "found"}))
    return 1 if result["tracebacks"] or result["hangs"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
