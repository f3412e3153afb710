"""The report's fiber-bundle panel (``couette-dem report --fbm SPEC``): the analogue of Dalton et
al.'s Fig. 3 for the threshold families asked for, drawn on a :class:`matplotlib.figure.Figure`
(no pyplot), and its numbers as table rows.

Top: the bundle strengths S/N (per fiber, in units of the thresholds' scale) as histograms
with the fitted shifted log-normal (solid) and Gaussian (dashed). Bottom: the loads of the
fibers intact just before the final rupture, over their bundle's mean load, on semi-log axes,
with the exponential fitted to the loads above the mean (the tail's rate). Both from
:func:`couette_dem.fbm.summarize` of :func:`couette_dem.fbm.run_bundles` runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from couette_dem.presentation.text import fmt

__all__ = ["fbm_figure", "fbm_rows", "fbm_table", "plot_fbm"]


def fbm_figure(runs: Sequence[tuple[Any, dict]], *, title: str = "") -> Figure:
    """The two panels for ``runs``, pairs of (:class:`couette_dem.fbm.run.FBMResult`, its
    :func:`couette_dem.fbm.summarize`)."""
    from scipy import stats

    fig = Figure(figsize=(5.0, 6.8), layout="constrained")
    ax_s, ax_l = fig.subplots(2, 1)
    for i, (res, summ) in enumerate(runs):
        color = f"C{i % 10}"
        s = res.strength
        label = res.thresholds
        ax_s.hist(s, bins=60, density=True, histtype="step", color=color, label=label)
        ln, ga = summ.get("lognormal"), summ.get("gaussian")
        grid = np.linspace(float(s.min()), float(s.max()), 400)
        if ln:
            dist = stats.lognorm(ln["sigma"], loc=ln["f0"], scale=ln["fbar"] - ln["f0"])
            ax_s.plot(grid, dist.pdf(grid), color=color, lw=1.3)
        if ga:
            ax_s.plot(grid, stats.norm(ga["mean"], ga["std"]).pdf(grid), color=color, lw=1.0, ls="--")
        loads = res.loads[np.isfinite(res.loads)]
        if loads.size:
            edges = np.linspace(0.0, float(np.quantile(loads, 0.9999)), 60)
            h, e = np.histogram(loads, bins=edges)
            density = h / (loads.size * np.diff(e))
            mid = 0.5 * (e[1:] + e[:-1])
            ax_l.semilogy(mid[h > 0], density[h > 0], "o", ms=3, color=color, label=label)
            tail = summ.get("load_tail")
            if tail:
                # P(x) = (tail fraction) * rate * exp(-rate (x - 1)) above the mean
                share = tail["n"] / loads.size
                x = np.linspace(1.0, float(e[-1]), 100)
                ax_l.semilogy(x, share * tail["rate"] * np.exp(-tail["rate"] * (x - 1.0)), "-", color=color, lw=1.1)
    n_fibers = runs[0][0].n_fibers if runs else 0
    ax_s.set_xlabel("bundle strength S/N (threshold scale)")
    ax_s.set_ylabel("probability density")
    ax_s.set_title(f"RFBM, N = {n_fibers}: log-normal (solid), Gaussian (dashed)", fontsize=9)
    ax_s.legend(fontsize=7, loc="upper right", frameon=False)
    ax_l.set_xlabel("fiber load before final rupture / bundle mean")
    ax_l.set_ylabel("probability density")
    ax_l.set_title("loads before failure, exponential fit above the mean", fontsize=9)
    ax_l.legend(fontsize=7, loc="upper right", frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_fbm(runs: Sequence[tuple[Any, dict]], png: str | Path, *, title: str = "", dpi: int = 100) -> Path:
    """:func:`fbm_figure` written to ``png``; returns the path."""
    fig = fbm_figure(runs, title=title)
    fig.savefig(png, dpi=dpi)
    return Path(png)


def fbm_rows(summary: dict) -> list[tuple[str, str]]:
    """Key-value rows of one family's :func:`couette_dem.fbm.summarize`: the strengths, the two
    fits, the shape verdict with its statistic and samples, and the load tail's fits."""
    st = summary["strength"]
    rows = [
        ("bundles M", fmt(summary["bundles"])),
        ("fibers N", fmt(summary["fibers"])),
        ("S/N mean", fmt(st["mean"])),
        ("S/N std", fmt(st["std"])),
        ("S/N skewness", fmt(st["skewness"])),
    ]
    ln, ga, ev = summary.get("lognormal"), summary.get("gaussian"), summary.get("evidence")
    if ln and ga and ev:
        rows += [
            ("log-normal sigma", fmt(ln["sigma"])),
            ("log-normal f0", fmt(ln["f0"])),
            ("log-normal fbar", fmt(ln["fbar"])),
            ("log-normal KS p", fmt(ln["ks_pvalue"])),
            ("Gaussian mean", fmt(ga["mean"])),
            ("Gaussian std", fmt(ga["std"])),
            ("Gaussian KS p", fmt(ga["ks_pvalue"])),
            ("shape verdict", str(summary["preferred"])),
            ("likelihood ratio D", fmt(ev["statistic"])),
            ("D threshold (log-normal above)", fmt(ev["threshold"])),
            ("independent samples (bundles)", fmt(st["n"])),
            ("effective samples of the decision", fmt(ev["decision_effective_sample_size"])),
            ("samples for 90 % power", fmt(ev.get("power_effective_samples"))),
        ]
    else:
        rows.append(("fits", "none: the strengths have no spread or are too few"))
    tail = summary.get("load_tail")
    if tail:
        rows += [
            ("loads in the tail (above the mean)", fmt(tail["n"])),
            ("exponential rate (1/mean)", fmt(tail["rate"])),
            ("exponential rate stderr", fmt(tail["rate_stderr"])),
            ("exponential KS p", fmt(tail["ks_pvalue"])),
            ("stretched exponential beta", f"{fmt(tail['beta'])} +- {fmt(tail['beta_stderr'])}"),
        ]
    else:
        rows.append(("load tail", "none (equal sharing or fewer than 10 loads above the mean)"))
    rows.append(("final cascade (mean fibers)", fmt((summary.get("bursts") or {}).get("final_mean"))))
    rows.append(("run time (s)", fmt(summary["elapsed_s"])))
    return rows


def fbm_table(summaries: Sequence[dict]) -> tuple[list[str], list[list[str]]]:
    """(headers, rows) of several families' :func:`fbm_rows` side by side: one column per
    family, one row per quantity ("-" where a family lacks it)."""
    per = [dict(fbm_rows(s)) for s in summaries]
    labels: list[str] = []
    for rows in per:
        labels += [label for label in rows if label not in labels]
    # the SPECs may break after their ':' and ',' (zero-width spaces): the table stays narrow
    headers = ["", *(str(s["thresholds"]).replace(":", ":\u200b").replace(",", ",\u200b") for s in summaries)]
    return headers, [[label, *(rows.get(label, "-") for rows in per)] for label in labels]
