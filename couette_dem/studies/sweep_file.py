"""Sweep files read: a base scene and axes over any dotted scene key, or the command line's grid.

A sweep file (TOML) names its base scene and its axes::

    base = "stickslip.toml"            # relative to the sweep file
    mode = "grid"                      # or "zip" or "one_at_a_time"; default "grid"

    [sweep]
    "drive.omega" = [0.01, 0.03, 0.1]
    "drive.spring_constant" = [0.5, 2.0]
    "run.seed" = [1, 2, 3]

    [set]                              # optional: fixed values that replace the base's
    "run.measure_time" = 4.0

    [branch]                           # optional: replicas after a point's first seed branch
    perturbation = 1e-3                # from its run (see couette_dem.runs.branch)
    skip = "auto"                      # s left out of each branch, or "auto" (measured)

    [beds]                             # optional: points that differ in these swept keys get
    distinct_by = ["drive.spring_constant"]  # prepared beds of their own (prepare.seed_offset)

    [until]                            # optional: run each point until its answer is decided
    target = "shape"                   # or "skew_sign" or "f_s"
    f_s_relative_half_width = 0.05     # with target "f_s": half-width of f_s's interval / f_s
    budget_core_seconds = 3600.0       # and/or budget_simulated_seconds
    max_replicas = 8
    [until.base]                       # optional, mode "one_at_a_time": the base point's own
    budget_core_seconds = 14400.0      # budget (every knob's change is measured from it)
    max_replicas = 32

    [slurm]                            # optional: how --slurm runs it (couette_dem.studies.slurm)
    jobs = 8
    replicas_per_job = 2

Unquoted dotted keys (``drive.omega = [...]``, which TOML reads as nested tables) mean the
same. :func:`read_sweep_file` checks the file's keys and tables, applies ``[set]`` to the base
and expands the axes (:func:`couette_dem.studies.spec.expand`: what ``mode``, a point, a replica
and ``[branch]`` mean); :func:`read_sweep` is what ``couette-dem sweep`` reads, a sweep file or a
base scene with ``--omega`` and ``--spring-constant`` (:func:`grid`).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from couette_dem.common.errors import ConfigError
from couette_dem.scene import config
from couette_dem.studies import knobs as knob_mode
from couette_dem.studies import slurm as slurm_options
from couette_dem.studies.replica_tables import read_beds, read_branch, read_until
from couette_dem.studies.spec import SEED_KEY, SweepSpec, check_axes, check_key, expand, set_key


def read_sweep_file(path: str | Path) -> SweepSpec:
    """Read and expand a sweep file (see the module docstring); ConfigError on a bad field."""
    path = Path(path)
    source = str(path)
    data = config.parse_toml(config.read_text(path, "sweep file"), source=source)
    known = {"base", "beds", "branch", "mode", "set", "slurm", "sweep", "until"}
    for key, value in data.items():
        if key not in known:
            raise ConfigError(f"{source}: {key}", value, f"unknown key; allowed: {', '.join(sorted(known))}")
    if not isinstance(data.get("base"), str):
        raise ConfigError(f"{source}: base", data.get("base"), "the base scene file, a path relative to the sweep file")
    base_path = path.parent / data["base"]
    try:
        found = base_path.resolve().is_file()
    except (OSError, ValueError) as err:  # a name too long for the system, or one with a NUL
        why = err.strerror if isinstance(err, OSError) else str(err)
        raise ConfigError(f"{source}: base", data["base"], f"an existing scene file ({why})") from None
    if not found:
        raise ConfigError(f"{source}: base", data["base"], f"an existing scene file (looked for {base_path.resolve()})")
    base, _ = config.read_scene_file(base_path)
    if "sweep" in base or "base" in base:
        raise ConfigError(f"{source}: base", data["base"], "a scene file, not a sweep file (sweeps do not chain)")
    fixed = data.get("set", {})
    if not isinstance(fixed, dict):
        raise ConfigError(f"{source}: [set]", fixed, "a table of dotted scene keys and their values")
    for key, value in knob_mode.flatten(fixed).items():
        check_key(key, source, "set")
        set_key(base, key, value)
    table = data.get("sweep")
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [sweep]", table, "a table of dotted scene keys and their lists of values")
    table = dict(table)
    mode = table.pop("mode", None)
    if mode is not None and "mode" in data and data["mode"] != mode:
        raise ConfigError(f"{source}: mode", [data["mode"], mode], "one mode, given once")
    mode = data.get("mode", mode or "grid")
    knobs = None
    if mode == knob_mode.MODE:
        axes, knobs = knob_mode.split_knobs(table, source, SEED_KEY)
    else:
        axes = knob_mode.flatten(table)
    check_axes(axes, mode, source, knobs)  # a misspelt axis is named before the tables that name the axes
    until, branch = read_until(data.get("until"), source), read_branch(data.get("branch"), source)
    if until is not None and until.base is not None and mode != knob_mode.MODE:
        raise ConfigError(f"{source}: until.base", data["until"]["base"], f"only in a {knob_mode.MODE!r} sweep")
    distinct = read_beds(data.get("beds"), [k for k in axes if k != SEED_KEY], source)
    on_slurm = None if "slurm" not in data else slurm_options.read_table(data["slurm"], source)
    spec = expand(base, axes, mode, until=until, branch=branch, source=source, beds_distinct_by=distinct, knobs=knobs)
    return replace(spec, slurm=on_slurm)


def grid(base: dict, omegas: list, spring_constants: list) -> SweepSpec:
    """The command-line shorthand: ``drive.omega`` (rad/s) crossed with ``drive.spring_constant``
    (N m/rad)."""
    if not omegas or not spring_constants:
        raise ConfigError(
            "--omega / --spring-constant", (list(omegas), list(spring_constants)), "need at least one value each"
        )
    for flag, values in (("--omega", omegas), ("--spring-constant", spring_constants)):
        if len(set(values)) != len(values):
            raise ConfigError(flag, list(values), "values must be distinct")
    axes = {"drive.omega": [float(w) for w in omegas], "drive.spring_constant": [float(k) for k in spring_constants]}
    return expand(base, axes, "grid", source="--omega x --spring-constant")


def read_sweep(path: str | Path, omegas: list | None = None, spring_constants: list | None = None) -> SweepSpec:
    """The sweep ``couette-dem sweep`` reads: the sweep file ``path``, or with ``omegas`` (rad/s)
    and ``spring_constants`` (N m/rad) their :func:`grid` over the base scene ``path``.

    Raises
    ------
    ConfigError
        A file without ``[sweep]`` and without both lists, one list without the other, or a bad field.
    """
    if omegas is None and spring_constants is None:
        data, _ = config.read_scene_file(path)
        if "sweep" not in data:
            raise ConfigError(
                str(path), "no [sweep] table", "a sweep file, or a base scene with --omega and --spring-constant"
            )
        return read_sweep_file(path)
    if omegas is None or spring_constants is None:
        missing = "--omega" if omegas is None else "--spring-constant"
        raise ConfigError(missing, None, "--omega and --spring-constant are given together, over a base scene")
    return grid(config.read_scene_file(path)[0], omegas, spring_constants)
