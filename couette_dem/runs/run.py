"""One simulated experiment in a run folder: write the inputs, run the engine, read the trace.

The folder's files are named in :mod:`couette_dem.common.files` and opened by
:class:`couette_dem.runs.folder.RunFolder`.

Everything that can be refused (scene, output folder, engine) is refused before anything is
written; an existing folder is never touched without ``force`` (and even then only if it is a
run folder or empty) or ``resume``.
"""

from __future__ import annotations

import errno
import hashlib
import math
import os
import platform
import socket
import sys
import time
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from couette_dem.analysis import storage
from couette_dem.beds.prepare import ensure_bed
from couette_dem.common.errors import (
    ConfigError,
    DiskFullError,
    EngineError,
    EngineTimeoutError,
    ReadError,
    RunCheckError,
)
from couette_dem.common.files import PARTICLES_FILE, SCENE_COPY, TRACE_TEXT
from couette_dem.common.version import __version__
from couette_dem.engine import dumps, trace
from couette_dem.engine.job import EngineJob, JobResult, read_trace
from couette_dem.engine.resources import check_disk, record_run
from couette_dem.engine.runner import EngineProfile
from couette_dem.engine.state import Bed
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.interrupted import record_killed, under_way
from couette_dem.runs.provenance import BedRecord, Invocation, Monitor, Provenance
from couette_dem.scene.config import Scene
from couette_dem.scene.plan import Plan, make_plan


@dataclass
class RunOutcome:
    """What :func:`run_scene` leaves behind."""

    folder: Path
    trace_path: Path
    wall_time: float
    atom_steps: int
    resumed_from_step: int | None = None
    #: largest resident set (MB) of any engine process of the run's measuring invocations
    peak_rss_mb: float | None = None

    @property
    def atom_steps_per_second(self) -> float:
        return self.atom_steps / self.wall_time if self.wall_time > 0 else math.nan


def scene_hash(text: str) -> str:
    """SHA-256 of the scene file's text."""
    return hashlib.sha256(text.encode()).hexdigest()


def with_ranks(scene: Scene, ranks: int | None) -> Scene:
    """``scene`` with ``numerics.ranks`` replaced by ``ranks`` (checked); the caller's is kept."""
    if ranks is None:
        return scene
    if not isinstance(ranks, int) or isinstance(ranks, bool) or not 1 <= ranks <= 4096:
        raise ConfigError("--np", ranks, "must be an integer in [1, 4096]")
    return replace(scene, numerics=replace(scene.numerics, ranks=ranks))


def run_scene(
    scene: Scene,
    out: str | Path,
    *,
    scene_text: str,
    ranks: int | None = None,
    force: bool = False,
    resume: bool = False,
    profile: EngineProfile | None = None,
    progress: bool = True,
    plot: bool = True,
    beds: str | Path | None = None,
) -> RunOutcome:
    """Run a scene end to end and leave ``trace.h5`` in ``out``.

    Parameters
    ----------
    scene : config.Scene
        The validated scene.
    out : str or Path
        Run folder.
    scene_text : str
        The scene file's text (copied into the folder and hashed).
    ranks : int, optional
        MPI ranks; overrides ``scene.numerics.ranks``.
    force : bool
        Replace an existing run folder.
    resume : bool
        Continue a killed run from its newest restart file.
    profile : EngineProfile, optional
    progress : bool
        Show a progress bar.
    plot : bool
        Write ``trace.png``.
    beds : str or Path, optional
        The store of prepared beds (default :func:`couette_dem.beds.store.default_store`). A scene
        with grains is measured from its prepared bed, made first if the store lacks it.

    Returns
    -------
    RunOutcome
    """
    folder = RunFolder(out)
    profile = profile or EngineProfile()
    plan = make_plan(with_ranks(scene, ranks))
    if folder.lock_file.is_file():
        with folder.lock():  # another run writing here is the first thing to say
            pass
    folder.check_output(force=force, resume=resume)
    check_disk(plan, folder.path)  # the outputs fit, before anything is written
    profile.resolve(plan.scene.numerics.ranks)  # engine (and launcher) present, before anything is written
    with folder.lock(), disk_full_is_clear(folder):
        folder.check_output(force=force, resume=resume)  # again, now that no other run writes here
        if resume:
            return _resume(plan, folder, scene_text, profile, progress, plot, beds)
        return _measure(plan, folder, scene_text, profile, progress, plot, beds)


