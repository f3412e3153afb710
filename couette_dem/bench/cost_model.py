"""Predicted wall time of a scene: atom-steps over this machine's measured throughput.

wall = atoms x steps / rate(ranks), with rate the engine's atom-steps per second measured on this
machine by ``couette-dem bench speed-error`` (kept in ``throughput.json`` of the cache folder,
``COUETTE_DEM_CACHE`` or ``~/.cache/couette_dem``; the median of its runs per rank count), else
the figures of this project's 2-core VM (README, "Performance of the engine runs"). The bed's
stages are predicted at their longest (settling stops early once the bed is still); a prepared
bed already in the store costs nothing. Core-hours are the wall time times the scene's ranks,
with and without its still base (:func:`predict`); the engine's resident memory is estimated
from its atoms and neighbour pairs (:func:`memory`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

from couette_dem.common import jsonio, settings
from couette_dem.common.files import THROUGHPUT

if TYPE_CHECKING:
    from couette_dem.scene.plan import Plan

#: atom-steps per second of the demo's cell on this project's VM, by ranks (couette-dem bench engine)
DEFAULT_RATES = {1: 6.3e6, 2: 1.14e7}

CALIBRATION_FILE = THROUGHPUT

#: Neighbour pairs per moving grain of a settled bed (skin a quarter grain), measured: the demo
#: 28,928 pairs for 5,760 grains (5.02, its floor's pairs included); the README's 15-diameter
#: bed 103,931 for 21,600 (4.81), 39,578 for the 7,680 moving above a base frozen below 10 d
#: (5.15, the pairs with the base included). Frozen grains' pairs with each other and with the
#: floor are left out of the list.
PAIRS_PER_MOVING_GRAIN = 5.0

#: Resident memory of one engine process: MEMORY_BASE_MB + MEMORY_PER_ATOM_KB x atoms +
#: MEMORY_PER_PAIR_KB x pairs (MB; kB, kB), the least-squares fit (residuals under 0.4 MB) to the
#: peak RSS of serial ``couette-dem bench engine --measure-time 0.1`` runs on this VM
#: (2026-12-17; pairs: the log's "Total # of neighbors"): tiny bed 3,713 atoms, 11,833 pairs,
#: 176.30 MB; the same with a 1.2 mm skin, 19,751 pairs, 176.32 MB; deepened to 12 mm 9,473
#: atoms, 39,805 pairs, 184.77 MB; demo 7,457 atoms, 28,928 pairs, 181.26 MB. The base is the
#: engine's libraries and buffers (largely shared pages, counted in each rank's RSS).
MEMORY_BASE_MB = 170.9
MEMORY_PER_ATOM_KB = 1.36
MEMORY_PER_PAIR_KB = 0.028


def cache_folder() -> Path:
    """Where the calibration is kept: the cache folder of :mod:`couette_dem.common.settings`."""
    return settings.current().cache


def load_rates() -> tuple[dict[int, float], str]:
    """({ranks: atom-steps/s}, source): the machine's calibration if there is one, else the defaults."""
    path = cache_folder() / CALIBRATION_FILE
    try:
        data = json.loads(path.read_text())
        rates = {int(k): float(v) for k, v in data["rates"].items() if float(v) > 0}
        if rates:
            return rates, f"calibrated ({path})"
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return dict(DEFAULT_RATES), "default (README's VM)"


def save_rates(rates: dict[int, float], machine: dict | None = None) -> Path:
    """Keep measured rates ({ranks: atom-steps/s}), merged with those already kept."""
    folder = cache_folder()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / CALIBRATION_FILE
    old, source = load_rates()
    merged = {**(old if source.startswith("calibrated") else {}), **{int(k): float(v) for k, v in rates.items()}}
    return jsonio.write_json(path, {"rates": {str(k): v for k, v in sorted(merged.items())}, "machine": machine})


def rate_for(ranks: int, rates: dict[int, float]) -> float:
    """Atom-steps per second at ``ranks``: measured, else the nearest measured count scaled by
    0.9 per doubled rank (the 2-rank speed-up here is 1.8)."""
    if ranks in rates:
        return rates[ranks]
    nearest = min(rates, key=lambda k: abs(k - ranks))
    return rates[nearest] * (0.9 * ranks / nearest if ranks > nearest else ranks / nearest / 0.9)


