"""Sub-command ``sweep``: a grid of drive velocities x spring constants, run and analysed."""

from __future__ import annotations

import argparse

from .args import add_beds, add_bootstrap, add_force_resume, add_json, count, real
from .output import emit


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` to the ``couette-dem`` parser."""
    p = sub.add_parser("sweep", help="run and analyse a grid of drive velocities x spring constants")
    p.add_argument("scene", help="base scene file (TOML); its drive.omega and drive.spring_constant vary")
    p.add_argument("--omega", type=real(), nargs="+", required=True, metavar="W", help="omega0 values (rad/s)")
    p.add_argument(
        "--spring-constant", type=real(), nargs="+", required=True, metavar="K", help="kappa values (N m/rad)"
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
    add_bootstrap(p, "the confidence intervals of each point's analysis")
    add_force_resume(
        p, force_help="replace an existing sweep folder", resume_help="keep finished points, resume killed ones"
    )
    add_json(p, "the table")
    add_beds(p)
    p.set_defaults(func=cmd_sweep)


def cmd_sweep(args: argparse.Namespace) -> int:
    from couette_dem.scene import config
    from couette_dem.studies.sweep import format_table, run_sweep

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
        seed=args.seed,
        beds=args.beds,
    )
    return emit(rows, args.json, lambda clean: format_table(clean, args.out))
