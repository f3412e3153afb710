"""Predicted wall time of a scene: atom-steps over this machine's measured throughput.

wall = atoms x steps / rate(ranks), with rate the engine's atom-steps per second measured on this
machine (:mod:`couette_dem.engine.resources`: every finished run records its own, as does
``couette-dem bench speed-error``), else another machine's defaults: the prediction is then
**uncalibrated** and comes with a range, a factor :data:`UNCALIBRATED_FACTOR` either way. The bed's
stages are predicted at their longest (settling stops early once the bed is still); a prepared
bed already in the store costs nothing. A rank count not measured is predicted from the nearest
measured one, slowed by the growth of the busiest rank's load, halo included
(:mod:`couette_dem.engine.decomposition`). Core-hours are the wall time times the scene's ranks,
with and without its still base (:func:`predict`); the engine's resident memory is estimated
from its atoms and neighbour pairs (:func:`memory`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from couette_dem.beds.store import bed_status
from couette_dem.common import settings
from couette_dem.common.errors import ConfigError
from couette_dem.engine.decomposition import decomposition
from couette_dem.engine.resources import (
    CALIBRATION_FILE,
    DEFAULT_RATES,
    MEMORY_BASE_MB,
    MEMORY_PER_ATOM_KB,
    MEMORY_PER_PAIR_KB,
    PAIRS_PER_MOVING_GRAIN,
    UNCALIBRATED,
    cache_folder,
    check_disk,
    disk,
    load_rates,
    memory,
    nearest_measured,
    rate_for,
    record_run,
    save_rates,
)

if TYPE_CHECKING:
    from couette_dem.scene.plan import Plan

__all__ = [
    "CALIBRATION_FILE",
    "DEFAULT_RATES",
    "MEMORY_BASE_MB",
    "MEMORY_PER_ATOM_KB",
    "MEMORY_PER_PAIR_KB",
    "PAIRS_PER_MOVING_GRAIN",
    "UNCALIBRATED",
    "UNCALIBRATED_FACTOR",
    "cache_folder",
    "check_report",
    "disk",
    "load_rates",
    "memory",
    "predict",
    "rate_for",
    "record_run",
    "save_rates",
]

#: an uncalibrated prediction's range: the engine's throughput differs this much between
#: machines (the defaults, 1.14e7 atom-steps/s on 2 ranks, against 3.6e6 measured on a slower
#: 2-core machine: 3.2x)
UNCALIBRATED_FACTOR = 4.0


def predict(plan: Plan, rates: dict[int, float] | None = None, *, bed_ready: bool = False) -> dict:
    """Predicted wall times (s): ``bed`` (fill, settle, lay, pre-shear at their longest; 0 when
    ``bed_ready``: the bed is in the store or shipped with the package),
    ``measure`` (spin-up and measuring; a still base's expected grains cost nothing), ``total``,
    the same without the still base (``measure_unfrozen``, ``total_unfrozen``), the core-hours of
    ``total`` and ``total_unfrozen`` on the scene's ranks (``core_hours``,
    ``core_hours_unfrozen``), with the ``rate`` used and its ``source``; uncalibrated, also
    ``total_low`` and ``total_high`` (s), a factor :data:`UNCALIBRATED_FACTOR` either way."""
    source = "given"
    if rates is None:
        rates, source = load_rates()
    ranks = plan.scene.numerics.ranks
    rate = rate_for(ranks, rates)
    if ranks not in rates:
        # an extrapolated rate is of the measured split; the busiest rank, halo included, sets the pace
        rate *= decomposition(plan, nearest_measured(ranks, rates))["load"] / decomposition(plan)["load"]
    steps = plan.steps
    prepare = plan.has_grains and not bed_ready
    bed = plan.n_atoms * (steps["settle"] + steps["lay"] + steps["preshear"]) / rate if prepare else 0.0
    # a still base's grains are counted as free: not integrated, their pairs left out of the list
    # (measured: 27-43 % of the unfrozen run's time with 38 % of the atoms moving, README)
    measure = (plan.n_atoms - plan.n_frozen_grains) * plan.measure_run_steps / rate
    unfrozen = plan.n_atoms * plan.measure_run_steps / rate
    return {
        "bed": bed,
        "measure": measure,
        "total": bed + measure,
        "measure_unfrozen": unfrozen,
        "total_unfrozen": bed + unfrozen,
        "core_hours": (bed + measure) * ranks / 3600,
        "core_hours_unfrozen": (bed + unfrozen) * ranks / 3600,
        "rate": rate,
        "source": source,
        **(
            {"total_low": (bed + measure) / UNCALIBRATED_FACTOR, "total_high": (bed + measure) * UNCALIBRATED_FACTOR}
            if source == UNCALIBRATED
            else {}
        ),
    }


#: what ``check`` says of where the bed comes from
BED_STATUS = {
    "store": "prepared already (in the bed store): no preparation",
    "shipped": "shipped with the package for this engine build: no preparation",
    "prepare": "to be prepared (fill, settle, lay, pre-shear), then kept in the bed store",
    "none": "no grains: no bed",
}


def check_report(scene: str | Path | Plan | None) -> dict:
    """What ``couette-dem check`` shows: the plan of the scene file ``scene``, or ``scene``
    itself when it is a plan (:func:`couette_dem.scene.plan.make_plan`) (its summary; as
    ``predicted_*``, the neighbour pairs and engine memory (MB) of :func:`memory`, the disk of
    its outputs (MB, :func:`disk`) and the wall times (s) and core-hours of :func:`predict`,
    with and without the still base, and their range when uncalibrated; and for a bed
    the effective samples and simulated time a shape decision needs) and, under ``settings``, the machine's
    settings (:func:`couette_dem.common.settings.current`). Without a scene, the settings only.

    Raises
    ------
    ConfigError
        When the scene is invalid.
    """
    report: dict = {}
    if scene is not None:
        from couette_dem.scene import config
        from couette_dem.scene.plan import Plan, make_plan

        plan = scene if isinstance(scene, Plan) else make_plan(config.load_scene(scene))
        report = plan.summary()
        bed = bed_status(plan) if plan.has_grains else "none"
        cost, mem, room = predict(plan, bed_ready=bed in ("store", "shipped")), memory(plan), disk(plan)
        split = decomposition(plan)
        report.update(
            mpi_grid=" x ".join(str(n) for n in split["grid"]),
            mpi_imbalance=split["imbalance"],
            mpi_engine_grid_imbalance=split["engine_imbalance"],
            atoms_per_rank=split["atoms_per_rank"],
            predicted_neighbor_pairs=mem["pairs"],
            predicted_neighbor_pairs_unfrozen=mem["pairs_unfrozen"],
            predicted_memory_per_rank=mem["per_rank"],
            predicted_memory_total=mem["total"],
            predicted_memory_total_unfrozen=mem["total_unfrozen"],
            bed=BED_STATUS[bed],
            predicted_bed_wall_time=cost["bed"],
            predicted_measure_wall_time=cost["measure"],
            predicted_wall_time=cost["total"],
            predicted_core_hours=cost["core_hours"],
            predicted_measure_wall_time_unfrozen=cost["measure_unfrozen"],
            predicted_wall_time_unfrozen=cost["total_unfrozen"],
            predicted_core_hours_unfrozen=cost["core_hours_unfrozen"],
            predicted_atom_steps_per_s=cost["rate"],
            cost_model=cost["source"],
            predicted_disk=room["peak"] / 1e6,
            predicted_disk_final=room["final"] / 1e6,
        )
        try:
            check_disk(plan, Path.cwd())
            report["outputs_fit"] = "yes, on the disk of the current folder"
        except ConfigError as err:
            report["outputs_fit"] = f"no: {err}"
        if "total_low" in cost:
            report.update(predicted_wall_time_low=cost["total_low"], predicted_wall_time_high=cost["total_high"])
        if plan.has_grains:
            from couette_dem.stats.shape_rule import decision_time

            need = decision_time(plan.spring_period)
            report.update(shape_decision_effective_samples=need["effective_samples"], shape_decision_time=need["time"])
    report["settings"] = settings.current().to_dict()
    return report
