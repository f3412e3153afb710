"""A deep bed with and without a still base (``cell.frozen_below``), side by side
(``scripts/bench_still_base.py``).

The shipped tiny bed (6/10 cm annulus, E = 10 MPa) is deepened to ``layers`` grain diameters
and driven through the speed-error benchmark's spring; ``seeds`` unfrozen runs (one prepared
bed each: their spread is the noise) and, for each of ``moving`` (one or more depths left
moving on top), one run of seed 1's bed whose base is frozen below ``layers - moving``
diameters (the same prepared bed: the still base is made when measuring). The first depth's
figures are the result's top-level keys; every depth's are under ``depths``. Reported: the
measuring runs' wall times and their ratio, every torque statistic of the speed-error benchmark
with its error against the unfrozen runs' mean and their noise, the free grains' azimuthal
velocity by height (:func:`couette_dem.runs.profile.run_profile`, one-diameter bins: where the
bed is still), and that the frozen grains stayed put while the moving ones rest on them.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from couette_dem.analysis.torque import analyze as analysis
from couette_dem.bench import speed_error
from couette_dem.bench import still_equivalence as equivalence
from couette_dem.common.errors import ConfigError, CouetteError, InputDataError
from couette_dem.presentation import bench_tables
from couette_dem.presentation.text import columns
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.profile import run_profile
from couette_dem.scene import config, library


@dataclass(frozen=True)
class StillBase:
    """The benchmark's runs.

    Attributes
    ----------
    layers : float
        Bed depth, grain diameters.
    moving : tuple of float
        Diameters left moving on top, one frozen run each.
    seeds : int
        Unfrozen runs, one bed each.
    ranks : int
        MPI ranks of each run.
    measure_time : float
        Measured time of each run, s.
    settle_time : float
        Longest settle, s.
    stick_slip : bool
        The stick-slip cell (:data:`STICK_SLIP`) instead of the tiny bed: slips, and static torques f_s.
    lay_time : float
        Longest landing of the plate, s.
    skip : float or None
        Transient left out of the analysis of the paired bench, s (None: found by MSER-5 in each run).
    """

    layers: float = 15.0
    moving: tuple[float, ...] = (5.0,)
    seeds: int = 2
    ranks: int = 2
    measure_time: float = 0.25
    settle_time: float = 0.4
    stick_slip: bool = False
    lay_time: float = 0.2
    skip: float | None = None

    def scene(self, seed: int, frozen_below: float | None) -> dict:
        """The scene dict of seed ``seed``, frozen below ``frozen_below`` diameters (None: unfrozen):
        the tiny bed through the speed-error benchmark's spring, or with ``stick_slip`` the
        stick-slip cell (:data:`STICK_SLIP`), deepened to ``layers`` diameters."""
        base = STICK_SLIP if self.stick_slip else library.data("tiny_bed")
        overrides = {
            "cell__fill_height": self.layers * diameter(),
            "run__settle_time": self.settle_time,
            "run__lay_time": self.lay_time,
            "run__measure_time": self.measure_time,
            "run__seed": seed,
            "numerics__ranks": self.ranks,
            "output__particles_every": self.measure_time / 5,
        }
        if not self.stick_slip:
            overrides["drive__spring_constant"] = speed_error.BENCH_SPRING
        if frozen_below:
            overrides["cell__frozen_below"] = frozen_below
        return library.with_overrides(base, **overrides)


#: The stick-slip cell of the paired bench: scripts/stickslip_fast.toml (the fast preset's 3 MPa
#: grains, a rough floor, a 1 kg plate driven at 0.05 rad/s through 0.5 N m/rad preloaded to 0.85
#: of the sliding torque, pre-sheared), whose bed depth, times and seed the bench sets. Its plate
#: sticks and slips, so that the static torques f_s exist; the rough floor holds the unfrozen
#: bed's bottom as the still base holds the frozen one's (on the tiny bed's smooth floor the
#: unfrozen bed could slide where the frozen one cannot).
STICK_SLIP = {
    "cell": {"inner_radius": 0.03, "outer_radius": 0.05, "fill_height": 0.010, "rough_bottom": True},
    "plate": {"mass": 1.0},
    "drive": {"omega": 0.05, "spring_constant": 0.5, "preload": 0.85},
    "numerics": {"preset": "fast", "ranks": 1},
    "run": {"settle_time": 0.3, "lay_time": 0.2, "spinup_time": 1.0, "measure_time": 14.0, "sample_rate": 1000.0},
    "prepare": {"preshear_time": 1.5, "chunk_time": 0.5, "omega": 0.2, "spring_constant": 5.0},
}


def diameter() -> float:
    """The tiny bed's grain diameter, m."""
    return library.data("tiny_bed").get("grains", {}).get("diameter", 0.002)


