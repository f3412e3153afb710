"""A measured short run of the paper's cell: its real throughput and memory, and from them the
cost of one Fig. 2 point at paper scale (``scripts/paper_cell_probe.py``).

The paper's cell (``scripts/paper_cell.toml``) shortened to a probe (:data:`PROBE`: a 0.15 s
settle, a 0.05 s landing, no pre-shear, 0.02 s measured; the still base of the scene kept) runs
on some ranks, or a probe already run is read, and :func:`summarise` reports the grains and
atoms, the frozen base the engine made, the measuring run's wall time and atom-steps per second
(all atoms counted, frozen ones included, as the cost model counts them), the peak resident
memory of one rank against ``check``'s model, and the core-hours of the full scene (one Fig. 2
point: its spin-up and its shape decision's measuring time) at the measured rate per core, i.e.
with perfect scaling from the probe's ranks: a lower bound for a cluster, whose efficiency at
tens of thousands of atoms per core the probe does not measure.

With two or more probes, :func:`combine` also gives each probe's rate (``probes``), the
measured parallel efficiency of the largest against the smallest, and the cluster's prediction
(:func:`cluster`): for 2 to 256 ranks, the grid the deck asks for, its imbalance, halo and load
(:mod:`couette_dem.engine.decomposition`), and the core-hours and wall hours of the full scene
at the largest probe's rate per core over the load's growth from the probe's ranks. The engine
is said to stop scaling at the first count whose efficiency so predicted falls below one half.

The probe's bed is short of the prepared beds of real runs (no pre-shear, a short settle): it
is packed, so its contacts are those of a bed, but it is not a steady sheared one.
"""

from __future__ import annotations

import math
from pathlib import Path

from couette_dem.engine.decomposition import decomposition
from couette_dem.engine.resources import memory
from couette_dem.runs.folder import RunFolder
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan

#: the probe's schedule (s) and its preparation: packed, not pre-sheared
PROBE = {"settle_time": 0.15, "lay_time": 0.05, "spinup_time": 0.0, "measure_time": 0.02}
#: rank counts of the cluster prediction
CLUSTER_RANKS = (2, 4, 8, 16, 32, 64, 128, 256)
#: the efficiency below which the engine is said to stop scaling
SCALING_FLOOR = 0.5
#: the figures of each probe kept side by side
PROBE_KEYS = (
    "ranks",
    "probe_started",
    "measure_wall_time_s",
    "atom_steps_per_s",
    "atom_steps_per_s_per_core",
    "peak_rss_mb_per_rank",
    "predicted_memory_per_rank_mb",
)


def probe_scene(scene: str | Path, ranks: int) -> dict:
    """The scene file ``scene`` (the paper's cell) as a probe on ``ranks`` ranks (a scene dict)."""
    data, _ = config.read_scene_file(scene)
    data["run"].update(PROBE)
    data["prepare"] = {"preshear_time": 0.0}
    data["numerics"]["ranks"] = ranks
    return data


def run_probes(scene: str | Path, ranks: list[int], out: str | Path, beds: str | None = None) -> list[Path]:
    """Run the probe of ``scene`` on each count of ``ranks``, one after the other (each has the
    machine to itself), into ``out/npN``; their run folders."""
    from couette_dem.runs.run import run_scene

    run_dirs = []
    for n in ranks:
        run_dir = Path(out) / f"np{n}"
        data = probe_scene(scene, n)
        run_scene(config.scene_from_dict(data), run_dir, scene_text=config.dumps_toml(data), force=True, beds=beds)
        run_dirs.append(run_dir)
    return run_dirs


