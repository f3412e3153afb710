"""The planned cost of a sweep against what it spent (``couette-dem bench plan``).

A measured sweep is a folder holding ``published.json`` (``sweep_file``, the sweep file it ran,
relative to the repository root; ``date`` and ``machine`` of the measurement; optionally
``as_run``, dotted scene keys and the values the sweep ran with where today's files differ,
e.g. a geometry changed since) and ``sweep.json`` (its table, :mod:`couette_dem.studies.table`:
per point ``replicas``, ``branches``, ``core_seconds`` of its measuring runs and
``bed_core_seconds`` of its beds), and optionally ``calibration.json`` (the cost model's
calibration file as it was when the sweep was planned, :mod:`couette_dem.engine.resources`);
without one the plan uses this machine's calibration, as ``sweep --plan`` does.

:func:`check_study` plans the sweep (:func:`couette_dem.studies.sweep_plan.plan_sweep`, from
an empty bed store: the measured sweep prepared its beds) and sets it beside the measurement:
measured core-hours (beds counted once: points that share a bed repeat its figure in their
rows, so equal figures are one bed; a table without ``bed_core_seconds`` is compared on the
measuring runs alone), predicted core-hours and their range, their ratio, and the prediction
for exactly the replicas that ran (``like_for_like``: each point's first replica, its later
ones and its beds), which separates the cost model's error from an until-study's unknown
number of replicas; for an until-study also its expected and worst cases and whether the
measurement lies between them.
"""

from __future__ import annotations

import copy
import json
import tempfile
from pathlib import Path
from typing import Any

from couette_dem.common import files
from couette_dem.common.errors import ConfigError
from couette_dem.scene import config
from couette_dem.studies.allocation import allocation
from couette_dem.studies.spec import SweepSpec, expand
from couette_dem.studies.sweep_file import read_sweep_file
from couette_dem.studies.sweep_plan import plan_sweep

#: the files of a measured sweep's folder
PUBLISHED, TABLE, CALIBRATION = files.PUBLISHED_JSON, files.SWEEP_JSON, files.PLAN_CALIBRATION


def as_run_spec(path: Path, as_run: dict[str, Any]) -> SweepSpec:
    """The sweep file ``path`` with the dotted scene keys of ``as_run`` set in its base (after
    its ``[set]``), expanded and checked as ``sweep`` does."""
    spec = read_sweep_file(path)  # every key checked as sweep checks it
    data = config.parse_toml(path.read_text(), source=str(path))
    if not as_run:
        return spec
    base = copy.deepcopy(spec.base)
    for key, value in as_run.items():
        section, _, name = key.partition(".")
        base.setdefault(section, {})[name] = value
    distinct = (data.get("beds") or {}).get("distinct_by")
    return expand(
        base,
        spec.axes,
        spec.mode,
        until=spec.until,
        branch=spec.branch,
        source=f"{spec.source} as run",
        beds_distinct_by=distinct,
        knobs=spec.knobs,
    )


def measured(rows: list[dict]) -> dict:
    """What a sweep table says it spent: ``measure_core_hours``, ``bed_core_hours`` (beds once,
    None when the table has no such column) and ``core_hours`` (core-h), ``replicas``,
    ``branches``, ``points`` and ``points_done``."""
    measure = sum(float(r.get("core_seconds") or 0.0) for r in rows) / 3600
    has_beds = any("bed_core_seconds" in r for r in rows)
    beds = {float(r["bed_core_seconds"]) for r in rows if r.get("bed_core_seconds")}
    bed = sum(beds) / 3600 if has_beds else None
    return {
        "measure_core_hours": measure,
        "bed_core_hours": bed,
        "core_hours": measure + (bed or 0.0),
        "replicas": sum(int(r.get("replicas") or 0) for r in rows),
        "branches": sum(int(r.get("branches") or 0) for r in rows),
        "points": len(rows),
        "points_done": sum(r.get("status") == "done" for r in rows),
    }


def _calibration(folder: Path, calibration: Path | None) -> tuple[dict | None, dict | None, str]:
    """(rates, runs, where from) of the folder's calibration file, else ``calibration``, else
    (None, None, ...): this machine's."""
    for path in (folder / CALIBRATION, calibration):
        if path is not None and path.is_file():
            data = json.loads(path.read_text())
            rates = {int(k): float(v) for k, v in data["rates"].items()}
            runs = {int(k): [float(x) for x in v] for k, v in (data.get("runs") or {}).items()}
            return rates, runs, str(path)
    return None, None, "this machine's calibration"


def _like_for_like(plan: dict, rows: list[dict], with_beds: bool) -> float:
    """Predicted core-hours of the replicas each point ran (its first, then its later ones)."""
    by_name = {p["point"]: p for p in plan["points"]}
    total = 0.0
    for row in rows:
        point = by_name.get(row["point"])
        n = int(row.get("replicas") or 0)
        if point is None or n == 0:
            continue
        first, later = point["replica_core_hours"]["first"], point["replica_core_hours"]["later"]
        total += first + (n - 1) * later
    beds = plan["total"].get("expected_case", plan["total"])["predicted_bed_core_hours"]
    return total + (beds if with_beds else 0.0)


