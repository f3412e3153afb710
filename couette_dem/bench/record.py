"""What the benchmarks ``bench engine``, ``bench dumps`` and ``bench timestep`` share: the stamp
of a result (the machine it ran on and the date), the one-line machine description of their
reports, the folder their runs and files go to, and the JSON file they keep there."""

from __future__ import annotations

import math
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import datetime
from pathlib import Path

from couette_dem.common import jsonio
from couette_dem.common.machine import describe


def stamp() -> dict:
    """The stamp of a benchmark's result.

    Returns
    -------
    dict
        ``machine`` (:func:`couette_dem.common.machine.describe`, with the load average at the
        time of the call) and ``date`` (local time, ISO 8601 to the second, with its UTC offset).
    """
    return {"machine": describe(), "date": datetime.now().astimezone().isoformat(timespec="seconds")}


def num(value: float | None) -> float:
    """A figure of a result, NaN where its JSON has null (the package's policy for NaN and
    infinities), so that a report formats a result and its JSON alike."""
    return math.nan if value is None else value


def machine_line(res: dict) -> str:
    """``machine: PROCESSOR, N CPUs, PLATFORM, load average L; date DATE`` of a result's stamp
    (load average over the last minute; '-' where the system has none)."""
    m = res["machine"]
    load = (m.get("load_average") or [None])[0]
    shown = "-" if load is None or not math.isfinite(load) else f"{load:.2f}"
    return (
        f"machine: {m['processor']}, {m['cpu_count']} CPUs, {m['platform']}, load average {shown}; date {res['date']}"
    )


@contextmanager
def work_folder(out: str | Path | None, prefix: str) -> Iterator[Path]:
    """The folder of a benchmark's runs and files.

    Parameters
    ----------
    out : str or Path, optional
        A folder to keep (made if missing). None: a temporary folder, removed on exit.
    prefix : str
        Name prefix of the temporary folder.

    Yields
    ------
    Path
    """
    if out is not None:
        path = Path(out)
        path.mkdir(parents=True, exist_ok=True)
        yield path
        return
    with tempfile.TemporaryDirectory(prefix=prefix) as tmp:
        yield Path(tmp)


def keep(result: dict, out: str | Path | None, name: str) -> dict:
    """Write ``result`` to ``out/name`` (:func:`couette_dem.common.jsonio.write_json`) when
    ``out`` is given; return ``result``."""
    if out is not None:
        jsonio.write_json(Path(out) / name, result)
    return result
