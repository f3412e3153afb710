"""Sweeps: a base scene run over the points of a sweep file, replicas pooled, each point run
until its answer is decided where asked.

A sweep (:mod:`couette_dem.studies.spec`) is a list of points, each with one or more replicas
(seeds). Every replica runs in its own run folder ``OUT/<point>/seed_<seed>/`` and is analysed
there (``analysis.json``); a point's replicas are pooled (:mod:`couette_dem.studies.pooling`)
into one row of ``OUT/sweep.json`` and ``OUT/sweep.csv`` (and the point's ``point.json``), with
a column per swept key named by its dotted path: the quantities of Fig. 2 of Dalton et al.
(mean torque, rigidity f0, skewness against omega0, one curve per spring) and of its
Mohr-Coulomb check (static torque against plate weight).

Replicas run concurrently, ``jobs`` at a time, in local worker processes or, given a Dask
scheduler address, on a Dask cluster (``pip install 'couette_dem[sweep]'``). A point with an
``[until]`` table gets replicas (seeds after its largest) until its target is reached or the
next one would overrun its budget; its row says which (``stop_reason``). With ``resume``,
finished replicas are kept and not run again, a killed one is resumed from its restart files
(or started afresh when it had none), and a failed one is run again; the same decisions are
taken, so every point and replica appears exactly once.
"""

from __future__ import annotations

import csv
import os
import shutil
import tempfile
import traceback
from collections.abc import Callable
from concurrent import futures as cf
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from couette_dem.common import files, jsonio
from couette_dem.common.errors import ConfigError, CouetteError
from couette_dem.common.files import POINT_JSON, REPLICA_ERROR, SWEEP_CSV, SWEEP_JSON, SWEEP_SCENE, SWEEP_SPEC
from couette_dem.engine.runner import EngineProfile
from couette_dem.runs.folder import RunFolder, check_output_folder
from couette_dem.scene import config
from couette_dem.studies import pooling
from couette_dem.studies.spec import SweepSpec, Until

#: largest seed the scene accepts (run.seed < 2^31)
_MAX_SEED = 2**31 - 1


def columns(spec: SweepSpec) -> dict[str, str]:
    """Columns of sweep.csv (and keys of each row of sweep.json), with units: ``point``, the
    swept dotted keys, then :data:`couette_dem.studies.pooling.STATISTICS_UNITS`."""
    units = {"point": "-"}
    for key in spec.swept_keys:
        section, name = key.split(".")
        units[key] = _field_unit(section, name)
    units.update(pooling.STATISTICS_UNITS)
    return units


def _field_unit(section: str, name: str) -> str:
    for sec, key, _default, unit, _doc, _source in config.field_docs():
        if (sec, key) == (section, name):
            return str(unit or "-")
    return "-"


# ---------------------------------------------------------------- one replica, in a worker
def _run_replica(folder: str, text: str, ranks: int | None, bootstrap: int, seed: int, beds: str | None) -> dict:
    """Run (or resume) and analyse one replica; never raises: a failure is returned with its error."""
    from couette_dem.analysis.torque import analyze as analysis
    from couette_dem.runs.run import run_scene

    run = RunFolder(folder)
    try:
        scene = config.scene_from_dict(config.parse_toml(text, source=folder), source=folder)
        restartable = run.is_run() and bool(run.restart_files())
        (run.path / REPLICA_ERROR).unlink(missing_ok=True)
        run_scene(
            scene,
            run.path,
            scene_text=text,
            ranks=ranks,
            resume=restartable,
            force=not restartable,
            progress=False,
            plot=False,
            beds=beds,
        )
        result = analysis.analyze_trace(run.trace(), bootstrap=bootstrap, seed=seed)
        jsonio.write_json(run.analysis_json, result)
        return {"folder": folder, "status": "done", "error": None}
    except Exception as err:
        message = f"{type(err).__name__}: {err}"
        run.path.mkdir(parents=True, exist_ok=True)
        (run.path / REPLICA_ERROR).write_text(message + "\n\n" + traceback.format_exc())
        return {"folder": folder, "status": "failed", "error": message}


