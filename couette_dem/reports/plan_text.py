"""Text reports of ``check`` and ``run``: a scene's plan with its predicted cost, the machine's
settings, the outcome of a run."""

from __future__ import annotations

from couette_dem.common.settings import VARIABLES
from couette_dem.reports.text import Row, fmt
from couette_dem.scene.plan import SUMMARY_UNITS

#: unit of each key the cost model adds to ``check`` (:func:`couette_dem.bench.cost_model.check_report`)
COST_UNITS = {
    "predicted_memory_per_rank": "MB",
    "predicted_memory_total": "MB",
    "predicted_memory_total_unfrozen": "MB",
    "predicted_core_hours": "core-h",
    "predicted_measure_wall_time_unfrozen": "s",
    "predicted_wall_time_unfrozen": "s",
    "predicted_core_hours_unfrozen": "core-h",
    "predicted_disk": "MB",
    "predicted_disk_final": "MB",
    "predicted_wall_time_low": "s",
    "predicted_wall_time_high": "s",
}


def plan_rows(summary: dict) -> list[Row]:
    """One row per entry of a plan's summary (:meth:`couette_dem.scene.plan.Plan.summary`, the
    predicted memory, wall times and core-hours), with its unit
    (:data:`couette_dem.scene.plan.SUMMARY_UNITS`, :data:`COST_UNITS`)."""
    units = {**SUMMARY_UNITS, **COST_UNITS}
    return [(key, f"{fmt(value)} {units.get(key, '')}".rstrip()) for key, value in summary.items()]


def settings_rows(settings: dict[str, str]) -> list[Row]:
    """One row per setting of the machine (:func:`couette_dem.common.settings.current`), with the
    environment variable that sets it."""
    return [(f"setting {name}", f"{value} (${VARIABLES.get(name, '?')})") for name, value in settings.items()]


def run_lines(outcome: dict) -> str:
    """The lines ``run`` prints of its outcome (``trace``, ``wall_time_s``, ``atom_steps_per_s``)."""
    lines = [f"trace: {outcome['trace']}"]
    if outcome["wall_time_s"]:
        lines.append(
            f"engine wall time {fmt(outcome['wall_time_s'])} s, {fmt(outcome['atom_steps_per_s'])} atom-steps/s"
        )
    return "\n".join(lines)
