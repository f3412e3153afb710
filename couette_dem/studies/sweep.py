"""Batch sweeps over the driving velocity omega0 and the spring constant kappa.

A sweep expands one base scene into a grid of scenes (one per (omega0, kappa) pair), validates
every one of them before any engine starts, runs each in its own run folder
``OUT/w<omega0>_k<kappa>/``, analyses each trace (:mod:`couette_dem.analysis.torque.analyze`), and collects
one row per point into ``OUT/sweep.json`` and ``OUT/sweep.csv``: the quantities of Fig. 2 of
Dalton et al. (mean torque, rigidity f0, skewness against omega0, one curve per spring).

Points run concurrently, ``jobs`` at a time, in local worker processes or, given a Dask
scheduler address, on a Dask cluster (``pip install 'couette_dem[sweep]'``). A point whose
run folder already holds a finished trace is not run again with ``resume``; a killed point is
resumed from its restart files.
"""

from __future__ import annotations

import copy
import csv
import math
import shutil
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from couette_dem.common import jsonio
from couette_dem.common.errors import ConfigError, CouetteError
from couette_dem.common.files import SWEEP_CSV, SWEEP_JSON, SWEEP_PLOT, SWEEP_SCENE
from couette_dem.engine.runner import EngineProfile
from couette_dem.runs.folder import RunFolder, check_output_folder
from couette_dem.runs.run import run_scene
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan

#: columns of sweep.csv (and keys of each row of sweep.json), with units
COLUMNS = {
    "point": "-",
    "omega": "rad/s",
    "spring_constant": "N m/rad",
    "n_samples": "-",
    "mean_torque": "N m",
    "std_torque": "N m",
    "skewness": "-",
    "lognormal_sigma": "-",
    "lognormal_f0": "N m",
    "lognormal_fbar": "N m",
    "preferred": "-",
    "f0_absent": "-",
    "effective_sample_size": "-",
    "n_slips": "-",
    "static_torque_mean": "N m",
    "dynamic_torque_mean": "N m",
    "wall_time_s": "s",
}


def point_name(omega: float, kappa: float) -> str:
    """Folder name of a sweep point, e.g. 'w0.1_k5'."""
    return f"w{omega:g}_k{kappa:g}"


def expand(base: dict, omegas: list, spring_constants: list) -> list[tuple]:
    """Scenes of the grid, as a list of (name, scene dict, Scene), all validated.

    Parameters
    ----------
    base : dict
        The base scene as read from TOML.
    omegas : sequence of float
        Motor angular velocities omega0 (rad/s).
    spring_constants : sequence of float
        Spring constants kappa (N m/rad).

    Raises
    ------
    ConfigError
        Naming the point and the field, for the first invalid point.
    """
    if not omegas or not spring_constants:
        raise ConfigError(
            "--omega / --spring-constant", (list(omegas), list(spring_constants)), "need at least one value each"
        )
    points = []
    for omega in omegas:
        for kappa in spring_constants:
            data = copy.deepcopy(base)
            data.setdefault("drive", {}).update({"omega": float(omega), "spring_constant": float(kappa)})
            name = point_name(omega, kappa)
            try:
                scene = config.scene_from_dict(data, source=name)
                make_plan(scene)  # its derived numbers are checked on its plan
            except ConfigError as err:
                raise ConfigError(f"sweep point {name}: {err.field}", err.value, err.allowed) from err
            points.append((name, data, scene))
    names = [p[0] for p in points]
    if len(set(names)) != len(names):
        raise ConfigError("--omega / --spring-constant", names, "values must be distinct")
    return points


def _run_point(
    folder: str, text: str, ranks: int | None, resume: bool, bootstrap: int, seed: int, beds: str | None = None
) -> dict:
    """Run and analyse one point (in a worker process); returns its row."""
    from couette_dem.analysis.torque import analyze as analysis

    run = RunFolder(folder)
    name = run.path.name
    scene = config.scene_from_dict(config.parse_toml(text, source=name), source=name)
    done = run.trace_file.is_file()
    if not (resume and done):
        # resume a killed point from its restart files; one killed before measuring starts afresh
        restartable = resume and bool(run.restart_files())
        outcome = run_scene(
            scene,
            run.path,
            scene_text=text,
            ranks=ranks,
            resume=restartable,
            force=not restartable,
            progress=False,
            plot=True,
            beds=beds,
        )
        wall = outcome.wall_time
    else:
        wall = run.provenance().get("wall_time_s", math.nan)
    result = analysis.analyze_trace(run.trace(), bootstrap=bootstrap, seed=seed)
    jsonio.write_json(run.analysis_json, result)
    return _row(name, scene, result, wall)


