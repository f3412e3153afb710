"""The shape decision of ``couette-dem fit --json`` on series whose law and correlation are known
(:mod:`couette_dem.bench.shape_checks`): how often each verdict and each sign of the skewness
came out, and the effective sample size against the true ``n / tau``; ``--out FILE`` also writes
the JSON with the machine and the date.

Usage::

    python scripts/shape_checks.py [--seeds 30] [--samples 30000] [--taus 1 10 99] [--json] [--out FILE]
"""

import argparse
import json
import time
from pathlib import Path

from couette_dem.bench.shape_checks import format_rows, shape_checks
from couette_dem.common import machine


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--samples", type=int, default=30_000)
    parser.add_argument("--taus", type=float, nargs="+", default=[1, 10, 99])
    parser.add_argument("--sigma", type=float, default=0.5)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--out", help="also write the JSON here, with the machine and the date")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    rows = shape_checks(args.seeds, args.samples, args.taus, args.sigma)
    result = {"rows": rows, "samples": args.samples, "seeds": args.seeds, "sigma": args.sigma}
    result.update(elapsed_s=time.perf_counter() - start, machine=machine.describe(), date=time.strftime("%Y-%m-%d"))
    if args.out:
        Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    if args.json:
        print(json.dumps(result, indent=1))
        return
    print(format_rows(rows))
    print(f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
