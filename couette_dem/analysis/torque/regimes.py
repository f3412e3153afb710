"""The regimes of a study: the Mohr-Coulomb check of the static torque and the critical drive
omega_c where the log-normal (stick-slip) regime ends.

Mohr-Coulomb (Dalton et al., "The system displays proportionality between the average static
torque and the plate weight"): the mean static torque f_s (N m) of each plate weight
W = M g (N) lies on a line through the origin, ``f_s = mu_eff r_eff W``; :func:`mohr_coulomb`
fits the line with its intercept free and says whether the intercept is zero within its interval.

omega_c (Fig. 2): the rigidity f0 and the skewness peak and then vanish at omega_c ~ 0.1 rad/s
(the paper's cell, r_eff 0.1438 m, i.e. a plate-edge velocity of ~0.0144 m/s), above which the
plate slides continuously. :func:`omega_c_estimate` brackets the end of the regime by three
criteria (f0 present, skewness above the Gaussian limit, slips) from the rows of a sweep.

Rows are dicts of a sweep's table (None where undefined); rows with ``status == "failed"`` are
left out.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np
from scipy import stats as sps

from couette_dem.common.errors import ConfigError
from couette_dem.geometry.constants import GRAVITY, effective_radius
from couette_dem.stats.shape import GAUSSIAN_SKEWNESS

__all__ = ["PAPER_EDGE_VELOCITY_C", "PAPER_OMEGA_C", "mohr_coulomb", "omega_c_estimate"]

#: the paper's critical drive velocity, rad/s
PAPER_OMEGA_C = 0.1
#: effective radius of the paper's cell (radii 0.10 and 0.18 m), m
PAPER_EFFECTIVE_RADIUS = effective_radius(0.10, 0.18)
#: the paper's omega_c as a plate-edge velocity, m/s (~0.0144)
PAPER_EDGE_VELOCITY_C = PAPER_OMEGA_C * PAPER_EFFECTIVE_RADIUS
#: z of a 95 % normal interval: the half-width of a row's interval of the mean over this is its standard error
Z95 = 1.96
#: fewest plate weights for the Mohr-Coulomb line
MIN_MC_POINTS = 3


def _num(value) -> float | None:
    """``value`` as a finite float, or None."""
    if value is None:
        return None
    try:
        out = float(value)
    except (TypeError, ValueError):
        return None
    return out if math.isfinite(out) else None


def _usable(rows: Iterable[dict]) -> list[dict]:
    return [r for r in rows if r.get("status") != "failed"]


def _standard_error(row: dict) -> float | None:
    """Standard error of the row's mean static torque from its interval, N m (None when absent)."""
    lo, hi = _num(row.get("static_torque_mean_low")), _num(row.get("static_torque_mean_high"))
    if lo is None or hi is None or hi <= lo:
        return None
    return 0.5 * (hi - lo) / Z95


def _line_fit(w: np.ndarray, f: np.ndarray, se: np.ndarray | None, confidence: float) -> dict:
    """Weighted (``se`` given) or ordinary least squares of ``f = slope w + intercept``."""
    n = w.size
    dof = n - 2
    x = np.column_stack([w, np.ones(n)])
    sig = se if se is not None else np.ones(n)
    xw = x / sig[:, None]
    cov = np.linalg.inv(xw.T @ xw)
    beta = cov @ (xw.T @ (f / sig))
    res = f - x @ beta
    chi2 = float(np.sum((res / sig) ** 2))
    red = chi2 / dof if dof > 0 else math.nan
    alpha = 0.5 + 0.5 * confidence
    if se is None:
        cov = cov * red
        q = float(sps.t.ppf(alpha, dof))
        how = "ordinary least squares, residual variance, t intervals"
    elif red > 1.0:
        cov = cov * red
        q = float(sps.t.ppf(alpha, dof))
        how = "weighted least squares, covariance scaled by the reduced chi-square (> 1), t intervals"
    else:
        q = float(sps.norm.ppf(alpha))
        how = "weighted least squares, covariance from the standard errors (reduced chi-square <= 1), normal intervals"
    if se is None:  # no standard errors: no chi-square, only the scatter of the residuals
        chi2, red = math.nan, math.nan
    out = {"beta": beta, "cov": cov, "chi2": chi2, "dof": dof, "reduced_chi2": red, "quantile": q, "interval": how}
    return out | {"residual_std": float(np.sqrt(np.sum(res**2) / dof))}


