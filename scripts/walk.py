"""The walk of a scene through the package: which modules `couette-dem run` enters, in order
(:mod:`couette_dem.bench.walk`): a real run in this process, with a bed store of its own so that
the bed is prepared too, and every call that climbs back up the layers of ``pyproject.toml``.

    python3 scripts/walk.py [SCENE] [--out DIR] [--json]

``SCENE`` defaults to the shipped tiny bed (a minute of engine time on one core).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from couette_dem.bench import walk
from couette_dem.cli import main as command
from couette_dem.scene import config, library

PYPROJECT = Path(__file__).resolve().parent.parent / "pyproject.toml"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene", nargs="?", help="scene file (default: the shipped tiny bed)")
    parser.add_argument("--out", help="run folder (default: a temporary folder)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        scene = args.scene
        if scene is None:
            scene = str(Path(tmp) / "tiny_bed.toml")
            Path(scene).write_text(config.dumps_toml(library.data("tiny_bed")))
        out = args.out or str(Path(tmp) / "run")
        argv = ["run", scene, "--out", out, "--force", "--no-progress", "--beds", str(Path(tmp) / "beds")]
        result = walk.summary(walk.walk(command, argv), walk.layers(PYPROJECT))
    print(json.dumps(result, indent=2) if args.json else walk.format_walk(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
