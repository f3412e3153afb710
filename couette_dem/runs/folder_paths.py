"""A run folder's layout: where each of its files is, its lock, and how it is made or refused.

:class:`RunPaths` names every file a run folder holds (:mod:`couette_dem.common.files` has the
names and what each file is); nothing else joins a run folder's file names by hand. Its readers
are :class:`couette_dem.runs.folder.RunFolder`'s, which is the object to open a folder with.

:func:`check_output_folder` refuses an output folder that would lose data (a run's, through
:meth:`RunPaths.check_output`, and a sweep's).
"""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from contextlib import AbstractContextManager
from pathlib import Path

from couette_dem.common import locks
from couette_dem.common.errors import ConfigError, OutputExistsError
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


class RunPaths:
    """The folder of one run: its files' paths, its lock, its reset (the readers are
    :class:`couette_dem.runs.folder.RunFolder`'s).

    Parameters
    ----------
    path : str or Path
        The folder (it need not exist yet).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({str(self.path)!r})"

    def __str__(self) -> str:
        return str(self.path)

    def __fspath__(self) -> str:
        return str(self.path)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, RunPaths) and other.path == self.path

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
