"""Time to a statistical answer: slips per core-hour of a seed ensemble against a reference run.

Runs a stick-slip scene once per seed, the seeds side by side on one core each
(:func:`couette_dem.studies.ensemble.run_ensemble`), pools their slips after each run's transient, and
compares the pooled static torques f_s (mean, std, skewness) with a reference run's (a
statistic differs when the 95 % bootstrap interval of the difference, ensemble minus
reference, excludes 0: :func:`couette_dem.studies.ensemble.compare`). Prints both costs as slips per
core-hour (engine and preparation time x cores) and the hours on two cores that 500 slips
would take.

    python scripts/time_to_answer.py --reference stickslip_run --scene scripts/stickslip_fast.toml \\
        --seeds 1 2 --jobs 2 --out tta_run [--json]

``--reference-scene FILE`` runs the reference too, beside the ensemble and with its first seed
(one more core), into the folder ``--reference`` names: a before and after measured side by side
in one run, as for the stick-slip cell at the paper's depth with and without a still base:

    python scripts/time_to_answer.py --reference-scene scripts/stickslip_deep.toml \\
        --reference tta_deep/before --scene scripts/stickslip_deep_frozen.toml --seeds 1 --jobs 1 \\
        --out tta_deep/after --skip 1 --result docs/data/bench/time_to_answer_deep.json

``--skip S`` leaves the first S seconds of every run out instead of each run's own transient
(MSER-5, ``auto``): on a bed that still compacts, MSER's cut follows the plate's height and
differs from run to run, and runs compared at unequal analysed time compare their slips unevenly.

``--analyse-only`` reads an ensemble already in ``--out`` instead of running it; ``--result
FILE`` writes the result as JSON with the machine, the UTC date and the command line
(:func:`couette_dem.bench.record.stamp`), as every benchmark does.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from couette_dem.bench import record
from couette_dem.cli.args import add_result
from couette_dem.common.errors import ConfigError
from couette_dem.runs.folder import RunFolder
from couette_dem.scene import config
from couette_dem.studies import ensemble

TARGET_SLIPS = 500
TARGET_CORES = 2


def run_cost(folder: Path) -> dict:
    """A run folder's cost (:meth:`couette_dem.runs.record.RunRecord.cost`): engine
    ``wall_time`` (s), ``ranks``, ``atom_steps``, and its prepared bed's ``bed_wall_time`` (s,
    settle and pre-shear, on the same ranks) and ``bed_atom_steps``; ``core_seconds``, the
    run's and its bed's."""
    cost = RunFolder(folder).record().cost()
    return {
        "wall_time": cost.wall_time_s,
        "ranks": cost.ranks,
        "atom_steps": cost.atom_steps,
        "bed_wall_time": cost.bed_wall_time_s,
        "bed_atom_steps": cost.bed_atom_steps,
        "core_seconds": cost.core_seconds + cost.bed_core_seconds,
    }


def _run(args: argparse.Namespace, base: dict, out: Path) -> list[dict]:
    """Run the ensemble (and, with ``--reference-scene``, the reference beside it, one core
    more, into ``--reference``); the ensemble's runs."""

    def say(s: str) -> None:
        print(s, file=sys.stderr)

    def members() -> list[dict]:
        return ensemble.run_ensemble(base, args.seeds, out, jobs=args.jobs, beds=args.beds, say=say)

    if args.reference_scene is None:
        return members()
    ref = Path(args.reference)
    if ref.exists():
        raise ConfigError("--reference", str(ref), "a new folder when --reference-scene runs the reference")
    ensemble.require_empty(out, "--out")  # before the reference starts beside it
    ref_base = config.parse_toml(Path(args.reference_scene).read_text(), source=args.reference_scene)
    with ThreadPoolExecutor(max_workers=2) as pool:  # each thread waits on its own engine process
        reference = pool.submit(
            ensemble.run_ensemble,
            ref_base,
            args.seeds[:1],
            ref.parent / (ref.name + ".runs"),
            jobs=1,
            beds=args.beds,
            say=say,
        )
        runs = members()
        (seed_folder,) = [Path(r["folder"]) for r in reference.result()]
    seed_folder.rename(ref)
    seed_folder.parent.rmdir()
    return runs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reference", required=True, help="run folder of the reference stick-slip run")
    ap.add_argument(
        "--reference-scene",
        default=None,
        help="run this scene as the reference, beside the ensemble, into --reference (its first seed)",
    )
    ap.add_argument("--scene", required=True, help="scene file of the ensemble")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2], help="run.seed of each member")
    ap.add_argument("--jobs", type=int, default=2, help="members run at a time, one core each")
    ap.add_argument("--out", required=True, help="folder of the ensemble (new or empty)")
    ap.add_argument("--beds", default=None, help="store of prepared beds (default the user's)")
    ap.add_argument("--analyse-only", action="store_true", help="read the ensemble already in --out")
    ap.add_argument(
        "--skip",
        type=lambda s: s if s == "auto" else float(s),
        default="auto",
        help="each run's transient: 'auto' (MSER-5, the default) or seconds, the same for every run",
    )
    ap.add_argument("--json", action="store_true", help="print JSON")
    add_result(ap, "docs/data/bench/time_to_answer.json")
    args = ap.parse_args(argv)
    started = record.stamp(engine=True)  # the load average before the runs

    out = Path(args.out)
    ref_folder = Path(args.reference)
    base = config.parse_toml(Path(args.scene).read_text(), source=args.scene)
    if args.analyse_only:
        kept = json.loads((out / "ensemble.json").read_text())
        runs = kept["runs"]
        # the machine and the date of the runs, not of this analysis (the command stays this one)
        started = record.with_stamp({k: kept[k] for k in ("machine", "date") if k in kept}, started)
    else:
        runs = _run(args, base, out)
        (out / "ensemble.json").write_text(json.dumps({"runs": runs, **started}, indent=2) + "\n")
    ref_slips = ensemble.slips(ref_folder, args.skip)
    ref_pool = ensemble.pool([ref_slips])
    ref_iv = ensemble.intervals(ref_pool["static_torque"])
    ref_cost = run_cost(ref_folder)
    members = [ensemble.slips(r["folder"], args.skip) for r in runs]
    costs = [run_cost(Path(r["folder"])) for r in runs]
    pooled = ensemble.pool(members)
    # one core each: the engine's measuring and bed-making time (a bed found in the store is
    # counted as if made here) and the Python around them (each run's total time less its engine's)
    python_seconds = 0.0
    for c, r in zip(costs, runs):
        made_here = r["total_time"] - r["measure_time"] > 0.5 * c["bed_wall_time"]
        python_seconds += max(0.0, r["total_time"] - r["measure_time"] - (c["bed_wall_time"] if made_here else 0.0))
    core_seconds = sum(c["wall_time"] + c["bed_wall_time"] for c in costs) + python_seconds
    work = sum(c["atom_steps"] + c["bed_atom_steps"] for c in costs)
    ref_work = ref_cost["atom_steps"] + ref_cost["bed_atom_steps"]
    wall = max(r["total_time"] for r in runs) if args.jobs >= len(runs) else None
    rate = ensemble.slips_per_core_hour(pooled["n_slips"], core_seconds)
    ref_rate = ensemble.slips_per_core_hour(ref_pool["n_slips"], ref_cost["core_seconds"])
    res = {
        **started,
        "skip": args.skip,
        "reference": {
            "folder": str(ref_folder),
            "n_slips": ref_pool["n_slips"],
            "analysed_s": ref_pool["analysed_s"],
            **{k: ref_pool[k] for k in ensemble.STATISTICS},
            "intervals_95": ref_iv,
            **ref_cost,
            "slips_per_core_hour": ref_rate,
            "atom_steps_per_slip": ref_work / max(ref_pool["n_slips"], 1),
            "hours_for_500_on_2_cores": TARGET_SLIPS / ref_rate / TARGET_CORES,
        },
        "ensemble": {
            "scene": args.scene,
            "seeds": [r["seed"] for r in runs],
            "members": [
                {
                    "seed": r["seed"],
                    "n_slips": m["n_slips"],
                    "analysed_s": m["analysed_s"],
                    "total_time": r["total_time"],
                    "measure_time": r["measure_time"],
                    "mu_eff": m["mu_eff"],
                }
                for r, m in zip(runs, members)
            ],
            "n_slips": pooled["n_slips"],
            "analysed_s": pooled["analysed_s"],
            **{k: pooled[k] for k in ensemble.STATISTICS},
            "core_seconds": core_seconds,
            "wall_time": wall,
            "python_seconds": python_seconds,
            "slips_per_core_hour": rate,
            "hours_for_500_on_2_cores": TARGET_SLIPS / rate / TARGET_CORES,
            "atom_steps_per_slip": work / max(pooled["n_slips"], 1),
            "atom_steps_per_core_second": work / core_seconds,
            "against_reference": ensemble.compare(pooled, ref_pool),
        },
        "speedup": rate / ref_rate,
        "work_ratio": (ref_work / max(ref_pool["n_slips"], 1)) / (work / max(pooled["n_slips"], 1)),
    }
    res = record.write_result(res, args.result, started)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    r, e = res["reference"], res["ensemble"]
    print(
        f"reference {r['folder']}: {r['n_slips']} slips in {r['analysed_s']:.1f} s analysed, "
        f"{r['core_seconds']:.0f} core-s -> {r['slips_per_core_hour']:.1f} slips per core-hour "
        f"({r['hours_for_500_on_2_cores']:.1f} h for 500 on 2 cores), "
        f"{r['atom_steps_per_slip']:.3g} atom-steps per slip"
    )
    for m in e["members"]:
        print(
            f"  seed {m['seed']}: {m['n_slips']} slips in {m['analysed_s']:.1f} s analysed, "
            f"{m['total_time']:.0f} s on one core (measuring {m['measure_time']:.0f} s), mu_eff {m['mu_eff']:.3f}"
        )
    print(
        f"ensemble {e['scene']}: {e['n_slips']} slips, {e['core_seconds']:.0f} core-s -> "
        f"{e['slips_per_core_hour']:.1f} slips per core-hour ({e['hours_for_500_on_2_cores']:.2f} h for 500 "
        f"on 2 cores), {res['speedup']:.1f}x the reference; {e['atom_steps_per_slip']:.3g} atom-steps per slip "
        f"({res['work_ratio']:.1f}x less work per slip)"
    )
    against = e["against_reference"]
    for k in ensemble.STATISTICS:
        lo, hi = r["intervals_95"][k]
        dlo, dhi = against["difference_intervals"][k]
        print(
            f"  f_s {k:<9} ensemble {e[k]:.4g}   reference {r[k]:.4g} [{lo:.4g}, {hi:.4g}]   difference "
            f"{against['difference'][k]:+.3g} [{dlo:+.3g}, {dhi:+.3g}]  {'same' if against[k] else 'DIFFERENT'}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
