"""Sub-commands ``check`` (a scene's plan and the machine's settings) and ``run`` (one run)."""

from __future__ import annotations

import argparse

from .args import add_beds, add_force_resume, add_json, count
from .output import emit


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``check`` and ``run`` to the ``couette-dem`` parser."""
    p = sub.add_parser(
        "check",
        help="validate a scene and print its plan (derived quantities; no run) and the machine's settings",
        description="The plan of SCENE (derived quantities, predicted wall time) and the settings of "
        "this machine: the engine and MPI launcher commands, the bed store and the cache "
        "(each from its environment variable, else its default). Without SCENE, the settings only.",
    )
    p.add_argument(
        "scene",
        nargs="?",
        default=None,
        help="scene file (TOML), or a sweep file (every point checked; its cost: sweep --plan); "
        "without it only the settings",
    )
    add_json(p, "the plan and the settings")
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
    add_beds(p)
    add_json(p, "the run's outcome (folder, trace, wall time in s, atom-steps per s)")
    p.set_defaults(func=cmd_run)


def cmd_check(args: argparse.Namespace) -> int:
    from couette_dem.presentation.plan_text import plan_rows, settings_rows
    from couette_dem.presentation.text import table
    from couette_dem.studies.scene_plan import check_report

    if args.scene is not None and _is_sweep_file(args.scene):
        return _check_sweep(args)

    def text(report: dict) -> str:
        plan = {k: v for k, v in report.items() if k != "settings"}
        return table(plan_rows(plan) + ([("", "")] if plan else []) + settings_rows(report["settings"]))

    return emit(check_report(args.scene), args.json, text)


def _is_sweep_file(path: str) -> bool:
    """Whether ``path`` reads as TOML with a [sweep] table (anything else is checked as a scene)."""
    from pathlib import Path

    from couette_dem.common.errors import CouetteError
    from couette_dem.scene import config

    try:
        return "sweep" in config.parse_toml(config.read_text(Path(path), "scene file"), source=path)
    except (CouetteError, OSError):  # the scene check says what is wrong with it
        return False


def _check_sweep(args: argparse.Namespace) -> int:
    """``check SWEEP.toml``: every point's scenes checked and planned, as ``sweep`` does first."""
    from couette_dem.studies.sweep_file import read_sweep_file

    spec = read_sweep_file(args.scene)
    report = {
        "sweep_file": args.scene,
        "points": len(spec.points),
        "listed_runs": sum(len(p.scenes) for p in spec.points),
        "swept": spec.swept_keys,
        "until": None if spec.until is None else spec.until.target,
        "branched": spec.branch is not None,
    }
    return emit(
        report,
        args.json,
        lambda r: (
            f"{r['sweep_file']}: valid; {r['points']} points, {r['listed_runs']} runs listed, swept "
            f"{', '.join(r['swept'])}; its cost before anything runs: couette-dem sweep {r['sweep_file']} --plan"
        ),
    )


def cmd_run(args: argparse.Namespace) -> int:
    from couette_dem.presentation.plan_text import run_lines
    from couette_dem.runs.run import run_scene
    from couette_dem.scene import config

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
    record = {
        "folder": outcome.folder,
        "trace": outcome.trace_path,
        "wall_time_s": outcome.wall_time,
        "atom_steps": outcome.atom_steps,
        "atom_steps_per_s": outcome.atom_steps_per_second,
        "resumed_from_step": outcome.resumed_from_step,
    }
    return emit(record, args.json, run_lines)
