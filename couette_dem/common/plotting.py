"""The house style of the package's matplotlib figures, the factory of their Figures and the lock
they draw under.

Every figure is a :class:`matplotlib.figure.Figure` made by :func:`new_figure` (the house dpi,
the constrained layout, an Agg canvas), never through pyplot: nothing registers it, so nothing
has to close it, and it is freed with its last reference. Figure functions draw inside
:func:`drawing` (or are decorated with :func:`serialised`), where :data:`STYLE` is in effect.

The module sits in :mod:`couette_dem.common` because the fiber bundle figure
(:mod:`couette_dem.fbm.figure`) lies below :mod:`couette_dem.presentation` in the import layers;
:mod:`couette_dem.presentation.plotting` re-exports it for the reports.

The lock is still needed without pyplot's registry:

- the house style is applied with :func:`matplotlib.rc_context`, which sets the process-wide
  ``rcParams`` for the time a figure is drawn; a figure drawn at once in another thread would
  pick up or restore them halfway;
- the mathtext parser (labels such as ``$\\sigma$``) is one shared pyparsing grammar with a
  packrat cache, which is not thread-safe.

So runs analysed in threads (a Dask worker's) may all plot, one figure at a time.
"""

from __future__ import annotations

import contextlib
import functools
import threading
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FormatStrFormatter, NullFormatter
from numpy.typing import ArrayLike

__all__ = ["DPI", "LOCK", "NOTE_SIZE", "STYLE", "drawing", "log_x_at", "new_figure", "serialised"]

#: pixels per inch of every figure, on screen and in its PNG
DPI = 120

#: font size (points) of notes and annotations inside an axes
NOTE_SIZE = 7.0

#: the rcParams of every figure (in effect inside :func:`drawing`); what they leave out is
#: matplotlib's default. Figures set a size only where a text must be smaller to fit.
STYLE: dict[Any, Any] = {  # keys: rcParams names (matplotlib types them as literals)
    "figure.dpi": DPI,
    "savefig.dpi": "figure",
    "font.size": 10.0,
    "axes.labelsize": "medium",
    "xtick.labelsize": "medium",
    "ytick.labelsize": "medium",
    "axes.titlesize": 9.0,
    "figure.titlesize": 10.0,
    "legend.fontsize": 7.0,
}

#: held by every figure function while it draws
LOCK = threading.Lock()

F = TypeVar("F", bound=Callable[..., Any])


@contextlib.contextmanager
def drawing() -> Iterator[None]:
    """Hold :data:`LOCK` with :data:`STYLE` in effect: make, draw and save a figure inside."""
    with LOCK, matplotlib.rc_context(STYLE):
        yield


def serialised(func: F) -> F:
    """``func`` run inside :func:`drawing` (under :data:`LOCK`, in the house style)."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with drawing():
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def new_figure(figsize: tuple[float, float], nrows: int = 1, ncols: int = 1, **subplots: Any) -> tuple[Figure, Any]:
    """A figure of the house: ``figsize`` inches at :data:`DPI`, constrained layout, Agg canvas.

    Parameters
    ----------
    figsize : tuple of float
        Width and height, inches.
    nrows, ncols : int
        The grid of axes.
    **subplots
        Passed to :meth:`matplotlib.figure.Figure.subplots` (``sharex``, ``sharey``, ...).

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : matplotlib.axes.Axes or numpy.ndarray of them
        One Axes for a 1 x 1 grid, else an array as :meth:`~matplotlib.figure.Figure.subplots` gives.
    """
    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)  # drawn and measured without pyplot (reports.layout.overlaps)
    return fig, fig.subplots(nrows, ncols, **subplots)


def log_x_at(ax: Any, values: ArrayLike) -> bool:
    """A logarithmic x axis labelled at ``values`` only (the drive velocities of a sweep, say).

    Over less than about two decades matplotlib labels the minor ticks too, and they collide:
    here the minor ticks stay unlabelled and the major ones sit at the distinct values.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    values : array_like
        The x values of the points; NaN left out.

    Returns
    -------
    bool
        Whether the axis was made logarithmic (only with two or more distinct values, all positive).
    """
    x = np.asarray(values, dtype=float)
    x = np.unique(x[np.isfinite(x)])
    if x.size < 2 or np.any(x <= 0):
        return False
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xticks(x)
    ax.xaxis.set_major_formatter(FormatStrFormatter("%.3g"))
    return True
