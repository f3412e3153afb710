"""A check of a matplotlib figure's layout: text of one axes over another's plot, legends over legends.

:func:`overlaps` draws the figure and compares window extents (pixels): each axes' tick
labels, axis labels and title against the drawing area of every other axes of the figure
(an inset counts as part of its parent: its parent's text may not cover it, but the inset
itself lies inside its parent on purpose), the figure's title against every drawing area,
every visible legend against every other and against the drawing area of any axes but its
own (its own insets included), the tick labels of one axis over each other (minor ones
included: matplotlib labels them over less than about two decades of a log axis), and any of
those texts reaching past the figure's left, right or top edge (cut off in the PNG).

It takes a :class:`matplotlib.figure.Figure` as the package makes them
(:func:`couette_dem.common.plotting.new_figure`, no pyplot); a figure without a canvas that
can draw (a bare ``Figure()``) is given an Agg one first.
"""

from __future__ import annotations

from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.transforms import Bbox

__all__ = ["overlaps"]


def _shown(labels: list, limits: tuple[float, float], coordinate: int) -> list:
    """The tick labels drawn: those of ticks inside the axis' view limits (matplotlib also lists others)."""
    lo, hi = sorted(limits)
    span = (hi - lo) * 1e-9
    return [t for t in labels if lo - span <= t.get_position()[coordinate] <= hi + span]


def _texts(ax: Any, renderer: Any) -> list[tuple[str, Bbox]]:
    """(what, extent) of the visible, non-empty tick labels (major and minor), axis labels and title of ``ax``."""
    out = []
    labels = []
    for minor, kind in ((False, "tick label"), (True, "minor tick label")):
        labels += [(f"x {kind}", t) for t in _shown(ax.get_xticklabels(minor=minor), ax.get_xlim(), 0)]
        labels += [(f"y {kind}", t) for t in _shown(ax.get_yticklabels(minor=minor), ax.get_ylim(), 1)]
    labels += [("x label", ax.xaxis.label), ("y label", ax.yaxis.label)]
    labels += [("title", t) for t in (ax.title, ax._left_title, ax._right_title)]
    for what, text in labels:
        if text.get_visible() and text.get_text().strip():
            box = text.get_window_extent(renderer)
            if box.width > 0 and box.height > 0:
                out.append((f"{what} {text.get_text()!r}", box))
    return out


def _name(ax: Any, index: int) -> str:
    label = ax.get_title() or ax.get_ylabel() or ax.get_xlabel()
    return f"axes {index}" + (f" ({label!r})" if label else "")


def _family(ax: Any) -> set[int]:
    """Ids of ``ax``, its insets' axes and the axes it is an inset of (they may overlap)."""
    ids = {id(ax)}
    for child in ax.child_axes:
        ids.add(id(child))
    parent = getattr(ax, "_parent_axes", None) or getattr(ax, "_axes_locator_parent", None)
    if parent is not None:
        ids.add(id(parent))
    for other in ax.figure.axes:
        if ax in getattr(other, "child_axes", []):
            ids.add(id(other))
    return ids


def _strict(a: Bbox, b: Bbox, tolerance: float) -> bool:
    """Whether the boxes share an area wider and taller than ``tolerance`` pixels."""
    inter = Bbox.intersection(a, b)
    return inter is not None and inter.width > tolerance and inter.height > tolerance


def overlaps(fig: Any, *, tolerance: float = 1.0) -> list[str]:
    """The layout faults of ``fig``, one sentence each (empty when it has none).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Drawn here (``fig.canvas.draw()``; on an Agg canvas attached here when its own cannot
        render, as a bare ``Figure()``'s).
    tolerance : float
        Overlaps no wider or taller than this many pixels are ignored.

    Returns
    -------
    list of str
        Each fault: which text of which axes covers which other axes' drawing area or is cut
        off, which tick labels of an axis overlap, or which legends overlap.
    """
    if not hasattr(fig.canvas, "get_renderer"):
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    axes = [ax for ax in fig.axes if ax.get_visible()]
    areas = [(ax, ax.get_window_extent(renderer)) for ax in axes]
    faults = []
    for i, ax in enumerate(axes):
        family = _family(ax)
        for what, box in _texts(ax, renderer):
            for j, (other, area) in enumerate(areas):
                if id(other) not in family and _strict(box, area, tolerance):
                    faults.append(f"{what} of {_name(ax, i)} overlaps the plot of {_name(other, j)}")
    for i, ax in enumerate(axes):  # tick labels of one axis over each other
        for axis in ("x", "y"):
            ticks = [
                (what, box) for what, box in _texts(ax, renderer) if what.startswith(f"{axis} ") and "tick" in what
            ]
            for a, (what_a, box_a) in enumerate(ticks):
                for what_b, box_b in ticks[a + 1 :]:
                    if _strict(box_a, box_b, tolerance):
                        faults.append(f"{what_a} and {what_b} of {_name(ax, i)} overlap")
    canvas = fig.bbox
    for i, ax in enumerate(axes):  # text cut off at the figure's edge
        for what, box in _texts(ax, renderer):
            if box.x0 < canvas.x0 - tolerance or box.x1 > canvas.x1 + tolerance or box.y1 > canvas.y1 + tolerance:
                faults.append(f"{what} of {_name(ax, i)} is cut off at the figure's edge")
    if fig._suptitle is not None and fig._suptitle.get_text().strip():
        box = fig._suptitle.get_window_extent(renderer)
        if box.x0 < canvas.x0 - tolerance or box.x1 > canvas.x1 + tolerance:
            faults.append(f"figure title {fig._suptitle.get_text()!r} is cut off at the figure's edge")
        box = fig._suptitle.get_window_extent(renderer)
        for j, (other, area) in enumerate(areas):
            if _strict(box, area, tolerance):
                faults.append(f"figure title {fig._suptitle.get_text()!r} overlaps the plot of {_name(other, j)}")
    owned = [(ax.get_legend(), ax) for ax in axes] + [(leg, None) for leg in fig.legends]
    owned = [(leg, ax) for leg, ax in owned if leg is not None and leg.get_visible()]
    legends = [leg for leg, _ in owned]
    boxes = [leg.get_window_extent(renderer) for leg in legends]
    for k, (_, owner) in enumerate(owned):  # a legend over another axes (an inset of its own included)
        for j, (other, area) in enumerate(areas):
            if other is not owner and _strict(boxes[k], area, tolerance):
                faults.append(f"legend {k} overlaps the plot of {_name(other, j)}")
    for i in range(len(legends)):
        for j in range(i + 1, len(legends)):
            if _strict(boxes[i], boxes[j], tolerance):
                faults.append(f"legend {i} overlaps legend {j}")
    return faults
