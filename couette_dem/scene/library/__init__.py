"""Named example scenes shipped with the package (TOML files beside this module).

``calibration`` is the plate on its spring alone (no grains), ``tiny_bed`` a small sheared
bed; the engine tests and the engine-check scripts read both from here, so they run the same
scenes. :func:`scene` applies ``section__key=value`` overrides and checks the result (its derived
numbers are checked on its plan, :func:`couette_dem.scene.plan.make_plan`).
"""

from __future__ import annotations

import copy
from importlib import resources

from couette_dem.common.errors import ConfigError
from couette_dem.scene import config

#: names of the shipped scenes
NAMES = ("calibration", "tiny_bed")


def data(name: str) -> dict:
    """The shipped scene ``name`` as a TOML dict (not validated; a fresh copy each call)."""
    if name not in NAMES:
        raise ConfigError("scene", name, "must be one of " + ", ".join(NAMES))
    text = resources.files(__name__).joinpath(f"{name}.toml").read_text()
    return config.parse_toml(text, source=f"{name}.toml")


def with_overrides(base: dict, **overrides) -> dict:
    """A copy of the scene dict ``base`` with ``section__key=value`` overrides."""
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        section, name = key.split("__")
        out.setdefault(section, {})[name] = value
    return out


def scene(base: str | dict, **overrides) -> tuple[config.Scene, str]:
    """(checked Scene, TOML text) of a shipped scene name or a scene dict, with overrides."""
    data_ = with_overrides(data(base) if isinstance(base, str) else base, **overrides)
    text = config.dumps_toml(data_)
    return config.scene_from_dict(data_), text
