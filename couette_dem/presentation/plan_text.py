"""Text reports of ``check`` and ``run``: a scene's plan with its predicted cost, the machine's
settings, the outcome of a run."""

from __future__ import annotations

from couette_dem.common.settings import VARIABLES
from couette_dem.presentation.text import Row, fmt, interval
from couette_dem.scene.plan import SUMMARY_UNITS

#: unit of each key the cost model adds to ``check`` (:func:`couette_dem.studies.scene_plan.check_report`)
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


#: the columns of ``sweep --plan``'s table: (heading, key of a point's or the total's figures)
SWEEP_PLAN_COLUMNS = (
    ("replicas", "replicas"),
    ("branches", "branches"),
    ("beds", "beds"),
    ("reused", "beds_reused"),
    ("shared", "beds_shared"),
    ("simulated s", "simulated_s"),
    ("core-h", "predicted_core_hours"),
    ("core-h range", "predicted_core_hours_range"),
    ("wall h", "wall_time_h"),
)


def _plan_table(rows: list[tuple[str, dict]]) -> list[str]:
    cells = [["point", *(h for h, _ in SWEEP_PLAN_COLUMNS)]]
    cells += [[name, *(fmt(fig.get(k)) for _, k in SWEEP_PLAN_COLUMNS)] for name, fig in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(cells[0]))]
    return [
        "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths))) for row in cells
    ]


def sweep_plan_text(plan: dict) -> str:
    """What ``couette-dem sweep SWEEP.toml --plan`` prints of a planned sweep
    (:meth:`couette_dem.studies.sweep_plan.SweepPlan.as_dict`): the allocation and the cost
    model, then a line per point and the total (an until-study's worst case, then its expected
    case), beds counted once (``shared``: charged to an earlier point; ``reused``: in the store)."""
    model, where, total = plan["cost_model"], plan["allocation"], plan["total"]
    rates = ", ".join(f"{fmt(v)} at {k} rank{'s' if k != '1' else ''}" for k, v in model["rates"].items())
    spread = model["range"]
    lines = [
        f"sweep {plan['sweep']}, planned (nothing runs) on {where['description']}: {where['slots']} replica(s) at once",
        f"cost model: {model['source']}; {rates} atom-steps/s; range x{fmt(spread['low'])} to x{fmt(spread['high'])}"
        f" ({spread['basis']})",
    ]
    until = "worst_case" in total
    cases = [("worst case: every point runs until max_replicas or its budget binds", "worst_case")] if until else []
    cases.append(
        ("expected case: the listed replicas, the fewest a point runs", "expected_case") if until else ("", "")
    )
    for title, key in cases:
        if title:
            lines += ["", title]
        rows = [(p["point"], p[key] if key else p) for p in plan["points"]]
        lines += _plan_table([*rows, ("total", total[key] if key else total)])
    if until:
        binds = sorted({p["worst_case"].get("binds") for p in plan["points"]} - {None})
        lines.append(f"worst case bound by: {', '.join(binds)}")
        need = [p["decision"] for p in plan["points"] if p.get("decision")]
        if need:
            most = max(need, key=lambda d: d["time"])
            lines.append(
                f"a shape decision of a weakly skewed law (sigma {fmt(most['sigma'])}) needs"
                f" ~{fmt(most['effective_samples'])} effective samples, {fmt(most['time'])} s simulated,"
                f" {most['replicas']} replicas at the slowest point (power table)"
            )
    lines.append(
        f"wall time {fmt(total['wall_time_h'])} h{interval(total['wall_time_h_range'])} on {where['description']}"
    )
    return "\n".join(lines)