# ---------------------------------------------------------------- the state of a point
@dataclass
class _PointState:
    """What the sweep knows of one point while it runs."""

    name: str
    folder: Path
    seeds: list[int]
    until: Until | None
    scene_for: Callable[[int], dict]
    finished: dict[int, dict] = field(default_factory=dict)  # seed -> pooling.replica dict
    failed: dict[int, str] = field(default_factory=dict)  # seed -> error
    running: set[int] = field(default_factory=set)
    row: dict | None = None
    stop_reason: str | None = None

    def replica_folder(self, seed: int) -> Path:
        return self.folder / files.replica_folder(seed)

    def simulated_per_replica(self) -> float:
        """Simulated seconds of one replica's measuring run (spin-up and measured time), s."""
        run = config.scene_from_dict(self.scene_for(self.seeds[0])).run
        return float(run.spinup_time) + float(run.measure_time)

    def pooled(self, bootstrap: int, seed: int) -> dict | None:
        reps = [self.finished[s] for s in sorted(self.finished)]
        if not reps:
            return None
        try:
            return pooling.pool(reps, bootstrap=bootstrap, seed=seed)
        except CouetteError as err:
            return {"error": str(err)}

    def next_seed(self) -> int:
        return max(self.seeds) + 1


def _target_reached(until: Until, row: dict | None) -> bool:
    if row is None or "error" in row:
        return False
    if until.target == "shape":
        return row.get("preferred") in ("lognormal", "gaussian")
    width = pooling.relative_half_width(row)
    return width is not None and width <= until.f_s_relative_half_width


def _budget_allows(state: _PointState, pending: int) -> bool:
    """Whether one more replica fits the point's budget, with ``pending`` replicas running."""
    until = state.until
    assert until is not None
    count = len(state.finished) + len(state.failed) + pending + 1
    if count > until.max_replicas:
        return False
    if (
        until.budget_simulated_seconds is not None
        and count * state.simulated_per_replica() > until.budget_simulated_seconds * (1 + 1e-9)
    ):
        return False
    if until.budget_core_seconds is not None:
        spent = [r["wall_time_s"] * r["ranks"] for r in state.finished.values()]
        if spent:
            mean = sum(spent) / len(spent)
            if sum(spent) + (pending + 1) * mean > until.budget_core_seconds:
                return False
    return True


def _decide(state: _PointState, bootstrap: int, seed: int) -> int | None:
    """After a replica of ``state`` ended: the seed of a replica to add, or None. Sets the
    point's row and, once it is complete, its stop reason."""
    state.row = state.pooled(bootstrap, seed)
    listed_left = [s for s in state.seeds if s not in state.finished and s not in state.failed]
    if listed_left:
        return None
    if state.until is None:
        state.stop_reason = "listed replicas run" if not state.running else None
        return None
    if _target_reached(state.until, state.row):
        state.stop_reason = "target reached" if not state.running else None
        return None
    if _budget_allows(state, len(state.running)):
        seed_ = state.next_seed()
        if seed_ > _MAX_SEED:
            state.stop_reason = "no seeds left"
            return None
        state.seeds.append(seed_)
        return seed_
    if not state.running:
        state.stop_reason = f"budget spent, target ({state.until.target}) not reached"
    return None


# ---------------------------------------------------------------- executors
class _Executor:
    """Local worker processes (or the calling process for one job) or a Dask cluster."""

    def __init__(self, jobs: int, scheduler: str | None) -> None:
        self.client = None
        self.pool = None
        if scheduler:
            try:
                from dask.distributed import Client
            except ImportError as err:
                raise CouetteError(
                    "a Dask scheduler was given but dask.distributed is not installed: pip install 'couette_dem[sweep]'"
                ) from err
            self.client = Client(scheduler)
        elif jobs > 1:
            self.pool = cf.ProcessPoolExecutor(max_workers=jobs)

    def submit(self, fn: Callable, *args: Any) -> Any:
        if self.client is not None:
            return self.client.submit(fn, *args, pure=False)
        if self.pool is not None:
            return self.pool.submit(fn, *args)
        done: cf.Future = cf.Future()
        done.set_result(fn(*args))
        return done

    def wait(self, pending: set) -> set:
        if self.client is not None:
            from dask.distributed import wait

            return set(wait(list(pending), return_when="FIRST_COMPLETED").done)
        return set(cf.wait(pending, return_when=cf.FIRST_COMPLETED).done)

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)


# ---------------------------------------------------------------- the sweep
def _check_args(jobs: int, ranks: int | None, bootstrap: int) -> None:
    for name, value, minimum in (
        ("--jobs", jobs, 1),
        ("--np", 1 if ranks is None else ranks, 1),
        ("--bootstrap", bootstrap, 0),
    ):
        if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
            raise ConfigError(name, value, f"must be an integer >= {minimum}")


