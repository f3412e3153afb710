"""``provenance.json``, typed: what a run records of itself, each key of the file named here once.

:class:`Provenance` is the file's JSON object: each of its attributes is a key (its sections
typed: the engine's :class:`Invocation` records, the :class:`BedRecord` of the prepared bed, the
:class:`BranchRecord` of a branched replica). Folders written before a key was stored read with
it None (an empty mapping for the sections); keys this layout does not know are kept in
:attr:`Provenance.extra` and written back, so that rewriting the provenance of an older folder
loses nothing. A run folder opens as a :class:`couette_dem.runs.record.RunRecord`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from couette_dem.common.errors import ReadError

if TYPE_CHECKING:  # annotations only
    from couette_dem.engine.state import Bed

#: the stages of a prepared bed that cost engine time (its report's sections with ``wall_time_s``)
BED_STAGES = ("settle", "preshear")


def _known(cls: type, data: Mapping[str, Any]) -> dict[str, Any]:
    """The entries of ``data`` that are fields of the dataclass ``cls`` (the rest unknown)."""
    names = {f.name for f in fields(cls)}
    return {k: v for k, v in data.items() if k in names}


def _number(value: Any) -> float | None:
    return None if value is None else float(value)


def _integer(value: Any) -> int | None:
    return None if value is None else int(value)


@dataclass(frozen=True)
class Monitor:
    """The stability watch's summary of one invocation (:meth:`couette_dem.engine.watch.Watch.summary`).

    Attributes
    ----------
    samples : int or None
        Monitor lines read.
    max_overlap : float or None
        Largest grain overlap seen, m.
    max_rms_speed : float or None
        Largest rms grain speed seen, m/s.
    overlap_limit : float or None
        The overlap that stops the run, m.
    speed_limit : float or None
        The rms speed that stops the run, m/s.
    """

    samples: int | None = None
    max_overlap: float | None = None
    max_rms_speed: float | None = None
    overlap_limit: float | None = None
    speed_limit: float | None = None

    @classmethod
    def from_json(cls, data: Mapping[str, Any] | None) -> Monitor | None:
        """The summary of its JSON object (None for none)."""
        return cls(**_known(cls, data)) if isinstance(data, Mapping) and data else None

    def as_dict(self) -> dict[str, Any]:
        """The summary as the watch gives it (units as the attributes')."""
        return asdict(self)


@dataclass(frozen=True)
class Invocation:
    """One engine invocation of the run (the measuring run, a resumption, a branch).

    Attributes
    ----------
    argv : tuple of str
        The command line, the MPI launcher's included.
    ranks : int or None
        MPI ranks it ran on (None in folders written before it was stored: the run's ``ranks``).
    wall_time_s : float or None
        Wall-clock time the engine ran, s.
    first_step : int or None
        Engine step it started at.
    atom_steps : int or None
        Atoms times steps it advanced.
    peak_rss_mb : float or None
        Largest resident set of any of its engine processes, MB.
    returncode : int or None
        The engine's exit status (an invocation is recorded when it succeeded, or when a killed
        one is found by the run's resumption: None).
    monitor : Monitor or None
        The stability watch's summary.
    cpu_time_s : float or None
        CPU time (user + system) of its engine processes, the ranks' summed, s; None in folders
        written before it was stored, and for a killed invocation.
    killed : bool
        It was stopped from outside before it ended, and recorded when the run was resumed
        (:mod:`couette_dem.runs.interrupted`): its wall time runs from its start to the last
        write of the screen file, its atom steps to the last sample of ``trace.txt``.
    """

    argv: tuple[str, ...] = ()
    ranks: int | None = None
    wall_time_s: float | None = None
    first_step: int | None = None
    atom_steps: int | None = None
    peak_rss_mb: float | None = None
    returncode: int | None = None
    monitor: Monitor | None = None
    cpu_time_s: float | None = None
    killed: bool = False

    def core_seconds(self, ranks: int) -> float:
        """The compute it took, s: its CPU time where recorded, else its wall time times its
        ranks (``ranks`` where it does not name them)."""
        if self.cpu_time_s is not None:
            return float(self.cpu_time_s)
        return float(self.wall_time_s or 0.0) * (self.ranks or ranks)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Invocation:
        known = _known(cls, data)
        return cls(
            argv=tuple(known.get("argv") or ()),
            ranks=_integer(known.get("ranks")),
            wall_time_s=_number(known.get("wall_time_s")),
            first_step=_integer(known.get("first_step")),
            atom_steps=_integer(known.get("atom_steps")),
            peak_rss_mb=_number(known.get("peak_rss_mb")),
            returncode=_integer(known.get("returncode")),
            monitor=Monitor.from_json(known.get("monitor")),
            cpu_time_s=_number(known.get("cpu_time_s")),
            killed=bool(known.get("killed", False)),
        )


@dataclass(frozen=True)
class BedRecord:
    """The prepared bed a run was measured from, as its provenance records it.

    Attributes
    ----------
    key : str
        The bed's key in the store (:func:`couette_dem.beds.store.bed_key`).
    folder : Path
        Its folder in the store when the run was made (it may be gone since).
    step : int
        Engine step of its state.
    plate_angle : float
        Angle of the plate's marker bead at that step, rad.
    report : dict
        Its ``settle``, ``lay`` and ``preshear`` reports (wall times s, drifts, verdicts).
    origin : str
        ``"prepared"`` on the machine that ran, or ``"shipped"`` with the package (folders
        written before it was stored: ``"prepared"``).
    """

    key: str
    folder: Path
    step: int
    plate_angle: float
    report: dict[str, Any] = field(default_factory=dict)
    origin: str = "prepared"

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> BedRecord:
        known = _known(cls, data)
        return cls(
            key=str(known["key"]),
            folder=Path(known["folder"]),
            step=int(known["step"]),
            plate_angle=float(known["plate_angle"]),
            report=dict(known.get("report") or {}),
            origin=str(known.get("origin") or "prepared"),
        )

    @classmethod
    def of(cls, bed: Bed) -> BedRecord:
        """The record of a bed of the store (:class:`couette_dem.engine.state.Bed`)."""
        return cls(bed.key, Path(bed.folder), bed.step, bed.plate_angle, bed.report, bed.origin)

    def bed(self) -> Bed:
        """The bed as a run starts from it (:class:`couette_dem.engine.state.Bed`)."""
        from couette_dem.engine.state import Bed

        return Bed(self.key, self.folder, self.step, self.plate_angle, self.report, self.origin)

    @property
    def wall_time_s(self) -> float:
        """Engine wall time the bed took to make: its fill and its pre-shear, s (0 where unknown)."""
        return sum(float((self.report.get(k) or {}).get("wall_time_s") or 0.0) for k in BED_STAGES)

    @property
    def cpu_time_s(self) -> float | None:
        """Engine CPU time (the ranks' summed) the bed took to make, s; None where a stage that
        ran did not record it (beds made before it was)."""
        stages = [self.report.get(k) or {} for k in BED_STAGES]
        ran = [st for st in stages if st.get("wall_time_s")]
        if any(st.get("cpu_time_s") is None for st in ran):
            return None
        return sum(float(st["cpu_time_s"]) for st in ran)

    def to_json(self) -> dict[str, Any]:
        return {**asdict(self), "folder": str(self.folder)}


@dataclass(frozen=True)
class Preparation:
    """How the prepared bed's stages ended, as a run's provenance records them (its ``stages``:
    the bed's ``settle`` and ``lay`` reports). None where an older folder lacks an entry.

    Attributes
    ----------
    settled : bool or None
        Whether the poured bed's rms grain speed fell below the settle speed within the longest
        settle.
    rms_speed : float or None
        The bed's rms grain speed at the end of the settle, m/s.
    settle_wall_time_s : float or None
        Engine wall time of the fill, settle and lay (one invocation), s.
    plate_landed : bool or None
        Whether the laid plate had landed within the longest lay.
    """

    settled: bool | None = None
    rms_speed: float | None = None
    settle_wall_time_s: float | None = None
    plate_landed: bool | None = None

    @classmethod
    def from_json(cls, stages: Mapping[str, Any]) -> Preparation:
        """The preparation of a provenance's ``stages`` (a bed's report)."""
        settle = stages.get("settle") or {}
        lay = stages.get("lay") or {}
        return cls(
            settled=settle.get("settled"),
            rms_speed=_number(settle.get("rms_speed")),
            settle_wall_time_s=_number(settle.get("wall_time_s")),
            plate_landed=lay.get("landed"),
        )


@dataclass(frozen=True)
class BranchRecord:
    """Where a branched replica (:mod:`couette_dem.runs.branch`) came from.

    Attributes
    ----------
    trunk : str
        The trunk's run folder (absolute).
    trunk_seed : int
        The trunk's ``run.seed``.
    seed : int
        The seed of the branch's kicks.
    start_step : int
        Engine step of the trunk's restart file it continued.
    perturbation : float
        Kick rms over the plate-edge speed (dimensionless).
    kick_sigma : float
        Kick rms per velocity component, m/s.
    """

    trunk: str
    trunk_seed: int
    seed: int
    start_step: int
    perturbation: float
    kick_sigma: float


@dataclass(frozen=True)
class Provenance:
    """``provenance.json``: each attribute is a key of the file.

    Attributes
    ----------
    couette_dem_version, engine_version, python : str or None
        The versions that made the run.
    scene_sha256 : str or None
        SHA-256 of the scene file's text.
    host, platform : str or None
        The machine.
    cpu_count : int or None
        Its CPUs.
    ranks : int or None
        MPI ranks of the run.
    derived : dict
        The plan's numbers (:meth:`couette_dem.scene.plan.Plan.summary`, SI units).
    cell_data : dict
        The data file's bead counts and ids: ``n_plate``, ``n_floor``, ``n_grains``,
        ``marker_id``, ``driver_ids``, ``driver_radius`` (m).
    bed : BedRecord or None
        The prepared bed (None: a scene without grains).
    stages : dict
        The bed's stage reports as the run recorded them (older folders: the stage markers).
    started, finished : str or None
        Local dates, ISO 8601; ``finished`` None while the run has not ended.
    invocations : tuple of Invocation
        The engine's invocations, in order.
    wall_time_s : float or None
        Engine wall time of the invocations, s (written when the run ends).
    atom_steps_per_s : float or None
        Throughput of the invocations, atom-steps/s.
    frozen_base : dict or None
        The still base the measuring run made from its bed (grain counts).
    branch : BranchRecord or None
        Where a branched replica came from.
    running : dict or None
        The engine invocation under way, written before it starts: ``since`` (s since the
        epoch), ``first_step`` and ``ranks``; None once it is recorded. A run resumed with it
        set was killed mid-invocation (:mod:`couette_dem.runs.interrupted`).
    extra : dict
        Keys of the file this layout does not know, kept as they are.
    """

    couette_dem_version: str | None = None
    scene_sha256: str | None = None
    engine_version: str | None = None
    host: str | None = None
    platform: str | None = None
    cpu_count: int | None = None
    python: str | None = None
    ranks: int | None = None
    derived: dict[str, Any] = field(default_factory=dict)
    cell_data: dict[str, Any] = field(default_factory=dict)
    bed: BedRecord | None = None
    stages: dict[str, Any] = field(default_factory=dict)
    started: str | None = None
    invocations: tuple[Invocation, ...] = ()
    finished: str | None = None
    wall_time_s: float | None = None
    atom_steps_per_s: float | None = None
    frozen_base: dict[str, int] | None = None
    branch: BranchRecord | None = None
    running: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_json(cls, data: Mapping[str, Any], source: str | Path = "provenance") -> Provenance:
        """The provenance of a file's JSON object; ReadError naming ``source`` and the entry
        when an entry is not of its kind."""
        known = _known(cls, data)
        try:
            return cls(
                **{k: known.get(k) for k in _TEXT},
                frozen_base=known.get("frozen_base"),
                cpu_count=_integer(known.get("cpu_count")),
                ranks=_integer(known.get("ranks")),
                derived=dict(known.get("derived") or {}),
                cell_data=dict(known.get("cell_data") or {}),
                stages=dict(known.get("stages") or {}),
                bed=None if known.get("bed") is None else BedRecord.from_json(known["bed"]),
                invocations=tuple(Invocation.from_json(i) for i in known.get("invocations") or ()),
                wall_time_s=_number(known.get("wall_time_s")),
                atom_steps_per_s=_number(known.get("atom_steps_per_s")),
                branch=None if known.get("branch") is None else BranchRecord(**_known(BranchRecord, known["branch"])),
                running=None if known.get("running") is None else dict(known["running"]),
                extra={k: v for k, v in data.items() if k not in known or k == "extra"},
            )
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise ReadError(f"{source}: an entry is not of the provenance's layout ({err!r})") from None

    @property
    def preparation(self) -> Preparation:
        """How the bed's stages ended (:class:`Preparation` of :attr:`stages`)."""
        return Preparation.from_json(self.stages)

    def to_json(self) -> dict[str, Any]:
        """The file's JSON object (``finished`` and what is written at the end left out until set)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "extra" or (value is None and f.name in _LATE):
                continue
            if f.name == "bed":
                value = None if value is None else value.to_json()
            elif f.name == "invocations":
                value = [_invocation_json(i) for i in value]
            elif f.name == "branch" and value is not None:
                value = asdict(value)
            out[f.name] = value
        return {**out, **self.extra}


#: entries that are text (versions, hashes, machine, dates)
_TEXT = (
    "couette_dem_version",
    "scene_sha256",
    "engine_version",
    "host",
    "platform",
    "python",
    "started",
    "finished",
)
#: entries written only once they are known
_LATE = ("finished", "wall_time_s", "atom_steps_per_s", "frozen_base", "branch", "running")


def _invocation_json(inv: Invocation) -> dict[str, Any]:
    """An invocation's JSON object: what it does not know left out (as older folders have it)."""
    out = {k: v for k, v in asdict(inv).items() if v is not None and not (k == "killed" and not v)}
    out["argv"] = list(inv.argv)
    return out