def _measure(
    plan: Plan,
    folder: RunFolder,
    scene_text: str,
    profile: EngineProfile,
    progress: bool,
    plot: bool,
    beds: str | Path | None,
) -> RunOutcome:
    """The measuring run from the start (from the prepared bed), in the emptied ``folder``."""
    bed = ensure_bed(plan, store=beds, profile=profile, progress=progress) if plan.has_grains else None
    folder.reset(scene_text)
    prov = under_way(_provenance(plan, scene_text, profile, bed), 0, plan.scene.numerics.ranks)
    folder.write_provenance(prov)
    result = _run_job(EngineJob.measure(plan, bed), folder, profile, progress, bed)
    prov = _record(prov, result, plan, first_step=0, atom_steps=plan.n_atoms * plan.measure_run_steps)
    return _finish(plan, folder, prov, plot, resumed_from=None)


def resume_hint(folder: RunFolder) -> str:
    """What continues the run in ``folder`` once its cause is mended."""
    return (
        f"what was written is kept; 'couette-dem run {folder.scene_file} --out {folder.path} --resume' "
        "continues it from its newest readable restart file (or, without one, measures again from the start)"
    )


def _run_job(job: EngineJob, folder: RunFolder, profile: EngineProfile, progress: bool, bed: Bed | None) -> JobResult:
    """Run a measuring job; an engine failure says how to continue, and a prepared bed the
    engine cannot read is set aside (it is prepared afresh by the next run)."""
    try:
        return job.run(folder.path, profile, progress=progress)
    except EngineError as err:
        if bed is not None and "read_restart" in (err.deck_line or "") and str(bed.restart) in (err.deck_line or ""):
            from couette_dem.beds.prepare import set_aside

            if bed.folder.is_dir():
                set_aside(bed.folder, f"the engine could not read {bed.restart}: {err.engine_message}")
            raise err.with_hint(f"the prepared bed {bed.key} was set aside; {resume_hint(folder)}") from err
        if isinstance(err, EngineTimeoutError) or err.hint:
            raise
        raise err.with_hint(resume_hint(folder)) from err


@contextmanager
def disk_full_is_clear(folder: RunFolder) -> Iterator[None]:
    """Turn a full disk (or quota) met while the run writes into DiskFullError, naming the file,
    what is kept and how to continue."""
    try:
        yield
    except OSError as err:
        if err.errno not in (errno.ENOSPC, errno.EDQUOT) and "No space left on device" not in str(err):
            raise
        raise DiskFullError(
            f"no space left on the disk of {folder.path} (writing {err.filename or 'a file of the run'}); "
            f"{resume_hint(folder)}: make room on that disk first (or copy the folder to one with room and "
            "give that folder as --out)"
        ) from err


def _bed_of(folder: RunFolder) -> Bed | None:
    """The run's bed as recorded in its provenance (its store folder may be gone since)."""
    rec = folder.provenance().bed
    return None if rec is None else rec.bed()


def _provenance(plan: Plan, scene_text: str, profile: EngineProfile, bed: Bed | None) -> Provenance:
    return Provenance(
        couette_dem_version=__version__,
        scene_sha256=scene_hash(scene_text),
        engine_version=profile.version(),
        host=socket.gethostname(),
        platform=platform.platform(),
        cpu_count=os.cpu_count(),
        python=sys.version.split()[0],
        ranks=plan.scene.numerics.ranks,
        derived=plan.summary(),
        cell_data={
            "n_plate": plan.n_plate,
            "n_floor": plan.n_floor,
            "n_grains": plan.n_grains,
            "marker_id": plan.marker_id,
            "driver_ids": list(plan.driver_ids),
            "driver_radius": plan.driver_radius,
        },
        bed=None if bed is None else BedRecord.of(bed),
        stages=bed.report if bed is not None else {},
        started=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    )


