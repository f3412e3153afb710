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
scheduler address, on a Dask cluster (``pip install 'couette_dem[sweep]'``), or on Slurm jobs
(:mod:`couette_dem.studies.slurm`). A point with an
``[until]`` table gets replicas (seeds after its largest) until its target is reached or the
next one would overrun its budget; its row says which (``stop_reason``). With ``resume``,
finished replicas are kept and not run again, a killed one is resumed from its restart files
(or started afresh when it had none), and a failed one is run again; the same decisions are
taken, so every point and replica appears exactly once.
"""

from __future__ import annotations

import copy
import shutil
import traceback
import warnings
from pathlib import Path
from typing import Any

from couette_dem.common import files, jsonio
from couette_dem.common.errors import ConfigError, CouetteError
from couette_dem.common.files import POINT_JSON, REPLICA_ERROR, SWEEP_JSON, SWEEP_SCENE, SWEEP_SPEC
from couette_dem.engine import resources
from couette_dem.engine.runner import EngineProfile
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.folder_paths import check_output_folder
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan
from couette_dem.studies import pooling
from couette_dem.studies.executor import Executor
from couette_dem.studies.points import PointState, least_spent
from couette_dem.studies.slurm import SlurmOptions, SlurmPool
from couette_dem.studies.spec import SweepSpec
from couette_dem.studies.table import columns, format_table, row, write_table

__all__ = ["columns", "format_table", "run_sweep", "write_table"]


# ---------------------------------------------------------------- one replica, in a worker
def _run_replica(
    folder: str, text: str, ranks: int | None, bootstrap: int, seed: int, beds: str | None, branch: tuple | None
) -> dict:
    """Run (or resume) and analyse one replica; never raises: a failure is returned with its
    error. ``branch`` is (trunk folder, perturbation) for a branched replica, else None."""
    from couette_dem.analysis.torque import analyze as analysis
    from couette_dem.runs.branch import run_branch
    from couette_dem.runs.run import run_scene

    run = RunFolder(folder)
    try:
        scene = config.scene_from_dict(config.parse_toml(text, source=folder), source=folder)
        (run.path / REPLICA_ERROR).unlink(missing_ok=True)
        if branch is not None:  # a killed branch starts again from its trunk
            trunk, perturbation = branch
            run_branch(trunk, run.path, seed=scene.run.seed, perturbation=perturbation, ranks=ranks, force=True)
        else:
            restartable = run.is_run() and bool(run.restart_files())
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


# ---------------------------------------------------------------- the sweep
def _check_args(jobs: int, ranks: int | None, bootstrap: int) -> None:
    for name, value, minimum in (
        ("--jobs", jobs, 1),
        ("--np", 1 if ranks is None else ranks, 1),
        ("--bootstrap", bootstrap, 0),
    ):
        if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
            raise ConfigError(name, value, f"must be an integer >= {minimum}")


def _check_same_sweep(spec: SweepSpec, out: Path, flag: str) -> None:
    """Refuse (ConfigError on ``flag``) a folder whose ``sweep_spec.json`` and base scene are not
    ``spec``'s (same base scene, axes and mode)."""
    kept = jsonio.read_json(out / SWEEP_SPEC)
    same_base = (out / SWEEP_SCENE).is_file() and (out / SWEEP_SCENE).read_text() == config.dumps_toml(spec.base)
    same_axes = kept.get("axes") == jsonio.jsonable(spec.as_dict())["axes"] and kept.get("mode") == spec.mode
    if not (same_base and same_axes):
        raise ConfigError(
            flag, str(out), "the folder of the same sweep (same base scene, axes and mode); nothing was changed"
        )


def _prepare_folder(spec: SweepSpec, out: Path, force: bool, resume: bool, ranks: int | None) -> None:
    """Refuse an output folder that would lose data or mix two sweeps, check the engine, then
    (only then) clear and mark the folder."""
    base_text = config.dumps_toml(spec.base)
    if resume and (out / SWEEP_SPEC).is_file():
        _check_same_sweep(spec, out, "--resume")
    elif not resume:  # a resumed sweep may also start in a new folder
        check_output_folder(out, force=force, resume=False, markers=(SWEEP_JSON, SWEEP_SCENE), kind="sweep")
    # the engine is there before anything is written or removed
    EngineProfile().resolve(ranks or _largest_ranks(spec))
    if not resume and out.is_dir() and any(out.iterdir()):
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / SWEEP_SCENE).write_text(base_text)
    jsonio.write_json(out / SWEEP_SPEC, spec.as_dict())


