"""A deep bed with and without a still base (``cell.frozen_below``), side by side.

The shipped tiny bed (6/10 cm annulus, E = 10 MPa) is deepened to ``--layers`` grain diameters
and driven through the speed-error benchmark's spring; ``--seeds`` unfrozen runs (one prepared
bed each: their spread is the noise) and, for each of ``--moving`` (one or more depths left
moving on top), one run of seed 1's bed whose base is frozen below ``--layers - moving``
diameters (the same prepared bed: the still base is made when measuring). The first depth's
figures are the result's top-level keys; every depth's are under ``depths``.
Printed: the measuring runs' wall times and their ratio, every torque statistic of the
speed-error benchmark with its error against the unfrozen runs' mean and their noise, the
unfrozen bed's azimuthal velocity by height (where it is still), and that the frozen grains
stayed put while the moving ones rest on them. Runs and beds are kept (``--out``, ``--beds``):
a second call prepares nothing. About ten minutes on two cores with the defaults, most of it
the beds' preparation.

    python3 scripts/bench_still_base.py [--layers 15] [--moving 5 10] [--seeds 2] [--ranks 2] [--json]
        [--result docs/data/bench/still_base.json]

``--result FILE`` writes the result as JSON with the machine, the UTC date and the command line
(:func:`couette_dem.bench.record.stamp`), as every benchmark does.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from couette_dem.bench import record, speed_error
from couette_dem.cli.args import add_result
from couette_dem.common.files import PARTICLES_FILE
from couette_dem.engine import dumps
from couette_dem.runs.folder import RunFolder
from couette_dem.scene import library


def _scene(args: argparse.Namespace, seed: int, frozen_below: float | None) -> dict:
    base = library.data("tiny_bed")
    d = base.get("grains", {}).get("diameter", 0.002)
    overrides = {
        "cell__fill_height": args.layers * d,
        "drive__spring_constant": speed_error.BENCH_SPRING,
        "run__settle_time": args.settle_time,
        "run__lay_time": 0.2,
        "run__measure_time": args.measure_time,
        "run__seed": seed,
        "numerics__ranks": args.ranks,
        "output__particles_every": args.measure_time / 5,
    }
    if frozen_below:
        overrides["cell__frozen_below"] = frozen_below
    return library.with_overrides(base, **overrides)


def _columns(snapshot) -> dict:
    order = np.argsort(snapshot.data[:, snapshot.columns.index("id")])
    return {c: snapshot.data[order, i] for i, c in enumerate(snapshot.columns)}


def _azimuthal(c: dict) -> np.ndarray:
    r = np.hypot(c["x"], c["y"])
    return (c["x"] * c["vy"] - c["y"] * c["vx"]) / np.where(r > 0, r, 1.0)


def velocity_profile(run: Path, n_free_from: int, diameter: float) -> list[dict]:
    """Mean azimuthal speed of the free grains per one-diameter height band, over the run's
    snapshots, as a fraction of the plate beads' (their centres' height in m, the band's count)."""
    bands: dict[int, list[float]] = {}
    for snap in dumps.iter_snapshots(run / PARTICLES_FILE):
        c = _columns(snap)
        v = _azimuthal(c)
        plate = v[c["type"] == 1].mean()
        free = c["id"] > n_free_from
        for band in np.unique((c["z"][free] // diameter).astype(int)):
            sel = free & ((c["z"] // diameter).astype(int) == band)
            bands.setdefault(int(band), []).append(float(v[sel].mean() / plate) if plate else math.nan)
    return [{"z_low": b * diameter, "fraction_of_plate": float(np.mean(f))} for b, f in sorted(bands.items())]


def base_check(run: Path, n_free_from: int) -> dict:
    """The frozen run's first and last snapshots: the frozen grains' largest displacement (m)
    and speed (m/s), the moving grains' mean height change (m)."""
    snaps = list(dumps.iter_snapshots(run / PARTICLES_FILE))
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


def _frozen_case(args: argparse.Namespace, moving: float, ref: dict, out: Path, beds: Path | None) -> dict:
    """Seed 1's bed frozen below ``--layers - moving`` diameters: its wall time, statistics,
    errors against the unfrozen runs and the check of its base."""
    frozen_below = args.layers - moving
    print(f"frozen below {frozen_below:g} grain diameters, seed 1", flush=True)
    folder = out / ("frozen_1" if moving == args.moving[0] else f"frozen_1_moving{moving:g}")
    frozen = speed_error.measure(_scene(args, 1, frozen_below), folder, beds)
    error, score = speed_error.compare(frozen["stats"], ref)
    cells = RunFolder(folder).record().plan
    return {
        "frozen_below": frozen_below,
        "folder": folder,
        "wall_time_frozen": frozen["wall_time"],
        "frozen": frozen["stats"],
        "error": error,
        "error_in_noise": score,
        "frozen_base": base_check(folder, (cells.n_plate or 0) + (cells.n_floor or 0)),
    }


def run(args: argparse.Namespace) -> dict:
    started = record.stamp(engine=True)  # the load average before the runs
    out, beds = Path(args.out), Path(args.beds) if args.beds else None
    refs = []
    for seed in range(1, args.seeds + 1):
        print(f"unfrozen, seed {seed}/{args.seeds}", flush=True)
        refs.append(speed_error.measure(_scene(args, seed, None), out / f"unfrozen_{seed}", beds))
    ref = speed_error.reference_summary(refs)
    cases = [_frozen_case(args, moving, ref, out, beds) for moving in args.moving]
    for case in cases:
        case["wall_time_ratio"] = case["wall_time_frozen"] / refs[0]["wall_time"]
    cells = RunFolder(out / "unfrozen_1").record().plan
    first_free = (cells.n_plate or 0) + (cells.n_floor or 0)
    diameter = library.data("tiny_bed").get("grains", {}).get("diameter", 0.002)
    first = cases[0]
    return {
        **started,
        "layers": args.layers,
        "frozen_below": first["frozen_below"],
        "n_grains": cells["n_grains"],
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
        "unfrozen_profile": velocity_profile(out / "unfrozen_1", first_free, diameter),
        "frozen_profile": velocity_profile(first["folder"], first_free, diameter),
    }


def _print(res: dict) -> None:
    walls = ", ".join(f"{w:.1f}" for w in res["wall_time_unfrozen"])
    print(f"\n{res['n_grains']} grains, {res['layers']} d deep, frozen below {res['frozen_below']:g} d")
    print(f"wall time (measuring): unfrozen {walls} s, frozen {res['wall_time_frozen']:.1f} s")
    print(f"ratio frozen / unfrozen (seed 1's bed): {res['wall_time_ratio']:.3f}")
    for case in res["depths"][1:]:
        print(
            f"frozen below {case['frozen_below']:g} d: wall {case['wall_time_frozen']:.1f} s, ratio "
            f"{case['wall_time_ratio']:.3f}, largest |error| / noise {case['error_in_noise']}"
        )
    print(f"{'statistic':<12}{'unfrozen':>12}{'frozen':>12}{'error':>10}{'noise':>10}")
    for name, relative in speed_error.STATISTICS.items():
        m, f = res["unfrozen"]["mean"][name], res["frozen"][name]
        e, n = res["error"][name], res["unfrozen"]["noise"][name]

        def show(x, pct=False):
            return "-" if x is None else (f"{100 * x:.2f}%" if pct else f"{x:.4g}")

        print(f"{name:<12}{show(m):>12}{show(f):>12}{show(e, relative):>10}{show(n, relative):>10}")
    print(f"largest |error| / noise: {res['error_in_noise']}")
    print("azimuthal speed of the free grains / the plate's, by height (unfrozen | frozen):")
    frozen = {round(b["z_low"], 9): b["fraction_of_plate"] for b in res["frozen_profile"]}
    for b in res["unfrozen_profile"]:
        f = frozen.get(round(b["z_low"], 9))
        shown = "-" if f is None else f"{f:8.4f}"
        print(f"  z >= {1000 * b['z_low']:5.1f} mm  {b['fraction_of_plate']:8.4f} | {shown}")
    print("frozen base:", json.dumps(res["frozen_base"]))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--layers", type=float, default=15.0, help="bed depth, grain diameters (default 15)")
    p.add_argument(
        "--moving",
        type=float,
        nargs="+",
        default=[5.0],
        help="diameters left moving on top, one or more (default 5)",
    )
    p.add_argument("--seeds", type=int, default=2, help="unfrozen runs, one bed each (default 2)")
    p.add_argument("--ranks", type=int, default=2, help="MPI ranks (default 2)")
    p.add_argument("--measure-time", type=float, default=0.25, help="s (default 0.25)")
    p.add_argument("--settle-time", type=float, default=0.4, help="longest settle, s (default 0.4)")
    p.add_argument("--out", default="still_base_bench", help="folder of the runs")
    p.add_argument("--beds", default=None, help="bed store (default: the machine's)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_result(p, "docs/data/bench/still_base.json")
    args = p.parse_args()
    res = record.write_result(run(args), args.result)
    print(json.dumps(res, indent=2, default=float)) if args.json else _print(res)


if __name__ == "__main__":
    main()