def _record(prov: Provenance, result: JobResult, plan: Plan, *, first_step: int, atom_steps: int) -> Provenance:
    """``prov`` with the invocation ``result`` appended (and the still base it reported)."""
    launch = result.launch
    invocation = Invocation(
        argv=tuple(launch.argv),
        ranks=plan.scene.numerics.ranks,
        wall_time_s=result.wall_time,
        first_step=first_step,
        atom_steps=atom_steps,
        peak_rss_mb=launch.peak_rss_mb,
        cpu_time_s=launch.cpu_time_s,
        returncode=launch.returncode,
        monitor=Monitor.from_json(result.monitor),
    )
    frozen = prov.frozen_base
    if "COUETTE_FROZEN" in result.markers:  # the still base the measuring run made from its bed
        frozen = {key: int(n) for key, n in result.markers["COUETTE_FROZEN"].items()}
    return replace(prov, invocations=(*prov.invocations, invocation), frozen_base=frozen, running=None)


def _resume(
    plan: Plan,
    folder: RunFolder,
    scene_text: str,
    profile: EngineProfile,
    progress: bool,
    plot: bool,
    beds: str | Path | None,
) -> RunOutcome:
    prov = folder.provenance()
    stored = folder.scene_text()
    if scene_hash(stored) != scene_hash(scene_text):
        raise ConfigError(
            "scene",
            "(given file)",
            f"must be the scene of the run in {folder} to resume it (its text differs from {SCENE_COPY} there)",
        )
    if folder.trace_file.is_file() and prov.finished:
        try:
            folder.trace()
            return RunOutcome(folder.path, folder.trace_file, 0.0, 0)
        except ReadError as err:  # a damaged trace.h5 of a finished run: written again from trace.txt
            warnings.warn(f"{err}: written again from {TRACE_TEXT}", stacklevel=3)
            return _finish(plan, folder, prov, plot, resumed_from=None)
    prov = record_killed(prov, folder, plan.n_atoms)  # before the trace is cut back: it ends where the kill came
    skipped: list[str] = []
    for step, path in reversed(folder.restart_files()):  # newest first
        why = _unusable(plan, folder, step, path)
        if why:
            skipped.append(f"{path.name}: {why}")
            continue
        _truncate_trace(folder.trace_text, step)
        cut_dumps(folder, step)
        job = EngineJob.resume(plan, path.relative_to(folder.path), step, _bed_of(folder))
        folder.write_provenance(under_way(prov, step, plan.scene.numerics.ranks))
        try:
            result = job.run(folder.path, profile, progress=progress)
        except EngineError as err:
            if "restart" in (err.deck_line or "") or "read_restart" in str(err).lower():
                skipped.append(f"{path.name}: the engine could not read it ({err.engine_message})")
                continue  # a file cut short by the kill fails to load
            raise err.with_hint(resume_hint(folder)) from err
        if skipped:
            warnings.warn(
                f"resumed from {path.name}; newer restart files were unusable: {'; '.join(skipped)}", stacklevel=3
            )
        prov = _record(prov, result, plan, first_step=step, atom_steps=plan.n_atoms * (plan.measure_end_step - step))
        return _finish(plan, folder, prov, plot, resumed_from=step)
    warnings.warn(
        f"{folder} has no usable restart file ({'; '.join(skipped) or 'none was written'}): "
        "measuring again from the start",
        stacklevel=3,
    )
    return _measure(plan, folder, scene_text, profile, progress, plot, beds)


def _unusable(plan: Plan, folder: RunFolder, step: int, path: Path) -> str:
    """Why the restart file ``path`` (of ``step``) cannot be resumed from, "" if it can: it is
    empty (written on a full disk), or trace.txt lacks samples up to its step."""
    if path.stat().st_size == 0:
        return "empty (written when the disk was full?)"
    if step <= plan.measure_start_step or not folder.trace_text.is_file():
        return ""
    try:
        raw = read_trace(plan, folder.trace_text, start_step=plan.measure_start_step)
    except ReadError as err:
        return f"{TRACE_TEXT} is unreadable ({err})"
    steps = raw["step"][(raw["step"] > plan.measure_start_step) & (raw["step"] <= step)]
    expected = (step - plan.measure_start_step) // plan.sample_every
    if len(steps) != expected:
        return f"{TRACE_TEXT} holds {len(steps)} of the {expected} samples up to its step"
    return ""