def velocity_profile(run: str | Path) -> list[dict]:
    """The free grains' mean angular velocity over the plate's by one-diameter height band
    (:func:`couette_dem.runs.profile.run_profile`): per populated band its lower edge
    ``z_low`` (m) and ``fraction_of_plate``."""
    prof = run_profile(run, bin_width_d=1.0)
    width = prof["bin_width"]
    return [
        {"z_low": k * width, "fraction_of_plate": v}
        for k, v in enumerate(prof["v_theta"])
        if prof["counts"][k] and v is not None
    ]


def base_check(run: str | Path, n_free_from: int) -> dict:
    """The frozen run's first and last snapshots: the frozen grains' largest displacement (m)
    and speed (m/s), the moving grains' mean height change (m); grains are the atoms of id
    above ``n_free_from`` (the plate's and the floor's beads come first)."""
    snaps = list(RunFolder(run).particle_snapshots())
    first, last = _columns(snaps[0]), _columns(snaps[-1])
    free = first["id"] > n_free_from
    frozen, moving = free & (first["type"] == 3), free & (first["type"] == 2)
    moved = np.sqrt(sum((last[k] - first[k]) ** 2 for k in ("x", "y", "z")))
    speed = np.sqrt(sum(last[k] ** 2 for k in ("vx", "vy", "vz")))
    return {
        "n_frozen": int(frozen.sum()),
        "n_moving": int(moving.sum()),
        "frozen_max_displacement": float(moved[frozen].max()) if frozen.any() else None,
        "frozen_max_speed": float(speed[frozen].max()) if frozen.any() else None,
        "moving_mean_height_change": float(last["z"][moving].mean() - first["z"][moving].mean()),
        "lowest_moving_centre": float(first["z"][moving].min()),
    }


def _columns(snapshot) -> dict:
    order = np.argsort(snapshot.data[:, snapshot.columns.index("id")])
    return {c: snapshot.data[order, i] for i, c in enumerate(snapshot.columns)}


def _first_free(folder: Path) -> int:
    cells = RunFolder(folder).record().plan
    return (cells.n_plate or 0) + (cells.n_floor or 0)


def _frozen_case(setup: StillBase, moving: float, ref: dict, out: Path, beds: Path | None) -> dict:
    """Seed 1's bed frozen below ``layers - moving`` diameters: its wall time, statistics,
    errors against the unfrozen runs and the check of its base."""
    frozen_below = setup.layers - moving
    print(f"frozen below {frozen_below:g} grain diameters, seed 1", flush=True)
    folder = out / ("frozen_1" if moving == setup.moving[0] else f"frozen_1_moving{moving:g}")
    frozen = speed_error.measure(setup.scene(1, frozen_below), folder, beds)
    error, score = speed_error.compare(frozen["stats"], ref)
    return {
        "frozen_below": frozen_below,
        "folder": folder,
        "wall_time_frozen": frozen["wall_time"],
        "frozen": frozen["stats"],
        "error": error,
        "error_in_noise": score,
        "frozen_base": base_check(folder, _first_free(folder)),
    }


