"""Replicas of one sweep point pooled into one row of statistics.

Replicas are runs of one scene that differ in ``run.seed`` only (their own beds). Each is
analysed as a single run (:func:`couette_dem.analysis.torque.analyze.analyze_trace`: its start-up
transient left out) and their samples are joined:

* |f_r|: the thinned series the single-run shape decision fits (one value per derivative
  window). The pooled effective sample size is the sum of the replicas' own, ``n_i / tau_i``,
  so the decision (:func:`couette_dem.stats.shape.compare_fits`) is given the pooled
  autocorrelation time ``sum n_i / sum (n_i / tau_i)``; the intervals of the mean, std and
  skewness resample each replica on its own in moving blocks of ``2 tau_i``
  (:func:`couette_dem.stats.timeseries.block_bootstrap_moments`), so that no block straddles two
  independent runs.
* f_s (static torques, one per slip), f_d and the velocities of the dynamic points: joined, the
  f_s intervals from :func:`couette_dem.runs.ensemble.intervals` of the joined slips.

Replicas must be independent: :func:`check_distinct` refuses two replicas with the same
prepared bed or the same trace.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np

from couette_dem.analysis.torque import analyze as analysis
from couette_dem.analysis.torque import slip_records, slip_statistics
from couette_dem.common import files
from couette_dem.common.errors import CouetteError
from couette_dem.geometry.constants import GRAVITY, effective_radius
from couette_dem.runs import ensemble
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.record import beds_core_seconds
from couette_dem.stats import fits, shape, timeseries

#: columns a pooled row adds to the swept keys, with units
STATISTICS_UNITS = {
    "replicas": "-",
    "seeds": "-",
    "beds": "-",
    "status": "-",
    "error": "-",
    "stop_reason": "-",
    "omega": "rad/s",
    "spring_constant": "N m/rad",
    "plate_mass": "kg",
    "effective_radius": "m",
    "plate_edge_velocity": "m/s",
    "n_samples": "-",
    "analysed_s": "s",
    "mean_torque": "N m",
    "mean_torque_low": "N m",
    "mean_torque_high": "N m",
    "std_torque": "N m",
    "std_torque_low": "N m",
    "std_torque_high": "N m",
    "skewness": "-",
    "skewness_low": "-",
    "skewness_high": "-",
    "preferred": "-",
    "skew_sign": "-",
    "skew_sign_p": "-",
    "effective_sample_size": "-",
    "needed_effective_samples": "-",
    "sign_needed_effective_samples": "-",
    "lognormal_sigma": "-",
    "lognormal_f0": "N m",
    "lognormal_f0_low": "N m",
    "lognormal_f0_high": "N m",
    "f0_absent": "-",
    "reflected_sigma": "-",
    "ceiling_f_max": "N m",
    "ceiling_f_max_low": "N m",
    "ceiling_f_max_high": "N m",
    "n_slips": "-",
    "static_torque_mean": "N m",
    "static_torque_mean_low": "N m",
    "static_torque_mean_high": "N m",
    "static_torque_std": "N m",
    "static_torque_skewness": "-",
    "arrest_torque_mean": "N m",
    "arrest_torque_std": "N m",
    "drop_mean": "N m",
    "creep_angle_mean": "rad",
    "spread_ratio": "-",
    "spread_ratio_low": "-",
    "spread_ratio_high": "-",
    "skew_expected": "-",
    "dynamic_torque_mean": "N m",
    "mu_eff": "-",
    "mu_eff_low": "-",
    "mu_eff_high": "-",
    "wall_time_s": "s",
    "core_seconds": "s",
    "atom_steps": "-",
    "atom_steps_per_simulated_s": "1/s",
    "bed_core_seconds": "s",
    "branches": "-",
    "branch_skip_s": "s",
    "decorrelation_s": "s",
}


def replica(folder: str | Path, *, skip: float | Literal["auto"] = "auto") -> dict[str, Any]:
    """One finished replica's samples (see the module docstring), from its run folder.

    Parameters
    ----------
    folder : str or Path
        The replica's run folder (an independent run or a branch, :mod:`couette_dem.runs.branch`).
    skip : float or "auto"
        Seconds left out at its start, or the MSER transient (``"auto"``).

    Returns
    -------
    dict
        ``folder``, ``seed`` (its own: a branch's kick seed), ``bed`` (prepared bed key or
        None), ``branch`` (the provenance's record of a branch, None for an independent run),
        ``torque`` (thinned |f_r|, N m), ``tau`` (its autocorrelation time, values),
        ``static_torque`` (N m), ``slip_records``
        (:class:`couette_dem.analysis.torque.slip_records.SlipRecords`), ``dynamic_torque`` (N m),
        ``dynamic_velocity`` (rad/s),
        ``contact_torque`` (the whole trace's, N m), ``dt`` (s), ``skipped_s`` (s),
        ``analysed_s`` (s), ``wall_time_s`` (s, the measuring run's), ``bed_core_seconds``
        (s), ``ranks``, ``work_rate`` (atoms over time step, atom-steps per simulated second, 1/s),
        ``cost`` (:class:`couette_dem.runs.record.RunCost`: the run's and its
        bed's), and the scene's ``omega`` (rad/s), ``spring_constant`` (N m/rad),
        ``plate_mass`` (kg), ``radii`` (m).
    """
    record = RunFolder(folder).record()
    trace = record.trace()
    result = analysis.analyze_trace(trace, bootstrap=0, keep_series=True, skip=skip)
    series = result["series"]
    scene, branch, cost = record.scene, record.branch, record.cost()
    return {
        "folder": str(record.path),
        "seed": branch.seed if branch else scene.run.seed,
        "bed": None if record.bed is None else record.bed.key,
        "branch": branch,
        "torque": np.asarray(series["fitted_reaction_torque"], dtype=float),
        "tau": max(float(result["autocorrelation_time"]) / float(result["fit_spacing"]), 1.0),
        "static_torque": np.asarray(series["static_torque"], dtype=float),
        "slip_records": series["slip_records"],
        "dynamic_torque": np.asarray(series["dynamic_torque"], dtype=float),
        "dynamic_velocity": np.asarray(series["dynamic_velocity"], dtype=float),
        "contact_torque": np.asarray(trace["contact_torque"], dtype=float),
        "dt": float(result["sample_interval"]),
        "skipped_s": float(result["skipped_s"]),
        "analysed_s": result["n_samples"] * result["sample_interval"],
        "wall_time_s": cost.wall_time_s,
        "bed_core_seconds": cost.bed_core_seconds,
        "ranks": cost.ranks,
        "cost": cost,
        "omega": scene.drive.omega,
        "spring_constant": scene.drive.spring_constant,
        "plate_mass": scene.plate.mass,
        "radii": (scene.cell.inner_radius, scene.cell.outer_radius),
        "work_rate": _work_rate(record.plan.n_atoms, record.plan.timestep),
    }


def _work_rate(atoms: int | None, timestep: float | None) -> float | None:
    """Atoms over the time step (s): atom-steps per simulated second, 1/s; None where unknown."""
    return atoms / timestep if atoms and timestep else None


def _mean_work_rate(reps: list[dict]) -> float | None:
    """The replicas' mean atoms over time step (atom-steps per simulated second, 1/s): the work a
    second of this point's scene takes, whatever ran beside it; None where a replica lacks it."""
    rates = [float(r["work_rate"]) for r in reps if r.get("work_rate") is not None]
    return float(np.mean(rates)) if rates and len(rates) == len(reps) else None


def check_distinct(replicas: list[dict]) -> None:
    """Refuse replicas that are not independent runs: two independent runs with one prepared
    bed, or two with the same torque trace (CouetteError naming both folders). A trunk and its
    branches share their bed on purpose (they differ by their kicks)."""
    for i, a in enumerate(replicas):
        for b in replicas[i + 1 :]:
            branched = bool(a.get("branch") or b.get("branch"))
            same_bed = not branched and a["bed"] is not None and a["bed"] == b["bed"]
            same_trace = a["torque"].shape == b["torque"].shape and np.array_equal(a["torque"], b["torque"])
            if same_bed or same_trace or (branched and a["seed"] == b["seed"]):
                what = f"the same prepared bed {a['bed']}" if same_bed else "identical torque traces or kicks"
                raise CouetteError(
                    f"replicas {a['folder']} and {b['folder']} have {what}: they are not independent samples "
                    "(give each replica its own run.seed)"
                )


class UndecorrelatedBranches(CouetteError):
    """Sibling branches whose torques stay correlated to their ends: more of them cannot help."""


def branch_skip(branches: list[dict], skip: float | str) -> dict[str, Any]:
    """How much of each branch to leave out: ``skip`` seconds, or with ``"auto"`` the measured
    decorrelation time of the sibling ``branches`` (:func:`couette_dem.studies.branching.decorrelation`;
    at least two, else 0 and only the MSER transient applies). Returns ``skip_s`` (s) and
    ``decorrelation`` (the measurement, or None)."""
    from couette_dem.studies.branching import decorrelation

    if skip != "auto":
        return {"skip_s": float(skip), "decorrelation": None}
    if len(branches) < 2:
        return {"skip_s": 0.0, "decorrelation": None}
    measured = decorrelation([b["contact_torque"] for b in branches], branches[0]["dt"])
    if not measured["decorrelated"]:
        raise UndecorrelatedBranches(
            f"the {len(branches)} branches of {Path(branches[0]['folder']).parent} did not decorrelate within their "
            f"runs (their torques' correlation is still {measured['late_correlation']:.2g} at "
            f"t = {measured['late_time_s']:.3g} s, against a noise band of {measured['band']:.2g}): they keep a part "
            "in common, such as the bed below the sheared layer, which their kick hardly stirs; more branches cannot "
            "help: run the point with independent replicas (no [branch]), or raise branch.perturbation or "
            "run.measure_time"
        )
    return {"skip_s": float(measured["time"]), "decorrelation": measured}


def cut_branches(reps: list[dict], skip_s: float) -> list[dict]:
    """``reps`` with every branch that left out less than ``skip_s`` seconds (s) read again with
    that skip (:func:`replica`); independent replicas and trunks are kept as they are."""
    return [replica(r["folder"], skip=skip_s) if r.get("branch") and r["skipped_s"] < skip_s else r for r in reps]


def cut_at_skip(reps: list[dict], skip: float | str) -> tuple[list[dict], dict[str, Any]]:
    """``reps`` with their branches cut by :func:`branch_skip` of ``skip`` (:func:`cut_branches`),
    and that skip's dict; without branches, ``reps`` as they are and an empty dict."""
    branches = [r for r in reps if r.get("branch")]
    if not branches:
        return reps, {}
    measured = branch_skip(branches, skip)
    return cut_branches(reps, measured["skip_s"]), measured


def finished_replicas(point_folder: str | Path) -> list[tuple[int, Path]]:
    """(seed, run folder) of the finished replicas in a sweep point's folder, by seed."""
    folder = Path(point_folder)
    if not folder.is_dir():
        return []
    found = [(files.replica_seed(p.name), p) for p in folder.iterdir()]
    return sorted((seed, p) for seed, p in found if seed is not None and RunFolder(p).finished())


def percentile_interval(boot: np.ndarray, confidence: float) -> list[float]:
    """The central ``confidence`` interval of bootstrap draws ``boot`` (percentiles; NaN draws
    left out)."""
    a = (1.0 - confidence) / 2.0
    return [float(np.nanquantile(boot, a)), float(np.nanquantile(boot, 1.0 - a))]


def _torque_statistics(reps: list[dict], bootstrap: int, seed: int, confidence: float) -> dict:
    """The pooled |f_r| columns of a row."""
    segments = [r["torque"] for r in reps]
    x = np.concatenate(segments)
    n_eff = sum(len(s) / r["tau"] for s, r in zip(segments, reps))
    fitted = shape.compare_fits(
        x, bootstrap=bootstrap, seed=seed, confidence=confidence, autocorrelation_time=x.size / n_eff
    )
    described = fits.describe(x)
    out: dict[str, Any] = {
        "n_samples": int(x.size),
        "mean_torque": described["mean"],
        "std_torque": described["std"],
        "skewness": described["skewness"],
        "preferred": fitted["preferred"],
        "skew_sign": fitted["skew_sign"]["sign"],
        "skew_sign_p": fitted["skew_sign"]["p_value"],
        "effective_sample_size": fitted["effective_sample_size"],
        "needed_effective_samples": fitted["evidence"].get("needed_effective_samples"),
        "sign_needed_effective_samples": fitted["skew_sign"].get("needed_effective_samples"),
        "lognormal_sigma": fitted["lognormal"]["sigma"],
        "lognormal_f0": fitted["rigidity"]["f0"],
        "lognormal_f0_low": (fitted["rigidity"].get("ci") or [None, None])[0],
        "lognormal_f0_high": (fitted["rigidity"].get("ci") or [None, None])[1],
        "f0_absent": fitted["rigidity"].get("reason"),
        "reflected_sigma": fitted["reflected_lognormal"]["sigma"],
        "ceiling_f_max": fitted["ceiling"]["f_max"],
        "ceiling_f_max_low": (fitted["ceiling"].get("ci") or [None, None])[0],
        "ceiling_f_max_high": (fitted["ceiling"].get("ci") or [None, None])[1],
    }
    if bootstrap:
        blocks = [timeseries.block_length(s, r["tau"]) for s, r in zip(segments, reps)]
        boot = timeseries.block_bootstrap_moments(segments, bootstrap, blocks, np.random.default_rng(seed))
        for name, key in (("mean", "mean_torque"), ("std", "std_torque"), ("skewness", "skewness")):
            out[f"{key}_low"], out[f"{key}_high"] = percentile_interval(boot[name], confidence)
    return out


def pooled_slips(reps: list[dict]) -> slip_records.SlipRecords:
    """The slip records of the replicas, joined in replica order."""
    columns = {k: np.concatenate([getattr(r["slip_records"], k) for r in reps]) for k in slip_records.SLIP_COLUMNS}
    return slip_records.records_from_columns(columns)


def _mean(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if x.size else None


def _slip_statistics(reps: list[dict], bootstrap: int, seed: int) -> dict:
    """The pooled slip columns of a row: f_s, both ends of the sawtooth and their spread ratio."""
    f_s = np.concatenate([r["static_torque"] for r in reps])
    f_d = np.concatenate([r["dynamic_torque"] for r in reps])
    rec = pooled_slips(reps)
    out: dict[str, Any] = {
        "n_slips": int(f_s.size),
        "static_torque_mean": float(np.mean(f_s)) if f_s.size else None,
        "static_torque_std": float(np.std(f_s, ddof=1)) if f_s.size > 1 else None,
        "static_torque_skewness": fits.describe(f_s)["skewness"] if f_s.size > 2 else None,
        "dynamic_torque_mean": float(np.mean(f_d)) if f_d.size else None,
        "static_torque_mean_low": None,
        "static_torque_mean_high": None,
        "arrest_torque_mean": _mean(rec.arrest_torque),
        "arrest_torque_std": float(np.nanstd(rec.arrest_torque, ddof=1)) if len(rec) > 1 else None,
        "drop_mean": _mean(rec.drop),
        "creep_angle_mean": _mean(rec.creep_angle),
    }
    if f_s.size >= 3 and bootstrap:
        low, high = ensemble.intervals(f_s, resamples=bootstrap, seed=seed)["mean"]
        out.update(static_torque_mean_low=low, static_torque_mean_high=high)
    ratio = slip_statistics.spread_ratio(rec, bootstrap=bootstrap, seed=seed)
    low, high = ratio["ci"] if bootstrap else (None, None)
    finite = [v if v is not None and np.isfinite(v) else None for v in (ratio["value"], low, high)]
    out.update(spread_ratio=finite[0], spread_ratio_low=finite[1], spread_ratio_high=finite[2])
    out["skew_expected"] = ratio["skew_expected"]
    return out


def pool(reps: list[dict], *, bootstrap: int = 200, seed: int = 0, confidence: float = 0.95) -> dict:
    """One row of statistics from the :func:`replica` dicts of one point.

    Parameters
    ----------
    reps : list of dict
        Finished replicas (at least one), checked with :func:`check_distinct`.
    bootstrap : int
        Resamples of the intervals (0: none, their columns None).
    seed : int
        Seed of the resampling.
    confidence : float
        Two-sided level of the intervals.

    Returns
    -------
    dict
        The columns of :data:`STATISTICS_UNITS` that statistics fill (not ``status``,
        ``error``, ``stop_reason``); torques are magnitudes, N m.
    """
    if not reps:
        raise CouetteError("no finished replica to pool")
    check_distinct(reps)
    first = reps[0]
    r_eff = effective_radius(*first["radii"])
    row: dict[str, Any] = dict.fromkeys(k for k in STATISTICS_UNITS if k.endswith(("_low", "_high")))
    row.update(
        replicas=len(reps),
        seeds=" ".join(str(r["seed"]) for r in reps),
        beds=" ".join(sorted({r["bed"] for r in reps if r["bed"] is not None})) or None,
        omega=first["omega"],
        spring_constant=first["spring_constant"],
        plate_mass=first["plate_mass"],
        effective_radius=r_eff,
        plate_edge_velocity=first["omega"] * r_eff,
        analysed_s=float(sum(r["analysed_s"] for r in reps)),
        wall_time_s=float(sum(r["wall_time_s"] for r in reps)),
        core_seconds=float(sum(r["cost"].core_seconds for r in reps)),
        atom_steps=float(sum(r["cost"].atom_steps for r in reps)),
        atom_steps_per_simulated_s=_mean_work_rate(reps),
        bed_core_seconds=beds_core_seconds(r["cost"] for r in reps),
        branches=sum(1 for r in reps if r.get("branch")),
    )
    row.update(_torque_statistics(reps, bootstrap, seed, confidence))
    row.update(_slip_statistics(reps, bootstrap, seed))
    weight_torque = first["plate_mass"] * GRAVITY * r_eff  # M g r_eff, N m
    for key in ("", "_low", "_high"):
        value = row.get(f"mean_torque{key}")
        row[f"mu_eff{key}"] = None if value is None else value / weight_torque
    return row


def relative_half_width(row: dict) -> float | None:
    """Half-width of the interval of mean f_s over mean f_s (-), None without one."""
    low, high, mean = (
        row.get("static_torque_mean_low"),
        row.get("static_torque_mean_high"),
        row.get("static_torque_mean"),
    )
    if low is None or high is None or not mean:
        return None
    return 0.5 * (high - low) / abs(mean)


def decision_cost(row: dict) -> dict[str, Any]:
    """What deciding a point cost and, if it is not decided, what it would still cost: the
    core-hours spent measuring and preparing (``core_hours``), whether its law or the sign of its
    skew is decided (``decided``), and for an undecided one ``core_hours_needed``, the fewer of
    the effective samples a verdict or a sign still needs at 90 % power, at the point's own
    measuring cost per effective sample (later replicas branch and pay no bed)."""
    measuring = float(row.get("core_seconds") or 0.0) / 3600.0
    spent = measuring + float(row.get("bed_core_seconds") or 0.0) / 3600.0
    decided = row.get("preferred") not in (None, "undecided") or row.get("skew_sign") in ("positive", "negative")
    needs = [n for n in (row.get("needed_effective_samples"), row.get("sign_needed_effective_samples")) if n]
    n_eff = row.get("effective_sample_size") or 0.0
    per_sample = measuring / n_eff if n_eff > 0 else None
    needed = None if decided or not needs or per_sample is None else min(needs) * per_sample
    return {"core_hours": spent, "decided": bool(decided), "core_hours_needed": needed}
