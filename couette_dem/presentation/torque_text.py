"""Text reports of the torque analyses: ``analyze``, ``analyze-trace``, ``fit`` and
``stationarity`` (rows for :func:`couette_dem.presentation.text.table`; torques in N m)."""

from __future__ import annotations

from couette_dem.presentation.text import Row, fmt


def _gof(fit: dict) -> str:
    return f"{fmt(fit['ks_pvalue'])} / {fmt(fit['ad_statistic'])} / {fmt(fit['bic'])}"


def _dist_rows(prefix: str, d: dict, unit: str = "samples") -> list[Row]:
    rows = [
        (f"{prefix} mean / std / skewness", f"{fmt(d.get('mean'))} / {fmt(d.get('std'))} / {fmt(d.get('skewness'))}")
    ]
    logn, gauss = d.get("lognormal"), d.get("gaussian")
    if logn:
        ci = logn.get("ci") or {}
        for key in ("sigma", "f0", "fbar", "skewness"):
            extra = f"   CI {fmt(ci[key])}" if key in ci else ""
            rows.append((f"{prefix} log-normal {key}", fmt(logn[key]) + extra))
        rows.append((f"{prefix} log-normal KS p / AD / BIC", _gof(logn)))
        if logn.get("gaussian_limit"):
            rows.append((f"{prefix} log-normal note", "Gaussian limit (sigma -> 0, f0 -> -inf)"))
    refl = d.get("reflected_lognormal")
    if refl and not refl.get("gaussian_limit") and d.get("preferred") != "lognormal":
        ci = refl.get("ci") or {}
        for key in ("sigma", "f_max", "fbar", "skewness"):
            extra = f"   CI {fmt(ci[key])}" if key in ci else ""
            rows.append((f"{prefix} reflected log-normal {key}", fmt(refl[key]) + extra))
        rows.append((f"{prefix} reflected log-normal KS p / AD / BIC", _gof(refl)))
    if gauss:
        rows.append((f"{prefix} Gaussian mean / std", f"{fmt(gauss['mean'])} / {fmt(gauss['std'])}"))
        rows.append((f"{prefix} Gaussian KS p / AD / BIC", _gof(gauss)))
    if d.get("preferred"):
        rows += _verdict_rows(prefix, d, unit)
    return rows


def _verdict_rows(prefix: str, d: dict, unit: str = "samples") -> list[Row]:
    """The shape verdict with its evidence and, when undecided, what a decision needs."""
    ev = d["evidence"]
    rows = [
        (
            f"{prefix} shape",
            f"{d['preferred']} (D+ = {fmt(ev['statistic_lognormal'])}, D- = {fmt(ev['statistic_reflected'])} against "
            f"{fmt(ev['threshold'])}; |skewness| bound {fmt(ev['skewness_bound'])} "
            f"against {fmt(ev['gaussian_skewness'])}; level {fmt(ev['level'])})",
        ),
        (
            f"{prefix} effective samples",
            f"{fmt(d['effective_sample_size'])} (autocorrelation time "
            f"{fmt(d['autocorrelation_time'])} {unit}; decision on "
            f"{fmt(ev['decision_effective_sample_size'])})",
        ),
    ]
    sign = d.get("skew_sign")
    if sign:
        text = f"{sign['sign']} (skewness {fmt(sign['skewness'])}, z = {fmt(sign['z'])}, "
        text += f"one-sided p = {fmt(sign['p_value'])})"
        if sign.get("needed_effective_samples"):
            text += f"; needs ~{fmt(sign['needed_effective_samples'])} more effective samples"
        rows.append((f"{prefix} skew sign", text))
    if "needed_effective_samples" in ev:
        more = f"needs ~{fmt(ev['needed_effective_samples'])} more effective samples toward {ev['needed_toward']}"
        if ev.get("needed_time") is not None:
            more += f" (~{fmt(ev['needed_time'])} s simulated)"
        rows.append((f"{prefix} to decide", more))
    return rows + bound_rows(d, prefix)


