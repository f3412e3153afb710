"""What a scene's engine run takes from the machine: its throughput, memory and disk.

* **Predicted wall time** of a scene's bed and measuring run, its core-hours
  (:func:`predict`, the cost model that ``couette-dem check`` shows,
  :mod:`couette_dem.studies.scene_plan`) and the range a prediction carries (:func:`cost_range`).
* **Throughput** (atom-steps per second, by MPI ranks) is this machine's own once any run has
  finished on it: every finished run records its measured rate (:func:`record_run`, the median
  of the last :data:`KEPT_RUNS` per rank count) in ``throughput.json`` of the cache folder
  (``COUETTE_DEM_CACHE`` or ``~/.cache/couette_dem``), as ``couette-dem bench speed-error``
  does (:func:`save_rates`). Until then the rates are another machine's defaults and a
  prediction is **uncalibrated** (:func:`load_rates` says so).
* **Memory** of the engine's processes from its atoms and neighbour pairs (:func:`memory`).
* **Disk** of a run's outputs (:func:`disk`): the trace, the restart files kept while it
  measures, particle and contact snapshots; :func:`check_disk` refuses a scene whose outputs
  would not fit, before any engine starts.
"""

from __future__ import annotations

import json
import shutil
import statistics
from pathlib import Path
from typing import TYPE_CHECKING

from couette_dem.common import jsonio, settings
from couette_dem.common.errors import ConfigError
from couette_dem.common.files import THROUGHPUT
from couette_dem.engine.decomposition import decomposition

if TYPE_CHECKING:
    from couette_dem.scene.plan import Plan

#: runs whose rates are kept per rank count (their median is the rate)
KEPT_RUNS = 9
#: the source of :func:`load_rates` before this machine has measured anything
UNCALIBRATED = "uncalibrated (defaults of another machine)"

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


def _read() -> dict:
    try:
        data = json.loads((cache_folder() / CALIBRATION_FILE).read_text())
        return data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        return {}


def load_rates() -> tuple[dict[int, float], str]:
    """({ranks: atom-steps/s}, source): the machine's calibration if there is one (source
    "calibrated (FILE)"), else the defaults (source :data:`UNCALIBRATED`)."""
    path = cache_folder() / CALIBRATION_FILE
    try:
        rates = {int(k): float(v) for k, v in _read()["rates"].items() if float(v) > 0}
        if rates:
            return rates, f"calibrated ({path})"
    except (ValueError, KeyError, TypeError, AttributeError):
        pass
    return dict(DEFAULT_RATES), UNCALIBRATED


def kept_runs() -> dict[int, list[float]]:
    """The rates of the runs the calibration keeps ({ranks: [atom-steps/s, ...]}, the last
    :data:`KEPT_RUNS` per rank count, oldest first); empty before any run has finished here."""
    found = _read().get("runs")
    out: dict[int, list[float]] = {}
    for key, values in found.items() if isinstance(found, dict) else []:
        try:
            rates = [float(v) for v in values if isinstance(v, int | float) and v > 0]
            if rates:
                out[int(key)] = rates
        except (TypeError, ValueError):
            continue
    return out


def record_run(ranks: int, rate: float, machine: dict | None = None) -> Path | None:
    """Keep a finished run's measured throughput (atom-steps/s on ``ranks`` ranks): the rate at
    that rank count becomes the median of the last :data:`KEPT_RUNS` recorded. Returns the file,
    or None when the cache cannot be written (a prediction is then simply not improved)."""
    if not rate or rate <= 0:
        return None
    data = _read()
    found = data.get("runs")
    runs: dict = found if isinstance(found, dict) else {}
    kept = [float(r) for r in runs.get(str(ranks), []) if isinstance(r, int | float)][-(KEPT_RUNS - 1) :]
    runs[str(ranks)] = [*kept, float(rate)]
    rates, source = load_rates()
    merged = {**(rates if source.startswith("calibrated") else {}), ranks: statistics.median(runs[str(ranks)])}
    body = {"rates": {str(k): v for k, v in sorted(merged.items())}, "runs": runs, "machine": machine}
    try:
        cache_folder().mkdir(parents=True, exist_ok=True)
        return jsonio.write_json(cache_folder() / CALIBRATION_FILE, body)
    except OSError:
        return None


