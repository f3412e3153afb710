"""The machine's settings, apart from the physics of a scene: read in one place.

==========================  =================================  ===============================
environment variable        setting                            default
==========================  =================================  ===============================
``COUETTE_DEM_LIGGGHTS``    the LIGGGHTS command                ``liggghts`` (Debian's)
``COUETTE_DEM_MPIRUN``      the MPI launcher (more than 1 rank) ``mpirun``
``COUETTE_DEM_BEDS``        the store of prepared beds          ``CACHE/beds``
``COUETTE_DEM_CACHE``       the cache folder (measured engine   ``~/.cache/couette_dem``
                            throughput)
==========================  =================================  ===============================

:func:`current` reads them each time it is called (a test or a command may set one first);
``couette-dem check`` shows them.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass
from pathlib import Path

#: environment variable of each setting
VARIABLES = {
    "liggghts": "COUETTE_DEM_LIGGGHTS",
    "mpirun": "COUETTE_DEM_MPIRUN",
    "beds": "COUETTE_DEM_BEDS",
    "cache": "COUETTE_DEM_CACHE",
}


@dataclass(frozen=True)
class Settings:
    """Where things are on this machine.

    Attributes
    ----------
    liggghts : str
        The LIGGGHTS command (a name on PATH or a path).
    mpirun : str
        The MPI launcher used when a scene asks for more than one rank.
    beds : Path
        The store of prepared beds (folder).
    cache : Path
        The cache folder: the engine's measured throughput (``throughput.json``).
    """

    liggghts: str
    mpirun: str
    beds: Path
    cache: Path

    def to_dict(self) -> dict[str, str]:
        """The settings as strings, with the variable that sets each (for ``check``)."""
        return {name: str(value) for name, value in asdict(self).items()}


def current() -> Settings:
    """The settings now: each from its environment variable, else its default."""
    env = os.environ
    cache = Path(env.get(VARIABLES["cache"]) or Path.home() / ".cache" / "couette_dem")
    beds = Path(env.get(VARIABLES["beds"]) or cache / "beds")
    return Settings(
        liggghts=env.get(VARIABLES["liggghts"]) or "liggghts",
        mpirun=env.get(VARIABLES["mpirun"]) or "mpirun",
        beds=beds,
        cache=cache,
    )
