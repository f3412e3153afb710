"""Preparing a bed: a settled, laid and (optionally) pre-sheared cell, made once and reused.

:func:`ensure_bed` returns the bed of a plan's key from the bed store
(:mod:`couette_dem.beds.store`), preparing it first if the store lacks it, so that the runs and
sweep points of one cell fill, settle and pre-shear once.

Preparation, in engine invocations:

1. *fill*: the poured grains settle under gravity with the plate held above, until their rms
   speed falls below ``prepare.settle_speed`` (checked every twentieth of ``run.settle_time``,
   which is the longest it may take); then the plate is lowered to ``plate.gap`` above the top
   layer's mean surface (above the highest grain) and sinks onto the bed at a terminal speed
   held by a drag, motor at rest, until it has landed (at most ``run.lay_time``);
2. *pre-shear* (``prepare.preshear_time`` > 0): chunks of ``prepare.chunk_time``, the motor at
   ``prepare.omega`` through ``prepare.spring_constant``, each from the previous chunk's state,
   until the last two chunks are shown to agree: their mean |torque| within ``prepare.tolerance``
   and their mean plate heights within 1 % of a grain, each difference plus its one-sided 95 %
   bound inside its tolerance (:func:`couette_dem.analysis.torque.stationarity.is_stationary`, an equivalence
   test: a small real drift passes, a window too noisy to tell is not steady yet), or the
   longest pre-shear is reached (a warning says which test held it back, and why).
"""

from __future__ import annotations

import json
import math
import shutil
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from couette_dem.analysis.torque import stationarity
from couette_dem.beds.store import (
    SHIPPED_FILES,
    CorruptBedError,
    bed_inputs,
    bed_key,
    default_store,
    load_bed,
    restart_record,
    shipped_bed,
)
from couette_dem.common import locks
from couette_dem.common.errors import RunCheckError
from couette_dem.common.files import (
    BED_JSON,
    BED_RESTART,
    PRESHEAR_TRACE,
    bed_corrupt,
    bed_lock,
    preshear_restart,
)
from couette_dem.common.version import __version__
from couette_dem.engine.job import EngineJob, read_trace
from couette_dem.engine.runner import EngineProfile
from couette_dem.engine.state import Bed
from couette_dem.scene.plan import Plan

#: the two last pre-shear chunks' mean plate heights may differ by this fraction of a grain
HEIGHT_TOLERANCE = 0.01


def ensure_bed(
    plan: Plan, *, store: str | Path | None = None, profile: EngineProfile | None = None, progress: bool = True
) -> Bed:
    """The prepared bed of ``plan``: from the store if it is there, else prepared now and kept.

    Concurrent callers (sweep points, runs of other sweeps) wait for each other on the lock
    ``KEY.lock`` of the store, saying so on stderr, so a bed is made once and the others reuse
    it. A corrupt bed (:class:`couette_dem.beds.store.CorruptBedError`) is never used: it is
    moved aside to ``KEY.corrupt``, with a warning, and prepared afresh.

    Returns
    -------
    Bed
        Its ``report`` holds ``settle`` (grain count, rms speed, steps taken, bed top, top-layer
        height, the drop of the plate), ``lay`` (plate height) and ``preshear`` (chunks run,
        whether the bed reached a steady state, the last drifts of torque and plate height).
    """
    if not plan.has_grains:
        raise ValueError("a scene without grains has no bed")
    store = Path(store) if store is not None else default_store()
    store.mkdir(parents=True, exist_ok=True)
    key = bed_key(plan)
    folder = store / key

    def waiting(who: str) -> None:
        print(f"waiting for the bed {key} that {who} is preparing (lock {lock})", file=sys.stderr)

    lock = store / bed_lock(key)
    with locks.hold(lock, wait=True, waiting=waiting):
        bed = _kept_bed(folder)
        if bed is not None:
            return bed
        work = store / f"{key}.partial"
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir()
        profile = profile or EngineProfile()
        engine_version = profile.version()
        shipped, why_not = shipped_bed(key, engine_version)
        if shipped is not None:
            return _keep(_from_shipped(shipped, work), work, folder)
        if why_not:
            warnings.warn(why_not, stacklevel=2)
        report = {"settle": _fill(plan, work, profile, progress)}
        report["lay"], state = report["settle"].pop("lay"), report["settle"].pop("state")
        report["preshear"], state = _preshear(plan, work, profile, progress, state)
        meta = {
            "key": key,
            "couette_dem_version": __version__,
            "engine_version": engine_version,
            "origin": "prepared",
            "inputs": bed_inputs(plan),
            "step": state["step"],
            "plate_angle": state["plate_angle"],
            "report": report,
        }
        return _keep(meta, work, folder)


