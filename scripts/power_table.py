"""The shape decision's power: how often the rule of :mod:`couette_dem.stats.shape` decides right.

For each signed shape sigma of a log-normal (sigma > 0: eq. 2, skewed right; sigma < 0: its
reflection, f_max - f log-normal of shape |sigma|, skewed left; sigma = 0: a Gaussian) and each
effective sample size, draws ``--reps`` independent samples and applies the rule
(:func:`couette_dem.stats.shape_rule.power_table`); writes the verdict rates with the machine and
the date to ``couette_dem/stats/shape_power.json`` (the table ``analyze`` reads to say how many
more effective samples an undecided verdict needs) and prints the README's table: the
probability of the correct verdict (Gaussian for sigma = 0, log-normal for sigma > 0, reflected
log-normal for sigma < 0).

Usage::

    python scripts/power_table.py [--reps 500] [--seed 0] [--out couette_dem/stats/shape_power.json]
"""

import argparse
import json
import time
from pathlib import Path

from couette_dem.common import machine
from couette_dem.presentation.markdown import power_markdown
from couette_dem.stats import shape_rule as shape


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--reps", type=int, default=500, help="draws per cell (default 500)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(shape.POWER_TABLE))
    args = parser.parse_args(argv)
    start = time.perf_counter()
    table = shape.power_table(shape.POWER_SIGMAS, shape.POWER_SIZES, reps=args.reps, seed=args.seed)
    table["elapsed_s"] = time.perf_counter() - start
    table["machine"] = machine.describe()
    table["date"] = time.strftime("%Y-%m-%d")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(table, indent=1) + "\n")
    print(power_markdown(table))
    print(f"\n{args.reps} draws a cell, {table['elapsed_s']:.0f} s; written to {args.out}")


if __name__ == "__main__":
    main()
