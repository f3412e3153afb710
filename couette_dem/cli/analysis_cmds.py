"""Sub-commands ``analyze``, ``analyze-trace`` and ``fit``: torque statistics on the command line.

``--json`` prints the result dict as JSON (NaN as null) for scripts; otherwise an aligned table.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from couette_dem.analysis import storage
from couette_dem.analysis.torque import analyze as analysis
from couette_dem.analysis.torque import recordings
from couette_dem.common.errors import InputDataError
from couette_dem.stats import fits as stats
from couette_dem.stats import shape

from .args import count


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``analyze``, ``analyze-trace`` and ``fit`` to the ``couette-dem`` parser."""
    p = subparsers.add_parser(
        "analyze",
        help="torque statistics of a run (RUN_DIR/trace.h5)",
        description="Reaction torque (eq. 1), slips, f_s, f_d, eq. 2 and eq. 3 fits of a run's "
        "trace. Torques are reported as magnitudes |f| = -f_r (N m).",
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder holding trace.h5 (or the file)")
    _common(p, skip_default="auto")
    p.set_defaults(func=cmd_analyze)

    p = subparsers.add_parser(
        "analyze-trace",
        help="torque statistics of a measured recording (CSV)",
        description="Same analysis as 'analyze' on a CSV with columns time (s), theta (rad) and, "
        "if measured, deflection (rad; else omega0*t - theta).",
    )
    p.add_argument("file", metavar="FILE", help="CSV recording with a header line")
    p.add_argument("--inertia", type=float, required=True, metavar="I", help="plate moment of inertia, kg m2")
    p.add_argument(
        "--spring-constant", type=float, required=True, metavar="K", help="torsion spring constant kappa, N m/rad"
    )
    p.add_argument("--omega", type=float, required=True, metavar="W", help="driving angular velocity omega0, rad/s")
    _common(p)
    p.set_defaults(func=cmd_analyze_trace)

    p = subparsers.add_parser(
        "fit",
        help="shifted log-normal (eq. 2) and Gaussian fits of one column of values",
        description="Fit eq. 2 and a Gaussian to the values of FILE (text, CSV or .npy) and "
        "decide: lognormal, gaussian or undecided. The values are read in file order "
        "as a time series: their autocorrelation sets the effective sample size the "
        "decision counts (--independent for independent draws).",
    )
    p.add_argument("file", metavar="FILE", help="values: one a line, a CSV column, or .npy")
    p.add_argument("--column", default=None, help="column name or 0-based index, if several")
    p.add_argument(
        "--independent",
        action="store_true",
        help="the values are independent draws (autocorrelation time 1), not a series",
    )
    _output_options(p)
    p.set_defaults(func=cmd_fit)


def _output_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--bootstrap",
        type=count(0),
        default=200,
        metavar="N",
        help="bootstrap resamples for the confidence intervals only (default 200; "
        "0: none); the shape decision does not use them",
    )
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    p.add_argument(
        "--plot", default=None, metavar="PNG", help="also write the histogram of |f| with both fits to this PNG"
    )


def _skip(text: str) -> float | str:
    """--skip: seconds >= 0, or 'auto' (the end of the transient found by MSER-5)."""
    if text == "auto":
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: must be a number of seconds >= 0 or 'auto'") from None


def _common(p: argparse.ArgumentParser, skip_default: float | str = 0.0) -> None:
    _output_options(p)
    p.add_argument(
        "--window",
        type=int,
        default=None,
        metavar="SAMPLES",
        help="Savitzky-Golay window, odd (default: a tenth of 2 pi sqrt(I/kappa))",
    )
    p.add_argument(
        "--angle-noise",
        type=float,
        default=None,
        metavar="RAD",
        help="white noise of the angle, rad (default: estimated from the data)",
    )
    p.add_argument(
        "--omega-c",
        type=float,
        default=None,
        metavar="W",
        help=f"f_d power law above this velocity, rad/s (default: the paper's {analysis.OMEGA_C} "
        "at equal plate-edge velocity, scaled by the paper's effective radius over the "
        "cell's when the radii are known)",
    )
    if skip_default == "auto":
        p.add_argument(
            "--skip",
            type=_skip,
            default="auto",
            metavar="SECONDS|auto",
            help="leave out the first SECONDS of the trace; default 'auto': the start-up "
            "transient that MSER-5 finds in the torque and the plate height",
        )
    else:
        p.add_argument(
            "--skip",
            type=float,
            default=0.0,
            metavar="SECONDS",
            help="leave out the first SECONDS of the trace, e.g. a loading transient (default 0)",
        )


def _options(args: argparse.Namespace) -> dict:
    return dict(
        bootstrap=args.bootstrap,
        seed=args.seed,
        window=args.window,
        angle_noise=args.angle_noise,
        omega_c=args.omega_c,
        keep_series=bool(args.plot),
        skip=args.skip,
    )


