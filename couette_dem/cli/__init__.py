"""The ``couette-dem`` command.

Each group of sub-commands lives in its own module with a ``register(subparsers)`` function
that adds its parsers and sets ``func`` (called with the parsed namespace, returns an exit
code). Errors raised on purpose (:class:`couette_dem.common.errors.CouetteError`) are printed as one
clear message with exit code 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from couette_dem.common.errors import CouetteError

#: modules under couette_dem.cli that register sub-commands, in help order
COMMAND_MODULES = (
    "pipeline",
    "sweep_cmds",
    "study_cmds",
    "analysis_cmds",
    "profile_cmds",
    "contacts_cmds",
    "report_cmds",
    "fbm_cmds",
    "bench_cmds",
)

#: the module that registers each sub-command: a command line naming one imports only its
#: module (the analysis stack costs ~1.5 s to import, a third of a small ``fbm`` run).
#: ``tests/cli/test_cli.py`` checks it against what the modules register.
COMMANDS = {
    "check": "pipeline",
    "run": "pipeline",
    "sweep": "sweep_cmds",
    "study": "study_cmds",
    "analyze": "analysis_cmds",
    "analyze-trace": "analysis_cmds",
    "fit": "analysis_cmds",
    "profile": "profile_cmds",
    "stationarity": "profile_cmds",
    "contacts": "contacts_cmds",
    "report": "report_cmds",
    "fbm": "fbm_cmds",
    "bench": "bench_cmds",
    "fbm-bench": "bench_cmds",
}


class _Parser(argparse.ArgumentParser):
    """argparse, with a refused argument reported in one line (as every other refusal is)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser(modules: Sequence[str] = COMMAND_MODULES) -> argparse.ArgumentParser:
    """Return the top-level argument parser with the sub-commands of ``modules`` registered
    (all of them by default)."""
    from couette_dem.common.version import __version__

    parser = _Parser(
        prog="couette-dem",
        description="Sheared granular Couette cell (LIGGGHTS), torque statistics, fiber bundles.",
    )
    parser.add_argument("--version", action="version", version=f"couette-dem {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in modules:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the process exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    first = argv[0] if argv else None  # a command first: import its module only
    parser = build_parser((COMMANDS[first],) if first in COMMANDS else COMMAND_MODULES)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # --help, --version, or a refused argument (argparse's message printed)
        return int(exit_.code or 0)
    try:
        return int(args.func(args) or 0)
    except CouetteError as err:
        print(f"couette-dem {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"couette-dem {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of our output went away (e.g. `| head`): stop quietly, as Unix tools do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
