"""The figures and regime estimates of a finished sweep folder: what compares a study with the paper.

From ``DIR/sweep.json`` and the replicas' traces, :func:`study_report` writes, where the sweep
has what each needs:

* ``fig2.png`` (Fig. 2: mean |f_r|, f0, skewness against omega0 and the plate-edge velocity, one
  curve per spring, with the omega_c brackets) when ``drive.omega`` takes several values;
* ``friction.png`` (the friction law of Fig. 2's inset: f_d against the plate's velocity,
  pooled over points, eq. 3 and the power law above omega_c) when there are dynamic points;
* ``fig1.png`` (Fig. 1: the slowest and the fastest drive's distributions on semi-log axes);
* ``mohr_coulomb.png`` (static torque against plate weight, the fitted line) when
  ``plate.mass`` takes at least three values with slips;
* ``sensitivity.png`` and ``sensitivity.json`` (the skewness of |f_r| against each knob, and
  its table: :mod:`couette_dem.studies.sensitivity`) when the sweep's mode is ``one_at_a_time``;

and ``study.json`` with the omega_c estimate
(:func:`couette_dem.analysis.torque.regimes.omega_c_estimate`), the Mohr-Coulomb fit
(:func:`couette_dem.analysis.torque.regimes.mohr_coulomb`), each point beside the paper's regime at
the same plate-edge velocity (:func:`paper_comparison`) and the study's measured cost with its
projection to the ``reference`` preset (:func:`cost`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from couette_dem.analysis.torque import regimes
from couette_dem.analysis.torque.friction import scaled_omega_c
from couette_dem.analysis.yield_fbm import compare_yield_with_rfbm
from couette_dem.common import files, jsonio
from couette_dem.common.errors import ConfigError, CouetteError
from couette_dem.geometry.constants import GRAVITY
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.record import RunCost, beds_core_seconds, total_core_seconds
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan
from couette_dem.studies import knobs as knob_mode
from couette_dem.studies import pooling, sensitivity
from couette_dem.studies.pooling import decision_cost

#: the preset a study's cost is projected to
REFERENCE_PRESET = "reference"


def _measured(rows: list[dict]) -> list[dict]:
    """The rows with statistics: points done, and points still running whose finished replicas
    were pooled (a study published mid-sweep shows what it measured; ``status`` says which)."""
    return [r for r in rows if r.get("status") in ("done", "running") and r.get("mean_torque") is not None]


def _bed_weight(out: Path, rows: list[dict]) -> float | None:
    """The weight (N) of the grains of the first replica of ``rows``' first point: what a
    failure surface inside the bed may carry besides the plate."""
    for _, folder in pooling.finished_replicas(out / rows[0]["point"])[:1]:
        record = RunFolder(folder).record()
        n, mass = record.plan.n_grains, record.plan.summary.get("grain_mass")
        if n is not None and isinstance(mass, int | float):
            return float(n * mass * GRAVITY)
    return None


def _point_series(out: Path, row: dict) -> dict[str, Any]:
    """The pooled samples of a point's finished replicas: |f_r| (thinned, N m), f_d (N m) and
    the plate velocity at each dynamic point (rad/s); branches cut by the skip its row was
    pooled with (``branch_skip_s``), as in :meth:`couette_dem.studies.points.PointState.pooled`."""
    reps = [pooling.replica(p) for _, p in pooling.finished_replicas(out / row["point"])]
    if row.get("branch_skip_s") is not None:
        reps = pooling.cut_branches(reps, float(row["branch_skip_s"]))

    def join(key: str) -> np.ndarray:
        return np.concatenate([r[key] for r in reps]) if reps else np.empty(0)

    return {
        "label": row["point"],
        "reaction_torque": join("torque"),
        "static_torque": join("static_torque"),
        "dynamic_torque": join("dynamic_torque"),
        "dynamic_velocity": join("dynamic_velocity"),
        "preferred": row.get("preferred"),
    }


def paper_comparison(rows: list[dict]) -> list[dict]:
    """Each point beside the paper at the same plate-edge velocity v = omega0 r_eff: the paper's
    drive at that velocity, ``paper_omega`` = v / r_eff(paper) (rad/s), and the regime the paper
    reports there (``paper_regime``: "stick-slip, log-normal" below omega_c = 0.1 rad/s,
    "sliding, Gaussian" above), with this point's slips, skewness (and interval), verdict, sign
    of the skew, spread ratio and :func:`decision_cost`."""
    out = []
    for r in rows:
        v = r.get("plate_edge_velocity")
        paper_omega = None if v is None else v / regimes.PAPER_EFFECTIVE_RADIUS
        regime = None
        if paper_omega is not None:
            regime = "stick-slip, log-normal" if paper_omega < regimes.PAPER_OMEGA_C else "sliding, Gaussian"
        keys = (
            *("point", "omega", "spring_constant", "plate_edge_velocity", "n_slips", "preferred", "mu_eff"),
            *("skewness", "skewness_low", "skewness_high", "effective_sample_size", "needed_effective_samples"),
            *("skew_sign", "skew_sign_p", "spread_ratio", "spread_ratio_low", "spread_ratio_high", "skew_expected"),
        )
        row = {**{k: r.get(k) for k in keys}, "paper_omega": paper_omega, "paper_regime": regime}
        out.append(row | decision_cost(r))
    return out


def cost(out: Path, rows: list[dict]) -> dict:
    """What the study cost and what it would cost at the ``reference`` preset: measured
    core-seconds per point (measuring runs and the beds they used, a bed shared by several points
    charged to each), the study's core-hours (every run folder under ``out``, failed ones
    included, each bed counted once: :func:`couette_dem.runs.record.total_core_seconds`) and its
    beds' share, and the same scaled by the ratio of the reference preset's time steps to the
    study's (same simulated times and grains; the engine's cost per atom-step taken as equal)."""
    spent = [float(r.get("core_seconds") or 0.0) + float(r.get("bed_core_seconds") or 0.0) for r in rows]
    costs = _run_costs(out)
    base = config.parse_toml((out / files.SWEEP_SCENE).read_text(), source=str(out / files.SWEEP_SCENE))
    this = make_plan(config.scene_from_dict(base))
    base.setdefault("numerics", {})["preset"] = REFERENCE_PRESET
    for section, key in (("grains", "youngs_modulus"), ("numerics", "timestep_fraction")):
        base.get(section, {}).pop(key, None)
    reference = make_plan(config.scene_from_dict(base))
    ratio = sum(reference.steps.values()) / sum(this.steps.values())
    hours = total_core_seconds(costs) / 3600.0 if costs else sum(spent) / 3600.0
    return {
        "core_seconds_per_point_median": float(np.median(spent)) if spent else None,
        "core_hours": hours,
        "bed_core_hours": beds_core_seconds(costs) / 3600.0 if costs else None,
        "runs": len(costs),
        "preset": this.scene.numerics.preset,
        "reference_step_ratio": ratio,
        "reference_core_hours": hours * ratio,
        "timestep": this.timestep,
        "reference_timestep": reference.timestep,
    }


def _run_costs(out: Path) -> list[RunCost]:
    """The cost of every run folder of the sweep folder ``out`` that has a readable provenance."""
    costs = []
    for folder in sorted(out.glob("*/seed_*")):
        try:
            costs.append(RunFolder(folder).record().cost())
        except CouetteError:  # no provenance yet, or a damaged one: nothing to count
            continue
    return costs


def _varies(rows: list[dict], key: str) -> bool:
    return len({r.get(key) for r in rows}) > 1


def failed_points(rows: list[dict]) -> list[dict]:
    """The points of a sweep's rows that failed: ``point``, its swept values and ``error`` (why)."""
    skip = (set(pooling.STATISTICS_UNITS) - {"error"}) | {"status", "stop_reason", "failed_replicas"}
    return [{k: v for k, v in r.items() if k not in skip} for r in rows if r.get("status") == "failed"]


