"""Sweep files: a base scene and axes over any dotted scene key, expanded into checked points.

A sweep file (TOML) names its base scene and its axes::

    base = "stickslip.toml"            # relative to the sweep file
    mode = "grid"                      # or "zip"; default "grid"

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

    [slurm]                            # optional: how --slurm runs it (couette_dem.studies.slurm)
    jobs = 8
    replicas_per_job = 2

Unquoted dotted keys (``drive.omega = [...]``, which TOML reads as nested tables) mean the
same. ``grid`` crosses the axes; ``zip`` pairs their i-th values (all axes of one length).
Scenes that differ only in ``run.seed`` are one **point** with several **replicas**, whose
samples :mod:`couette_dem.studies.pooling` pools. With ``[branch]``, a point's first seed is
its **trunk** (its own bed and start-up transient) and every later seed a **branch** of it:
the trunk's state at its end, every grain kicked (:mod:`couette_dem.runs.branch`), its first
``skip`` seconds left out (``"auto"``: the decorrelation time of the point's branches,
:mod:`couette_dem.studies.branching`, or the MSER transient where that is later). Every
replica's scene is checked, and every point's plan made, before any engine starts
(:func:`expand`).
"""

from __future__ import annotations

import copy
import itertools
import math
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from couette_dem.common.errors import ConfigError
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan
from couette_dem.scene.sections import SECTIONS
from couette_dem.studies import slurm as slurm_options

#: the swept key whose values are replicas of one point
SEED_KEY = "run.seed"
MODES = ("grid", "zip")
TARGETS = ("shape", "skew_sign", "f_s")
#: keys of the [until] table, with what each allows
UNTIL_KEYS = {
    "target": f"one of {', '.join(TARGETS)}",
    "f_s_relative_half_width": "a number in (0, 1): the half-width of f_s's interval over f_s",
    "budget_core_seconds": "a number > 0: core-seconds (wall time x ranks) a point may spend",
    "budget_simulated_seconds": "a number > 0: simulated seconds of measuring a point may spend",
    "max_replicas": "an integer in [1, 1000]",
}


@dataclass(frozen=True)
class Until:
    """When a point has run enough: its target and its budget (see the module docstring).

    Attributes
    ----------
    target : str
        "shape" (the shape verdict of |f_r| is decided: log-normal, reflected log-normal or
        Gaussian), "skew_sign" (the sign of |f_r|'s skewness is decided, or its verdict is) or
        "f_s" (the interval of the mean static torque is narrow enough).
    f_s_relative_half_width : float
        With target "f_s": the half-width of the 95 % interval of mean f_s over mean f_s, -.
    budget_core_seconds : float or None
        Core-seconds (measuring wall time x ranks, s) a point may spend in all.
    budget_simulated_seconds : float or None
        Simulated measuring time a point may spend in all, s.
    max_replicas : int
        Replicas a point may have in all.
    """

    target: str = "shape"
    f_s_relative_half_width: float = 0.05
    budget_core_seconds: float | None = None
    budget_simulated_seconds: float | None = None
    max_replicas: int = 16


#: keys of the [beds] table, with what each allows
BEDS_KEYS = {"distinct_by": "a list of swept dotted keys: points that differ in them get beds of their own"}
#: prepare.seed_offset between the beds of two values of the [beds] keys (beyond any run.seed a sweep adds)
BED_SEED_STRIDE = 1_000_000


def _beds(table: Any, axes: dict[str, list], source: str) -> list[str]:
    """The [beds] table's ``distinct_by`` keys, each a swept key other than run.seed."""
    if table is None:
        return []
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [beds]", table, "a table")
    for key, value in table.items():
        if key not in BEDS_KEYS:
            raise ConfigError(f"{source}: beds.{key}", value, f"unknown key; allowed: {', '.join(BEDS_KEYS)}")
    keys = table.get("distinct_by", [])
    swept = [k for k in axes if k != SEED_KEY]
    if not isinstance(keys, list) or not all(isinstance(k, str) and k in swept for k in keys):
        raise ConfigError(f"{source}: beds.distinct_by", keys, f"a list of swept keys ({', '.join(swept)})")
    return keys


