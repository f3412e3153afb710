"""The house style of the report figures: :mod:`couette_dem.common.plotting`, as the reports import it.

The style, the figure factory and the drawing lock are defined there, not here, because the fiber
bundle figure (:mod:`couette_dem.fbm.figure`) lies below the reports in the import layers and
draws in the same style. See that module for why the lock is kept without pyplot.
"""

from __future__ import annotations

from couette_dem.common.plotting import DPI, LOCK, NOTE_SIZE, STYLE, drawing, log_x_at, new_figure, serialised

__all__ = ["DPI", "LOCK", "NOTE_SIZE", "STYLE", "drawing", "log_x_at", "new_figure", "serialised"]
