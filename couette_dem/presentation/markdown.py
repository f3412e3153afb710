"""Markdown cells and tables of the generated documentation pages (``docs/gen_*.py``): numbers
to a few significant digits, relative figures in %, a table from rows or from records."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping

from couette_dem.stats import fits, shape_rule


def fmt(value, digits: int = 3) -> str:
    """A number to ``digits`` significant digits (whole from 10**digits to 1e6, with thousands
    separators; ``1.06e7`` beyond), ``-`` for none or NaN, a bool as yes / no."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return f"{value:,}"
    if isinstance(value, float):
        if not math.isfinite(value):
            return "-"
        if 10**digits <= abs(value) < 1e6:
            return f"{round(value):,}"
        return re.sub(r"e([+-])0*(\d)", lambda m: "e" + m.group(1).replace("+", "") + m.group(2), f"{value:.{digits}g}")
    return str(value).replace("|", "\\|")


def pct(value, signed: bool = True) -> str:
    """A relative figure in %, ``-`` for none."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{100 * value:+.1f}%" if signed else f"{100 * value:.1f}%"  # no space: a table cell does not wrap


def stat(relative: bool, value, signed: bool = True) -> str:
    """A statistic's error or noise: in % when ``relative``, absolute otherwise."""
    if not relative:
        return "-" if value is None else (f"{value:+.3g}" if signed else f"{value:.3g}")
    return pct(value, signed)


def measured(res: dict, source: str) -> str:
    """The line that heads a benchmark's result: the date, the machine (``res["machine"]``), the
    command and the version it was made with, and its file ``source``."""
    m = res.get("machine") or {}
    load = (m.get("load_average") or [None])[0]
    parts = [m.get("processor") or "unknown processor", f"{fmt(m.get('cpu_count'))} cores"]
    if m.get("memory_gb") is not None:
        parts.append(f"{m['memory_gb']:.1f} GB")
    parts.append(m.get("os") or m.get("platform") or "unknown system")
    if m.get("engine"):
        parts.append(f"engine {m['engine']}")
    shown = f"{load:.2f}" if isinstance(load, (int, float)) and math.isfinite(load) else "-"
    parts.append(f"load average {shown} at the start")
    command = f"`{res['command']}`" if res.get("command") else "an unrecorded command"
    version = f" (couette_dem {res['version']})" if res.get("version") else ""
    date = res.get("date") or "on an unrecorded date"
    return f"*Measured {date} on {', '.join(parts)}; made by {command}{version}; `{source}`.*"


def table(head: list[str], rows: list[list[str]]) -> list[str]:
    """A Markdown table."""
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head), *("| " + " | ".join(r) + " |" for r in rows)]


def records(rows: list[Mapping], columns: list[tuple[str, str]]) -> list[str]:
    """A table of one row per record, the columns ``(header, key)``."""
    return table([h for h, _ in columns], [[fmt(r.get(k)) for _, k in columns] for r in rows])


def power_markdown(table: dict) -> str:
    """The correct-verdict rates of a power table (:func:`couette_dem.stats.shape_rule.power_table`)
    as a markdown table: rows sigma (with the log-normal's skewness), columns effective samples."""
    head = "| sigma (skewness) | " + " | ".join(str(n) for n in table["sizes"]) + " |"
    lines = [head, "|" + "---|" * (len(table["sizes"]) + 1)]
    for i, sigma in enumerate(table["sigmas"]):
        key = shape_rule.correct_verdict(sigma)
        skew = float(fits.lognormal_skewness(abs(sigma))) * (1 if sigma >= 0 else -1)
        cells = " | ".join(f"{r:.2f}" for r in table[key][i])
        lines.append(f"| {sigma:g} ({skew:.2f}) | {cells} |")
    return "\n".join(lines)
