"""Predicted wall time of a scene: atom-steps over this machine's measured throughput.

wall = atoms x steps / rate(ranks), with rate the engine's atom-steps per second measured on this
machine by ``couette-dem bench speed-error`` (kept in ``throughput.json`` of the cache folder,
``COUETTE_DEM_CACHE`` or ``~/.cache/couette_dem``; the median of its runs per rank count), else
the figures of this project's 2-core VM (README, "Performance of the engine runs"). The bed's
stages are predicted at their longest (settling stops early once the bed is still); a prepared
bed already in the store costs nothing.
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
    with the ``rate`` used and its ``source``."""
    source = "given"
    if rates is None:
        rates, source = load_rates()
    rate = rate_for(plan.scene.numerics.ranks, rates)
    steps = plan.steps
    bed = plan.n_atoms * (steps["settle"] + steps["lay"] + steps["preshear"]) / rate if plan.has_grains else 0.0
    # a still base's grains are counted as free: not integrated, their pairs left out of the list
    # (measured: 27-43 % of the unfrozen run's time with 38 % of the atoms moving, README)
    measure = (plan.n_atoms - plan.n_frozen_grains) * plan.measure_run_steps / rate
    return {"bed": bed, "measure": measure, "total": bed + measure, "rate": rate, "source": source}


def check_report(scene: str | Path | None) -> dict:
    """What ``couette-dem check`` shows: the plan of the scene file ``scene`` (its summary, the
    predicted wall times of :func:`predict` in s as ``predicted_*``, and for a bed the effective
    samples and simulated time a shape decision needs) and, under ``settings``, the machine's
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
        cost = predict(plan)
        report.update(
            predicted_bed_wall_time=cost["bed"],
            predicted_measure_wall_time=cost["measure"],
            predicted_wall_time=cost["total"],
            predicted_atom_steps_per_s=cost["rate"],
            cost_model=cost["source"],
        )
        if plan.has_grains:
            from couette_dem.stats.shape import decision_time

            need = decision_time(plan.spring_period)
            report.update(shape_decision_effective_samples=need["effective_samples"], shape_decision_time=need["time"])
    report["settings"] = settings.current().to_dict()
    return report
