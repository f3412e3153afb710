"""Scene files (TOML) -> typed, checked :class:`~couette_dem.scene.sections.Scene` dataclasses.

The sections and their fields (unit, meaning, source of the default, allowed range) are in
:mod:`couette_dem.scene.sections`; the names used with a scene (``Scene``, ``Grains``,
:func:`field_docs`) are importable from here too.

:func:`load_scene` / :func:`scene_from_dict` check every value (type, range, choices) and the
combinations that need no derived number (:func:`check_scene`), before any file is written or
any engine started. The checks that need a scene's derived numbers (time step, spring period,
moment of inertia, expected torque) run where those numbers are computed, once: in
:func:`couette_dem.scene.plan.make_plan`, which every command calls before it writes a file.
Every error is a :class:`~couette_dem.common.errors.ConfigError` naming the field
(``section.key``), the value and what is allowed; unknown keys get a spelling suggestion.
"""

from __future__ import annotations

import difflib
import math
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser, packaged as tomli
    import tomli as tomllib

from couette_dem.common.errors import ConfigError
from couette_dem.scene import presets
from couette_dem.scene.apparatus import Grains
from couette_dem.scene.rolling import check_rolling
from couette_dem.scene.sections import SECTIONS, Scene, field_docs

__all__ = [
    "ENGINE_MIN_YOUNGS_MODULUS",
    "ConfigError",
    "Grains",
    "Scene",
    "check_scene",
    "dumps_toml",
    "field_docs",
    "given_keys",
    "load_scene",
    "parse_toml",
    "read_scene_file",
    "scene_from_dict",
    "tomllib",
]

#: The engine refuses a Young's modulus below this (SI) unless ``soft_particles yes`` is set
#: (LIGGGHTS 3.8, normal_model_hertz.h).
ENGINE_MIN_YOUNGS_MODULUS = 5.0e6


#: largest finite float (an integer beyond it cannot stand for a float field)
_LARGEST_FLOAT = sys.float_info.max


def _suggest(word: str, choices: list) -> str:
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else ""


def _check_value(section: str, fld: Any, value: Any) -> Any:
    name = f"{section}.{fld.name}"
    types = fld.metadata["types"]
    if isinstance(value, bool) and bool not in types:
        raise ConfigError(name, value, "must be a number, not a boolean")
    if not isinstance(value, types):
        wanted = " or ".join(t.__name__ for t in types)
        raise ConfigError(name, value, f"must be of type {wanted}, not {type(value).__name__}")
    if float in types and isinstance(value, int) and not isinstance(value, bool) and abs(value) > _LARGEST_FLOAT:
        raise ConfigError(name, value, "must be a finite number (this integer is beyond a float's range)")
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(name, value, "must be a finite number")
    check = fld.metadata["check"]
    if check is not None and not check[0](value):
        raise ConfigError(name, value, check[1])
    choices = fld.metadata["choices"]
    if choices is not None and value not in choices:
        raise ConfigError(
            name, value, "must be one of " + ", ".join(f"'{c}'" for c in choices), _suggest(value, list(choices))
        )
    if float in types and isinstance(value, int):
        value = float(value)
    return value


def scene_from_dict(data: dict, *, source: str = "scene") -> Scene:
    """Build and check a :class:`Scene` from a nested dict (as read from TOML).

    The checks of the scene's derived numbers follow in
    :func:`couette_dem.scene.plan.make_plan`.

    Parameters
    ----------
    data : dict
        Sections -> keys -> values. Missing keys take their documented defaults.
    source : str
        Name used in messages (the file name).

    Raises
    ------
    ConfigError
        On an unknown section or key (with a suggestion), a wrong type, a value out of range,
        or an inconsistent combination (see :func:`check_scene`).
    """
    if not isinstance(data, dict):
        raise ConfigError(source, data, "must be a table of sections")
    data = presets.apply_preset(data)
    sections = {}
    for sec_name, values in data.items():
        if sec_name not in SECTIONS:
            if not isinstance(values, dict):  # a key outside any [section]
                owners = [f"{n}.{sec_name}" for n, cls in SECTIONS.items() if sec_name in {f.name for f in fields(cls)}]
                hint = f"did you mean '{owners[0]}' (under [{owners[0].split('.')[0]}])?" if owners else ""
                raise ConfigError(sec_name, values, f"keys must stand under a [section]: {', '.join(SECTIONS)}", hint)
            raise ConfigError(
                f"[{sec_name}]",
                values,
                f"unknown section; allowed: {', '.join(SECTIONS)}",
                _suggest(sec_name, list(SECTIONS)),
            )
        if not isinstance(values, dict):
            raise ConfigError(sec_name, values, "must be a [section] table of keys")
        cls = SECTIONS[sec_name]
        known = {f.name: f for f in fields(cls)}
        kwargs = {}
        for key, value in values.items():
            if key not in known:
                raise ConfigError(
                    f"{sec_name}.{key}", value, f"unknown key; allowed: {', '.join(known)}", _suggest(key, list(known))
                )
            kwargs[key] = _check_value(sec_name, known[key], value)
        sections[sec_name] = cls(**kwargs)
    scene = Scene(**sections)
    check_scene(scene)
    return scene


