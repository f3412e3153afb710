"""Scenes and runs from Python: read a scene, see its plan, run it, open a run folder.

Each verb calls the library function behind its command (``check``: :func:`couette_dem.studies.scene_plan.check_report`,
``run``: :func:`couette_dem.runs.run.run_scene`) and returns a typed record.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from couette_dem.api.records import Run, ScenePlan
from couette_dem.common import jsonio
from couette_dem.common.errors import ConfigError
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.run import run_scene
from couette_dem.scene import config, library
from couette_dem.scene.config import Scene
from couette_dem.scene.plan import make_plan

#: what the verbs take for a scene: a checked scene, a scene file (TOML), or its tables as a dict
SceneLike = Scene | str | os.PathLike | Mapping[str, Any]


def _overridden(data: dict, overrides: dict[str, Any]) -> dict:
    for key in overrides:
        if key.count("__") != 1 or key.startswith("_") or key.endswith("_"):
            raise ConfigError(key, overrides[key], "an override named section__key, e.g. run__measure_time=0.5")
    return library.with_overrides(data, **overrides)


def _scene_data(source: SceneLike) -> tuple[dict, str, str | None]:
    """(scene dict, source name, file text or None) of a scene, a scene file or a dict."""
    if isinstance(source, Scene):
        return config.given_keys(source), "scene", None
    if isinstance(source, Mapping):
        return copy.deepcopy(dict(source)), "scene", None
    if isinstance(source, (str, os.PathLike)):
        data, text = config.read_scene_file(os.fspath(source))
        return data, os.fspath(source), text
    raise ConfigError("scene", repr(source), "a Scene, a scene file (TOML) or a dict of its tables")


def load_scene(source: SceneLike, **overrides: Any) -> Scene:
    """Read and check a scene, with keys replaced.

    Parameters
    ----------
    source : Scene, str, PathLike or dict
        A scene file (TOML), its tables as a dict (section -> key -> value, SI units), or a scene.
    **overrides
        ``section__key=value`` replaces ``[section] key`` (value in the key's SI unit, see
        the scene reference), e.g. ``run__measure_time=0.5`` (s).

    Returns
    -------
    Scene
        Checked (:func:`couette_dem.scene.config.scene_from_dict`); its derived numbers are
        checked by :func:`plan`.

    Raises
    ------
    ConfigError
        Naming the field, the value and what is allowed, for a bad key, value or override.

    Examples
    --------
    >>> import couette_dem as cd
    >>> from couette_dem.scene import library
    >>> scene = cd.load_scene(library.data("calibration"), run__measure_time=0.5)
    >>> scene.run.measure_time
    0.5
    """
    data, name, _ = _scene_data(source)
    return config.scene_from_dict(_overridden(data, overrides), source=name)


def _scene_and_text(scene: SceneLike) -> tuple[Scene, str]:
    """The checked scene and the text its run folder keeps (a file's own text, as ``run`` keeps it)."""
    data, name, text = _scene_data(scene)
    checked = scene if isinstance(scene, Scene) else config.scene_from_dict(data, source=name)
    return checked, text if text is not None else config.dumps_toml(data)


def plan(scene: SceneLike) -> ScenePlan:
    """The plan of a scene and its predicted cost: what ``couette-dem check`` prints.

    Parameters
    ----------
    scene : Scene, str, PathLike or dict
        As :func:`load_scene` takes it.

    Returns
    -------
    ScenePlan
        ``plan`` (every derived number) and ``report`` (equal to ``check --json``).

    Raises
    ------
    ConfigError
        When the scene, or one of its derived numbers (time step, spring, inertia), is refused.

    Examples
    --------
    >>> import couette_dem as cd
    >>> from couette_dem.scene import library
    >>> p = cd.plan(library.data("calibration"))
    >>> p.plan.n_grains, p.report["timestep"]
    (0, 2e-05)
    """
    from couette_dem.studies.scene_plan import check_report

    the_plan = make_plan(_scene_and_text(scene)[0])
    return ScenePlan(the_plan, jsonio.jsonable(check_report(the_plan)))


def run(
    scene: SceneLike,
    out_dir: str | Path,
    *,
    ranks: int | None = None,
    force: bool = False,
    resume: bool = False,
    progress: bool = True,
    plot: bool = True,
    beds: str | Path | None = None,
) -> Run:
    """Run a scene in LIGGGHTS end to end, as ``couette-dem run``: the deck, the engine (its
    prepared bed first, from the store or made), the trace.

    Parameters
    ----------
    scene : Scene, str, PathLike or dict
        As :func:`load_scene` takes it. A file is kept in the folder as written; a scene or a
        dict as the TOML of its keys (a scene's: those that differ from their defaults).
    out_dir : str or PathLike
        The run folder; an existing one is refused unless ``force`` (replace it, only if it is
        a run folder or empty) or ``resume``.
    ranks : int, optional
        MPI ranks (default the scene's ``numerics.ranks``; 1 runs without ``mpirun``).
    force, resume : bool
        As ``--force`` and ``--resume``: replace the folder, or continue a killed run from its
        newest restart file.
    progress : bool
        Show a progress bar.
    plot : bool
        Write ``trace.png``.
    beds : str or PathLike, optional
        The store of prepared beds (default ``$COUETTE_DEM_BEDS`` or ``~/.cache/couette_dem/beds``).

    Returns
    -------
    Run
        The finished folder, opened, with the engine's ``outcome``.

    Raises
    ------
    ConfigError, OutputExistsError
        Before anything is written or any engine starts, for a bad scene or a folder that
        would lose data.
    EngineError
        When the engine fails (its message and the folder named).

    Examples
    --------
    >>> import couette_dem as cd
    >>> from couette_dem.scene import library
    >>> scene = cd.load_scene(library.data("calibration"), run__measure_time=0.5)
    >>> record = cd.run(scene, "cal_run", progress=False)  # doctest: +SKIP
    >>> record.finished, len(record.trace)  # doctest: +SKIP
    (True, 500)
    """
    checked, text = _scene_and_text(scene)
    outcome = run_scene(
        checked,
        out_dir,
        scene_text=text,
        ranks=ranks,
        force=force,
        resume=resume,
        progress=progress,
        plot=plot,
        beds=beds,
    )
    opened = open_run(outcome.folder)
    return Run(opened.record, opened.trace, outcome)


def open_run(path: str | os.PathLike) -> Run:
    """Open a run folder (of :func:`run` or ``couette-dem run``): its typed record
    (:meth:`couette_dem.runs.folder.RunFolder.record`) and its trace.

    Parameters
    ----------
    path : str or PathLike
        The run folder.

    Returns
    -------
    Run
        ``trace`` is None while the run has not finished.

    Raises
    ------
    ReadError
        When ``path`` is not a run folder, or one of its files is unreadable.
    ConfigError
        When its scene copy is not a valid scene.

    Examples
    --------
    >>> import couette_dem as cd
    >>> record = cd.open_run("cal_run")  # doctest: +SKIP
    >>> record.scene.drive.omega, record.trace["theta"][-1]  # doctest: +SKIP
    (0.05, 0.0249...)
    """
    folder = RunFolder(os.fspath(path))
    record = folder.record()
    return Run(record, folder.trace() if folder.trace_file.is_file() else None)
