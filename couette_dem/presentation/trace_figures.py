"""Figures of a run's trace and of its torque statistics (PNG): the trace against time, the
distribution of the torque with its fitted laws."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as sps

from couette_dem.presentation.plotting import new_figure, serialised

if TYPE_CHECKING:  # annotations only
    from couette_dem.analysis.storage import Trace


def _pdfs(grid, fits):
    """(key, label, pdf on grid) for the log-normal, reflected log-normal and Gaussian entries of
    ``fits`` that exist; a skewed fit at its Gaussian limit is the Gaussian, drawn once."""
    out = []
    logn = fits.get("lognormal")
    if logn and not logn.get("gaussian_limit"):
        dist = sps.lognorm(logn["sigma"], loc=logn["f0"], scale=logn["fbar"] - logn["f0"])
        label = (
            f"log-normal (eq. 2): $\\sigma$={logn['sigma']:.3g}, $f_0$={logn['f0']:.3g}, $\\bar f$={logn['fbar']:.3g}"
        )
        out.append(("lognormal", label, dist.pdf(grid)))
    refl = fits.get("reflected_lognormal")
    if refl and not refl.get("gaussian_limit"):
        dist = sps.lognorm(refl["sigma"], scale=refl["f_max"] - refl["fbar"])
        label = f"reflected log-normal: $\\sigma$={refl['sigma']:.3g}, $f_{{max}}$={refl['f_max']:.3g}"
        out.append(("reflected_lognormal", label, dist.pdf(refl["f_max"] - grid)))
    gauss = fits.get("gaussian")
    if gauss:
        dist = sps.norm(gauss["mean"], gauss["std"])
        label = f"Gaussian: mean={gauss['mean']:.3g}, std={gauss['std']:.3g}"
        out.append(("gaussian", label, dist.pdf(grid)))
    return out


@serialised
def plot_torque_distribution(
    values: ArrayLike, fits: dict, path: str | Path, *, title: str | None = None, log_inset: bool = True
) -> Path:
    """Histogram (density) of torque magnitudes with the fitted log-normal and Gaussian pdfs.

    Parameters
    ----------
    values : array_like
        Torque magnitudes ``|f|``, N m (the values that were fitted).
    fits : dict
        With ``lognormal`` {"sigma", "f0", "fbar"} and / or ``gaussian`` {"mean", "std"}, and
        optionally ``preferred`` and ``effective_sample_size`` (named in the legend), as returned
        by :func:`couette_dem.stats.shape.compare_fits` or :func:`couette_dem.analysis.torque.analyze.analyze_arrays`.
        Missing or None entries are skipped.
    path : str or Path
        Output PNG file.
    title : str, optional
    log_inset : bool
        Add an inset with a logarithmic density axis (shows the tails).

    Returns
    -------
    Path
        The file written.
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    path = Path(path)
    fig, ax = new_figure((6.4, 4.4))
    bins = int(np.clip(np.sqrt(x.size), 10, 80))
    label = f"|f| ({x.size} samples"
    if fits.get("effective_sample_size") is not None:
        label += f", {fits['effective_sample_size']:.3g} effective"
    if fits.get("preferred"):
        label += f"; shape: {fits['preferred']}"
    hist = ax.hist(x, bins=bins, density=True, color="0.8", edgecolor="0.5", label=label + ")")
    dens, edges = np.asarray(hist[0], dtype=float), np.asarray(hist[1], dtype=float)
    span = edges[-1] - edges[0]
    grid = np.linspace(edges[0] - 0.05 * span, edges[-1] + 0.05 * span, 400)
    styles: dict[str, dict[str, Any]] = {
        "lognormal": {"color": "C3", "lw": 2},
        "reflected_lognormal": {"color": "C2", "lw": 2, "ls": "-."},
        "gaussian": {"color": "C0", "lw": 1.5, "ls": "--"},
    }
    curves = _pdfs(grid, fits)
    preferred = fits.get("preferred")
    for key, label, pdf in curves:
        ax.plot(grid, pdf, label=label + (" (preferred)" if key == preferred else ""), **styles[key])
    top = max([dens.max() if dens.size else 1.0] + [np.nanmax(c[2]) for c in curves])
    ax.set_ylim(0.0, 1.5 * top)  # room for the legend and the inset above the bars
    ax.set_xlabel("torque magnitude |f| (N m)")
    ax.set_ylabel("probability density (1/(N m))")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper right", frameon=False)
    if log_inset and x.size:
        centres = 0.5 * (edges[1:] + edges[:-1])
        # the inset over the thinner tail: right of a mode on the left, left of one on the right
        lo, hi = ax.get_xlim()
        mode_side = (centres[int(np.argmax(dens))] - lo) / (hi - lo) if dens.size else 0.0
        inset = ax.inset_axes((0.64 if mode_side < 0.5 else 0.05, 0.45, 0.33, 0.28))
        inset.semilogy(centres[dens > 0], dens[dens > 0], "o", ms=2, color="0.4")
        for key, _, pdf in curves:
            inset.semilogy(grid, np.where(pdf > 0, pdf, np.nan), **styles[key])
        positive = dens[dens > 0]
        if positive.size:
            inset.set_ylim(0.3 * positive.min(), 3.0 * positive.max())
        inset.tick_params(labelsize=6)
    fig.savefig(path)
    return path


@serialised
def plot_trace(trace: Trace, path: str | Path, *, title: str | None = None) -> Path:
    """Four stacked panels of a run's trace against time: plate angle and motor angle, spring
    deflection, torques (spring and summed contact), plate height.

    Parameters
    ----------
    trace : couette_dem.analysis.storage.Trace
        As read by :func:`couette_dem.analysis.storage.read_trace` (SI units).
    path : str or Path
        Output PNG file.
    title : str, optional

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    t = trace["time"]
    omega0 = trace.attrs["drive_omega"]
    fig, axes = new_figure((7.0, 8.0), 4, 1, sharex=True)
    axes[0].plot(t, trace["theta"], lw=1, label=r"plate $\theta$")
    axes[0].plot(t, omega0 * t, lw=1, ls="--", color="0.4", label=r"motor $\omega_0 t$")
    axes[0].set_ylabel("angle (rad)")
    axes[0].legend(loc="best")  # where it covers the least data
    axes[1].plot(t, trace["deflection"], lw=1, color="C1")
    axes[1].set_ylabel("deflection (rad)")
    axes[2].plot(t, trace["spring_torque"], lw=1, label=r"spring $\kappa\,\delta$")
    axes[2].plot(t, trace["contact_torque"], lw=0.6, alpha=0.8, label="grains (summed contacts)")
    axes[2].set_ylabel("torque (N m)")
    axes[2].legend(loc="best")
    axes[3].plot(t, 1e3 * trace["plate_height"], lw=1, color="C2")
    axes[3].set_ylabel("plate height (mm)")
    axes[3].set_xlabel("time since measuring started (s)")
    fig.suptitle(
        title
        or (
            f"omega0 = {omega0:g} rad/s, kappa = {trace.attrs['spring_constant']:g} N m/rad, "
            f"I = {trace.attrs['moment_of_inertia']:.3g} kg m2"
        ),
    )
    fig.savefig(path)
    return path
