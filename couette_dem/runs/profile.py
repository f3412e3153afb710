"""The bed profile of a run folder: :func:`couette_dem.analysis.bed.profile.bed_profile` of its
particle snapshots, with the scene's geometry and the trace's torque (``couette-dem profile``)."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from couette_dem.analysis.bed import accumulator, profile
from couette_dem.common.errors import InputDataError
from couette_dem.runs.folder import RunFolder

if TYPE_CHECKING:  # annotations only: the compiled dump reader is loaded when a run is read
    from couette_dem.engine.dumps import Snapshot

#: distance of the bulk from floor, plate and walls, grain diameters, when a caller does not say
BULK_MARGIN = 2.0


def run_profile(
    run_dir: str | Path,
    *,
    bin_width_d: float = accumulator.BIN_WIDTH,
    bulk_margin: float = BULK_MARGIN,
    skip: int = 0,
    trace_skip: float = 0.0,
    hook: Callable[[Snapshot], object] | None = None,
) -> dict:
    """:func:`couette_dem.analysis.bed.profile.bed_profile` of a run folder: its particle
    snapshots (:attr:`RunFolder.particles`), ``scene.toml`` (radii, grain diameter and density,
    plate mass) and ``trace.h5`` (contact torque for mu_eff after ``trace_skip`` seconds, drive
    omega0, plate mass). A snapshot cut short at the end of the dump (a run still going, or
    killed) is left out, and ``truncated_tail`` says so.

    Parameters
    ----------
    run_dir : str or Path
    bin_width_d : float
        Bin height, grain diameters (default 1/4).
    bulk_margin : float
        Grain diameters.
    skip : int
        Snapshots left out at the start.
    trace_skip : float
        Seconds of the trace left out at the start (for mu_eff).
    hook : callable, optional
        Called with each snapshot used.

    Returns
    -------
    dict
        As :func:`couette_dem.analysis.bed.profile.bed_profile`, plus ``run_dir``, ``particle_file``,
        ``trace_skip_s``, ``truncated_tail`` (bool), ``grains_above_plate`` (per snapshot used:
        free grains whose centre lies above the plate beads' mean height, i.e. that got through
        or round the glued layer; 0 in a sound cell).

    Raises
    ------
    ReadError
        Without particle snapshots, scene copy or trace.
    InputDataError
        Naming the dump when its snapshots cannot be used.
    """
    from couette_dem.engine import dumps  # compiled reader: loaded only when needed

    run = RunFolder(run_dir)
    path = run.particle_dump()
    scene = run.scene()
    trace = run.trace()
    keep = trace["time"] >= trace["time"][0] + trace_skip
    if not keep.any():
        raise InputDataError(f"{run_dir}: trace_skip = {trace_skip} s leaves no trace samples")
    mass = float(trace.attrs.get("plate_mass", scene.plate.mass))
    diameter = scene.grains.diameter
    above: list[int] = []

    def watch(snap: Snapshot) -> None:  # grains that got over the plate (through or round it)
        cols = accumulator.snapshot_columns(snap)
        kind = np.rint(cols["type"]).astype(int)
        if np.any(kind == 1):
            above.append(int(np.count_nonzero((kind == 2) & (cols["z"] > cols["z"][kind == 1].mean()))))
        if hook is not None:
            hook(snap)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", dumps.TruncatedTailWarning)
        snaps = run.particle_snapshots(allow_truncated_tail=True)
        try:
            out = profile.bed_profile(
                snaps,
                inner_radius=scene.cell.inner_radius,
                outer_radius=scene.cell.outer_radius,
                diameter=diameter,
                density=scene.grains.density,
                plate_mass=mass,
                contact_torque=trace["contact_torque"][keep],
                drive_omega=float(trace.attrs["drive_omega"]),
                bin_width=bin_width_d * diameter,
                bulk_margin=bulk_margin,
                skip=skip,
                hook=watch,
            )
        except InputDataError as err:
            raise InputDataError(f"{path}: {err}") from err
    truncated = any(issubclass(w.category, dumps.TruncatedTailWarning) for w in caught)
    out.update(
        run_dir=str(run_dir),
        particle_file=str(path),
        trace_skip_s=float(trace_skip),
        truncated_tail=truncated,
        grains_above_plate=above,
    )
    return out


def profile_report(
    run_dir: str | Path,
    *,
    bin_width_d: float = accumulator.BIN_WIDTH,
    bulk_margin: float = BULK_MARGIN,
    skip: int = 0,
    trace_skip: float = 0.0,
    vtk: str | Path | None = None,
    plot: str | Path | None = None,
) -> dict:
    """What ``couette-dem profile`` gives: :func:`run_profile`, each snapshot used as a VTK point
    cloud in the folder ``vtk`` (``particles_<step>.vtu`` and ``particles.pvd``; result key
    ``vtk``, the collection), and velocity and packing fraction against height drawn to the PNG
    ``plot`` (result key ``plot``)."""
    series = None
    if vtk:
        from couette_dem.presentation.vtk import SnapshotSeries

        series = SnapshotSeries(vtk)
    result = run_profile(
        run_dir, bin_width_d=bin_width_d, bulk_margin=bulk_margin, skip=skip, trace_skip=trace_skip, hook=series
    )
    if series is not None:
        result["vtk"] = str(series.close())
    if plot:
        from couette_dem.presentation.profile_figures import plot_profile

        plot_profile(result, plot, diameter=result["diameter"], title=f"bed profile, {run_dir}")
        result["plot"] = str(plot)
    return result
