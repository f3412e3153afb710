"""Branched against independent replicas on the stick-slip cell: slips per core-hour and f_s
(``scripts/bench_branches.py``).

:func:`branch_bench` runs two sweeps of one point of a stick-slip scene:

* **independent**: seeds 1..N, each with its own bed, pre-shear and start-up transient;
* **branched**: seed 1 (the trunk) then seeds 2..M branched from its end
  (``[branch] perturbation``), each kicked and cut by its measured decorrelation time.

and gives, side by side, the slips each pooled (after each replica's MSER transient, and for a
branch its decorrelation skip), the core-seconds each cost (measuring runs plus the beds they
prepared, as the sweep's row counts them: :mod:`couette_dem.studies.pooling`), slips per
core-hour, the pooled f_s statistics and the 95 % bootstrap interval of the difference of each
(branched minus independent, :func:`couette_dem.runs.ensemble.compare`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from couette_dem.common.files import SWEEP_SPEC
from couette_dem.runs import ensemble
from couette_dem.studies import pooling
from couette_dem.studies.replica_tables import Branch
from couette_dem.studies.spec import expand
from couette_dem.studies.sweep import run_sweep


def _sweep(base: dict, seeds: list[int], out: Path, jobs: int, branch: Branch | None) -> tuple[dict, np.ndarray]:
    """The row of the one-point sweep of ``seeds`` in ``out`` (resumed when there) and its
    pooled static torques (N m)."""
    spec = expand(base, {"run.seed": seeds}, branch=branch, source=out.name)
    resume = (out / SWEEP_SPEC).is_file()
    (row,) = run_sweep(spec, out, jobs=jobs, resume=resume, bootstrap=200, plot=False)
    reps = [pooling.replica(p) for _, p in pooling.finished_replicas(out / spec.points[0].name)]
    if row["branch_skip_s"] is not None:
        reps = pooling.cut_branches(reps, float(row["branch_skip_s"]))
    f_s = np.concatenate([r["static_torque"] for r in reps])
    return row, f_s


def _entry(row: dict) -> dict:
    """A sweep row as the result reports it (core-seconds s, torques N m, times s)."""
    cost = row["core_seconds"] + row["bed_core_seconds"]
    return {
        "replicas": row["replicas"],
        "n_slips": row["n_slips"],
        "analysed_s": row["analysed_s"],
        "core_seconds_measuring": row["core_seconds"],
        "core_seconds_beds": row["bed_core_seconds"],
        "slips_per_core_hour": 3600.0 * row["n_slips"] / cost if cost > 0 else None,
        "static_torque_mean": row["static_torque_mean"],
        "static_torque_interval": [row["static_torque_mean_low"], row["static_torque_mean_high"]],
        "static_torque_std": row["static_torque_std"],
        "branch_skip_s": row["branch_skip_s"],
        "decorrelation_s": row["decorrelation_s"],
        "error": row["error"],
    }


def branch_bench(
    base: dict, out: str | Path, *, independent: int = 3, branches: int = 4, perturbation: float = 1e-3, jobs: int = 2
) -> dict:
    """The independent and the branched sweep of scene dict ``base`` in ``out/independent`` and
    ``out/branched``, side by side.

    Parameters
    ----------
    base : dict
        The stick-slip scene dict.
    out : str or Path
        Folder of the two sweeps (made if missing; a sweep already there is resumed).
    independent : int
        Independent replicas (seeds 1..N).
    branches : int
        Branches of seed 1.
    perturbation : float
        The branches' kick rms over the plate-edge speed (dimensionless).
    jobs : int
        Replicas at once.

    Returns
    -------
    dict
        ``independent`` and ``branched`` (:func:`_entry`), ``difference`` (when both pooled 3
        slips or more) and ``ratio_slips_per_core_hour`` (branched over independent).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict = {}
    samples = {}
    for name, seeds, branch in (
        ("independent", list(range(1, independent + 1)), None),
        ("branched", list(range(1, branches + 2)), Branch(perturbation=perturbation)),
    ):
        row, samples[name] = _sweep(base, seeds, out / name, jobs, branch)
        results[name] = _entry(row)
    if min(len(s) for s in samples.values()) >= 3:
        results["difference"] = ensemble.compare(samples["branched"], samples["independent"], seed=1)
    ind, br = results["independent"]["slips_per_core_hour"], results["branched"]["slips_per_core_hour"]
    results["ratio_slips_per_core_hour"] = br / ind if ind and br else None
    return results
