"""Sub-commands ``analyze``, ``analyze-trace`` and ``fit``: torque statistics on the command line
(:mod:`couette_dem.runs.analyses`); ``--json`` prints the result, otherwise an aligned table."""

from __future__ import annotations

import argparse

from couette_dem.analysis.torque.friction import OMEGA_C
from couette_dem.presentation.text import table
from couette_dem.presentation.torque_text import analysis_rows, fit_rows

from .args import add_bootstrap, add_json, count, real, seconds_or_auto
from .output import emit


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``analyze``, ``analyze-trace`` and ``fit`` to the ``couette-dem`` parser."""
    p = subparsers.add_parser(
        "analyze",
        help="torque statistics of a run (RUN_DIR/trace.h5)",
        description="Reaction torque (eq. 1), slips, f_s, f_d, eq. 2 and eq. 3 fits of a run's "
        "trace; one record per slip is written to RUN_DIR/slips.csv. Torques are reported as magnitudes "
        "|f| = -f_r (N m).",
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder holding trace.h5 (or the file)")
    _torque_options(p)
    p.add_argument(
        "--skip",
        type=seconds_or_auto,
        default="auto",
        metavar="SECONDS|auto",
        help="leave out the first SECONDS of the trace; default 'auto': the start-up "
        "transient that MSER-5 finds in the torque and the plate height",
    )
    p.set_defaults(func=cmd_analyze)

    p = subparsers.add_parser(
        "analyze-trace",
        help="torque statistics of a measured recording (CSV)",
        description="Same analysis as 'analyze' on a CSV with columns time (s), theta (rad) and, "
        "if measured, deflection (rad; else omega0*t - theta).",
    )
    p.add_argument("file", metavar="FILE", help="CSV recording with a header line")
    p.add_argument("--inertia", type=real(0), required=True, metavar="I", help="plate moment of inertia, kg m2")
    p.add_argument(
        "--spring-constant",
        type=real(0, strict=True),
        required=True,
        metavar="K",
        help="torsion spring constant kappa, N m/rad",
    )
    p.add_argument("--omega", type=real(), required=True, metavar="W", help="driving angular velocity omega0, rad/s")
    _torque_options(p)
    p.add_argument("--slips", default=None, metavar="CSV", help="also write one record per slip to this CSV")
    p.add_argument(
        "--skip",
        type=real(0),
        default=0.0,
        metavar="SECONDS",
        help="leave out the first SECONDS of the trace, e.g. a loading transient (default 0)",
    )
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
    add_json(p)
    add_bootstrap(p, "the confidence intervals only (the shape decision does not use them)")
    p.add_argument(
        "--plot", default=None, metavar="PNG", help="also write the histogram of |f| with both fits to this PNG"
    )


def _torque_options(p: argparse.ArgumentParser) -> None:
    _output_options(p)
    p.add_argument(
        "--window",
        type=count(1),
        default=None,
        metavar="SAMPLES",
        help="Savitzky-Golay window, odd (default: a tenth of 2 pi sqrt(I/kappa))",
    )
    p.add_argument(
        "--angle-noise",
        type=real(0),
        default=None,
        metavar="RAD",
        help="white noise of the angle, rad (default: estimated from the data)",
    )
    p.add_argument(
        "--omega-c",
        type=real(0, strict=True),
        default=None,
        metavar="W",
        help=f"f_d power law above this velocity, rad/s (default: the paper's {OMEGA_C} at equal plate-edge "
        "velocity, scaled by the paper's effective radius over the cell's when the radii are known)",
    )


def _options(args: argparse.Namespace) -> dict:
    names = ("bootstrap", "seed", "window", "angle_noise", "omega_c", "skip", "plot")
    return {name: getattr(args, name) for name in names}


def cmd_analyze(args: argparse.Namespace) -> int:
    from couette_dem.runs.analyses import analyze_run

    return emit(analyze_run(args.run_dir, **_options(args)), args.json, lambda r: table(analysis_rows(r)))


def cmd_analyze_trace(args: argparse.Namespace) -> int:
    from couette_dem.runs.analyses import analyze_recording

    result = analyze_recording(
        args.file,
        inertia=args.inertia,
        spring_constant=args.spring_constant,
        omega=args.omega,
        slips=args.slips,
        **_options(args),
    )
    return emit(result, args.json, lambda r: table(analysis_rows(r)))


def cmd_fit(args: argparse.Namespace) -> int:
    from couette_dem.runs.analyses import fit_file

    options = {"column": args.column, "independent": args.independent, "bootstrap": args.bootstrap}
    result = fit_file(args.file, **options, seed=args.seed, plot=args.plot)
    return emit(result, args.json, lambda r: table(fit_rows(r)))
