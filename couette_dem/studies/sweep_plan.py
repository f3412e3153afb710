"""The cost of a sweep, planned before anything runs: replicas, beds, simulated seconds,
core-hours and the wall time on an allocation (``couette-dem sweep SWEEP.toml --plan``).

Every replica of every point is costed by the cost model of ``couette-dem check``
(:func:`couette_dem.engine.resources.predict`, calibrated as this machine is): a point's first
replica, and every independent one, spins up and measures; a branch (``[branch]``) measures
only, from its trunk's end. Beds are counted once: replicas with one bed key
(:func:`couette_dem.beds.store.bed_key`: points that differ in the drive only, unless
``[beds] distinct_by`` gives them beds of their own) share one preparation, charged to the
first point that needs it, its stages at their longest; a bed already in the store (or shipped
for this engine build) costs nothing and is reported as reused. Core-hours are wall time x
ranks; their range is the cost model's (:func:`couette_dem.engine.resources.cost_range`).

The wall time on an allocation (:class:`~couette_dem.studies.allocation.Allocation`: so many
replicas at once, each on so many ranks) replays the sweep's own order
(:mod:`couette_dem.studies.points`): a branched point's trunk first, alone, then its branches; a
replica whose bed another is preparing waits for it, holding its slot; an ``[until]`` point adds
its replicas one at a time once its listed ones have ended; when every queued point has a
core-second budget, the one that has spent the least fraction of its own runs first.

With ``[until]``, a point's number of replicas is not known before its samples exist, so two
cases are planned: the **worst case** (replicas added until ``max_replicas`` or the budget binds,
by the rule of :func:`couette_dem.studies.points._budget_allows` applied to the predicted
costs: the next replica is added while the spent core-seconds plus their mean fit
``budget_core_seconds`` and the simulated seconds fit ``budget_simulated_seconds``), and the
**expected case**, the listed replicas: the fewest a point runs, since whether a point is
decided depends on its law's shape, which the plan cannot know. For the targets ``shape`` and
``skew_sign`` each point also carries the power table's figure
(:func:`couette_dem.stats.shape_rule.decision_time`): the simulated seconds and replicas a
shape decision at 90 % power needs for a weakly skewed law (sigma 0.2), a hint of whether the
budget can decide such a point at all. The top-level figures of an until-study are its worst
case's. Added replicas are costed as the point's first of their kind (their plate beads differ
by a handful).
"""

from __future__ import annotations

import dataclasses
import heapq
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from couette_dem.beds.store import bed_key, bed_status
from couette_dem.common.errors import CouetteError
from couette_dem.engine.resources import cost_range, load_rates, predict
from couette_dem.runs.run import with_ranks
from couette_dem.scene import config
from couette_dem.scene.plan import Plan, make_plan
from couette_dem.studies.allocation import Allocation, allocation
from couette_dem.studies.points import MAX_SEED, budget_share, least_spent
from couette_dem.studies.replica_tables import Until
from couette_dem.studies.spec import Point, SweepSpec


@dataclass(frozen=True)
class Replica:
    """One replica as planned: its kind, the bed it needs, its predicted measuring run.

    Attributes
    ----------
    kind : str
        "trunk" (a branched point's first), "branch" or "independent".
    bed : str or None
        Key of the prepared bed it starts from (None for a branch: it starts from its trunk).
    wall_s : float
        Predicted wall time of its engine run, s.
    ranks : int
        MPI ranks it runs on, -.
    simulated_s : float
        Simulated seconds it runs (spin-up and measuring; a branch measures only), s.
    """

    kind: str
    bed: str | None
    wall_s: float
    ranks: int
    simulated_s: float


@dataclass(frozen=True)
class BedCost:
    """A prepared bed as planned: ``status`` (:func:`couette_dem.beds.store.bed_status`:
    "store", "shipped" or "prepare"), ``wall_s`` (s, 0 when reused), ``ranks`` and
    ``simulated_s`` (settle, lay and pre-shear at their longest, s; 0 when reused)."""

    status: str
    wall_s: float
    ranks: int
    simulated_s: float


@dataclass
class PointCost:
    """A point's replicas as planned: ``listed`` of them run in any case, ``replicas`` holds
    the listed then (with ``until``) the added ones up to ``max_replicas``; ``branched`` when
    later replicas branch from the first; ``until`` the point's stop rule or None;
    ``decision`` the power table's figure for a shape decision (None without one)."""

    name: str
    values: dict[str, Any]
    replicas: list[Replica]
    listed: int
    branched: bool
    until: Until | None
    decision: dict | None = None
    worst: dict[float, tuple[int, str]] = field(default_factory=dict)

    def count(self, case: str, factor: float = 1.0) -> int:
        """Replicas of ``case`` ("listed" or "worst") with costs scaled by ``factor``."""
        return self.listed if case == "listed" or self.until is None else self.worst_case(factor)[0]

    def worst_case(self, factor: float) -> tuple[int, str]:
        """(replicas, what binds) in the worst case, replica costs scaled by ``factor``."""
        if factor not in self.worst:
            self.worst[factor] = _worst(self, factor)
        return self.worst[factor]