def _mu_eff(rows: list[dict], slope: float, slope_ci: list[float]) -> dict:
    radii = {_num(r.get("effective_radius")) for r in rows}
    if len(radii) != 1 or None in radii:
        note = "rows carry no effective_radius" if None in radii else "rows carry different effective radii"
        return {"mu_eff": None, "mu_eff_low": None, "mu_eff_high": None, "effective_radius": None, "mu_eff_note": note}
    r = radii.pop()
    assert r is not None
    return {
        "mu_eff": slope / r,
        "mu_eff_low": slope_ci[0] / r,
        "mu_eff_high": slope_ci[1] / r,
        "effective_radius": r,
        "mu_eff_note": "slope / effective_radius",
    }


def mohr_coulomb(rows: list[dict], *, confidence: float = 0.95) -> dict:
    """The Mohr-Coulomb check: the mean static torque against the plate weight, fitted by a line.

    Parameters
    ----------
    rows : list of dict
        Rows of a sweep over plate masses: ``plate_mass`` (kg), ``static_torque_mean`` (N m, None
        when the point had no slip), ``static_torque_mean_low``/``_high`` (N m, the interval of
        that mean, taken as a 95 % interval: standard error = half-width / 1.96) and optionally
        ``effective_radius`` (m). Rows without a static torque are skipped and counted.
    confidence : float
        Two-sided level of the intervals, in (0, 1).

    Returns
    -------
    dict
        ``slope`` (m, i.e. N m of static torque per N of weight) and ``intercept`` (N m), each
        with ``_std``, ``_low`` and ``_high``; ``intercept_is_zero`` (the interval of the
        intercept contains 0); ``intercept_weight`` (N) = intercept / slope, the weight whose
        friction the intercept is, with ``_low``/``_high`` (delta method);
        ``mu_eff`` = slope / r_eff (dimensionless) with ``mu_eff_low``/
        ``_high``, ``effective_radius`` (m) and ``mu_eff_note`` (None values when the rows carry
        no single effective radius); ``covariance`` [[var slope, cov], [cov, var intercept]]
        (m^2, N m^2, (N m)^2) and ``quantile`` (the multiplier of the standard errors in the
        intervals) for the confidence band; ``chi2``, ``dof``, ``reduced_chi2`` (None for the
        ordinary fit), ``residual_std`` (N m); ``method``
        ("weighted" when every point has an interval, else "ordinary") and ``interval`` (how the
        intervals were made); ``n_points``, ``skipped``, ``confidence``; ``points``: {"point",
        "weight" (N), "static_torque" (N m), "se" (N m or None)} of the points used.

    Raises
    ------
    ConfigError
        Fewer than 3 usable points, or ``confidence`` outside (0, 1).
    """
    if not 0.0 < confidence < 1.0:
        raise ConfigError("confidence", confidence, "must lie in (0, 1)")
    used, skipped = [], 0
    for row in _usable(rows):
        if _num(row.get("static_torque_mean")) is None or _num(row.get("plate_mass")) is None:
            skipped += 1
            continue
        used.append(row)
    if len(used) < MIN_MC_POINTS:
        raise ConfigError(
            "points",
            len(used),
            f"the Mohr-Coulomb line needs at least 3 plate weights with slips ({skipped} rows without a static torque)",
        )
    w = np.array([float(r["plate_mass"]) * GRAVITY for r in used])
    f = np.array([float(r["static_torque_mean"]) for r in used])
    ses = [_standard_error(r) for r in used]
    weighted = all(s is not None and s > 0 for s in ses)
    se = np.array(ses, dtype=float) if weighted else None
    if np.ptp(w) <= 0:
        raise ConfigError("plate_mass", sorted({r["plate_mass"] for r in used}), "at least 2 distinct plate weights")
    fit = _line_fit(w, f, se, confidence)
    (slope, intercept), cov, q = fit["beta"], fit["cov"], fit["quantile"]
    s_std, i_std = math.sqrt(max(cov[0, 0], 0.0)), math.sqrt(max(cov[1, 1], 0.0))
    slope_ci = [float(slope - q * s_std), float(slope + q * s_std)]
    icpt_ci = [float(intercept - q * i_std), float(intercept + q * i_std)]
    # the intercept as a weight at the line's friction, N: its variance by the delta method
    w0 = float(intercept / slope) if slope > 0 else math.nan
    w0_var = (cov[1, 1] - 2 * w0 * cov[0, 1] + w0**2 * cov[0, 0]) / slope**2 if slope > 0 else math.nan
    w0_std = math.sqrt(max(w0_var, 0.0))
    return {
        "slope": float(slope),
        "slope_std": s_std,
        "slope_low": slope_ci[0],
        "slope_high": slope_ci[1],
        "intercept": float(intercept),
        "intercept_std": i_std,
        "intercept_low": icpt_ci[0],
        "intercept_high": icpt_ci[1],
        "intercept_is_zero": bool(icpt_ci[0] <= 0.0 <= icpt_ci[1]),
        "intercept_weight": _num(w0),
        "intercept_weight_low": _num(w0 - q * w0_std),
        "intercept_weight_high": _num(w0 + q * w0_std),
        **_mu_eff(used, float(slope), slope_ci),
        "covariance": [[float(c) for c in line] for line in cov],
        "quantile": q,
        "chi2": _num(fit["chi2"]),
        "dof": fit["dof"],
        "reduced_chi2": _num(fit["reduced_chi2"]),
        "residual_std": fit["residual_std"],
        "method": "weighted" if weighted else "ordinary",
        "interval": fit["interval"],
        "n_points": len(used),
        "skipped": skipped,
        "confidence": confidence,
        "points": {
            "point": [r.get("point") for r in used],
            "weight": w.tolist(),
            "static_torque": f.tolist(),
            "se": None if se is None else se.tolist(),
        },
    }


