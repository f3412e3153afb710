"""The figures of a study (PNG): Fig. 2 of Dalton et al. against the drive and the plate-edge
velocity, the friction law of the dynamic torque (the inset of Fig. 2), Fig. 1's slow and fast
distributions, and the Mohr-Coulomb line of the static torque against the plate weight."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

from couette_dem.analysis.torque.friction import OMEGA_C, fit_friction_law, fit_power_law, friction_law
from couette_dem.analysis.torque.regimes import PAPER_EDGE_VELOCITY_C
from couette_dem.common.errors import InputDataError
from couette_dem.presentation.plotting import log_x_at, new_figure, serialised
from couette_dem.presentation.trace_figures import _pdfs
from couette_dem.stats.fits import fit_gaussian, fit_shifted_lognormal, reflect_lognormal
from couette_dem.stats.shape import GAUSSIAN_SKEWNESS

__all__ = ["plot_fig1", "plot_fig2", "plot_friction", "plot_mohr_coulomb"]

_MARKERS = "os^vD<>"
#: shading of the omega_c brackets of the criteria of :func:`couette_dem.analysis.torque.regimes.omega_c_estimate`
_BRACKET_COLOURS = {"f0": "C1", "skewness": "C2", "slips": "C4"}


def _col(rows: list[dict], key: str) -> np.ndarray:
    """The column ``key`` of ``rows`` as floats, NaN where None or missing."""
    return np.array([np.nan if r.get(key) is None else r[key] for r in rows], dtype=float)


def _asym(value: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Asymmetric error bars (2, n) from an interval; 0 where a bound is missing."""
    lo = np.where(np.isfinite(low), value - low, 0.0)
    hi = np.where(np.isfinite(high), high - value, 0.0)
    return np.vstack([np.clip(lo, 0.0, None), np.clip(hi, 0.0, None)])


def _edge_velocity(rows: list[dict]) -> np.ndarray:
    v = _col(rows, "plate_edge_velocity")
    derived = _col(rows, "omega") * _col(rows, "effective_radius")
    return np.where(np.isfinite(v), v, derived)


#: the marker of each shape verdict in Fig. 2 (filled: the skew's sign decided, open: not)
VERDICT_MARKERS = {"lognormal": "^", "reflected_lognormal": "v", "gaussian": "o", "undecided": "X"}


def _verdict_marks(ax: Any, x: np.ndarray, y: np.ndarray, pts: list[dict], colour: str) -> None:
    """A marker per point for its shape verdict, filled where the sign of the skew is decided."""
    for xi, yi, r in zip(x, y, pts):
        if not (np.isfinite(xi) and np.isfinite(yi)):
            continue
        marker = VERDICT_MARKERS.get(r.get("preferred") or "undecided", "X")
        decided = r.get("skew_sign") in ("positive", "negative")
        face = colour if decided else "white"
        ax.plot(xi, yi, marker=marker, ms=7, mec=colour, mfc=face, ls="none", zorder=3)


def _fig2_curve(axes: np.ndarray, x: np.ndarray, pts: list[dict], style: dict) -> None:
    """One spring's curves in one column of Fig. 2 (mean; f0 and f_max; skewness), each point
    marked by its verdict."""
    mean = _col(pts, "mean_torque")
    band_lo, band_hi = _col(pts, "mean_torque_low"), _col(pts, "mean_torque_high")
    line = axes[0].errorbar(x, mean, yerr=_col(pts, "std_torque"), capsize=3, **style)
    colour = line[0].get_color()
    if np.any(np.isfinite(band_lo) & np.isfinite(band_hi)):
        axes[0].fill_between(x, band_lo, band_hi, color=colour, alpha=0.2, lw=0)
    _verdict_marks(axes[0], x, mean, pts, colour)
    plain = {**style, "label": None, "color": colour}
    for key in ("lognormal_f0", "ceiling_f_max"):
        bound = _col(pts, key)
        err = _asym(bound, _col(pts, f"{key}_low"), _col(pts, f"{key}_high"))
        axes[1].errorbar(x, bound, yerr=err, capsize=3, **{**plain, "ls": "-" if key == "lognormal_f0" else ":"})
        _verdict_marks(axes[1], x, bound, pts, colour)
    skew = _col(pts, "skewness")
    axes[2].errorbar(
        x, skew, yerr=_asym(skew, _col(pts, "skewness_low"), _col(pts, "skewness_high")), capsize=3, **plain
    )
    _verdict_marks(axes[2], x, skew, pts, colour)


