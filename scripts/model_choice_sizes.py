"""How many independent torque samples the log-normal / Gaussian choice needs.

For each sample size n and shape sigma, draws ``--reps`` samples of a shifted log-normal
(sigma = 0: a Gaussian), runs :func:`couette_dem.stats.compare_fits` (lower BIC wins) and
prints the fraction classified correctly ("gaussian" for sigma = 0, "lognormal" otherwise),
then the smallest n from which the choice is right in at least ``--target`` of the draws.

n counts *independent* samples: for a 1 kHz trace use the effective sample size reported by
``couette-dem analyze`` (``effective_sample_size``), not the number of rows.

Usage::

    python scripts/model_choice_sizes.py [--reps 200] [--target 0.95] [--seed 0]
"""

import argparse
import time

import numpy as np
from scipy import stats as sps

from couette_dem.stats import compare_fits

SIZES = (25, 50, 100, 200, 500, 1000, 2000, 5000)
SIGMAS = (0.0, 0.1, 0.2, 0.3, 0.5, 1.0)
F0, FBAR = 0.30, 0.63  # N m; the choice does not depend on them (location-scale invariance)


def draw(sigma, n, rng):
    """n samples: Gaussian (mean FBAR, std 0.05 N m) for sigma = 0, else eq. 2."""
    if sigma == 0.0:
        return rng.normal(FBAR, 0.05, n)
    return sps.lognorm(sigma, loc=F0, scale=FBAR - F0).rvs(n, random_state=rng)


def success_rate(sigma, n, reps, rng):
    want = "gaussian" if sigma == 0.0 else "lognormal"
    hits = sum(compare_fits(draw(sigma, n, rng), bootstrap=0)["preferred"] == want
               for _ in range(reps))
    return hits / reps


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--reps", type=int, default=200, help="draws per cell (default 200)")
    parser.add_argument("--target", type=float, default=0.95,
                        help="success rate called reliable (default 0.95)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    start = time.perf_counter()
    table = {s: [success_rate(s, n, args.reps, rng) for n in args.sizes] for s in SIGMAS}

    print(f"fraction of {args.reps} draws classified correctly (BIC rule), by sample size n")
    head = "sigma  skew  " + "".join(f"{n:>7d}" for n in args.sizes) + "   reliable from"
    print(head)
    print("-" * len(head))
    for sigma, rates in table.items():
        skew = 0.0 if sigma == 0 else float((np.exp(sigma**2) + 2) * np.sqrt(np.expm1(sigma**2)))
        # reliable from the smallest n beyond which every larger size also passes
        reliable = "-"
        for i, n in enumerate(args.sizes):
            if all(r >= args.target for r in rates[i:]):
                reliable = f"n >= {n}"
                break
        label = "gauss" if sigma == 0 else f"{sigma:5.2f}"
        cells = "".join(f"{r:7.2f}" for r in rates)
        print(f"{label}  {skew:4.2f}  {cells}   {reliable}")
    print(f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
