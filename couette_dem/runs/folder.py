"""A run folder as one object: where each of its files is, and how each is read.

:class:`RunFolder` is a run folder's :class:`~couette_dem.runs.folder_paths.RunPaths` (every
file's path, the lock, the reset) with the readers of its files, whose errors name the missing
or unusable file::

    run = RunFolder("runs/demo")
    if run.finished():
        trace = run.trace()
        for snap in run.particle_snapshots(allow_truncated_tail=True):
            ...
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from couette_dem.common import jsonio
from couette_dem.common.errors import ReadError
from couette_dem.common.files import PARTICLE_FILES, PROVENANCE, SCENE_COPY
from couette_dem.runs.folder_paths import RunPaths

if TYPE_CHECKING:  # annotations only: the readers are imported when a file is read
    from couette_dem.analysis.storage import Trace
    from couette_dem.engine.dumps import Snapshot
    from couette_dem.runs.provenance import Provenance
    from couette_dem.runs.record import RunRecord
    from couette_dem.scene.config import Scene
    from couette_dem.scene.plan import Plan


class RunFolder(RunPaths):
    """The folder of one run: its files' paths (:class:`~couette_dem.runs.folder_paths.RunPaths`)
    and their readers.

    Parameters
    ----------
    path : str or Path
        The folder (it need not exist yet).
    """

    # ------------------------------------------------------------------ state
    def finished(self) -> bool:
        """Whether the run ended: its trace is written and its provenance says ``finished``."""
        if not (self.trace_file.is_file() and self.provenance_file.is_file()):
            return False
        try:
            prov = self.provenance()
        except ReadError:
            return False
        return bool(prov.finished)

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
