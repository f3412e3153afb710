"""Engine throughput, serial against MPI ranks, measured side by side in one run: the benchmark of
``couette-dem bench engine``.

A scene (the README's figures are of ``scripts/demo.toml``) is run with no spin-up and a short
measuring stage, once per rank count and repeat, in alternation (so that a slow spell of the
machine hits every rank count). Per rank count the report gives the median wall time of the
measuring run (s), the median atom-steps per second, their ratio to the first rank count's, and
the peak resident memory of the engine processes (MB). Each run is measured from its prepared
bed (made in the bed store first when missing; the wall times are the measuring runs' only).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

from couette_dem.bench.record import keep, machine_line, num, stamp, work_folder
from couette_dem.common.errors import ConfigError
from couette_dem.common.files import ENGINE_THROUGHPUT_JSON
from couette_dem.engine.runner import EngineProfile
from couette_dem.runs.run import run_scene
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan


def engine_throughput(
    scene_path: str | Path,
    *,
    ranks: Sequence[int] = (1, 2),
    repeats: int = 1,
    measure_time: float = 0.5,
    beds: str | Path | None = None,
    out: str | Path | None = None,
    say: Callable[[str], None] = print,
) -> dict:
    """Run the scene once per rank count and repeat, in alternation, and time each run.

    Parameters
    ----------
    scene_path : str or Path
        Scene file (TOML). Its spin-up is dropped and its measuring stage set to ``measure_time``.
    ranks : sequence of int
        MPI rank counts, each >= 1 and named once; the first is the base of the ratios.
    repeats : int
        Runs per rank count (the report gives medians).
    measure_time : float
        Simulated time measured per run (s).
    beds : str or Path, optional
        The store of prepared beds (default :func:`couette_dem.beds.store.default_store`).
    out : str or Path, optional
        Folder that keeps the runs (``r{ranks}_{repeat}``) and the result
        (:data:`couette_dem.common.files.ENGINE_THROUGHPUT_JSON`); None: a temporary folder.
    say : callable
        Progress, one line per run.

    Returns
    -------
    dict
        ``machine``, ``date``, ``engine`` (version), ``scene`` (the path), ``n_atoms``,
        ``total_steps`` and ``atom_steps`` (per run, bed stages included, as the plan counts
        them), ``measure_time`` (s), ``ranks``, ``repeats``, ``runs`` (list of {``ranks``,
        ``repeat``, ``wall_time`` (s), ``atom_steps_per_s``, ``peak_rss_mb``}) and ``by_ranks``
        (list, one per rank count, of {``ranks``, ``wall_time`` (median, s),
        ``atom_steps_per_s`` (median), ``ratio`` (to the first rank count's), ``peak_rss_mb``
        (largest resident set of any one engine process over all its runs, MB)}).

    Raises
    ------
    ConfigError
        If a rank count repeats, or the scene is invalid (before any run).
    """
    ranks = list(ranks)
    if len(set(ranks)) != len(ranks):
        raise ConfigError("--ranks", ranks, "must name each rank count once")
    data, _ = config.read_scene_file(scene_path)
    scene = config.scene_from_dict(data, source=str(scene_path))
    scene = replace(scene, run=replace(scene.run, measure_time=measure_time, spinup_time=0.0))
    text = config.dumps_toml(scene.to_dict())
    summary = make_plan(scene).summary()
    version = EngineProfile().version()
    res = {
        **stamp(engine=version),
        "engine": version,
        "scene": str(scene_path),
        "n_atoms": summary["n_atoms"],
        "total_steps": summary["total_steps"],
        "atom_steps": summary["atom_steps"],
        "measure_time": measure_time,
        "ranks": ranks,
        "repeats": repeats,
    }
    runs = []
    with work_folder(out, "couette_bench_") as folder:
        for rep in range(repeats):
            for n in ranks:  # alternate, so that a slow spell of the machine hits every count
                outcome = run_scene(
                    scene,
                    folder / f"r{n}_{rep}",
                    scene_text=text,
                    ranks=n,
                    force=True,
                    progress=False,
                    plot=False,
                    beds=beds,
                )
                runs.append(
                    {
                        "ranks": n,
                        "repeat": rep,
                        "wall_time": outcome.wall_time,
                        "atom_steps_per_s": outcome.atom_steps_per_second,
                        "peak_rss_mb": outcome.peak_rss_mb,
                    }
                )
                say(f"  ran {n} rank(s), repeat {rep + 1}/{repeats}: {outcome.wall_time:.1f} s")
        res["runs"] = runs
        res["by_ranks"] = by_ranks(runs, ranks)
        return keep(res, out, ENGINE_THROUGHPUT_JSON)


def by_ranks(runs: list[dict], ranks: Sequence[int]) -> list[dict]:
    """Per rank count (in the order of ``ranks``): the medians of its ``runs`` (wall time in s,
    atom-steps per second), the ratio of its median rate to the first count's, and its peak
    resident memory (MB)."""
    rows = []
    base = statistics.median(r["atom_steps_per_s"] for r in runs if r["ranks"] == ranks[0])
    for n in ranks:
        mine = [r for r in runs if r["ranks"] == n]
        rate = statistics.median(r["atom_steps_per_s"] for r in mine)
        rows.append(
            {
                "ranks": n,
                "wall_time": statistics.median(r["wall_time"] for r in mine),
                "atom_steps_per_s": rate,
                "ratio": rate / base if base else math.nan,
                "peak_rss_mb": max((r["peak_rss_mb"] for r in mine if r["peak_rss_mb"] is not None), default=None),
            }
        )
    return rows


def format_report(res: dict) -> str:
    """The report of :func:`engine_throughput`: the machine, the engine and the scene, then one
    line per rank count (median wall time in s, median atom-steps/s, ratio, peak RSS in MB)."""
    lines = [
        machine_line(res),
        f"engine: {res['engine']}",
        f"scene: {res['scene']} ({res['n_atoms']} atoms, {res['total_steps']} steps, "
        f"{num(res['atom_steps']):.3g} atom-steps per run)",
        f"{'ranks':>5} {'wall s (median)':>16} {'atom-steps/s':>14} {'ratio':>7} {'peak RSS MB':>12}",
    ]
    for r in res["by_ranks"]:
        lines.append(
            f"{r['ranks']:>5} {num(r['wall_time']):>16.1f} {num(r['atom_steps_per_s']):>14.3g} "
            f"{num(r['ratio']):>7.2f} {num(r['peak_rss_mb']):>12.0f}"
        )
    lines.append("* largest resident set of any one engine process (rank), over all its runs")
    return "\n".join(lines)
