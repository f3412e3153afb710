"""One knob at a time: a sensitivity sweep, each knob varied alone from the base scene.

With ``mode = "one_at_a_time"`` a sweep file's axes are **knobs**: the points are the base
scene itself (the point ``base``) and, for each knob, each of its values with every other knob
left at the base's value. ``run.seed``, if swept, is no knob: it gives every point its
replicas, as in the other modes. A knob is one dotted key, or several keys that move together,
written as a table of their own under ``[sweep]`` (their i-th values together)::

    base = "../stickslip_fast.toml"
    mode = "one_at_a_time"

    [sweep]
    "grains.friction" = [0.2, 0.5]
    "run.seed" = [1, 2]

    [sweep.depth]                      # one knob of two keys: a deeper bed, its base still
    "cell.fill_height" = [0.02, 0.03]
    "cell.frozen_below" = [5.0, 10.0]

makes the points ``base``, ``friction0.2``, ``friction0.5``, ``fill_height0.02_frozen_below5``
and ``fill_height0.03_frozen_below10``, each with seeds 1 and 2. Every point carries the value
of every knob key (the base's where the knob is not varied), so its row in the sweep table has
them all. A knob value equal to the base's is the base point itself, run once.

This module reads and expands the knobs; :mod:`couette_dem.studies.spec` checks the points.
"""

from __future__ import annotations

from typing import Any

from couette_dem.common.errors import ConfigError
from couette_dem.scene.config import Scene
from couette_dem.scene.sections import SECTIONS

#: the mode that varies one knob at a time
MODE = "one_at_a_time"
#: name of the point that varies no knob
BASE_POINT = "base"


def split_knobs(table: dict[str, Any], source: str, seed_key: str) -> tuple[dict[str, list], dict[str, list[str]]]:
    """The axes (dotted key -> values) and the knobs (name -> its keys) of a ``[sweep]`` table
    in one-at-a-time mode: a dotted key is a knob of its own (``seed_key`` is none: it gives
    the replicas); a table under a name that is no scene section is one knob of several keys,
    whose lists have one length.

    Raises
    ------
    ConfigError
        A knob table without keys, of lists of unequal lengths, or a key in two knobs.
    """
    axes: dict[str, list] = {}
    knobs: dict[str, list[str]] = {}
    for name, value in table.items():
        if isinstance(value, dict) and name not in SECTIONS:
            keys = flatten(value)
            if not keys:
                raise ConfigError(f"{source}: [sweep.{name}]", value, "a table of dotted scene keys and their lists")
            lengths = {k: len(v) if isinstance(v, list) else None for k, v in keys.items()}
            if len(set(lengths.values())) != 1:
                raise ConfigError(
                    f"{source}: [sweep.{name}]", lengths, "lists of one length: a knob's keys move together"
                )
            if seed_key in keys:
                raise ConfigError(f"{source}: [sweep.{name}] {seed_key!r}", keys[seed_key], "seeds outside knobs")
            knobs[name] = list(keys)
            for key, values in keys.items():
                if key in axes:
                    raise ConfigError(f"{source}: [sweep.{name}] {key!r}", values, "a key in one knob only")
                axes[key] = values
        else:
            for key, values in flatten({name: value}).items():
                if key in axes:
                    raise ConfigError(f"{source}: [sweep] {key!r}", values, "a key in one knob only")
                axes[key] = values
                if key != seed_key:
                    knobs[key] = [key]
    return axes, knobs


def flatten(table: dict, prefix: str = "") -> dict[str, Any]:
    """A table of tables as dotted key -> value."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        if isinstance(value, dict):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def base_values(scene: Scene, keys: list[str]) -> dict[str, Any]:
    """The base scene's value of each dotted key (its default where the base gives none)."""
    out = {}
    for key in keys:
        section, name = key.split(".")
        out[key] = getattr(getattr(scene, section), name)
    return out


def knob_name(knob: str, keys: list[str]) -> str:
    """The label of a knob in tables: its table's name, or its one key."""
    return knob if len(keys) > 1 or knob != keys[0] else keys[0]


def combinations(
    axes: dict[str, list], knobs: dict[str, list[str]], base: dict[str, Any], seed_key: str
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """The runs of a one-at-a-time sweep: each point with every seed of ``seed_key``'s axis.

    Parameters
    ----------
    axes : dict
        Dotted key -> list of values (the knobs' keys and, if swept, ``seed_key``).
    knobs : dict
        Knob -> its dotted keys (``seed_key`` in none).
    base : dict
        Every knob key's value in the base scene.
    seed_key : str
        The key whose values are replicas.

    Returns
    -------
    list of (varied, assigned)
        ``varied``: the keys this point moves from the base, with their values (empty for the
        base point); ``assigned``: what the run sets in the base scene (``varied`` and its seed
        where seeds are swept).
    """
    seeds = axes.get(seed_key, [None])
    points: list[dict[str, Any]] = [{}]
    for keys in knobs.values():
        for i in range(len(axes[keys[0]])):
            varied = {k: axes[k][i] for k in keys}
            if all(same(v, base[k]) for k, v in varied.items()):
                continue  # the base point itself
            if varied not in points:
                points.append(varied)
    return [(varied, {**varied, **({} if seed is None else {seed_key: seed})}) for varied in points for seed in seeds]


def same(a: Any, b: Any) -> bool:
    """Whether two values of a scene key are one (numbers by value, 1 == 1.0; a bool only itself)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, int | float) and isinstance(b, int | float):
        return float(a) == float(b)
    return bool(a == b)


def count_runs(axes: dict[str, list], knobs: dict[str, list[str]], seed_key: str) -> int:
    """Runs a one-at-a-time sweep lists at most: (1 + every knob's values) x seeds."""
    seeds = len(axes.get(seed_key, [None]))
    return (1 + sum(len(axes[keys[0]]) for keys in knobs.values())) * seeds