def _prepare_folder(spec: SweepSpec, out: Path, force: bool, resume: bool, ranks: int | None) -> None:
    """Refuse an output folder that would lose data or mix two sweeps, check the engine, then
    (only then) clear and mark the folder."""
    base_text = config.dumps_toml(spec.base)
    if resume and (out / SWEEP_SPEC).is_file():
        kept = jsonio.read_json(out / SWEEP_SPEC)
        same_base = (out / SWEEP_SCENE).is_file() and (out / SWEEP_SCENE).read_text() == base_text
        same_axes = kept.get("axes") == jsonio.jsonable(spec.as_dict())["axes"] and kept.get("mode") == spec.mode
        if not (same_base and same_axes):
            raise ConfigError(
                "--resume",
                str(out),
                "the folder of the same sweep (same base scene, axes and mode); nothing was changed",
            )
    elif not resume:  # a resumed sweep may also start in a new folder
        check_output_folder(out, force=force, resume=False, markers=(SWEEP_JSON, SWEEP_SCENE), kind="sweep")
    # the engine is there before anything is written or removed
    largest = max(config.scene_from_dict(s).numerics.ranks for p in spec.points for s in p.scenes.values())
    EngineProfile().resolve(ranks or largest)
    if not resume and out.is_dir() and any(out.iterdir()):
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / SWEEP_SCENE).write_text(base_text)
    jsonio.write_json(out / SWEEP_SPEC, spec.as_dict())


def _states(spec: SweepSpec, out: Path, resume: bool) -> list[_PointState]:
    """The points' states; with ``resume``, the replicas finished earlier (listed or added)."""
    states = []
    for point in spec.points:
        state = _PointState(point.name, out / point.name, list(point.seeds), spec.until, point.scene_for)
        if resume:
            found = sorted(
                seed
                for p in (state.folder.iterdir() if state.folder.is_dir() else ())
                if (seed := files.replica_seed(p.name)) is not None and RunFolder(p).finished()
            )
            for seed in found:
                if seed not in state.seeds and spec.until is not None:
                    state.seeds.append(seed)
                if seed in state.seeds:
                    state.finished[seed] = pooling.replica(state.replica_folder(seed))
        states.append(state)
    return states


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    jobs: int = 1,
    ranks: int | None = None,
    force: bool = False,
    resume: bool = False,
    scheduler: str | None = None,
    bootstrap: int = 200,
    seed: int = 0,
    plot: bool = True,
    beds: str | Path | None = None,
    progress: bool = False,
) -> list[dict]:
    """Run a sweep; returns its rows (one per point, in the spec's order).

    Parameters
    ----------
    spec : SweepSpec
        From :func:`couette_dem.studies.spec.read_sweep_file` or
        :func:`couette_dem.studies.spec.grid`.
    out : str or Path
        Sweep folder.
    jobs : int
        Replicas run at once (each on ``ranks`` MPI ranks).
    ranks : int, optional
        MPI ranks per replica; default each scene's ``numerics.ranks``.
    force, resume : bool
        Replace an existing sweep folder / continue one (finished replicas are kept).
    scheduler : str, optional
        Address of a Dask scheduler; runs the replicas there instead of in local processes.
    bootstrap, seed : int
        Resamples and seed of the intervals (each replica's analysis and the pooled rows).
    plot : bool
        Write ``sweep.png`` (Fig. 2 of the paper: mean torque, f0, skewness against omega0).
    beds : str or Path, optional
        Store of prepared beds (default :func:`couette_dem.beds.store.default_store`); replicas
        that share a bed key (points that differ in the drive only, with a pre-shear of its own
        drive) share one bed.
    progress : bool
        Show replicas done, running and failed, with an ETA, on stderr.
    """
    out = Path(out)
    _check_args(jobs, ranks, bootstrap)
    _prepare_folder(spec, out, force, resume, ranks)
    states = _states(spec, out, resume)
    store = str(beds) if beds is not None else None
    executor = _Executor(jobs, scheduler)
    try:
        _drive(states, spec, out, executor, jobs, (ranks, bootstrap, seed, store), progress)
    finally:
        executor.close()
    rows = _rows(states, spec)
    write_table(rows, out, spec)
    if plot:
        from couette_dem.reports.sweep_figures import plot_sweep

        plot_sweep([r for r in rows if r.get("mean_torque") is not None], out / files.SWEEP_PLOT)
    return rows


