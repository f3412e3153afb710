"""Sub-commands ``check``, ``run`` and ``sweep``: the plan of a scene, a run, a grid of runs."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from couette_dem.scene import config
from couette_dem.scene.plan import SUMMARY_UNITS, make_plan

from .args import add_force_resume, count


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``check``, ``run`` and ``sweep`` to the ``couette-dem`` parser."""
    p = sub.add_parser("check", help="validate a scene and print its plan (derived quantities; no run)")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("run", help="write the deck, run LIGGGHTS and leave DIR/trace.h5")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--out", required=True, help="run folder")
    p.add_argument(
        "--np",
        type=count(1),
        default=None,
        dest="ranks",
        help="MPI ranks (default: the scene's numerics.ranks; 1 runs without mpirun)",
    )
    add_force_resume(
        p, force_help="replace an existing run folder", resume_help="continue a killed run from its newest restart file"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _beds_option(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("sweep", help="run and analyse a grid of drive velocities x spring constants")
    p.add_argument("scene", help="base scene file (TOML); its drive.omega and drive.spring_constant vary")
    p.add_argument("--omega", type=float, nargs="+", required=True, metavar="W", help="omega0 values (rad/s)")
    p.add_argument(
        "--spring-constant", type=float, nargs="+", required=True, metavar="K", help="kappa values (N m/rad)"
    )
    p.add_argument("--out", required=True, help="sweep folder (one run folder per point)")
    p.add_argument("--jobs", type=count(1), default=1, help="points run at once (default 1)")
    p.add_argument(
        "--np",
        type=count(1),
        default=None,
        dest="ranks",
        help="MPI ranks per point (default: the scene's numerics.ranks)",
    )
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run the points on this Dask scheduler")
    p.add_argument("--bootstrap", type=count(0), default=200, help="bootstrap resamples of each analysis")
    add_force_resume(
        p, force_help="replace an existing sweep folder", resume_help="keep finished points, resume killed ones"
    )
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    _beds_option(p)
    p.set_defaults(func=cmd_sweep)


def _beds_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--beds",
        default=None,
        metavar="DIR",
        help="store of prepared beds (default: $COUETTE_DEM_BEDS or ~/.cache/couette_dem/beds)",
    )


def cmd_check(args: argparse.Namespace) -> int:
    from couette_dem.bench.cost_model import predict

    plan = make_plan(config.load_scene(args.scene))
    summary = plan.summary()
    cost = predict(plan)
    summary.update(
        predicted_bed_wall_time=cost["bed"],
        predicted_measure_wall_time=cost["measure"],
        predicted_wall_time=cost["total"],
        predicted_atom_steps_per_s=cost["rate"],
        cost_model=cost["source"],
    )
    if plan.has_grains:
        from couette_dem.stats.shape import decision_time

        need = decision_time(plan.spring_period)
        summary.update(shape_decision_effective_samples=need["effective_samples"], shape_decision_time=need["time"])
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        width = max(map(len, summary))
        for key, value in summary.items():
            shown = f"{value:.6g}" if isinstance(value, float) else str(value)
            print(f"{key:<{width}}  {shown} {SUMMARY_UNITS.get(key, '')}".rstrip())
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from couette_dem.runs.run import run_scene

    data, text = config.read_scene_file(args.scene)
    scene = config.scene_from_dict(data, source=args.scene)
    outcome = run_scene(
        scene,
        args.out,
        scene_text=text,
        ranks=args.ranks,
        force=args.force,
        resume=args.resume,
        progress=not args.no_progress,
        beds=args.beds,
    )
    print(f"trace: {outcome.trace_path}")
    if outcome.wall_time > 0:
        print(f"engine wall time {outcome.wall_time:.1f} s, {outcome.atom_steps_per_second:.3g} atom-steps/s")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from couette_dem.studies.sweep import COLUMNS, run_sweep

    base, _ = config.read_scene_file(args.scene)
    config.scene_from_dict(base, source=args.scene)  # the base must be valid on its own
    rows = run_sweep(
        base,
        args.omega,
        args.spring_constant,
        args.out,
        jobs=args.jobs,
        ranks=args.ranks,
        force=args.force,
        resume=args.resume,
        scheduler=args.scheduler,
        bootstrap=args.bootstrap,
        beds=args.beds,
    )
    if args.json:
        print(json.dumps(rows, indent=2, default=float))
        return 0
    keys = ["point", "mean_torque", "std_torque", "skewness", "lognormal_f0", "preferred", "n_slips"]
    print("  ".join(f"{k:>14}" for k in keys))
    for row in rows:
        cells = [row[k] for k in keys]
        print("  ".join(f"{c:>14.5g}" if isinstance(c, float) else f"{c!s:>14}" for c in cells))
    print(
        f"table: {Path(args.out) / 'sweep.csv'} (units: "
        + ", ".join(f"{k} {u}" for k, u in COLUMNS.items() if u != "-")
        + ")"
    )
    return 0
