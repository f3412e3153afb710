"""The ``couette-dem`` command: its dispatch (a named command imports only its own module), its
shared argument rules, JSON policy and number formatter, ``check``'s settings and ``run --json``."""

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from couette_dem import cli
from couette_dem.runs.folder import RunFolder
from tests import scenes


def _registered(modules):
    parser = cli.build_parser(modules)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return set(sub.choices)


def test_command_table_matches_what_each_module_registers():
    for module in cli.COMMAND_MODULES:
        assert _registered((module,)) == {c for c, m in cli.COMMANDS.items() if m == module}, module
    assert _registered(cli.COMMAND_MODULES) == set(cli.COMMANDS)


def test_fbm_command_does_not_import_the_analysis_stack():
    code = (
        "import sys; from couette_dem.cli import main; "
        "rc = main(['fbm', '--bundles', '200', '--fibers', '10', '--json']); "
        "print('LOADED', 'couette_dem.analysis.torque.analyze' in sys.modules,"
        " 'couette_dem.scene.config' in sys.modules, rc)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "LOADED False False 0"


def test_unknown_command_and_top_level_help_still_list_every_command(capsys):
    assert cli.main(["no-such-command"]) == 2
    err = capsys.readouterr().err
    assert "invalid choice" in err and "contacts" in err and "fbm" in err
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    assert all(c in out for c in cli.COMMANDS)


def test_no_command_module_is_long():
    """The command modules parse, call one library function and print: a page each."""
    for path in Path(cli.__file__).parent.glob("*.py"):
        assert len(path.read_text().splitlines()) <= 150, path.name


def test_every_bootstrap_has_the_one_default():
    from couette_dem.cli import args
    from couette_dem.runs import analyses

    assert args.BOOTSTRAP == analyses.BOOTSTRAP
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    seen = []
    for name, command in sub.choices.items():
        for action in command._actions:
            if "--bootstrap" in action.option_strings:
                seen.append(name)
                assert action.default == args.BOOTSTRAP, name
                assert f"default {args.BOOTSTRAP}" in action.help, name
    assert set(seen) == {"sweep", "analyze", "analyze-trace", "fit", "contacts", "fbm", "report"}


def test_check_shows_the_machines_settings(tmp_path, capsys, monkeypatch):
    from couette_dem.common import settings

    monkeypatch.setenv("COUETTE_DEM_BEDS", str(tmp_path / "beds"))
    assert cli.main(["check", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"settings": settings.current().to_dict()}
    assert cli.main(["check"]) == 0
    out = capsys.readouterr().out
    assert f"{tmp_path / 'beds'} ($COUETTE_DEM_BEDS)" in out and "setting liggghts" in out
    path = scenes.write(tmp_path, scenes.CALIBRATION)
    assert cli.main(["check", str(path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["settings"]["beds"] == str(tmp_path / "beds") and report["n_grains"] == 0
    assert cli.main(["check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "spring_period" in out and "setting mpirun" in out


def test_bench_fbm_is_fbm_bench(capsys):
    argv = ["--bundles", "500", "--python-bundles", "5", "--repeats", "1", "--els-bundles", "500", "--json"]
    assert cli.main(["bench", "fbm", *argv]) == 0
    first = json.loads(capsys.readouterr().out)
    assert cli.main(["fbm-bench", *argv]) == 0
    second = json.loads(capsys.readouterr().out)
    assert set(first) == set(second) and first["bundles"] == second["bundles"] == 500


def test_one_json_policy():
    from couette_dem.common import jsonio

    data = {
        "nan": float("nan"),
        "inf": np.float64("-inf"),
        "array": np.array([1.0, np.nan]),
        "int": np.int64(3),
        "bool": np.bool_(True),
        "path": Path("a") / "b",
        2: (1, 2),
    }
    assert json.loads(jsonio.dumps(data)) == {
        "nan": None,
        "inf": None,
        "array": [1.0, None],
        "int": 3,
        "bool": True,
        "path": str(Path("a") / "b"),
        "2": [1, 2],
    }


def test_figures_print_with_one_formatter():
    from couette_dem.presentation.text import fmt, table

    assert [fmt(v) for v in (None, math.nan, math.inf, 0.123456, 12, True, [1.0, None])] == [
        "-",
        "-",
        "-",
        "0.1235",
        "12",
        "True",
        "[1, -]",
    ]
    assert table([("a", "1"), ("", ""), ("long label", "2")]).splitlines() == ["a           1", "", "long label  2"]


@pytest.mark.engine
def test_run_json_prints_the_outcome(tmp_path, capsys):
    path = scenes.write(tmp_path, scenes.CALIBRATION, run__measure_time=0.2)
    out = tmp_path / "run"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress", "--json"]) == 0
    outcome = json.loads(capsys.readouterr().out)
    assert outcome["folder"] == str(out) and outcome["trace"] == str(out / "trace.h5")
    assert outcome["wall_time_s"] > 0 and outcome["atom_steps_per_s"] > 0 and outcome["resumed_from_step"] is None
    assert RunFolder(out).finished() and RunFolder(out).is_run()
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress", "--resume"]) == 0
    assert capsys.readouterr().out.strip() == f"trace: {out / 'trace.h5'}"  # finished: nothing run again


def test_check_takes_a_sweep_file_and_checks_every_point(tmp_path, capsys):
    """``check SWEEP.toml`` expands and checks the sweep as ``sweep`` does, before anything runs:
    its points and listed runs; a bad key of the sweep file is refused in one line naming it."""
    root = Path(__file__).resolve().parents[2]
    assert cli.main(["check", str(root / "scripts" / "studies" / "mohr_coulomb.toml"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["points"] == 4 and report["listed_runs"] == 8 and report["swept"] == ["plate.mass"]
    bad = tmp_path / "sweep.toml"
    bad.write_text(f'base = "{root / "scripts" / "demo.toml"}"\nbogus = 1\n[sweep]\n"drive.omega" = [0.1]\n')
    assert cli.main(["check", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bogus = 1" in err and "unknown key" in err, err
    assert not list(tmp_path.iterdir())[1:]  # nothing written beside the file
