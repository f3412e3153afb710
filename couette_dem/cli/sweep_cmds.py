"""Sub-command ``sweep``: a sweep file (axes over any scene key, replicas pooled), or the
shorthand grid of drive velocities x spring constants over a base scene."""

from __future__ import annotations

import argparse

from .args import add_beds, add_bootstrap, add_force_resume, add_json, count, real
from .output import emit


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` to the ``couette-dem`` parser."""
    p = sub.add_parser(
        "sweep",
        help="run and analyse a sweep file, or a grid of drive velocities x spring constants",
        description="SWEEP.toml names a base scene and a [sweep] table of dotted scene keys and their values "
        "(see couette_dem.studies.spec); with --omega and --spring-constant the file is a base scene instead.",
    )
    p.add_argument("file", metavar="SWEEP_OR_SCENE", help="sweep file (TOML), or a base scene with --omega")
    p.add_argument("--omega", type=real(), nargs="+", default=None, metavar="W", help="omega0 values (rad/s)")
    p.add_argument(
        "--spring-constant", type=real(), nargs="+", default=None, metavar="K", help="kappa values (N m/rad)"
    )
    p.add_argument("--out", required=True, help="sweep folder (one folder per point, one run folder per replica)")
    p.add_argument("--jobs", type=count(1), default=1, help="replicas run at once (default 1)")
    p.add_argument(
        "--np",
        type=count(1),
        default=None,
        dest="ranks",
        help="MPI ranks per replica (default: the scene's numerics.ranks)",
    )
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run the replicas on this Dask scheduler")
    p.add_argument("--no-progress", action="store_true", help="no progress display")
    add_bootstrap(p, "the confidence intervals of each point")
    add_force_resume(
        p, force_help="replace an existing sweep folder", resume_help="keep finished replicas, resume killed ones"
    )
    add_json(p, "the table")
    add_beds(p)
    p.set_defaults(func=cmd_sweep)
    s = sub.add_parser(
        "study",
        help="the figures and regime estimates of a sweep folder (Fig. 1, Fig. 2, friction law, Mohr-Coulomb)",
    )
    s.add_argument("folder", help="sweep folder (from couette-dem sweep)")
    add_json(s, "the omega_c estimate and the Mohr-Coulomb fit")
    s.set_defaults(func=cmd_study)


def read_spec(args: argparse.Namespace):
    """The sweep of the command line: a sweep file, or the --omega x --spring-constant shorthand."""
    from couette_dem.common.errors import ConfigError
    from couette_dem.scene import config
    from couette_dem.studies import spec

    if args.omega is None and args.spring_constant is None:
        data, _ = config.read_scene_file(args.file)
        if "sweep" not in data:
            raise ConfigError(
                args.file, "no [sweep] table", "a sweep file, or a base scene with --omega and --spring-constant"
            )
        return spec.read_sweep_file(args.file)
    if args.omega is None or args.spring_constant is None:
        missing = "--omega" if args.omega is None else "--spring-constant"
        raise ConfigError(missing, None, "--omega and --spring-constant are given together, over a base scene")
    base, _ = config.read_scene_file(args.file)
    return spec.grid(base, args.omega, args.spring_constant)


def cmd_sweep(args: argparse.Namespace) -> int:
    from couette_dem.studies.sweep import format_table, run_sweep

    rows = run_sweep(
        read_spec(args),
        args.out,
        jobs=args.jobs,
        ranks=args.ranks,
        force=args.force,
        resume=args.resume,
        scheduler=args.scheduler,
        bootstrap=args.bootstrap,
        seed=args.seed,
        beds=args.beds,
        progress=not (args.no_progress or args.json),
    )
    return emit(rows, args.json, lambda clean: format_table(clean, args.out))


def cmd_study(args: argparse.Namespace) -> int:
    from couette_dem.reports.text import fmt
    from couette_dem.studies.figures import study_report

    report = study_report(args.folder)

    def text(clean: dict) -> str:
        lines = [f"{clean['points']} finished points; figures: {', '.join(clean['figures']) or 'none'}"]
        mc = clean.get("mohr_coulomb")
        if mc:
            lines.append(
                f"Mohr-Coulomb: f_s = {fmt(mc['slope'])} [{fmt(mc['slope_low'])}, {fmt(mc['slope_high'])}] m x M g"
                f" + {fmt(mc['intercept'])} [{fmt(mc['intercept_low'])}, {fmt(mc['intercept_high'])}] N m;"
                f" intercept {'is' if mc['intercept_is_zero'] else 'is not'} zero; mu_eff {fmt(mc.get('mu_eff'))}"
            )
        pooled = (clean.get("omega_c") or {}).get("pooled") or {}
        for name, crit in (pooled.get("criteria") or {}).items():
            lines.append(
                f"omega_c by {name}: {fmt(crit.get('omega_c'))} rad/s, bracket [{fmt(crit.get('omega_low'))}, "
                f"{fmt(crit.get('omega_high'))}]{'' if crit.get('transition') else ' (' + str(crit.get('note')) + ')'}"
            )
        if clean.get("omega_c_note") and clean.get("omega_c"):
            lines.append(f"omega_c: {clean['omega_c_note']}")
        lines += [f"failed point {f['point']} (left out): {f.get('error')}" for f in clean.get("failed") or []]
        return "\n".join(lines)

    return emit(report, args.json, text)