def cmd_analyze(args: argparse.Namespace) -> int:
    trace = storage.read_trace(args.run_dir)
    try:
        result = analysis.analyze_trace(trace, **_options(args))
    except InputDataError as err:
        raise InputDataError(f"{args.run_dir}: {err}") from err
    return _finish(result, args, title=f"reaction torque, {args.run_dir}")


def cmd_analyze_trace(args: argparse.Namespace) -> int:
    data = recordings.read_recording(args.file)
    deflection = data.get("deflection")
    if deflection is None:
        deflection = args.omega * data["time"] - data["theta"]
    try:
        result = analysis.analyze_arrays(
            data["time"],
            data["theta"],
            deflection,
            inertia=args.inertia,
            spring_constant=args.spring_constant,
            drive_omega=args.omega,
            **_options(args),
        )
    except InputDataError as err:
        raise InputDataError(f"{args.file}: {err}") from err
    result["deflection_source"] = "measured" if "deflection" in data else "omega0*t - theta"
    return _finish(result, args, title=f"reaction torque, {args.file}")


def cmd_fit(args: argparse.Namespace) -> int:
    values = recordings.read_values(args.file, column=args.column)
    # reaction torques are <= 0; eq. 2 is a law of their magnitudes
    flipped = bool(values.size and np.all(values <= 0) and np.any(values < 0))
    if flipped:
        values = -values
    try:
        result = shape.compare_fits(values, bootstrap=args.bootstrap, seed=args.seed, independent=args.independent)
    except InputDataError as err:
        raise InputDataError(f"{args.file}: {err}") from err
    result = analysis.to_json({"summary": stats.describe(values), **result})
    result["values"] = "magnitudes of the values (all were <= 0)" if flipped else "as read"
    if args.plot:
        from couette_dem.reports.trace_figures import plot_torque_distribution

        plot_torque_distribution(values, result, args.plot, title=str(args.file))
    _print(result, args.json, _fit_rows(result))
    return 0


def _finish(result: dict, args: argparse.Namespace, title: str) -> int:
    series = result.pop("series", None)
    if args.plot and series is not None and result["lognormal"]:
        from couette_dem.reports.trace_figures import plot_torque_distribution

        plot_torque_distribution(series["fitted_reaction_torque"], result, args.plot, title=title)
    _print(result, args.json, _analysis_rows(result))
    return 0


# ---------------------------------------------------------------- text output
def _print(result: dict, as_json: bool, rows: list[tuple[str, str]]) -> None:
    if as_json:
        print(json.dumps(result, indent=2, allow_nan=False))
        return
    width = max(len(label) for label, _ in rows)
    for label, value in rows:
        print(f"{label:<{width}}  {value}" if label else "")


def _fmt(value: object) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def _gof(fit: dict) -> str:
    return f"{_fmt(fit['ks_pvalue'])} / {_fmt(fit['ad_statistic'])} / {_fmt(fit['bic'])}"


def _dist_rows(prefix: str, d: dict, unit: str = "samples") -> list[tuple[str, str]]:
    rows = [
        (f"{prefix} mean / std / skewness", f"{_fmt(d.get('mean'))} / {_fmt(d.get('std'))} / {_fmt(d.get('skewness'))}")
    ]
    logn, gauss = d.get("lognormal"), d.get("gaussian")
    if logn:
        ci = logn.get("ci") or {}
        for key in ("sigma", "f0", "fbar", "skewness"):
            extra = f"   CI {_fmt(ci[key])}" if key in ci else ""
            rows.append((f"{prefix} log-normal {key}", _fmt(logn[key]) + extra))
        rows.append((f"{prefix} log-normal KS p / AD / BIC", _gof(logn)))
        if logn.get("gaussian_limit"):
            rows.append((f"{prefix} log-normal note", "Gaussian limit (sigma -> 0, f0 -> -inf)"))
    if gauss:
        rows.append((f"{prefix} Gaussian mean / std", f"{_fmt(gauss['mean'])} / {_fmt(gauss['std'])}"))
        rows.append((f"{prefix} Gaussian KS p / AD / BIC", _gof(gauss)))
    if d.get("preferred"):
        rows += _verdict_rows(prefix, d, unit)
    return rows


