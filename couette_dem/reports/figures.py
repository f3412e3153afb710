"""Figures of the analysis (PNG, matplotlib's Agg backend: no display needed).

Matplotlib is not thread-safe (pyplot's state, the mathtext parser): every figure function
holds one lock while it draws, so runs analysed in threads (a Dask worker's) can plot at once.
"""

from __future__ import annotations

import functools
import threading
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as sps

if TYPE_CHECKING:  # annotations only: pyvista is loaded when a network is drawn; storage, contacts unneeded
    import pyvista as pv

    from couette_dem.analysis.contacts.pairs import PairContacts
    from couette_dem.analysis.storage import Trace

_LOCK = threading.Lock()


def _serialised(func):
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with _LOCK:
            return func(*args, **kwargs)

    return wrapper


def _pdfs(grid, fits):
    """(label, pdf on grid) for the log-normal and Gaussian entries of ``fits`` that exist."""
    out = []
    logn = fits.get("lognormal")
    if logn:
        dist = sps.lognorm(logn["sigma"], loc=logn["f0"], scale=logn["fbar"] - logn["f0"])
        label = (
            f"log-normal (eq. 2): $\\sigma$={logn['sigma']:.3g}, $f_0$={logn['f0']:.3g}, $\\bar f$={logn['fbar']:.3g}"
        )
        out.append(("lognormal", label, dist.pdf(grid)))
    gauss = fits.get("gaussian")
    if gauss:
        dist = sps.norm(gauss["mean"], gauss["std"])
        label = f"Gaussian: mean={gauss['mean']:.3g}, std={gauss['std']:.3g}"
        out.append(("gaussian", label, dist.pdf(grid)))
    return out


@_serialised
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
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    path = Path(path)
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
    bins = int(np.clip(np.sqrt(values.size), 10, 80))
    label = f"|f| ({values.size} samples"
    if fits.get("effective_sample_size") is not None:
        label += f", {fits['effective_sample_size']:.3g} effective"
    if fits.get("preferred"):
        label += f"; shape: {fits['preferred']}"
    dens, edges, _ = ax.hist(values, bins=bins, density=True, color="0.8", edgecolor="0.5", label=label + ")")
    span = edges[-1] - edges[0]
    grid = np.linspace(edges[0] - 0.05 * span, edges[-1] + 0.05 * span, 400)
    styles = {"lognormal": dict(color="C3", lw=2), "gaussian": dict(color="C0", lw=1.5, ls="--")}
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
    ax.legend(fontsize=7, loc="upper right", frameon=False)
    if log_inset and values.size:
        inset = ax.inset_axes([0.64, 0.45, 0.33, 0.28])
        centres = 0.5 * (edges[1:] + edges[:-1])
        inset.semilogy(centres[dens > 0], dens[dens > 0], "o", ms=2, color="0.4")
        for key, _, pdf in curves:
            inset.semilogy(grid, np.where(pdf > 0, pdf, np.nan), **styles[key])
        positive = dens[dens > 0]
        if positive.size:
            inset.set_ylim(0.3 * positive.min(), 3.0 * positive.max())
        inset.tick_params(labelsize=6)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