def summarise(run_dir: str | Path, scene: str | Path, label: str) -> dict:
    """The probe's figures from its run folder, and the full scene's cost at its measured rate
    (rates atom-steps/s, times s, memory MB; ``full_scene.scene`` is ``label``)."""
    record = RunFolder(run_dir).record()
    measuring = record.invocations[-1]
    ranks = record.ranks
    rate = (measuring.atom_steps or 0) / (measuring.wall_time_s or math.nan)
    probe = make_plan(record.scene)
    full = make_plan(config.load_scene(scene))
    atom_steps = full.n_atoms * full.measure_run_steps
    bed = record.provenance.preparation
    return {
        "probe_started": record.provenance.started,
        "ranks": ranks,
        "n_grains": probe.n_grains,
        "n_atoms": probe.n_atoms,
        "frozen_base": record.provenance.frozen_base,
        "measure_steps": probe.measure_run_steps,
        "measure_wall_time_s": measuring.wall_time_s,
        "atom_steps_per_s": rate,
        "atom_steps_per_s_per_core": rate / ranks,
        "peak_rss_mb_per_rank": measuring.peak_rss_mb,
        "predicted_memory_per_rank_mb": memory(probe)["per_rank"],
        "bed": {
            "settled": bed.settled,
            "rms_speed": bed.rms_speed,
            "plate_landed": bed.plate_landed,
            "prepare_wall_time_s": bed.settle_wall_time_s,
        },
        "full_scene": {
            "scene": label,
            "ranks": full.scene.numerics.ranks,
            "measure_run_steps": full.measure_run_steps,
            "simulated_s": full.scene.run.spinup_time + full.scene.run.measure_time,
            "atom_steps": atom_steps,
            "core_hours_at_measured_rate": atom_steps / (rate / ranks) / 3600.0,
            "wall_hours_on_its_ranks_if_perfect": atom_steps / (rate / ranks * full.scene.numerics.ranks) / 3600.0,
        },
    }


def cluster(main: dict, scene: str | Path) -> dict:
    """The full scene file ``scene`` on 2 to 256 ranks, from the probe ``main``
    (:func:`summarise`): each count's grid, imbalance, halo and load, its efficiency against the
    probe's ranks (the load's growth) and its core-hours and wall hours; and
    ``stops_scaling_at``, the first count of efficiency below :data:`SCALING_FLOOR`."""
    data, _ = config.read_scene_file(scene)
    full = main["full_scene"]
    per_core = main["atom_steps_per_s_per_core"]
    data["numerics"]["ranks"] = main["ranks"]
    probe_load = decomposition(make_plan(config.scene_from_dict(data)))["load"]
    rows = []
    for ranks in CLUSTER_RANKS:
        data["numerics"]["ranks"] = ranks
        split = decomposition(make_plan(config.scene_from_dict(data)))
        efficiency = probe_load / split["load"]
        core_hours = full["atom_steps"] / (per_core * efficiency) / 3600.0
        rows.append(
            {
                "ranks": ranks,
                "grid": "x".join(str(n) for n in split["grid"]),
                "engine_grid": "x".join(str(n) for n in split["engine_grid"]),
                "imbalance": split["imbalance"],
                "halo": split["halo"],
                "load": split["load"],
                "atoms_per_rank": split["atoms_per_rank"],
                "efficiency": efficiency,
                "core_hours": core_hours,
                "wall_hours": core_hours / ranks,
            }
        )
    below = [r["ranks"] for r in rows if r["efficiency"] < SCALING_FLOOR]
    return {"rows": rows, "stops_scaling_at": below[0] if below else None, "floor": SCALING_FLOOR}


def combine(probes: list[dict], scene: str | Path) -> dict:
    """The largest probe's figures, with every probe's rate and memory (``probes``), the
    measured efficiency of the largest against the smallest and the cluster's prediction of the
    scene file ``scene``."""
    probes = sorted(probes, key=lambda r: r["ranks"])
    main = dict(probes[-1])
    if len(probes) > 1:
        lo, hi = probes[0], probes[-1]
        main["probes"] = [{k: r[k] for k in PROBE_KEYS} for r in probes]
        main["measured_efficiency"] = {
            "ranks": [lo["ranks"], hi["ranks"]],
            "value": hi["atom_steps_per_s_per_core"] / lo["atom_steps_per_s_per_core"],
        }
    main["cluster"] = cluster(main, scene)
    return main
