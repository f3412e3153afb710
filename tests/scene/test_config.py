"""Scene validation: every bad input is refused by the CLI, naming field, value and what is
allowed, before any engine starts and without touching the disk."""

import json
import math
from dataclasses import replace

import pytest

from couette_dem.cli import main
from couette_dem.common.errors import ConfigError
from couette_dem.scene import apparatus, config, derived, procedure, sections
from couette_dem.scene.plan import make_plan
from tests import scenes

# (overrides of TINY_BED, field named, value shown, words of the allowed range)
BAD = [
    ({"cell__inner_radius": 0.06}, "cell.inner_radius", "0.06", "smaller than cell.outer_radius"),
    ({"plate__radial_clearance": 0.0095}, "plate.radial_clearance", "0.0095", "at least one bead"),
    ({"plate__radial_clearance": 0.0025}, "plate.radial_clearance", "0.0025", "smaller than a grain"),
    ({"grains__diameter": -0.002}, "grains.diameter", "-0.002", "must be > 0"),
    ({"drive__spring_constant": 0.0}, "drive.spring_constant", "0.0", "must be > 0"),
    ({"plate__mass": -1.0}, "plate.mass", "-1.0", "must be > 0"),
    ({"cell__fill_height": -0.01}, "cell.fill_height", "-0.01", "must be >= 0"),
    ({"grains__frction": 0.3}, "grains.frction", "0.3", "did you mean 'friction'"),
    ({"plates__mass": 1.0}, "[plates]", "{'mass': 1.0}", "did you mean 'plate'"),
    ({"run__seed": "abc"}, "run.seed", "'abc'", "must be of type int"),
    ({"numerics__ranks": 1.5}, "numerics.ranks", "1.5", "must be of type int"),
    ({"cell__fill_height": True}, "cell.fill_height", "True", "not a boolean"),
    ({"numerics__timestep": 1e-3}, "numerics.timestep", "0.001", "must not exceed 2.0 Rayleigh times"),
    ({"numerics__timestep": 1e-4}, "numerics.timestep", "0.0001", "beyond the 1.0 measured stable"),
    ({"numerics__timestep_fraction": 1.1}, "numerics.timestep_fraction", "1.1", "beyond the 1.0 measured stable"),
    ({"run__sample_rate": 1e6}, "run.sample_rate", "1000000.0", "must not exceed 1/timestep"),
    ({"grains__youngs_modulus": 1e6}, "grains.youngs_modulus", "1000000.0", "soft_particles"),
    ({"grains__poisson_ratio": 0.6}, "grains.poisson_ratio", "0.6", "(-1, 0.5)"),
    ({"grains__restitution": 0.01}, "grains.restitution", "0.01", "(0.05, 1]"),
    ({"numerics__timestep_fraction": 2.5}, "numerics.timestep_fraction", "2.5", "(0, 2.0]"),
    ({"numerics__max_overlap": 1.0}, "numerics.max_overlap", "1.0", "(0, 1)"),
    ({"plate__moment_of_inertia": 1e-2}, "plate.moment_of_inertia", "0.01", "kg m2"),
    ({"cell__walls": "meshes"}, "cell.walls", "'meshes'", "did you mean 'mesh'"),
    ({"drive__spring_constant": 0.005}, "drive.spring_constant", "0.005", "more than pi/2"),
    ({"run__measure_time": 0.005}, "run.measure_time", "0.005", "at least 10 samples"),
    ({"drive__spring_constant": 1e5}, "drive.spring_constant", "100000.0", "at least 50"),
    ({"output__particles_every": 1.0}, "output.particles_every", "1.0", "must not exceed run.measure_time"),
    ({"output__contacts_every": -0.1}, "output.contacts_every", "-0.1", "must be > 0"),
    ({"prepare__preshear_time": 0.6}, "prepare.preshear_time", "0.6", "at least two chunks"),
    ({"prepare__tolerance": 1.5}, "prepare.tolerance", "1.5", "(0, 1)"),
    ({"output__particle_every": 0.1}, "output.particle_every", "0.1", "did you mean 'particles_every'"),
    ({"cell__frozen_below": -1.0}, "cell.frozen_below", "-1.0", "must be >= 0"),
    ({"cell__frozen_below": 0.5}, "cell.frozen_below", "0.5", "<= cell.fill_height / grains.diameter - 2 = 0"),
    ({"cell__frozen_below": "1d"}, "cell.frozen_below", "'1d'", "must be of type float or int"),
    ({"numerics__neighbor_every": 0}, "numerics.neighbor_every", "0", "[1, 1000]"),
    ({"numerics__neighbor_every": 2.0}, "numerics.neighbor_every", "2.0", "must be of type int"),
    ({"numerics__neighbor_check": "no"}, "numerics.neighbor_check", "'no'", "must be of type bool"),
    ({"numerics__sort_every": -1}, "numerics.sort_every", "-1", "[0, 1e9]"),
    ({"numerics__sort_binsize": -0.001}, "numerics.sort_binsize", "-0.001", "must be >= 0"),
    ({"numerics__sort_binsize": 0.001}, "numerics.sort_binsize", "0.001", "needs numerics.sort_every"),
    # the monitor's speed bound (3.15 m/s) over 5 steps of 1.69e-5 s passes half the 0.5 mm skin
    ({"numerics__neighbor_every": 5}, "numerics.neighbor_every", "5", "numerics.neighbor_every <= 4 at this skin"),
    (
        {"numerics__neighbor_skin": 1e-5, "numerics__neighbor_check": True},
        "numerics.neighbor_skin",
        "1e-05",
        "more than half the skin",
    ),
]


