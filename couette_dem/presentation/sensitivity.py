"""A sensitivity study shown: the skewness of |f_r| against each knob (PNG) and its tables (Markdown).

Both take the tables of ``sensitivity.json``
(:meth:`couette_dem.studies.sensitivity.Sensitivity.as_dict`): ``rows``, one per point (``knob``,
``point``, ``values``, ``x``, ``statistics``), and ``knobs``, one per knob (``knob``, ``keys``,
``x_key``, ``x_unit``, ``points``, ``x``, ``changes``, ``overall``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.ticker import FormatStrFormatter

from couette_dem.presentation.markdown import fmt, table
from couette_dem.presentation.plotting import log_x_at, new_figure, serialised
from couette_dem.presentation.study_figures import VERDICT_MARKERS

__all__ = ["answer_lines", "knob_table", "plot_sensitivity", "points_table"]

#: colours of the base point and of a knob's own points
BASE_COLOUR, KNOB_COLOUR = "k", "C0"


def _short(key: str) -> str:
    """A dotted key without its section (``cell.fill_height`` -> ``fill_height``)."""
    return key.split(".", 1)[-1]


def _x_label(knob: dict, values: list[dict]) -> str:
    """The x axis of a knob: its plotted key and unit; a group's other keys with their values at
    the knob's points (base first); for a knob that is no number, its keys (the ticks' lines)."""
    if knob["x_key"] is None:
        return " / ".join(_short(k) for k in knob["keys"])
    key, others = knob["x_key"], [k for k in knob["keys"] if k != knob["x_key"]]
    label = f"{key} ({knob['x_unit']})" if knob["x_unit"] != "-" else key
    return label + "".join(f"\nwith {_short(k)} {', '.join(fmt(v.get(k)) for v in values)}" for k in others)


def _overall_note(knob: dict) -> str:
    """The knob's overall change of the skewness, for its panel's title: per decade of a knob on
    a logarithmic axis, per unit of another number, or from the base to its last value for a
    knob that is no number."""
    c = knob.get("overall")
    if not c or c.get("difference") is None:
        return "fewer than 2 points measured"
    slope = _slope(c, knob, 2)
    if slope:
        return f"slope {slope}"
    return f"{c['start']} to last: {fmt(c['difference'], 2)} [{fmt(c.get('low'), 2)}, {fmt(c.get('high'), 2)}]"


def _points(ax: Any, x: np.ndarray, y: np.ndarray, rows: list[dict]) -> None:
    """The points of one knob (the first the base): interval bars, a verdict's marker each
    (filled where the skew's sign is decided), joined in the order of x."""
    order = np.argsort(x)
    shown = np.isfinite(y[order])
    ax.plot(x[order][shown], y[order][shown], color="0.6", lw=0.8, zorder=1)
    for k, (xi, yi, r) in enumerate(zip(x, y, rows)):
        if not np.isfinite(yi):
            continue
        colour = BASE_COLOUR if k == 0 else KNOB_COLOUR
        lo, hi = r.get("skewness_low"), r.get("skewness_high")
        if lo is not None and hi is not None:
            err = [[max(yi - lo, 0.0)], [max(hi - yi, 0.0)]]
            ax.errorbar([xi], [yi], yerr=err, color=colour, capsize=3, lw=1, zorder=2)
        marker = VERDICT_MARKERS.get(r.get("preferred") or "undecided", "X")
        face = colour if r.get("skew_sign") in ("positive", "negative") else "white"
        ax.plot(xi, yi, marker=marker, ms=7, mec=colour, mfc=face, ls="none", zorder=3)


def _x_axis(ax: Any, knob: dict, x: np.ndarray, values: list[dict]) -> None:
    """Ticks at every point of the knob, measured or not: its values, or for a knob that is no
    number its keys' values one per line at evenly spaced positions."""
    if knob["x_key"] is None:
        labels = ["\n".join(fmt(v.get(k)) for k in knob["keys"]) for v in values]
        ax.set_xticks(x, labels)
        ax.set_xlim(-0.5, len(x) - 0.5)
        return
    ticks = np.unique(x[np.isfinite(x)])
    if knob.get("log_scale") and ticks.size and ticks.min() > 0:
        log_x_at(ax, ticks)
        pad = 0.08 * np.log(ticks.max() / ticks.min())
        ax.set_xlim(ticks.min() * np.exp(-pad), ticks.max() * np.exp(pad))
    else:
        ax.set_xticks(ticks)
        ax.xaxis.set_major_formatter(FormatStrFormatter("%.3g"))
        pad = 0.1 * float(np.ptp(ticks)) if ticks.size > 1 else 0.1 * abs(float(ticks[0]) or 1.0)
        ax.set_xlim(ticks.min() - pad, ticks.max() + pad)
    ax.tick_params(axis="x", labelrotation=30)


def _panel(ax: Any, knob: dict, stats: dict[str, dict], values: dict[str, dict]) -> None:
    """One knob: its points' skewness with intervals against its value, the base marked, zero
    skew dashed, its overall change in the title."""
    names = knob["points"]
    numeric = knob["x_key"] is not None
    x = np.array([np.nan if v is None else v for v in knob["x"]] if numeric else range(len(names)), dtype=float)
    rows = [stats[n] for n in names]
    y = np.array([np.nan if r.get("skewness") is None else r["skewness"] for r in rows], dtype=float)
    _points(ax, x, y, rows)
    ax.axhline(0.0, color="0.4", lw=0.8, ls="--", zorder=0)
    missing = int(np.sum(~np.isfinite(y)))
    note = f", {missing} not measured" if missing else ""
    ax.set_title(f"{knob['knob']} ({len(names)} points{note})\n{_overall_note(knob)}", loc="left")
    point_values = [values[n] for n in names]
    ax.set_xlabel(_x_label(knob, point_values))
    _x_axis(ax, knob, x, point_values)


@serialised
def plot_sensitivity(data: dict, path: str | Path, *, title: str | None = None) -> Path:
    """The skewness of |f_r| against each knob: one panel per knob on a shared y axis, each point
    with its 95 % interval and its shape verdict's marker (filled where the skew's sign is
    decided), the base point in black, a dashed line at zero skew, and the knob's overall change
    per unit (its interval) in the panel's title.

    Parameters
    ----------
    data : dict
        ``sensitivity.json``'s tables (the module docstring); a knob that is no number is drawn
        at evenly spaced positions labelled with its values.
    path : str or Path
        Output PNG file.
    title : str, optional
        The figure's title.

    Returns
    -------
    Path
    """
    path = Path(path)
    knobs = data["knobs"]
    stats = {r["point"]: r["statistics"] for r in data["rows"]}
    values = {r["point"]: r["values"] for r in data["rows"]}
    ncols = min(4, max(1, len(knobs)))
    nrows = math.ceil(len(knobs) / ncols)
    fig, axes = new_figure((3.4 * ncols, 3.2 * nrows + 0.9), nrows, ncols, sharey=True, squeeze=False)
    for ax, knob in zip(axes.flat, knobs):
        _panel(ax, knob, stats, values)
    for ax in axes.flat[len(knobs) :]:
        ax.set_visible(False)
    for ax in axes[:, 0]:
        ax.set_ylabel("skewness of |f_r| (-)")
    handles = [
        axes.flat[0].plot([], [], marker=m, ls="none", mec="k", mfc="k", label=v.replace("_", " "))[0]
        for v, m in VERDICT_MARKERS.items()
    ]
    handles.append(axes.flat[0].plot([], [], "o", mec="k", mfc="white", label="open: sign of the skew undecided")[0])
    handles.append(axes.flat[0].plot([], [], "o", color=BASE_COLOUR, label="black: the base point")[0])
    handles.append(axes.flat[0].errorbar([], [], yerr=[], color=KNOB_COLOUR, capsize=3, label="95 % interval"))
    fig.legend(handles=handles, loc="outside lower center", ncol=4, frameon=False)
    fig.suptitle(
        title
        or "skewness of |f_r| against each knob, moved alone from the base scene\n"
        "slope: the change of the skewness from the knob's lowest to its highest value measured, per unit of the"
        " knob (per decade on a logarithmic axis)"
    )
    fig.savefig(path)
    return path


def _interval(s: dict, key: str, digits: int = 3) -> str:
    """``value [low, high]`` of a statistic and its interval columns, ``-`` for none."""
    if s.get(key) is None:
        return "-"
    if s.get(f"{key}_low") is None or s.get(f"{key}_high") is None:
        return fmt(s[key], digits)
    return f"{fmt(s[key], digits)} [{fmt(s[f'{key}_low'], digits)}, {fmt(s[f'{key}_high'], digits)}]"


def _values_cell(row: dict) -> str:
    if row["knob"] == "base":
        return "base scene"
    return ", ".join(f"`{k}` = {fmt(v)}" for k, v in row["values"].items())


def points_table(data: dict) -> list[str]:
    """The sensitivity table in Markdown: one row per point, the base first (knob, its values,
    the skewness of |f_r| with its interval, the verdict, the sign of the skew and its p-value,
    the spread ratio std(f_s)/std(arrest), the creep angle, mu_eff, the slips, the core-hours and,
    for an undecided point, those still needed, the atom-steps per simulated second over the base's, and
    its status or stop reason)."""
    head = ["knob", "value(s)", "skewness of abs(f_r)", "verdict", "skew sign (p)", "std(f_s)/std(arrest)"]
    head += ["creep angle (rad)", "mu_eff", "slips", "core-hours (still needed)", "work per s (x base)", "status"]
    cells = []
    for row in data["rows"]:
        s = row["statistics"]
        hours = fmt(s.get("core_hours"))
        if s.get("core_hours_needed") is not None:
            hours += f" ({fmt(s['core_hours_needed'])})"
        sign = "-" if s.get("skew_sign") is None else f"{s['skew_sign']} ({fmt(s.get('skew_sign_p'), 2)})"
        cells.append(
            [row["knob"], _values_cell(row), _interval(s, "skewness"), fmt(s.get("preferred")), sign]
            + [_interval(s, "spread_ratio"), fmt(s.get("creep_angle_mean")), _interval(s, "mu_eff")]
            + [fmt(s.get("n_slips")), hours, fmt(s.get("work_ratio"), 2), fmt(s.get("stop_reason") or s.get("status"))]
        )
    return table(head, cells)


def _change_cell(c: dict | None, knob: dict, per_unit: bool) -> str:
    if not c or c.get("difference") is None:
        return "-"
    if not per_unit:
        return f"{fmt(c['difference'])} [{fmt(c.get('low'))}, {fmt(c.get('high'))}]"
    return _slope(c, knob) or "-"


def _slope(c: dict, knob: dict, digits: int = 3) -> str:
    """A change's slope with its interval and unit, to ``digits`` significant digits: per decade
    of a knob on a logarithmic axis, else per unit of the knob; "" where it has none."""
    if knob.get("log_scale") and c.get("per_decade") is not None:
        kind, unit = "per_decade", " per decade"
    elif c.get("per_unit") is not None:
        kind, unit = "per_unit", "" if knob["x_unit"] == "-" else f" per {knob['x_unit']}"
    else:
        return ""
    low, high = fmt(c.get(f"{kind}_low"), digits), fmt(c.get(f"{kind}_high"), digits)
    return f"{fmt(c[kind], digits)} [{low}, {high}]{unit}"


def knob_table(data: dict) -> list[str]:
    """What each knob does to the skewness in Markdown: its keys and base value(s), from which
    value to which, the change of the skewness with its interval, the same per unit of the knob
    (of its first numeric key; per decade of it for a knob over decades), where it moves the
    skew, and each value's change from the base.
    A value is its keys' values, in the order of the keys."""
    values = {r["point"]: r["values"] for r in data["rows"]}
    head = ["knob (keys)", "base", "from -> to", "change of skewness", "per unit (or decade) of the knob"]
    head.append("moves the skew")
    head.append("each value: change from the base")
    cells = []
    for k in data["knobs"]:

        def label(point: str, keys: list[str] = k["keys"]) -> str:
            return ", ".join(fmt(values[point].get(key)) for key in keys)

        c = k.get("overall")
        ends = "-" if not c else f"{label(c['start'])} -> {label(c['end'])}"
        per = _change_cell(c, k, per_unit=True)
        if k["x_key"] is not None and per != "-" and len(k["keys"]) > 1:
            per = f"`{k['x_key']}`: {per}"
        each = "; ".join(f"{label(v['end'])}: {_change_cell(v, k, per_unit=False)}" for v in k["changes"]) or "-"
        name = k["knob"] if k["keys"] == [k["knob"]] else f"{k['knob']} ({', '.join(f'`{x}`' for x in k['keys'])})"
        toward = "-" if not c else c.get("toward", "-")
        toward = f"toward {toward}" if toward in ("positive", "negative") else toward
        cells.append([name, label(k["points"][0]), ends, _change_cell(c, k, per_unit=False), per, toward, each])
    return table(head, cells)


def _ratios(b: dict) -> str:
    """A knob's work ratios to the base: one figure, or the least to the greatest; ``-`` for none."""
    low, high = b.get("work_ratio_low"), b.get("work_ratio_high")
    if low is None or high is None:
        return "-"
    return fmt(low, 2) if fmt(low, 2) == fmt(high, 2) else f"{fmt(low, 2)}-{fmt(high, 2)}"


def _within(b: dict) -> str:
    return f"[{fmt(b['low'], 2)}, {fmt(b['high'], 2)}]"


def _hours(value: float | None) -> str:
    return "-" if value is None else fmt(value, 2)


def answer_lines(data: dict) -> list[str]:
    """The study's answer in Markdown, from ``sensitivity.json``'s ``answer``
    (:class:`couette_dem.studies.sensitivity_answer.Answer`): which knobs move the skew toward
    positive (the paper's sign), which away, whether any point's skew is decided positive, each
    knob's bounds with its core-hours spent and still needed, and the study's totals. Empty
    without an ``answer`` (a table written before it had one)."""
    a = data.get("answer")
    if not a:
        return []
    values = {r["point"]: r["values"] for r in data["rows"]}
    knobs = {k["knob"]: k for k in data["knobs"]}

    def resolved(name: str, side: str) -> str:
        """The knob's changes resolved toward ``side``: each value's from the base, or overall."""
        k = knobs[name]

        def label(point: str) -> str:
            return ", ".join(fmt(values[point].get(key)) for key in k["keys"])

        shown = [f"{label(c['end'])}: {_change_cell(c, k, False)}" for c in k["changes"] if c.get("toward") == side]
        o = k.get("overall")
        if o and o.get("toward") == side:
            shown.append(f"{label(o['start'])} -> {label(o['end'])}: {_change_cell(o, k, False)}")
        return f"{name} ({'; '.join(shown)})"

    def named(names: list[str], side: str) -> str:
        return ", ".join(resolved(n, side) for n in names)

    head = "\n**The answer as it stands.** "
    if a["toward_positive"]:
        lines = [f"{head}Moves the skew toward positive (the paper's sign): {named(a['toward_positive'], 'positive')}."]
    else:
        lines = [f"{head}No knob moves the skew toward positive (the paper's sign) within its 95 % interval."]
    if a["toward_negative"]:
        lines[0] += f" Resolved toward negative, from the base: {named(a['toward_negative'], 'negative')}."
    base = next((r["statistics"] for r in data["rows"] if r["knob"] == "base"), None)
    if base is not None and base.get("skewness") is not None:
        lines[0] += (
            f" Every change is from the base's skewness, {_interval(base, 'skewness')}, whose interval enters each."
        )
    pos = a["positive_points"]
    lines[0] += (
        f" Points whose skew is decided positive: {', '.join(pos)}." if pos else " No point's skew is decided positive."
    )
    link = a.get("spread_link")
    if link:
        if link["p_value"] < 0.05:
            how = "rises with" if link["spearman"] > 0 else "falls with"
        else:
            how = "has no resolved rank correlation with"
        lines[0] += (
            f" Over the {link['points']} points, the skewness {how} the spread ratio std(f_s)/std(arrest)"
            f" (Spearman rho = {fmt(link['spearman'], 2)}, p = {fmt(link['p_value'], 2)}): in a sawtooth, static"
            " torques that vary more than the arrests give a right skew, arrests that vary more a left one."
        )
    lines.append(
        "\nEach knob bounded: at every value measured, the skewness moved from the base's by no less than the "
        "lower and no more than the upper bound (95 % intervals); its points' atom-steps per simulated second over "
        "the base's (work per s: the cost ratio a study at that value would pay, free of what else the machine ran, "
        "as an atom-step costs about the same at every value, a little more with rolling resistance); the "
        "core-hours its points spent and, for those left undecided, still needed (the decision-cost estimate):\n"
    )
    cells = [
        [b["knob"], b["toward"], _within(b), _ratios(b)]
        + [_hours(b["core_hours"]), f"{b['undecided']}", _hours(b["core_hours_needed"])]
        for b in a["bounds"]
    ]
    columns = ["knob", "moves the skew", "change from the base within", "work per s (x base)", "core-hours spent"]
    lines += table([*columns, "undecided points", "core-hours still needed"], cells)
    cheaper = [b for b in a["bounds"] if b.get("work_ratio_high") is not None and b["work_ratio_high"] < 1]
    if cheaper:
        lines.append(
            "\nCheaper per simulated second than the base (atom-steps): "
            + "; ".join(f"{b['knob']} ({_ratios(b)} of its work, skewness moved within {_within(b)})" for b in cheaper)
            + ". A later study may take such a value once its change is shown inside a stated margin;"
            " an interval that holds 0 is not that."
        )
    undecided = a["points"] - a["decided"]
    total = (
        f"\nIn all: {_hours(a['core_hours'])} core-hours spent on {a['points']} points, {a['decided']} decided; "
        f"deciding the other {undecided} would take about {_hours(a['core_hours_needed'])} core-hours more"
    )
    unknown = f", {a['unestimated']} of them without an estimate yet" if a["unestimated"] else ""
    return [*lines, f"{total}{unknown}.\n"]