def _worst(point: PointCost, factor: float) -> tuple[int, str]:
    """The replicas the stop rule allows, every target missed (:func:`couette_dem.studies.points._budget_allows`)."""
    until = point.until
    assert until is not None
    n = point.listed
    while True:
        count = n + 1
        if count > until.max_replicas:
            return n, "max_replicas"
        simulated = sum(r.simulated_s for r in point.replicas[:count])
        if until.budget_simulated_seconds is not None and simulated > until.budget_simulated_seconds * (1 + 1e-9):
            return n, "budget_simulated_seconds"
        spent = factor * sum(r.wall_s * r.ranks for r in point.replicas[:n])
        if until.budget_core_seconds is not None and spent + spent / n > until.budget_core_seconds:
            return n, "budget_core_seconds"
        n = count


def _bed_of(plan: Plan, store: Path | None, rates: dict[int, float]) -> tuple[str | None, BedCost | None]:
    if not plan.has_grains:
        return None, None
    try:
        status = bed_status(plan, store)
    except CouetteError:  # a shipped bed, and no engine to say whether it can read it: prepared afresh
        status = "prepare"
    cost = predict(plan, rates=rates, bed_ready=status != "prepare")
    run = plan.scene.run
    simulated = run.settle_time + run.lay_time + plan.scene.prepare.preshear_time if status == "prepare" else 0.0
    return bed_key(plan), BedCost(status, cost["bed"], plan.scene.numerics.ranks, simulated)


def _replica(plan: Plan, kind: str, store: Path | None, beds: dict[str, BedCost], rates: dict) -> Replica:
    cost = predict(plan, rates=rates, bed_ready=True)
    run = plan.scene.run
    key = None
    if kind != "branch":
        key, bed = _bed_of(plan, store, rates)
        if key is not None and bed is not None:
            beds.setdefault(key, bed)
    # a branch runs the measuring steps only, of the trunk's plan
    wall = cost["measure"] * (plan.steps["measure"] / plan.measure_run_steps if kind == "branch" else 1.0)
    simulated = float(run.measure_time) + (0.0 if kind == "branch" else float(run.spinup_time))
    return Replica(kind, key, wall, plan.scene.numerics.ranks, simulated)


