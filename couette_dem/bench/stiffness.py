"""Stiffness toward glass: the torque statistics of one small cell at 10 MPa, 100 MPa and 1 GPa,
side by side, extrapolated to glass (``scripts/bench_stiffness.py``).

The grains of every scene are softened from glass (E ~ 63 GPa) so that the time step is
affordable. This measures what that costs in the torque: the benchmark's reference cell of
``couette-dem bench speed-error`` (:func:`couette_dem.bench.speed_error.benchmark_base`, the
full length: 1 s measured) at each Young's modulus, with several seeds each (its own prepared
bed per modulus and seed), then each statistic is extrapolated to glass two ways:

- *overlap scaling* (the primary one): a Hertz contact's overlap under a given load goes as
  E^(-2/3), so the softening error of a statistic is taken as proportional to it,
  ``s(E) = s_glass + c (E / 1e7 Pa)^(-2/3)``, fitted by least squares over every run;
- *log-linear* (a check of the model): ``s(E) = a + b log10(E)``, evaluated at glass.

Each extrapolation has its 95 % interval (Student t with n - 2 degrees of freedom, n the runs:
the seeds' scatter is the fit's residual). The softening error of the 10 MPa scenes is the
measured 10 MPa mean against the glass value, in units of the seeds' noise.

With ``stick_slip`` the same cell is driven slowly through a soft spring instead (the
stick-slip scene's drive: :data:`STICK_SLIP`), so that the plate sticks and slips, and the
static torques f_s are measured too: each run's slips after its transient
(:func:`couette_dem.runs.ensemble.slips`), their mean and std as two more statistics of the
extrapolation, and, pooled over the seeds of each modulus, the difference of every stiffer
modulus from the softest with its 95 % bootstrap interval (:func:`couette_dem.runs.ensemble.compare`).
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats as sps

from couette_dem.bench import speed_error as se
from couette_dem.runs import ensemble
from couette_dem.runs.folder import RunFolder
from couette_dem.scene.library import with_overrides

#: Young's modulus of the paper's soda-lime glass beads, Pa
GLASS = 6.3e10
#: the overlap scaling's reference modulus, Pa
E_REF = 1.0e7
#: the statistics extrapolated: those of the speed-error benchmark, and with stick_slip the
#: static torques' mean and std (N m)
STATS = tuple(se.STATISTICS)
FS_STATS = ("fs_mean", "fs_std")
#: the stick-slip drive (scripts/stickslip_fast.toml's: 0.05 rad/s through 0.5 N m/rad, preloaded
#: to 0.85 of the sliding torque) and its schedule, s
STICK_SLIP = {
    "drive__omega": 0.05,
    "drive__spring_constant": 0.5,
    "drive__preload": 0.85,
    "run__spinup_time": 0.3,
    "run__measure_time": 3.0,
}
#: the keys of a run kept in the result
RUN_KEYS = (
    "youngs_modulus",
    "seed",
    "wall_time",
    "prepare_time",
    "atom_steps_per_s",
    "bed_settled",
    "plate_landed",
    "stats",
    "static_torque",
)


def overlap(e: np.ndarray | float) -> np.ndarray:
    """The Hertz overlap's scaling (E / E_REF)^(-2/3) of Young's moduli ``e`` (Pa), dimensionless."""
    return (np.asarray(e, dtype=float) / E_REF) ** (-2.0 / 3.0)


def fit_line(x: np.ndarray, y: np.ndarray, x0: float) -> dict | None:
    """Least-squares line through (x, y), evaluated at x0 with its 95 % interval (None below
    three points, or when all x are equal): ``value``, ``low``, ``high`` (the unit of y),
    ``slope`` and ``n``."""
    n = len(x)
    if n < 3 or np.ptp(x) == 0:
        return None
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (intercept + slope * x)
    s = math.sqrt(float(resid @ resid) / (n - 2))
    sxx = float(((x - x.mean()) ** 2).sum())
    se0 = s * math.sqrt(1.0 / n + (x0 - x.mean()) ** 2 / sxx)
    t = float(sps.t.ppf(0.975, n - 2))
    value = float(intercept + slope * x0)
    return {"value": value, "low": value - t * se0, "high": value + t * se0, "slope": float(slope), "n": n}


def extrapolate(rows: list[dict]) -> dict:
    """Per statistic: the glass value by overlap scaling and by the log-linear check, and the
    10 MPa (softest) runs' softening error in noise units."""
    out: dict = {}
    softest = min(r["youngs_modulus"] for r in rows)
    for name in (*STATS, *FS_STATS):
        pts = [(r["youngs_modulus"], r["stats"][name]) for r in rows if r["stats"].get(name) is not None]
        if len(pts) < 3:
            if name not in FS_STATS:
                out[name] = None
            continue
        e = np.array([p[0] for p in pts])
        y = np.array([p[1] for p in pts], dtype=float)
        primary = fit_line(overlap(e), y, float(overlap(GLASS)))
        check = fit_line(np.log10(e), y, math.log10(GLASS))
        soft = y[e == softest]
        noise = float(np.std(soft, ddof=1)) if len(soft) >= 2 else None
        entry: dict[str, Any] = {
            "overlap_scaling": primary,
            "log_linear": check,
            "softest_mean": float(soft.mean()) if len(soft) else None,
        }
        if primary is not None and len(soft):
            entry["softening_error"] = float(soft.mean() - primary["value"])
            entry["softening_error_in_noise"] = entry["softening_error"] / noise if noise else None
        out[name] = entry
    return out


