"""Figures of the contact forces: their distributions against the fiber bundle model (PNG,
matplotlib) and the force network in 3D (PNG, pyvista off screen; VTK polydata for ParaView)."""

from __future__ import annotations

from contextlib import AbstractContextManager
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike

from couette_dem.presentation.plotting import LOCK, NOTE_SIZE, new_figure, serialised

if TYPE_CHECKING:  # annotations only: pyvista is loaded when a network is drawn
    import pyvista as pv

    from couette_dem.analysis.contacts.pairs import PairContacts


@serialised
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
    from couette_dem.analysis.contacts.distribution import log_histogram

    path = Path(path)
    x_bed = np.asarray(x_bed, dtype=float)
    x_band = np.asarray(x_band, dtype=float)
    fig, (ax_l, ax_r) = new_figure((10.0, 4.4), 1, 2)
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
    ax_l.set_xlabel("normal force / mean, f/<f> (-)")
    ax_l.set_ylabel("probability density P(f/<f>) (-)")
    ax_l.legend(loc="lower left", frameon=False)
    ax_l.set_title("P(f/<f>), log bins; lines: exponential tail fits")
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
        ax_r.text(0.98, 0.78, text, transform=ax_r.transAxes, fontsize=NOTE_SIZE, va="top", ha="right")
    if lowest:
        ax_r.set_ylim(0.2 * min(lowest), 3.0)
    ax_r.set_xlabel("force or load / mean (-)")
    ax_r.set_ylabel("probability density (-)")
    ax_r.legend(loc="upper right", frameon=False)
    ax_r.set_title("contacts against the fiber bundle model")
    fig.suptitle(title or "normal contact forces")
    fig.savefig(path)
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
    out: dict[str, Any] = {"png": None, "vtp": None, "n_contacts": len(pairs)}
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
    sub = mesh.extract_cells(np.flatnonzero(keep).tolist()).extract_surface(algorithm=None)
    fmax = float(f.max()) if f.size and f.max() > 0 else 1.0
    d = float(np.median(np.linalg.norm(pairs.branch, axis=1))) if len(pairs) else 1e-3
    tubes = sub.tube(radius=0.02 * d, scalars="normal_force", radius_factor=12.0, n_sides=10, capping=False)
    quiet = cast("AbstractContextManager[object]", pv.vtk_verbosity("off"))
    with LOCK, quiet:  # no 'bad X server connection' before the EGL fallback
        plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        plotter.background_color = pv.Color("white")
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
