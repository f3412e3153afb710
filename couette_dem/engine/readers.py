"""Pure readers of LIGGGHTS output: the trace text written by ``fix print``, the engine's screen
output (stage markers, errors, version) and restart-file names.

Each function takes a path or text and returns values; none writes anything.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from couette_dem.common.errors import ReadError

_ERROR = re.compile(r"^ERROR(?: on proc \d+)?: (.*?)(?: \(\S+:\d+\))?\s*$")
_VERSION = re.compile(r"^LIGGGHTS \(Version (.+?)\)")
_PROGRESS = re.compile(r"^COUETTE_PROGRESS (\w+) (\d+)\s*$")
_MARKER = re.compile(r"^(COUETTE_SETTLED|COUETTE_LAID|COUETTE_BED|COUETTE_FROZEN|COUETTE_BRANCH|COUETTE_DONE)\b(.*)$")
_RESTART = re.compile(r"state\.(\d+)\.restart$")


def read_trace_text(
    path: str | Path, *, columns: Sequence[str], timestep: float, start_step: int, upto_step: int | None = None
) -> dict[str, np.ndarray]:
    """Read the text trace of the measuring stage.

    Parameters
    ----------
    path : str or Path
        ``trace.txt``: one row per sample, whitespace-separated, columns as ``columns``
        (the first one the time step number).
    columns : sequence of str
        Names of the columns.
    timestep : float
        Engine time step (s), to turn step numbers into time.
    start_step : int
        Step at which the measuring stage began (time 0 of the trace).
    upto_step : int, optional
        Keep only rows up to this step (a restart's step, when resuming).

    Returns
    -------
    dict of str -> ndarray
        ``time`` (s) and every column but ``step``, plus ``step`` itself (int).

    Raises
    ------
    ReadError
        If the file is missing, or holds a malformed row other than a truncated last one
        (a run killed while writing), or steps that do not increase.
    """
    path = Path(path)
    if not path.is_file():
        raise ReadError(f"no trace at {path}")
    lines = path.read_text().splitlines()
    rows = []
    for i, line in enumerate(lines):
        parts = line.split()
        if not parts or line.startswith("#"):
            continue
        try:
            if len(parts) != len(columns):
                raise ValueError
            rows.append([float(x) for x in parts])
        except ValueError:
            if i == len(lines) - 1:
                break  # a row cut short by a kill: dropped
            raise ReadError(f"{path}:{i + 1}: malformed trace row {line!r} (expected {len(columns)} numbers)") from None
    data = np.array(rows, dtype=float).reshape(-1, len(columns))
    out = {name: data[:, k] for k, name in enumerate(columns)}
    step = out.pop("step").astype(np.int64)
    if upto_step is not None:
        keep = step <= upto_step
        step = step[keep]
        out = {k: v[keep] for k, v in out.items()}
    if len(step) > 1 and np.any(np.diff(step) <= 0):
        bad = int(np.argmax(np.diff(step) <= 0))
        raise ReadError(f"{path}: steps do not increase at row {bad + 2} ({step[bad]} then {step[bad + 1]})")
    out["time"] = (step - start_step) * timestep
    out["step"] = step
    return out


def is_error_line(line: str) -> bool:
    """True if one line of screen output is an engine ERROR line."""
    return _ERROR.match(line.strip()) is not None


#: what some of the engine's terse messages mean in a Couette cell (message prefix -> text)
ENGINE_MESSAGES = {
    "Lost atoms": "atoms left the simulation box: a grain escaped the channel (through a wall, the floor "
    "or over the plate) or the bed blew up; check the time step, the walls and the "
    "plate's clearance",
    "Invalid density in Atoms section": "a bead of the data file has a negative or zero density",
}


def engine_error(text: str) -> str | None:
    """The engine's first ERROR message in ``text`` (screen output), or None."""
    for line in text.splitlines():
        m = _ERROR.match(line.strip())
        if m:
            return m.group(1).strip()
    return None


def explain(message: str) -> str:
    """``message`` (the engine's), followed by what it means here if :data:`ENGINE_MESSAGES`
    knows it."""
    for prefix, meaning in ENGINE_MESSAGES.items():
        if message.startswith(prefix):
            return f"{message} ({meaning})"
    return message


def offending_line(output: str, deck_lines: Iterable[str]) -> str | None:
    """The last deck line echoed in ``output`` before its first ERROR line, or None.

    The engine echoes each input line before running it (``-echo screen``), so the last echo
    before the error is the command that failed.
    """
    commands = {ln.strip() for ln in deck_lines if ln.strip() and not ln.strip().startswith("#")}
    last = None
    for line in output.splitlines():
        s = line.strip()
        if _ERROR.match(s):
            return last
        if s in commands:
            last = s
    return last


def engine_version(text: str) -> str | None:
    """Engine version string from its banner, e.g. 'LIGGGHTS-PUBLIC 3.8.0, compiled ...'."""
    for line in text.splitlines():
        m = _VERSION.match(line.strip())
        if m:
            return m.group(1)
    return None


def progress(line: str) -> tuple[str, int] | None:
    """(stage, step) of a progress line printed by the deck, or None."""
    m = _PROGRESS.match(line.strip())
    return (m.group(1), int(m.group(2))) if m else None


def stage_markers(text: str) -> dict[str, dict[str, Any]]:
    """Values printed at the end of each stage: {'COUETTE_SETTLED': {'n_grains': ..}, ...}; each
    value a float, or the word as printed where it is not a number."""
    out: dict[str, dict[str, Any]] = {}
    for line in text.splitlines():
        m = _MARKER.match(line.strip())
        if m:
            words = m.group(2).split()
            vals: dict[str, Any] = {}
            for key, value in zip(words[::2], words[1::2]):
                try:
                    vals[key] = float(value)
                except ValueError:
                    vals[key] = value
            out[m.group(1)] = vals
    return out


def restart_files(folder: str | Path) -> list[tuple[int, Path]]:
    """Restart files in ``folder`` as a list of (step, path), newest last."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    found = []
    for p in folder.iterdir():
        m = _RESTART.search(p.name)
        if m:
            found.append((int(m.group(1)), p))
    return sorted(found)
