"""Sub-commands ``profile`` (where the bed shears, from particle snapshots) and
``stationarity`` (end of the start-up transient, drift of the last window) of a run folder.

``--json`` prints the result as JSON (NaN as null); otherwise an aligned table.
"""

from __future__ import annotations

import argparse

from couette_dem.analysis.bed.accumulator import BIN_WIDTH
from couette_dem.analysis.torque.stationarity import HEIGHT_TOLERANCE
from couette_dem.runs.profile import BULK_MARGIN

from .args import add_json, count, real
from .output import emit


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``profile`` and ``stationarity`` to the ``couette-dem`` parser."""
    _register_profile(subparsers)
    _register_stationarity(subparsers)


def _register_profile(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "profile",
        help="velocity, packing and order profiles of a run's bed (particle snapshots)",
        description="Time-averaged profiles against height of RUN_DIR/particles.dump (the scene "
        "asks for it with [output] particles_every = SECONDS): grain angular velocity "
        "over the plate's, packing fraction, granular temperature; the shear band's "
        "centre and width, slip at the floor and at the plate, inertial number, "
        "mu_eff from the trace, and the bed's order (bulk packing fraction, layering, "
        "Q6). See couette_dem.analysis.bed.profile for the definitions.",
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder (particles.dump, trace.h5, scene.toml)")
    add_json(p)
    p.add_argument(
        "--plot", default=None, metavar="PNG", help="also draw velocity and packing fraction against height to this PNG"
    )
    p.add_argument(
        "--vtk",
        default=None,
        metavar="DIR",
        help="also write each snapshot as a VTK point cloud (DIR/particles_<step>.vtu, DIR/particles.pvd for ParaView)",
    )
    p.add_argument(
        "--bin-width",
        type=real(0, strict=True),
        default=BIN_WIDTH,
        metavar="D",
        help=f"bin height in grain diameters (default {BIN_WIDTH})",
    )
    p.add_argument(
        "--bulk-margin",
        type=real(0),
        default=BULK_MARGIN,
        metavar="D",
        help=f"distance of the bulk from floor, plate and walls in grain diameters (default {BULK_MARGIN:g})",
    )
    p.add_argument(
        "--skip-snapshots", type=count(0), default=0, metavar="N", help="leave out the first N snapshots (default 0)"
    )
    p.add_argument(
        "--skip",
        type=real(0),
        default=0.0,
        metavar="SECONDS",
        help="leave out the first SECONDS of the trace for mu_eff (default 0)",
    )
    p.set_defaults(func=cmd_profile)


def _register_stationarity(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "stationarity",
        help="end of a run's start-up transient (MSER-5) and drift of its last window",
        description="MSER-5 truncation point of |contact torque| and of the plate height (the "
        "later of the two), and a drift test of the last window: stationary when the "
        "two halves' means are shown to agree within a tolerance (the difference plus "
        "z block standard errors inside it); a window too noisy to tell is undecided.",
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder holding trace.h5 (or the file)")
    add_json(p)
    p.add_argument(
        "--window",
        type=real(0, strict=True),
        default=None,
        metavar="SECONDS",
        help="length of the tested window at the end (default: the whole trace)",
    )
    p.add_argument(
        "--z",
        type=real(0, strict=True),
        default=None,
        help="factor of the drift's confidence bound |drift| + z se, in standard errors "
        "(default: the one-sided 95 %% Student t quantile, ~1.73)",
    )
    p.add_argument(
        "--rtol", type=real(0), default=0.02, help="largest relative drift of the torque accepted (default 0.02)"
    )
    p.add_argument(
        "--height-tolerance",
        type=real(0),
        default=HEIGHT_TOLERANCE,
        metavar="M",
        help=f"largest drift of the plate height accepted, m (default {HEIGHT_TOLERANCE:g})",
    )
    p.set_defaults(func=cmd_stationarity)


def cmd_profile(args: argparse.Namespace) -> int:
    from couette_dem.presentation.profile_text import profile_rows
    from couette_dem.presentation.text import table
    from couette_dem.runs.profile import profile_report

    result = profile_report(
        args.run_dir,
        bin_width_d=args.bin_width,
        bulk_margin=args.bulk_margin,
        skip=args.skip_snapshots,
        trace_skip=args.skip,
        vtk=args.vtk,
        plot=args.plot,
    )
    return emit(result, args.json, lambda r: table(profile_rows(r, r["diameter"])))


def cmd_stationarity(args: argparse.Namespace) -> int:
    from couette_dem.presentation.text import table
    from couette_dem.presentation.torque_text import stationarity_rows
    from couette_dem.runs.analyses import stationarity_report

    result = stationarity_report(
        args.run_dir, window=args.window, z=args.z, rtol=args.rtol, height_tolerance=args.height_tolerance
    )
    return emit(result, args.json, lambda r: table(stationarity_rows(r)))
