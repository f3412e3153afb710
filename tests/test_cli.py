"""The ``couette-dem`` command's dispatch: a named command imports only its own module."""

import argparse
import subprocess
import sys

from couette_dem import cli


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
