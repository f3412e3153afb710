"""The trace and torque figures under their former module name: what is drawn is in
:mod:`couette_dem.reports.trace_figures` (trace, torque distribution),
:mod:`couette_dem.reports.sweep_figures`, :mod:`couette_dem.reports.profile_figures` and
:mod:`couette_dem.reports.contact_figures`; import from those.
"""

from __future__ import annotations

from couette_dem.reports.trace_figures import plot_torque_distribution, plot_trace

__all__ = ["plot_torque_distribution", "plot_trace"]
