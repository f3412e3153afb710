"""Fig. 3 of Dalton et al. reproduced: RFBM strengths and loads before failure, N = 100.

For each threshold family the bundle strengths S/N are fitted with the shifted log-normal and
a Gaussian and the shape decided (:func:`couette_dem.stats.shape.compare_fits`, on independent
bundles), and the loads of the fibers
intact just before the final rupture, in units of their bundle's mean load, are fitted above
their mean with an exponential and a stretched exponential
(:func:`couette_dem.fbm.fits.fit_load_tail`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .run import run_bundles, summarize

#: the four families of the paper's figure. The paper gives no parameters; these are broad
#: (coefficient of variation 0.7-1.3), so that many fibers break before the final cascade.
#: Narrow distributions (Weibull shape 5, log-normal sigma 0.25) make the first failure
#: nearly always fatal: S/N is then the weakest threshold, its skewness is negative and the
#: Gaussian wins.
FIGURE3_FAMILIES = (
    "exponential:scale=1",
    "gumbel:loc=1,scale=1",
    "weibull:shape=1.5,scale=1",
    "lognormal:sigma=1,scale=1",
)


def figure3(
    n_fibers: int = 100,
    n_bundles: int = 100_000,
    families: Sequence[str] = FIGURE3_FAMILIES,
    seed: int = 2003,
    png: str | Path | None = None,
    keep_loads: int = 20_000,
    threads: int | None = None,
) -> list[dict]:
    """Run the RFBM for several threshold families, fit, tabulate and (optionally) plot.

    Parameters
    ----------
    n_fibers : int
        Fibers per bundle (the paper: 100).
    n_bundles : int
        Bundles per family.
    families : sequence of str
        Threshold SPECs.
    seed : int
        Run seed (the same for every family).
    png : str or Path, optional
        Write the two-panel figure there.
    keep_loads : int
        Bundles whose loads before failure enter the tail fit and the right panel.
    threads : int, optional
        Numba threads.

    Returns
    -------
    list of dict
        One row per family: ``thresholds``, ``mean``, ``std``, ``skewness`` (of S/N),
        ``preferred``, ``sigma``, ``f0``, ``fbar``, ``ks_lognormal``, ``ks_gaussian``,
        ``shape_statistic`` (the decision's likelihood-ratio statistic D: log-normal above
        its ``shape_threshold``),
        ``tail_rate``, ``tail_beta``, ``tail_beta_stderr``, ``tail_ks`` (exponential),
        ``n_final_mean``, and the arrays ``strength`` and ``loads`` for plotting.
    """
    rows = []
    for spec in families:
        res = run_bundles(n_fibers, n_bundles, spec, "random", seed, keep_loads=keep_loads, threads=threads)
        summ = summarize(res)
        ln, ga, tail = summ["lognormal"], summ["gaussian"], summ["load_tail"]
        rows.append(
            {
                "thresholds": res.thresholds,
                "mean": summ["strength"]["mean"],
                "std": summ["strength"]["std"],
                "skewness": summ["strength"]["skewness"],
                "preferred": summ["preferred"],
                "sigma": ln["sigma"],
                "f0": ln["f0"],
                "fbar": ln["fbar"],
                "ks_lognormal": ln["ks_pvalue"],
                "ks_gaussian": ga["ks_pvalue"],
                "shape_statistic": summ["evidence"]["statistic"],
                "shape_threshold": summ["evidence"]["threshold"],
                "tail_rate": tail["rate"],
                "tail_beta": tail["beta"],
                "tail_beta_stderr": tail["beta_stderr"],
                "tail_s0": tail["s0"],
                "tail_ks": tail["ks_pvalue"],
                "tail_fraction": tail["n"] / res.loads.size,
                "n_final_mean": float(np.mean(res.n_final)),
                "strength": res.strength,
                "loads": res.loads,
            }
        )
    if png is not None:
        plot_figure3(rows, png, n_fibers)
    return rows


def table_rows(rows: list[dict]) -> list[dict]:
    """The rows of :func:`figure3` without their ``strength`` and ``loads`` arrays: the table
    as JSON holds it."""
    return [{k: v for k, v in r.items() if k not in ("strength", "loads")} for r in rows]


def format_table(rows: list[dict]) -> str:
    """The table of :func:`figure3` as text."""
    head = (
        f"{'thresholds':30s} {'mean':>7s} {'std':>7s} {'skew':>6s} {'preferred':>10s} {'sigma':>7s} "
        f"{'KS ln':>7s} {'KS gau':>8s} {'D':>8s} {'rate':>6s} {'beta':>12s} {'KS exp':>7s}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['thresholds']:30s} {r['mean']:7.4f} {r['std']:7.4f} {r['skewness']:6.3f} {r['preferred']:>10s} "
            f"{r['sigma']:7.4f} {r['ks_lognormal']:7.3f} {r['ks_gaussian']:8.2g} {r['shape_statistic']:8.1f} "
            f"{r['tail_rate']:6.3f} {r['tail_beta']:6.3f}+-{r['tail_beta_stderr']:.3f} {r['tail_ks']:7.3f}"
        )
    return "\n".join(lines)


def plot_figure3(rows: list[dict], png: str | Path, n_fibers: int = 100) -> None:
    """Two panels: S/N histograms with log-normal fits; loads before failure, semi-log.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`figure3` (with their ``strength`` and ``loads`` arrays).
    png : str or Path
        Output PNG file.
    n_fibers : int
        Fibers per bundle (named in the title).
    """
    from scipy import stats

    from couette_dem.common.plotting import drawing, new_figure

    from .fits import _log_norm_stretched

    with drawing():
        fig, (ax1, ax2) = new_figure((11.0, 4.4), 1, 2)
        for i, r in enumerate(rows):
            color = f"C{i}"
            s = r["strength"]
            ax1.hist(s, bins=80, density=True, histtype="step", color=color, label=r["thresholds"])
            grid = np.linspace(s.min(), s.max(), 400)
            dist = stats.lognorm(r["sigma"], loc=r["f0"], scale=r["fbar"] - r["f0"])
            ax1.plot(grid, dist.pdf(grid), color=color, lw=1.2, alpha=0.8)
            loads = r["loads"]
            edges = np.linspace(0, np.quantile(loads, 0.99995), 70)
            h, e = np.histogram(loads, bins=edges, density=True)
            mid = 0.5 * (e[1:] + e[:-1])
            ax2.semilogy(mid[h > 0], h[h > 0], "o", ms=3, color=color, label=r["thresholds"])
            t = np.linspace(1.0, e[-1], 200)
            log_c = np.log(r["tail_fraction"]) - _log_norm_stretched(r["tail_s0"], r["tail_beta"], 1.0)
            ax2.semilogy(t, np.exp(log_c - (t / r["tail_s0"]) ** r["tail_beta"]), "-", color=color, lw=1)
        ax1.set_xlabel("bundle strength S/N (threshold units)")
        ax1.set_ylabel("probability density (1/threshold units)")
        ax1.set_title(f"RFBM, N = {n_fibers}: strengths, log-normal fits (lines)")
        ax1.legend()
        ax2.set_xlabel("fiber load before final rupture / mean load (-)")
        ax2.set_ylabel("probability density (-)")
        ax2.set_title("loads before failure; tail fits above the mean (lines)")
        ax2.legend()
        fig.savefig(png)
