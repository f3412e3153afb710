"""Sweeps expanded: a base scene and axes over any dotted scene key, made into checked points.

The axes (read from a sweep file by :mod:`couette_dem.studies.sweep_file`, whose docstring shows
one) are expanded by ``mode``: ``grid`` crosses the axes; ``zip`` pairs their i-th values (all
axes of one length); ``one_at_a_time`` varies each axis (a knob) alone from the base scene
(:mod:`couette_dem.studies.knobs`).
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
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from couette_dem.common.errors import ConfigError
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan
from couette_dem.scene.sections import SECTIONS, Scene
from couette_dem.studies import knobs as knob_mode
from couette_dem.studies import slurm as slurm_options
from couette_dem.studies.replica_tables import Branch, Until

#: the swept key whose values are replicas of one point
SEED_KEY = "run.seed"
#: most runs (points x listed replicas) one sweep file may list: each is an engine run of minutes
#: to hours, and every one is checked before any starts (assumption: beyond any study's size)
MAX_RUNS = 10_000
MODES = ("grid", "zip", knob_mode.MODE)
#: prepare.seed_offset between the beds of two values of the [beds] keys (beyond any run.seed a sweep adds)
BED_SEED_STRIDE = 1_000_000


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
        "grid", "zip" or "one_at_a_time".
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
    knobs : dict or None
        With mode "one_at_a_time": each knob's name -> its dotted keys (moved together).
    """

    base: dict
    axes: dict[str, list]
    mode: str
    points: list[Point]
    until: Until | None = None
    source: str = "sweep"
    branch: Branch | None = None
    slurm: slurm_options.SlurmOptions | None = None
    knobs: dict[str, list[str]] | None = None

    def until_of(self, point: str) -> Until | None:
        """The target and budget of the point named ``point``: the base's own
        (:attr:`Until.base`) for the base point of a one-at-a-time sweep, else :attr:`until`."""
        if self.until is not None and self.until.base is not None and point == knob_mode.BASE_POINT:
            return self.until.base
        return self.until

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
            "until": None if self.until is None else asdict(self.until),
            "branch": None if self.branch is None else vars(self.branch),
            "slurm": None if self.slurm is None else self.slurm.as_dict(),
            "knobs": self.knobs,
            "points": {p.name: {"values": p.values, "seeds": p.seeds} for p in self.points},
        }


def check_key(key: str, source: str, table: str = "sweep") -> None:
    """Refuse ``key`` of the sweep file's ``[table]`` unless it is a dotted scene key (ConfigError)."""
    parts = key.split(".")
    where = f"{source}: [{table}] {key!r}"
    if len(parts) != 2 or parts[0] not in SECTIONS:
        raise ConfigError(where, key, f"a dotted scene key 'section.key', section one of {', '.join(SECTIONS)}")
    known = {f.name for f in fields(SECTIONS[parts[0]])}
    if parts[1] not in known:
        raise ConfigError(where, key, f"a key of [{parts[0]}]: {', '.join(sorted(known))}")


def check_axes(axes: dict, mode: str, source: str, knobs: dict[str, list[str]] | None = None) -> None:
    """Refuse axes that are empty, not lists of dotted scene keys, of unequal length with ``zip``,
    or of more than :data:`MAX_RUNS` runs; or a ``mode`` not one of :data:`MODES` (ConfigError)."""
    if not axes:
        raise ConfigError(f"{source}: [sweep]", axes, "at least one axis: a dotted scene key and its list of values")
    if not isinstance(mode, str) or mode not in MODES:
        raise ConfigError(f"{source}: mode", mode, f"one of {', '.join(MODES)}")
    for key, values in axes.items():
        check_key(key, source)
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{source}: [sweep] {key!r}", values, "a non-empty list of values")
    lengths = {k: len(v) for k, v in axes.items()}
    if mode == "zip" and len(set(lengths.values())) > 1:
        raise ConfigError(f"{source}: [sweep]", lengths, "with mode 'zip', every axis has the same number of values")
    if mode == knob_mode.MODE:
        runs = knob_mode.count_runs(axes, knobs or _own_knobs(axes), SEED_KEY)
    else:
        runs = math.prod(lengths.values()) if mode == "grid" else len(next(iter(axes.values())))
    if runs > MAX_RUNS:
        raise ConfigError(
            f"{source}: [sweep]",
            lengths,
            f"at most {MAX_RUNS:,} runs in one sweep file (its axes make {runs:,} with mode '{mode}'): fewer values",
        )


def _own_knobs(axes: dict[str, list]) -> dict[str, list[str]]:
    """Every swept key but ``run.seed`` a knob of its own."""
    return {k: [k] for k in axes if k != SEED_KEY}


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


