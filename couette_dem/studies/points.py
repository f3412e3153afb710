"""One sweep point while its replicas run: what has finished, what to run next, when to stop.

:meth:`PointState.decide` is called whenever a replica of the point ends (and once at the
start); it returns the seeds to queue now and, once nothing more will run, sets the point's
``stop_reason``:

* the listed seeds first; with ``[branch]`` the first (the trunk) alone until it has finished,
  then the others as its branches (a failed trunk fails the point);
* with ``[until]``, once every listed replica has ended: stop when the target is reached
  ("target reached"), else add the next seed if one more replica fits the budget and
  ``max_replicas``, else stop ("budget spent, ... not reached");
* without ``[until]``: "listed replicas run".

When every waiting point has a core-second budget, the sweep runs next the replica of the point
that has spent the least fraction of its own (:meth:`PointState.budget_spent`), so the points
move toward their budgets at one pace and a base whose budget is larger (``[until.base]``) gets
its larger share all along, not only once the others have stopped.

The decisions depend on the finished replicas alone, so a resumed sweep takes the same ones.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from couette_dem.common import files
from couette_dem.common.errors import CouetteError
from couette_dem.scene import config
from couette_dem.studies import pooling
from couette_dem.studies.replica_tables import Branch, Until

#: largest seed the scene accepts (run.seed < 2^31)
MAX_SEED = 2**31 - 1


@dataclass
class PointState:
    """What the sweep knows of one point while it runs.

    Attributes
    ----------
    name, folder : str, Path
        The point's name and folder (its replicas' run folders inside).
    seeds : list of int
        Its replicas' seeds, listed then added, in order; the first is the trunk of branches.
    until, branch : Until or None, Branch or None
        The sweep's target and budget, and how replicas branch.
    scene_for : callable
        Seed -> the replica's scene dict.
    finished, failed, running, queued
        Seeds by state: finished (seed -> :func:`couette_dem.studies.pooling.replica` dict),
        failed (seed -> error), running and queued (sets).
    row : dict or None
        The pooled statistics of the finished replicas (or {"error": ...}).
    stop_reason : str or None
        Why the point is complete, None while it is not.
    """

    name: str
    folder: Path
    seeds: list[int]
    until: Until | None
    branch: Branch | None
    scene_for: Callable[[int], dict]
    finished: dict[int, dict] = field(default_factory=dict)
    failed: dict[int, str] = field(default_factory=dict)
    running: set[int] = field(default_factory=set)
    queued: set[int] = field(default_factory=set)
    row: dict | None = None
    stop_reason: str | None = None
    skip: dict = field(default_factory=dict)

    def replica_folder(self, seed: int) -> Path:
        return self.folder / files.replica_folder(seed)

    @property
    def trunk(self) -> int:
        return self.seeds[0]

    def is_branch(self, seed: int) -> bool:
        return self.branch is not None and seed != self.trunk

    def simulated_seconds(self, count: int) -> float:
        """Simulated seconds of ``count`` replicas' measuring runs, s: each measures, and each
        spins up first unless it is a branch (which starts from its trunk's end)."""
        run = config.scene_from_dict(self.scene_for(self.trunk)).run
        spinups = 1 if self.branch is not None else count
        return count * float(run.measure_time) + spinups * float(run.spinup_time)

    def load(self, seed: int) -> None:
        """Read a finished replica's samples."""
        self.failed.pop(seed, None)
        self.finished[seed] = pooling.replica(self.replica_folder(seed))

    def _replicas(self) -> list[dict]:
        """The finished replicas, branches cut by their skip (measured once more are in)."""
        reps = [self.finished[s] for s in sorted(self.finished, key=self.seeds.index)]
        if self.branch is None:
            return reps
        reps, skip = pooling.cut_at_skip(reps, self.branch.skip)
        if skip:
            self.skip = skip
        return reps

    def pooled(self, bootstrap: int, seed: int) -> dict | None:
        """The row of statistics of the finished replicas, {"error": ...} if they cannot be pooled."""
        if not self.finished:
            return None
        try:
            row = pooling.pool(self._replicas(), bootstrap=bootstrap, seed=seed)
        except pooling.UndecorrelatedBranches as err:
            return {"error": str(err), "undecorrelated": True}
        except CouetteError as err:
            return {"error": str(err)}
        decorrelation = self.skip.get("decorrelation")
        row["branch_skip_s"] = self.skip.get("skip_s") if self.branch else None
        row["decorrelation_s"] = decorrelation["time"] if decorrelation else None
        return row

    def _waiting(self) -> list[int]:
        busy = set(self.finished) | set(self.failed) | self.running | self.queued
        return [s for s in self.seeds if s not in busy]

    def budget_spent(self) -> float | None:
        """The fraction of its core-second budget the point has spent, a running replica counted at
        the mean cost of those finished; None without a core-second budget."""
        budget = self.until.budget_core_seconds if self.until is not None else None
        return budget_share([r["cost"].core_seconds for r in self.finished.values()], len(self.running), budget)

    def decide(self, bootstrap: int, seed: int) -> list[int]:
        """The seeds to queue now (see the module docstring); updates ``row`` and ``stop_reason``."""
        self.row = self.pooled(bootstrap, seed)
        waiting = self._waiting()
        if self.branch is not None and self.trunk not in self.finished:
            if self.trunk in self.failed and not (self.running or self.queued):
                self.stop_reason = "trunk failed"
                return []
            return [s for s in waiting if s == self.trunk]
        if waiting:
            return waiting
        if self.running or self.queued:
            return []
        if self.until is None:
            self.stop_reason = "listed replicas run"
            return []
        if _target_reached(self.until, self.row):
            self.stop_reason = "target reached"
            return []
        if self.row is not None and self.row.get("undecorrelated"):
            self.stop_reason = "branches did not decorrelate: run the point with independent replicas"
            return []
        if _budget_allows(self) and self.seeds[-1] < MAX_SEED:
            added = max(self.seeds) + 1
            self.seeds.append(added)
            return [added]
        self.stop_reason = f"budget spent, target ({self.until.target}) not reached"
        return []


def budget_share(spent: Sequence[float], running: int, budget: float | None) -> float | None:
    """The fraction of ``budget`` (core-s) spent by replicas that cost ``spent`` (core-s each), with
    ``running`` more at their mean; None without a budget."""
    if not budget:
        return None
    mean = sum(spent) / len(spent) if spent else 0.0
    return (sum(spent) + mean * running) / budget


def least_spent(shares: Sequence[float | None]) -> int:
    """The index of the queued replica to run next, given its point's :func:`budget_share`: the
    least (the earliest of equals); the first queued where a point has no budget."""
    if any(share is None for share in shares):
        return 0
    return min(range(len(shares)), key=lambda i: (shares[i], i))


def _target_reached(until: Until, row: dict | None) -> bool:
    if row is None or "error" in row:
        return False
    decided = row.get("preferred") not in (None, "undecided", "-")
    if until.target == "shape":
        return decided
    if until.target == "skew_sign":
        return decided or row.get("skew_sign") in ("positive", "negative")
    width = pooling.relative_half_width(row)
    return width is not None and width <= until.f_s_relative_half_width


def _budget_allows(state: PointState) -> bool:
    """Whether one more replica fits the point's budget and its ``max_replicas``."""
    until = state.until
    assert until is not None
    count = len(state.finished) + len(state.failed) + 1
    if count > until.max_replicas:
        return False
    simulated = until.budget_simulated_seconds
    if simulated is not None and state.simulated_seconds(count) > simulated * (1 + 1e-9):
        return False
    if until.budget_core_seconds is not None:
        spent = [r["cost"].core_seconds for r in state.finished.values()]
        if spent and sum(spent) + sum(spent) / len(spent) > until.budget_core_seconds:
            return False
    return True