def run_one(e: float, seed: int, out: Path, beds: Path, times: dict) -> dict:
    """The reference cell at Young's modulus ``e`` (Pa) and ``seed``, measured in
    ``out/E..._seedN`` with its scene overrides ``times`` (s; the stick-slip drive's too): the
    speed-error benchmark's figures, whether the bed settled and the plate landed, and with the
    stick-slip drive its static torques (N m)."""
    base = with_overrides(
        se.benchmark_base(quick=False), grains__youngs_modulus=e, run__seed=seed, numerics__ranks=1, **times
    )
    folder = out / f"E{e:.0e}_seed{seed}"
    res = se.measure(base, folder, beds)
    prepared = RunFolder(folder).record().provenance.preparation
    # a stiff bed may outlast the longest settle or landing: said per run
    row = {
        "youngs_modulus": e,
        "seed": seed,
        **res,
        "bed_settled": prepared.settled,
        "plate_landed": prepared.plate_landed,
    }
    if "drive__preload" in times:  # stick-slip: the static torques of the slips after the transient
        f_s = ensemble.slips(folder)["static_torque"]
        row["static_torque"] = [float(v) for v in f_s]
        row["stats"] = {
            **row["stats"],
            "fs_mean": float(np.mean(f_s)) if len(f_s) else None,
            "fs_std": float(np.std(f_s, ddof=1)) if len(f_s) >= 2 else None,
        }
    return row


def static_torques(rows: list[dict]) -> dict:
    """Per modulus (Pa, as a string), the slips pooled over its seeds: their number, mean, std
    and skewness with 95 % bootstrap intervals, and each stiffer modulus against the softest
    (:func:`couette_dem.runs.ensemble.compare`: the difference, stiffer minus softest, and its
    interval)."""
    moduli = sorted({r["youngs_modulus"] for r in rows})
    pools = {
        e: ensemble.pool(
            [
                {"static_torque": np.asarray(r.get("static_torque") or [], dtype=float), "analysed_s": 0.0}
                for r in rows
                if r["youngs_modulus"] == e
            ]
        )
        for e in moduli
    }
    out: dict = {}
    for e in moduli:
        entry = {"n_slips": pools[e]["n_slips"], **{k: pools[e][k] for k in ensemble.STATISTICS}}
        if pools[e]["n_slips"] >= 3:
            entry["intervals_95"] = ensemble.intervals(pools[e]["static_torque"])
            if e != moduli[0] and pools[moduli[0]]["n_slips"] >= 3:
                entry["against_softest"] = ensemble.compare(pools[e], pools[moduli[0]])
        out[f"{e:.0e}"] = entry
    return out


