"""The walk of a scene through the package: which modules `couette-dem run` enters, in order.

Runs ``couette-dem run SCENE --out OUT`` in this process (the real engine, a bed store of its
own so that the bed is prepared too) under a profile hook that records every call from one
module of the package into another. Prints the modules in the order they are first entered,
how often each is entered, and every call that climbs back up the layers of the import-linter
contract in ``pyproject.toml`` (a module calling into a layer above its own: a callback). A
clean walk enters each module from above only.

Usage::

    python3 scripts/walk.py [SCENE] [--out DIR] [--json]

``SCENE`` defaults to the shipped tiny bed (a minute of engine time on one core).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import tempfile
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "couette_dem"


def layers() -> list[list[str]]:
    """The layers of the contract, top first, each a list of sibling packages."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    (contract,) = [c for c in data["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]
    return [[name.strip() for name in layer.split("|")] for layer in contract["layers"]]


def layer_of(module: str, table: list[list[str]]) -> int | None:
    """Index of the layer holding ``module`` (0 = top), None for a module on no layer."""
    for i, siblings in enumerate(table):
        if any(module == s or module.startswith(s + ".") for s in siblings):
            return i
    return None


def walk(argv: list[str]) -> list[tuple[str, str, str]]:
    """(caller module, callee module, callee function) of every call between two modules of the
    package while the command line ``argv`` of ``couette-dem`` runs."""
    from couette_dem.cli import main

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
    try:  # the command's own report goes to stderr, so that stdout holds the walk alone
        with contextlib.redirect_stdout(sys.stderr):
            main(argv)
    finally:
        sys.setprofile(None)
    return calls


def summary(calls: list[tuple[str, str, str]]) -> dict:
    """Modules in the order first entered, entries per module, and the calls that climb."""
    table = layers()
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene", nargs="?", help="scene file (default: the shipped tiny bed)")
    parser.add_argument("--out", help="run folder (default: a temporary folder)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        scene = args.scene
        if scene is None:
            from couette_dem.scene import config, library

            scene = str(Path(tmp) / "tiny_bed.toml")
            Path(scene).write_text(config.dumps_toml(library.data("tiny_bed")))
        out = args.out or str(Path(tmp) / "run")
        argv = ["run", scene, "--out", out, "--force", "--no-progress", "--beds", str(Path(tmp) / "beds")]
        result = summary(walk(argv))
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(
        f"{len(result['modules'])} modules entered, {result['calls']} calls between modules, "
        f"{len(result['climbs'])} climbing back up a layer"
    )
    for module in result["modules"]:
        print(f"  {result['entries'][module]:5d}  {module}")
    for climb in result["climbs"]:
        print(f"  climbs: {climb['from']} -> {climb['to']}.{climb['function']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
