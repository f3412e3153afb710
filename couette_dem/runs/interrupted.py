"""An engine invocation killed from outside (a user, a job scheduler, the machine going down),
found when its run is resumed: what it spent is recorded, so that the run's cost counts it.

Before a measuring invocation starts, the run's provenance says that it is under way
(:func:`under_way`, ``Provenance.running``); when it ends, its record takes that place. A
resumption that finds ``running`` still set records the killed invocation
(:func:`record_killed`): its wall time from its start to the last write of the screen file
(the launcher writes each line of the engine's output as it comes, and an engine outlives its
launcher only until its next line), its atom steps from its first step to the last sample of
``trace.txt``. Both are what the invocation did, including the steps after the restart file the
run resumes from, which are done again: the cost counts them twice, as the machine ran them.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

from couette_dem.engine import trace
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.provenance import Invocation, Provenance


def under_way(prov: Provenance, first_step: int, ranks: int, now: float | None = None) -> Provenance:
    """``prov`` saying an invocation from ``first_step`` on ``ranks`` ranks starts now (``now``,
    s since the epoch; default the clock)."""
    since = time.time() if now is None else float(now)
    return replace(prov, running={"since": since, "first_step": int(first_step), "ranks": int(ranks)})


def last_sample_step(path: Path) -> int | None:
    """The engine step of the last whole row of a ``trace.txt`` (None: no file, or no whole row)."""
    if not path.is_file():
        return None
    steps = (trace.row_step(line) for line in reversed(path.read_text(errors="replace").splitlines()))
    return next((s for s in steps if s is not None), None)


def record_killed(prov: Provenance, folder: RunFolder, n_atoms: int) -> Provenance:
    """``prov`` with the killed invocation it says was under way appended (``killed``), its
    ``running`` cleared; ``prov`` itself when none was. The wall time is 0 where the screen file
    is missing or older than the invocation's start; the atom steps 0 without a sample past its
    first step (``n_atoms``: the run's atoms)."""
    run = prov.running
    if not run:
        return prov
    since = float(run.get("since") or 0.0)
    first = int(run.get("first_step") or 0)
    ended = folder.screen.stat().st_mtime if folder.screen.is_file() else since
    wall = max(0.0, ended - since) if math.isfinite(ended - since) else 0.0
    last = last_sample_step(folder.trace_text)
    steps = max(0, (last if last is not None else first) - first)
    killed = Invocation(
        ranks=int(run.get("ranks") or prov.ranks or 1),
        wall_time_s=wall,
        first_step=first,
        atom_steps=n_atoms * steps,
        killed=True,
    )
    return replace(prov, invocations=(*prov.invocations, killed), running=None)