@_serialised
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
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 8.0), dpi=110, sharex=True)
    axes[0].plot(t, trace["theta"], lw=1, label=r"plate $\theta$")
    axes[0].plot(t, omega0 * t, lw=1, ls="--", color="0.4", label=r"motor $\omega_0 t$")
    axes[0].set_ylabel("angle (rad)")
    axes[0].legend(loc="upper left", fontsize=8)
    axes[1].plot(t, trace["deflection"], lw=1, color="C1")
    axes[1].set_ylabel("deflection (rad)")
    axes[2].plot(t, trace["spring_torque"], lw=1, label=r"spring $\kappa\,\delta$")
    axes[2].plot(t, trace["contact_torque"], lw=0.6, alpha=0.8, label="grains (summed contacts)")
    axes[2].set_ylabel("torque (N m)")
    axes[2].legend(loc="upper left", fontsize=8)
    axes[3].plot(t, 1e3 * trace["plate_height"], lw=1, color="C2")
    axes[3].set_ylabel("plate height (mm)")
    axes[3].set_xlabel("time since measuring started (s)")
    fig.suptitle(
        title
        or (
            f"omega0 = {omega0:g} rad/s, kappa = {trace.attrs['spring_constant']:g} N m/rad, "
            f"I = {trace.attrs['moment_of_inertia']:.3g} kg m2"
        ),
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


@_serialised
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
    fig, axes = plt.subplots(3, 1, figsize=(6.0, 7.5), dpi=110, sharex=True)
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
        axes[1].set_title(
            f"f0 absent at {n_absent} of {len(rows)} points (shape not log-normal)", fontsize=8, loc="left"
        )
    axes[2].set_ylabel("skewness")
    axes[2].set_xlabel("drive omega0 (rad/s)")
    if len({r["omega"] for r in rows}) > 1 and min(r["omega"] for r in rows) > 0:
        axes[2].set_xscale("log")
    axes[0].legend(fontsize=8)
    fig.suptitle(title or "torque statistics against the drive (Fig. 2 of Dalton et al.)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


@_serialised
def plot_profile(result: dict, path: str | Path, *, diameter: float | None = None, title: str | None = None) -> Path:
    """Two panels against height (grain diameters): the grains' angular velocity over the
    plate's, and the packing fraction, with the shear band (z10 to z90, centre z50), the floor
    and the plate's bead bottoms marked.

    Parameters
    ----------
    result : dict
        As returned by :func:`couette_dem.analysis.bed.profile.bed_profile` (lengths in m).
    path : str or Path
        Output PNG file.
    diameter : float, optional
        Grain diameter, m; default ``result["diameter"]``.
    title : str, optional

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    d = float(diameter if diameter is not None else result["diameter"])

    def arr(key):
        return np.array([np.nan if v is None else v for v in result[key]], dtype=float)

    z_bin, z_mean, u, phi = arr("z") / d, arr("z_mean") / d, arr("v_theta"), arr("phi")
    counts = arr("counts")
    fig, (ax_u, ax_p) = plt.subplots(1, 2, figsize=(7.6, 4.8), dpi=120, sharey=True)
    band = result["shear_band"]
    for ax in (ax_u, ax_p):
        if band.get("z10") is not None:
            ax.axhspan(band["z10"] / d, band["z90"] / d, color="C1", alpha=0.15, lw=0)
            ax.axhline(band["z50"] / d, color="C1", lw=1.2, ls="--")
        ax.axhline(0.0, color="0.3", lw=1.5)
        ax.axhline(result["bed_top"] / d, color="0.5", lw=1, ls=":")
    ok = np.isfinite(u) & (counts > 0)
    ax_u.plot(
        u[ok], z_mean[ok], "o-", ms=3, lw=1, color="C0", label=r"$\omega_{grain} / \omega_{plate}$ (bin mean heights)"
    )
    ax_u.plot([0.0], [result["floor_height"] / d], "s", ms=5, color="0.3", label="floor, at rest")
    ax_u.axvline(1.0, color="0.7", lw=0.8)
    if band.get("z10") is not None:
        ax_u.plot(
            [],
            [],
            color="C1",
            lw=6,
            alpha=0.3,
            label=f"band: centre {band['center']:.2f} d, width {band['width']:.2f} d",
        )
    slips = f"floor slip {result['floor_slip']:.2f}, plate slip {result['plate_slip']:.2f}"
    ax_u.set_title(slips, fontsize=8)
    ax_u.set_xlabel("grain angular velocity / plate's")
    ax_u.set_ylabel("height above the floor (grain diameters)")
    lo = min(0.0, np.nanmin(u[ok]) if ok.any() else 0.0)
    ax_u.set_xlim(lo - 0.05, max(1.05, np.nanmax(u[ok]) + 0.05 if ok.any() else 1.05))
    ax_u.legend(fontsize=7, loc="best", framealpha=0.8)
    h = result["bin_width"] / d
    edges = np.r_[z_bin - h / 2, z_bin[-1:] + h / 2] if z_bin.size else np.zeros(1)
    ax_p.plot(np.repeat(phi, 2), np.repeat(edges, 2)[1:-1], color="C2", lw=1.2, label=r"$\phi(z)$ per bin")
    bulk = result.get("bulk") or {}
    if result.get("packing_fraction") is not None:
        ax_p.axhspan(bulk["z_min"] / d, bulk["z_max"] / d, xmax=0.04, color="C2", alpha=0.5, lw=0)

        def shown(key):  # layering needs 2 d of bulk, Q6 bonds: either may be missing
            return "-" if result.get(key) is None else f"{result[key]:.3f}"

        order = (
            f"bulk: $\\phi$ = {shown('packing_fraction')}, layering {shown('layering_amplitude')}, Q6 = {shown('q6')}"
        )
    else:
        order = "no bulk (bed too thin)"
    ax_p.set_title(order, fontsize=8)
    ax_p.set_xlabel("packing fraction")
    ax_p.set_xlim(0.0, max(0.8, np.nanmax(phi) + 0.05))
    ax_p.plot([], [], color="0.5", ls=":", label="plate beads' bottom")
    ax_p.legend(fontsize=7, loc="best", framealpha=0.8)
    top = max(result["bed_top"] / d, np.nanmax(z_bin) if z_bin.size else 1.0)
    ax_u.set_ylim(-0.2, top + 0.3)
    fig.suptitle(title or f"bed profile, {result['n_snapshots']} snapshots", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


@_serialised
def plot_contact_forces(
    x_bed: ArrayLike,
    x_band: ArrayLike,
    loads: ArrayLike | None,
    result: dict,
    path: str | Path,
    *,
    title: str | None = None,
) -> Path:
    """Normal contact forces against the fiber bundle model, two panels.

    Left: P(f/<f>) of the whole bed and of the band under the plate on log-log axes
    (logarithmic bins), with the exponential tails fitted above the mean. Right, semi-log, the
    same bed distribution beside the RFBM fiber loads just before rupture (over their mean)
    and the paper's n(s) ~ exp(-s/<s>), with the distances between them.

    Parameters
    ----------
    x_bed, x_band : array_like
        Normal forces over their snapshot's mean (dimensionless).
    loads : array_like or None
        RFBM loads over their bundle's mean.
    result : dict
        Output of :func:`couette_dem.analysis.contacts.statistics.analyze` (for the fitted rates and distances).
    path : str or Path
        Output PNG file.

    Returns
    -------
    Path
    """
    from couette_dem.analysis.contacts.statistics import log_histogram

    path = Path(path)
    x_bed = np.asarray(x_bed, dtype=float)
    x_band = np.asarray(x_band, dtype=float)
    fig, (ax_l, ax_r) = plt.subplots(1, 2, figsize=(10.0, 4.4), dpi=120)
    styles = {"bed": dict(color="C0", marker="o"), "band": dict(color="C3", marker="s")}
    blocks = (("bed", x_bed, result), ("band", x_band, result.get("band", {})))
    for name, x, res in blocks:
        if x.size < 2:
            continue
        h = log_histogram(x, bins=24, lo=max(1e-3, x[x > 0].min()))
        ok = h["density"] > 0
        nf = res.get("normal_force", {})
        label = f"{name} ({x.size} contacts)"
        if nf.get("tail_rate"):
            ci = nf.get("tail_rate_ci") or [np.nan, np.nan]
            label += f", tail rate {nf['tail_rate']:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]"
        ax_l.loglog(h["centres"][ok], h["density"][ok], ls="none", ms=4, label=label, **styles[name])
        if nf.get("tail_rate"):
            rate = nf["tail_rate"]
            frac = float(np.mean(x > 1))
            xs = np.linspace(1.0, max(2.0, x.max()), 50)
            ax_l.loglog(xs, frac * rate * np.exp(-rate * (xs - 1)), color=styles[name]["color"], lw=1)
    ax_l.set_xlabel("normal force / mean, f/<f>")
    ax_l.set_ylabel("probability density P(f/<f>)")
    ax_l.legend(fontsize=7, loc="lower left", frameon=False)
    ax_l.set_title("P(f/<f>), log bins; lines: exponential tail fits", fontsize=9)
    top = max(4.0, float(np.quantile(x_bed, 0.999)) if x_bed.size else 4.0)
    edges = np.linspace(0.0, top, 31)
    lowest = []
    if x_bed.size:
        d, _ = np.histogram(x_bed, edges, density=True)
        c = 0.5 * (edges[1:] + edges[:-1])
        ax_r.semilogy(c[d > 0], d[d > 0], "o", ms=4, color="C0", label=f"contacts, bed ({x_bed.size})")
        lowest.append(d[d > 0].min())
    rf = result.get("rfbm") or {}
    if loads is not None and np.size(loads):
        loads = np.asarray(loads, dtype=float)
        d, _ = np.histogram(loads, edges, density=True)
        c = 0.5 * (edges[1:] + edges[:-1])
        label = f"RFBM loads before rupture (N={rf.get('n_fibers', '?')}, {rf.get('thresholds', '')})"
        ax_r.semilogy(c[d > 0], d[d > 0], "^", ms=4, color="C2", label=label)
        lowest.append(d[d > 0].min())
    grid = np.linspace(0.0, top, 100)
    ax_r.semilogy(grid, np.exp(-grid), color="k", lw=1, ls="--", label=r"paper: $n(s)\sim e^{-s/\langle s\rangle}$")
    if rf:
        text = (
            f"tails (x - 1 | x > 1), KS distance:\n"
            f"contacts/RFBM {rf['ks_distance']:.3f}, contacts/exp {rf['ks_distance_paper']:.3f}\n"
            f"tail rates: contacts {rf['tail_rate_contacts']['rate']:.2f}, RFBM {rf['tail_rate_loads']['rate']:.2f}\n"
            f"(difference {rf['tail_rate_difference']:.2f} +- {rf['tail_rate_difference_halfwidth']:.2f})"
        )
        # upper right, under the legend: the tails fall away from that corner, the paper's line
        # and the first bins run through the lower left
        ax_r.text(0.98, 0.78, text, transform=ax_r.transAxes, fontsize=7, va="top", ha="right")
    if lowest:
        ax_r.set_ylim(0.2 * min(lowest), 3.0)
    ax_r.set_xlabel("force or load / mean")
    ax_r.set_ylabel("probability density")
    ax_r.legend(fontsize=7, loc="upper right", frameon=False)
    ax_r.set_title("contacts against the fiber bundle model", fontsize=9)
    fig.suptitle(title or "normal contact forces", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def force_network_polydata(pairs: PairContacts) -> pv.PolyData:
    """The contacts of a snapshot as VTK polydata: one line per contact between the two
    centres (m), cell data ``normal_force`` (N), ``force`` (N, vector on atom 1) and ids.

    Parameters
    ----------
    pairs : couette_dem.analysis.contacts.pairs.PairContacts

    Returns
    -------
    pyvista.PolyData
    """
    import pyvista as pv

    n = len(pairs)
    points = np.empty((2 * n, 3))
    points[0::2], points[1::2] = pairs.x1, pairs.x2
    lines = np.column_stack([np.full(n, 2), np.arange(0, 2 * n, 2), np.arange(1, 2 * n, 2)]).ravel()
    mesh = pv.PolyData(points, lines=lines)
    mesh.cell_data["normal_force"] = pairs.normal_force
    mesh.cell_data["force"] = pairs.force
    mesh.cell_data["id1"] = pairs.id1
    mesh.cell_data["id2"] = pairs.id2
    return mesh


def plot_force_network(
    pairs: PairContacts,
    path: str | Path | None,
    *,
    vtk_path: str | Path | None = None,
    title: str | None = None,
    window_size: tuple[int, int] = (1200, 900),
) -> dict:
    """3D picture of the force network: each contact a tube between the two centres, its
    radius and colour growing with the normal force (off-screen rendering, PNG); optionally
    the contacts as ``.vtp`` polydata for ParaView.

    Parameters
    ----------
    pairs : couette_dem.analysis.contacts.pairs.PairContacts
    path : str or Path or None
        PNG to write (None: only the VTK file).
    vtk_path : str or Path, optional
        ``.vtp`` file with one line per contact and the forces as cell data.

    Returns
    -------
    dict
        ``png`` and ``vtp`` paths written, ``n_contacts``.
    """
    import pyvista as pv

    pv.OFF_SCREEN = True
    mesh = force_network_polydata(pairs)
    out = {"png": None, "vtp": None, "n_contacts": len(pairs)}
    if vtk_path is not None:
        mesh.save(str(vtk_path))
        out["vtp"] = str(vtk_path)
    if path is None:
        return out
    f = np.clip(pairs.normal_force, 0.0, None)
    keep = f > 0
    # tubes need point data: every contact has its own two points
    fp = np.repeat(f, 2)
    mesh.point_data["normal_force"] = fp
    sub = mesh.extract_cells(np.flatnonzero(keep)).extract_surface(algorithm=None)
    fmax = float(f.max()) if f.size and f.max() > 0 else 1.0
    d = float(np.median(np.linalg.norm(pairs.branch, axis=1))) if len(pairs) else 1e-3
    tubes = sub.tube(radius=0.02 * d, scalars="normal_force", radius_factor=12.0, n_sides=10, capping=False)
    with _LOCK, pv.vtk_verbosity("off"):  # no 'bad X server connection' before the EGL fallback
        plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        plotter.set_background("white")
        plotter.add_mesh(
            tubes,
            scalars="normal_force",
            cmap="inferno_r",
            clim=[0.0, fmax],
            scalar_bar_args={"title": "normal force (N)", "color": "black", "vertical": True, "fmt": "%.2g"},
        )
        if title:
            plotter.add_text(title, font_size=10, color="black")
        plotter.camera_position = "iso"
        plotter.camera.zoom(1.3)
        plotter.screenshot(str(path))
        plotter.close()
    out["png"] = str(path)
    return out