def save_rates(rates: dict[int, float], machine: dict | None = None) -> Path:
    """Keep measured rates ({ranks: atom-steps/s}), merged with those already kept."""
    folder = cache_folder()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / CALIBRATION_FILE
    old, source = load_rates()
    merged = {**(old if source.startswith("calibrated") else {}), **{int(k): float(v) for k, v in rates.items()}}
    runs = _read().get("runs") or {}
    body = {"rates": {str(k): v for k, v in sorted(merged.items())}, "runs": runs, "machine": machine}
    return jsonio.write_json(path, body)


def nearest_measured(ranks: int, rates: dict[int, float]) -> int:
    """The measured rank count of ``rates`` nearest to ``ranks``."""
    return min(rates, key=lambda k: abs(k - ranks))


def rate_for(ranks: int, rates: dict[int, float]) -> float:
    """Atom-steps per second at ``ranks``: measured, else the nearest measured count scaled by
    0.9 per doubled rank (the 2-rank speed-up here is 1.8)."""
    if ranks in rates:
        return rates[ranks]
    nearest = nearest_measured(ranks, rates)
    return rates[nearest] * (0.9 * ranks / nearest if ranks > nearest else ranks / nearest / 0.9)


#: an uncalibrated prediction's range: the engine's throughput differs this much between
#: machines (the defaults, 1.14e7 atom-steps/s on 2 ranks, against 3.6e6 measured on a slower
#: 2-core machine: 3.2x)
UNCALIBRATED_FACTOR = 4.0
#: fewest kept runs whose spread gives a calibrated range (:func:`cost_range`)
MIN_RUNS_FOR_SPREAD = 3


def cost_range(ranks: int, rates: dict[int, float], source: str, runs: dict[int, list[float]] | None = None) -> dict:
    """The range of a cost predicted at ``ranks`` from ``rates`` (of ``source``): factors
    ``low`` and ``high`` (-) on the predicted wall time, with their ``basis`` (a sentence).

    A cost is atom-steps over the rate, and a calibrated rate is the median of the last
    :data:`~couette_dem.engine.resources.KEPT_RUNS` runs recorded on this machine at a rank
    count (``runs``, default :func:`~couette_dem.engine.resources.kept_runs`), so the range is
    the one those runs span: median over the fastest, median over the slowest, of the rank
    count the rate comes from (the nearest measured); with fewer than
    :data:`MIN_RUNS_FOR_SPREAD` runs there, every rank count's runs pooled, each over its own
    median. The runs' spread is the machine's (its load, the scenes' contacts), not the
    model's error alone, and a sweep that runs while the machine is busier than when the runs
    were kept falls outside it. Uncalibrated, or with fewer than :data:`MIN_RUNS_FOR_SPREAD`
    runs in all: :data:`UNCALIBRATED_FACTOR` either way."""
    wide = {"low": 1.0 / UNCALIBRATED_FACTOR, "high": UNCALIBRATED_FACTOR}
    if source == UNCALIBRATED:
        return {**wide, "basis": f"uncalibrated: a factor {UNCALIBRATED_FACTOR:g} either way"}
    runs = kept_runs() if runs is None else runs
    count = nearest_measured(ranks, rates)
    ratios = [r / rates[count] for r in runs.get(count, [])]
    where = f"the {len(ratios)} runs kept at {count} rank{'s' if count > 1 else ''}"
    if len(ratios) < MIN_RUNS_FOR_SPREAD:
        ratios = [r / statistics.median(rs) for rs in runs.values() for r in rs]
        where = f"the {len(ratios)} runs kept at every rank count, each over its median"
    if len(ratios) < MIN_RUNS_FOR_SPREAD:
        return {**wide, "basis": f"too few runs kept for a spread: a factor {UNCALIBRATED_FACTOR:g} either way"}
    low, high = 1.0 / max(ratios), 1.0 / min(ratios)
    return {"low": min(low, 1.0), "high": max(high, 1.0), "basis": f"the spread of {where} (of at most {KEPT_RUNS})"}


