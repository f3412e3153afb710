"""The bed as a knob shown (Markdown): each bed's skewness, their scatter, and the changes it widens.

From :meth:`couette_dem.studies.bed_effect.BedEffect.as_dict`,
:func:`couette_dem.studies.bed_effect.rejudge` and
:func:`couette_dem.studies.time_since_start.windows`.
"""

from __future__ import annotations

import math
from pathlib import Path

from couette_dem.presentation.markdown import fmt, measured, table
from couette_dem.presentation.plotting import new_figure, serialised

__all__ = ["bed_effect_lines", "plot_beds", "scatter_lines", "window_lines"]


@serialised
def plot_beds(effect: dict, path: str | Path) -> Path:
    """Each bed's skewness of |f_r| with its 95 % interval as published (thick) and widened by
    the bootstrap's shortfall (thin), the base in black; the random-effects mean with its
    interval (shaded), and mean +- tau (dotted, the between-bed standard deviation).

    Parameters
    ----------
    effect : dict
        :meth:`couette_dem.studies.bed_effect.BedEffect.as_dict`.
    path : str or Path
        Output PNG file.
    """
    path = Path(path)
    beds, h = effect["beds"], effect["heterogeneity"]
    scale = math.sqrt(effect.get("inflation", 1.0))
    fig, ax = new_figure((7.0, 0.42 * len(beds) + 2.6))
    ax.axvspan(h["mean_low"], h["mean_high"], color="C1", alpha=0.3, lw=0, label="random-effects mean, 95 %")
    for side in (-1.0, 1.0):
        label = "mean +- tau (the between-bed spread)" if side < 0 else None
        ax.axvline(h["mean"] + side * h["tau"], color="C1", lw=1.2, ls=":", label=label)
    ax.axvline(0.0, color="0.4", lw=0.8, ls="--")
    for k, b in enumerate(beds):
        colour = "k" if b["point"] == "base" else "C0"
        y = b["skewness"]
        ax.plot([y - scale * (y - b["low"]), y + scale * (b["high"] - y)], [k, k], color=colour, lw=0.8)
        ax.plot([b["low"], b["high"]], [k, k], color=colour, lw=2.5)
        ax.plot(y, k, "o", color=colour, ms=6)
    ax.set_yticks(range(len(beds)), [f"{b['point']} ({b['replicas'] or '-'} replicas)" for b in beds])
    ax.invert_yaxis()
    ax.set_xlabel("skewness of |f_r| (-)")
    ax.set_title(
        f"one scene on {len(beds)} prepared beds: Q = {h['q']:.3g} on {h['k'] - 1} d.o.f. (p = {h['p_value']:.2g})\n"
        f"tau = {h['tau']:.2f} (at most {h['tau_high']:.2f}); thick: 95 % as published,\n"
        f"thin: each side widened x{scale:.2f} (the bootstrap's shortfall)",
        loc="left",
    )
    fig.legend(loc="outside lower center", ncol=2, frameon=False)
    fig.savefig(path)
    return path


def _iv(value: float | None, low: float | None, high: float | None, digits: int = 3) -> str:
    if value is None:
        return "-"
    if low is None or high is None:
        return fmt(value, digits)
    return f"{fmt(value, digits)} [{fmt(low, digits)}, {fmt(high, digits)}]"


def _bed_table(effect: dict) -> list[str]:
    rows = [
        [
            b["point"],
            fmt(b["seed_offset"]),
            _iv(b["skewness"], b["low"], b["high"]),
            fmt(b["standard_error"], 3),
            fmt(b["replicas"]),
            fmt(b["n_slips"]),
        ]
        for b in effect["beds"]
    ]
    return table(["bed (point)", "prepare.seed_offset", "skewness of abs(f_r)", "its s.e.", "replicas", "slips"], rows)


def _summary(h: dict) -> str:
    text = (
        f"Over the {h['k']} beds, Cochran's Q = {fmt(h['q'], 3)} on {h['k'] - 1} degrees of freedom "
        f"(p = {fmt(h['p_value'], 2)}); the between-bed standard deviation of a point's skewness is "
        f"tau = {fmt(h['tau'], 2)}, tau^2 = {fmt(h['tau2'], 2)} [{fmt(h['tau2_low'], 2)}, {fmt(h['tau2_high'], 2)}] "
        f"(Q-profile, 95 %; tau at most {fmt(h['tau_high'], 2)}); I^2 = {fmt(h['i2'], 2)}."
    )
    side = "negative" if h["mean_high"] < 0 else "positive" if h["mean_low"] > 0 else "undecided in sign"
    text += (
        f" Over all beds the scene's skewness is {fmt(h['mean'], 3)} [{fmt(h['mean_low'], 3)}, "
        f"{fmt(h['mean_high'], 3)}] (random-effects mean, 95 %): {side}."
    )
    if h.get("closer_than_errors"):
        text += " The beds agree more closely than their intervals predict, so the bound of 0 says little."
    return text


