"""Sub-command ``sweep``: a sweep file (axes over any scene key, replicas pooled), or the
shorthand grid of drive velocities x spring constants over a base scene."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from .args import add_beds, add_bootstrap, add_force_resume, add_json, count, real
from .output import emit


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` to the ``couette-dem`` parser."""
    p = sub.add_parser(
        "sweep",
        help="run and analyse a sweep file, or a grid of drive velocities x spring constants",
        description="SWEEP.toml names a base scene and a [sweep] table of dotted scene keys and their values "
        "(see couette_dem.studies.sweep_file); with --omega and --spring-constant the file is a base scene instead.",
    )
    p.add_argument("file", metavar="SWEEP_OR_SCENE", help="sweep file (TOML), or a base scene with --omega")
    p.add_argument("--omega", type=real(), nargs="+", default=None, metavar="W", help="omega0 values (rad/s)")
    p.add_argument(
        "--spring-constant", type=real(), nargs="+", default=None, metavar="K", help="kappa values (N m/rad)"
    )
    p.add_argument("--out", default=None, help="sweep folder (a folder per point, a run folder per replica)")
    p.add_argument("--plan", action="store_true", help="print the predicted cost (core-hours, wall time); run nothing")
    p.add_argument(
        "--repool",
        action="store_true",
        help="pool the --out folder's finished replicas again (this version's columns); run nothing",
    )
    p.add_argument(
        "--jobs", type=count(1), default=None, help="replicas run at once (default 1); with --slurm, Slurm jobs"
    )
    p.add_argument(
        "--np",
        type=count(1),
        default=None,
        dest="ranks",
        help="MPI ranks per replica (default: the scene's numerics.ranks)",
    )
    p.add_argument("--cores", type=count(1), metavar="N", help="with --plan: the allocation's cores (not with --jobs)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run the replicas on this Dask scheduler")
    _add_slurm(p)
    p.add_argument("--no-progress", action="store_true", help="no progress display")
    add_bootstrap(p, "the confidence intervals of each point")
    add_force_resume(
        p, force_help="replace an existing sweep folder", resume_help="keep finished replicas, resume killed ones"
    )
    add_json(p, "the table")
    add_beds(p)
    p.set_defaults(func=cmd_sweep)


#: the options of --slurm beside --jobs and --np: metavar, type, help
SLURM_OPTIONS: dict[str, tuple[str, Callable[[str], Any], str]] = {
    "replicas_per_job": (
        "K",
        count(1),
        "replicas one Slurm job (or, with --plan, one of --jobs) runs at once (default 1)",
    ),
    "partition": ("P", str, "sbatch -p (default: the cluster's default partition)"),
    "account": ("A", str, "sbatch -A"),
    "walltime": ("T", str, "sbatch -t, e.g. 04:00:00 (default: the partition's)"),
    "memory": ("M", str, "sbatch --mem of a job, e.g. 16GB (default: the plans' prediction)"),
}


def _add_slurm(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--slurm",
        action="store_true",
        help="run the replicas on Slurm jobs (dask-jobqueue, sbatch); options also from the file's [slurm] table",
    )
    for name, (metavar, kind, text) in SLURM_OPTIONS.items():
        p.add_argument("--" + name.replace("_", "-"), type=kind, default=None, metavar=metavar, help=text)


def slurm_options(args: argparse.Namespace, spec):
    """The command line's Slurm options over the sweep file's [slurm] table; None without --slurm."""
    from couette_dem.studies.slurm import command_line

    given = {name: getattr(args, name) for name in SLURM_OPTIONS}
    return command_line(args.slurm, spec.slurm, jobs=args.jobs, np=args.ranks, **given)


def read_spec(args: argparse.Namespace):
    """The sweep of the command line: a sweep file, or the --omega x --spring-constant shorthand."""
    from couette_dem.studies import sweep_file

    return sweep_file.read_sweep(args.file, args.omega, args.spring_constant)


def cmd_sweep(args: argparse.Namespace) -> int:
    from couette_dem.common.errors import ConfigError
    from couette_dem.studies.sweep import format_table, run_sweep

    if args.plan:
        return cmd_plan(args)
    if args.cores is not None:
        raise ConfigError("--cores", args.cores, "an allocation to plan for: given with --plan only")
    if args.replicas_per_job is not None and not args.slurm:
        raise ConfigError("--replicas-per-job", args.replicas_per_job, "given with --plan or --slurm only")
    if args.out is None:
        raise ConfigError("--out", None, "the sweep folder to run in (or --plan, to run nothing)")
    spec = read_spec(args)
    if args.repool:
        from couette_dem.studies.sweep import repool

        rows = repool(spec, args.out, bootstrap=args.bootstrap, seed=args.seed)
        return emit(rows, args.json, lambda clean: format_table(clean, args.out))
    rows = run_sweep(
        spec,
        args.out,
        jobs=args.jobs or 1,
        ranks=args.ranks,
        slurm=slurm_options(args, spec),
        force=args.force,
        resume=args.resume,
        scheduler=args.scheduler,
        bootstrap=args.bootstrap,
        seed=args.seed,
        beds=args.beds,
        progress=not (args.no_progress or args.json),
    )
    return emit(rows, args.json, lambda clean: format_table(clean, args.out))


def cmd_plan(args: argparse.Namespace) -> int:
    """``sweep --plan``: the sweep's predicted cost on the allocation of the command line; no engine
    starts and nothing is written (``--out``, ``--resume`` and ``--force`` are not used)."""
    from couette_dem.presentation.plan_text import sweep_plan_text
    from couette_dem.studies.allocation import allocation
    from couette_dem.studies.sweep_plan import plan_sweep

    spec = read_spec(args)
    where = allocation(args.cores, args.jobs, args.ranks, args.replicas_per_job, spec=spec)
    plan = plan_sweep(spec, allocation_=where, beds=args.beds)
    return emit(plan.as_dict(), args.json, sweep_plan_text)
