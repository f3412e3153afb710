"""The figure of a sweep (PNG): Fig. 2 of Dalton et al., the torque statistics against the drive."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from couette_dem.presentation.plotting import log_x_at, new_figure, serialised


@serialised
def plot_sweep(rows: list[dict], path: str | Path, *, title: str | None = None) -> Path:
    """Fig. 2 of Dalton et al. for a sweep: mean |f_r| (with its standard deviation), the
    rigidity f0 and the skewness, against omega0, one curve per kappa. f0 is drawn only where
    it exists (the log-normal preferred with an interval that excludes the Gaussian limit,
    :func:`couette_dem.stats.shape.rigidity`); the panel says how many points have none.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`couette_dem.studies.sweep.run_sweep` (keys ``omega`` rad/s, ``spring_constant``
        N m/rad, ``mean_torque``, ``std_torque``, ``lognormal_f0`` N m, ``skewness``).
    path : str or Path
        Output PNG file.

    Returns
    -------
    Path
    """
    path = Path(path)
    fig, axes = new_figure((6.0, 7.5), 3, 1, sharex=True)
    kappas = sorted({r["spring_constant"] for r in rows})
    for k, kappa in enumerate(kappas):
        pts = sorted((r for r in rows if r["spring_constant"] == kappa), key=lambda r: r["omega"])
        w = np.array([r["omega"] for r in pts], dtype=float)

        def col(key, pts=pts):
            return np.array([np.nan if r[key] is None else r[key] for r in pts], dtype=float)

        style = dict(marker="os^vD<>"[k % 7], lw=1, label=f"kappa = {kappa:g} N m/rad")
        axes[0].errorbar(w, col("mean_torque"), yerr=col("std_torque"), capsize=3, **style)
        axes[1].plot(w, col("lognormal_f0"), **style)
        axes[2].plot(w, col("skewness"), **style)
    axes[0].set_ylabel("mean |f_r| (N m)")
    axes[1].set_ylabel("rigidity f0 (N m)")
    n_absent = sum(r.get("lognormal_f0") is None for r in rows)
    if n_absent:
        # above the panel, where no data point can sit under it
        axes[1].set_title(f"f0 absent at {n_absent} of {len(rows)} points (shape not log-normal)", loc="left")
    axes[2].set_ylabel("skewness (-)")
    axes[2].set_xlabel("drive omega0 (rad/s)")
    log_x_at(axes[2], [r["omega"] for r in rows])
    axes[0].legend()
    fig.suptitle(title or "torque statistics against the drive (Fig. 2 of Dalton et al.)")
    fig.savefig(path)
    return path