def schedule(settle_time: float | None, lay_time: float | None, stick_slip: bool, measure_time: float | None) -> dict:
    """The scene overrides of the runs: the longest settle and landing (s) where given, the
    stick-slip drive (:data:`STICK_SLIP`) with ``stick_slip``, the measured time (s) where given."""
    times = {f"run__{k}": v for k, v in (("settle_time", settle_time), ("lay_time", lay_time)) if v is not None}
    if stick_slip:
        times.update(STICK_SLIP)
    if measure_time is not None:
        times["run__measure_time"] = measure_time
    return times


def stiffness(
    moduli: list[float],
    seeds: int,
    out: str | Path,
    *,
    jobs: int = 2,
    settle_time: float | None = None,
    lay_time: float | None = None,
    stick_slip: bool = False,
    measure_time: float | None = None,
) -> dict:
    """Run the reference cell at each modulus with seeds 1..``seeds`` (``jobs`` at once, one
    rank each, the stiffest first) in the folder ``out`` (runs and beds kept), and extrapolate.

    Parameters
    ----------
    moduli : list of float
        Young's moduli, Pa.
    seeds : int
        Seeds per modulus.
    out : str or Path
        Folder of the runs and of their bed store (``out/beds``).
    jobs : int
        Runs at once.
    settle_time, lay_time : float, optional
        Longest settle and landing of the plate, s (default the benchmark's).
    stick_slip : bool
        The stick-slip drive, and the static torques f_s.
    measure_time : float, optional
        Measured time, s (default the benchmark's 1 s; with ``stick_slip`` 3 s).

    Returns
    -------
    dict
        ``cell``, ``drive``, ``measure_time`` (s), ``settle_time``, ``lay_time`` (s),
        ``glass_youngs_modulus`` (Pa), ``runs``, ``extrapolation``, and with ``stick_slip``
        ``static_torques`` (:func:`static_torques`).
    """
    times = schedule(settle_time, lay_time, stick_slip, measure_time)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cases = [(e, s) for e in sorted(moduli, reverse=True) for s in range(1, seeds + 1)]
    with ThreadPoolExecutor(jobs) as pool:  # the stiffest first: the longest runs start early
        rows = list(pool.map(lambda c: run_one(c[0], c[1], out, out / "beds", times), cases))
    rows.sort(key=lambda r: (r["youngs_modulus"], r["seed"]))
    result = {
        "cell": "the speed-error benchmark's reference (one rank per run)"
        + (", driven to stick and slip" if stick_slip else ""),
        "drive": {k.split("__")[1]: v for k, v in times.items() if k.startswith("drive__")} or None,
        "measure_time": times.get("run__measure_time", se.MEASURE_TIME[False]),
        "settle_time": settle_time,
        "lay_time": lay_time,
        "glass_youngs_modulus": GLASS,
        "runs": [{k: r.get(k) for k in RUN_KEYS if k in r} for r in rows],
        "extrapolation": extrapolate(rows),
    }
    if stick_slip:
        result["static_torques"] = static_torques(rows)
    return result


def format_table(res: dict) -> str:
    """The runs' statistics and each statistic's glass value (markdown-like text)."""
    lines = ["| E (Pa) | seed | wall s | " + " | ".join(STATS) + " |", "|---" * (3 + len(STATS)) + "|"]
    for r in res["runs"]:
        cells = ["-" if r["stats"].get(s) is None else f"{r['stats'][s]:.4g}" for s in STATS]
        lines.append(f"| {r['youngs_modulus']:.0e} | {r['seed']} | {r['wall_time']:.0f} | " + " | ".join(cells) + " |")
    for s, entry in res["extrapolation"].items():
        if entry and entry["overlap_scaling"]:
            o = entry["overlap_scaling"]
            err = entry.get("softening_error_in_noise")
            shown = "-" if err is None else f"{err:+.2f} noise"
            lines.append(f"{s}: glass {o['value']:.4g} [{o['low']:.4g}, {o['high']:.4g}]; 10 MPa error {shown}")
    return "\n".join(lines)
