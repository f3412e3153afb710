"""Sub-command ``contacts``: contact-force statistics of a run folder.

Reads ``RUN_DIR/contacts.dump`` (and ``RUN_DIR/wall_contacts.dump`` if present), the trace,
the scene and ``provenance.json``; writes ``RUN_DIR/contacts.h5``; prints the statistics of
:func:`couette_dem.analysis.contacts.statistics.analyze` (``--json`` for scripts), for the whole bed and for
the shear band, which the velocity profile of the particle snapshots gives when the folder has
them (``couette-dem profile``, :func:`measured_shear_band`), optionally the force
distributions against the fiber bundle model (``--plot``), a 3D picture of the force network
(``--network``) and VTK files of it for ParaView (``--vtk``).
"""

import json
import math
import warnings
from pathlib import Path

import numpy as np

from couette_dem.analysis import storage
from couette_dem.analysis.contacts import pairs as contacts
from couette_dem.analysis.contacts import statistics as contact_stats
from couette_dem.analysis.contacts.network import BAND_DIAMETERS
from couette_dem.common.errors import ConfigError, InputDataError, ReadError
from couette_dem.common.files import CONTACTS_FILE, CONTACTS_H5, PROVENANCE, SCENE_COPY, TRACE, WALL_CONTACTS_FILE
from couette_dem.engine import dumps

#: the dumps a run writes when its scene asks for contacts (names from the deck writer)
CONTACTS_DUMP = CONTACTS_FILE
WALL_CONTACTS_DUMP = WALL_CONTACTS_FILE


def register(subparsers):
    """Add ``contacts`` to the ``couette-dem`` parser."""
    p = subparsers.add_parser(
        "contacts",
        help="contact-force statistics of a run (RUN_DIR/contacts.dump)",
        description="Normal-force distribution P(f/<f>) and its tail, strong network, fabric, "
        "contact stress, torque balance with the trace, for the whole bed and the band "
        "under the plate, against the fiber bundle model's loads. Writes "
        "RUN_DIR/contacts.h5.",
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder holding contacts.dump")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--plot", default=None, metavar="PNG", help="force distributions (bed, band, RFBM loads, exp(-x)) to this PNG"
    )
    p.add_argument(
        "--network",
        default=None,
        metavar="PNG",
        help="3D picture of the force network of the last snapshot to this PNG",
    )
    p.add_argument(
        "--vtk", default=None, metavar="VTP", help="the last snapshot's contacts as VTK polydata (force as cell data)"
    )
    p.add_argument(
        "--band",
        type=float,
        default=None,
        metavar="M",
        help="thickness of a band under the plate's bead centres, m (default: the shear band "
        "z10..z90 of the velocity profile when RUN_DIR has particle snapshots, else "
        f"{BAND_DIAMETERS:g} grain diameters under the plate)",
    )
    p.add_argument(
        "--bootstrap",
        type=int,
        default=1000,
        metavar="N",
        help="resamples over snapshots for the tail-rate intervals (default 1000)",
    )
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    p.add_argument(
        "--fbm-thresholds",
        default="exponential:scale=1",
        metavar="SPEC",
        help="threshold distribution of the RFBM compared with (default exponential:scale=1)",
    )
    p.add_argument("--fbm-fibers", type=int, default=100, metavar="N", help="fibers per bundle (default 100)")
    p.add_argument(
        "--fbm-bundles",
        type=int,
        default=2000,
        metavar="M",
        help="bundles whose loads before rupture are pooled (default 2000; 0: no comparison)",
    )
    p.add_argument("--fbm-seed", type=int, default=2003, help="RFBM seed (default 2003)")
    p.add_argument(
        "--allow-truncated-tail",
        action="store_true",
        help="drop a last snapshot cut short (a killed run) instead of stopping",
    )
    p.set_defaults(func=cmd_contacts)


def _provenance(run_dir):
    path = run_dir / PROVENANCE
    if not path.is_file():
        raise ReadError(f"no provenance file at {path}")
    try:
        prov = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ReadError(f"{path}: not valid JSON ({err})") from err
    need = {
        "derived": ("timestep", "measure_start_step", "sample_every_steps"),
        "cell_data": ("n_plate", "n_floor", "n_grains"),
    }
    for section, keys in need.items():
        for key in keys:
            if key not in prov.get(section, {}):
                raise InputDataError(f"{path}: lacks {section}.{key}")
    return prov


def _snapshots(path, convert, allow_truncated_tail):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", dumps.TruncatedTailWarning)
        items = [convert(s) for s in dumps.iter_snapshots(path, allow_truncated_tail=allow_truncated_tail)]
    notes = [str(w.message) for w in caught if issubclass(w.category, dumps.TruncatedTailWarning)]
    return items, notes