# --- omega_c -------------------------------------------------------------------------------


def _in_f0(row: dict) -> bool | None:
    """f0 present (log-normal with a rigidity): in the regime; None without statistics."""
    if row.get("lognormal_f0") is not None:
        return True
    has_stats = row.get("mean_torque") is not None or row.get("preferred") is not None
    return False if has_stats else None


def _in_skewness(row: dict) -> bool | None:
    """Skewness interval above 0 and skewness >= GAUSSIAN_SKEWNESS: in; else out; None when unknown."""
    g = _num(row.get("skewness"))
    if g is None:
        return None
    low = _num(row.get("skewness_low"))
    above_zero = low > 0.0 if low is not None else g > 0.0
    return bool(above_zero and g >= GAUSSIAN_SKEWNESS)


def _in_slips(row: dict) -> bool | None:
    n = row.get("n_slips")
    return None if n is None else bool(n > 0)


#: criterion name -> (is the row in the stick-slip / log-normal regime, what "in" means)
CRITERIA: dict[str, tuple[Callable[[dict], bool | None], str]] = {
    "f0": (_in_f0, "rigidity f0 present"),
    "skewness": (_in_skewness, f"skewness interval above 0 and skewness >= {GAUSSIAN_SKEWNESS}"),
    "slips": (_in_slips, "at least one slip"),
}


def _edge_velocity(row: dict) -> float | None:
    v = _num(row.get("plate_edge_velocity"))
    if v is None:
        w, r = _num(row.get("omega")), _num(row.get("effective_radius"))
        v = w * r if w is not None and r is not None else None
    return v if v is not None and v > 0 else None


def _bracket(xs: list[float], flags: list[bool]) -> dict:
    """The bracket [largest x in the regime, smallest x above it out of it] and its centre."""
    ins = [x for x, f in zip(xs, flags) if f]
    outs = [x for x, f in zip(xs, flags) if not f]
    out: dict = {"low": None, "high": None, "c": None, "log10_half_width": None}
    if not ins:
        out["high"] = min(outs) if outs else None
        return out
    low = max(ins)
    above = [x for x in outs if x > low]
    out["low"] = low
    if above:
        high = min(above)
        out.update(high=high, c=math.sqrt(low * high), log10_half_width=0.5 * math.log10(high / low))
    return out


def _criterion(rows: list[dict], name: str) -> dict:
    test, meaning = CRITERIA[name]
    flags = [(r, test(r)) for r in rows]
    known = [(r, f) for r, f in flags if f is not None]
    om = _bracket([float(r["omega"]) for r, _ in known], [bool(f) for _, f in known])
    with_v = [(v, f) for (r, f) in known if (v := _edge_velocity(r)) is not None]
    ve = _bracket([v for v, _ in with_v], [bool(f) for _, f in with_v])
    n_in = sum(bool(f) for _, f in known)
    n_out = len(known) - n_in
    transition = om["c"] is not None
    if not known:
        note = f"no point has the data for this criterion ({meaning})"
    elif n_out == 0 or (om["low"] is not None and om["high"] is None):
        note = f"no transition in the data: all points in the regime ({meaning}) up to omega = {om['low']:g} rad/s"
        note += "" if n_out == 0 else f" (the {n_out} points out of it lie below)"
    elif n_in == 0:
        note = f"no transition in the data: no point in the regime ({meaning}) down to omega = {om['high']:g} rad/s"
    else:
        note = f"omega_c between {om['low']:g} and {om['high']:g} rad/s ({meaning} below)"
    below_out = sum(1 for r, f in known if not f and om["low"] is not None and float(r["omega"]) <= om["low"])
    if transition and below_out:
        note += f"; not monotone: {below_out} points at or below the bracket are out of the regime"
    return {
        "meaning": meaning,
        "transition": transition,
        "omega_low": om["low"],
        "omega_high": om["high"],
        "omega_c": om["c"],
        "log10_half_width": om["log10_half_width"],
        "plate_edge_velocity_low": ve["low"],
        "plate_edge_velocity_high": ve["high"],
        "plate_edge_velocity_c": ve["c"],
        "velocity_log10_half_width": ve["log10_half_width"],
        "monotone": below_out == 0,
        "n_in": n_in,
        "n_out": n_out,
        "n_undetermined": len(flags) - len(known),
        "note": note,
    }


