"""The bed store: where prepared beds are kept, and what makes two beds the same.

A bed depends on the cell (not its still base, ``cell.frozen_below``, made when measuring from
the bed), the grains (their rolling resistance only when it is on), the plate, the numerics
(the time step itself, the stiffness and the skin, not the ranks), the seed, the fill and
landing times and the ``[prepare]`` keys, but not on the drive or the measuring schedule.
:func:`bed_key` hashes exactly those (:func:`bed_inputs`). The store is the bed folder of the machine's settings
(``COUETTE_DEM_BEDS``, default ``~/.cache/couette_dem/beds``), one folder per key::

    bed.json        what the bed is: its key, the scene parts it depends on, the reports of
                    settling, landing and pre-shear, the step and plate angle it ends at, and
                    the size and SHA-256 of its restart file
    bed.restart     the engine's state (positions, velocities, contact history)
    prepare.txt     the engine's screen output; preshear.txt the pre-shear trace
    KEY.lock        beside the folder: held while the bed is looked up or prepared

A bed whose ``bed.json`` cannot be read, or whose restart file is not the one it records (cut
short, changed), is corrupt (:class:`CorruptBedError` from :func:`load_bed`) and never used:
:func:`couette_dem.beds.prepare.ensure_bed` moves it aside to ``KEY.corrupt`` and prepares it
afresh, saying so.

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
from couette_dem.common.errors import ReadError
from couette_dem.common.files import BED_JSON, BED_RESTART
from couette_dem.engine.state import Bed
from couette_dem.scene.derived import bed_seed
from couette_dem.scene.plan import Plan
from couette_dem.scene.rolling import ROLLING_KEYS, bed_rolling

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
    # rolling resistance only when on, so that the beds of smooth grains keep their keys
    grains = {k: v for k, v in asdict(s.grains).items() if k not in ROLLING_KEYS} | bed_rolling(s.grains)
    return {
        "format": BED_FORMAT,
        "cell": cell,
        "grains": grains,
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


class CorruptBedError(ReadError):
    """A prepared bed's files are there but unusable: ``bed.json`` is not readable, or the
    restart file is not the one it records."""


#: bed.json's keys that a bed needs
BED_KEYS = ("key", "step", "plate_angle", "report")


def file_sha256(path: Path) -> str:
    """SHA-256 of the file ``path`` (hex), read in chunks."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def restart_record(folder: Path) -> dict:
    """The size (bytes) and SHA-256 of ``folder``'s restart file, as ``bed.json`` records them."""
    path = folder / BED_RESTART
    return {"restart_bytes": path.stat().st_size, "restart_sha256": file_sha256(path)}


def _read_meta(folder: Path) -> dict:
    """``bed.json`` of ``folder``, checked against its restart file; CorruptBedError naming the
    file and what is wrong otherwise."""
    meta = folder / BED_JSON
    try:
        data = json.loads(meta.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise CorruptBedError(f"{meta} is not readable JSON ({err})") from err
    missing = [k for k in BED_KEYS if not isinstance(data, dict) or k not in data]
    if missing:
        raise CorruptBedError(f"{meta} lacks {', '.join(missing)}")
    restart = folder / BED_RESTART
    size = restart.stat().st_size
    if "restart_bytes" in data and size != data["restart_bytes"]:
        raise CorruptBedError(f"{restart} holds {size} bytes, {meta} records {data['restart_bytes']} (cut short?)")
    if "restart_sha256" in data and file_sha256(restart) != data["restart_sha256"]:
        raise CorruptBedError(f"{restart} is not the file {meta} records (its SHA-256 differs)")
    return data


def load_bed(folder: Path) -> Bed | None:
    """The bed kept in ``folder``, or None if it is not complete (bed.json or bed.restart absent).

    Raises
    ------
    CorruptBedError
        When both are there but unusable (see :class:`CorruptBedError`); beds prepared before
        ``bed.json`` recorded its restart file are checked for readable metadata only.
    """
    if not ((folder / BED_JSON).is_file() and (folder / BED_RESTART).is_file()):
        return None
    data = _read_meta(folder)
    try:
        return Bed(
            str(data["key"]),
            folder,
            int(data["step"]),
            float(data["plate_angle"]),
            data["report"],
            data.get("origin", "prepared"),
        )
    except (TypeError, ValueError) as err:
        raise CorruptBedError(f"{folder / BED_JSON}: step or plate_angle is not a number ({err})") from err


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
    try:
        if load_bed(folder) is None:
            return None, ""
    except CorruptBedError as err:
        return None, f"the bed shipped with the package for this scene is unusable ({err}): it is prepared afresh"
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
    try:
        if load_bed((store or default_store()) / key) is not None:
            return "store"
    except CorruptBedError:
        pass  # moved aside and prepared afresh by the run
    if not (SHIPPED / key / BED_JSON).is_file():
        return "prepare"
    if engine_version is None:
        from couette_dem.engine.runner import EngineProfile

        engine_version = EngineProfile().version()
    return "shipped" if shipped_bed(key, engine_version)[0] is not None else "prepare"
