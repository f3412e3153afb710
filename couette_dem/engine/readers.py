"""Pure readers of LIGGGHTS output: the engine's screen output (stage markers, errors, version)
and restart-file names (the trace's reader is :mod:`couette_dem.engine.trace`).

Each function takes a path or text and returns values; none writes anything.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

_ERROR = re.compile(r"^ERROR(?: on proc \d+)?: (.*?)(?: \(\S+:\d+\))?\s*$")
_VERSION = re.compile(r"^LIGGGHTS \(Version (.+?)\)")
_PROGRESS = re.compile(r"^COUETTE_PROGRESS (\w+) (\d+)\s*$")
_MARKER = re.compile(r"^(COUETTE_SETTLED|COUETTE_LAID|COUETTE_BED|COUETTE_FROZEN|COUETTE_BRANCH|COUETTE_DONE)\b(.*)$")
_RESTART = re.compile(r"state\.(\d+)\.restart$")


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