def set_key(data: dict, key: str, value: Any) -> None:
    """Set the dotted scene ``key`` to ``value`` in the scene dict ``data`` (its section made if missing)."""
    section, name = key.split(".")
    table = data.setdefault(section, {})
    if not isinstance(table, dict):
        raise ConfigError(f"base [{section}]", table, f"a table of keys (the sweep sets {key} in it)")
    table[name] = value


def _hashable(value: Any) -> Any:
    """``value`` as a key of a dict: itself where hashable, else its repr (a list, a table)."""
    return value if isinstance(value, int | float | str) else repr(value)


def _combinations(
    axes: dict[str, list], mode: str, scene: Scene, knobs: dict[str, list[str]] | None
) -> list[tuple[str, dict[str, Any], dict[str, Any]]]:
    """Each run's point name, the point's swept values (``run.seed`` excluded) and what the run
    sets in the base scene (``run.seed`` included where swept)."""
    if mode == knob_mode.MODE:
        knobs = knobs or _own_knobs(axes)
        at_base = knob_mode.base_values(scene, [k for keys in knobs.values() for k in keys])
        return [
            (point_name(varied) if varied else knob_mode.BASE_POINT, {**at_base, **varied}, assigned)
            for varied, assigned in knob_mode.combinations(axes, knobs, at_base, SEED_KEY)
        ]
    keys = list(axes)
    rows = zip(*axes.values()) if mode == "zip" else itertools.product(*axes.values())
    out = []
    for row in rows:
        combo = dict(zip(keys, row))
        values = {k: v for k, v in combo.items() if k != SEED_KEY}
        out.append((point_name(values), values, combo))
    return out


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
    knobs: dict[str, list[str]] | None = None,
) -> SweepSpec:
    """Expand ``base`` over ``axes`` into checked points (see the module docstring).

    Parameters
    ----------
    base : dict
        The base scene (TOML tables).
    axes : dict
        Dotted scene key -> non-empty list of values.
    mode : str
        "grid" (product of the axes), "zip" (their i-th values together) or "one_at_a_time"
        (each knob alone from the base, :mod:`couette_dem.studies.knobs`).
    until : Until, optional
        Target and budget of every point.
    branch : Branch, optional
        Branch a point's later replicas from its first.
    source : str
        Name used in messages.
    beds_distinct_by : list of str, optional
        Swept keys whose values each get prepared beds of their own: the k-th distinct
        combination of their values sets ``prepare.seed_offset = k * BED_SEED_STRIDE``.
    knobs : dict, optional
        With mode "one_at_a_time": knob name -> its dotted keys, moved together (default: every
        swept key but ``run.seed`` a knob of its own).

    Raises
    ------
    ConfigError
        Naming the sweep key or the point and its field, for the first invalid one, before any
        engine starts; also when two replicas of one point repeat a seed.
    """
    check_axes(axes, mode, source, knobs)
    base_scene = config.scene_from_dict(base, source=f"{source}: base")  # the base must be valid on its own
    points: dict[str, Point] = {}
    bed_groups: dict[tuple, int] = {}
    for name, values, combo in _combinations(axes, mode, base_scene, knobs):
        data = copy.deepcopy(base)
        for key, value in combo.items():
            set_key(data, key, value)
        if beds_distinct_by:
            group = bed_groups.setdefault(tuple(_hashable(values[k]) for k in beds_distinct_by), len(bed_groups))
            set_key(data, "prepare.seed_offset", group * BED_SEED_STRIDE)
        seed = data.get("run", {}).get("seed", 1)
        try:  # first: a seed of another type than int is refused here, before it keys a replica
            config.scene_from_dict(data, source=f"{name} seed {seed}")
        except ConfigError as err:
            raise ConfigError(f"sweep point {name} (seed {seed!r}): {err.field}", err.value, err.allowed) from err
        point = points.setdefault(name, Point(name, values))
        if point.values != values:
            raise ConfigError(f"{source}: [sweep]", [point.values, values], "values that give distinct point names")
        if seed in point.scenes:
            raise ConfigError(f"{source}: point {name}: run.seed", seed, "distinct seeds within a point")
        point.scenes[seed] = data
    for point in points.values():
        _check_point(point.name, next(iter(point.scenes.values())))
    if mode == knob_mode.MODE:
        knobs = knobs or _own_knobs(axes)
    else:
        knobs = None
    spec_axes = {k: list(v) for k, v in axes.items()}
    return SweepSpec(base, spec_axes, mode, list(points.values()), until, source, branch, knobs=knobs)
