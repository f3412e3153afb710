"""Print the figures behind the engine tests, measured in one run (about 2-3 min on 2 cores;
:mod:`couette_dem.bench.engine_checks` lists them):

    python scripts/engine_checks.py [--keep DIR]
"""

import argparse
import json
import sys
import tempfile
from pathlib import Path

from couette_dem.bench.engine_checks import engine_checks


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", default=None, help="keep the run folders here")
    args = parser.parse_args(argv)
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="couette_checks_"))
    root.mkdir(parents=True, exist_ok=True)
    print(json.dumps(engine_checks(root), indent=2, default=float))
    print(f"run folders in {root}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