@pytest.mark.parametrize("overrides,field,value,allowed", BAD, ids=[b[1] + "=" + b[2] for b in BAD])
def test_bad_scene_refused_before_engine(tmp_path, capsys, overrides, field, value, allowed):
    data = {k: dict(v) for k, v in scenes.TINY_BED.items()}
    for name, v in overrides.items():
        section, key = name.split("__")
        data.setdefault(section, {})[key] = v
    path = tmp_path / "scene.toml"
    path.write_text(config.dumps_toml(data))
    out = tmp_path / "run"
    rc = main(["run", str(path), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2
    assert field in err and value in err and allowed in err, err
    assert "Traceback" not in err
    assert not out.exists()  # nothing written
    assert main(["check", str(path)]) == 2  # check refuses the same scene


def test_key_outside_a_section(tmp_path, capsys):
    path = tmp_path / "scene.toml"
    path.write_text("seed = 3\n[cell]\nfill_height = 0.0\n")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "seed = 3" in err and "did you mean 'run.seed'" in err


def test_nan_and_broken_toml(tmp_path, capsys):
    path = tmp_path / "scene.toml"
    path.write_text("[grains]\ndensity = nan\n")
    assert main(["check", str(path)]) == 2
    assert "grains.density" in capsys.readouterr().err
    path.write_text("[grains\ndensity = 1\n")
    assert main(["check", str(path)]) == 2
    assert "valid TOML" in capsys.readouterr().err
    assert main(["check", str(tmp_path / "missing.toml")]) == 2
    assert "existing TOML file" in capsys.readouterr().err


def test_existing_output_folder_is_not_touched(tmp_path, capsys):
    path = scenes.write(tmp_path, scenes.TINY_BED)
    out = tmp_path / "run"
    out.mkdir()
    keep = out / "precious.txt"
    keep.write_text("data")
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 2
    assert "--force" in capsys.readouterr().err
    # even --force does not delete a folder that is not a run folder
    assert main(["run", str(path), "--out", str(out), "--force", "--no-progress"]) == 2
    assert "not a couette_dem run folder" in capsys.readouterr().err
    assert keep.read_text() == "data" and sorted(p.name for p in out.iterdir()) == ["precious.txt"]
    assert main(["run", str(path), "--out", str(out), "--np", "0"]) == 2
    assert "--np" in capsys.readouterr().err
    assert main(["run", str(path), "--out", str(tmp_path / "new"), "--resume"]) == 2
    assert not (tmp_path / "new").exists()


def test_check_json_keys_and_values(tmp_path, capsys):
    path = scenes.write(tmp_path, scenes.TINY_BED)
    assert main(["check", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in (
        "n_grains",
        "rayleigh_time",
        "timestep",
        "plate_mass",
        "plate_moment_of_inertia",
        "spring_period",
        "atom_steps",
    ):
        assert key in out
    assert out["spring_period"] == pytest.approx(2 * math.pi * math.sqrt(5e-4 / 0.5))
    # Rayleigh time of 2 mm glass at E = 1e7 Pa, nu = 0.22, by hand
    g = 1e7 / (2 * 1.22)
    assert out["rayleigh_time"] == pytest.approx(math.pi * 1e-3 * math.sqrt(2500 / g) / (0.1631 * 0.22 + 0.8766))
    # a whole number of steps per 1 ms sample, at most 0.2 Rayleigh times
    assert out["timestep"] <= 0.2 * out["rayleigh_time"]
    assert (1e-3 / out["timestep"]) == pytest.approx(round(1e-3 / out["timestep"]))
    # fill to 4 mm at packing 0.6: pi (0.05^2 - 0.03^2) 0.004 0.6 / (pi d^3 / 6)
    assert out["n_grains"] == round(math.pi * (0.05**2 - 0.03**2) * 0.004 * 0.6 / (math.pi * 0.002**3 / 6))
    stages = out["settle_steps"] + out["lay_steps"] + out["spinup_steps"] + out["measure_steps"]
    assert out["total_steps"] == stages
    assert out["atom_steps"] == out["n_atoms"] * stages


def test_defaults_are_the_papers_cell():
    scene = config.scene_from_dict({})
    assert scene.cell.inner_radius == 0.10 and scene.cell.outer_radius == 0.18
    assert scene.grains.diameter == 0.002
    assert scene.run.sample_rate == 1000.0
    assert derived.moment_of_inertia(scene) == pytest.approx(0.5 * 1.3 * (0.1**2 + 0.18**2))
    docs = list(config.field_docs())
    assert all(unit and doc and source for _, _, _, unit, doc, source in docs)


def test_reading_a_scene_needs_no_derived_number():
    """The config reads and checks a scene without the formulas of derived and time_steps (which
    import its types); the checks of derived numbers run on the plan."""
    import ast
    from pathlib import Path

    for module in (config, sections, apparatus, procedure):
        tree = ast.parse(Path(module.__file__).read_text())
        imported = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                imported |= {node.module or ""} | {f"{node.module}.{a.name}" for a in node.names}
            elif isinstance(node, ast.Import):
                imported |= {a.name for a in node.names}
        assert not any(w in name for w in ("derived", "time_steps") for name in imported), (module, imported)
        assert not any(name.endswith(".plan") for name in imported), (module, imported)
    # the names others use are still importable from the config
    assert config.Scene is sections.Scene and config.Grains is apparatus.Grains
    assert list(config.field_docs()) == list(sections.field_docs())


@pytest.mark.parametrize(
    "change,field,allowed",
    [
        (lambda s: replace(s, drive=replace(s.drive, spring_constant=0.005)), "drive.spring_constant", "pi/2"),
        (lambda s: replace(s, drive=replace(s.drive, spring_constant=1e5)), "drive.spring_constant", "at least 50"),
        (lambda s: replace(s, numerics=replace(s.numerics, timestep=1e-4)), "numerics.timestep", "measured stable"),
        (lambda s: replace(s, plate=replace(s.plate, moment_of_inertia=1e-2)), "plate.moment_of_inertia", "kg m2"),
        (lambda s: replace(s, run=replace(s.run, measure_time=0.005)), "run.measure_time", "at least 10 samples"),
    ],
)
def test_plan_checks_a_scene_made_in_code(change, field, allowed):
    """A scene changed with dataclasses.replace skips scene_from_dict: make_plan checks it all,
    the scene's combinations first, then its derived numbers, before any geometry is built."""
    scene, _ = scenes.scene(scenes.TINY_BED)
    with pytest.raises(ConfigError) as err:
        make_plan(change(scene))
    assert err.value.field == field and allowed in str(err.value)


def test_still_base_needs_grains_and_a_moving_bed():
    with pytest.raises(ConfigError) as err:
        scenes.scene(scenes.CALIBRATION, cell__frozen_below=1.0)
    assert err.value.field == "cell.frozen_below" and "without grains" in str(err.value)
    with pytest.raises(ConfigError) as err:
        scenes.scene(scenes.TINY_BED, cell__fill_height=0.012, cell__frozen_below=4.5)
    assert err.value.field == "cell.frozen_below" and "4.5" in str(err.value) and "= 4 " in str(err.value)
    # the deepest base allowed, and none at all, pass
    scenes.scene(scenes.TINY_BED, cell__fill_height=0.012, cell__frozen_below=4)
    scenes.scene(scenes.TINY_BED, cell__frozen_below=0)


def test_neighbour_lists_refused_where_a_rebuild_could_miss_a_crossing():
    """every x timestep x the monitor's speed bound must stay within half the skin, check or not."""
    scene, _ = scenes.scene(scenes.TINY_BED)
    plan = make_plan(scene)
    n = math.floor(0.5 * plan.neighbor_skin / (plan.limits.max_rms_speed * plan.timestep))
    assert n == 4
    for check in (True, False):
        ok, _ = scenes.scene(scenes.TINY_BED, numerics__neighbor_every=n, numerics__neighbor_check=check)
        assert make_plan(ok).scene.numerics.neighbor_every == n
        bad, _ = scenes.scene(scenes.TINY_BED, numerics__neighbor_every=n + 1, numerics__neighbor_check=check)
        with pytest.raises(ConfigError, match="numerics.neighbor_every = 5 is invalid: a grain at the monitor"):
            make_plan(bad)
    wider, _ = scenes.scene(scenes.TINY_BED, numerics__neighbor_every=10, numerics__neighbor_skin=0.002)
    make_plan(wider)  # a wider skin allows rarer checks
    empty, _ = scenes.scene(scenes.TINY_BED, cell__fill_height=0.0, numerics__neighbor_every=1000)
    make_plan(empty)  # no grains, nothing to cross
    thin, _ = scenes.scene(scenes.TINY_BED, numerics__neighbor_skin=1e-5)
    make_plan(thin)  # neither neighbour field set: accepted as before these fields existed


def test_a_clearance_the_plate_rims_cannot_close_names_the_load_that_set_their_margin():
    from pathlib import Path

    data, _ = config.read_scene_file(Path(__file__).resolve().parents[2] / "scripts" / "stickslip_fast.toml")
    # rims 1 mm off the walls, the former default (the wedge rule, which refuses 1 mm, waived)
    data["plate"].update(mass=1.8, radial_clearance=0.001)
    data["numerics"]["allow_rim_wedge"] = True
    with pytest.raises(ConfigError) as err:
        make_plan(config.scene_from_dict(data))
    assert err.value.field == "plate.radial_clearance" and err.value.value == 0.001
    assert "plate.mass = 1.8 kg" in str(err.value) and "rim margin" in str(err.value)
    data["plate"]["mass"] = 1.0  # the file's own load: the same clearance closes
    make_plan(config.scene_from_dict(data))
