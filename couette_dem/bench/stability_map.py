"""The stability map of ``couette-dem bench stability``: time step against grain stiffness.

For each Young's modulus, the tiny bed of the engine tests is poured, settled and laid under its
plate (the most violent stage: grains fall a few diameters and the plate lands on them) at
time steps of increasing fraction of the Rayleigh time, up to the first that blows up. The run
is watched every few steps (:mod:`couette_dem.scene.stability`); a point is *stable* when the bed
settles with every grain, overlaps within ``numerics.max_overlap`` and no kinetic energy from
nowhere. The map reports, per modulus, the largest stable fraction and the smallest unstable
one, and the largest overlap seen in each stable run (in grain diameters: it grows as the step
nears the limit, long before a blow-up).
"""

from __future__ import annotations

import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from couette_dem.beds.prepare import ensure_bed
from couette_dem.bench.record import stamp
from couette_dem.bench.speed_error import QUICK_REFERENCE
from couette_dem.common.errors import EngineError, UnstableRunError
from couette_dem.scene import config, time_steps
from couette_dem.scene.library import with_overrides
from couette_dem.scene.plan import make_plan

#: Moduli (Pa) and time-step fractions of the full map; the quick one takes every other fraction.
MODULI = (3e6, 1e7, 1e8, 1e9)
FRACTIONS = (0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.7, 2.0)

#: Steps between the monitor's checks in the map's runs.
MONITOR_STEPS = 5


def point_scene(modulus: float, fraction: float, base: dict | None = None) -> dict:
    """The scene dict of one point: ``base`` (default the tiny bed) at this stiffness and step
    (20 steps per trace sample, so that the rounding to whole steps is small), settling for at most
    0.1 s and laying for 0.1 s, watched every :data:`MONITOR_STEPS` steps."""
    base = base if base is not None else QUICK_REFERENCE
    scene = config.scene_from_dict(with_overrides(base, grains__youngs_modulus=modulus, numerics__soft_particles=True))
    dt = fraction * time_steps.rayleigh_time(scene.grains)
    return with_overrides(
        base,
        grains__youngs_modulus=modulus,
        numerics__soft_particles=modulus < 5e6,
        numerics__timestep_fraction=fraction,
        numerics__allow_unmeasured_timestep=True,
        numerics__monitor_interval=MONITOR_STEPS * dt,
        run__settle_time=0.1,
        run__lay_time=0.1,
        run__sample_rate=1.0 / (20 * dt),
        prepare__preshear_time=0.0,
    )


def run_point(modulus: float, fraction: float, store: Path, base: dict | None = None) -> dict:
    """One point of the map: ``stable``, ``reason`` (None when stable), ``fraction`` (the step
    actually run, in Rayleigh times), ``max_overlap_d`` (largest overlap seen, in diameters),
    ``max_rms_speed`` (m/s) and ``wall_time`` (s)."""
    scene = config.scene_from_dict(point_scene(modulus, fraction, base))
    plan = make_plan(scene)
    start = time.monotonic()
    out: dict[str, Any] = {
        "youngs_modulus": modulus,
        "fraction_asked": fraction,
        "fraction": plan.timestep / plan.rayleigh_time,
        "timestep": plan.timestep,
    }
    try:
        with warnings.catch_warnings():  # a short pour is still moving: that is not the question here
            warnings.simplefilter("ignore", UserWarning)
            bed = ensure_bed(plan, store=store, progress=False)
    except UnstableRunError as err:
        out.update(stable=False, reason=err.reason)
    except EngineError as err:  # the engine's own stop: a grain left the box
        out.update(stable=False, reason=f"engine: {err.engine_message}")
    else:
        monitor = bed.report["settle"].get("monitor", {})
        out.update(
            stable=True,
            reason=None,
            max_overlap_d=monitor.get("max_overlap", 0.0) / scene.grains.diameter,
            max_rms_speed=monitor.get("max_rms_speed"),
        )
    out["wall_time"] = time.monotonic() - start
    return out


def stability_map(
    *,
    quick: bool = True,
    moduli=MODULI,
    fractions=None,
    store: str | Path | None = None,
    say: Callable[[str], None] = print,
) -> dict:
    """The map (see the module's doc).

    Returns
    -------
    dict
        ``points`` (every :func:`run_point`), ``limits`` ({modulus: {``largest_stable``,
        ``smallest_unstable``}}, in Rayleigh times), ``stable_everywhere`` (the largest fraction
        stable at every modulus), ``quick`` and the stamp
        (:func:`couette_dem.bench.record.stamp`: ``machine``, ``date``, ``command``, ``version``).
    """
    fractions = fractions if fractions is not None else (FRACTIONS[::2] if quick else FRACTIONS)
    started = stamp(engine=True)  # the load average before the runs
    points, limits = [], {}
    with tempfile.TemporaryDirectory(prefix="couette_stability_") as tmp:
        store = Path(store) if store is not None else Path(tmp)
        for modulus in moduli:
            largest, smallest_bad = None, None
            for fraction in sorted(fractions):
                p = run_point(modulus, fraction, store)
                points.append(p)
                say(
                    f"E = {modulus:.3g} Pa, {p['fraction']:.3g} Rayleigh times: "
                    + ("stable" if p["stable"] else f"unstable ({p['reason']})")
                    + f", {p['wall_time']:.1f} s"
                )
                if not p["stable"]:
                    smallest_bad = p["fraction"]
                    break
                largest = p["fraction"]
            limits[f"{modulus:g}"] = {"largest_stable": largest, "smallest_unstable": smallest_bad}
    stable = [v["largest_stable"] for v in limits.values()]
    known = [v for v in stable if v is not None]
    return {
        "points": points,
        "limits": limits,
        "stable_everywhere": min(known) if known and len(known) == len(stable) else None,
        "quick": quick,
        **started,
    }


def format_map(res: dict) -> str:
    """The map as text: one row per modulus, one column per fraction (S stable with its largest
    overlap in % of d, U unstable, . not run)."""
    fractions = sorted({round(p["fraction_asked"], 6) for p in res["points"]})
    rows = [
        f"{'E (Pa)':>10} "
        + "".join(f"{f:>9.2f}" for f in fractions)
        + "   largest stable / first unstable (Rayleigh times)"
    ]
    for key, lim in res["limits"].items():
        cells = []
        for f in fractions:
            p = next(
                (q for q in res["points"] if f"{q['youngs_modulus']:g}" == key and round(q["fraction_asked"], 6) == f),
                None,
            )
            cells.append(
                "        ." if p is None else (f"  S {100 * p['max_overlap_d']:4.1f}%" if p["stable"] else "        U")
            )
        ls, su = lim["largest_stable"], lim["smallest_unstable"]
        rows.append(
            f"{float(key):>10.3g} " + "".join(cells) + f"   {ls if ls is None else round(ls, 3)} / "
            f"{su if su is None else round(su, 3)}"
        )
    return "\n".join(rows)


def stability_report(*, quick: bool = True, plot: str | Path | None = None, say: Callable[[str], None] = print) -> dict:
    """What ``couette-dem bench stability`` gives: :func:`stability_map`, drawn to ``plot`` when asked."""
    res = stability_map(quick=quick, say=say)
    if plot:
        from couette_dem.presentation.bench_figures import plot_stability_map

        plot_stability_map(res, plot)
    return res


def format_report(res: dict) -> str:
    """:func:`format_map` and the largest step (Rayleigh times) stable at every modulus."""
    return format_map(res) + f"\nstable at every modulus up to {res['stable_everywhere']} Rayleigh times"
