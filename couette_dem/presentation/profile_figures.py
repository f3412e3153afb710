"""The figure of a bed profile (PNG): velocity and packing fraction against height."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from couette_dem.presentation.plotting import new_figure, serialised


@serialised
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
    fig, (ax_u, ax_p) = new_figure((7.6, 4.8), 1, 2, sharey=True)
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
    ax_u.set_title(slips)
    ax_u.set_xlabel("grain angular velocity / plate's (-)")
    ax_u.set_ylabel("height above the floor (grain diameters)")
    lo = min(0.0, np.nanmin(u[ok]) if ok.any() else 0.0)
    ax_u.set_xlim(lo - 0.05, max(1.05, np.nanmax(u[ok]) + 0.05 if ok.any() else 1.05))
    ax_u.legend(loc="best", framealpha=0.8)
    h = result["bin_width"] / d
    edges = np.r_[z_bin - h / 2, z_bin[-1:] + h / 2] if z_bin.size else np.zeros(1)
    ax_p.plot(np.repeat(phi, 2), np.repeat(edges, 2)[1:-1], color="C2", lw=1.2, label=r"$\phi(z)$ per bin")
    bulk = result.get("bulk") or {}
    if result.get("packing_fraction") is not None:
        ax_p.axhspan(
            bulk["z_min"] / d,
            bulk["z_max"] / d,
            xmax=0.04,
            color="C2",
            alpha=0.5,
            lw=0,
            label="bulk: heights of phi, Q6",
        )

        def shown(key):  # layering needs 2 d of bulk, Q6 bonds: either may be missing
            return "-" if result.get(key) is None else f"{result[key]:.3f}"

        order = (
            f"bulk: $\\phi$ = {shown('packing_fraction')}, layering {shown('layering_amplitude')}, Q6 = {shown('q6')}"
        )
    else:
        order = "no bulk (bed too thin)"
    ax_p.set_title(order)
    ax_p.set_xlabel("packing fraction (-)")
    ax_p.set_xlim(0.0, max(0.8, np.nanmax(phi) + 0.05))
    ax_p.plot([], [], color="0.5", ls=":", label="plate beads' bottom")
    ax_p.legend(loc="best", framealpha=0.8)
    top = max(result["bed_top"] / d, np.nanmax(z_bin) if z_bin.size else 1.0)
    ax_u.set_ylim(-0.2, top + 0.3)
    fig.suptitle(title or f"bed profile, {result['n_snapshots']} snapshots")
    fig.savefig(path)
    return path