def _name(c: dict) -> str:
    return f"{c['knob']} {c.get('label', c['point'])}"


def _verdict(changes: list[dict]) -> str:
    kept = [c for c in changes if c["toward"] in ("positive", "negative")]
    if not kept:
        return "No change of the table was resolved to begin with."
    held = [c for c in kept if c["toward_tau_high"] == c["toward"]]
    lost = [c for c in kept if c["toward_tau_high"] != c["toward"]]
    parts = []
    if held:
        names = ", ".join(_name(c) for c in held)
        parts.append(f"still resolved at the upper bounds: {names}")
    if lost:
        at_estimate = [_name(c) for c in lost if c["toward_tau"] == c["toward"]]
        text = "no longer resolved at the upper bounds: " + ", ".join(_name(c) for c in lost)
        if at_estimate:
            text += f" (at the estimates still: {', '.join(at_estimate)})"
        parts.append(text)
    return "Of the changes resolved in the table, " + "; ".join(parts) + "."


def scatter_lines(scatter: dict) -> list[str]:
    """Markdown: the replicas' scatter against their bootstrap errors, per study and in all
    (:func:`couette_dem.studies.replica_scatter.calibration`)."""
    out = [
        "\n**First, the intervals themselves.** A point's replicas are independent draws of its "
        "skewness, so their variance should match their own bootstrap errors squared. Per study, "
        "over its points with two or more replicas (Q = (k - 1) var / mean(s.e.^2), chi^2 with k - 1 "
        "degrees of freedom when the errors are right):\n"
    ]
    rows = []
    for study in sorted({p["study"] for p in scatter["points"]}):
        points = [p for p in scatter["points"] if p["study"] == study]
        q, df = sum(p["q"] for p in points), sum(p["k"] - 1 for p in points)
        rows.append([f"`{study}`", fmt(len(points)), fmt(sum(p["k"] for p in points)), fmt(df), fmt(q / df, 3)])
    out += table(["study", "points", "replicas", "degrees of freedom", "variance / bootstrap's"], rows)
    out.append(
        f"\nIn all, the replicas' variance is {fmt(scatter['inflation'], 3)} "
        f"[{fmt(scatter['inflation_low'], 3)}, {fmt(scatter['inflation_high'], 3)}] times their bootstrap's "
        f"(95 %, {scatter['df']} degrees of freedom; one-sided p = {fmt(scatter['p_value'], 2)} that it is "
        "no more than 1). The "
        "bootstrap variance of a sample skewness falls short on a skewed law (on i.i.d. gamma(2) "
        "samples by 1.6x at n = 100, 1.3x at 400), so every skewness interval on this page is too "
        "narrow by about the square root of this factor. Below, the beds' errors are widened by it "
        "first, and each change of the table by it and by the beds' offsets.\n"
    )
    return out


def _bounds(changes: list[dict]) -> str:
    """Each knob's widened bounds: the least low and the greatest high over its values."""
    parts = []
    for knob in dict.fromkeys(c["knob"] for c in changes):
        lows = [c["low_tau_high"] for c in changes if c["knob"] == knob and c["low_tau_high"] is not None]
        highs = [c["high_tau_high"] for c in changes if c["knob"] == knob and c["high_tau_high"] is not None]
        if lows and highs:
            parts.append(f"{knob} [{fmt(min(lows), 2)}, {fmt(max(highs), 2)}]")
    return "Each knob's change from the base at the upper bounds, over its values: " + ", ".join(parts) + "."


