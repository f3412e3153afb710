"""Sweep files in mode "one_at_a_time" (no engine): the base point, each knob alone, knobs of
several keys moved together, seeds crossing every point, and bad knob tables refused in one
line naming the table."""

from types import SimpleNamespace

import pytest

from couette_dem.common.errors import ConfigError
from couette_dem.scene import config
from couette_dem.studies import table as sweep_table
from couette_dem.studies.sweep_file import read_sweep_file
from tests import scenes

BASE = {k: dict(v) for k, v in scenes.TINY_BED.items()}


def _sweep(tmp_path, body):
    (tmp_path / "base.toml").write_text(config.dumps_toml(BASE))
    path = tmp_path / "sensitivity.toml"
    path.write_text('base = "base.toml"\nmode = "one_at_a_time"\n' + body)
    return path


def _base(key):
    section, name = key.split(".")
    return getattr(getattr(config.scene_from_dict(BASE), section), name)


def test_each_knob_is_varied_alone_from_the_base_and_every_point_has_every_seed(tmp_path):
    friction = _base("grains.friction")
    height = _base("cell.fill_height")
    path = _sweep(
        tmp_path,
        f'[sweep]\n"grains.friction" = [{friction}, 0.5]\n"plate.mass" = [0.4, 0.45]\n"run.seed" = [1, 2]\n'
        f'[sweep.deeper]\n"cell.fill_height" = [{2 * height}]\n"cell.frozen_below" = [2.0]\n',
    )
    spec = read_sweep_file(path)
    names = [p.name for p in spec.points]
    # the friction equal to the base's is the base point itself, run once
    assert names == ["base", "friction0.5", "mass0.4", "mass0.45", f"fill_height{2 * height:g}_frozen_below2"]
    assert spec.knobs == {
        "grains.friction": ["grains.friction"],
        "plate.mass": ["plate.mass"],
        "deeper": ["cell.fill_height", "cell.frozen_below"],
    }
    assert all(p.seeds == [1, 2] for p in spec.points)
    mass = _base("plate.mass")
    base = {"grains.friction": friction, "plate.mass": mass, "cell.fill_height": height, "cell.frozen_below": None}
    assert spec.points[0].values == base
    assert spec.points[2].values == {**base, "plate.mass": 0.4}
    deep = spec.points[4]
    assert deep.values == {**base, "cell.fill_height": 2 * height, "cell.frozen_below": 2.0}
    # the run's scene moves both keys of the knob and leaves the others at the base
    scene = config.scene_from_dict(deep.scene_for(2))
    assert (scene.cell.fill_height, scene.cell.frozen_below) == (2 * height, 2.0)
    assert (scene.grains.friction, scene.plate.mass, scene.run.seed) == (friction, mass, 2)
    assert "frozen_below" not in spec.points[0].scenes[1].get("cell", {})  # the base's None is not written
    assert spec.as_dict()["knobs"] == spec.knobs


def test_a_point_row_carries_every_knob_key(tmp_path):
    spec = read_sweep_file(_sweep(tmp_path, '[sweep]\n"grains.friction" = [0.5]\n"plate.mass" = [0.4]\n'))
    state = SimpleNamespace(name=spec.points[1].name, row=None, failed={}, stop_reason=None, running=set(), finished={})
    row = sweep_table.row(state, spec)  # a pending point's row
    assert row["point"] == "friction0.5"
    assert row["grains.friction"] == 0.5 and row["plate.mass"] == _base("plate.mass")


@pytest.mark.parametrize(
    ("body", "where", "allowed"),
    [
        (
            '[sweep.deeper]\n"cell.fill_height" = [0.02, 0.03]\n"cell.frozen_below" = [2.0]\n',
            "[sweep.deeper]",
            "one length",
        ),
        ("[sweep.deeper]\n", "[sweep.deeper]", "a table of dotted scene keys"),
        ('[sweep.deeper]\n"run.seed" = [1]\n', "'run.seed'", "seeds outside knobs"),
        (
            '[sweep]\n"plate.mass" = [0.4]\n[sweep.heavier]\n"plate.mass" = [0.5]\n',
            "'plate.mass'",
            "one knob only",
        ),
        ('[sweep.deeper]\n"cell.fill_hieght" = [0.02]\n', "cell.fill_hieght", "a key of [cell]"),
    ],
)
def test_bad_knob_tables_are_refused_naming_the_table(tmp_path, body, where, allowed):
    with pytest.raises(ConfigError) as err:
        read_sweep_file(_sweep(tmp_path, body))
    assert where in str(err.value) and allowed in str(err.value)
    assert "\n" not in str(err.value)
