"""The bed store: where prepared beds are kept, and what makes two beds the same.

A bed depends on the cell (not its still base, ``cell.frozen_below``, made when measuring from
the bed), the grains, the plate, the numerics (the time step itself, the stiffness and the
skin, not the ranks), the seed, the fill and landing times and the ``[prepare]`` keys, but not
on the drive or the measuring schedule. :func:`bed_key` hashes
exactly those (:func:`bed_inputs`). The store is the bed folder of the machine's settings
(``COUETTE_DEM_BEDS``, default ``~/.cache/couette_dem/beds``), one folder per key::

    bed.json        what the bed is: its key, the scene parts it depends on, the reports of
                    settling, landing and pre-shear, the step and plate angle it ends at
    bed.restart     the engine's state (positions, velocities, contact history)
    prepare.txt     the engine's screen output; preshear.txt the pre-shear trace

:func:`couette_dem.beds.prepare.ensure_bed` makes a bed the store lacks.

Shipped beds: the package carries prepared beds of its demo scene in ``beds/shipped/KEY/``
(:data:`SHIPPED`; ``bed.json`` and ``bed.restart`` only), so that a fresh machine does not
spend minutes preparing them. A restart file is the engine build's own binary format, so a
shipped bed is used only by the build that wrote it: its ``bed.json`` names the engine's
version string (``liggghts -h``), and a different build prepares the bed afresh, with a
warning (:func:`shipped_bed`). ``scripts/ship_demo_bed.py`` makes them.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from pathlib import Path

from couette_dem.common import settings
from couette_dem.common.files import BED_JSON, BED_RESTART
from couette_dem.engine.state import Bed
from couette_dem.scene.derived import bed_seed
from couette_dem.scene.plan import Plan

#: bumped whenever the preparation decks change, so that old beds are not reused
BED_FORMAT = 3


def default_store() -> Path:
    """The bed store of this machine's settings (:mod:`couette_dem.common.settings`)."""
    return settings.current().beds


#: numerics keys that do not change a bed: how many ranks compute it, what watches the engine and
#: what the plan lets through
NOT_IN_BED_KEY = ("ranks", "monitor_interval", "max_overlap", "allow_unmeasured_timestep", "allow_rim_wedge", "preset")

#: cell keys that do not change a bed: the still base is made when measuring, from the bed
CELL_NOT_IN_BED_KEY = ("frozen_below",)


def bed_inputs(plan: Plan) -> dict:
    """What the bed of ``plan`` depends on, as a JSON-ready dict (hashed by :func:`bed_key`)."""
    s = plan.scene
    numerics = {k: v for k, v in asdict(s.numerics).items() if k not in NOT_IN_BED_KEY}
    cell = {k: v for k, v in asdict(s.cell).items() if k not in CELL_NOT_IN_BED_KEY}
    prepare = asdict(s.prepare)
    prepare.pop("seed_offset")  # folded into the seed, so that beds made before it keep their keys
    if prepare["preshear_time"] > 0:  # the drive of the pre-shear, resolved
        prepare["omega"] = s.prepare.omega if s.prepare.omega is not None else s.drive.omega
        prepare["spring_constant"] = (
            s.prepare.spring_constant if s.prepare.spring_constant is not None else s.drive.spring_constant
        )
    else:
        for key in ("omega", "spring_constant", "chunk_time", "tolerance"):
            prepare.pop(key)
    return {
        "format": BED_FORMAT,
        "cell": cell,
        "grains": asdict(s.grains),
        "plate": asdict(s.plate),
        "numerics": numerics,
        "timestep": plan.timestep,
        "seed": bed_seed(s),
        "settle_time": s.run.settle_time,
        "lay_time": s.run.lay_time,
        "prepare": prepare,
    }


def bed_key(plan: Plan) -> str:
    """SHA-256 (first 20 hex digits) of :func:`bed_inputs`."""
    text = json.dumps(bed_inputs(plan), sort_keys=True, default=float)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def load_bed(folder: Path) -> Bed | None:
    """The bed kept in ``folder``, or None if it is not complete."""
    meta = folder / BED_JSON
    if not (meta.is_file() and (folder / BED_RESTART).is_file()):
        return None
    data = json.loads(meta.read_text())
    return Bed(
        data["key"],
        folder,
        int(data["step"]),
        float(data["plate_angle"]),
        data["report"],
        data.get("origin", "prepared"),
    )


#: the beds shipped with the package, one folder per key
SHIPPED = Path(__file__).parent / "shipped"

#: the files a shipped bed carries
SHIPPED_FILES = (BED_JSON, BED_RESTART)


def shipped_bed(key: str, engine_version: str) -> tuple[Path | None, str]:
    """The shipped bed of ``key`` if the engine ``engine_version`` can read it.

    Returns
    -------
    (Path or None, str)
        Its folder (None if there is none, or it was made by another engine build) and why
        not, empty when it can be used.
    """
    folder = SHIPPED / key
    if load_bed(folder) is None:
        return None, ""
    made_by = json.loads((folder / BED_JSON).read_text()).get("engine_version")
    if made_by != engine_version:
        return None, (
            f"the bed shipped with the package for this scene (key {key}) was written by "
            f"{made_by!r}, and this engine is {engine_version!r}; its restart file is that "
            "build's own format, so the bed is prepared afresh"
        )
    return folder, ""


def bed_status(plan: Plan, store: Path | None = None, engine_version: str | None = None) -> str:
    """Where the bed of ``plan`` would come from: ``"store"`` (prepared already, in ``store``,
    default :func:`default_store`), ``"shipped"`` (with the package, written by the engine
    ``engine_version``, default the installed one) or ``"prepare"`` (it is to be made)."""
    key = bed_key(plan)
    if load_bed((store or default_store()) / key) is not None:
        return "store"
    if load_bed(SHIPPED / key) is None:
        return "prepare"
    if engine_version is None:
        from couette_dem.engine.runner import EngineProfile

        engine_version = EngineProfile().version()
    return "shipped" if shipped_bed(key, engine_version)[0] is not None else "prepare"
