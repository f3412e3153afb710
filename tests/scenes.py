"""Tiny scenes for tests with the real engine: the shipped scenes of :mod:`couette_dem.scene.library`
(each runs in seconds to a minute on one core).

All use a small annulus (a scaled version of the paper's 20/36 cm channel) and softened grains
(E = 1e7 Pa) so that the time step is ~17 us.
"""

from couette_dem.scene import library as shipped

#: the plate on its spring alone, no grains: a pure torsional oscillator
CALIBRATION = shipped.data("calibration")

#: ~2,900 grains, 1.5 layers, a light plate driven fast enough to move within 0.3 s
TINY_BED = shipped.data("tiny_bed")


def scene(base, **overrides):
    """A copy of ``base`` with ``section__key=value`` overrides, as (Scene, toml_text)."""
    return shipped.scene(base, **overrides)


def write(tmp_path, base, name="scene.toml", **overrides):
    """Write the scene file and return its path."""
    _, text = scene(base, **overrides)
    path = tmp_path / name
    path.write_text(text)
    return path
