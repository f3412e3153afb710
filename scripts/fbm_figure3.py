"""Reproduce Fig. 3 of Dalton et al.: random fiber bundles of N = 100 fibers.

For exponential, Gumbel, Weibull and log-normal thresholds: which of the shifted log-normal
and the Gaussian fits the bundle strengths S/N better, and the tail of the fiber loads just
before the final rupture (exponential rate, stretched-exponential exponent beta). Prints the
table and writes a two-panel PNG.

    python scripts/fbm_figure3.py --bundles 100000 --out fbm_figure3.png [--json table.json]
"""

import argparse
import json
import sys
import time

from couette_dem.common.errors import CouetteError
from couette_dem.fbm.figure import FIGURE3_FAMILIES, figure3, format_table, table_rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fibers", type=int, default=100, help="fibers per bundle (paper: 100)")
    parser.add_argument("--bundles", type=int, default=100_000, help="bundles per family")
    parser.add_argument("--seed", type=int, default=2003, help="run seed")
    parser.add_argument(
        "--families",
        nargs="+",
        default=list(FIGURE3_FAMILIES),
        metavar="SPEC",
        help="threshold SPECs (default: the four of the figure)",
    )
    parser.add_argument("--out", default="fbm_figure3.png", help="PNG to write")
    parser.add_argument("--json", default=None, help="also write the table as JSON here")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    try:
        rows = figure3(args.fibers, args.bundles, args.families, seed=args.seed, png=args.out)
    except CouetteError as err:
        print(f"fbm_figure3: error: {err}", file=sys.stderr)
        return 2
    print(f"random load sharing, N = {args.fibers}, {args.bundles} bundles per family, seed {args.seed}")
    print(format_table(rows))
    print(f"figure: {args.out} ({time.perf_counter() - t0:.1f} s)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(table_rows(rows), fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
