"""Text output of the commands: one number formatter and one aligned table.

Every figure a command prints goes through :func:`fmt` (4 significant digits; a missing or
non-finite value as ``-``), every key-value report through :func:`table`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

#: significant digits of every printed figure
DIGITS = 4

#: one line of a report: (label, value); an empty label makes a blank line
Row = tuple[str, str]


def fmt(value: object) -> str:
    """A value as the commands print it.

    Floats with :data:`DIGITS` significant digits (``general`` format: ``0.1235``, ``1.235e-06``),
    integers whole, booleans as ``True``/``False``, None, NaN and infinities as ``-``, lists and
    tuples in brackets, anything else by ``str``.
    """
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return f"{v:.{DIGITS}g}" if math.isfinite(v) else "-"
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(fmt(v) for v in value) + "]"
    return str(value)


def interval(bounds: Sequence[object] | None) -> str:
    """`` [low, high]`` of an interval (in the unit of its value), or nothing without one."""
    return "" if bounds is None else f" [{fmt(bounds[0])}, {fmt(bounds[1])}]"


def table(rows: Iterable[Row]) -> str:
    """The rows as lines, labels padded to the longest; a row with an empty label is a blank line."""
    rows = list(rows)
    width = max((len(label) for label, _ in rows), default=0)
    return "\n".join(f"{label:<{width}}  {value}".rstrip() if label else "" for label, value in rows)


def columns(head: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A table of cells as aligned lines: the first column left-aligned, the others right,
    each as wide as its widest cell."""
    rows = [list(head), *(list(r) for r in rows)]
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    return "\n".join(
        "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))).rstrip()
        for r in rows
    )