def check_study(folder: str | Path, root: str | Path = ".", calibration: str | Path | None = None) -> dict:
    """Plan the measured sweep of ``folder`` and set it beside its measurement (see the module
    docstring); ``root`` is the repository root its ``sweep_file`` is relative to, and
    ``calibration`` a calibration file used when the folder has none.

    Returns
    -------
    dict
        ``study`` (the folder's name), ``sweep_file``, ``as_run``, ``measured_on`` (its date and
        machine), ``calibration`` (where the rates came from), ``measured`` (:func:`measured`),
        ``predicted_core_hours`` and ``predicted_core_hours_range`` (core-h, compared like the
        measurement: with beds when it has them; an until-study's expected case), ``ratio``
        (predicted over measured, -), ``within_range``, ``like_for_like_core_hours`` and its
        ``like_for_like_ratio``; for an until-study ``expected_core_hours``, ``worst_core_hours`` (core-h) and
        ``between_expected_and_worst``.
    """
    folder = Path(folder)
    try:
        published = json.loads((folder / PUBLISHED).read_text())
        rows = json.loads((folder / TABLE).read_text())["points"]
    except (OSError, ValueError, KeyError) as err:
        raise ConfigError("measured sweep", str(folder), f"a folder with {PUBLISHED} and {TABLE} ({err})") from err
    rates, runs, source = _calibration(folder, Path(calibration) if calibration else None)
    spec = as_run_spec(Path(root) / published["sweep_file"], published.get("as_run") or {})
    with tempfile.TemporaryDirectory(prefix="couette_plan_beds_") as empty:
        plan = plan_sweep(spec, allocation_=allocation(spec=spec), beds=empty, rates=rates, runs=runs).as_dict()
    spent = measured(rows)
    with_beds = spent["bed_core_hours"] is not None
    until = "worst_case" in plan["total"]

    def compared(case: dict) -> tuple[float, list[float]]:
        core, span = case["predicted_core_hours"], list(case["predicted_core_hours_range"])
        if with_beds:
            return core, span
        scale = case["predicted_measure_core_hours"] / core if core else 0.0
        return core * scale, [span[0] * scale, span[1] * scale]

    core, span = compared(plan["total"]["expected_case"] if until else plan["total"])
    like = _like_for_like(plan, rows, with_beds)
    out: dict[str, Any] = {
        "study": folder.name,
        "sweep_file": published["sweep_file"],
        "as_run": published.get("as_run") or {},
        "measured_on": {"date": published.get("date"), "machine": published.get("machine")},
        "calibration": source,
        "cost_model": plan["cost_model"],
        "measured": spent,
        "compared": "measuring runs and beds" if with_beds else "measuring runs (the table has no bed costs)",
        "predicted_core_hours": core,
        "predicted_core_hours_range": span,
        "ratio": core / spent["core_hours"] if spent["core_hours"] else None,
        "within_range": span[0] <= spent["core_hours"] <= span[1],
        "like_for_like_core_hours": like,
        "like_for_like_ratio": like / spent["core_hours"] if spent["core_hours"] else None,
    }
    if until:
        worst, _ = compared(plan["total"]["worst_case"])
        out.update(
            expected_core_hours=core,
            worst_core_hours=worst,
            between_expected_and_worst=core <= spent["core_hours"] <= worst,
        )
        out.pop("within_range")
    return out


def plan_check(folders: list[str | Path], root: str | Path = ".", calibration: str | Path | None = None) -> dict:
    """:func:`check_study` of each folder: ``{"studies": [...]}``."""
    return {"studies": [check_study(f, root, calibration) for f in folders]}


def format_check(result: dict) -> str:
    """One paragraph per study: measured against predicted core-hours."""
    from couette_dem.presentation.text import fmt, interval

    lines = []
    for s in result["studies"]:
        m = s["measured"]
        head = f"{s['study']} ({s['sweep_file']}, measured {s['measured_on']['date']}): {s['compared']}"
        lines.append(head)
        lines.append(
            f"  measured {fmt(m['core_hours'])} core-h ({m['replicas']} replicas, {m['points_done']}/{m['points']}"
            f" points done); predicted {fmt(s['predicted_core_hours'])}{interval(s['predicted_core_hours_range'])}"
            f" core-h, ratio {fmt(s['ratio'])}; for the replicas that ran {fmt(s['like_for_like_core_hours'])}"
            f" core-h, ratio {fmt(s['like_for_like_ratio'])}"
        )
        if "worst_core_hours" in s:
            lines.append(
                f"  until: expected {fmt(s['expected_core_hours'])}, worst {fmt(s['worst_core_hours'])} core-h;"
                f" measured between them: {s['between_expected_and_worst']}"
            )
        lines.append(f"  calibration: {s['calibration']}")
    return "\n".join(lines)