#: keys of the [branch] table, with what each allows
BRANCH_KEYS = {
    "perturbation": "a number in (0, 0.1]: the kick's rms per velocity component over the plate-edge speed",
    "skip": "'auto' or a number >= 0: seconds of each branch left out",
}


@dataclass(frozen=True)
class Branch:
    """How a point's later replicas branch from its first (see the module docstring).

    Attributes
    ----------
    perturbation : float
        Standard deviation of the kick per velocity component over the plate-edge speed, -.
    skip : float or str
        Seconds left out at the start of each branch, or "auto".
    """

    perturbation: float = 1e-3
    skip: float | str = "auto"


def _branch(table: Any, source: str) -> Branch | None:
    if table is None:
        return None
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [branch]", table, "a table")
    for key, value in table.items():
        if key not in BRANCH_KEYS:
            raise ConfigError(f"{source}: branch.{key}", value, f"unknown key; allowed: {', '.join(BRANCH_KEYS)}")
    branch = Branch(**table)
    if not (_number(branch.perturbation) and 0 < branch.perturbation <= 0.1):
        raise ConfigError(f"{source}: branch.perturbation", branch.perturbation, BRANCH_KEYS["perturbation"])
    if not (branch.skip == "auto" or (_number(branch.skip) and float(branch.skip) >= 0)):
        raise ConfigError(f"{source}: branch.skip", branch.skip, BRANCH_KEYS["skip"])
    return branch


@dataclass(frozen=True)
class Point:
    """One point of a sweep: the swept values it takes and its replicas' scenes.

    Attributes
    ----------
    name : str
        Folder name of the point in the sweep folder.
    values : dict
        Swept dotted key -> value (``run.seed`` excluded).
    scenes : dict
        Seed -> scene dict (TOML tables) of each replica listed in the sweep file.
    """

    name: str
    values: dict[str, Any]
    scenes: dict[int, dict] = field(default_factory=dict)

    @property
    def seeds(self) -> list[int]:
        return list(self.scenes)

    def scene_for(self, seed: int) -> dict:
        """The scene dict of a replica of this point with seed ``seed`` (listed or added)."""
        data = copy.deepcopy(next(iter(self.scenes.values())))
        data.setdefault("run", {})["seed"] = int(seed)
        return data


@dataclass(frozen=True)
class SweepSpec:
    """A sweep, expanded and checked.

    Attributes
    ----------
    base : dict
        The base scene (TOML tables).
    axes : dict
        Dotted key -> list of values, in the sweep file's order.
    mode : str
        "grid" or "zip".
    points : list of Point
        In the order of the axes' expansion (first axis slowest).
    until : Until or None
        The points' target and budget, None to run the listed replicas only.
    branch : Branch or None
        How later replicas branch from a point's first, None for independent replicas.
    source : str
        The sweep file (or a description of a command-line sweep), for messages.
    slurm : SlurmOptions or None
        The sweep file's ``[slurm]`` table, used with ``--slurm`` (the command line's options win).
    """

    base: dict
    axes: dict[str, list]
    mode: str
    points: list[Point]
    until: Until | None = None
    source: str = "sweep"
    branch: Branch | None = None
    slurm: slurm_options.SlurmOptions | None = None

    @property
    def swept_keys(self) -> list[str]:
        """The dotted keys that name a point's columns (``run.seed`` excluded)."""
        return [k for k in self.axes if k != SEED_KEY]

    def as_dict(self) -> dict:
        """The spec as JSON-ready tables (what ``sweep_spec.json`` keeps)."""
        return {
            "source": self.source,
            "mode": self.mode,
            "axes": self.axes,
            "until": None if self.until is None else vars(self.until),
            "branch": None if self.branch is None else vars(self.branch),
            "slurm": None if self.slurm is None else self.slurm.as_dict(),
            "points": {p.name: {"values": p.values, "seeds": p.seeds} for p in self.points},
        }


