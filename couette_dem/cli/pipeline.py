"""Sub-commands ``check`` and ``run``: derived quantities of a scene, and a whole run."""

import json
from pathlib import Path

from .. import config, derived
from ..errors import ConfigError


def register(sub):
    p = sub.add_parser("check", help="validate a scene and print its derived quantities (no run)")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("run", help="write the deck, run LIGGGHTS and leave DIR/trace.h5")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--out", required=True, help="run folder")
    p.add_argument("--np", type=int, default=None, dest="ranks",
                   help="MPI ranks (overrides numerics.ranks; 1 runs without mpirun)")
    p.add_argument("--resume", action="store_true", help="continue a killed run from its newest restart file")
    p.add_argument("--force", action="store_true", help="replace an existing run folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)


#: units of the keys printed by ``check``
UNITS = {
    "grain_mass": "kg", "rayleigh_time": "s", "timestep": "s", "plate_mass": "kg",
    "plate_moment_of_inertia": "kg m2", "plate_bead_mass_mean": "kg", "normal_load": "N",
    "spring_period": "s", "expected_sliding_torque": "N m",
}


def cmd_check(args):
    scene = config.load_scene(args.scene)
    summary = derived.summary(scene)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        width = max(map(len, summary))
        for key, value in summary.items():
            shown = f"{value:.6g}" if isinstance(value, float) else str(value)
            print(f"{key:<{width}}  {shown} {UNITS.get(key, '')}".rstrip())
    return 0


def cmd_run(args):
    from ..simulation import run_scene

    if args.resume and args.force:
        raise ConfigError("--force", True, "cannot be combined with --resume")
    scene = config.load_scene(args.scene)
    text = Path(args.scene).read_text()
    outcome = run_scene(scene, args.out, scene_text=text, ranks=args.ranks, force=args.force,
                        resume=args.resume, progress=not args.no_progress)
    print(f"trace: {outcome.trace_path}")
    if outcome.wall_time > 0:
        print(f"engine wall time {outcome.wall_time:.1f} s, {outcome.atom_steps_per_second:.3g} atom-steps/s")
    return 0
