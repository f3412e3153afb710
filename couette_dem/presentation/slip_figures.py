"""The slips of a run (PNG): both ends of the sawtooth slip by slip, and the drop sizes' law.

Left, the onset torque f_s and the arrest torque of every slip against its onset time: which end
varies more sets the sign of |f_r|'s skew (a variable top over a tight floor skews it right, a
tight ceiling over variable drops left). Right, the drops f_s - arrest on log axes as a
complementary cumulative distribution, with the power law above xmin and its exponential
alternative (:func:`couette_dem.analysis.torque.slip_statistics.drop_distribution`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from couette_dem.presentation.plotting import new_figure, serialised

if TYPE_CHECKING:  # annotations only
    from couette_dem.analysis.torque.slip_records import SlipRecords


def _ccdf(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted values and P(X >= x) of each."""
    xs = np.sort(x)
    return xs, 1.0 - np.arange(xs.size) / xs.size


@serialised
def plot_slips(records: SlipRecords, slips: dict, path: str | Path, *, title: str | None = None) -> Path:
    """The two panels of the module docstring.

    Parameters
    ----------
    records : SlipRecords
        One entry per slip (N m, s).
    slips : dict
        ``result["slips"]`` of the analysis: its ``spread_ratio`` and ``drop_distribution``.
    path : str or Path
        Output PNG file.
    title : str, optional

    Returns
    -------
    Path
    """
    path = Path(path)
    fig, (left, right) = new_figure((11.0, 4.4), 1, 2)
    ratio = (slips.get("spread_ratio") or {}).get("value")
    ok = np.isfinite(records.onset_torque) & np.isfinite(records.arrest_torque)
    t = records.onset_time[ok]
    for values, label, style in (
        (records.onset_torque[ok], "onset f_s", {"color": "C3", "marker": "^"}),
        (records.arrest_torque[ok], "arrest", {"color": "C0", "marker": "v"}),
    ):
        std = float(np.std(values, ddof=1)) if values.size > 1 else float("nan")
        left.plot(t, values, ls="none", ms=5, label=f"{label}: std {std:.3g} N m", **style)
    left.set_xlabel("onset time (s)")
    left.set_ylabel("torque |f_r| (N m)")
    left.set_title(
        f"{int(ok.sum())} slips; spread ratio std(f_s)/std(arrest) = " + ("n/a" if ratio is None else f"{ratio:.3g}"),
        loc="left",
    )
    left.legend(loc="best", frameon=False)
    drops = records.drop[np.isfinite(records.drop) & (records.drop > 0)]
    dist = slips.get("drop_distribution") or {}
    if drops.size >= 2:
        xs, p = _ccdf(drops)
        right.loglog(xs, p, "o", ms=4, color="0.3", label=f"{drops.size} drops")
        xmin, alpha = dist.get("xmin"), dist.get("alpha")
        if xmin is not None and alpha is not None:
            tail = drops[drops >= xmin]
            grid = np.geomspace(xmin, drops.max(), 50)
            frac = tail.size / drops.size
            right.loglog(grid, frac * (grid / xmin) ** (1.0 - alpha), "r-", label=f"power law, alpha {alpha:.3g}")
            rate = 1.0 / max(float(np.mean(tail - xmin)), 1e-300)
            right.loglog(grid, frac * np.exp(-rate * (grid - xmin)), "b--", label="exponential")
        right.set_title(f"drop sizes: {dist.get('preferred') or dist.get('note') or 'not fitted'}", loc="left")
        right.legend(loc="lower left", frameon=False)
    else:
        right.text(0.5, 0.5, f"{drops.size} drops: nothing to plot", transform=right.transAxes, ha="center")
    right.set_xlabel("drop f_s - arrest (N m)")
    right.set_ylabel("P(drop >= x)")
    if title:
        fig.suptitle(title)
    fig.savefig(path)
    return path