def bed_effect_lines(
    effect: dict, rejudged: list[dict], scatter: dict | None = None, figure: str | None = None
) -> list[str]:
    """Markdown: the replicas' scatter (``scatter``, when given), the beds' table, their scatter
    (:class:`couette_dem.stats.heterogeneity.Heterogeneity`), and each sensitivity change with the
    bootstrap's shortfall and the two beds' offsets added (``rejudged``)."""
    out = ["\n### Does the bed move the skew?\n"]
    out.append(
        "Every point above is one prepared bed: a trunk and its branches. Its interval resamples time "
        "within that bed, so what the bed's own arrangement of grains does to the skewness is in no "
        "interval, and a knob that changes the grains changes the bed too. Two things are measured "
        "here: how far the intervals themselves fall short, and how far beds of one scene differ.\n"
    )
    if scatter and scatter.get("df"):
        out += scatter_lines(scatter)
    out.append(
        "\n**The beds.** The base scene on beds of their own (`prepare.seed_offset`; the same trunk "
        "and branches per point):\n"
    )
    out += _bed_table(effect)
    out.append("\n" + _summary(effect["heterogeneity"]) + "\n")
    if figure:
        out.append(f"\n![each bed's skewness of abs(f_r)]({figure})\n")
    out.append(
        f"Each change of the table again: both sides of its interval widened by the square root of the "
        f"bootstrap's shortfall ({fmt(effect.get('inflation', 1.0), 3)}x its variance at the estimate, the "
        "upper bound in the last column), and two beds' offsets (2 tau^2) added in quadrature where "
        "its point lies on another bed than the base's (on the base's bed the offset is common):\n"
    )
    rows = [
        [
            c["knob"],
            c.get("label", c["point"]),
            {True: "the base's", False: "its own", None: "unknown (as its own)"}[c["same_bed"]],
            _iv(c["difference"], c["low"], c["high"]) + f" ({c['toward']})",
            _iv(c["difference"], c["low_tau"], c["high_tau"]) + f" ({c['toward_tau']})",
            _iv(c["difference"], c["low_tau_high"], c["high_tau_high"]) + f" ({c['toward_tau_high']})",
        ]
        for c in rejudged
    ]
    head = ["knob", "value", "bed", "change, as measured", "widened at the estimates", "at the upper bounds"]
    out += table(head, rows)
    out.append("\n" + _verdict(rejudged) + " " + _bounds(rejudged) + "\n")
    return out


def window_lines(win: dict, source: str) -> list[str]:
    """Markdown: the skewness per window of time since a run started, branches and independent
    runs apart, and its slope (:func:`couette_dem.studies.time_since_start.windows`, read from
    ``source``)."""
    pct = round(100 * win["level"])
    out = [
        "\n**Is the left skew the kick's?** A branch starts from its trunk with a small kick and is "
        "left out until its siblings decorrelate. If the kick, or the bed's recovery from it, shaped "
        f"the torque, the skewness would drift with the time since the branch began. The same "
        f"{win['runs']} runs ({len(win['points'])} points of this scene, on {win['beds']} beds), each "
        f"read from its first sample, in windows of {fmt(win['width_s'], 3)} s since it started (the "
        f"intervals, {pct} %, resample beds, since a bed's branches share their first seconds):\n"
    ]
    kinds = [k for k in ("branches", "independent") if win["slope"].get(k)]
    names = {"branches": "branches", "independent": "trunks and independent runs"}
    rows = [
        [f"{fmt(w['start_s'], 3)}-{fmt(w['end_s'], 3)}"]
        + [f"{_iv(w[k]['skewness'], w[k]['low'], w[k]['high'])} ({w[k]['runs']})" for k in kinds]
        for w in win["windows"]
    ]
    out += table(["since the start (s)"] + [f"{names[k]} (runs)" for k in kinds], rows)
    slopes, drifting = [], []
    for k in kinds:
        sl = win["slope"][k]
        held = sl["low"] <= 0 <= sl["high"]
        drifting += [] if held else [names[k]]
        slopes.append(f"{names[k]} {_iv(sl['value'], sl['low'], sl['high'])} per s")
    span = win["windows"][-1]["end_s"] - win["windows"][0]["start_s"] - win["width_s"]
    bound = max(max(abs(win["slope"][k]["low"]), abs(win["slope"][k]["high"])) for k in kinds) * span
    judged = (
        f"{'Neither drifts' if len(kinds) > 1 else 'It does not drift'} within its interval, though a change "
        f"of up to {fmt(bound, 2)} in the skewness from the first window to the last is not excluded. "
        if not drifting
        else f"The skewness drifts in the {' and '.join(drifting)}: a point's skip must outlast that transient. "
    )
    out.append(
        "\nThe slope of the skewness against the time since the start: "
        + "; ".join(slopes)
        + ". "
        + judged
        + measured(win, source)
        + "\n"
    )
    return out
