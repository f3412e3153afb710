"""The still base paired (``scripts/bench_still_base.py --stick-slip``): each seed's prepared bed
measured unfrozen and, from the same bed, frozen at each depth of :class:`StillBase`'s ``moving``;
every pair analysed over one window (:func:`common_window`) and the equivalence table of
:mod:`couette_dem.bench.still_equivalence` made from the pairs' differences.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from couette_dem.analysis.torque import analyze as analysis
from couette_dem.bench import speed_error
from couette_dem.bench import still_equivalence as equivalence
from couette_dem.bench.still_base import StillBase
from couette_dem.common.errors import ConfigError, CouetteError, InputDataError
from couette_dem.presentation import bench_tables
from couette_dem.presentation.text import columns
from couette_dem.runs.folder import RunFolder
from couette_dem.scene import config


def paired_statistics(folder: str | Path, skip: float | None = None, min_slips: int = 3) -> dict:
    """The compared statistics of one run folder (:data:`couette_dem.bench.still_equivalence.STATISTICS`
    and the rest of :func:`couette_dem.bench.speed_error.statistics`) after its transient
    (``skip`` s, None: found by MSER-5), with the static torques of its slips: ``fs_std`` and
    ``fs_mean`` (N m, None below ``min_slips`` slips), ``n_slips``, and ``static_torque`` (N m,
    one per slip); every statistic None where the trace is too short for the analysis."""
    try:
        result = analysis.analyze_trace(
            RunFolder(folder).trace(), skip="auto" if skip is None else skip, keep_series=True, bootstrap=0
        )
    except InputDataError as err:
        empty = dict.fromkeys((*speed_error.STATISTICS, "fs_std", "fs_mean"))
        return {"stats": empty, "n_slips": 0, "static_torque": [], "analysis_error": str(err)}
    f_s = [float(v) for v in result["series"]["static_torque"]]
    stats = speed_error.statistics(result)
    stats["fs_std"] = float(np.std(f_s, ddof=1)) if len(f_s) >= max(2, min_slips) else None
    stats["fs_mean"] = float(np.mean(f_s)) if len(f_s) >= max(1, min_slips) else None
    return {"stats": stats, "n_slips": len(f_s), "static_torque": f_s, "transient_s": result.get("skipped_s")}


def _paired_run(setup: StillBase, seed: int, frozen_below: float | None, folder: Path, beds: Path | None) -> dict:
    """One run of the paired bench: kept if ``folder`` holds a finished run of the same scene
    (a second call runs nothing twice), continued from its newest restart file if it holds an
    unfinished one (a bench stopped mid-run loses no more than the steps since), else run; its
    wall time (s, every invocation's, a killed one's included: :mod:`couette_dem.runs.interrupted`;
    ``resumed`` where its record starts past step 0, a run resumed before killed invocations were
    recorded, whose time lacks theirs: the wall-time ratio leaves its pair out), its bed's key and
    wall time (s), its grains and :func:`paired_statistics`."""
    scene_dict = setup.scene(seed, frozen_below)
    try:
        found = RunFolder(folder).record()
        same = found.scene == config.scene_from_dict(scene_dict)
        kept = same and found.finished
    except (OSError, ValueError, KeyError, CouetteError):  # no run there, or not one the bench can read
        same = kept = False
    if not kept:
        speed_error.measure(scene_dict, folder, beds, resume=same)
    record = RunFolder(folder).record()
    bed = record.bed
    return {
        "seed": seed,
        "frozen_below": frozen_below,
        "folder": str(folder),
        "kept": kept,
        "resumed": bool(record.invocations and (record.invocations[0].first_step or 0) > 0),
        "wall_time": record.provenance.wall_time_s,
        "bed_key": bed.key if bed else None,
        "bed_wall_time": bed.wall_time_s if bed else None,
        "n_grains": record.plan.n_grains,
        **paired_statistics(folder, setup.skip),
    }


def _seed_pairs(setup: StillBase, seed: int, out: Path, beds: Path | None) -> dict:
    """Seed ``seed``'s unfrozen run and, from the same prepared bed, its frozen run at each depth."""
    print(f"seed {seed}: unfrozen", flush=True)
    row = {"unfrozen": _paired_run(setup, seed, None, out / f"seed{seed}" / "unfrozen", beds), "frozen": {}}
    for moving in setup.moving:
        print(f"seed {seed}: frozen below {setup.layers - moving:g} d ({moving:g} d moving)", flush=True)
        folder = out / f"seed{seed}" / f"moving{moving:g}"
        row["frozen"][moving] = _paired_run(setup, seed, setup.layers - moving, folder, beds)
    return row


