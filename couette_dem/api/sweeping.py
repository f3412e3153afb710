"""Sweeps from Python: run one as ``couette-dem sweep`` does (:func:`couette_dem.studies.sweep.run_sweep`),
and read a sweep folder's table back as a pandas DataFrame or as its rows."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, overload

from couette_dem.common import jsonio
from couette_dem.common.errors import ReadError
from couette_dem.common.files import SWEEP_JSON
from couette_dem.runs.analyses import BOOTSTRAP

if TYPE_CHECKING:  # annotations only: pandas is imported when a frame is asked for
    import pandas as pd

#: what to install for :func:`open_sweep`'s DataFrame
PANDAS_HINT = "pip install 'couette_dem[notebook]' (or pip install pandas)"


def sweep(
    sweep_file: str | Path,
    out_dir: str | Path,
    *,
    omega: list[float] | None = None,
    spring_constant: list[float] | None = None,
    jobs: int = 1,
    ranks: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    resume: bool = False,
    bootstrap: int = BOOTSTRAP,
    seed: int = 0,
    beds: str | Path | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Run and analyse a sweep, as ``couette-dem sweep``: every replica in its own run folder
    ``OUT/<point>/seed_<seed>/``, the replicas of a point pooled into one row of
    ``OUT/sweep.json`` and ``OUT/sweep.csv``, the study's figures drawn.

    Parameters
    ----------
    sweep_file : str or PathLike
        A sweep file (a base scene and a ``[sweep]`` table of dotted keys), or with ``omega``
        and ``spring_constant`` a base scene.
    out_dir : str or PathLike
        The sweep folder; an existing one is refused unless ``force`` or ``resume``.
    omega, spring_constant : list of float, optional
        The shorthand grid ``--omega`` (rad/s) x ``--spring-constant`` (N m/rad), given together.
    jobs : int
        Replicas run at once in local processes.
    ranks : int, optional
        MPI ranks per replica (default each scene's ``numerics.ranks``).
    scheduler : str, optional
        Address of a Dask scheduler to run the replicas on.
    force, resume : bool
        Replace the folder, or continue it (finished replicas are kept, killed ones resumed).
    bootstrap, seed : int
        Resamples of each point's confidence intervals (0: none) and their seed.
    beds : str or PathLike, optional
        The store of prepared beds.
    progress : bool
        Show points done and replicas running, with an ETA, on stderr.

    Returns
    -------
    list of dict
        One row per point, JSON-ready, as ``couette-dem sweep --json`` prints them (units in
        :func:`open_sweep`'s frame, ``attrs["units"]``).

    Raises
    ------
    ConfigError, OutputExistsError
        Naming the sweep key or point and its field, or the folder, before any engine starts.

    Examples
    --------
    >>> import couette_dem as cd
    >>> rows = cd.sweep("omega.toml", "omega_sweep", bootstrap=20, progress=False)  # doctest: +SKIP
    >>> [row["status"] for row in rows]  # doctest: +SKIP
    ['done', 'done']
    """
    from couette_dem.studies.sweep import run_sweep
    from couette_dem.studies.sweep_file import read_sweep

    the_spec = read_sweep(sweep_file, omega, spring_constant)
    rows = run_sweep(
        the_spec,
        out_dir,
        jobs=jobs,
        ranks=ranks,
        force=force,
        resume=resume,
        scheduler=scheduler,
        bootstrap=bootstrap,
        seed=seed,
        beds=beds,
        progress=progress,
    )
    return jsonio.jsonable(rows)


def _read_table(folder: Path) -> dict[str, Any]:
    table = jsonio.read_json(folder / SWEEP_JSON, "sweep table")
    if not isinstance(table, dict) or not isinstance(table.get("points"), list):
        raise ReadError(f"{folder / SWEEP_JSON}: not a sweep table (no list of points)")
    return table


@overload
def open_sweep(path: str | os.PathLike, as_frame: Literal[True] = ...) -> pd.DataFrame: ...
@overload
def open_sweep(path: str | os.PathLike, as_frame: Literal[False]) -> list[dict[str, Any]]: ...
@overload
def open_sweep(path: str | os.PathLike, as_frame: bool) -> pd.DataFrame | list[dict[str, Any]]: ...


def open_sweep(path: str | os.PathLike, as_frame: bool = True) -> pd.DataFrame | list[dict[str, Any]]:
    """The table of a sweep folder (of :func:`sweep` or ``couette-dem sweep``), one row per point.

    Parameters
    ----------
    path : str or PathLike
        The sweep folder.
    as_frame : bool
        A pandas DataFrame (needs pandas: ``pip install 'couette_dem[notebook]'``), one column
        per swept dotted key (e.g. ``drive.omega``), then the pooled statistics; its units, by
        column, in ``frame.attrs["units"]``. Otherwise the rows as dicts.

    Returns
    -------
    pandas.DataFrame or list of dict
        The rows of ``sweep.json``, equal to ``couette-dem sweep --json``'s; missing numbers are
        NaN in the frame, None in the dicts.

    Raises
    ------
    ReadError
        When the folder holds no sweep table.
    ImportError
        For a frame, when pandas is not installed (saying how to install it).

    Examples
    --------
    >>> import couette_dem as cd
    >>> table = cd.open_sweep("omega_sweep")  # doctest: +SKIP
    >>> table.plot(x="drive.omega", y="mean_torque")  # doctest: +SKIP
    """
    table = _read_table(Path(path))
    if not as_frame:
        return table["points"]
    try:
        import pandas as pd
    except ImportError as err:
        raise ImportError(f"open_sweep(as_frame=True) needs pandas: {PANDAS_HINT}, or pass as_frame=False") from err
    columns = list(table.get("units") or {})
    rows = table["points"]
    extra = [k for row in rows for k in row if k not in columns]
    frame = pd.DataFrame(rows, columns=columns + list(dict.fromkeys(extra)))
    frame.attrs["units"] = dict(table.get("units") or {})
    return frame