def load_run(run_dir, *, allow_truncated_tail=False):
    """Everything :func:`couette_dem.analysis.contacts.statistics.analyze` needs from a run folder.

    Returns
    -------
    dict
        ``pairs``, ``walls`` (or None), ``geometry``, ``trace`` {step, contact_torque,
        plate_height}, ``provenance``, ``notes`` (truncated tails dropped).

    Raises
    ------
    ReadError, InputDataError
        Naming the missing or unusable file.
    """
    from couette_dem.scene import config

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ReadError(f"no run folder at {run_dir}")
    dump = run_dir / CONTACTS_DUMP
    if not dump.is_file():
        raise ReadError(f"no contact dump at {dump} (the run was made without contact snapshots)")
    prov = _provenance(run_dir)
    scene_path = run_dir / SCENE_COPY
    if not scene_path.is_file():
        raise ReadError(f"no scene file at {scene_path}")
    scene = config.load_scene(scene_path)
    trace = storage.read_trace(run_dir / TRACE)
    pairs, notes = _snapshots(dump, contacts.pair_contacts, allow_truncated_tail)
    if not pairs:
        raise InputDataError(f"{dump}: no snapshots")
    walls = None
    wall_dump = run_dir / WALL_CONTACTS_DUMP
    if wall_dump.is_file():
        walls, more = _snapshots(wall_dump, contacts.wall_contacts, allow_truncated_tail)
        notes += more
        by_step = {w.step: w for w in walls}
        missing = [p.step for p in pairs if p.step not in by_step]
        if missing:
            raise InputDataError(f"{wall_dump}: no snapshot of steps {missing[:5]} (which {dump} has)")
        walls = [by_step[p.step] for p in pairs]
    d, cd = prov["derived"], prov["cell_data"]
    steps = d["measure_start_step"] + np.rint(np.asarray(trace["time"]) / d["timestep"]).astype(np.int64)
    geometry = contact_stats.CellGeometry(
        inner_radius=scene.cell.inner_radius,
        outer_radius=scene.cell.outer_radius,
        grain_diameter=scene.grains.diameter,
        plate_bead_diameter=scene.plate.bead_diameter,
        plate_mass=scene.plate.mass,
        n_plate=int(cd["n_plate"]),
        n_floor=int(cd["n_floor"]),
        n_grains=int(cd["n_grains"]),
        grain_density=scene.grains.density,
    )
    return {
        "pairs": pairs,
        "walls": walls,
        "geometry": geometry,
        "provenance": prov,
        "notes": notes,
        "trace": {"step": steps, "contact_torque": trace["contact_torque"], "plate_height": trace["plate_height"]},
    }


def measured_shear_band(run_dir):
    """The shear band of a run folder's particle snapshots, or None when it has none.

    Runs :func:`couette_dem.cli.profile_cmds.run_profile` (what ``couette-dem profile``
    prints) when :func:`~couette_dem.cli.profile_cmds.find_particle_dump` finds snapshots.

    Returns
    -------
    dict or None
        The profile's ``shear_band`` (``z10``, ``z50``, ``z90`` in m from the floor plane,
        ``center`` and ``width`` in grain diameters, ...) with ``particle_file`` and
        ``n_snapshots``; None without particle snapshots.
    """
    from .profile_cmds import find_particle_dump, run_profile

    try:
        find_particle_dump(run_dir)
    except ReadError:
        return None
    try:
        prof = run_profile(run_dir)
    except InputDataError as err:
        raise InputDataError(
            f"{err} (the band under the plate comes from the particle snapshots; give --band M to use a fixed one)"
        ) from err
    return {**prof["shear_band"], "particle_file": prof["particle_file"], "n_snapshots": prof["n_snapshots"]}


def cmd_contacts(args):
    if args.bootstrap < 0:
        raise ConfigError("--bootstrap", args.bootstrap, "must be >= 0")
    if args.band is not None and not args.band > 0:
        raise ConfigError("--band", args.band, "must be > 0 (m)")
    if args.fbm_bundles < 0:
        raise ConfigError("--fbm-bundles", args.fbm_bundles, "must be >= 0")
    run_dir = Path(args.run_dir)
    run = load_run(run_dir, allow_truncated_tail=args.allow_truncated_tail)
    rfbm = None
    if args.fbm_bundles:
        loads = contact_stats.rfbm_loads(args.fbm_fibers, args.fbm_bundles, args.fbm_thresholds, args.fbm_seed)
        rfbm = {
            "loads": loads,
            "n_fibers": args.fbm_fibers,
            "n_bundles": args.fbm_bundles,
            "thresholds": args.fbm_thresholds,
            "seed": args.fbm_seed,
        }
    shear_band = measured_shear_band(run_dir) if args.band is None else None
    result = contact_stats.analyze(
        run["pairs"],
        run["geometry"],
        walls=run["walls"],
        trace=run["trace"],
        band=args.band,
        shear_band=shear_band,
        rfbm=rfbm,
        bootstrap=args.bootstrap,
        seed=args.seed,
    )
    if shear_band is not None:
        result["band"]["profile"] = shear_band
    series = result.pop("_series")
    storage.write_contacts(
        run_dir / CONTACTS_H5,
        run["pairs"],
        run["walls"] or [],
        {
            "source": CONTACTS_DUMP,
            "timestep_s": run["provenance"]["derived"]["timestep"],
            "n_plate": run["geometry"].n_plate,
        },
    )
    result["contacts_h5"] = str(run_dir / CONTACTS_H5)
    result["notes"] = run["notes"]
    from couette_dem.reports import contact_figures as reports

    if args.plot:
        reports.plot_contact_forces(
            series["x_bed"],
            series["x_band"],
            None if rfbm is None else rfbm["loads"],
            result,
            args.plot,
            title=f"contact forces, {run_dir}",
        )
        result["plot"] = str(args.plot)
    if args.network or args.vtk:
        last = run["pairs"][-1]
        reports.plot_force_network(last, args.network, vtk_path=args.vtk, title=f"normal forces, step {last.step}")
    _print(_clean(result), args.json)
    return 0