def still_equivalence(
    setup: StillBase,
    out: str | Path,
    beds: str | Path | None = None,
    *,
    jobs: int = 1,
    margins: Mapping[str, float] | None = None,
    alpha: float = 0.05,
    on_seeds: Callable[[dict], object] | None = None,
) -> dict:
    """The paired bench: for seeds 1..``setup.seeds`` one prepared bed each, measured unfrozen
    and frozen at each depth of ``setup.moving`` (``jobs`` seeds at a time, one after the other
    within a seed: they share its bed), every run kept under ``out/seedN/``; then the
    equivalence table (:func:`couette_dem.bench.still_equivalence.equivalence`, ``margins`` and
    ``alpha`` its options, checked before any run). ``on_seeds``, if given, is called with the
    result of the seeds finished so far each time a seed finishes and two or more are (a bench
    that ends early leaves what it measured).

    Returns
    -------
    dict
        The setup's figures (``layers``, ``moving``, ``seeds`` planned and ``seeds_done``,
        ``stick_slip``, ``measure_time`` s, ``skip`` s), ``n_grains``, ``runs`` (per seed:
        ``unfrozen`` and ``frozen`` {depth: run}, each with its wall time s, bed key and
        statistics), ``paired_beds`` (whether every seed's runs share one bed, and the seeds'
        beds differ), ``wall_time_ratio`` (per depth the paired mean and range of frozen /
        unfrozen wall time, over the pairs whose time is whole; ``wall_time_pairs_left_out`` the
        others, over every depth) and ``equivalence``.
    """
    margins = {**equivalence.MARGINS, **(margins or {})}
    equivalence.check_options(margins, alpha)
    if setup.seeds < 2:
        raise ConfigError("seeds", setup.seeds, "must be 2 or more: a paired test needs two pairs")
    for moving in setup.moving:
        if not 2.0 <= moving < setup.layers:
            allowed = f"must be 2 d or more and less than the bed's {setup.layers:g} d"
            raise ConfigError("moving", moving, allowed)
    out, beds = Path(out), Path(beds) if beds else None
    rows: list[dict] = []
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        pending = [pool.submit(_seed_pairs, setup, s, out, beds) for s in range(1, setup.seeds + 1)]
        for done in as_completed(pending):
            rows.append(done.result())
            if on_seeds is not None and 2 <= len(rows) < setup.seeds:
                on_seeds(_paired_result(setup, rows, margins, alpha))
    return _paired_result(setup, rows, margins, alpha)


def _paired_result(setup: StillBase, rows: list[dict], margins: Mapping[str, float], alpha: float) -> dict:
    """The paired bench's result (:func:`still_equivalence`) from the seeds finished, ``rows``."""
    rows = sorted(rows, key=lambda r: r["unfrozen"]["seed"])
    unfrozen = {r["unfrozen"]["seed"]: r["unfrozen"]["stats"] for r in rows}
    windows = {
        m: {r["unfrozen"]["seed"]: common_window(r["unfrozen"], r["frozen"][m], setup.skip) for r in rows}
        for m in setup.moving
    }
    frozen = {m: {seed: w["frozen"] for seed, w in by_seed.items()} for m, by_seed in windows.items()}
    paired_unfrozen = {m: {seed: w["unfrozen"] for seed, w in by_seed.items()} for m, by_seed in windows.items()}
    keys = [{r["unfrozen"]["bed_key"], *(f["bed_key"] for f in r["frozen"].values())} for r in rows]
    ratios = {
        f"{m:g}": [
            r["frozen"][m]["wall_time"] / r["unfrozen"]["wall_time"]
            for r in rows
            if r["unfrozen"]["wall_time"]
            and r["frozen"][m]["wall_time"] is not None
            and not (r["unfrozen"].get("resumed") or r["frozen"][m].get("resumed"))  # its killed part unrecorded
        ]
        for m in setup.moving
    }
    return {
        "layers": setup.layers,
        "moving": list(setup.moving),
        "seeds": setup.seeds,
        "seeds_done": len(rows),
        "stick_slip": setup.stick_slip,
        "measure_time": setup.measure_time,
        "skip": setup.skip,
        "n_grains": rows[0]["unfrozen"]["n_grains"],
        "runs": [{"unfrozen": r["unfrozen"], "frozen": {f"{m:g}": v for m, v in r["frozen"].items()}} for r in rows],
        "paired_beds": {
            "one_bed_per_seed": all(len(k) == 1 for k in keys),
            "beds_differ_between_seeds": len({next(iter(k)) for k in keys}) == len(keys),
        },
        "wall_time_ratio": {
            m: {"mean": float(np.mean(v)), "min": min(v), "max": max(v)} for m, v in ratios.items() if v
        },
        "wall_time_pairs_left_out": sum(len(rows) - len(v) for v in ratios.values()),
        "windows": {
            f"{m:g}": {str(seed): w["skip_s"] for seed, w in by_seed.items()} for m, by_seed in windows.items()
        },
        "equivalence": equivalence.equivalence(
            unfrozen, frozen, margins=margins, alpha=alpha, paired_unfrozen=paired_unfrozen
        ),
    }


def common_window(unfrozen: dict, frozen: dict, skip: float | None) -> dict:
    """One pair's statistics over one window: both runs after the longer of their two transients
    (``transient_s``, s), so that a pair compares the same stretch of time from the same bed;
    ``skip`` (s) where the bench fixed one. A run already analysed after that transient keeps its
    statistics, the other is analysed again (:func:`paired_statistics`). Returns ``skip_s`` (s,
    None where a run has no transient: each keeps its own), ``unfrozen`` and ``frozen``."""
    own = [run.get("transient_s") for run in (unfrozen, frozen)]
    if skip is not None or None in own:
        return {"skip_s": skip, "unfrozen": unfrozen["stats"], "frozen": frozen["stats"]}
    common = max(float(t) for t in own if t is not None)
    again = {
        name: run["stats"] if float(run["transient_s"]) == common else paired_statistics(run["folder"], common)["stats"]
        for name, run in (("unfrozen", unfrozen), ("frozen", frozen))
    }
    return {"skip_s": common, **again}


def format_still_equivalence(res: dict) -> str:
    """The paired bench as text: its setup, the equivalence table per depth and the unfrozen
    seeds' noise (:func:`couette_dem.presentation.bench_tables.equivalence_rows` and ``noise_rows``)."""
    head = bench_tables.still_equivalence(res)[0]
    return "\n".join(
        [
            "\n" + head.replace("**", ""),
            "",
            columns(*bench_tables.equivalence_rows(res)),
            "",
            "the unfrozen seeds' noise, and the paired differences' spread:",
            columns(*bench_tables.noise_rows(res)),
            "verdicts: " + json.dumps(equivalence.verdicts(res["equivalence"])),
        ]
    )
