"""The Python API (``import couette_dem as cd``): the names it exports and how they are imported,
its refusals, the worked example of docs/python.md run as it stands, and each verb against the
command it stands for: on the same folder, a record's ``data`` equals the command's ``--json``."""

import ast
import doctest
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import couette_dem as cd
from couette_dem.analysis import storage
from couette_dem.cli import main
from couette_dem.common import version
from couette_dem.common.errors import ConfigError, InputDataError, OutputExistsError, ReadError
from couette_dem.runs.folder import RunFolder
from couette_dem.scene import config, library
from tests import scenes

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "python.md"
#: the calibration scene measured for half a second: seconds of engine
SHORT = {"run__measure_time": 0.5}


def cli_json(capsys, *argv):
    """What ``couette-dem ARGV --json`` prints, parsed."""
    capsys.readouterr()
    assert main([*map(str, argv), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


# ===================================================================== the names
def test_import_is_cheap_and_the_api_comes_on_first_use():
    code = (
        "import sys, couette_dem as cd; before = [m for m in ('couette_dem.api', 'numpy') if m in sys.modules]; "
        "cd.load_scene; print(before, 'couette_dem.api' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["[]", "True"]


def test_every_name_is_exported_seen_by_type_checkers_and_documented():
    import couette_dem.api as api

    names = set(cd.__all__) - {"__version__"}
    assert names == set(api.__all__)
    tree = ast.parse((ROOT / "couette_dem" / "__init__.py").read_text())
    checked = next(n for n in tree.body if isinstance(n, ast.If) and ast.unparse(n.test) == "TYPE_CHECKING")
    assert {a.asname or a.name for imp in checked.body for a in imp.names} == names
    for name in names:
        assert getattr(cd, name) is getattr(api, name)
        doc = getattr(cd, name).__doc__
        sections = ("Attributes",) if isinstance(getattr(cd, name), type) else ("Parameters", "Returns", "Examples")
        assert doc and all(s in doc for s in sections), name
    assert set(dir(cd)) >= names and cd.__version__ == version.__version__
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        cd.nope  # noqa: B018


def test_the_docstrings_examples_that_need_no_engine():
    from couette_dem.api import analysing, running, sweeping

    for module in (running, analysing, sweeping):
        failed, _ = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert failed == 0, module.__name__


# ===================================================================== scenes and refusals
def test_load_scene_from_a_file_a_dict_or_a_scene_with_overrides(tmp_path):
    path = scenes.write(tmp_path, scenes.CALIBRATION)
    from_file = cd.load_scene(path, **SHORT)
    assert from_file == cd.load_scene(scenes.CALIBRATION, **SHORT) == cd.load_scene(from_file)
    assert from_file.run.measure_time == 0.5 and cd.load_scene(path).run.measure_time == 1.0
    with pytest.raises(ConfigError, match="measure_time = 0.5 is invalid: an override named section__key"):
        cd.load_scene(path, measure_time=0.5)
    with pytest.raises(ConfigError, match=r"run.measure_tim = 0.5 .*did you mean 'measure_time'"):
        cd.load_scene(path, run__measure_tim=0.5)
    with pytest.raises(ConfigError, match="must be an existing TOML file"):
        cd.load_scene(tmp_path / "absent.toml")
    with pytest.raises(ConfigError, match="a Scene, a scene file"):
        cd.load_scene(42)


@pytest.mark.parametrize("overrides", [{}, {"numerics__preset": "fast"}, {"numerics__preset": "fast", **SHORT}])
def test_a_scene_is_kept_as_the_keys_that_differ_from_their_defaults(overrides):
    for name in library.NAMES:
        scene, _ = library.scene(name, **overrides)
        given = config.given_keys(scene)
        assert config.scene_from_dict(config.parse_toml(config.dumps_toml(given))) == scene
    assert config.given_keys(library.scene("calibration")[0])["run"] == {"measure_time": 1.0}
    # a value the preset gives is left to the preset, as a file would
    preset, _ = library.scene("tiny_bed", numerics__preset="fast", grains__youngs_modulus=3.0e6)
    assert "grains" not in config.given_keys(preset) and config.given_keys(preset)["numerics"] == {"preset": "fast"}


def test_refusals_before_any_engine(tmp_path):
    kept = tmp_path / "mine"
    kept.mkdir()
    (kept / "notes.txt").write_text("keep me")
    with pytest.raises(OutputExistsError, match="not empty"):
        cd.run(scenes.CALIBRATION, kept, progress=False)
    with pytest.raises(OutputExistsError, match="not a couette_dem run folder"):
        cd.run(scenes.CALIBRATION, kept, force=True, progress=False)
    assert [p.name for p in kept.iterdir()] == ["notes.txt"]
    with pytest.raises(ConfigError, match="drive.spring_constant"):
        cd.run({**scenes.CALIBRATION, "drive": {"spring_constant": -1.0}}, tmp_path / "run", progress=False)
    assert not (tmp_path / "run").exists()
    with pytest.raises(ReadError, match="is not a run folder"):
        cd.open_run(kept)
    with pytest.raises(ReadError, match="no sweep table|sweep table"):
        cd.open_sweep(kept)
    with pytest.raises(InputDataError, match=r"values: 1 of the 3 values are not finite"):
        cd.fit([1.0, float("nan"), 2.0])
    with pytest.raises(InputDataError, match=r"one-dimensional, got the shape \(1, 2\)"):
        cd.fit([[1.0, 2.0]])
    with pytest.raises(ConfigError, match="column"):
        cd.fit([1.0, 2.0], column=0)


def test_plan_is_what_check_prints(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the report says whether the outputs fit on the current folder's disk
    path = scenes.write(tmp_path, scenes.TINY_BED)
    planned = cd.plan(path)
    assert planned.report == cli_json(capsys, "check", path)
    assert planned.plan.n_grains == planned.report["n_grains"] > 0
    assert cd.plan(cd.load_scene(path)).report == planned.report  # a Scene and its file plan alike
    assert planned.predicted_wall_time == planned.report["predicted_wall_time"] > 0


def test_fit_of_values_and_of_their_file_is_what_fit_prints(tmp_path, capsys):
    values = np.random.default_rng(3).lognormal(0.0, 0.4, 600) + 1.0
    path = tmp_path / "values.npy"
    np.save(path, values)
    expected = cli_json(capsys, "fit", path, "--bootstrap", "20", "--independent")
    by_file = cd.fit(path, bootstrap=20, independent=True)
    assert by_file.data == expected == cd.fit(values, bootstrap=20, independent=True).data
    assert by_file.preferred == expected["preferred"] and by_file.n == 600
    assert by_file.mean == pytest.approx(values.mean()) and by_file.effective_sample_size == 600


# ===================================================================== the page's example
def _page_blocks():
    return re.findall(r"^```python\n(.*?)^```", PAGE.read_text(), flags=re.M | re.S)


@pytest.mark.engine
def test_the_pages_worked_example_runs(tmp_path, monkeypatch, capsys):
    """Every ``python`` block of docs/python.md, in order, in one namespace, in an empty folder
    (the ``py`` blocks need a bed or a sweep: they are the calls tested below)."""
    blocks = _page_blocks()
    assert len(blocks) >= 5
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(PAGE), "exec"), namespace)
    record, stats = namespace["record"], namespace["stats"]
    assert record.finished and record.path == Path("calibration_run")
    assert stats.data == cli_json(capsys, "analyze", "calibration_run", "--bootstrap", "50")
    assert namespace["verdict"].n == len(record.trace)


# ===================================================================== runs against the commands
@pytest.fixture(scope="module")
def calibration(tmp_path_factory):
    """One short run of the plate on its spring, by :func:`cd.run` (shared by the tests below)."""
    folder = tmp_path_factory.mktemp("api_calibration") / "run"
    record = cd.run(cd.load_scene(scenes.CALIBRATION, **SHORT), folder, progress=False, plot=False)
    return record


@pytest.mark.engine
def test_run_and_open_run_give_the_folders_files(calibration):
    folder = RunFolder(calibration.path)
    opened = cd.open_run(calibration)
    assert calibration.finished and opened.finished and opened.outcome is None
    assert calibration.outcome.wall_time > 0 and calibration.outcome.trace_path == folder.trace_file
    assert opened.scene == folder.scene() == cd.load_scene(scenes.CALIBRATION, **SHORT)
    assert opened.provenance == folder.provenance() == calibration.provenance
    trace = folder.trace()
    assert set(opened.trace.data) == set(storage.TRACE_DATASETS) and len(opened.trace) == 500
    for name, values in trace.data.items():
        np.testing.assert_array_equal(opened.trace[name], values)
    assert opened.plan().n_samples == 500
    # the folder keeps the keys given, not every default: its report tells them apart
    given = config.parse_toml(folder.scene_text())
    assert given["run"] == {"measure_time": 0.5} and "sample_rate" not in given["run"]


@pytest.mark.engine
def test_a_finished_run_resumed_is_not_run_again(calibration):
    again = cd.run(calibration.scene, calibration.path, resume=True, progress=False)
    assert again.provenance == calibration.provenance and again.finished and again.outcome.wall_time == 0.0


@pytest.mark.engine
def test_analyze_is_what_analyze_prints(calibration, capsys):
    options = ("--bootstrap", "20", "--skip", "0.05")
    expected = cli_json(capsys, "analyze", calibration.path, *options)
    stats = cd.analyze(str(calibration.path), bootstrap=20, skip=0.05)
    assert stats.data == expected
    assert cd.analyze(calibration, bootstrap=20, skip=0.05).data == expected  # a record is its folder
    assert stats.n_samples == expected["n_samples"] and stats.preferred == expected["preferred"]
    assert stats.mean == expected["reaction_torque"]["mean"] and stats.skipped_s == 0.05
    in_memory = cd.analyze(calibration.trace, bootstrap=20, skip=0.05).data
    assert "slips_file" not in in_memory and in_memory == {k: v for k, v in expected.items() if k != "slips_file"}


# ===================================================================== a bed: profile and contacts
@pytest.fixture(scope="module")
def bed(tmp_path_factory):
    """The tiny bed measured for 0.1 s with two particle and two contact snapshots."""
    scene = cd.load_scene(
        scenes.TINY_BED, run__measure_time=0.1, output__particles_every=0.05, output__contacts_every=0.05
    )
    return cd.run(scene, tmp_path_factory.mktemp("api_bed") / "run", progress=False, plot=False)


@pytest.mark.engine
@pytest.mark.filterwarnings("ignore:the bed was still moving")  # a short settle suffices here
def test_profile_is_what_profile_prints(bed, capsys):
    expected = cli_json(capsys, "profile", bed.path, "--skip-snapshots", "0")
    shear = cd.profile(bed, skip_snapshots=0)
    assert shear.data == expected and expected["run_dir"] == str(bed.path)
    assert shear.n_snapshots == expected["n_snapshots"] == 2
    assert shear.z.shape == shear.v_theta.shape == shear.phi.shape == (len(expected["z"]),)
    assert shear.mu_eff == pytest.approx(expected["mu_eff"])


@pytest.mark.engine
@pytest.mark.filterwarnings("ignore:the bed was still moving")  # a short settle suffices here
def test_contacts_are_what_contacts_prints(bed, capsys):
    expected = cli_json(capsys, "contacts", bed.path, "--bootstrap", "20", "--fbm-bundles", "0")
    forces = cd.contacts(bed, bootstrap=20, rfbm=None)
    assert forces.data == expected
    assert forces.n_snapshots == expected["n_snapshots"] == 2
    assert forces.n_contacts_mean == expected["n_contacts_mean"] > 0
    assert forces.mean_normal_force == expected["normal_force"]["mean"] > 0


# ===================================================================== a sweep
@pytest.mark.engine
def test_sweep_and_open_sweep_are_what_sweep_prints(tmp_path, capsys, monkeypatch):
    (tmp_path / "base.toml").write_text(config.dumps_toml(library.with_overrides(scenes.CALIBRATION, **SHORT)))
    sweep_file = tmp_path / "omega.toml"
    sweep_file.write_text('base = "base.toml"\n\n[sweep]\n"drive.omega" = [0.05, 0.1]\n')
    out = tmp_path / "omega_sweep"
    rows = cd.sweep(sweep_file, out, bootstrap=20, progress=False)
    assert [r["status"] for r in rows] == ["done", "done"] and [r["drive.omega"] for r in rows] == [0.05, 0.1]
    assert cd.open_sweep(out, as_frame=False) == rows
    assert cli_json(capsys, "sweep", sweep_file, "--out", out, "--resume", "--bootstrap", "20", "--no-progress") == rows
    pd = pytest.importorskip("pandas")
    table = cd.open_sweep(out)
    assert isinstance(table, pd.DataFrame) and list(table["drive.omega"]) == [0.05, 0.1]
    assert table.attrs["units"]["drive.omega"] == "rad/s" and list(table.columns[:2]) == ["point", "drive.omega"]
    np.testing.assert_allclose(table["mean_torque"], [r["mean_torque"] for r in rows])
    monkeypatch.setitem(sys.modules, "pandas", None)  # as where pandas is not installed
    with pytest.raises(ImportError, match=r"needs pandas: pip install 'couette_dem\[notebook\]'"):
        cd.open_sweep(out)
    assert cd.open_sweep(out, as_frame=False) == rows
