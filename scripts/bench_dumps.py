"""Throughput of the dump reader (couette_dem.engine.dumps) against numpy.loadtxt on the same file.

    python scripts/bench_dumps.py [--file DUMP] [--snapshots 50] [--rows 20000] [--repeats 3]

Without ``--file`` it writes a dump local like the engine's contact dumps (16 columns, %.17g,
integer ids, a row count that changes from snapshot to snapshot) to a temporary folder. Both
readers stream the whole file snapshot by snapshot: ``iter_snapshots``, and the same loop with
the header lines read in Python and each block handed to ``numpy.loadtxt``. They run in
alternation; the medians of ``--repeats`` runs are printed (wall and CPU time) with their ratio
and the machine.
"""

import argparse
import io
import itertools
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from couette_dem.engine import dumps


def write_dump(path, snapshots, rows, seed=0):
    """A contact-like dump local: positions ~ cm, forces ~ mN with an exponential spread."""
    rng = np.random.default_rng(seed)
    n = rows + rows // 10
    a = np.empty((n, 16))
    a[:, 0:6] = rng.uniform(-0.05, 0.05, size=(n, 6))
    a[:, 6:8] = rng.integers(1, 500_000, size=(n, 2))
    a[:, 8] = 0
    a[:, 9:12] = rng.normal(size=(n, 3)) * rng.exponential(1e-3, size=(n, 1))
    a[:, 12:15] = rng.normal(size=(n, 3)) * 1e-7
    a[:, 15] = rng.exponential(1e-6, size=n)
    buf = io.StringIO()
    np.savetxt(buf, a, fmt="%.17g")
    lines = buf.getvalue().splitlines(keepends=True)
    cols = " ".join(f"c_contacts[{k}]" for k in range(1, 17))
    with open(path, "w") as f:
        for s in range(snapshots):
            count = rows + int(rng.integers(-rows // 10, rows // 10 + 1))
            f.write(
                f"ITEM: TIMESTEP\n{1000 * (s + 1)}\nITEM: NUMBER OF ENTRIES\n{count}\n"
                "ITEM: BOX BOUNDS ff ff ff\n-0.054 0.054\n-0.054 0.054\n-0.004 0.05158\n"
                f"ITEM: ENTRIES {cols} \n"
            )
            f.writelines(lines[:count])
    return path


def read_with_dumps(path):
    rows = 0
    for snap in dumps.iter_snapshots(path):
        rows += len(snap)
    return rows


def read_with_loadtxt(path):
    """The same stream, each block parsed by numpy.loadtxt."""
    rows = 0
    with open(path) as f:
        while True:
            head = list(itertools.islice(f, 9))
            if not head:
                return rows
            n = int(head[3])
            data = np.loadtxt(itertools.islice(f, n), ndmin=2)
            rows += data.shape[0]


def machine():
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (
        f"{model}, {os.cpu_count()} CPUs, {platform.system()} {platform.release()}, load average "
        f"{load:.2f}; Python {platform.python_version()}, numpy {np.__version__}"
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--file", type=Path, default=None, help="an existing text dump to read")
    ap.add_argument("--snapshots", type=int, default=50)
    ap.add_argument("--rows", type=int, default=20000, help="rows per snapshot (varies by +-10 %%)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = args.file
        if path is None:
            path = write_dump(Path(tmp) / "contacts.dump", args.snapshots, args.rows)
        size = path.stat().st_size
        read_with_dumps(path)  # compile (or load the cache) and warm the page cache
        expected = read_with_loadtxt(path)
        timings = {"couette_dem.engine.dumps": [], "numpy.loadtxt": []}
        for _ in range(args.repeats):
            for name, func in (("couette_dem.engine.dumps", read_with_dumps), ("numpy.loadtxt", read_with_loadtxt)):
                w, c = time.perf_counter(), time.process_time()
                got = func(path)
                timings[name].append((time.perf_counter() - w, time.process_time() - c))
                if got != expected:
                    raise SystemExit(f"{name} read {got} rows, {expected} expected")
        print(f"machine: {machine()}")
        print(f"file: {path} ({size / 1e6:.1f} MB, {expected} rows)")
        print(f"{'reader':<20} {'wall MB/s':>10} {'CPU MB/s':>10}   (medians of {args.repeats})")
        med = {}
        for name, t in timings.items():
            wall = statistics.median(x[0] for x in t)
            cpu = statistics.median(x[1] for x in t)
            med[name] = (wall, cpu)
            print(f"{name:<20} {size / 1e6 / wall:>10.1f} {size / 1e6 / cpu:>10.1f}")
        r_wall = med["numpy.loadtxt"][0] / med["couette_dem.engine.dumps"][0]
        r_cpu = med["numpy.loadtxt"][1] / med["couette_dem.engine.dumps"][1]
        print(f"{'ratio':<20} {r_wall:>9.1f}x {r_cpu:>9.1f}x   (goal >= 5x)")


if __name__ == "__main__":
    main()