def set_aside(folder: Path, why: str) -> Path:
    """Move the corrupt bed ``folder`` to ``KEY.corrupt`` beside it (replacing an older one),
    with a warning that says why and that it is prepared afresh; returns where it went."""
    aside = folder.with_name(bed_corrupt(folder.name))
    shutil.rmtree(aside, ignore_errors=True)
    folder.rename(aside)
    warnings.warn(f"the prepared bed {folder.name} is corrupt ({why}): moved to {aside}, prepared afresh", stacklevel=3)
    return aside


def _kept_bed(folder: Path) -> Bed | None:
    """The bed in ``folder`` if it is complete and sound; a corrupt one is set aside (None)."""
    try:
        return load_bed(folder)
    except CorruptBedError as err:
        set_aside(folder, str(err))
        return None


def _from_shipped(shipped: Path, work: Path) -> dict:
    """Copy the shipped bed's files into ``work``; its metadata, marked shipped."""
    for name in SHIPPED_FILES:
        shutil.copyfile(shipped / name, work / name)
    meta = json.loads((shipped / BED_JSON).read_text())
    meta["origin"] = "shipped"
    return meta


def _keep(meta: dict, work: Path, folder: Path) -> Bed:
    """Write ``meta`` (with the restart file's size and SHA-256) into ``work`` and make it the
    store's ``folder``."""
    meta = {**meta, **restart_record(work)}
    (work / BED_JSON).write_text(json.dumps(meta, indent=2, default=float) + "\n")
    shutil.rmtree(folder, ignore_errors=True)
    work.rename(folder)
    bed = load_bed(folder)
    assert bed is not None, f"the bed just kept in {folder} cannot be read back"
    return bed


def _fill(plan: Plan, work: Path, profile: EngineProfile, progress: bool) -> dict:
    """Fill, settle and lay (one invocation); the settle report with the lay and end state."""
    result = EngineJob.fill(plan).run(work, profile, progress=progress)
    markers = result.markers
    settled = check_fill(markers, plan)
    state = markers["COUETTE_BED"]
    laid = markers.get("COUETTE_LAID", {})
    landed = abs(laid.get("plate_vz", math.inf)) < plan.landed_speed
    if not landed:
        warnings.warn(
            f"the plate had not landed at the end of the longest lay (vertical speed "
            f"{laid.get('plate_vz')} m/s): consider a longer run.lay_time",
            stacklevel=3,
        )
    settled.update(
        lay={
            "plate_z": laid.get("plate_z"),
            "plate_vz": laid.get("plate_vz"),
            "landed": landed,
            "steps": int(laid.get("step", 0) - settled["step"]),
            "terminal_speed": plan.lay_speed,
        },
        state=state,
        wall_time_s=result.wall_time,
        cpu_time_s=result.launch.cpu_time_s,
        monitor=result.monitor,
    )
    return settled


def check_fill(markers: dict, plan: Plan) -> dict:
    """The settle report, after checking that the bed holds every grain inserted, inside the
    channel; RunCheckError otherwise. A bed still moving at the longest settle is reported
    (``settled`` false) with a warning."""
    settled = markers.get("COUETTE_SETTLED")
    if settled is None or "COUETTE_BED" not in markers:
        raise RunCheckError("the bed's preparation did not report its grains (the engine stopped early)")
    if int(settled["n_grains"]) != plan.n_grains:
        raise RunCheckError(
            f"{int(settled['n_grains'])} grains are in the cell after settling, {plan.n_grains} were inserted"
        )
    g, c = plan.scene.grains, plan.scene.cell
    # a grain centre may come closer to a wall than its radius only by its (small) overlap
    slack = 0.25 * g.diameter
    if (
        settled["r_min"] < c.inner_radius + 0.5 * g.diameter - slack
        or settled["r_max"] > c.outer_radius - 0.5 * g.diameter + slack
    ):
        raise RunCheckError(
            f"grains left the channel while settling (centres from {settled['r_min']:.5g} m to "
            f"{settled['r_max']:.5g} m from the axis; the walls are at {c.inner_radius:g} and "
            f"{c.outer_radius:g} m)"
        )
    report = dict(settled)
    report["n_grains"] = int(settled["n_grains"])
    report["steps"] = int(settled["step"])
    report["time"] = settled["step"] * plan.timestep
    report["threshold"] = plan.settle_speed
    report["settled"] = bool(settled["rms_speed"] < plan.settle_speed)
    if not report["settled"]:
        warnings.warn(
            f"the bed was still moving after the longest settle (rms grain speed "
            f"{settled['rms_speed']:.3g} m/s, threshold {plan.settle_speed:.3g} m/s): consider a "
            "longer run.settle_time",
            stacklevel=3,
        )
    return report


