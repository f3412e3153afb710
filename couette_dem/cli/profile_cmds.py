"""Sub-commands ``profile`` (where the bed shears, from particle snapshots) and
``stationarity`` (end of the start-up transient, drift of the last window) of a run folder.

``--json`` prints the result dict as JSON (NaN as null); otherwise an aligned table.
"""

from __future__ import annotations

import argparse
import json
import math
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from couette_dem.analysis import storage
from couette_dem.analysis.bed import profile
from couette_dem.analysis.torque import stationarity
from couette_dem.common.errors import ConfigError, InputDataError, ReadError
from couette_dem.common.files import PARTICLE_FILES, SCENE_COPY
from couette_dem.scene import config

if TYPE_CHECKING:  # annotations only: the compiled dump reader is loaded when a run is read
    from couette_dem.engine.dumps import Snapshot

#: file names of the particle snapshots in a run folder, in the order looked for

#: edge velocities of the paper's plate (Ro = 0.18 m), m/s: at its slow drive 0.01 rad/s and
#: at omega_c ~ 0.1 rad/s
PAPER_EDGE_VELOCITY = {"slow drive": 0.01 * 0.18, "omega_c": 0.1 * 0.18}


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``profile`` and ``stationarity`` to the ``couette-dem`` parser."""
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
    p.add_argument("--json", action="store_true", help="print JSON")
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
        type=float,
        default=profile.BIN_WIDTH,
        metavar="D",
        help=f"bin height in grain diameters (default {profile.BIN_WIDTH})",
    )
    p.add_argument(
        "--bulk-margin",
        type=float,
        default=2.0,
        metavar="D",
        help="distance of the bulk from floor, plate and walls in grain diameters (default 2)",
    )
    p.add_argument(
        "--skip-snapshots", type=int, default=0, metavar="N", help="leave out the first N snapshots (default 0)"
    )
    p.add_argument(
        "--skip",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="leave out the first SECONDS of the trace for mu_eff (default 0)",
    )
    p.set_defaults(func=cmd_profile)

    p = subparsers.add_parser(
        "stationarity",
        help="end of a run's start-up transient (MSER-5) and drift of its last window",
        description="MSER-5 truncation point of |contact torque| and of the plate height (the "
        "later of the two), and a drift test of the last window: stationary when the "
        "two halves' means are shown to agree within a tolerance (the difference plus "
        "z block standard errors inside it); a window too noisy to tell is undecided.",
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder holding trace.h5 (or the file)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--window",
        type=float,
        default=None,
        metavar="SECONDS",
        help="length of the tested window at the end (default: the whole trace)",
    )
    p.add_argument(
        "--z",
        type=float,
        default=None,
        help="factor of the drift's confidence bound |drift| + z se, in standard errors "
        "(default: the one-sided 95 %% Student t quantile, ~1.73)",
    )
    p.add_argument(
        "--rtol", type=float, default=0.02, help="largest relative drift of the torque accepted (default 0.02)"
    )
    p.add_argument(
        "--height-tolerance",
        type=float,
        default=stationarity.HEIGHT_TOLERANCE,
        metavar="M",
        help=f"largest drift of the plate height accepted, m (default {stationarity.HEIGHT_TOLERANCE:g})",
    )
    p.set_defaults(func=cmd_stationarity)


def cmd_profile(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.bin_width) and args.bin_width > 0):
        raise ConfigError("--bin-width", args.bin_width, "must be > 0 (grain diameters)")
    if not (math.isfinite(args.bulk_margin) and args.bulk_margin >= 0):
        raise ConfigError("--bulk-margin", args.bulk_margin, "must be >= 0 (grain diameters)")
    if not args.skip >= 0:
        raise ConfigError("--skip", args.skip, "must be >= 0 (seconds)")
    if args.skip_snapshots < 0:
        raise ConfigError("--skip-snapshots", args.skip_snapshots, "must be >= 0")
    hook, written = None, []
    if args.vtk:
        vtk_dir = Path(args.vtk)
        vtk_dir.mkdir(parents=True, exist_ok=True)

        def hook(snap: Snapshot) -> None:
            path = vtk_dir / f"particles_{snap.step:010d}.vtu"
            write_vtk_snapshot(snap, path)
            written.append((snap.step, path))

    result = run_profile(
        args.run_dir,
        bin_width_d=args.bin_width,
        bulk_margin=args.bulk_margin,
        skip=args.skip_snapshots,
        trace_skip=args.skip,
        hook=hook,
    )
    diameter = result["diameter"]
    if args.vtk:
        result["vtk"] = str(write_pvd(written, Path(args.vtk) / "particles.pvd"))
    if args.plot:
        from couette_dem.reports.profile_figures import plot_profile

        plot_profile(result, args.plot, diameter=diameter, title=f"bed profile, {args.run_dir}")
        result["plot"] = str(args.plot)
    if args.json:
        print(json.dumps(result, indent=2, allow_nan=False))
    else:
        _print_rows(_profile_rows(result, diameter))
    return 0


def cmd_stationarity(args: argparse.Namespace) -> int:
    trace = storage.read_trace(args.run_dir)
    try:
        result = {
            "transient": stationarity.trace_transient_end(trace),
            "drift": stationarity.trace_is_stationary(
                trace, window=args.window, z=args.z, rtol=args.rtol, height_tolerance=args.height_tolerance
            ),
        }
    except InputDataError as err:
        raise InputDataError(f"{args.run_dir}: {err}") from err
    if args.json:
        print(json.dumps(result, indent=2, allow_nan=False))
        return 0
    tr, dr = result["transient"], result["drift"]
    rows = [
        ("transient end (MSER-5)", f"{_fmt(tr['time'])} s (sample {tr['index']}), set by {tr['limited_by']}"),
        ("  torque / plate height", f"{_fmt(tr['torque']['time'])} s / {_fmt(tr['plate_height']['time'])} s"),
    ]
    if tr["at_search_limit"]:
        rows.append(("  note", "at the search limit (half the trace): the transient may last longer"))
    rows.append(
        ("last window", f"{_fmt(dr['window_s'])} s: " + ("stationary" if dr["stationary"] else "NOT stationary"))
    )
    for key, unit in (("torque", "N m"), ("plate_height", "m")):
        d = dr[key]
        rows.append(
            (
                f"  {key} drift",
                f"{_fmt(d['drift'])} {unit} ({_fmt(d['z_score'])} se), bound "
                f"|drift| + {_fmt(d['z'])} se = {_fmt(d['bound'])} {unit}, "
                f"tolerance {_fmt(d['tolerance'])} {unit}: {d['verdict']}",
            )
        )
    _print_rows(rows)
    return 0


# ----------------------------------------------------------------- run folders
def find_particle_dump(run_dir: str | Path) -> Path:
    """Path of a run's particle snapshots (``particles.dump`` or ``.gz``).

    Raises
    ------
    ReadError
        When the run folder holds none: the scene must ask for them.
    """
    run_dir = Path(run_dir)
    for name in PARTICLE_FILES:
        if (run_dir / name).is_file():
            return run_dir / name
    raise ReadError(
        f"{run_dir} has no particle snapshots ({' or '.join(PARTICLE_FILES)}): the "
        "scene must ask for them with [output] particles_every = SECONDS"
    )


def run_profile(
    run_dir: str | Path,
    *,
    bin_width_d: float = profile.BIN_WIDTH,
    bulk_margin: float = 2.0,
    skip: int = 0,
    trace_skip: float = 0.0,
    hook: Callable[[Snapshot], object] | None = None,
) -> dict:
    """:func:`couette_dem.analysis.bed.profile.bed_profile` of a run folder: ``particles.dump`` (or
    ``.gz``), ``scene.toml`` (radii, grain diameter and density, plate mass) and ``trace.h5``
    (contact torque for mu_eff after ``trace_skip`` seconds, drive omega0, plate mass). A
    snapshot cut short at the end of the dump (a run still going, or killed) is left out, and
    ``truncated_tail`` says so.

    Parameters
    ----------
    run_dir : str or Path
    bin_width_d : float
        Bin height, grain diameters (default 1/4).
    bulk_margin : float
        Grain diameters.
    skip : int
        Snapshots left out at the start.
    trace_skip : float
        Seconds of the trace left out at the start (for mu_eff).
    hook : callable, optional
        Called with each snapshot used.

    Returns
    -------
    dict
        As :func:`couette_dem.analysis.bed.profile.bed_profile`, plus ``run_dir``, ``particle_file``,
        ``trace_skip_s``, ``truncated_tail`` (bool), ``grains_above_plate`` (per snapshot used:
        free grains whose centre lies above the plate beads' mean height, i.e. that got through
        or round the glued layer; 0 in a sound cell).
    """
    from couette_dem.engine import dumps  # compiled reader: loaded only when needed

    run_dir = Path(run_dir)
    path = find_particle_dump(run_dir)
    scene = config.load_scene(run_dir / SCENE_COPY)
    trace = storage.read_trace(run_dir)
    keep = trace["time"] >= trace["time"][0] + trace_skip
    if not keep.any():
        raise InputDataError(f"{run_dir}: trace_skip = {trace_skip} s leaves no trace samples")
    mass = float(trace.attrs.get("plate_mass", scene.plate.mass))
    diameter = scene.grains.diameter
    above: list[int] = []

    def watch(snap: Snapshot) -> None:  # grains that got over the plate (through or round it)
        cols = profile.snapshot_columns(snap)
        kind = np.rint(cols["type"]).astype(int)
        if np.any(kind == 1):
            above.append(int(np.count_nonzero((kind == 2) & (cols["z"] > cols["z"][kind == 1].mean()))))
        if hook is not None:
            hook(snap)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", dumps.TruncatedTailWarning)
        snaps = dumps.iter_snapshots(path, allow_truncated_tail=True)
        try:
            out = profile.bed_profile(
                snaps,
                inner_radius=scene.cell.inner_radius,
                outer_radius=scene.cell.outer_radius,
                diameter=diameter,
                density=scene.grains.density,
                plate_mass=mass,
                contact_torque=trace["contact_torque"][keep],
                drive_omega=float(trace.attrs["drive_omega"]),
                bin_width=bin_width_d * diameter,
                bulk_margin=bulk_margin,
                skip=skip,
                hook=watch,
            )
        except InputDataError as err:
            raise InputDataError(f"{path}: {err}") from err
    truncated = any(issubclass(w.category, dumps.TruncatedTailWarning) for w in caught)
    out.update(
        run_dir=str(run_dir),
        particle_file=str(path),
        trace_skip_s=float(trace_skip),
        truncated_tail=truncated,
        grains_above_plate=above,
    )
    return out


# ----------------------------------------------------------------- VTK point clouds
def write_vtk_snapshot(snapshot: Snapshot, path: str | Path) -> Path:
    """Write one snapshot as a VTK point cloud (``.vtu``, one vertex cell per atom) with point
    data ``radius`` (m), ``type``, ``id`` (when present) and ``velocity`` (m/s, 3 components),
    for ParaView; returns the path."""
    import meshio

    cols = profile.snapshot_columns(snapshot)
    pts = np.column_stack([cols["x"], cols["y"], cols["z"]])
    data = {
        "radius": cols["radius"],
        "type": np.rint(cols["type"]).astype(np.int32),
        "velocity": np.column_stack([cols["vx"], cols["vy"], cols["vz"]]),
    }
    try:
        data["id"] = np.rint(np.asarray(snapshot["id"], float)).astype(np.int64)
    except (KeyError, IndexError, ValueError):
        pass
    cells = [("vertex", np.arange(len(pts)).reshape(-1, 1))]
    meshio.write(str(path), meshio.Mesh(pts, cells, point_data=data), binary=True)
    return Path(path)


def write_pvd(entries: Iterable[tuple[int, str | Path]], path: str | Path) -> Path:
    """Write a ParaView collection ``.pvd`` of (step, file) pairs (files relative to it)."""
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "<Collection>",
    ]
    lines += [f'  <DataSet timestep="{step}" part="0" file="{Path(f).name}"/>' for step, f in entries]
    lines += ["</Collection>", "</VTKFile>", ""]
    Path(path).write_text("\n".join(lines))
    return Path(path)


# ---------------------------------------------------------------- text output
def _fmt(value: object) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _ci(interval: list[float] | None) -> str:
    """`` [low, high]`` of an interval (in the unit of its value) for the text output, or
    nothing without one."""
    return "" if interval is None else f" [{_fmt(interval[0])}, {_fmt(interval[1])}]"


def _print_rows(rows: list[tuple[str, str]]) -> None:
    width = max(len(label) for label, _ in rows)
    for label, value in rows:
        print(f"{label:<{width}}  {value}")


def _profile_rows(r: dict, diameter: float) -> list[tuple[str, str]]:
    band = r["shear_band"]
    edge = ", ".join(f"{_fmt(v)} m/s at the {k}" for k, v in PAPER_EDGE_VELOCITY.items())
    rows = [
        ("snapshots", f"{r['n_snapshots']} ({r['particle_file']}), {r['n_grains']} grains"),
        (
            "bins",
            f"{_fmt(r['bin_width_d'])} d = {_fmt(r['bin_width'])} m, floor to "
            f"{_fmt(r['bed_top'] / diameter)} d (plate beads' bottom)",
        ),
        ("plate omega mean / std", f"{_fmt(r['plate_omega'])} / {_fmt(r['plate_omega_std'])} rad/s"),
        (
            "shear band centre / width",
            f"{_fmt(band['center'])} d{_ci(r.get('band_centre_ci'))} / {_fmt(band['width'])} d"
            f"{_ci(r.get('band_width_ci'))} from the floor "
            f"(u falls to 0.9 / 0.5 / 0.1 of u_top = {_fmt(band['u_top'])})",
        ),
        (
            "floor slip / plate slip",
            f"{_fmt(r['floor_slip'])}{_ci(r.get('floor_slip_ci'))} / "
            f"{_fmt(r['plate_slip'])}{_ci(r.get('plate_slip_ci'))}",
        ),
        ("  intervals", r["resampling"]["scheme"] if r.get("resampling") else "-"),
        (
            "grains above the plate",
            "first / last snapshot: "
            + " / ".join(str(v) for v in (r["grains_above_plate"][:1] + r["grains_above_plate"][-1:]))
            or "-",
        ),
        ("granular temperature (band)", f"{_fmt(r['granular_temperature'])} m2/s2"),
        ("shear rate / pressure (band)", f"{_fmt(r['shear_rate'])} 1/s / {_fmt(r['pressure'])} Pa"),
        ("inertial number (band)", _fmt(r["inertial_number"])),
        ("mu_eff", f"{_fmt(r['mu_eff'])} +- {_fmt(r['mu_eff_se'])} (r_eff {_fmt(r['r_eff'])} m)"),
        (
            "plate edge velocity omega0 Ro",
            f"{_fmt(r['plate_edge_velocity'])} m/s (measured {_fmt(r['plate_edge_velocity_measured'])}; paper {edge})",
        ),
        ("bed packing fraction", f"{_fmt(r['bed_packing_fraction'])} (all grains, floor to plate)"),
    ]
    bulk = r["bulk"]
    if r["packing_fraction"] is None:
        rows.append(
            (
                "bulk",
                f"none: the bed is thinner than twice the margin of "
                f"{_fmt(bulk['margin_d'])} d (or the channel narrower)",
            )
        )
    else:
        rows += [
            ("bulk packing fraction", _fmt(r["packing_fraction"])),
            ("layering amplitude / period", f"{_fmt(r['layering_amplitude'])} / {_fmt(r['layering_period'])} d"),
            ("Q6 global / local", f"{_fmt(r['q6'])} / {_fmt(r['q6_local'])} (fcc 0.5745, hcp 0.4848)"),
        ]
    if r.get("truncated_tail"):
        rows.append(("note", "the dump's last snapshot is cut short (a run going on, or killed): left out"))
    if r.get("vtk"):
        rows.append(("VTK", r["vtk"]))
    if r.get("plot"):
        rows.append(("plot", r["plot"]))
    return rows
