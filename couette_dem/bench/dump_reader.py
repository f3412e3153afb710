"""Throughput of the dump reader (:mod:`couette_dem.engine.dumps`) against ``numpy.loadtxt`` on the
same file: the benchmark of ``couette-dem bench dumps``.

Without a file it writes a dump local like the engine's contact dumps (16 columns, ``%.17g``,
integer ids, a row count that changes from snapshot to snapshot by up to +-10 %). Both readers
stream the whole file snapshot by snapshot: :func:`couette_dem.engine.dumps.iter_snapshots`, and
the same loop with the header lines read in Python and each block handed to ``numpy.loadtxt``.
After one warm-up read each (the reader's compilation or its cache, the page cache), they run in
alternation; the report gives the medians of the repeats, wall and CPU time as MB read per
second (1 MB = 1e6 bytes), and their ratio (the reader's goal: at least 5 times loadtxt's).
"""

from __future__ import annotations

import io
import itertools
import math
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from couette_dem.bench.record import keep, machine_line, num, stamp, work_folder
from couette_dem.common.errors import ReadError
from couette_dem.common.files import CONTACTS_FILE, DUMP_READER_JSON
from couette_dem.engine import dumps

#: the readers compared, by the names of the report
READERS = ("couette_dem.engine.dumps", "numpy.loadtxt")

#: the dump reader's goal: this many times the throughput of numpy.loadtxt
GOAL = 5.0


def write_dump(path: str | Path, snapshots: int, rows: int, seed: int = 0) -> Path:
    """Write a contact-like dump local: positions ~ cm (m), forces ~ mN (N) with an exponential
    spread, torques ~ 1e-7 N m, ``rows`` +- 10 % rows per snapshot.

    Parameters
    ----------
    path : str or Path
        The file to write.
    snapshots : int
        Snapshots in the file.
    rows : int
        Mean rows per snapshot.
    seed : int
        Seed of the random values and row counts.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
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


def read_with_dumps(path: str | Path) -> int:
    """Rows of the dump at ``path``, read by :func:`couette_dem.engine.dumps.iter_snapshots`."""
    rows = 0
    for snap in dumps.iter_snapshots(path):
        rows += len(snap)
    return rows


def read_with_loadtxt(path: str | Path) -> int:
    """Rows of the dump at ``path``: the same stream, each block parsed by ``numpy.loadtxt``."""
    rows = 0
    with open(path) as f:
        while True:
            head = list(itertools.islice(f, 9))
            if not head:
                return rows
            n = int(head[3])
            data = np.loadtxt(itertools.islice(f, n), ndmin=2)
            rows += data.shape[0]


def _time(func: Callable[[Path], int], path: Path) -> tuple[int, float, float]:
    """(rows read, wall time in s, CPU time of this process in s) of ``func(path)``."""
    wall, cpu = time.perf_counter(), time.process_time()
    got = func(path)
    return got, time.perf_counter() - wall, time.process_time() - cpu


def dump_reader_benchmark(
    file: str | Path | None = None,
    *,
    snapshots: int = 50,
    rows: int = 20_000,
    repeats: int = 3,
    out: str | Path | None = None,
) -> dict:
    """Time both readers on ``file`` (or on a written dump), in alternation.

    Parameters
    ----------
    file : str or Path, optional
        An existing text dump. None: :func:`write_dump` writes one of ``snapshots`` snapshots of
        ``rows`` rows (+- 10 %) to ``out`` (kept) or a temporary folder.
    snapshots, rows : int
        The written dump's snapshots and mean rows per snapshot (unused with ``file``).
    repeats : int
        Timings of each reader (the report gives medians).
    out : str or Path, optional
        Folder that keeps the written dump and the result
        (:data:`couette_dem.common.files.DUMP_READER_JSON`).

    Returns
    -------
    dict
        ``machine``, ``date``, ``numpy`` (version), ``file``, ``written`` (whether the benchmark
        wrote it), ``size_bytes``, ``rows``, ``repeats``, ``timings`` ({reader: list of
        {``wall_s``, ``cpu_s``}}), ``readers`` ({reader: {``wall_s``, ``cpu_s`` (medians, s),
        ``wall_mb_per_s``, ``cpu_mb_per_s``}}), ``ratio`` ({``wall``, ``cpu``}: loadtxt's median
        time over the reader's) and ``goal`` (the ratio aimed at).

    Raises
    ------
    ReadError
        If ``file`` is missing or not a dump, or the readers disagree on its rows.
    """
    with work_folder(out, "couette_bench_dumps_") as folder:
        if file is None:
            path = write_dump(folder / CONTACTS_FILE, snapshots, rows)
        else:
            path = Path(file)
            if not path.is_file():
                raise ReadError(f"--file {path}: no such file")
        size = path.stat().st_size
        read_with_dumps(path)  # compile (or load the cache) and warm the page cache
        try:
            expected = read_with_loadtxt(path)
        except (ValueError, IndexError, UnicodeDecodeError) as err:
            raise ReadError(f"{path}: numpy.loadtxt cannot read it as a plain text dump ({err})") from err
        timings: dict[str, list[dict]] = {name: [] for name in READERS}
        for _ in range(repeats):
            for name, func in zip(READERS, (read_with_dumps, read_with_loadtxt)):
                got, wall, cpu = _time(func, path)
                timings[name].append({"wall_s": wall, "cpu_s": cpu})
                if got != expected:
                    raise ReadError(f"{path}: {name} read {got} rows, {expected} expected")
        res = {
            **stamp(),
            "numpy": np.__version__,
            "file": str(path),
            "written": file is None,
            "size_bytes": size,
            "rows": expected,
            "repeats": repeats,
            "timings": timings,
            "readers": {name: _medians(t, size) for name, t in timings.items()},
            "goal": GOAL,
        }
        fast, slow = (res["readers"][name] for name in READERS)
        res["ratio"] = {"wall": _div(slow["wall_s"], fast["wall_s"]), "cpu": _div(slow["cpu_s"], fast["cpu_s"])}
        return keep(res, out, DUMP_READER_JSON)


def _div(a: float, b: float) -> float:
    """a / b, NaN when b is not positive (a time below the clock's resolution)."""
    return a / b if b > 0 else math.nan


def _medians(timings: list[dict], size: int) -> dict:
    """Median wall and CPU times (s) of one reader and its throughput (MB/s, 1 MB = 1e6 bytes)."""
    wall = statistics.median(t["wall_s"] for t in timings)
    cpu = statistics.median(t["cpu_s"] for t in timings)
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "wall_mb_per_s": _div(size / 1e6, wall),
        "cpu_mb_per_s": _div(size / 1e6, cpu),
    }


def format_report(res: dict) -> str:
    """The report of :func:`dump_reader_benchmark`: the machine, the file, one line per reader
    (wall and CPU MB/s) and their ratio against the goal."""
    lines = [
        f"{machine_line(res)}; Python {res['machine']['python']}, numpy {res['numpy']}",
        f"file: {res['file']} ({res['size_bytes'] / 1e6:.1f} MB, {res['rows']} rows)",
        f"{'reader':<20} {'wall MB/s':>10} {'CPU MB/s':>10}   (medians of {res['repeats']})",
    ]
    for name, r in res["readers"].items():
        lines.append(f"{name:<20} {num(r['wall_mb_per_s']):>10.1f} {num(r['cpu_mb_per_s']):>10.1f}")
    ratio = res["ratio"]
    lines.append(f"{'ratio':<20} {num(ratio['wall']):>9.1f}x {num(ratio['cpu']):>9.1f}x   (goal >= {res['goal']:g}x)")
    return "\n".join(lines)
