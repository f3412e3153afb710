"""Time to a statistical answer: slips per core-hour of a seed ensemble against a reference run
(``scripts/time_to_answer.py``).

A stick-slip scene runs once per seed, the seeds side by side on one core each
(:func:`couette_dem.runs.ensemble.run_ensemble`); their slips after each run's transient are
pooled and the pooled static torques f_s (mean, std, skewness) compared with a reference run's
(a statistic differs when the 95 % bootstrap interval of the difference, ensemble minus
reference, excludes 0: :func:`couette_dem.runs.ensemble.compare`). Both costs are slips per
core-hour (engine and preparation time x cores, :meth:`couette_dem.runs.record.RunRecord.cost`,
each bed counted once) and the hours on two cores that 500 slips would take.

The reference can run beside the ensemble, with its first seed (one more core): a before and
after measured side by side in one run (:func:`run_members`). A transient ``skip`` in seconds
leaves the same time out of every run instead of each run's own (MSER-5, ``"auto"``): on a bed
that still compacts, MSER's cut follows the plate's height and differs from run to run, and
runs compared at unequal analysed time compare their slips unevenly.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Literal

from couette_dem.common.errors import ConfigError
from couette_dem.common.files import ENSEMBLE_JSON
from couette_dem.runs import ensemble
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.record import RunCost, total_core_seconds
from couette_dem.scene import config

#: the answer asked for: slips of f_s, on this many cores
TARGET_SLIPS = 500
TARGET_CORES = 2


def run_members(
    base: dict,
    seeds: list[int],
    out: Path,
    *,
    jobs: int,
    beds: str | None = None,
    reference: Path,
    reference_scene: str | None = None,
    say: Callable[[str], None] = print,
) -> list[dict]:
    """Run the ensemble of scene dict ``base`` (one run a seed, ``jobs`` at once) into ``out``
    and, with ``reference_scene``, that scene's first seed beside it, one core more, into the
    new folder ``reference``; the ensemble's runs (:func:`couette_dem.runs.ensemble.run_ensemble`)."""

    def members() -> list[dict]:
        return ensemble.run_ensemble(base, seeds, out, jobs=jobs, beds=beds, say=say)

    if reference_scene is None:
        return members()
    ref = Path(reference)
    if ref.exists():
        raise ConfigError("--reference", str(ref), "a new folder when --reference-scene runs the reference")
    ensemble.require_empty(out, "--out")  # before the reference starts beside it
    ref_base = config.parse_toml(Path(reference_scene).read_text(), source=reference_scene)
    with ThreadPoolExecutor(max_workers=2) as pool:  # each thread waits on its own engine process
        runs_ref = pool.submit(
            ensemble.run_ensemble, ref_base, seeds[:1], ref.parent / (ref.name + ".runs"), jobs=1, beds=beds, say=say
        )
        runs = members()
        (seed_folder,) = [Path(r["folder"]) for r in runs_ref.result()]
    seed_folder.rename(ref)
    seed_folder.parent.rmdir()
    return runs


def write_members(out: Path, runs: list[dict], started: dict) -> None:
    """Keep the ensemble's runs and the stamp of their start in ``out/ensemble.json``."""
    (out / ENSEMBLE_JSON).write_text(json.dumps({"runs": runs, **started}, indent=2) + "\n")


def read_members(out: Path) -> tuple[list[dict], dict]:
    """The runs of an ensemble already in ``out`` and the ``machine`` and ``date`` they ran on."""
    kept = json.loads((out / ENSEMBLE_JSON).read_text())
    return kept["runs"], {k: kept[k] for k in ("machine", "date") if k in kept}


def cost_entry(cost: RunCost) -> dict:
    """A run's cost as the result reports it: engine ``wall_time`` (s), ``ranks``,
    ``atom_steps``, its prepared bed's ``bed_wall_time`` (s) and ``bed_atom_steps``, and
    ``core_seconds`` (s), the run's and its bed's."""
    return {
        "wall_time": cost.wall_time_s,
        "ranks": cost.ranks,
        "atom_steps": cost.atom_steps,
        "bed_wall_time": cost.bed_wall_time_s,
        "bed_atom_steps": cost.bed_atom_steps,
        "core_seconds": total_core_seconds([cost]),
    }


def python_seconds(runs: list[dict], costs: list[RunCost]) -> float:
    """Seconds, one core each, of the Python around the members' engine runs: each run's total
    time less its measuring and, where it made its bed (a bed found in the store is counted as
    if made here), the bed's engine time."""
    total = 0.0
    for c, r in zip(costs, runs):
        made_here = r["total_time"] - r["measure_time"] > 0.5 * c.bed_wall_time_s
        total += max(0.0, r["total_time"] - r["measure_time"] - (c.bed_wall_time_s if made_here else 0.0))
    return total


def _work(costs: list[RunCost]) -> float:
    return sum(c.atom_steps + c.bed_atom_steps for c in costs)