def _shade_brackets(axes: np.ndarray, omega_c: dict | None, velocity: bool) -> None:
    """The pooled omega_c brackets of :func:`omega_c_estimate`, shaded on each panel of a column
    (criteria with the same bracket share one shading)."""
    if not omega_c:
        return
    pre = "plate_edge_velocity" if velocity else "omega"
    spans: dict[tuple[float, float], list[str]] = {}
    for name, crit in omega_c.get("pooled", {}).get("criteria", {}).items():
        lo, hi = crit.get(f"{pre}_low"), crit.get(f"{pre}_high")
        if crit.get("transition") and lo is not None and hi is not None:
            spans.setdefault((lo, hi), []).append(name)
    for (lo, hi), names in spans.items():
        for k, ax in enumerate(axes):
            label = f"omega_c bracket ({', '.join(names)})" if k == 0 else None
            ax.axvspan(lo, hi, color=_BRACKET_COLOURS.get(names[0], "0.5"), alpha=0.15, lw=0, label=label)


@serialised
def plot_fig2(rows: list[dict], path: str | Path, *, title: str | None = None, omega_c: dict | None = None) -> Path:
    """Fig. 2 of Dalton et al. for a study: mean |f_r|, f0 and skewness against omega0 (left)
    and against the plate-edge velocity (right), one curve per spring constant.

    Parameters
    ----------
    rows : list of dict
        Rows of a sweep: ``omega`` (rad/s), ``plate_edge_velocity`` (m/s; else omega times
        ``effective_radius``, m), ``spring_constant`` (N m/rad), ``mean_torque`` with
        ``std_torque`` (bars) and ``mean_torque_low``/``_high`` (band), ``lognormal_f0`` with
        ``_low``/``_high``, ``skewness`` with ``_low``/``_high`` (torques in N m). None values
        are left out; failed rows are skipped.
    path : str or Path
        Output PNG file.
    title : str, optional
    omega_c : dict, optional
        :func:`couette_dem.analysis.torque.regimes.omega_c_estimate` of the rows: its pooled
        brackets are shaded.

    Returns
    -------
    Path
    """
    path = Path(path)
    rows = [r for r in rows if r.get("status") != "failed" and r.get("omega") is not None]
    fig, axes = new_figure((10.0, 8.0), 3, 2, sharex="col")
    kappas = sorted({r.get("spring_constant") for r in rows}, key=lambda k: (k is None, k or 0.0))
    for kappa in kappas:
        pts = sorted((r for r in rows if r.get("spring_constant") == kappa), key=lambda r: r["omega"])
        name = "kappa = ?" if kappa is None else f"kappa = {kappa:g} N m/rad"
        style = dict(marker=None, lw=1, label=name)
        _fig2_curve(axes[:, 0], _col(pts, "omega"), pts, style)
        _fig2_curve(axes[:, 1], _edge_velocity(pts), pts, style)
    _shade_brackets(axes[:, 0], omega_c, velocity=False)
    _shade_brackets(axes[:, 1], omega_c, velocity=True)
    for verdict, marker in VERDICT_MARKERS.items():
        axes[0, 0].plot([], [], marker=marker, ls="none", mec="k", mfc="k", label=verdict)
    axes[0, 0].plot([], [], marker="o", ls="none", mec="k", mfc="white", label="open: skew's sign undecided")
    for ax in axes[:, 1]:
        ax.axvline(PAPER_EDGE_VELOCITY_C, color="k", ls="--", lw=1)
    axes[0, 1].plot(
        [], [], "k--", lw=1, label=f"paper's omega_c (0.1 rad/s at r_eff 0.144 m): {PAPER_EDGE_VELOCITY_C:.3g} m/s"
    )
    for ax in axes[2]:
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.axhline(GAUSSIAN_SKEWNESS, color="0.5", lw=0.6, ls=":")
    for col in range(2):
        axes[0, col].set_ylabel("mean |f_r| (N m)\nbars: std, band: interval")
        axes[1, col].set_ylabel("rigidity f0 (solid)\nceiling f_max (dotted) (N m)")
        axes[2, col].set_ylabel(f"skewness (-)\n(dotted: Gaussian limit {GAUSSIAN_SKEWNESS})")
    axes[2, 0].set_xlabel("drive omega0 (rad/s)")
    axes[2, 1].set_xlabel("plate-edge velocity omega0 r_eff (m/s)")
    log_x_at(axes[2, 0], _col(rows, "omega"))
    log_x_at(axes[2, 1], _edge_velocity(rows))
    for ax in axes[2]:  # a tick per drive: slanted, so that eight or more do not run together
        ax.tick_params(axis="x", labelrotation=35)
    bounds = np.concatenate([_col(rows, "lognormal_f0"), _col(rows, "ceiling_f_max")])
    bounds = bounds[np.isfinite(bounds)]
    if bounds.size:  # the values, not their intervals, set the scale: an interval may reach far
        pad = max(0.25 * float(np.ptp(bounds)), 0.1 * float(np.max(np.abs(bounds))))
        for ax in axes[1]:
            ax.set_ylim(float(bounds.min()) - pad, float(bounds.max()) + pad)
    n_f0 = sum(r.get("lognormal_f0") is not None for r in rows)
    n_max = sum(r.get("ceiling_f_max") is not None for r in rows)
    for ax in axes[1]:
        ax.set_title(f"f0 at {n_f0}, f_max at {n_max} of {len(rows)} points", loc="left")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    extra = axes[0, 1].get_legend_handles_labels()
    seen = set(labels)
    for h, lab in zip(*extra):
        if lab not in seen:
            handles.append(h)
            labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncol=min(4, max(1, len(labels))), frameon=False)
    fig.suptitle(title or "torque statistics against the drive (Fig. 2 of Dalton et al.)")
    fig.savefig(path)
    return path


