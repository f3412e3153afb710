"""The contact forces of a run folder (``couette-dem contacts``): its contact snapshots read with
the cell's geometry and the trace (:func:`load_contact_run`), analysed for the whole bed and the
sheared band (:func:`contacts_report`; the band from the particle snapshots when the folder has
them, :func:`measured_shear_band`), against the fiber bundle model's loads."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from couette_dem.analysis import storage
from couette_dem.analysis.contacts import pairs as contacts
from couette_dem.analysis.contacts import statistics as contact_stats
from couette_dem.common.errors import InputDataError, ReadError
from couette_dem.common.files import CONTACTS_FILE
from couette_dem.runs.analyses import BOOTSTRAP
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.record import RunRecord

#: the plan's numbers the analysis needs from the run's record (:class:`couette_dem.runs.record.PlanNumbers`)
NEEDED_NUMBERS = ("timestep", "measure_start_step", "sample_every_steps", "n_plate", "n_floor", "n_grains")


@dataclass(frozen=True)
class RfbmComparison:
    """The random-load-sharing fiber bundles whose loads before rupture the contacts are compared
    with (:func:`couette_dem.analysis.contacts.statistics.rfbm_loads`).

    Attributes
    ----------
    fibers : int
        Fibers per bundle.
    bundles : int
        Bundles whose loads before rupture are pooled.
    thresholds : str
        Their threshold distribution, as ``couette-dem fbm --thresholds`` takes it (thresholds
        in units of their scale, loads relative to the mean).
    seed : int
        Seed of the bundles' thresholds.
    """

    fibers: int = 100
    bundles: int = 2000
    thresholds: str = "exponential:scale=1"
    seed: int = 2003


#: the comparison ``contacts`` makes unless told otherwise
DEFAULT_RFBM = RfbmComparison()


def _record(run: RunFolder) -> RunRecord:
    record = run.record()
    for name in NEEDED_NUMBERS:
        if getattr(record.plan, name) is None:
            raise InputDataError(f"{run.provenance_file}: lacks the plan's {name}")
    return record


def _snapshots(snaps: Iterator[Any], convert: Callable[[Any], Any]) -> tuple[list, list[str]]:
    from couette_dem.engine import dumps

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", dumps.TruncatedTailWarning)
        items = [convert(s) for s in snaps]
    notes = [str(w.message) for w in caught if issubclass(w.category, dumps.TruncatedTailWarning)]
    return items, notes


def load_contact_run(run_dir: str | Path, *, allow_truncated_tail: bool = False) -> dict:
    """Everything :func:`couette_dem.analysis.contacts.statistics.analyze` needs from a run folder.

    Returns
    -------
    dict
        ``pairs``, ``walls`` (or None), ``geometry``, ``trace`` {step, contact_torque (N m),
        plate_height (m)}, ``record`` (:class:`couette_dem.runs.record.RunRecord`), ``notes`` (truncated tails dropped).

    Raises
    ------
    ReadError, InputDataError
        Naming the missing or unusable file.
    """
    run = RunFolder(run_dir)
    if not run.path.is_dir():
        raise ReadError(f"no run folder at {run.path}")
    dump = run.contacts_dump
    snaps = run.contact_snapshots(allow_truncated_tail=allow_truncated_tail)
    record = _record(run)
    scene, numbers = record.scene, record.plan
    trace = run.trace()
    pairs, notes = _snapshots(snaps, contacts.pair_contacts)
    if not pairs:
        raise InputDataError(f"{dump}: no snapshots")
    walls = None
    if run.wall_contacts_dump.is_file():
        more_snaps = run.contact_snapshots(walls=True, allow_truncated_tail=allow_truncated_tail)
        walls, more = _snapshots(more_snaps, contacts.wall_contacts)
        notes += more
        by_step = {w.step: w for w in walls}
        missing = [p.step for p in pairs if p.step not in by_step]
        if missing:
            raise InputDataError(f"{run.wall_contacts_dump}: no snapshot of steps {missing[:5]} (which {dump} has)")
        walls = [by_step[p.step] for p in pairs]
    assert numbers.measure_start_step is not None and numbers.timestep is not None  # checked by _record
    steps = numbers.measure_start_step + np.rint(np.asarray(trace["time"]) / numbers.timestep).astype(np.int64)
    geometry = contact_stats.CellGeometry(
        inner_radius=scene.cell.inner_radius,
        outer_radius=scene.cell.outer_radius,
        grain_diameter=scene.grains.diameter,
        plate_bead_diameter=scene.plate.bead_diameter,
        plate_mass=scene.plate.mass,
        n_plate=int(numbers.n_plate or 0),
        n_floor=int(numbers.n_floor or 0),
        n_grains=int(numbers.n_grains or 0),
        grain_density=scene.grains.density,
    )
    return {
        "pairs": pairs,
        "walls": walls,
        "geometry": geometry,
        "record": record,
        "notes": notes,
        "trace": {"step": steps, "contact_torque": trace["contact_torque"], "plate_height": trace["plate_height"]},
    }


def measured_shear_band(run_dir: str | Path) -> dict | None:
    """The shear band of a run folder's particle snapshots, or None when it has none.

    Returns
    -------
    dict or None
        The profile's ``shear_band`` (:func:`couette_dem.runs.profile.run_profile`: ``z10``,
        ``z50``, ``z90`` in m from the floor plane, ``center`` and ``width`` in grain
        diameters, ...) with ``particle_file`` and ``n_snapshots``; None without particle
        snapshots.
    """
    from couette_dem.runs.profile import run_profile

    if not RunFolder(run_dir).particles.is_file():
        return None
    try:
        prof = run_profile(run_dir)
    except InputDataError as err:
        raise InputDataError(
            f"{err} (the band under the plate comes from the particle snapshots; give --band M to use a fixed one)"
        ) from err
    return {**prof["shear_band"], "particle_file": prof["particle_file"], "n_snapshots": prof["n_snapshots"]}


def contacts_report(
    run_dir: str | Path,
    *,
    band: float | None = None,
    bootstrap: int = BOOTSTRAP,
    seed: int = 0,
    rfbm: RfbmComparison | None = DEFAULT_RFBM,
    allow_truncated_tail: bool = False,
    plot: str | Path | None = None,
    network: str | Path | None = None,
    vtk: str | Path | None = None,
) -> dict:
    """What ``couette-dem contacts`` gives: the contact-force statistics of a run folder, its
    snapshots written to ``contacts.h5`` and the figures asked for.

    Parameters
    ----------
    run_dir : str or Path
    band : float, optional
        Thickness of the band under the plate's bead centres, m (default: the measured shear
        band, :func:`measured_shear_band`, else a fixed one).
    bootstrap, seed : int
        Resamples over snapshots for the tail-rate intervals (0: none) and their seed.
    rfbm : RfbmComparison or None
        The fiber bundles compared with (None: no comparison).
    allow_truncated_tail : bool
        Drop a last snapshot cut short instead of stopping.
    plot, network, vtk : str or Path, optional
        PNG of the force distributions, PNG of the last snapshot's force network, and its
        contacts as VTK polydata.

    Returns
    -------
    dict
        :func:`couette_dem.analysis.contacts.statistics.analyze`'s result (without its series),
        with ``contacts_h5``, ``notes`` and, when drawn, ``plot``.
    """
    run = RunFolder(run_dir)
    loaded = load_contact_run(run.path, allow_truncated_tail=allow_truncated_tail)
    loads, compared = None, None
    if rfbm is not None:
        loads = contact_stats.rfbm_loads(rfbm.fibers, rfbm.bundles, rfbm.thresholds, rfbm.seed)
        compared = {
            "loads": loads,
            "n_fibers": rfbm.fibers,
            "n_bundles": rfbm.bundles,
            "thresholds": rfbm.thresholds,
            "seed": rfbm.seed,
        }
    shear_band = measured_shear_band(run.path) if band is None else None
    result = contact_stats.analyze(
        loaded["pairs"],
        loaded["geometry"],
        walls=loaded["walls"],
        trace=loaded["trace"],
        band=band,
        shear_band=shear_band,
        rfbm=compared,
        bootstrap=bootstrap,
        seed=seed,
    )
    if shear_band is not None:
        result["band"]["profile"] = shear_band
    series = result.pop("_series")
    meta = {
        "source": CONTACTS_FILE,
        "timestep_s": loaded["record"].plan.timestep,
        "n_plate": loaded["geometry"].n_plate,
    }
    storage.write_contacts(run.contacts_h5, loaded["pairs"], loaded["walls"] or [], meta)
    result["contacts_h5"] = str(run.contacts_h5)
    result["notes"] = loaded["notes"]
    _figures(result, series, loaded["pairs"], loads, run, plot, network, vtk)
    return result


def _figures(
    result: dict,
    series: dict,
    pairs: list[contacts.PairContacts],
    loads: np.ndarray | None,
    run: RunFolder,
    plot: str | Path | None,
    network: str | Path | None,
    vtk: str | Path | None,
) -> None:
    """The figures ``contacts_report`` was asked for."""
    from couette_dem.presentation import contact_figures

    if plot:
        contact_figures.plot_contact_forces(
            series["x_bed"], series["x_band"], loads, result, plot, title=f"contact forces, {run.path}"
        )
        result["plot"] = str(plot)
    if network or vtk:
        last = pairs[-1]
        contact_figures.plot_force_network(last, network, vtk_path=vtk, title=f"normal forces, step {last.step}")