def _clean(obj):
    """JSON-ready: numpy scalars and arrays to Python, NaN and inf to None."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _fmt(v):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _ci_scheme(nf):
    if nf.get("tail_rate_ci_block") is None:
        return nf["tail_rate_ci_method"]
    return f"{nf['tail_rate_ci_resampling']}, blocks of {nf['tail_rate_ci_block']}"


def _block_rows(prefix, r):
    nf = r["normal_force"]
    fab = r["fabric"]
    st = r["stress"]
    rows = [
        (f"{prefix}contacts per snapshot", _fmt(r["n_contacts_mean"])),
        (f"{prefix}mean normal force (N)", f"{_fmt(nf['mean'])} ({nf['n_tensile']} of {nf['n']} <= 0 left out)"),
        (
            f"{prefix}tail rate of f/<f> above 1",
            f"{_fmt(nf['tail_rate'])}   95 % CI {_fmt(nf['tail_rate_ci'])} ({_ci_scheme(nf)}; {nf['n_tail']} contacts)",
        ),
        (f"{prefix}stretched exponent beta", f"{_fmt(nf['tail_beta'])} +- {_fmt(nf['tail_beta_stderr'])}"),
        (f"{prefix}strong contacts: fraction", _fmt(r["strong_fraction"])),
        (
            f"{prefix}strong share of force / shear stress / pressure",
            f"{_fmt(r['strong_force_share'])} / {_fmt(r['strong_shear_stress_share'])} / "
            f"{_fmt(r['strong_pressure_share'])}",
        ),
        (
            f"{prefix}fabric anisotropy (all/strong/weak), 3D (5/2)(l1-l3)",
            f"{_fmt(fab['anisotropy'])} / {_fmt((fab['strong'] or {}).get('anisotropy'))} / "
            f"{_fmt((fab['weak'] or {}).get('anisotropy'))}",
        ),
        (
            f"{prefix}fabric major direction (r, theta, z)",
            f"{_fmt(fab['direction'])}, {_fmt(fab['angle_from_vertical_deg'])} deg from vertical",
        ),
        (f"{prefix}stress zz / z-theta (Pa)", f"{_fmt(st['tensor'][2][2])} / {_fmt(st['tensor'][2][1])}"),
        (f"{prefix}shear-to-normal sigma_z,theta/sigma_zz", _fmt(st["shear_to_normal"])),
    ]
    return rows


def _print(result, as_json):
    if as_json:
        print(json.dumps(result, indent=2, allow_nan=False))
        return
    tc = result["torque_check"]
    rows = [("snapshots", f"{result['n_snapshots']} (steps {result['steps'][0]} .. {result['steps'][-1]})")]
    rows += _block_rows("bed: ", result)
    rows.append(("", ""))
    band = result["band"]
    rows.append(("band thickness (m)", f"{_fmt(band['thickness'])} ({result['band_source']}: {result['band_note']})"))
    rows += _block_rows("band: ", band)
    rows.append(("", ""))
    rows.append(("mu_eff = |<contact torque>| / (M g r_eff)", _fmt(result.get("mu_eff"))))
    rows.append(("torque balance, largest relative error", _fmt(tc["relative_error"])))
    rows.append(("  without the contact torques", _fmt(tc["centres_only_relative_error"])))
    wb = result.get("weight_balance")
    if wb:
        rows.append(("wall support / weight - 1 (mean)", _fmt(wb["relative_error_mean"])))
    rf = result.get("rfbm")
    if rf:
        rows.append(("", ""))
        rows.append(("RFBM", f"N = {rf['n_fibers']}, {rf['n_bundles']} bundles, {rf['thresholds']}"))
        rows.append(("compared", rf["compared"]))
        rows.append(("reference", rf["reference"]))
        rows.append(("tail KS distance contacts / RFBM loads", _fmt(rf["ks_distance"])))
        rows.append(("tail KS distance contacts / exp(-x), rate 1", _fmt(rf["ks_distance_paper"])))
        rows.append(
            (
                "tail rate contacts - loads",
                f"{_fmt(rf['tail_rate_difference'])} +- {_fmt(rf['tail_rate_difference_halfwidth'])}",
            )
        )
    rows.append(("contacts file", result["contacts_h5"]))
    for note in result.get("notes", []):
        rows.append(("note", note))
    width = max(len(label) for label, _ in rows)
    for label, value in rows:
        print(f"{label:<{width}}  {value}" if label else "")
