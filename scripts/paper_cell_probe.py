"""A measured short run of the paper's cell: its real throughput and memory, and from them the
cost of one Fig. 2 point at paper scale.

Runs ``scripts/paper_cell.toml`` shortened to a probe (a 0.15 s settle, a 0.05 s landing, no
pre-shear, 0.02 s measured; the still base of the scene kept) on ``--np`` ranks, or reads a
probe already run (``--run-dir``), and reports the grains and atoms, the frozen base the engine
made, the measuring run's wall time and atom-steps per second (all atoms counted, frozen ones
included, as the cost model counts them), the peak resident memory of one rank against
``check``'s model, and the core-hours of the full scene (one Fig. 2 point: its spin-up and its
shape decision's measuring time) at the measured rate per core, i.e. with perfect scaling from
the probe's ranks: a lower bound for a cluster, whose efficiency at tens of thousands of atoms
per core the probe does not measure.

The probe's bed is short of the prepared beds of real runs (no pre-shear, a short settle): it
is packed, so its contacts are those of a bed, but it is not a steady sheared one.

    python3 scripts/paper_cell_probe.py [--np 2] [--out DIR] [--beds DIR] [--run-dir DIR]
                                        [--result docs/data/bench/paper_cell.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from couette_dem.bench.record import stamp, write_result
from couette_dem.cli.args import add_result
from couette_dem.engine.resources import memory
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan

SCENE = Path(__file__).with_name("paper_cell.toml")

#: the probe's schedule (s) and its preparation: packed, not pre-sheared
PROBE = {"settle_time": 0.15, "lay_time": 0.05, "spinup_time": 0.0, "measure_time": 0.02}


def probe_scene(ranks: int) -> dict:
    """The paper's cell as a probe on ``ranks`` ranks (a scene dict)."""
    data, _ = config.read_scene_file(SCENE)
    data["run"].update(PROBE)
    data["prepare"] = {"preshear_time": 0.0}
    data["numerics"]["ranks"] = ranks
    return data


def summarise(run_dir: Path) -> dict:
    """The probe's figures from its run folder, and the full scene's cost at its measured rate."""
    prov = json.loads((run_dir / "provenance.json").read_text())
    measuring = prov["invocations"][-1]
    ranks = int(prov["ranks"])
    rate = measuring["atom_steps"] / measuring["wall_time_s"]
    probe = make_plan(config.scene_from_dict(config.parse_toml((run_dir / "scene.toml").read_text())))
    full = make_plan(config.load_scene(SCENE))
    atom_steps = full.n_atoms * full.measure_run_steps
    stages = prov.get("stages") or {}
    return {
        "probe_started": prov.get("started"),
        "ranks": ranks,
        "n_grains": probe.n_grains,
        "n_atoms": probe.n_atoms,
        "frozen_base": prov.get("frozen_base"),
        "measure_steps": probe.measure_run_steps,
        "measure_wall_time_s": measuring["wall_time_s"],
        "atom_steps_per_s": rate,
        "atom_steps_per_s_per_core": rate / ranks,
        "peak_rss_mb_per_rank": measuring.get("peak_rss_mb"),
        "predicted_memory_per_rank_mb": memory(probe)["per_rank"],
        "bed": {
            "settled": (stages.get("settle") or {}).get("settled"),
            "rms_speed": (stages.get("settle") or {}).get("rms_speed"),
            "plate_landed": (stages.get("lay") or {}).get("landed"),
            "prepare_wall_time_s": (stages.get("settle") or {}).get("wall_time_s"),
        },
        "full_scene": {
            "scene": "scripts/paper_cell.toml",
            "ranks": full.scene.numerics.ranks,
            "measure_run_steps": full.measure_run_steps,
            "simulated_s": full.scene.run.spinup_time + full.scene.run.measure_time,
            "atom_steps": atom_steps,
            "core_hours_at_measured_rate": atom_steps / (rate / ranks) / 3600.0,
            "wall_hours_on_its_ranks_if_perfect": atom_steps / (rate / ranks * full.scene.numerics.ranks) / 3600.0,
        },
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--np", type=int, default=2, help="MPI ranks of the probe")
    p.add_argument("--out", default="paper_cell_probe", help="the probe's run folder")
    p.add_argument("--beds", default=None, help="bed store (default the machine's)")
    p.add_argument("--run-dir", default=None, help="summarise this probe run folder instead of running one")
    add_result(p, "docs/data/bench/paper_cell.json")
    args = p.parse_args()
    started = stamp(engine=True)
    run_dir = Path(args.run_dir or args.out)
    if args.run_dir is None:
        from couette_dem.runs.run import run_scene

        data = probe_scene(args.np)
        run_scene(config.scene_from_dict(data), run_dir, scene_text=config.dumps_toml(data), force=True, beds=args.beds)
    result = write_result(summarise(run_dir), args.result, started)
    print(json.dumps(result, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