def _largest_ranks(spec: SweepSpec) -> int:
    return max(config.scene_from_dict(s).numerics.ranks for p in spec.points for s in p.scenes.values())


def _replica_memory_mb(spec: SweepSpec, ranks: int | None) -> float:
    """The largest predicted memory of a replica's engine over the points (all its ranks), MB."""
    largest = 0.0
    for point in spec.points:
        data = copy.deepcopy(next(iter(point.scenes.values())))
        if ranks is not None:
            data.setdefault("numerics", {})["ranks"] = ranks
        largest = max(largest, resources.memory(make_plan(config.scene_from_dict(data)))["total"])
    return largest


def _states(spec: SweepSpec, out: Path, resume: bool) -> list[PointState]:
    """The points' states; with ``resume``, the replicas finished earlier (listed or added)."""
    states = []
    for point in spec.points:
        until = spec.until_of(point.name)
        state = PointState(point.name, out / point.name, list(point.seeds), until, spec.branch, point.scene_for)
        if resume:
            for seed, _ in pooling.finished_replicas(state.folder):
                if seed not in state.seeds and spec.until is not None:
                    state.seeds.append(seed)
                if seed in state.seeds:
                    try:
                        state.load(seed)
                    except CouetteError as err:  # a damaged replica: mended by its own resume
                        warnings.warn(f"{point.name} seed {seed} cannot be read ({err}): it is run again", stacklevel=2)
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
    slurm: SlurmOptions | None = None,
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
        From :func:`couette_dem.studies.sweep_file.read_sweep_file` or
        :func:`couette_dem.studies.sweep_file.grid`.
    out : str or Path
        Sweep folder.
    jobs : int
        Replicas run at once with local processes (each on ``ranks`` MPI ranks); a Dask
        cluster runs as many as it has workers.
    ranks : int, optional
        MPI ranks per replica; default each scene's ``numerics.ranks``.
    force, resume : bool
        Replace an existing sweep folder / continue one (finished replicas are kept).
    scheduler : str, optional
        Address of a Dask scheduler; runs the replicas there instead of in local processes.
    slurm : SlurmOptions, optional
        Run the replicas on Slurm jobs (:mod:`couette_dem.studies.slurm`); its ``np`` replaces
        ``ranks`` where given, and ``jobs`` is its own.
    bootstrap, seed : int
        Resamples and seed of the intervals (each replica's analysis and the pooled rows).
    plot : bool
        Write ``sweep.png`` and the study's figures (:func:`couette_dem.studies.figures.study_report`).
    beds : str or Path, optional
        Store of prepared beds (default :func:`couette_dem.beds.store.default_store`); replicas
        that share a bed key (points that differ in the drive only, with a pre-shear of its own
        drive) share one bed.
    progress : bool
        Show points done, replicas running and failed, with an ETA, on stderr.
    """
    out = Path(out)
    if slurm is not None:
        ranks = slurm.np or ranks
        if scheduler is not None:
            raise ConfigError("--scheduler", scheduler, "not with --slurm, which starts a scheduler of its own")
    _check_args(jobs, ranks, bootstrap)
    _prepare_folder(spec, out, force, resume, ranks)
    states = _states(spec, out, resume)
    store = str(beds) if beds is not None else None
    pool = None
    if slurm is not None:  # a job books the CPUs of its replicas' largest number of ranks
        pool = SlurmPool(slurm, ranks or _largest_ranks(spec), _replica_memory_mb(spec, ranks), out)
    executor = Executor(jobs, scheduler, pool)
    try:
        _drive(states, spec, out, executor, jobs, (ranks, bootstrap, seed, store), progress)
    finally:
        executor.close()
    rows = [row(s, spec) for s in states]
    write_table(rows, out, spec)
    if plot:
        from couette_dem.presentation.sweep_figures import plot_sweep
        from couette_dem.studies.figures import study_report

        plot_sweep([r for r in rows if r.get("mean_torque") is not None], out / files.SWEEP_PLOT)
        study_report(out)
    return rows


def repool(spec: SweepSpec, out: str | Path, *, bootstrap: int = 200, seed: int = 0) -> list[dict]:
    """Pool a sweep folder's finished replicas again, running nothing; returns its rows.

    ``sweep.json`` and ``sweep.csv`` are rewritten with this version's analysis and columns
    (a column added since the sweep ran gets its values; a point's ``stop_reason`` as a resumed
    sweep would judge it). For a folder no sweep is running in: a running one rewrites them after
    each replica it finishes.

    Parameters
    ----------
    spec : SweepSpec
        The folder's sweep (same base scene, axes and mode, as ``--resume`` checks).
    out : str or Path
        The sweep folder.
    bootstrap, seed : int
        Resamples and seed of the pooled intervals.
    """
    out = Path(out)
    _check_args(1, None, bootstrap)
    if not (out / SWEEP_SPEC).is_file():
        raise ConfigError("--out", str(out), f"a sweep folder holding {SWEEP_SPEC} (from couette-dem sweep)")
    _check_same_sweep(spec, out, "--repool")  # no engine runs, and the folder's marks stay as they are
    states = _states(spec, out, resume=True)
    for state in states:
        state.decide(bootstrap, seed)
    rows = [row(s, spec) for s in states]
    write_table(rows, out, spec)
    return rows


def _queue(state: PointState, queue: list, spec: SweepSpec, bootstrap: int, seed: int) -> None:
    """Ask the point what to run next; queue it, and write its ``point.json`` once it is complete."""
    for added in state.decide(bootstrap, seed):
        state.queued.add(added)
        queue.append((state, added))
    if state.stop_reason is not None:
        state.folder.mkdir(parents=True, exist_ok=True)
        jsonio.write_json(state.folder / POINT_JSON, row(state, spec))


def _submit(executor: Executor, state: PointState, seed_: int, args: tuple) -> Any:
    ranks, bootstrap, seed, store = args
    state.queued.discard(seed_)
    state.running.add(seed_)
    text = config.dumps_toml(state.scene_for(seed_))
    branch = None
    if state.is_branch(seed_):
        assert state.branch is not None
        branch = (str(state.replica_folder(state.trunk)), state.branch.perturbation)
    return executor.submit(_run_replica, str(state.replica_folder(seed_)), text, ranks, bootstrap, seed, store, branch)


def _drive(
    states: list[PointState], spec: SweepSpec, out: Path, executor: Executor, jobs: int, args: tuple, progress: bool
) -> None:
    """Run replicas (at most ``jobs`` at once with local processes) until every point is complete."""
    from tqdm import tqdm

    _, bootstrap, seed, _ = args
    queue: list[tuple[PointState, int]] = []
    for state in states:
        _queue(state, queue, spec, bootstrap, seed)
    done = sum(len(s.finished) for s in states)
    bar = tqdm(total=done + len(queue), initial=done, unit="replica", disable=not progress, dynamic_ncols=True)
    pending: dict[Any, tuple[PointState, int]] = {}
    try:
        while queue or pending:
            limit = max(jobs, len(queue) + len(pending)) if executor.distributed else jobs
            while queue and len(pending) < limit:
                state, seed_ = queue.pop(least_spent([st.budget_spent() for st, _ in queue]))
                pending[_submit(executor, state, seed_, args)] = (state, seed_)
            for fut in executor.wait(set(pending)):
                state, seed_ = pending.pop(fut)
                state.running.discard(seed_)
                outcome, lost = executor.outcome(fut)
                if lost is not None:  # the cluster gave up on it: failed, and run again by --resume
                    outcome = {"status": "failed", "error": lost}
                    (state.replica_folder(seed_) / REPLICA_ERROR).write_text(lost + "\n")
                if outcome["status"] == "done":
                    state.load(seed_)
                else:
                    state.failed[seed_] = outcome["error"]
                before = len(queue)
                _queue(state, queue, spec, bootstrap, seed)
                bar.total += len(queue) - before
                bar.update(1)
                bar.set_postfix(
                    points=f"{sum(s.stop_reason is not None for s in states)}/{len(states)}",
                    running=len(pending),
                    failed=sum(len(s.failed) for s in states),
                )
                write_table([row(s, spec) for s in states], out, spec)
    finally:
        bar.close()
