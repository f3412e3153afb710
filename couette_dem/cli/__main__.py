"""``python -m couette_dem.cli``: the ``couette-dem`` command."""

import sys

from couette_dem.cli import main

sys.exit(main())
