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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from couette_dem.bench import speed_error
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.profile import run_profile
from couette_dem.scene import library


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
