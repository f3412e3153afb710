"""What the deck's optional outputs and diagnostics cost: the same scene and bed run with every
one on (particle and contact snapshots, the stability monitor every 10 steps), with the default
monitor alone, and with none, their wall times compared and their traces checked equal (part of
``couette-dem bench speed-error``, :mod:`couette_dem.bench.speed_error`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from couette_dem.runs.folder import RunFolder
from couette_dem.scene import config
from couette_dem.scene.library import with_overrides
from couette_dem.scene.plan import make_plan


def deck_speedup(
    base: dict,
    folder: str | Path,
    *,
    repeats: int = 2,
    beds: str | Path | None = None,
    say: Callable[[str], None] = print,
) -> dict:
    """Wall time of the deck with every optional output and diagnostic on (particle and contact
    snapshots every 10 samples, the stability monitor every 10 steps) over the deck with none,
    same scene and bed, run alternately ``repeats`` times each (medians), and the traces compared.

    Returns
    -------
    dict
        ``deck_speedup`` (median wall all-on / median wall lean), ``wall_lean``, ``wall_full``
        (lists, s), ``monitor_cost`` (median wall with the default monitor / lean, minus 1),
        ``trace_max_difference`` (largest |deflection| difference between the decks, rad:
        outputs must not change the dynamics) and ``trace_amplitude`` (rad).
    """
    from couette_dem.runs.run import run_scene

    folder = Path(folder)
    sample = 1.0 / float(base.get("run", {}).get("sample_rate", 1000.0))
    variants = {
        "lean": with_overrides(base, numerics__monitor_interval=0.0),
        "monitor": with_overrides(base, numerics__monitor_interval=0.01),
        "full": with_overrides(base, output__particles_every=10 * sample, output__contacts_every=10 * sample),
    }
    scene = config.scene_from_dict(variants["full"])
    variants["full"]["numerics"]["monitor_interval"] = 10 * make_plan(scene).timestep
    walls: dict[str, list[float]] = {k: [] for k in variants}
    traces = {}
    for r in range(repeats):
        for name, scene_dict in variants.items():
            say(f"deck {name}, round {r + 1}/{repeats}")
            out = folder / f"deck_{name}"
            outcome = run_scene(
                config.scene_from_dict(scene_dict),
                out,
                scene_text=config.dumps_toml(scene_dict),
                force=True,
                progress=False,
                plot=False,
                beds=beds,
            )
            walls[name].append(outcome.wall_time)
            traces[name] = RunFolder(out).trace()["deflection"]
    med = {k: float(np.median(v)) for k, v in walls.items()}
    diff = max(float(np.max(np.abs(traces[k] - traces["lean"]))) for k in ("monitor", "full"))
    return {
        "deck_speedup": med["full"] / med["lean"],
        "monitor_cost": med["monitor"] / med["lean"] - 1.0,
        "wall_lean": walls["lean"],
        "wall_monitor": walls["monitor"],
        "wall_full": walls["full"],
        "trace_max_difference": diff,
        "trace_amplitude": float(np.max(np.abs(traces["lean"]))),
    }
