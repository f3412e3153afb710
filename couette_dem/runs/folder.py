"""A run folder as one object: where each of its files is, and how each is read.

:class:`RunFolder` names every file a run folder holds (:mod:`couette_dem.common.files` has the
names and what each file is) and reads them with errors that name the missing or unusable
file; nothing else joins a run folder's file names by hand::

    run = RunFolder("runs/demo")
    if run.finished():
        trace = run.trace()
        for snap in run.particle_snapshots(allow_truncated_tail=True):
            ...

:func:`check_output_folder` refuses an output folder that would lose data (a run's, through
:meth:`RunFolder.check_output`, and a sweep's).
"""

from __future__ import annotations

import shutil
from collections.abc import Collection, Iterator, Sequence
from contextlib import AbstractContextManager
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from couette_dem.common import jsonio, locks
from couette_dem.common.errors import ConfigError, OutputExistsError, ReadError
from couette_dem.common.files import (
    ANALYSIS_JSON,
    CONTACTS_FILE,
    CONTACTS_H5,
    DATA_FILE,
    DECK_FILE,
    MESH_FILES,
    PARTICLE_FILES,
    PARTICLES_FILE,
    PROVENANCE,
    RESTART_DIR,
    RESUME_DECK_FILE,
    RUN_LOCK,
    SCENE_COPY,
    SCREEN_FILE,
    SLIPS_CSV,
    TRACE,
    TRACE_PLOT,
    TRACE_TEXT,
    WALL_CONTACTS_FILE,
)

if TYPE_CHECKING:  # annotations only: the readers are imported when a file is read
    from couette_dem.analysis.storage import Trace
    from couette_dem.engine.dumps import Snapshot
    from couette_dem.runs.provenance import Provenance
    from couette_dem.runs.record import RunRecord
    from couette_dem.scene.config import Scene
    from couette_dem.scene.plan import Plan

#: files that mark a folder as a couette_dem run folder
RUN_MARKERS = (PROVENANCE, SCENE_COPY)


def _is_ours(path: Path, markers: Sequence[str]) -> bool:
    return any((path / m).is_file() for m in markers)


def check_output_folder(
    out: str | Path, *, force: bool, resume: bool, markers: Sequence[str] = RUN_MARKERS, kind: str = "run"
) -> None:
    """Refuse an output folder that would lose data; nothing is changed here.

    Parameters
    ----------
    out : str or Path
    force, resume : bool
        As the command line's ``--force`` / ``--resume``.
    markers : sequence of str
        Files whose presence marks the folder as ours (only such a folder is replaced by force).
    kind : str
        What the folder is, for the messages ('run', 'sweep').

    Raises
    ------
    ConfigError
        With ``resume``, when ``out`` is not a folder of ours.
    OutputExistsError
        When ``out`` is a file, or a non-empty folder without ``force``, or a non-empty folder
        that is not ours (even with ``force``).
    """
    out = Path(out)
    if resume:
        if not _is_ours(out, markers):
            raise ConfigError(
                "--out", str(out), f"with --resume, must be the folder of an earlier run (holding {PROVENANCE})"
            )
        return
    if out.exists() and not out.is_dir():
        raise OutputExistsError(f"--out {out} is a file, not a folder; nothing was changed")
    if out.is_dir() and any(p.name != RUN_LOCK for p in out.iterdir()):
        if not force:
            raise OutputExistsError(
                f"--out {out} exists and is not empty: give --force to replace it, "
                "--resume to continue it, or another folder; nothing was changed"
            )
        if not _is_ours(out, markers):
            raise OutputExistsError(
                f"--out {out} holds files but is not a couette_dem {kind} folder: "
                "refusing to delete it even with --force; nothing was changed"
            )