def _verdict_rows(prefix: str, d: dict, unit: str = "samples") -> list:
    """The shape verdict with its evidence and, when undecided, what a decision needs."""
    ev = d["evidence"]
    rows = [
        (
            f"{prefix} shape",
            f"{d['preferred']} (D = {_fmt(ev['statistic'])} against "
            f"{_fmt(ev['threshold'])}; |skewness| bound {_fmt(ev['skewness_bound'])} "
            f"against {_fmt(ev['gaussian_skewness'])}; level {_fmt(ev['level'])})",
        ),
        (
            f"{prefix} effective samples",
            f"{_fmt(d['effective_sample_size'])} (autocorrelation time "
            f"{_fmt(d['autocorrelation_time'])} {unit}; decision on "
            f"{_fmt(ev['decision_effective_sample_size'])})",
        ),
    ]
    if "needed_effective_samples" in ev:
        more = f"needs ~{ev['needed_effective_samples']:.3g} more effective samples toward {ev['needed_toward']}"
        if ev.get("needed_time") is not None:
            more += f" (~{ev['needed_time']:.3g} s simulated)"
        rows.append((f"{prefix} to decide", more))
    if ev.get("note"):
        rows.append((f"{prefix} shape note", ev["note"]))
    rig = d.get("rigidity") or {}
    if rig:
        rows.append(
            (
                f"{prefix} rigidity f0",
                _fmt(rig["f0"]) + (f"   CI {_fmt(rig['ci'])}" if rig.get("ci") else "")
                if rig["f0"] is not None
                else f"absent: {rig['reason']}",
            )
        )
    return rows


def _fit_rows(result: dict) -> list[tuple[str, str]]:
    rows = [("samples", f"{result['n_samples']} ({result['values']})")]
    rows += _dist_rows("values", {**result["summary"], **result})
    return rows


def _analysis_rows(r: dict) -> list[tuple[str, str]]:
    der = r["derivative"]
    rows = [
        (
            "samples",
            f"{r['n_samples']} at {_fmt(1.0 / r['sample_interval'])} Hz"
            + (f", after the first {_fmt(r['skipped_s'])} s" if r.get("skipped_s") else "")
            + (
                f" (transient found by MSER-5, limited by the {r['transient']['limited_by']})"
                if r.get("transient")
                else ""
            ),
        ),
        ("sign", r["sign_convention"]),
        ("derivative", f"Savitzky-Golay, cubic, {der['window_samples']} samples ({_fmt(der['window_s'])} s)"),
        (
            "angle / velocity / torque noise",
            f"{_fmt(der['angle_noise'])} rad / {_fmt(der['velocity_noise'])} rad/s / {_fmt(der['torque_noise'])} N m",
        ),
        ("fitted samples", f"{r['n_fit']}, one every {_fmt(r['fit_spacing'])} s"),
        ("", ""),
    ]
    rows += _dist_rows("|f_r|", {**r["reaction_torque"], **r}, "s")
    slips = r["slips"]
    rows += [
        ("", ""),
        (
            "slips",
            f"{r['n_slips']} (stick below {_fmt(slips['v_stick'])} rad/s, slip above {_fmt(slips['v_slip'])} rad/s)",
        ),
        ("slip size mean / std (rad)", f"{_fmt(slips['size']['mean'])} / {_fmt(slips['size']['std'])}"),
        ("slip duration mean / std (s)", f"{_fmt(slips['duration']['mean'])} / {_fmt(slips['duration']['std'])}"),
    ]
    rows += _dist_rows("f_s", r["static_torque"], "slips")
    rows += [("f_d points", _fmt(r["dynamic_torque"]["n"]))]
    rows += _dist_rows("f_d", r["dynamic_torque"], "points")
    law = r.get("friction_law")
    rows.append(("", ""))
    if law:
        rows.append(
            (
                "eq. 3 f0 / gamma / w_f",
                f"{_fmt(law['f0'])} N m / {_fmt(law['gamma'])} N m s/rad / "
                f"{_fmt(law['w_f'])} rad/s ({law['n_points']} points)",
            )
        )
    else:
        rows.append(("eq. 3", "not fitted (too few f_d points or under a decade of velocity)"))
    power = r.get("power_law")
    rows.append(
        (
            f"f_d power law above omega_c = {_fmt(r.get('omega_c'))} rad/s",
            f"exponent {_fmt(power['exponent'])} +- {_fmt(power['exponent_std'])}" if power else "not fitted",
        )
    )
    rec = r.get("reconstruction")
    if rec:
        rows.append(
            (
                "eq. 1 vs contact torque",
                f"correlation {_fmt(rec['correlation'])}, relative bias {_fmt(rec['relative_bias'])}",
            )
        )
    sc = r.get("scaling") or {}
    if sc.get("mu_eff") is not None:
        rows.append(("mu_eff = |f| / (M g r_eff)", f"{_fmt(sc['mu_eff'])} (r_eff {_fmt(sc['effective_radius'])} m)"))
    if sc.get("plate_edge_velocity") is not None:
        rows.append(("drive's edge velocity omega0 Ro", f"{_fmt(sc['plate_edge_velocity'])} m/s"))
    return rows
