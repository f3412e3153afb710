"""What ``couette-dem check`` shows of a scene: its plan (:meth:`couette_dem.scene.plan.Plan.summary`),
where its bed comes from, its MPI split, its predicted memory, disk, wall time and core-hours (the
cost model of :mod:`couette_dem.engine.resources`: atom-steps over this machine's measured
throughput, uncalibrated with a range until a run has measured it), the simulated time a shape
decision needs, and the machine's settings. The sweep's counterpart is
:mod:`couette_dem.studies.sweep_plan`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from couette_dem.beds.store import bed_status
from couette_dem.common import settings
from couette_dem.common.errors import ConfigError
from couette_dem.engine.decomposition import decomposition
from couette_dem.engine.resources import check_disk, disk, memory, predict

if TYPE_CHECKING:
    from couette_dem.scene.plan import Plan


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
    ``predicted_*``, the neighbour pairs and engine memory (MB) of
    :func:`~couette_dem.engine.resources.memory`, the disk of its outputs (MB,
    :func:`~couette_dem.engine.resources.disk`) and the wall times (s) and core-hours of
    :func:`~couette_dem.engine.resources.predict`, with and without the still base, and their
    range when uncalibrated; and for a bed the effective samples and simulated time a shape
    decision needs) and, under ``settings``, the machine's settings
    (:func:`couette_dem.common.settings.current`). Without a scene, the settings only.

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