def _point(point: Point, spec: SweepSpec, ranks: int | None, store: Path | None, beds: dict, rates: dict) -> PointCost:
    """Plan a point's listed replicas, then (with ``[until]``) its added ones up to ``max_replicas``."""
    seeds = list(point.seeds)
    branched = spec.branch is not None
    first = make_plan(with_ranks(config.scene_from_dict(point.scene_for(seeds[0])), ranks))
    replicas: list[Replica] = []
    until = spec.until_of(point.name)
    total = len(seeds) if until is None else max(len(seeds), until.max_replicas)
    for i in range(total):
        seed = seeds[i] if i < len(seeds) else min(max(seeds) + 1 + i - len(seeds), MAX_SEED)
        kind = "trunk" if branched and i == 0 else ("branch" if branched else "independent")
        if i == 0 or kind == "branch":
            plan = first
        elif i < len(seeds):
            plan = make_plan(with_ranks(config.scene_from_dict(point.scene_for(seed)), ranks))
        else:  # an added seed: the first's plan, with the seed that names its bed
            scene = first.scene
            plan = dataclasses.replace(
                first, scene=dataclasses.replace(scene, run=dataclasses.replace(scene.run, seed=seed))
            )
        replicas.append(_replica(plan, kind, store, beds, rates))
    decision = None
    if until is not None and until.target in ("shape", "skew_sign") and first.has_grains:
        from couette_dem.stats.shape_rule import decision_time

        need = decision_time(first.spring_period)
        measured = replicas[-1].simulated_s - (0.0 if branched else float(first.scene.run.spinup_time))
        extra = max(need["time"] - float(first.scene.run.measure_time), 0.0)
        need["replicas"] = 1 + int(-(-extra // max(measured, 1e-12)))
        decision = need
    return PointCost(point.name, point.values, replicas, len(seeds), branched, until, decision)


def _wall(points: list[PointCost], counts: list[int], beds: dict[str, BedCost], slots: int, factor: float) -> float:
    """Wall time (s) of ``counts[i]`` replicas of each point on ``slots`` slots, in the sweep's
    order (see the module docstring), every predicted time scaled by ``factor``."""
    released = [0] * len(points)
    done: list[set[int]] = [set() for _ in points]
    running = [0] * len(points)
    queue: list[tuple[int, int]] = []

    def release(i: int) -> None:
        p, n = points[i], counts[i]
        if p.branched and 0 not in done[i]:
            if released[i] == 0:
                queue.append((i, 0))
                released[i] = 1
            return
        while released[i] < min(p.listed, n):
            queue.append((i, released[i]))
            released[i] += 1
        if released[i] < n and not running[i] and len(done[i]) == released[i]:
            queue.append((i, released[i]))
            released[i] += 1

    for i in range(len(points)):
        release(i)
    budgets = [p.until.budget_core_seconds if p.until is not None else None for p in points]
    spent: list[list[float]] = [[] for _ in points]
    now, heap, ready, seq = 0.0, [], {}, 0  # type: ignore[var-annotated]
    while queue or heap:
        while queue and len(heap) < slots:
            i, j = queue.pop(least_spent([budget_share(spent[k], running[k], budgets[k]) for k, _ in queue]))
            replica = points[i].replicas[j]
            start = now
            bed = beds.get(replica.bed) if replica.bed else None
            if bed is not None and bed.status == "prepare":
                start = max(now, ready.setdefault(replica.bed, now + factor * bed.wall_s))
            running[i] += 1
            seq += 1
            heapq.heappush(heap, (start + factor * replica.wall_s, seq, i, j))
        now, _, i, j = heapq.heappop(heap)
        running[i] -= 1
        done[i].add(j)
        spent[i].append(factor * points[i].replicas[j].wall_s * points[i].replicas[j].ranks)
        release(i)
    return now


def _case(points: list[PointCost], beds: dict[str, BedCost], case: str, factor: float, slots: int) -> dict:
    """Per point and in total: replicas, beds, simulated seconds, core-seconds and wall time of
    ``case`` ("listed" or "worst"), every predicted time scaled by ``factor``."""
    counts = [p.count(case, factor) for p in points]
    charged: set[str] = set()
    rows = []
    for p, n in zip(points, counts):
        reps = p.replicas[:n]
        keys = list(dict.fromkeys(r.bed for r in reps if r.bed is not None))
        own = [k for k in keys if k not in charged]
        charged.update(own)
        prepared = [beds[k] for k in own if beds[k].status == "prepare"]
        row: dict[str, Any] = {
            "replicas": n,
            "branches": sum(r.kind == "branch" for r in reps),
            "beds": len(prepared),
            "beds_reused": len(own) - len(prepared),
            "beds_shared": len(keys) - len(own),
            "simulated_s": sum(r.simulated_s for r in reps) + sum(b.simulated_s for b in prepared),
            "simulated_measure_s": sum(r.simulated_s for r in reps),
            "simulated_bed_s": sum(b.simulated_s for b in prepared),
            "measure_core_seconds": factor * sum(r.wall_s * r.ranks for r in reps),
            "bed_core_seconds": factor * sum(b.wall_s * b.ranks for b in prepared),
            "wall_time_s": _wall([p], [n], beds, slots, factor),  # the point alone
        }
        row["core_seconds"] = row["measure_core_seconds"] + row["bed_core_seconds"]
        if p.until is not None and case == "worst":
            row["binds"] = p.worst_case(factor)[1]
        rows.append(row)
    total = {k: sum(r[k] for r in rows) for k in rows[0] if k not in ("wall_time_s", "binds")}
    total["wall_time_s"] = _wall(points, counts, beds, slots, factor)
    return {"points": rows, "total": total}


def _figures(evaluated: dict[float, dict], low: float, high: float) -> tuple[list[dict], dict]:
    """The report's figures of one case from its evaluations at factors 1, ``low`` and ``high``:
    core-seconds and wall times as core-hours and hours with their ranges."""

    def figures(mid: dict, lo: dict, hi: dict) -> dict:
        out = {k: v for k, v in mid.items() if not k.endswith(("core_seconds", "wall_time_s"))}
        # with a budget the worst case's replicas grow as the cost falls: the range spans all three
        core = sorted((lo["core_seconds"], mid["core_seconds"], hi["core_seconds"]))[::2]
        wall = sorted((lo["wall_time_s"], mid["wall_time_s"], hi["wall_time_s"]))[::2]
        out.update(
            predicted_core_hours=mid["core_seconds"] / 3600,
            predicted_core_hours_range=[core[0] / 3600, core[1] / 3600],
            predicted_measure_core_hours=mid["measure_core_seconds"] / 3600,
            predicted_bed_core_hours=mid["bed_core_seconds"] / 3600,
            wall_time_h=mid["wall_time_s"] / 3600,
            wall_time_h_range=[wall[0] / 3600, wall[1] / 3600],
        )
        return out

    mid, lo, hi = evaluated[1.0], evaluated[low], evaluated[high]
    points = [figures(*rows) for rows in zip(mid["points"], lo["points"], hi["points"])]
    return points, figures(mid["total"], lo["total"], hi["total"])


@dataclass(frozen=True)
class SweepPlan:
    """A sweep's planned cost (see the module docstring).

    Attributes
    ----------
    source : str
        The sweep file.
    allocation : Allocation
        Where it is planned to run.
    cost_model : dict
        ``rates`` (atom-steps/s by ranks), ``source`` (calibrated or not), ``range`` (the
        factors ``low``, ``high`` on every predicted time, -, and their ``basis``).
    points : list of dict
        Per point: ``point``, its swept ``values``, ``replicas``, ``branches``, ``beds`` (to
        prepare, charged to it), ``beds_reused`` (in the store), ``beds_shared`` (charged to an
        earlier point), ``simulated_s`` (s: ``simulated_measure_s`` of its replicas and
        ``simulated_bed_s`` of its beds' stages at their longest), ``predicted_core_hours``
        (core-h) and ``predicted_core_hours_range`` ([low, high], core-h), of which
        ``predicted_measure_core_hours`` and ``predicted_bed_core_hours`` (core-h), ``wall_time_h`` and
        ``wall_time_h_range`` (h, the point alone on the allocation), ``replica_core_hours``
        (``first``: its first replica's measuring run, ``later``: a later one's, core-h); for an until-study the
        worst case's, with ``worst_case`` and ``expected_case`` (the same keys; the worst case
        with ``binds``: max_replicas, budget_core_seconds or budget_simulated_seconds) and
        ``decision`` (targets shape and skew_sign: ``effective_samples``, ``time`` (s) and
        ``replicas`` a shape decision of a law of shape ``sigma`` needs).
    total : dict
        The same over the whole sweep (shared beds once; the wall time of all points together).
    """

    source: str
    allocation: Allocation
    cost_model: dict
    points: list[dict]
    total: dict

    def as_dict(self) -> dict:
        """JSON-ready tables (what ``--plan --json`` prints)."""
        return {
            "sweep": self.source,
            "allocation": dataclasses.asdict(self.allocation),
            "cost_model": self.cost_model,
            "points": self.points,
            "total": self.total,
        }


def plan_sweep(
    spec: SweepSpec,
    *,
    allocation_: Allocation | None = None,
    beds: str | Path | None = None,
    rates: dict[int, float] | None = None,
    runs: dict[int, list[float]] | None = None,
) -> SweepPlan:
    """Plan the cost of ``spec`` before anything runs (see the module docstring).

    Parameters
    ----------
    spec : SweepSpec
        From :func:`couette_dem.studies.sweep_file.read_sweep_file` (checked: bad input was refused there).
    allocation_ : Allocation, optional
        Where it runs (:func:`allocation`); default one replica at a time on each scene's ranks.
    beds : str or Path, optional
        The bed store (default :func:`couette_dem.beds.store.default_store`).
    rates, runs : dict, optional
        The cost model's calibration (atom-steps/s by ranks; the kept runs' rates by ranks);
        default this machine's (:func:`couette_dem.engine.resources.load_rates`).
    """
    where = allocation_ or allocation(spec=spec)
    source = "given"
    if rates is None:
        rates, source = load_rates()
    store = Path(beds) if beds is not None else None
    bed_costs: dict[str, BedCost] = {}
    points = [_point(p, spec, where.ranks, store, bed_costs, rates) for p in spec.points]
    ranks = max(r.ranks for p in points for r in p.replicas)
    spread = cost_range(ranks, rates, source, runs)
    low, high = spread["low"], spread["high"]
    cases = ("worst", "listed") if spec.until is not None else ("listed",)
    results = {}
    for case in cases:
        results[case] = _figures(
            {f: _case(points, bed_costs, case, f, where.slots) for f in (1.0, low, high)}, low, high
        )
    rows, total = results[cases[0]]
    for i, p in enumerate(points):
        first, later = (r.wall_s * r.ranks / 3600 for r in (p.replicas[0], p.replicas[min(1, len(p.replicas) - 1)]))
        rows[i] = {
            "point": p.name,
            "values": p.values,
            **rows[i],
            "replica_core_hours": {"first": first, "later": later},
        }
        if spec.until is not None:
            rows[i].update(
                worst_case=dict(results["worst"][0][i]),
                expected_case=dict(results["listed"][0][i]),
                decision=p.decision,
            )
    if spec.until is not None:
        total = {**total, "worst_case": dict(results["worst"][1]), "expected_case": dict(results["listed"][1])}
    model = {"rates": {str(k): v for k, v in sorted(rates.items())}, "source": source, "range": spread}
    return SweepPlan(spec.source, where, model, rows, total)