def _peak(rows: list[dict], key: str) -> tuple[float | None, float | None]:
    vals = [(float(r["omega"]), v) for r in rows if (v := _num(r.get(key))) is not None]
    if not vals:
        return None, None
    return max(vals, key=lambda p: p[1])


def _group(rows: list[dict], kappa: float | None) -> dict:
    rows = sorted(rows, key=lambda r: float(r["omega"]))
    sk_w, sk = _peak(rows, "skewness")
    f0_w, f0 = _peak(rows, "lognormal_f0")
    return {
        "spring_constant": kappa,
        "n_points": len(rows),
        "omegas": sorted({float(r["omega"]) for r in rows}),
        "criteria": {name: _criterion(rows, name) for name in CRITERIA},
        "peak_skewness_omega": sk_w,
        "peak_skewness": sk,
        "peak_f0_omega": f0_w,
        "peak_f0": f0,
    }


def omega_c_estimate(rows: list[dict]) -> dict:
    """The drive velocity omega_c where the log-normal (stick-slip) regime ends, per spring and pooled.

    Each criterion calls a row in the regime or out of it: ``f0`` (``lognormal_f0`` present ->
    absent), ``skewness`` (``skewness_low`` > 0 and ``skewness`` >= GAUSSIAN_SKEWNESS = 0.5 ->
    an interval containing 0 or a skewness under 0.5) and ``slips`` (``n_slips`` > 0 -> 0). The
    bracket is [largest omega in the regime, smallest omega above it out of it]; the estimate is
    its geometric mean and its uncertainty the bracket itself (half-width in log10).

    Parameters
    ----------
    rows : list of dict
        Rows of a Fig. 2 sweep: ``omega`` (rad/s), ``spring_constant`` (N m/rad),
        ``plate_edge_velocity`` (m/s; else ``omega * effective_radius``), ``lognormal_f0`` (N m),
        ``skewness``, ``skewness_low``, ``n_slips``. Failed rows and rows without a positive
        omega are skipped.

    Returns
    -------
    dict
        ``springs``: list of groups, one per spring constant (ascending); ``pooled``: the group of
        all rows (``spring_constant`` None); ``paper``: {"omega_c" rad/s, "effective_radius" m,
        "plate_edge_velocity_c" m/s}; ``skipped``. A group has ``spring_constant`` (N m/rad),
        ``n_points``, ``omegas`` (rad/s), ``peak_skewness_omega`` (rad/s) and ``peak_skewness``,
        ``peak_f0_omega`` (rad/s) and ``peak_f0`` (N m), and ``criteria``: {"f0", "skewness",
        "slips"} -> {"omega_low", "omega_high", "omega_c" (rad/s, None without a transition),
        "log10_half_width", "plate_edge_velocity_low"/"_high"/"_c" (m/s),
        "velocity_log10_half_width", "transition" (bool), "monotone", "n_in", "n_out",
        "n_undetermined", "meaning", "note" (plain words, e.g. "no transition in the data: all
        points in the regime ...")}.
    """
    good = [r for r in _usable(rows) if (w := _num(r.get("omega"))) is not None and w > 0]
    kappas = sorted({float(k) for r in good if (k := _num(r.get("spring_constant"))) is not None})
    springs = [_group([r for r in good if _num(r.get("spring_constant")) == k], k) for k in kappas]
    return {
        "springs": springs,
        "pooled": _group(good, None),
        "paper": {
            "omega_c": PAPER_OMEGA_C,
            "effective_radius": PAPER_EFFECTIVE_RADIUS,
            "plate_edge_velocity_c": PAPER_EDGE_VELOCITY_C,
        },
        "skipped": len(rows) - len(good),
    }