def bound_rows(d: dict, prefix: str = "", *, intervals: bool = True) -> list[Row]:
    """The rigidity f0 and the ceiling f_max of a shape verdict (N m, with their intervals when
    ``intervals``), or why each is absent."""
    rows: list[Row] = []
    for key, name, label in (("rigidity", "f0", "rigidity f0"), ("ceiling", "f_max", "ceiling f_max")):
        bound = d.get(key) or {}
        if bound:
            value = bound.get(name)
            text = fmt(value) + (f"   CI {fmt(bound['ci'])}" if intervals and bound.get("ci") else "")
            rows.append((f"{prefix} {label}".strip(), text if value is not None else f"absent: {bound.get('reason')}"))
    return rows


def _slip_record_rows(slips: dict) -> list[Row]:
    """Both ends of the sawtooth, the creep, the spread ratio and the drop law (N m, rad)."""
    rows: list[Row] = []
    for key, label in (("arrest_torque", "arrest torque (N m)"), ("drop", "drop f_s - arrest (N m)")):
        d = slips.get(key)
        if d:
            rows.append(
                (f"{label} mean / std / skewness", f"{fmt(d['mean'])} / {fmt(d['std'])} / {fmt(d['skewness'])}")
            )
    creep = slips.get("creep_angle")
    if creep:
        rows.append(("creep while stuck, mean (rad)", fmt(creep["mean"])))
    ratio = slips.get("spread_ratio")
    if ratio and ratio.get("skew_expected"):
        rows.append(
            (
                "spread ratio std(f_s) / std(arrest)",
                f"{fmt(ratio['value'])} CI {fmt(ratio['ci'])}: {ratio['skew_expected']}",
            )
        )
    micro = slips.get("micro_slips")
    if micro:
        rows.append(("micro-slips in the sticks", f"{fmt(micro.get('total'))} ({fmt(micro.get('per_slip'))} per slip)"))
    law = slips.get("drop_distribution")
    if law:
        if law.get("alpha") is None:
            rows.append(("drop sizes", law.get("note") or "not fitted"))
        else:
            vs = ", ".join(f"vs {a}: R {fmt(law[a]['R'])}, p {fmt(law[a]['p'])}" for a in ("exponential", "lognormal"))
            rows.append(
                (
                    "drop sizes",
                    f"{law['preferred']} (power law alpha {fmt(law['alpha'])} above {fmt(law['xmin'])} N m; {vs})",
                )
            )
    return rows


def yield_text(y: dict | None) -> str:
    """One line of the static torques against the random fiber bundles
    (:func:`couette_dem.analysis.yield_fbm.compare_yield_with_rfbm`)."""
    if not y:
        return "not compared"
    if y.get("rfbm") is None:  # too few slips, or a CV beyond the scan: the note says which
        return y.get("note") or "not compared"
    m, d, b, diff, tests = y["match"], y["dem"], y["rfbm"], y["difference"], y["tests"]
    size = f"N = {fmt(m['n_fibers'])} {fmt(m['n_fibers_ci'])}" if m.get("n_fibers") else f"no N ({m.get('note')})"
    return (
        f"{size} by the CV ({fmt(d['cv'])}); skewness DEM {fmt(d['skewness'])} {fmt(d['skewness_ci'])}, "
        f"RFBM {fmt(b['skewness'])}, difference {fmt(diff['skewness'])} {fmt(diff['skewness_ci'])}; "
        f"AD p {fmt(tests['anderson_darling']['p_value'])}, KS p {fmt(tests['ks']['p_value'])}"
    )


def fit_rows(result: dict) -> list[Row]:
    """The report of ``fit``: the values' summary, both fits and the shape verdict."""
    rows = [("samples", f"{result['n_samples']} ({result['values']})")]
    rows += _dist_rows("values", {**result["summary"], **result})
    return rows


