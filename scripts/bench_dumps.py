"""``couette-dem bench dumps``, as a script (see ``couette-dem bench dumps --help``)."""

import sys

from couette_dem.cli import main

raise SystemExit(main(["bench", "dumps", *sys.argv[1:]]))