def _omega_c_note(every: list[dict], rows: list[dict], failed: list[dict]) -> str | None:
    """Why omega_c rests on fewer drives than the sweep has (its failed points), or why there is
    none; None when every drive of a drive sweep was measured."""
    drives = {r.get("drive.omega") for r in every if r.get("drive.omega") is not None}
    if len(drives) <= 1 and not _varies(rows, "omega"):
        return "the sweep does not vary drive.omega"
    if not failed:
        return None
    measured = sorted({r["omega"] for r in rows})
    why = "; ".join(f"{f['point']} failed: {f.get('error') or 'no error recorded'}" for f in failed)
    return f"{len(measured)} of the {len(drives)} drives measured ({why}); the estimate uses the rest"


def study_report(out: str | Path) -> dict:
    """Write the figures and ``study.json`` of the sweep folder ``out`` (see the module
    docstring); returns what ``study.json`` holds: ``figures`` (written paths), ``tables`` (the
    tables beside them: ``sensitivity.json`` for a one-at-a-time sweep), ``omega_c``
    and ``mohr_coulomb`` (None where the sweep does not vary the drive / the plate's mass),
    ``failed`` (the points that failed, each with its swept values and ``error``) and
    ``omega_c_note`` (why omega_c rests on fewer drives than swept, or why there is none).
    Failed points are left out of every estimate and figure; the rest are analysed."""
    from couette_dem.presentation import study_figures

    out = Path(out)
    if not (out / files.SWEEP_JSON).is_file():
        raise ConfigError("sweep folder", str(out), f"a folder holding {files.SWEEP_JSON} (from couette-dem sweep)")
    table = jsonio.read_json(out / files.SWEEP_JSON)
    every = table["points"]
    rows = _measured(every)
    failed = failed_points(every)
    report: dict[str, Any] = {"points": len(rows), "figures": [], "tables": [], "omega_c": None, "mohr_coulomb": None}
    report["failed"] = failed
    report["omega_c_note"] = _omega_c_note(every, rows, failed)
    if table.get("mode") == knob_mode.MODE:
        json_name, figure = sensitivity.write_sensitivity(out)
        report["tables"].append(json_name)
        report["figures"].append(figure)
    if not rows:
        jsonio.write_json(out / files.STUDY_SUMMARY_JSON, report)
        return report
    series = {r["point"]: _point_series(out, r) for r in rows}
    if _varies(every, "drive.omega") or _varies(rows, "omega"):  # swept, even if some drives failed
        report["omega_c"] = regimes.omega_c_estimate(rows)
        study_figures.plot_fig2(rows, out / files.STUDY_FIG2, omega_c=report["omega_c"])
        report["figures"].append(files.STUDY_FIG2)
        by_speed = sorted(rows, key=lambda r: (r["omega"], r["spring_constant"]))
        slow, fast = series[by_speed[0]["point"]], series[by_speed[-1]["point"]]
        if len(by_speed) > 1 and slow["reaction_torque"].size >= 10 and fast["reaction_torque"].size >= 10:
            study_figures.plot_fig1(slow, fast, out / files.STUDY_FIG1)
            report["figures"].append(files.STUDY_FIG1)
    dynamic = [s for s in series.values() if s["dynamic_torque"].size]
    if dynamic:
        r_eff = rows[0]["effective_radius"]
        study_figures.plot_friction(dynamic, out / files.STUDY_FRICTION, omega_c=scaled_omega_c(r_eff))
        report["figures"].append(files.STUDY_FRICTION)
    with_slips = [r for r in rows if r.get("static_torque_mean") is not None]
    if _varies(rows, "plate_mass") and len({r["plate_mass"] for r in with_slips}) >= 3:
        report["mohr_coulomb"] = regimes.mohr_coulomb(rows) | {"bed_weight": _bed_weight(out, with_slips)}
        study_figures.plot_mohr_coulomb(rows, report["mohr_coulomb"], out / files.STUDY_MOHR_COULOMB)
        report["figures"].append(files.STUDY_MOHR_COULOMB)
    report["paper_comparison"] = paper_comparison(rows)
    report["yield_vs_rfbm"] = {
        name: compare_yield_with_rfbm(s["static_torque"], seed=k) for k, (name, s) in enumerate(series.items())
    }
    report["cost"] = cost(out, rows)
    jsonio.write_json(out / files.STUDY_SUMMARY_JSON, report)
    return report