def _truncate_trace(path: Path, step: int) -> None:
    """Keep the rows of trace.txt up to ``step`` (the restart's), so the resumed run continues it."""
    if not path.is_file():
        return
    keep = [line for line in path.read_text().splitlines() if (row := trace.row_step(line)) is not None and row <= step]
    tmp = path.with_suffix(".tmp")
    tmp.write_text("".join(ln + "\n" for ln in keep))
    tmp.replace(path)


def cut_dumps(out: str | Path | RunFolder, step: int) -> None:
    """Cut a run's snapshot dumps back for a resume from the restart at ``step``. The resumed
    engine writes a particle snapshot at its first step if that is one of the snapshot steps
    (a dump's setup), but contact snapshots only after it (their 'every' variable gives the
    next multiple); incomplete snapshots are dropped (:func:`couette_dem.engine.dumps.truncate_dump`)."""
    folder = out if isinstance(out, RunFolder) else RunFolder(out)
    dumps.truncate_dump(folder.path / PARTICLES_FILE, step - 1)
    for path in (folder.contacts_dump, folder.wall_contacts_dump):
        dumps.truncate_dump(path, step)


def _check_trace(plan: Plan, raw: dict) -> None:
    """The trace is whole and its deflection unambiguous, or RunCheckError."""
    if len(raw[trace.TIME.name]) != plan.n_samples:
        raise RunCheckError(f"the trace holds {len(raw[trace.TIME.name])} samples, {plan.n_samples} were expected")
    if np.max(np.abs(raw[trace.DEFLECTION.name])) > 0.9 * math.pi:
        raise RunCheckError(
            "the spring deflection came within 10 % of pi, where it can no longer be told "
            "from its 2 pi images: use a stiffer spring (drive.spring_constant)"
        )


def _finish(
    plan: Plan, folder: RunFolder, prov: Provenance, plot: bool, resumed_from: int | None, start_step: int | None = None
) -> RunOutcome:
    """Check and store the trace (its time from ``start_step``, default where measuring starts),
    close the provenance, keep the newest restart file only."""
    scene = plan.scene
    first = plan.measure_start_step if start_step is None else start_step
    raw = read_trace(plan, folder.trace_text, start_step=first)
    _check_trace(plan, raw)
    attrs = {
        "moment_of_inertia": plan.inertia,
        "spring_constant": scene.drive.spring_constant,
        "drive_omega": scene.drive.omega,
        "sample_rate": scene.run.sample_rate,
        "plate_mass": scene.plate.mass,
        "inner_radius": scene.cell.inner_radius,
        "outer_radius": scene.cell.outer_radius,
        "scene_sha256": prov.scene_sha256,
    }
    trace_path = storage.write_trace(folder.trace_file, raw, attrs)
    wall = sum(inv.wall_time_s or 0.0 for inv in prov.invocations)
    steps = sum(inv.atom_steps or 0 for inv in prov.invocations)
    rate = steps / wall if wall > 0 else None
    finished = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    folder.write_provenance(replace(prov, finished=finished, wall_time_s=wall, atom_steps_per_s=rate))
    busy = engine_rate(prov.invocations, plan.scene.numerics.ranks)
    if busy and plan.has_grains:  # this machine's throughput, for the cost model
        record_run(plan.scene.numerics.ranks, busy)
    for _, path in folder.restart_files()[:-1]:
        path.unlink()  # the newest is kept, the rest only cost disk
    if plot:
        from couette_dem.presentation.trace_figures import plot_trace

        plot_trace(storage.read_trace(trace_path), folder.trace_plot)
    peaks = [inv.peak_rss_mb for inv in prov.invocations if inv.peak_rss_mb is not None]
    return RunOutcome(folder.path, trace_path, wall, steps, resumed_from, max(peaks) if peaks else None)


def engine_rate(invocations: Sequence[Invocation], ranks: int) -> float | None:
    """Atom-steps per second the engine gives on ``ranks`` ranks when the machine is its own.

    Each invocation counts its compute over its ranks (:meth:`Invocation.core_seconds`): its CPU
    time where it recorded one, since time its engines waited for other work on the machine is
    not theirs; its wall time where it did not. None when no time was recorded.
    """
    seconds = sum(inv.core_seconds(ranks) / (inv.ranks or ranks) for inv in invocations)
    steps = sum(inv.atom_steps or 0 for inv in invocations)
    return steps / seconds if seconds > 0 else None