def predict(plan: Plan, rates: dict[int, float] | None = None) -> dict:
    """Predicted wall times (s): ``bed`` (fill, settle, lay, pre-shear at their longest),
    ``measure`` (spin-up and measuring; a still base's expected grains cost nothing), ``total``,
    the same without the still base (``measure_unfrozen``, ``total_unfrozen``), the core-hours of
    ``total`` and ``total_unfrozen`` on the scene's ranks (``core_hours``,
    ``core_hours_unfrozen``), with the ``rate`` used and its ``source``."""
    source = "given"
    if rates is None:
        rates, source = load_rates()
    ranks = plan.scene.numerics.ranks
    rate = rate_for(ranks, rates)
    steps = plan.steps
    bed = plan.n_atoms * (steps["settle"] + steps["lay"] + steps["preshear"]) / rate if plan.has_grains else 0.0
    # a still base's grains are counted as free: not integrated, their pairs left out of the list
    # (measured: 27-43 % of the unfrozen run's time with 38 % of the atoms moving, README)
    measure = (plan.n_atoms - plan.n_frozen_grains) * plan.measure_run_steps / rate
    unfrozen = plan.n_atoms * plan.measure_run_steps / rate
    return {
        "bed": bed,
        "measure": measure,
        "total": bed + measure,
        "measure_unfrozen": unfrozen,
        "total_unfrozen": bed + unfrozen,
        "core_hours": (bed + measure) * ranks / 3600,
        "core_hours_unfrozen": (bed + unfrozen) * ranks / 3600,
        "rate": rate,
        "source": source,
    }


def memory(plan: Plan) -> dict:
    """Estimated resident memory of the measuring engine (MB): ``pairs`` and ``pairs_unfrozen``,
    the neighbour pairs expected with and without the still base (:data:`PAIRS_PER_MOVING_GRAIN`
    per moving grain); ``per_rank`` and ``total`` (over the scene's ranks), with the base, from
    :data:`MEMORY_BASE_MB` per process and :data:`MEMORY_PER_ATOM_KB`,
    :data:`MEMORY_PER_PAIR_KB` shared among the ranks (their ghost atoms left out); ``total_unfrozen``
    the same without the base. Frozen grains still take an atom's memory."""
    ranks = plan.scene.numerics.ranks
    pairs = round(PAIRS_PER_MOVING_GRAIN * (plan.n_grains - plan.n_frozen_grains))
    unfrozen = round(PAIRS_PER_MOVING_GRAIN * plan.n_grains)

    def total(n_pairs: int) -> float:
        return ranks * MEMORY_BASE_MB + (MEMORY_PER_ATOM_KB * plan.n_atoms + MEMORY_PER_PAIR_KB * n_pairs) / 1024

    return {
        "pairs": pairs,
        "pairs_unfrozen": unfrozen,
        "per_rank": total(pairs) / ranks,
        "total": total(pairs),
        "total_unfrozen": total(unfrozen),
    }


def check_report(scene: str | Path | None) -> dict:
    """What ``couette-dem check`` shows: the plan of the scene file ``scene`` (its summary; as
    ``predicted_*``, the neighbour pairs and engine memory (MB) of :func:`memory` and the wall
    times (s) and core-hours of :func:`predict`, with and without the still base; and for a bed
    the effective samples and simulated time a shape decision needs) and, under ``settings``, the machine's
    settings (:func:`couette_dem.common.settings.current`). Without a scene, the settings only.

    Raises
    ------
    ConfigError
        When the scene is invalid.
    """
    report: dict = {}
    if scene is not None:
        from couette_dem.scene import config
        from couette_dem.scene.plan import make_plan

        plan = make_plan(config.load_scene(scene))
        report = plan.summary()
        cost, mem = predict(plan), memory(plan)
        report.update(
            predicted_neighbor_pairs=mem["pairs"],
            predicted_neighbor_pairs_unfrozen=mem["pairs_unfrozen"],
            predicted_memory_per_rank=mem["per_rank"],
            predicted_memory_total=mem["total"],
            predicted_memory_total_unfrozen=mem["total_unfrozen"],
            predicted_bed_wall_time=cost["bed"],
            predicted_measure_wall_time=cost["measure"],
            predicted_wall_time=cost["total"],
            predicted_core_hours=cost["core_hours"],
            predicted_measure_wall_time_unfrozen=cost["measure_unfrozen"],
            predicted_wall_time_unfrozen=cost["total_unfrozen"],
            predicted_core_hours_unfrozen=cost["core_hours_unfrozen"],
            predicted_atom_steps_per_s=cost["rate"],
            cost_model=cost["source"],
        )
        if plan.has_grains:
            from couette_dem.stats.shape import decision_time

            need = decision_time(plan.spring_period)
            report.update(shape_decision_effective_samples=need["effective_samples"], shape_decision_time=need["time"])
    report["settings"] = settings.current().to_dict()
    return report