def _row(name: str, scene: config.Scene, result: dict, wall: float) -> dict:
    def get(d, *keys):
        for k in keys:
            if not isinstance(d, dict) or d.get(k) is None:
                return None
            d = d[k]
        return d

    return {
        "point": name,
        "omega": scene.drive.omega,
        "spring_constant": scene.drive.spring_constant,
        "n_samples": get(result, "n_samples"),
        "mean_torque": get(result, "reaction_torque", "mean"),
        "std_torque": get(result, "reaction_torque", "std"),
        "skewness": get(result, "reaction_torque", "skewness"),
        "lognormal_sigma": get(result, "lognormal", "sigma"),
        "lognormal_f0": get(result, "rigidity", "f0"),
        "f0_absent": get(result, "rigidity", "reason"),
        "lognormal_fbar": get(result, "lognormal", "fbar"),
        "preferred": get(result, "preferred"),
        "effective_sample_size": get(result, "effective_sample_size"),
        "n_slips": get(result, "n_slips"),
        "static_torque_mean": get(result, "static_torque", "mean"),
        "dynamic_torque_mean": get(result, "dynamic_torque", "mean"),
        "wall_time_s": wall,
    }


def run_sweep(
    base: dict,
    omegas: list,
    spring_constants: list,
    out: str | Path,
    *,
    jobs: int = 1,
    ranks: int | None = None,
    force: bool = False,
    resume: bool = False,
    scheduler: str | None = None,
    bootstrap: int = 200,
    seed: int = 0,
    plot: bool = True,
    beds: str | Path | None = None,
) -> list[dict]:
    """Run a sweep; returns the list of rows (one per point, grid order).

    Parameters
    ----------
    base : dict
        Base scene (TOML dict); its ``drive.omega`` and ``drive.spring_constant`` are replaced.
    omegas, spring_constants : sequence of float
        The grid (rad/s, N m/rad).
    out : str or Path
        Sweep folder.
    jobs : int
        Points run at once (each on ``ranks`` MPI ranks).
    ranks : int, optional
        MPI ranks per point; default each point's ``numerics.ranks``.
    force, resume : bool
        Replace an existing sweep folder / continue one (finished points are kept).
    scheduler : str, optional
        Address of a Dask scheduler; runs the points there instead of in local processes.
    bootstrap, seed : int
        Passed to the analysis of each point.
    beds : str or Path, optional
        Store of prepared beds shared by the points (they differ in the drive only, so one bed
        serves them all when the scene's pre-shear has its own drive, ``prepare.omega`` and
        ``prepare.spring_constant``); default :func:`couette_dem.beds.prepare.default_store`.
    plot : bool
        Write ``sweep.png`` (Fig. 2 of the paper: mean torque, f0, skewness against omega0).
    """
    out = Path(out)
    for name, value, minimum in (
        ("--jobs", jobs, 1),
        ("--np", 1 if ranks is None else ranks, 1),
        ("--bootstrap", bootstrap, 0),
    ):
        if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
            raise ConfigError(name, value, f"must be an integer >= {minimum}")
    points = expand(base, omegas, spring_constants)
    if not resume:  # a resumed sweep may also start in a new folder
        check_output_folder(out, force=force, resume=False, markers=(SWEEP_JSON, SWEEP_SCENE), kind="sweep")
    # the engine is there before anything is written or removed
    EngineProfile().resolve(max(ranks or scene.numerics.ranks for _, _, scene in points))
    if not resume and out.is_dir() and any(out.iterdir()):
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / SWEEP_SCENE).write_text(config.dumps_toml(base))
    store = str(beds) if beds is not None else None
    tasks = [
        (str(out / name), config.dumps_toml(data), ranks, resume, bootstrap, seed, store) for name, data, _ in points
    ]
    if scheduler:
        try:
            from dask.distributed import Client
        except ImportError as err:
            raise CouetteError(
                "a Dask scheduler was given but dask.distributed is not installed: pip install 'couette_dem[sweep]'"
            ) from err
        with Client(scheduler) as client:
            futures = [client.submit(_run_point, *t, pure=False) for t in tasks]
            rows = client.gather(futures)
    elif jobs == 1:
        rows = [_run_point(*t) for t in tasks]
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            rows = list(pool.map(_run_point, *zip(*tasks)))
    write_table(rows, out)
    if plot:
        from couette_dem.reports.sweep_figures import plot_sweep

        plot_sweep(rows, out / SWEEP_PLOT)
    return rows


def write_table(rows: list[dict], out: str | Path) -> None:
    """Write sweep.json (rows and units, under :mod:`couette_dem.common.jsonio`'s policy) and sweep.csv."""
    out = Path(out)
    jsonio.write_json(out / SWEEP_JSON, {"units": COLUMNS, "points": rows})
    with open(out / SWEEP_CSV, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(COLUMNS))
        writer.writeheader()
        writer.writerows(rows)


#: the columns of the sweep's printed table
TABLE_KEYS = ("point", "mean_torque", "std_torque", "skewness", "lognormal_f0", "preferred", "n_slips")


def format_table(rows: list[dict], out: str | Path) -> str:
    """The sweep as ``couette-dem sweep`` prints it: one line per point (:data:`TABLE_KEYS`,
    figures by :func:`couette_dem.reports.text.fmt`) and where the whole table is, with its units."""
    from couette_dem.reports.text import fmt

    lines = ["  ".join(f"{k:>14}" for k in TABLE_KEYS)]
    for row in rows:
        lines.append("  ".join(f"{fmt(row[k]) if not isinstance(row[k], str) else row[k]:>14}" for k in TABLE_KEYS))
    units = ", ".join(f"{k} {u}" for k, u in COLUMNS.items() if u != "-")
    lines.append(f"table: {Path(out) / SWEEP_CSV} (units: {units})")
    return "\n".join(lines)
