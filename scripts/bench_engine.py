"""``couette-dem bench engine``, as a script (see ``couette-dem bench engine --help``)."""

import sys

from couette_dem.cli import main

raise SystemExit(main(["bench", "engine", *sys.argv[1:]]))
