"""A run folder opened as one typed record: the scene, the plan's numbers, the engine's
invocations, the bed and where it came from, the run's cost and its trace.

:meth:`couette_dem.runs.folder.RunFolder.record` opens a folder as a :class:`RunRecord`; what it
records of itself is its typed provenance (:mod:`couette_dem.runs.provenance`)::

    record = RunFolder("runs/demo").record()
    record.invocations[-1].wall_time_s, record.bed.origin, record.cost().core_seconds

:meth:`RunRecord.cost` is the one place that says what a run and its prepared bed cost;
:func:`beds_core_seconds` counts each bed of a set of runs once.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from couette_dem.common.files import TRACE
from couette_dem.runs.provenance import BedRecord, BranchRecord, Invocation, Provenance

if TYPE_CHECKING:  # annotations only: the trace's reader is imported when it is read
    from couette_dem.analysis.storage import Trace
    from couette_dem.scene.config import Scene


def _number(value: Any) -> float | None:
    return None if value is None else float(value)


def _integer(value: Any) -> int | None:
    return None if value is None else int(value)


@dataclass(frozen=True)
class RunCost:
    """What a run cost in engine time.

    Attributes
    ----------
    wall_time_s : float
        Engine wall time of its invocations, s.
    ranks : int
        MPI ranks it ran on.
    core_seconds : float
        The compute its invocations took, s: each one's engine CPU time (the ranks' summed)
        where it was recorded, else its wall time times its ranks. On a machine shared with
        other work the wall time overstates it; on a machine of its own the two agree.
    atom_steps : float
        Atoms times steps its invocations advanced.
    bed_key : str or None
        The bed it paid for (None: no grains, or a branch, whose bed its trunk paid).
    bed_wall_time_s : float
        Engine wall time of that bed's fill and pre-shear, s (0 without one).
    bed_core_seconds : float
        The compute the bed took, s: its engines' CPU time where its stages recorded it, else
        that wall time times the run's ranks (the bed was made on them).
    bed_atom_steps : float
        Atoms times steps of the bed's making (its state's step times the run's atoms).
    """

    wall_time_s: float
    ranks: int
    core_seconds: float
    atom_steps: float
    bed_key: str | None = None
    bed_wall_time_s: float = 0.0
    bed_core_seconds: float = 0.0
    bed_atom_steps: float = 0.0


def beds_core_seconds(costs: Iterable[RunCost]) -> float:
    """Core-seconds (s) the prepared beds of ``costs`` took, each bed counted once."""
    return float(sum({c.bed_key: c.bed_core_seconds for c in costs if c.bed_key is not None}.values()))


def total_core_seconds(costs: Iterable[RunCost]) -> float:
    """Core-seconds (s) of runs and their beds, each bed counted once (:func:`beds_core_seconds`)."""
    costs = list(costs)
    return float(sum(c.core_seconds for c in costs)) + beds_core_seconds(costs)


@dataclass(frozen=True)
class PlanNumbers:
    """The plan's numbers a run recorded, typed (None where an older folder lacks one).

    Attributes
    ----------
    timestep : float or None
        Engine time step, s.
    n_atoms : int or None
        Atoms of the engine: grains, plate and floor beads.
    n_samples : int or None
        Samples of the trace.
    sample_every_steps : int or None
        Steps between two samples.
    measure_start_step : int or None
        Engine step where measuring starts (time 0 of the trace).
    n_plate, n_floor, n_grains : int or None
        Plate beads, floor beads and grains of the data file.
    summary : dict
        Every number of :meth:`couette_dem.scene.plan.Plan.summary` (SI units).
    """

    timestep: float | None
    n_atoms: int | None
    n_samples: int | None
    sample_every_steps: int | None
    measure_start_step: int | None
    n_plate: int | None
    n_floor: int | None
    n_grains: int | None
    summary: dict[str, Any]

    @classmethod
    def of(cls, prov: Provenance) -> PlanNumbers:
        d, c = prov.derived, prov.cell_data
        return cls(
            timestep=_number(d.get("timestep")),
            n_atoms=_integer(d.get("n_atoms")),
            n_samples=_integer(d.get("n_samples")),
            sample_every_steps=_integer(d.get("sample_every_steps")),
            measure_start_step=_integer(d.get("measure_start_step")),
            n_plate=_integer(c.get("n_plate")),
            n_floor=_integer(c.get("n_floor")),
            n_grains=_integer(c.get("n_grains", d.get("n_grains"))),
            summary=dict(d),
        )


@dataclass(frozen=True)
class RunRecord:
    """A run folder, opened: its scene, what its provenance records, its cost and its trace.

    Attributes
    ----------
    path : Path
        The run folder.
    scene : Scene
        The run's scene, from the folder's copy (SI units).
    provenance : Provenance
        ``provenance.json``, typed (empty where the folder has none yet).
    """

    path: Path
    scene: Scene
    provenance: Provenance

    def __fspath__(self) -> str:
        return str(self.path)

    @property
    def plan(self) -> PlanNumbers:
        """The plan's numbers the run recorded."""
        return PlanNumbers.of(self.provenance)

    @property
    def ranks(self) -> int:
        """MPI ranks of the run: the provenance's, else the scene's."""
        return self.provenance.ranks or self.scene.numerics.ranks

    @property
    def invocations(self) -> tuple[Invocation, ...]:
        """The engine's invocations of the run, in order."""
        return self.provenance.invocations

    @property
    def bed(self) -> BedRecord | None:
        """The prepared bed it was measured from (None: a scene without grains)."""
        return self.provenance.bed

    @property
    def branch(self) -> BranchRecord | None:
        """Where a branched replica came from (None: an independent run)."""
        return self.provenance.branch

    @property
    def finished(self) -> bool:
        """Whether the provenance says the run ended."""
        return bool(self.provenance.finished)

    def cost(self) -> RunCost:
        """Engine time of the run and of the bed it paid for (a branch's bed is its trunk's)."""
        prov = self.provenance
        ranks = self.ranks
        wall = float(prov.wall_time_s or 0.0)
        invocations = prov.invocations
        if any(i.cpu_time_s is not None for i in invocations):  # each by its CPU time where recorded
            core = sum(i.core_seconds(ranks) for i in invocations)
        elif all(i.ranks in (None, ranks) for i in invocations):  # folders of before: wall time x ranks
            core = wall * ranks
        else:  # resumed on other ranks
            core = sum(float(i.wall_time_s or 0.0) * (i.ranks or ranks) for i in invocations)
        work = float(sum(i.atom_steps or 0 for i in prov.invocations))
        bed = None if self.branch is not None else self.bed
        if bed is None:
            return RunCost(wall, ranks, core, work)
        atoms = self.plan.n_atoms or 0
        bed_core = bed.cpu_time_s if bed.cpu_time_s is not None else bed.wall_time_s * ranks
        return RunCost(wall, ranks, core, work, bed.key, bed.wall_time_s, bed_core, bed.step * atoms)

    def trace(self) -> Trace:
        """The trace (:func:`couette_dem.analysis.storage.read_trace` of ``trace.h5``).

        Raises
        ------
        ReadError
            When the file is missing or not of the schema.
        """
        from couette_dem.analysis import storage

        return storage.read_trace(self.path / TRACE)
