"""A prepared bed, as a run starts from it: the engine state in the bed store.

The bed store (:mod:`couette_dem.beds`) makes and keeps beds; the deck writer
(:mod:`couette_dem.engine.deck`) starts a run from one: its restart file, and the plate's angle
there, which sets the motor's phase.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from couette_dem.common.files import BED_RESTART


@dataclass(frozen=True)
class Bed:
    """A prepared bed in the store.

    Attributes
    ----------
    key : str
        Hash of what the bed depends on (:func:`bed_key`).
    folder : Path
        Its folder in the store.
    step : int
        Engine step of its state.
    plate_angle : float
        Angle of the plate's marker bead about the axis at that step, rad.
    report : dict
        ``settle``, ``lay`` and ``preshear`` reports (see :func:`ensure_bed`).
    origin : str
        Where the bed came from: ``"prepared"`` on this machine, or ``"shipped"`` with the
        package (made by the same engine build, :mod:`couette_dem.beds.store`).
    """

    key: str
    folder: Path
    step: int
    plate_angle: float
    report: dict
    origin: str = "prepared"

    @property
    def restart(self) -> Path:
        """The restart file holding the bed's state."""
        return self.folder / BED_RESTART
