"""Figures of the engine benchmarks: the speed-error Pareto plot and the stability map (PNG)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from couette_dem.presentation.plotting import NOTE_SIZE, new_figure, serialised


@serialised
def plot_speed_error(res: dict, path: str | Path) -> Path:
    """Wall time of each run (over the reference's) against its error in units of the
    reference's seed-to-seed noise; the runs no other beats on both (the Pareto front) joined."""
    fig, ax = new_figure((7.5, 5.0))
    points = [
        (v["cost_ratio"], v["error_in_noise"], f"{v['knob']} {v['value']:g}")
        for v in res["variants"]
        if v["error_in_noise"] is not None
    ]
    points += [
        (p["cost_ratio"], p["error_in_noise"], f"preset {name}")
        for name, p in res.get("presets", {}).items()
        if p["error_in_noise"] is not None
    ]
    knobs = sorted({v["knob"] for v in res["variants"]})
    colours = {knob: f"C{k % 10}" for k, knob in enumerate(knobs)}
    for k, v in enumerate(v for v in res["variants"] if v["error_in_noise"] is not None):
        ax.scatter(v["error_in_noise"], v["cost_ratio"], color=colours[v["knob"]], s=40, zorder=3)
        # labels alternate above and below their points, so that neighbours do not overprint
        ax.annotate(
            f"{v['knob']} {v['value']:g}",
            (v["error_in_noise"], v["cost_ratio"]),
            fontsize=NOTE_SIZE,
            xytext=(4, 4 if k % 2 == 0 else -10),
            textcoords="offset points",
        )
    for name, p in res.get("presets", {}).items():
        if p["error_in_noise"] is not None:
            ax.scatter(p["error_in_noise"], p["cost_ratio"], marker="*", s=140, color="k", zorder=4)
            ax.annotate(
                f"preset {name}",
                (p["error_in_noise"], p["cost_ratio"]),
                fontsize=NOTE_SIZE,
                xytext=(5, -9),
                textcoords="offset points",
            )
    ax.scatter([0.0], [1.0], marker="s", color="k", s=50, zorder=4)
    ax.annotate("reference", (0.0, 1.0), fontsize=NOTE_SIZE, xytext=(5, 3), textcoords="offset points")
    front = sorted(points + [(1.0, 0.0, "reference")], key=lambda p: (p[1], p[0]))
    best, line = np.inf, []
    for cost, err, _ in front:
        if cost < best:
            best = cost
            line.append((err, cost))
    if len(line) > 1:
        ax.plot(*zip(*line), color="0.5", lw=1, ls="--", label="Pareto front", zorder=2)
        ax.legend()
    ax.axvspan(0, 2, color="0.92", zorder=0)
    ax.text(
        0.05,
        0.02,
        "within 2x the seed-to-seed noise",
        transform=ax.get_xaxis_transform(),
        fontsize=NOTE_SIZE,
        color="0.4",
    )
    ax.set_yscale("log")
    ax.set_xlabel("largest error of the torque statistics / reference's seed noise (-)")
    ax.set_ylabel("wall time of the measuring run / reference's (-)")
    m = res.get("machine", {})
    ax.set_title(f"Run time against error ({'quick' if res.get('quick') else 'full'}; {m.get('cpu_count')} cores)")
    fig.savefig(path)
    return Path(path)


@serialised
def plot_stability_map(res: dict, path: str | Path) -> Path:
    """Each run of the map: time step (Rayleigh times) against Young's modulus, stable runs
    coloured by their largest overlap (% of d), unstable ones as crosses."""
    fig, ax = new_figure((6.5, 4.5))
    stable = [p for p in res["points"] if p["stable"]]
    bad = [p for p in res["points"] if not p["stable"]]
    if stable:
        sc = ax.scatter(
            [p["youngs_modulus"] for p in stable],
            [p["fraction"] for p in stable],
            c=[100 * p["max_overlap_d"] for p in stable],
            cmap="viridis",
            s=70,
            zorder=3,
        )
        fig.colorbar(sc, ax=ax, label="largest overlap (% of d)")
    if bad:
        ax.scatter(
            [p["youngs_modulus"] for p in bad],
            [p["fraction"] for p in bad],
            marker="x",
            color="r",
            s=70,
            label="blew up",
            zorder=3,
        )
        ax.legend()
    if res.get("stable_everywhere"):
        ax.axhline(res["stable_everywhere"], color="0.5", ls="--", lw=1)
    ax.set_xscale("log")
    ax.set_xlabel("Young's modulus (Pa)")
    ax.set_ylabel("time step / Rayleigh time (-)")
    ax.set_title("Stability of the pour and the plate's landing")
    fig.savefig(path)
    return Path(path)