def predict(plan: Plan, rates: dict[int, float] | None = None, *, bed_ready: bool = False) -> dict:
    """Predicted wall times (s): ``bed`` (fill, settle, lay, pre-shear at their longest; 0 when
    ``bed_ready``: the bed is in the store or shipped with the package),
    ``measure`` (spin-up and measuring; a still base's expected grains cost nothing), ``total``,
    the same without the still base (``measure_unfrozen``, ``total_unfrozen``), the core-hours of
    ``total`` and ``total_unfrozen`` on the scene's ranks (``core_hours``,
    ``core_hours_unfrozen``), with the ``rate`` used and its ``source``; uncalibrated, also
    ``total_low`` and ``total_high`` (s), a factor :data:`UNCALIBRATED_FACTOR` either way."""
    source = "given"
    if rates is None:
        rates, source = load_rates()
    ranks = plan.scene.numerics.ranks
    rate = rate_for(ranks, rates)
    if ranks not in rates:
        # an extrapolated rate is of the measured split; the busiest rank, halo included, sets the pace
        rate *= decomposition(plan, nearest_measured(ranks, rates))["load"] / decomposition(plan)["load"]
    steps = plan.steps
    prepare = plan.has_grains and not bed_ready
    bed = plan.n_atoms * (steps["settle"] + steps["lay"] + steps["preshear"]) / rate if prepare else 0.0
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
        **(
            {"total_low": (bed + measure) / UNCALIBRATED_FACTOR, "total_high": (bed + measure) * UNCALIBRATED_FACTOR}
            if source == UNCALIBRATED
            else {}
        ),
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


#: bytes written per item, measured on the demo's run folder (7,457 atoms): a particle snapshot
#: 100 B per atom (15.67 MB for 21 snapshots), a restart file 377 B per atom (2.81 MB), a trace
#: row 100 B in trace.txt and 61 B in trace.h5 (2,000 rows: 200.6 kB, 121.0 kB); a contact
#: snapshot 306 B per pair (tests/data/contacts: 553.6 kB for 1,809 pairs in 3 snapshots)
BYTES_PER_PARTICLE = 100.0
BYTES_PER_RESTART_ATOM = 377.0
BYTES_PER_TRACE_ROW = 100.0 + 61.0
BYTES_PER_CONTACT = 306.0
#: a prediction of the disk is honest to about this factor (the snapshots' number widths vary)
DISK_MARGIN = 1.3


def disk(plan: Plan) -> dict:
    """Predicted disk of a run's outputs (bytes): ``trace`` (trace.txt and trace.h5), ``restarts``
    (those written while measuring, all kept until the run ends, then the newest only),
    ``particles`` and ``contacts`` (snapshot dumps, grain and wall contacts, and contacts.h5 if
    the contacts are analysed, counted once more), ``peak`` (their sum while the run measures)
    and ``final`` (what the folder keeps once the run ends: the newest restart only)."""
    steps = plan.steps["measure"]
    restarts = steps // plan.restart_every + 1 if plan.restart_every else 0
    particles = (steps // plan.particles_every + 1) * plan.n_atoms if plan.particles_every else 0
    snapshots = steps // plan.contacts_every + 1 if plan.contacts_every else 0
    walls = 1.3 if plan.scene.cell.walls == "mesh" else 1.0
    out = {
        "trace": plan.n_samples * BYTES_PER_TRACE_ROW,
        "restarts": restarts * plan.n_atoms * BYTES_PER_RESTART_ATOM,
        "particles": particles * BYTES_PER_PARTICLE,
        "contacts": 2.0 * walls * snapshots * memory(plan)["pairs"] * BYTES_PER_CONTACT,
    }
    out["peak"] = sum(out.values())
    out["final"] = out["peak"] - out["restarts"] + (out["restarts"] / restarts if restarts else 0.0)
    return out


def check_disk(plan: Plan, folder: str | Path) -> dict:
    """Refuse, naming the keys to change, a run whose outputs (:func:`disk`, with a margin of
    :data:`DISK_MARGIN`) would not fit on the free disk under ``folder``; returns the prediction
    with ``free`` (bytes)."""
    need = disk(plan)
    where = Path(folder).resolve()
    while not where.exists():
        where = where.parent
    free = shutil.disk_usage(where).free
    need["free"] = float(free)
    if need["peak"] * DISK_MARGIN > free:
        biggest = max(("trace", "restarts", "particles", "contacts"), key=lambda k: need[k])
        keys = {
            "trace": "run.measure_time or run.sample_rate",
            "restarts": "run.restart_interval or run.measure_time",
            "particles": "output.particles_every (or 0 for none)",
            "contacts": "output.contacts_every (or 0 for none)",
        }
        raise ConfigError(
            "outputs",
            f"{need['peak'] / 1e9:.3g} GB predicted ({biggest}: {need[biggest] / 1e9:.3g} GB)",
            f"at most the {free / 1e9:.3g} GB free under {where}: change {keys[biggest]}",
        )
    return need