def analysis_rows(r: dict) -> list[Row]:
    """The report of ``analyze`` and ``analyze-trace``: the reaction torque |f_r| (N m), the
    slips (rad, s), f_s and f_d, the eq. 3 and power-law fits, mu_eff."""
    der = r["derivative"]
    rows = [
        (
            "samples",
            f"{r['n_samples']} at {fmt(1.0 / r['sample_interval'])} Hz"
            + (f", after the first {fmt(r['skipped_s'])} s" if r.get("skipped_s") else "")
            + (
                f" (transient found by MSER-5, limited by the {r['transient']['limited_by']})"
                if r.get("transient")
                else ""
            ),
        ),
        ("sign", r["sign_convention"]),
        ("derivative", f"Savitzky-Golay, cubic, {der['window_samples']} samples ({fmt(der['window_s'])} s)"),
        (
            "angle / velocity / torque noise",
            f"{fmt(der['angle_noise'])} rad / {fmt(der['velocity_noise'])} rad/s / {fmt(der['torque_noise'])} N m",
        ),
        ("fitted samples", f"{r['n_fit']}, one every {fmt(r['fit_spacing'])} s"),
        ("", ""),
    ]
    rows += _dist_rows("|f_r|", {**r["reaction_torque"], **r}, "s")
    slips = r["slips"]
    rows += [
        ("", ""),
        (
            "slips",
            f"{r['n_slips']} (stick below {fmt(slips['v_stick'])} rad/s, slip above {fmt(slips['v_slip'])} rad/s)",
        ),
        ("slip size mean / std (rad)", f"{fmt(slips['size']['mean'])} / {fmt(slips['size']['std'])}"),
        ("slip duration mean / std (s)", f"{fmt(slips['duration']['mean'])} / {fmt(slips['duration']['std'])}"),
    ]
    rows += _slip_record_rows(slips)
    rows += _dist_rows("f_s", r["static_torque"], "slips")
    if "yield_vs_rfbm" in r:
        rows.append(("f_s / <f_s> against RFBM S / <S>", yield_text(r["yield_vs_rfbm"])))
    rows += [("f_d points", fmt(r["dynamic_torque"]["n"]))]
    rows += _dist_rows("f_d", r["dynamic_torque"], "points")
    law = r.get("friction_law")
    rows.append(("", ""))
    if law:
        rows.append(
            (
                "eq. 3 f0 / gamma / w_f",
                f"{fmt(law['f0'])} N m / {fmt(law['gamma'])} N m s/rad / "
                f"{fmt(law['w_f'])} rad/s ({law['n_points']} points)",
            )
        )
    else:
        rows.append(("eq. 3", "not fitted (too few f_d points or under a decade of velocity)"))
    power = r.get("power_law")
    rows.append(
        (
            f"f_d power law above omega_c = {fmt(r.get('omega_c'))} rad/s",
            f"exponent {fmt(power['exponent'])} +- {fmt(power['exponent_std'])}" if power else "not fitted",
        )
    )
    rec = r.get("reconstruction")
    if rec:
        rows.append(
            (
                "eq. 1 vs contact torque",
                f"correlation {fmt(rec['correlation'])}, relative bias {fmt(rec['relative_bias'])}",
            )
        )
    sc = r.get("scaling") or {}
    if sc.get("mu_eff") is not None:
        rows.append(("mu_eff = |f| / (M g r_eff)", f"{fmt(sc['mu_eff'])} (r_eff {fmt(sc['effective_radius'])} m)"))
    if sc.get("plate_edge_velocity") is not None:
        rows.append(("drive's edge velocity omega0 Ro", f"{fmt(sc['plate_edge_velocity'])} m/s"))
    return rows


def stationarity_rows(result: dict) -> list[Row]:
    """The transient's end (s) and the last window's drift (N m, m) of ``stationarity``."""
    tr, dr = result["transient"], result["drift"]
    rows = [
        ("transient end (MSER-5)", f"{fmt(tr['time'])} s (sample {tr['index']}), set by {tr['limited_by']}"),
        ("  torque / plate height", f"{fmt(tr['torque']['time'])} s / {fmt(tr['plate_height']['time'])} s"),
    ]
    if tr["at_search_limit"]:
        rows.append(("  note", "at the search limit (half the trace): the transient may last longer"))
    rows.append(
        ("last window", f"{fmt(dr['window_s'])} s: " + ("stationary" if dr["stationary"] else "NOT stationary"))
    )
    for key, unit in (("torque", "N m"), ("plate_height", "m")):
        d = dr[key]
        rows.append(
            (
                f"  {key} drift",
                f"{fmt(d['drift'])} {unit} ({fmt(d['z_score'])} se), bound "
                f"|drift| + {fmt(d['z'])} se = {fmt(d['bound'])} {unit}, "
                f"tolerance {fmt(d['tolerance'])} {unit}: {d['verdict']}",
            )
        )
    return rows