class RunFolder:
    """The folder of one run: its files' paths and their readers.

    Parameters
    ----------
    path : str or Path
        The folder (it need not exist yet).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    def __str__(self) -> str:
        return str(self.path)

    def __fspath__(self) -> str:
        return str(self.path)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, RunFolder) and other.path == self.path

    def __hash__(self) -> int:
        return hash(self.path)

    # ------------------------------------------------------------------ paths
    @property
    def scene_file(self) -> Path:
        """The copy of the scene file as given (``scene.toml``)."""
        return self.path / SCENE_COPY

    @property
    def provenance_file(self) -> Path:
        """``provenance.json``: scene hash, engine version, host, argv, timings, throughput."""
        return self.path / PROVENANCE

    @property
    def data_file(self) -> Path:
        """The LIGGGHTS data file (``cell.data``)."""
        return self.path / DATA_FILE

    @property
    def deck(self) -> Path:
        """The measuring deck (``in.couette``)."""
        return self.path / DECK_FILE

    @property
    def resume_deck(self) -> Path:
        """The deck that resumes a killed run (``in.couette.resume``)."""
        return self.path / RESUME_DECK_FILE

    @property
    def decks(self) -> tuple[Path, Path]:
        """The measuring deck and the resuming one (either may be absent)."""
        return self.deck, self.resume_deck

    @property
    def mesh_files(self) -> dict[str, Path]:
        """The wall meshes by wall ('inner', 'outer', 'floor'), for ``cell.walls = "mesh"``."""
        return {wall: self.path / name for wall, name in MESH_FILES.items()}

    @property
    def screen(self) -> Path:
        """The engine's screen output (``screen.txt``, all invocations appended)."""
        return self.path / SCREEN_FILE

    @property
    def restart_dir(self) -> Path:
        """The folder of the restart files written while measuring."""
        return self.path / RESTART_DIR

    @property
    def trace_text(self) -> Path:
        """The raw samples printed by the engine (``trace.txt``)."""
        return self.path / TRACE_TEXT

    @property
    def trace_file(self) -> Path:
        """The trace in HDF5 (``trace.h5``, schema in :mod:`couette_dem.analysis.storage`)."""
        return self.path / TRACE

    @property
    def trace_plot(self) -> Path:
        """The plot of the trace (``trace.png``)."""
        return self.path / TRACE_PLOT

    @property
    def particles(self) -> Path:
        """The particle snapshots: the first of ``particles.dump``, ``particles.dump.gz`` that
        exists, else ``particles.dump`` (where the engine writes them)."""
        for name in PARTICLE_FILES:
            if (self.path / name).is_file():
                return self.path / name
        return self.path / PARTICLES_FILE

    @property
    def contacts_dump(self) -> Path:
        """The contact snapshots between grains and plate beads (``contacts.dump``)."""
        return self.path / CONTACTS_FILE

    @property
    def wall_contacts_dump(self) -> Path:
        """The contact snapshots between grains and the walls (``wall_contacts.dump``)."""
        return self.path / WALL_CONTACTS_FILE

    @property
    def contacts_h5(self) -> Path:
        """The contact snapshots in HDF5 (``contacts.h5``, written by ``couette-dem contacts``)."""
        return self.path / CONTACTS_H5

    @property
    def lock_file(self) -> Path:
        """The folder's lock file (``.lock``), held by the run writing into it."""
        return self.path / RUN_LOCK

    @property
    def analysis_json(self) -> Path:
        """The torque statistics of the run (``analysis.json``, a sweep's points)."""
        return self.path / ANALYSIS_JSON

    @property
    def slips_csv(self) -> Path:
        """One record per slip of the run's trace (``slips.csv``, written by ``couette-dem analyze``)."""
        return self.path / SLIPS_CSV

    # ------------------------------------------------------------------ state
    def is_run(self) -> bool:
        """Whether the folder holds the markers of a run folder (provenance or scene copy)."""
        return _is_ours(self.path, RUN_MARKERS)

    def finished(self) -> bool:
        """Whether the run ended: its trace is written and its provenance says ``finished``."""
        if not (self.trace_file.is_file() and self.provenance_file.is_file()):
            return False
        try:
            prov = self.provenance()
        except ReadError:
            return False
        return bool(prov.finished)

    def check_output(self, *, force: bool, resume: bool) -> None:
        """Refuse the folder as a run's output if that would lose data (nothing is changed).

        See :func:`check_output_folder` (the run folder's markers, the messages of a 'run').
        """
        check_output_folder(self.path, force=force, resume=resume)

    def lock(self) -> AbstractContextManager[Path]:
        """Hold the folder's lock (``.lock``, made with the folder if missing) for a ``with``
        block: one run writes into a run folder at a time.

        Raises
        ------
        LockedError
            At once, when another process holds it; nothing is changed.
        """
        self.path.mkdir(parents=True, exist_ok=True)
        return locks.hold(
            self.lock_file,
            wait=False,
            busy=lambda who: (
                f"--out {self.path} is being written by another couette-dem run ({who}): wait for it to "
                "end (then --resume or --force), or give another folder; nothing was changed"
            ),
        )

    def restart_files(self) -> list[tuple[int, Path]]:
        """The restart files written while measuring, as (step, path), newest last."""
        from couette_dem.engine import readers

        return readers.restart_files(self.restart_dir)

    # ------------------------------------------------------------------ readers
    def scene_text(self) -> str:
        """The text of the scene's copy.

        Raises
        ------
        ReadError
            When the folder holds no ``scene.toml``.
        """
        if not self.scene_file.is_file():
            raise ReadError(f"no scene file at {self.scene_file}")
        return self.scene_file.read_text()

    def scene(self) -> Scene:
        """The validated scene of the run, from its copy.

        Raises
        ------
        ReadError
            When the folder holds no ``scene.toml``.
        ConfigError
            When the copy is not a valid scene.
        """
        from couette_dem.scene import config

        if not self.scene_file.is_file():
            raise ReadError(f"no scene file at {self.scene_file}")
        return config.load_scene(self.scene_file)

    def plan(self) -> Plan:
        """The run's plan: :func:`couette_dem.scene.plan.make_plan` of :meth:`scene`, with the
        MPI ranks the provenance records (when it does; the scene's otherwise)."""
        from couette_dem.scene.plan import make_plan

        scene = self.scene()
        ranks = self.provenance().ranks if self.provenance_file.is_file() else None
        if ranks is not None and ranks != scene.numerics.ranks:
            scene = replace(scene, numerics=replace(scene.numerics, ranks=ranks))
        return make_plan(scene)

    def provenance(self) -> Provenance:
        """The run's provenance (``provenance.json``), typed (:class:`couette_dem.runs.provenance.Provenance`).

        Raises
        ------
        ReadError
            Naming the file when it is missing, not valid JSON, not a JSON object, or an entry
            is not of the provenance's layout.
        """
        from couette_dem.runs.provenance import Provenance

        data = jsonio.read_json(self.provenance_file, "provenance file")
        if not isinstance(data, dict):
            raise ReadError(f"{self.provenance_file}: not a JSON object")
        return Provenance.from_json(data, self.provenance_file)

    def record(self) -> RunRecord:
        """The run folder opened as one typed record: the scene, the plan's numbers, the
        invocations, the bed, the cost and the trace (:class:`couette_dem.runs.record.RunRecord`).

        A folder without ``provenance.json`` yet (a run just started) has an empty provenance.

        Raises
        ------
        ReadError
            When the folder is not a run folder, or its scene or provenance is unreadable.
        ConfigError
            When its scene copy is not a valid scene.
        """
        from couette_dem.runs.provenance import Provenance
        from couette_dem.runs.record import RunRecord

        if not self.is_run():
            raise ReadError(f"{self.path} is not a run folder (it holds no {PROVENANCE} or {SCENE_COPY})")
        prov = self.provenance() if self.provenance_file.is_file() else Provenance()
        return RunRecord(self.path, self.scene(), prov)

    def write_provenance(self, provenance: Provenance) -> Path:
        """Write ``provenance.json`` atomically (under :mod:`couette_dem.common.jsonio`'s policy)."""
        return jsonio.write_json(self.provenance_file, provenance.to_json())

    def trace(self) -> Trace:
        """The trace (:func:`couette_dem.analysis.storage.read_trace` of ``trace.h5``).

        Raises
        ------
        ReadError
            When the file is missing or not of the schema; for a damaged one beside the
            engine's ``trace.txt``, saying how to write it again from there.
        """
        from couette_dem.analysis import storage

        try:
            return storage.read_trace(self.trace_file)
        except ReadError as err:
            if not (self.trace_file.is_file() and self.trace_text.is_file()):
                raise
            raise ReadError(
                f"{err}; 'couette-dem run {self.scene_file} --out {self.path} --resume' writes it again "
                f"from {self.trace_text.name}"
            ) from err

    def particle_dump(self) -> Path:
        """The particle snapshots' file (``particles.dump`` or ``.gz``).

        Raises
        ------
        ReadError
            When the folder holds none: the scene must ask for them.
        """
        path = self.particles
        if not path.is_file():
            raise ReadError(
                f"{self.path} has no particle snapshots ({' or '.join(PARTICLE_FILES)}): the "
                "scene must ask for them with [output] particles_every = SECONDS"
            )
        return path

    def particle_snapshots(
        self, *, steps: Collection[int] | None = None, allow_truncated_tail: bool = False
    ) -> Iterator[Snapshot]:
        """The particle snapshots one at a time (:func:`couette_dem.engine.dumps.iter_snapshots`).

        Parameters
        ----------
        steps : collection of int, optional
            Only these time steps.
        allow_truncated_tail : bool
            Drop a last snapshot cut short (with a ``TruncatedTailWarning``) instead of raising.

        Raises
        ------
        ReadError
            Without particle snapshots, or when the dump is malformed.
        """
        from couette_dem.engine import dumps

        return dumps.iter_snapshots(self.particle_dump(), steps=steps, allow_truncated_tail=allow_truncated_tail)

    def contact_snapshots(
        self, *, walls: bool = False, steps: Collection[int] | None = None, allow_truncated_tail: bool = False
    ) -> Iterator[Snapshot]:
        """The contact snapshots one at a time: between grains and plate beads, or with
        ``walls`` between grains and the walls (:func:`couette_dem.engine.dumps.iter_snapshots`).

        Raises
        ------
        ReadError
            When the dump is missing (the run was made without contact snapshots) or malformed.
        """
        from couette_dem.engine import dumps

        path = self.wall_contacts_dump if walls else self.contacts_dump
        if not path.is_file():
            raise ReadError(f"no contact dump at {path} (the run was made without contact snapshots)")
        return dumps.iter_snapshots(path, steps=steps, allow_truncated_tail=allow_truncated_tail)

    # ------------------------------------------------------------------ writing
    def reset(self, scene_text: str) -> None:
        """Make the folder an empty run folder holding the scene's copy and ``restart/``.

        What an existing folder holds is deleted first (its lock file excepted): call
        :meth:`check_output` before.
        """
        self.path.mkdir(parents=True, exist_ok=True)
        for item in self.path.iterdir():
            if item.name == RUN_LOCK:  # held by this run: kept
                continue
            if item.is_dir() and not item.is_symlink():
                shutil.rmtree(item)
            else:
                item.unlink()
        self.restart_dir.mkdir()
        self.scene_file.write_text(scene_text)