def _drive(
    states: list[_PointState], spec: SweepSpec, out: Path, executor: _Executor, jobs: int, args: tuple, progress: bool
) -> None:
    """Submit replicas (at most ``jobs`` at once with local processes) until every point is complete."""
    from tqdm import tqdm

    ranks, bootstrap, seed, store = args
    queue = [(s, seed_) for s in states for seed_ in s.seeds if seed_ not in s.finished]
    for state in states:  # points complete from earlier runs
        if not any(st is state for st, _ in queue):
            _decide_and_queue(state, queue, bootstrap, seed)
    bar = tqdm(
        total=sum(len(s.finished) for s in states) + len(queue),
        initial=sum(len(s.finished) for s in states),
        unit="replica",
        disable=not progress,
        dynamic_ncols=True,
    )
    pending: dict[Any, tuple[_PointState, int]] = {}
    limit = jobs if executor.client is None else max(jobs, len(queue))
    try:
        while queue or pending:
            while queue and len(pending) < limit:
                state, seed_ = queue.pop(0)
                state.running.add(seed_)
                text = config.dumps_toml(state.scene_for(seed_))
                fut = executor.submit(
                    _run_replica, str(state.replica_folder(seed_)), text, ranks, bootstrap, seed, store
                )
                pending[fut] = (state, seed_)
            for fut in executor.wait(set(pending)):
                state, seed_ = pending.pop(fut)
                state.running.discard(seed_)
                outcome = fut.result()
                if outcome["status"] == "done":
                    state.failed.pop(seed_, None)
                    state.finished[seed_] = pooling.replica(outcome["folder"])
                else:
                    state.failed[seed_] = outcome["error"]
                before = len(queue)
                _decide_and_queue(state, queue, bootstrap, seed)
                bar.total += len(queue) - before
                bar.update(1)
                bar.set_postfix(running=len(pending), failed=sum(len(s.failed) for s in states))
                write_table(_rows(states, spec), out, spec)
    finally:
        bar.close()


def _decide_and_queue(state: _PointState, queue: list, bootstrap: int, seed: int) -> None:
    added = _decide(state, bootstrap, seed)
    if added is not None:
        queue.append((state, added))
    if state.stop_reason is not None:
        state.folder.mkdir(parents=True, exist_ok=True)
        jsonio.write_json(state.folder / POINT_JSON, _row(state))


def _row(state: _PointState) -> dict:
    row: dict[str, Any] = {"point": state.name}
    stats = state.row or {}
    row.update(dict.fromkeys(pooling.STATISTICS_UNITS))
    row.update({k: v for k, v in stats.items() if k != "error"})
    errors = [f"seed {s}: {e}" for s, e in sorted(state.failed.items())]
    if "error" in stats:
        errors.insert(0, stats["error"])
    if state.finished and "error" not in stats:
        status = "done" if state.stop_reason else "running"
    elif state.failed and not state.running and state.stop_reason:
        status = "failed"
    else:
        status = "running" if state.running or state.finished else "pending"
    row.update(status=status, error="; ".join(errors) or None, stop_reason=state.stop_reason)
    row["failed_replicas"] = len(state.failed)
    return row


def _rows(states: list[_PointState], spec: SweepSpec) -> list[dict]:
    points = {p.name: p for p in spec.points}
    rows = []
    for state in states:
        row = _row(state)
        ordered = {"point": row.pop("point"), **{k: points[state.name].values[k] for k in spec.swept_keys}}
        ordered.update(row)
        rows.append(ordered)
    return rows


def write_table(rows: list[dict], out: str | Path, spec: SweepSpec) -> None:
    """Write sweep.json (rows and units, under :mod:`couette_dem.common.jsonio`'s policy) and
    sweep.csv, each atomically (a reader never sees half a table)."""
    out = Path(out)
    units = {**columns(spec), "failed_replicas": "-"}
    jsonio.write_json(out / SWEEP_JSON, {"units": units, "axes": spec.axes, "mode": spec.mode, "points": rows})
    fd, tmp = tempfile.mkstemp(dir=out, prefix=".sweep.", suffix=".csv")
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(units), extrasaction="ignore")
            writer.writeheader()
            writer.writerows(jsonio.jsonable(rows))
        os.replace(tmp, out / SWEEP_CSV)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


#: the columns of the sweep's printed table
TABLE_KEYS = (
    "point",
    "replicas",
    "mean_torque",
    "std_torque",
    "skewness",
    "lognormal_f0",
    "preferred",
    "n_slips",
    "status",
)


def format_table(rows: list[dict], out: str | Path) -> str:
    """The sweep as ``couette-dem sweep`` prints it: one line per point (:data:`TABLE_KEYS`,
    figures by :func:`couette_dem.reports.text.fmt`) and where the whole table is, with its units."""
    from couette_dem.reports.text import fmt

    lines = ["  ".join(f"{k:>14}" for k in TABLE_KEYS)]
    for row in rows:
        cells = [row.get(k) for k in TABLE_KEYS]
        lines.append("  ".join(f"{c if isinstance(c, str) else fmt(c):>14}" for c in cells))
    failed = [r for r in rows if r.get("error")]
    for row in failed:
        lines.append(f"{row['point']}: {row['error']}")
    units = ", ".join(f"{k} {u}" for k, u in pooling.STATISTICS_UNITS.items() if u != "-")
    lines.append(f"table: {Path(out) / SWEEP_CSV} (units: {units})")
    return "\n".join(lines)
