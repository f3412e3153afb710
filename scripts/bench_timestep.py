"""``couette-dem bench timestep``, as a script (see ``couette-dem bench timestep --help``)."""

import sys

from couette_dem.cli import main

raise SystemExit(main(["bench", "timestep", *sys.argv[1:]]))