def _preshear(plan: Plan, work: Path, profile: EngineProfile, progress: bool, state: dict) -> tuple[dict, dict]:
    """Pre-shear chunk by chunk until steady (or the longest pre-shear); the report and end state."""
    chunks = plan.preshear_chunks
    report: dict[str, Any] = {
        "chunks": 0,
        "time": 0.0,
        "steady": None,
        "torque_drift": None,
        "height_drift": None,
        "wall_time_s": 0.0,
        "cpu_time_s": 0.0,
    }
    if chunks == 0:
        return report, state
    n = plan.preshear_chunk
    tolerance = plan.scene.prepare.tolerance
    for k in range(chunks):
        previous = work / preshear_restart(k)
        (work / BED_RESTART).rename(previous)
        job = EngineJob.preshear(plan, k, chunks, previous.name, state)
        result = job.run(work, profile, progress=progress)
        state = result.markers["COUETTE_BED"]
        previous.unlink()
        report["chunks"] = k + 1
        report["time"] = (k + 1) * n * plan.timestep
        report["wall_time_s"] += result.wall_time
        cpu = result.launch.cpu_time_s
        report["cpu_time_s"] = None if cpu is None or report["cpu_time_s"] is None else report["cpu_time_s"] + cpu
        report["max_overlap"] = max(report.get("max_overlap", 0.0), result.monitor.get("max_overlap", 0.0))
        if k >= 1:
            steady = _steady(work / PRESHEAR_TRACE, plan, 2 * n // plan.sample_every, tolerance)
            report.update(steady)
            if steady["steady"]:
                break
    if report["steady"] is False:
        warnings.warn(_not_steady_message(report), stacklevel=3)
    return report, state


def _steady(trace_file: Path, plan: Plan, window: int, tolerance: float) -> dict:
    """The drift test on the last two pre-shear chunks: mean |torque| (relative drift) and
    mean plate height (m); ``steady`` when both are shown flat within their tolerances."""
    raw = read_trace(plan, trace_file, spring_constant=plan.preshear_spring_constant)
    torque = np.abs(raw["contact_torque"][-window:])
    height = raw["plate_height"][-window:]
    t = stationarity.is_stationary(torque, rtol=tolerance)
    h = stationarity.is_stationary(height, atol=HEIGHT_TOLERANCE * plan.scene.grains.diameter)
    return {
        "steady": bool(t["stationary"] and h["stationary"]),
        "torque_drift": t["relative_drift"],
        "height_drift": h["drift"],
        "torque_verdict": t["verdict"],
        "height_verdict": h["verdict"],
        "torque_test": t,
        "height_test": h,
    }


def _not_steady_message(report: dict) -> str:
    """Why the longest pre-shear ended with a bed not shown steady, and what would help."""
    parts = []
    for name, unit in (("torque", ""), ("height", " m")):
        test = report[f"{name}_test"]
        if test["stationary"]:
            continue
        scale = abs(test["mean"]) if name == "torque" and test["mean"] else 1.0
        why = (
            "drifting beyond the tolerance: consider a longer prepare.preshear_time"
            if test["verdict"] == "drifting"
            else "undecided, drift +- z se straddles the tolerance: consider a longer prepare.chunk_time "
            "(a tighter bound) or prepare.preshear_time"
        )
        parts.append(
            f"{'mean |torque|' if name == 'torque' else 'plate height'} drift "
            f"{test['drift'] / scale:.3g}{unit}, bound |drift| + {test['z']:.3g} se = "
            f"{test['bound'] / scale:.3g}{unit}, tolerance {test['tolerance'] / scale:.3g}{unit}"
            f"{' (relative)' if name == 'torque' else ''}, {why}"
        )
    return (
        f"the bed was not shown steady after the longest pre-shear ({report['chunks']} chunks, "
        f"{report['time']:.3g} s): " + "; ".join(parts)
    )
