"""The shape decision of ``couette-dem fit --json`` on series whose law and correlation are known.

Writes Gaussian AR(1) series (integrated autocorrelation times ``--taus``), log-normal ones
bounded below (``f0 + exp(sigma z)`` of a Gaussian AR(1) z, skewed right) and reflected ones
bounded above (``f_max - exp(sigma z)``, skewed left) of ``--samples`` values, ``--seeds`` of
each, runs the ``fit`` command on each file as a user would (values in file order, no options),
and prints how often each verdict and each sign of the skewness came out and the effective
sample size against the true ``n / tau``; ``--out FILE`` also writes the JSON with the machine
and the date.

Usage::

    python scripts/shape_checks.py [--seeds 30] [--samples 30000] [--taus 1 10 99] [--json] [--out FILE]
"""

import argparse
import contextlib
import io
import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from couette_dem.cli import main as cli
from couette_dem.common import machine


def ar1(n, tau, rng):
    """Unit-variance Gaussian AR(1) series of integrated autocorrelation time ``tau``."""
    rho = (tau - 1.0) / (tau + 1.0)
    burn = int(20 * tau) + 100
    return lfilter([1.0], [1.0, -rho], rng.standard_normal(n + burn))[burn:] * math.sqrt(1.0 - rho * rho)


def fit(path):
    """``couette-dem fit PATH --json --bootstrap 0``, as a user runs it."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = cli(["fit", str(path), "--json", "--bootstrap", "0"])
    assert code == 0
    return json.loads(out.getvalue())


def case(label, make, tau, args, folder):
    verdicts, signs, ess = [], [], []
    for seed in range(args.seeds):
        path = folder / f"{label}_{seed}.txt"
        np.savetxt(path, make(np.random.default_rng(seed + 1000 * len(label))))
        res = fit(path)
        verdicts.append(res["preferred"])
        signs.append(res["skew_sign"]["sign"])
        ess.append(res.get("effective_sample_size"))
    counts = {v: verdicts.count(v) for v in sorted(set(verdicts))}
    ratio = [e / (args.samples / tau) for e in ess if e is not None]
    return {
        "case": label,
        "tau": tau,
        "verdicts": counts,
        "signs": {v: signs.count(v) for v in sorted(set(signs))},
        "ess_ratio_median": float(np.median(ratio)) if ratio else None,
        "ess_within_20pct": float(np.mean(np.abs(np.array(ratio) - 1) < 0.2)) if ratio else None,
    }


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
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for tau in args.taus:
            rows.append(
                case(f"gaussian_tau{tau:g}", lambda r, t=tau: 0.63 + 0.05 * ar1(args.samples, t, r), tau, args, folder)
            )
        tau = args.samples / 300.0  # ~300 effective samples
        for name, sign in (("lognormal", 1.0), ("reflected_lognormal", -1.0)):
            rows.append(
                case(
                    f"{name}_sigma{args.sigma:g}",
                    lambda r, s=sign: 0.63 + s * 0.33 * np.exp(args.sigma * ar1(args.samples, tau, r)),
                    tau,
                    args,
                    folder,
                )
            )
    result = {"rows": rows, "samples": args.samples, "seeds": args.seeds, "sigma": args.sigma}
    result.update(elapsed_s=time.perf_counter() - start, machine=machine.describe(), date=time.strftime("%Y-%m-%d"))
    if args.out:
        Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    if args.json:
        print(json.dumps(result, indent=1))
        return
    for r in rows:
        print(
            f"{r['case']:28s} tau {r['tau']:6.1f}  verdicts {r['verdicts']}  signs {r['signs']}  ESS/true median "
            f"{r['ess_ratio_median'] if r['ess_ratio_median'] is None else round(r['ess_ratio_median'], 3)}"
            f"  within 20 %: {r['ess_within_20pct']}"
        )
    print(f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