def answer(
    runs: list[dict], reference: Path, scene: str, *, skip: float | Literal["auto"] = "auto", jobs: int = 2
) -> dict:
    """The ensemble's runs against the reference run folder: slips, f_s statistics, costs.

    Parameters
    ----------
    runs : list of dict
        The ensemble's runs (:func:`run_members`): ``folder``, ``seed``, ``total_time`` and
        ``measure_time`` (s).
    reference : Path
        The reference run folder.
    scene : str
        The ensemble's scene file, as given.
    skip : float or "auto"
        Each run's transient, s (``"auto"``: MSER-5, run by run).
    jobs : int
        Members that ran at once (the wall time is said only when all ran at once).

    Returns
    -------
    dict
        ``skip``, ``reference`` and ``ensemble`` (slips, analysed s, the f_s statistics N m,
        costs in s and core-hours, atom-steps per slip, the ensemble ``against_reference``),
        ``speedup`` and ``work_ratio``.
    """
    ref_pool = ensemble.pool([ensemble.slips(reference, skip)])
    ref_cost = RunFolder(reference).record().cost()
    members = [ensemble.slips(r["folder"], skip) for r in runs]
    costs = [RunFolder(r["folder"]).record().cost() for r in runs]
    pooled = ensemble.pool(members)
    python_s = python_seconds(runs, costs)
    core_seconds = total_core_seconds(costs) + python_s
    work, ref_work = _work(costs), _work([ref_cost])
    rate = ensemble.slips_per_core_hour(pooled["n_slips"], core_seconds)
    ref_rate = ensemble.slips_per_core_hour(ref_pool["n_slips"], total_core_seconds([ref_cost]))
    per_slip, ref_per_slip = work / max(pooled["n_slips"], 1), ref_work / max(ref_pool["n_slips"], 1)
    return {
        "skip": skip,
        "reference": {
            "folder": str(reference),
            "n_slips": ref_pool["n_slips"],
            "analysed_s": ref_pool["analysed_s"],
            **{k: ref_pool[k] for k in ensemble.STATISTICS},
            "intervals_95": ensemble.intervals(ref_pool["static_torque"]),
            **cost_entry(ref_cost),
            "slips_per_core_hour": ref_rate,
            "atom_steps_per_slip": ref_per_slip,
            "hours_for_500_on_2_cores": TARGET_SLIPS / ref_rate / TARGET_CORES,
        },
        "ensemble": {
            "scene": scene,
            "seeds": [r["seed"] for r in runs],
            "members": [
                {
                    "seed": r["seed"],
                    "n_slips": m["n_slips"],
                    "analysed_s": m["analysed_s"],
                    "total_time": r["total_time"],
                    "measure_time": r["measure_time"],
                    "mu_eff": m["mu_eff"],
                }
                for r, m in zip(runs, members)
            ],
            "n_slips": pooled["n_slips"],
            "analysed_s": pooled["analysed_s"],
            **{k: pooled[k] for k in ensemble.STATISTICS},
            "core_seconds": core_seconds,
            "wall_time": max(r["total_time"] for r in runs) if jobs >= len(runs) else None,
            "python_seconds": python_s,
            "slips_per_core_hour": rate,
            "hours_for_500_on_2_cores": TARGET_SLIPS / rate / TARGET_CORES,
            "atom_steps_per_slip": per_slip,
            "atom_steps_per_core_second": work / core_seconds,
            "against_reference": ensemble.compare(pooled, ref_pool),
        },
        "speedup": rate / ref_rate,
        "work_ratio": ref_per_slip / per_slip,
    }


def format_answer(res: dict) -> str:
    """The reference's and the ensemble's slips and costs, and the f_s statistics side by side."""
    r, e = res["reference"], res["ensemble"]
    lines = [
        f"reference {r['folder']}: {r['n_slips']} slips in {r['analysed_s']:.1f} s analysed, "
        f"{r['core_seconds']:.0f} core-s -> {r['slips_per_core_hour']:.1f} slips per core-hour "
        f"({r['hours_for_500_on_2_cores']:.1f} h for 500 on 2 cores), "
        f"{r['atom_steps_per_slip']:.3g} atom-steps per slip"
    ]
    for m in e["members"]:
        lines.append(
            f"  seed {m['seed']}: {m['n_slips']} slips in {m['analysed_s']:.1f} s analysed, "
            f"{m['total_time']:.0f} s on one core (measuring {m['measure_time']:.0f} s), mu_eff {m['mu_eff']:.3f}"
        )
    lines.append(
        f"ensemble {e['scene']}: {e['n_slips']} slips, {e['core_seconds']:.0f} core-s -> "
        f"{e['slips_per_core_hour']:.1f} slips per core-hour ({e['hours_for_500_on_2_cores']:.2f} h for 500 "
        f"on 2 cores), {res['speedup']:.1f}x the reference; {e['atom_steps_per_slip']:.3g} atom-steps per slip "
        f"({res['work_ratio']:.1f}x less work per slip)"
    )
    against = e["against_reference"]
    for k in ensemble.STATISTICS:
        lo, hi = r["intervals_95"][k]
        dlo, dhi = against["difference_intervals"][k]
        lines.append(
            f"  f_s {k:<9} ensemble {e[k]:.4g}   reference {r[k]:.4g} [{lo:.4g}, {hi:.4g}]   difference "
            f"{against['difference'][k]:+.3g} [{dlo:+.3g}, {dhi:+.3g}]  {'same' if against[k] else 'DIFFERENT'}"
        )
    return "\n".join(lines)
