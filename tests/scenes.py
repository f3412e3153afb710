"""Tiny scenes for tests with the real engine (each runs in seconds to a minute on one core).

All use the 6/10 cm annulus of the verified small cell (a scaled version of the paper's 20/36 cm
channel) and softened grains (E = 1e7 Pa) so that the time step is ~17 us.
"""

import copy

from couette_dem import config

#: the plate on its spring alone, no grains: a pure torsional oscillator
CALIBRATION = {
    "cell": {"inner_radius": 0.03, "outer_radius": 0.04, "fill_height": 0.0},
    "grains": {"youngs_modulus": 1e7},
    "plate": {"mass": 0.3, "moment_of_inertia": 4e-4},
    "drive": {"omega": 0.05, "spring_constant": 0.15},
    "numerics": {"timestep": 2e-5},
    "run": {"measure_time": 1.0, "sample_rate": 1000.0},
}

#: ~2,900 grains, 1.5 layers, a light plate driven fast enough to move within 0.3 s
TINY_BED = {
    "cell": {"inner_radius": 0.03, "outer_radius": 0.05, "fill_height": 0.004},
    "grains": {"youngs_modulus": 1e7},
    "plate": {"mass": 0.3, "moment_of_inertia": 5e-4},
    "drive": {"omega": 0.2, "spring_constant": 0.5},
    "run": {"settle_time": 0.15, "lay_time": 0.04, "spinup_time": 0.03, "measure_time": 0.3},
}


def scene(base, **overrides):
    """A copy of ``base`` with ``section__key=value`` overrides, as (Scene, toml_text)."""
    data = copy.deepcopy(base)
    for name, value in overrides.items():
        section, key = name.split("__")
        data.setdefault(section, {})[key] = value
    text = config.dumps_toml(data)
    return config.scene_from_dict(data), text


def write(tmp_path, base, name="scene.toml", **overrides):
    """Write the scene file and return its path."""
    _, text = scene(base, **overrides)
    path = tmp_path / name
    path.write_text(text)
    return path