def parse_toml(text: str, *, source: str = "scene") -> dict:
    """TOML text -> dict (tomllib, or tomli on Python 3.10); ConfigError naming ``source``."""
    try:
        return tomllib.loads(text)
    except ValueError as err:  # TOMLDecodeError, or an integer of more digits than Python converts
        raise ConfigError("scene", source, f"must be valid TOML ({err})") from err


def read_scene_file(path: str | Path) -> tuple[dict, str]:
    """(dict, text) of a TOML scene file, not yet validated; ConfigError if missing or broken."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("scene", str(path), "must be an existing TOML file")
    text = read_text(path, "scene")
    return parse_toml(text, source=str(path)), text


def read_text(path: Path, what: str) -> str:
    """The text of the TOML file ``path`` (UTF-8, as TOML is); ConfigError naming ``what`` and
    the path where it cannot be read or is not UTF-8."""
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        bad = err.object[err.start : err.end]
        raise ConfigError(
            what, str(path), f"must be a UTF-8 text file, as TOML is (bytes {bad!r} at offset {err.start} are not)"
        ) from None
    except OSError as err:
        raise ConfigError(what, str(path), f"must be a readable TOML file ({err.strerror})") from None


def load_scene(path: str | Path) -> Scene:
    """Read a TOML scene file and check it; see :func:`scene_from_dict`."""
    data, _ = read_scene_file(path)
    return scene_from_dict(data, source=str(path))


def check_scene(scene: Scene) -> None:
    """The cross-field checks that need no derived number; raises :class:`ConfigError` on the
    first problem found. Those of the time step, the spring and the plate's inertia are made on
    the plan (:func:`couette_dem.scene.plan.make_plan`), which runs these first."""
    _check_channel(scene)
    check_rolling(scene.grains)
    _check_frozen_base(scene)
    _check_schedule(scene)


def _check_channel(scene: Scene) -> None:
    """The channel, the plate's bead layer, the fill and the grains' stiffness."""
    c, g, p, n = scene.cell, scene.grains, scene.plate, scene.numerics
    if c.inner_radius >= c.outer_radius:
        raise ConfigError(
            "cell.inner_radius", c.inner_radius, f"must be smaller than cell.outer_radius = {c.outer_radius}"
        )
    width = c.outer_radius - c.inner_radius
    if width < 2 * g.diameter:
        raise ConfigError(
            "cell.outer_radius",
            c.outer_radius,
            f"the channel ({width:g} m wide) must be at least 2 grain diameters ({2 * g.diameter:g} m) wide",
        )
    layer = width - 2 * p.radial_clearance
    if layer < p.bead_diameter:
        raise ConfigError(
            "plate.radial_clearance",
            p.radial_clearance,
            f"the glued bead layer (channel width {width:g} m minus twice the clearance) must "
            f"hold at least one bead of plate.bead_diameter = {p.bead_diameter:g} m: "
            f"clearance <= {(width - p.bead_diameter) / 2:g} m",
        )
    if c.fill_height > 0 and p.radial_clearance >= g.diameter:
        raise ConfigError(
            "plate.radial_clearance",
            p.radial_clearance,
            f"must be smaller than a grain (grains.diameter = {g.diameter:g} m), or grains escape above the plate",
        )
    if c.fill_height > 0 and c.fill_height < g.diameter:
        raise ConfigError(
            "cell.fill_height",
            c.fill_height,
            f"must be 0 (no grains) or at least one grain diameter ({g.diameter:g} m)",
        )
    if g.youngs_modulus < ENGINE_MIN_YOUNGS_MODULUS and not n.soft_particles:
        raise ConfigError(
            "grains.youngs_modulus",
            g.youngs_modulus,
            f"must be >= {ENGINE_MIN_YOUNGS_MODULUS:g} Pa, the engine's limit, unless numerics.soft_particles = true",
        )


#: Depth of the bed (grain diameters) a still base (``cell.frozen_below``) must leave moving.
MIN_MOVING_DEPTH = 2.0


def _check_frozen_base(scene: Scene) -> None:
    """A still base (``cell.frozen_below``) needs grains and must leave some of the bed moving."""
    c, d = scene.cell, scene.grains.diameter
    below = c.frozen_below
    if not below:
        return
    if c.fill_height <= 0:
        raise ConfigError("cell.frozen_below", below, "must be 0 or unset without grains (cell.fill_height = 0)")
    most = c.fill_height / d - MIN_MOVING_DEPTH
    if below > most:
        raise ConfigError(
            "cell.frozen_below",
            below,
            f"must leave at least {MIN_MOVING_DEPTH:g} grain diameters of the bed moving: <= "
            f"cell.fill_height / grains.diameter - {MIN_MOVING_DEPTH:g} = {max(most, 0.0):.4g} "
            "(grain diameters above the floor), or 0 for none",
        )


def _check_schedule(scene: Scene) -> None:
    """The measuring schedule, the outputs and the pre-shear."""
    c, r = scene.cell, scene.run
    if 1.0 / r.sample_rate > r.measure_time / 10:
        raise ConfigError(
            "run.measure_time",
            r.measure_time,
            f"must hold at least 10 samples at run.sample_rate = {r.sample_rate:g} Hz",
        )
    for key in ("particles_every", "contacts_every"):
        every = getattr(scene.output, key)
        if every is not None and every > r.measure_time:
            raise ConfigError(f"output.{key}", every, f"must not exceed run.measure_time = {r.measure_time:g} s")
    pre = scene.prepare
    if c.fill_height > 0 and 0 < pre.preshear_time < 2 * pre.chunk_time:
        raise ConfigError(
            "prepare.preshear_time",
            pre.preshear_time,
            f"must be 0 (no pre-shear) or at least two chunks, 2 x prepare.chunk_time = "
            f"{2 * pre.chunk_time:g} s (the drift test compares the last two)",
        )
    if r.restart_interval is not None and r.restart_interval > r.measure_time:
        raise ConfigError(
            "run.restart_interval", r.restart_interval, f"must not exceed run.measure_time = {r.measure_time:g} s"
        )


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise TypeError(f"cannot write {value!r} to TOML")


def dumps_toml(data: dict) -> str:
    """TOML text of a scene dict (sections of scalars), e.g. ``Scene.to_dict()``."""
    out = []
    for section, values in data.items():
        out.append(f"[{section}]")
        out.extend(f"{k} = {_toml_value(v)}" for k, v in values.items() if v is not None)
        out.append("")
    return "\n".join(out)


def given_keys(scene: Scene) -> dict:
    """The scene dict of the keys a file must give to make ``scene``: those that differ from
    their defaults (and, under ``numerics.preset``, from the preset's values), so that a run
    folder's copy tells the given keys from the defaults as a hand-written file does.
    ``scene_from_dict(given_keys(scene)) == scene``."""
    default, preset = Scene(), presets.PRESETS.get(scene.numerics.preset, {})
    out: dict = {}
    for name in SECTIONS:
        mine, base = getattr(scene, name), getattr(default, name)
        keys = {}
        for f in fields(mine):
            value = getattr(mine, f.name)
            unchanged = preset[(name, f.name)] if (name, f.name) in preset else getattr(base, f.name)
            if value != unchanged or type(value) is not type(unchanged):
                keys[f.name] = value
        if keys:
            out[name] = keys
    return out