def _flatten(table: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def _check_key(key: str, source: str, table: str = "sweep") -> None:
    parts = key.split(".")
    where = f"{source}: [{table}] {key!r}"
    if len(parts) != 2 or parts[0] not in SECTIONS:
        raise ConfigError(where, key, f"a dotted scene key 'section.key', section one of {', '.join(SECTIONS)}")
    known = {f.name for f in fields(SECTIONS[parts[0]])}
    if parts[1] not in known:
        raise ConfigError(where, key, f"a key of [{parts[0]}]: {', '.join(sorted(known))}")


def _check_axes(axes: dict, mode: str, source: str) -> None:
    if not axes:
        raise ConfigError(f"{source}: [sweep]", axes, "at least one axis: a dotted scene key and its list of values")
    if mode not in MODES:
        raise ConfigError(f"{source}: mode", mode, f"one of {', '.join(MODES)}")
    for key, values in axes.items():
        _check_key(key, source)
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{source}: [sweep] {key!r}", values, "a non-empty list of values")
    if mode == "zip" and len({len(v) for v in axes.values()}) > 1:
        lengths = {k: len(v) for k, v in axes.items()}
        raise ConfigError(f"{source}: [sweep]", lengths, "with mode 'zip', every axis has the same number of values")


def _until(table: Any, source: str) -> Until | None:
    if table is None:
        return None
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [until]", table, "a table")
    for key, value in table.items():
        if key not in UNTIL_KEYS:
            raise ConfigError(f"{source}: until.{key}", value, f"unknown key; allowed: {', '.join(UNTIL_KEYS)}")
    until = Until(**table)
    checks = {
        "target": until.target in TARGETS,
        "f_s_relative_half_width": _number(until.f_s_relative_half_width) and 0 < until.f_s_relative_half_width < 1,
        "budget_core_seconds": until.budget_core_seconds is None
        or (_number(until.budget_core_seconds) and until.budget_core_seconds > 0),
        "budget_simulated_seconds": until.budget_simulated_seconds is None
        or (_number(until.budget_simulated_seconds) and until.budget_simulated_seconds > 0),
        "max_replicas": isinstance(until.max_replicas, int)
        and not isinstance(until.max_replicas, bool)
        and 1 <= until.max_replicas <= 1000,
    }
    for key, ok in checks.items():
        if not ok:
            raise ConfigError(f"{source}: until.{key}", getattr(until, key), UNTIL_KEYS[key])
    if until.budget_core_seconds is None and until.budget_simulated_seconds is None:
        raise ConfigError(
            f"{source}: [until]", table, "a budget: budget_core_seconds or budget_simulated_seconds (or both)"
        )
    return until


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _label(value: Any) -> str:
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return re.sub(r"[^A-Za-z0-9.+-]", "-", text)


def point_name(values: dict[str, Any]) -> str:
    """Folder name of a point from its swept values, e.g. ``omega0.1_spring_constant5``: each key
    by its last part (its whole dotted path where two axes share a last part), then its value."""
    if not values:
        return "point"
    last = [k.split(".")[-1] for k in values]
    names = [s if last.count(s) == 1 else k.replace(".", "-") for k, s in zip(values, last)]
    return "_".join(f"{n}{_label(v)}" for n, v in zip(names, values.values()))


def _set(data: dict, key: str, value: Any) -> None:
    section, name = key.split(".")
    data.setdefault(section, {})[name] = value


def _combinations(axes: dict[str, list], mode: str) -> list[dict[str, Any]]:
    keys = list(axes)
    rows = zip(*axes.values()) if mode == "zip" else itertools.product(*axes.values())
    return [dict(zip(keys, row)) for row in rows]


def _check_point(name: str, data: dict) -> None:
    try:
        make_plan(config.scene_from_dict(data, source=name))  # its derived numbers are checked on its plan
    except ConfigError as err:
        raise ConfigError(f"sweep point {name}: {err.field}", err.value, err.allowed) from err


def expand(
    base: dict,
    axes: dict[str, list],
    mode: str = "grid",
    *,
    until: Until | None = None,
    branch: Branch | None = None,
    source: str = "sweep",
    beds_distinct_by: list[str] | None = None,
) -> SweepSpec:
    """Expand ``base`` over ``axes`` into checked points (see the module docstring).

    Parameters
    ----------
    base : dict
        The base scene (TOML tables).
    axes : dict
        Dotted scene key -> non-empty list of values.
    mode : str
        "grid" (product of the axes) or "zip" (their i-th values together).
    until : Until, optional
        Target and budget of every point.
    branch : Branch, optional
        Branch a point's later replicas from its first.
    source : str
        Name used in messages.
    beds_distinct_by : list of str, optional
        Swept keys whose values each get prepared beds of their own: the k-th distinct
        combination of their values sets ``prepare.seed_offset = k * BED_SEED_STRIDE``.

    Raises
    ------
    ConfigError
        Naming the sweep key or the point and its field, for the first invalid one, before any
        engine starts; also when two replicas of one point repeat a seed.
    """
    _check_axes(axes, mode, source)
    config.scene_from_dict(base, source=f"{source}: base")  # the base must be valid on its own
    points: dict[str, Point] = {}
    bed_groups: dict[tuple, int] = {}
    for combo in _combinations(axes, mode):
        values = {k: v for k, v in combo.items() if k != SEED_KEY}
        data = copy.deepcopy(base)
        for key, value in combo.items():
            _set(data, key, value)
        if beds_distinct_by:
            group = bed_groups.setdefault(tuple(combo[k] for k in beds_distinct_by), len(bed_groups))
            _set(data, "prepare.seed_offset", group * BED_SEED_STRIDE)
        seed = data.get("run", {}).get("seed", 1)
        name = point_name(values)
        point = points.setdefault(name, Point(name, values))
        if point.values != values:
            raise ConfigError(f"{source}: [sweep]", [point.values, values], "values that give distinct point names")
        if seed in point.scenes:
            raise ConfigError(f"{source}: point {name}: run.seed", seed, "distinct seeds within a point")
        try:
            config.scene_from_dict(data, source=f"{name} seed {seed}")
        except ConfigError as err:
            raise ConfigError(f"sweep point {name} (seed {seed}): {err.field}", err.value, err.allowed) from err
        point.scenes[seed] = data
    for point in points.values():
        _check_point(point.name, next(iter(point.scenes.values())))
    return SweepSpec(base, {k: list(v) for k, v in axes.items()}, mode, list(points.values()), until, source, branch)


def read_sweep_file(path: str | Path) -> SweepSpec:
    """Read and expand a sweep file (see the module docstring); ConfigError on a bad field."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ConfigError("sweep file", source, f"a readable TOML file ({err.strerror})") from err
    data = config.parse_toml(text, source=source)
    known = {"base", "beds", "branch", "mode", "set", "slurm", "sweep", "until"}
    for key, value in data.items():
        if key not in known:
            raise ConfigError(f"{source}: {key}", value, f"unknown key; allowed: {', '.join(sorted(known))}")
    if not isinstance(data.get("base"), str):
        raise ConfigError(f"{source}: base", data.get("base"), "the base scene file, a path relative to the sweep file")
    base_path = (path.parent / data["base"]).resolve()
    if not base_path.is_file():
        raise ConfigError(f"{source}: base", data["base"], f"an existing scene file (looked for {base_path})")
    base, _ = config.read_scene_file(base_path)
    fixed = data.get("set", {})
    if not isinstance(fixed, dict):
        raise ConfigError(f"{source}: [set]", fixed, "a table of dotted scene keys and their values")
    for key, value in _flatten(fixed).items():
        _check_key(key, source, "set")
        _set(base, key, value)
    table = data.get("sweep")
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [sweep]", table, "a table of dotted scene keys and their lists of values")
    axes = _flatten(table)
    mode = axes.pop("mode", None)
    if mode is not None and "mode" in data and data["mode"] != mode:
        raise ConfigError(f"{source}: mode", [data["mode"], mode], "one mode, given once")
    mode = data.get("mode", mode or "grid")
    until, branch = _until(data.get("until"), source), _branch(data.get("branch"), source)
    distinct = _beds(data.get("beds"), axes, source)
    on_slurm = None if "slurm" not in data else slurm_options.read_table(data["slurm"], source)
    spec = expand(base, axes, mode, until=until, branch=branch, source=source, beds_distinct_by=distinct)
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