def _law_labels(law: dict | None, power: dict | None, omega_c: float) -> tuple[str, str]:
    if law is None:
        law_label = "eq. 3: not fittable"
    else:
        law_label = (
            f"eq. 3: f0 = {law['f0']:.3g} N m, gamma = {law['gamma']:.3g} N m s/rad, "
            f"w_f = {law['w_f']:.3g} rad/s ({law['n_points']} points)"
        )
    if power is None:
        power_label = f"power law above {omega_c:.3g} rad/s: not fittable"
    else:
        power_label = (
            f"f_d - {power['f0']:.3g} N m = {power['prefactor']:.3g} v^({power['exponent']:.2f} "
            f"± {power['exponent_std']:.2f}) above {omega_c:.3g} rad/s ({power['n_points']} points)"
        )
    return law_label, power_label


@serialised
def plot_friction(points: list[dict], path: str | Path, *, omega_c: float | None = None) -> Path:
    """The friction law of the dynamic torque (inset of Fig. 2): f_d against the plate velocity,
    pooled over points, with eq. 3 and the power law above omega_c fitted to the pooled data.

    Parameters
    ----------
    points : list of dict
        Each with ``dynamic_velocity`` (array, plate angular velocity at the dynamic points,
        rad/s), ``dynamic_torque`` (array, f_d there, N m) and ``label`` (str).
    path : str or Path
        Output PNG file.
    omega_c : float, optional
        Critical velocity (rad/s) above which the power law is fitted; default the paper's
        :data:`couette_dem.analysis.torque.friction.OMEGA_C` (0.1 rad/s; for a scaled cell pass
        :func:`couette_dem.analysis.torque.friction.scaled_omega_c`).

    Returns
    -------
    Path
    """
    path = Path(path)
    w_c = OMEGA_C if omega_c is None else float(omega_c)
    fig, ax = new_figure((7.0, 5.0))
    vs, fs = [], []
    for k, pt in enumerate(points):
        v = np.asarray(pt.get("dynamic_velocity", []), dtype=float)
        f = np.asarray(pt.get("dynamic_torque", []), dtype=float)
        keep = np.isfinite(v) & np.isfinite(f) & (v > 0) & (f > 0)
        vs.append(v[keep])
        fs.append(f[keep])
        ax.plot(v[keep], f[keep], _MARKERS[k % len(_MARKERS)], ms=3, alpha=0.6, label=f"{pt.get('label', k)}")
    v_all = np.concatenate(vs) if vs else np.array([])
    f_all = np.concatenate(fs) if fs else np.array([])
    law = fit_friction_law(v_all, f_all)
    power = fit_power_law(v_all, f_all, w_c)
    law_label, power_label = _law_labels(law, power, w_c)
    if v_all.size:
        grid = np.geomspace(v_all.min(), v_all.max(), 300)
        if law is not None:
            ax.plot(grid, friction_law(grid, law["f0"], law["gamma"], law["w_f"]), "k-", lw=1.8, label=law_label)
        if power is not None:
            g = grid[grid > w_c]
            ax.plot(g, power["f0"] + power["prefactor"] * g ** power["exponent"], "r--", lw=1.8, label=power_label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.margins(0.05, 0.1)
        if v_all.max() < 100.0 * v_all.min():  # under 2 decades matplotlib's minor labels collide
            ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
            ax.xaxis.set_major_formatter(FormatStrFormatter("%.3g"))
            ax.xaxis.set_minor_formatter(NullFormatter())
        if f_all.max() < 30.0 * f_all.min():  # under ~1.5 decades: label the minor ticks too
            ax.yaxis.set_major_formatter(FormatStrFormatter("%.3g"))
            ax.yaxis.set_minor_formatter(FormatStrFormatter("%.3g"))
        else:
            ax.yaxis.set_minor_formatter(NullFormatter())
    if law is None:
        ax.plot([], [], "k-", label=law_label)
    if power is None:
        ax.plot([], [], "r--", label=power_label)
    ax.axvline(w_c, color="0.5", ls=":", lw=1, label=f"omega_c = {w_c:.3g} rad/s")
    ax.set_xlabel("plate velocity theta-dot (rad/s)")
    ax.set_ylabel("dynamic torque f_d (N m)")
    ax.set_title(f"friction law of the dynamic torque, {v_all.size} points pooled")
    ax.legend(loc="best")
    fig.savefig(path)
    return path


def _fig1_panel(ax: Any, sample: dict) -> None:
    """One semi-log histogram of |f_r| with its log-normal, reflected log-normal and Gaussian fits
    (a skewed fit at its Gaussian limit is not drawn: it is the Gaussian)."""
    x = np.abs(np.asarray(sample.get("reaction_torque", []), dtype=float))
    x = x[np.isfinite(x)]
    verdict = sample.get("preferred")
    ax.set_title(f"{sample.get('label', '')}" + (f" (shape: {verdict})" if verdict else ""))
    ax.set_xlabel("torque magnitude |f_r| (N m)")
    ax.set_ylabel("probability density (1/(N m))")
    if x.size < 2 or np.ptp(x) == 0:
        ax.text(0.5, 0.5, f"{x.size} samples: nothing to histogram", transform=ax.transAxes, ha="center")
        return
    dens, edges = np.histogram(x, bins=int(np.clip(np.sqrt(x.size), 10, 60)), density=True)
    centres = 0.5 * (edges[1:] + edges[:-1])
    ax.semilogy(centres[dens > 0], dens[dens > 0], "o", ms=3.5, color="0.3", label=f"|f_r| ({x.size} samples)")
    fits: dict = {}
    try:
        fits["lognormal"] = fit_shifted_lognormal(x)
        fits["reflected_lognormal"] = reflect_lognormal(fit_shifted_lognormal(-x))
        fits["gaussian"] = fit_gaussian(x)
    except InputDataError as err:
        ax.plot([], [], " ", label=f"not fitted: {err}")
    span = edges[-1] - edges[0]
    grid = np.linspace(edges[0] - 0.1 * span, edges[-1] + 0.1 * span, 400)
    styles = {
        "lognormal": {"color": "C3", "lw": 2},
        "reflected_lognormal": {"color": "C2", "lw": 2, "ls": "-."},
        "gaussian": {"color": "C0", "lw": 1.5, "ls": "--"},
    }
    for key, label, pdf in _pdfs(grid, fits):
        ax.semilogy(grid, np.where(pdf > 0, pdf, np.nan), label=label, **styles[key])
    positive = dens[dens > 0]
    ax.set_ylim(0.3 * positive.min(), 30.0 * positive.max())  # room above the data for the legend
    ax.legend(loc="upper right", frameon=False)


@serialised
def plot_fig1(slow: dict, fast: dict, path: str | Path) -> Path:
    """Fig. 1 of Dalton et al. (its inset): the distributions of |f_r| of a slow (stick-slip) and
    a fast (sliding) point on semi-log axes, each with its shifted log-normal (eq. 2) and Gaussian fits.

    Parameters
    ----------
    slow, fast : dict
        ``reaction_torque`` (array of |f_r|, N m), ``label`` (str) and optionally ``preferred``
        (the shape verdict, shown in the panel's title).
    path : str or Path
        Output PNG file.

    Returns
    -------
    Path
    """
    path = Path(path)
    fig, axes = new_figure((11.0, 4.6), 1, 2)
    _fig1_panel(axes[0], slow)
    _fig1_panel(axes[1], fast)
    fig.suptitle("distribution of the reaction torque, slow and fast drive (Fig. 1 of Dalton et al.)")
    fig.savefig(path)
    return path


def _interval(value: float | None, low: float | None, high: float | None, digits: int = 3) -> str:
    if value is None:
        return "n/a"
    if low is None or high is None:
        return f"{value:.{digits}g}"
    return f"{value:.{digits}g} [{low:.{digits}g}, {high:.{digits}g}]"


@serialised
def plot_mohr_coulomb(rows: list[dict], fit: dict, path: str | Path) -> Path:
    """The Mohr-Coulomb check: the mean static torque (with its interval) against the plate weight
    M g, with the line of :func:`couette_dem.analysis.torque.regimes.mohr_coulomb` and its band.

    Parameters
    ----------
    rows : list of dict
        The rows that were fitted: ``plate_mass`` (kg), ``static_torque_mean`` with
        ``static_torque_mean_low``/``_high`` (N m); rows without a static torque are counted.
    fit : dict
        :func:`couette_dem.analysis.torque.regimes.mohr_coulomb` of ``rows``.
    path : str or Path
        Output PNG file.

    Returns
    -------
    Path
    """
    path = Path(path)
    pts = [r for r in rows if r.get("static_torque_mean") is not None and r.get("plate_mass") is not None]
    pts = [r for r in pts if r.get("status") != "failed"]
    w = np.array(fit["points"]["weight"], dtype=float)
    f = np.array(fit["points"]["static_torque"], dtype=float)
    lo, hi = _col(pts, "static_torque_mean_low"), _col(pts, "static_torque_mean_high")
    fig, ax = new_figure((7.0, 5.0))
    yerr = _asym(f, lo, hi) if len(pts) == f.size else None
    ax.errorbar(w, f, yerr=yerr, fmt="o", capsize=3, color="C0", label=f"mean static torque f_s ({f.size} weights)")
    grid = np.linspace(0.0, 1.08 * w.max(), 200)
    cov = np.asarray(fit["covariance"], dtype=float)
    line = fit["slope"] * grid + fit["intercept"]
    half = fit["quantile"] * np.sqrt(np.clip(cov[0, 0] * grid**2 + 2 * cov[0, 1] * grid + cov[1, 1], 0.0, None))
    zero = "yes" if fit["intercept_is_zero"] else "no"
    label = (
        f"slope = {_interval(fit['slope'], fit['slope_low'], fit['slope_high'])} m\n"
        f"intercept = {_interval(fit['intercept'], fit['intercept_low'], fit['intercept_high'])} N m"
        f" (zero within interval: {zero})"
    )
    if fit.get("mu_eff") is not None:
        label += f"\nmu_eff = slope / r_eff = {_interval(fit['mu_eff'], fit['mu_eff_low'], fit['mu_eff_high'])}"
    ax.plot(grid, line, "k-", lw=1.5, label=label)
    ax.fill_between(grid, line - half, line + half, color="0.6", alpha=0.3, lw=0, label=f"{fit['confidence']:.0%} band")
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlim(0.0, grid[-1])
    ax.set_xlabel("plate weight M g (N)")
    ax.set_ylabel("mean static torque f_s (N m)")
    note = f"; {fit['skipped']} point(s) without slips left out" if fit.get("skipped") else ""
    red = fit.get("reduced_chi2")
    spread = f"chi2/dof = {red:.3g}" if red is not None else f"residual std = {fit['residual_std']:.3g} N m"
    ax.set_title(f"Mohr-Coulomb check ({fit['method']} least squares, {spread}{note})")
    ax.legend(loc="upper left")
    fig.savefig(path)
    return path
