"""Does the skewness of |f_r| drift with the time since a run started? Every finished run of the
given sweep points (or of every point of the given sweeps), cut into windows of time since its
start: each window's skewness, branches and independent runs apart, and the slope against time,
with intervals that resample beds (:mod:`couette_dem.studies.time_since_start`). Runs no engine.

    python3 scripts/bench_windows.py POINT_OR_SWEEP_DIR [...] [--width 0.8] [--bootstrap 500]
        [--result docs/data/bench/skew_windows.json]
"""

from __future__ import annotations

import argparse

from couette_dem.bench.record import stamp, write_result
from couette_dem.cli.args import add_result
from couette_dem.studies.time_since_start import KINDS, windows


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+", metavar="POINT_OR_SWEEP_DIR")
    p.add_argument("--width", type=float, default=0.8, help="window width (s)")
    p.add_argument("--bootstrap", type=int, default=500, help="bed resamples")
    add_result(p, "docs/data/bench/skew_windows.json")
    args = p.parse_args()
    started = stamp()
    result = write_result(windows(args.folders, args.width, bootstrap=args.bootstrap), args.result, started)
    print(f"{result['runs']} runs of {len(result['points'])} points on {result['beds']} beds")
    for w in result["windows"]:
        cells = [f"{k} {w[k]['skewness']:+.3f} [{w[k]['low']:+.3f}, {w[k]['high']:+.3f}]" for k in KINDS if k in w]
        print(f"[{w['start_s']:.2f}, {w['end_s']:.2f}) s: " + "; ".join(cells))
    for k in KINDS:
        s = result["slope"][k]
        if s:
            print(f"slope, {k}: {s['value']:+.3g} [{s['low']:+.3g}, {s['high']:+.3g}] per s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
