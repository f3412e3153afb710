"""Branched against independent replicas on the stick-slip cell: slips per core-hour and f_s.

Runs two sweeps of one point of ``scripts/stickslip_fast.toml`` (5 s measured per replica):

* **independent**: seeds 1..N, each with its own bed, pre-shear and start-up transient;
* **branched**: seed 1 (the trunk) then seeds 2..M branched from its end
  (``[branch] perturbation``), each kicked and cut by its measured decorrelation time.

and prints, side by side, the slips each pooled (after each replica's MSER transient, and for a
branch its decorrelation skip), the core-seconds each cost (measuring runs plus the beds they
prepared), slips per core-hour, the pooled f_s statistics and the 95 % bootstrap interval of the
difference of each (branched minus independent, :func:`couette_dem.studies.ensemble.compare`).
The result is written as JSON (``DIR/bench_branches.json``, and ``--result FILE``) with the
machine, the UTC date and the command line (:func:`couette_dem.bench.record.stamp`).

    python scripts/bench_branches.py --out DIR [--independent 3] [--branches 4] [--jobs 2]
        [--result docs/data/bench_branches.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from couette_dem.bench.record import stamp, write_result
from couette_dem.cli.args import add_result
from couette_dem.common import jsonio
from couette_dem.scene import config
from couette_dem.studies import ensemble, pooling
from couette_dem.studies.spec import Branch, expand
from couette_dem.studies.sweep import run_sweep

SCENE = Path(__file__).with_name("stickslip_fast.toml")


def _sweep(base: dict, seeds: list[int], out: Path, jobs: int, branch: Branch | None) -> tuple[dict, np.ndarray]:
    spec = expand(base, {"run.seed": seeds}, branch=branch, source=out.name)
    resume = (out / "sweep_spec.json").is_file()
    (row,) = run_sweep(spec, out, jobs=jobs, resume=resume, bootstrap=200, plot=False)
    reps = [pooling.replica(p) for _, p in pooling.finished_replicas(out / spec.points[0].name)]
    if row["branch_skip_s"] is not None:
        reps = pooling.cut_branches(reps, float(row["branch_skip_s"]))
    f_s = np.concatenate([r["static_torque"] for r in reps])
    return row, f_s


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True)
    p.add_argument("--independent", type=int, default=3, help="independent replicas (seeds 1..N)")
    p.add_argument("--branches", type=int, default=4, help="branches of seed 1")
    p.add_argument("--perturbation", type=float, default=1e-3)
    p.add_argument("--measure-time", type=float, default=5.0)
    p.add_argument("--jobs", type=int, default=2)
    add_result(p, "docs/data/bench_branches.json")
    args = p.parse_args()
    started = stamp(engine=True)  # the load average before the runs
    base, _ = config.read_scene_file(SCENE)
    base["run"]["measure_time"] = args.measure_time
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    samples = {}
    for name, seeds, branch in (
        ("independent", list(range(1, args.independent + 1)), None),
        ("branched", list(range(1, args.branches + 2)), Branch(perturbation=args.perturbation)),
    ):
        row, f_s = _sweep(base, seeds, out / name, args.jobs, branch)
        cost = row["core_seconds"] + row["bed_core_seconds"]
        results[name] = {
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
        samples[name] = f_s
    if min(len(s) for s in samples.values()) >= 3:
        results["difference"] = ensemble.compare(samples["branched"], samples["independent"], seed=1)
    ind, br = results["independent"]["slips_per_core_hour"], results["branched"]["slips_per_core_hour"]
    results["ratio_slips_per_core_hour"] = br / ind if ind and br else None
    results = write_result(results, args.result, started)
    jsonio.write_json(out / "bench_branches.json", results)
    print(json.dumps(jsonio.jsonable(results), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
