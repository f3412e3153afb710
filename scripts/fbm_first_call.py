"""The first and the second ``couette-dem fbm`` command of a fresh install, timed
(:mod:`couette_dem.fbm.first_call` says how the install is made fresh). Prints the wall and CPU
times, the first/second ratios and where the cache files went; ``--out`` writes them as JSON with
the machine (:func:`couette_dem.common.machine.describe`, load averages included) and the date.

    python3 scripts/fbm_first_call.py [--bundles 1000000] [--threads 1] [--bootstrap N] [--no-warm-up] [--out F]
        [--package DIR]
"""

from __future__ import annotations

import argparse
import datetime
import sys
from pathlib import Path

import couette_dem
from couette_dem.common.jsonio import write_json
from couette_dem.common.machine import describe
from couette_dem.fbm.first_call import first_call, format_first_call


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bundles", type=int, default=1_000_000)
    p.add_argument("--fibers", type=int, default=100)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument(
        "--bootstrap",
        type=int,
        default=None,
        help="resamples of the fits' intervals (default: the command's own, as a user runs it; 0: the run and the "
        "fits without intervals)",
    )
    p.add_argument(
        "--package",
        type=Path,
        default=Path(couette_dem.__file__).parent,
        help="the package folder to install (default: this one), e.g. an older commit's from git archive",
    )
    p.add_argument("--no-warm-up", dest="warm_up", action="store_false", help="time a fresh install without it")
    p.add_argument("--out", type=Path, default=None, help="write the figures as JSON there")
    args = p.parse_args()
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    options = {k: getattr(args, k) for k in ("bundles", "fibers", "threads", "bootstrap", "warm_up")}
    res = {"date": started, "machine_before": describe(), **first_call(args.package, **options), "machine": describe()}
    print(format_first_call(res))
    if args.out is not None:
        write_json(args.out, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