def still_base(setup: StillBase, out: str | Path, beds: str | Path | None = None) -> dict:
    """Run the unfrozen and the frozen runs of ``setup`` in ``out`` (beds in the store ``beds``,
    None: the machine's) and compare them: wall times (s) and their ratios, statistics, errors,
    the base's check and the velocity profiles (see the module's docstring)."""
    out, beds = Path(out), Path(beds) if beds else None
    refs = []
    for seed in range(1, setup.seeds + 1):
        print(f"unfrozen, seed {seed}/{setup.seeds}", flush=True)
        refs.append(speed_error.measure(setup.scene(seed, None), out / f"unfrozen_{seed}", beds))
    ref = speed_error.reference_summary(refs)
    cases = [_frozen_case(setup, moving, ref, out, beds) for moving in setup.moving]
    for case in cases:
        case["wall_time_ratio"] = case["wall_time_frozen"] / refs[0]["wall_time"]
    first = cases[0]
    return {
        "layers": setup.layers,
        "frozen_below": first["frozen_below"],
        "n_grains": RunFolder(out / "unfrozen_1").record().plan.n_grains,
        "wall_time_unfrozen": [r["wall_time"] for r in refs],
        "wall_time_frozen": first["wall_time_frozen"],
        "wall_time_ratio": first["wall_time_ratio"],
        "unfrozen": ref,
        "unfrozen_runs": [r["stats"] for r in refs],
        "frozen": first["frozen"],
        "error": first["error"],
        "error_in_noise": first["error_in_noise"],
        "frozen_base": first["frozen_base"],
        "depths": [{k: v for k, v in c.items() if k != "folder"} for c in cases],
        "unfrozen_profile": velocity_profile(out / "unfrozen_1"),
        "frozen_profile": velocity_profile(first["folder"]),
    }


def format_still_base(res: dict) -> str:
    """The result as text: wall times, statistics against the noise, profiles, the base."""

    def show(x, pct=False):
        return "-" if x is None else (f"{100 * x:.2f}%" if pct else f"{x:.4g}")

    walls = ", ".join(f"{w:.1f}" for w in res["wall_time_unfrozen"])
    lines = [
        f"\n{res['n_grains']} grains, {res['layers']} d deep, frozen below {res['frozen_below']:g} d",
        f"wall time (measuring): unfrozen {walls} s, frozen {res['wall_time_frozen']:.1f} s",
        f"ratio frozen / unfrozen (seed 1's bed): {res['wall_time_ratio']:.3f}",
    ]
    for case in res["depths"][1:]:
        lines.append(
            f"frozen below {case['frozen_below']:g} d: wall {case['wall_time_frozen']:.1f} s, ratio "
            f"{case['wall_time_ratio']:.3f}, largest |error| / noise {case['error_in_noise']}"
        )
    lines.append(f"{'statistic':<12}{'unfrozen':>12}{'frozen':>12}{'error':>10}{'noise':>10}")
    for name, relative in speed_error.STATISTICS.items():
        m, f = res["unfrozen"]["mean"][name], res["frozen"][name]
        e, n = res["error"][name], res["unfrozen"]["noise"][name]
        lines.append(f"{name:<12}{show(m):>12}{show(f):>12}{show(e, relative):>10}{show(n, relative):>10}")
    lines.append(f"largest |error| / noise: {res['error_in_noise']}")
    lines.append("azimuthal speed of the free grains / the plate's, by height (unfrozen | frozen):")
    frozen = {round(b["z_low"], 9): b["fraction_of_plate"] for b in res["frozen_profile"]}
    for b in res["unfrozen_profile"]:
        f = frozen.get(round(b["z_low"], 9))
        shown = "-" if f is None else f"{f:8.4f}"
        lines.append(f"  z >= {1000 * b['z_low']:5.1f} mm  {b['fraction_of_plate']:8.4f} | {shown}")
    lines.append("frozen base: " + json.dumps(res["frozen_base"]))
    return "\n".join(lines)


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
    frozen = {m: {r["unfrozen"]["seed"]: r["frozen"][m]["stats"] for r in rows} for m in setup.moving}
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
        "equivalence": equivalence.equivalence(unfrozen, frozen, margins=margins, alpha=alpha),
    }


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
