"""The walk of a scene through the package: which modules a command enters, in order
(``scripts/walk.py``).

:func:`walk` runs a command (``couette-dem run SCENE ...`` for the script) in this process under
a profile hook that records every call from one module of the package into another;
:func:`summary` gives the modules in the order they are first entered, how often each is
entered, and every call that climbs back up the layers of the import-linter contract (a module
calling into a layer above its own: a callback). A clean walk enters each module from above only.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

PACKAGE = "couette_dem"


def layers(pyproject: str | Path) -> list[list[str]]:
    """The layers of the contract in the file ``pyproject`` (``pyproject.toml``), top first,
    each a list of sibling packages."""
    data = tomllib.loads(Path(pyproject).read_text())
    (contract,) = [c for c in data["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]
    return [[name.strip() for name in layer.split("|")] for layer in contract["layers"]]


def layer_of(module: str, table: list[list[str]]) -> int | None:
    """Index of the layer holding ``module`` (0 = top), None for a module on no layer."""
    for i, siblings in enumerate(table):
        if any(module == s or module.startswith(s + ".") for s in siblings):
            return i
    return None


def walk(command: Callable[[list[str]], object], argv: list[str]) -> list[tuple[str, str, str]]:
    """(caller module, callee module, callee function) of every call between two modules of the
    package while ``command(argv)`` runs (e.g. :func:`couette_dem.cli.main`); what the command
    prints goes to stderr, so that stdout holds the walk alone."""
    calls: list[tuple[str, str, str]] = []

    def hook(frame, event, arg):
        if event != "call":
            return
        callee = frame.f_globals.get("__name__", "")
        caller_frame = frame.f_back
        caller = caller_frame.f_globals.get("__name__", "") if caller_frame is not None else ""
        if callee.startswith(PACKAGE) and caller.startswith(PACKAGE) and callee != caller:
            calls.append((caller, callee, frame.f_code.co_name))

    sys.setprofile(hook)
    try:
        with contextlib.redirect_stdout(sys.stderr):
            command(argv)
    finally:
        sys.setprofile(None)
    return calls


def summary(calls: list[tuple[str, str, str]], table: list[list[str]]) -> dict:
    """Modules in the order first entered, entries per module, and the calls that climb the
    layers ``table`` (:func:`layers`)."""
    order: list[str] = []
    entries: dict[str, int] = {}
    climbs = []
    for caller, callee, function in calls:
        if callee not in entries:
            order.append(callee)
        entries[callee] = entries.get(callee, 0) + 1
        a, b = layer_of(caller, table), layer_of(callee, table)
        if a is not None and b is not None and b < a:
            climbs.append({"from": caller, "to": callee, "function": function})
    return {
        "modules": order,
        "entries": entries,
        "calls": len(calls),
        "climbs": climbs,
        "packages": sorted({m.split(".")[1] for m in order if m.count(".") >= 1}),
    }


def format_walk(result: dict) -> str:
    """The walk as text: the counts, each module with its entries, the climbs."""
    lines = [
        f"{len(result['modules'])} modules entered, {result['calls']} calls between modules, "
        f"{len(result['climbs'])} climbing back up a layer"
    ]
    lines += [f"  {result['entries'][module]:5d}  {module}" for module in result["modules"]]
    lines += [f"  climbs: {c['from']} -> {c['to']}.{c['function']}" for c in result["climbs"]]
    return "\n".join(lines)
