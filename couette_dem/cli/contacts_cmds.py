"""Sub-command ``contacts``: contact-force statistics of a run folder (:mod:`couette_dem.runs.contacts`).

The normal-force distribution and its tail, the strong network, fabric, stress and torque
balance, for the whole bed and for the sheared band (the one the particle snapshots give when
the folder has them, ``couette-dem profile``), optionally the force distributions against the
fiber bundle model (``--plot``), a 3D picture of the force network (``--network``) and VTK files
of it for ParaView (``--vtk``).
"""

from __future__ import annotations

import argparse

from couette_dem.analysis.contacts.network import BAND_DIAMETERS
from couette_dem.runs.contacts import DEFAULT_RFBM as RFBM
from couette_dem.runs.contacts import RfbmComparison

from .args import add_bootstrap, add_json, count, real
from .output import emit


def register(subparsers: argparse._SubParsersAction) -> None:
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
    add_json(p)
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
        type=real(0, strict=True),
        default=None,
        metavar="M",
        help="thickness of a band under the plate's bead centres, m (default: the shear band "
        "z10..z90 of the velocity profile when RUN_DIR has particle snapshots, else "
        f"{BAND_DIAMETERS:g} grain diameters under the plate)",
    )
    add_bootstrap(p, "the tail-rate intervals (over snapshots)")
    p.add_argument(
        "--fbm-thresholds",
        default=RFBM.thresholds,
        metavar="SPEC",
        help=f"threshold distribution of the RFBM compared with (default {RFBM.thresholds})",
    )
    p.add_argument(
        "--fbm-fibers",
        type=count(2),
        default=RFBM.fibers,
        metavar="N",
        help=f"fibers per bundle (default {RFBM.fibers})",
    )
    p.add_argument(
        "--fbm-bundles",
        type=count(0),
        default=RFBM.bundles,
        metavar="M",
        help=f"bundles whose loads before rupture are pooled (default {RFBM.bundles}; 0: no comparison)",
    )
    p.add_argument("--fbm-seed", type=int, default=RFBM.seed, help=f"RFBM seed (default {RFBM.seed})")
    p.add_argument(
        "--allow-truncated-tail",
        action="store_true",
        help="drop a last snapshot cut short (a killed run) instead of stopping",
    )
    p.set_defaults(func=cmd_contacts)


def cmd_contacts(args: argparse.Namespace) -> int:
    from couette_dem.presentation.contacts_text import contacts_rows
    from couette_dem.presentation.text import table
    from couette_dem.runs.contacts import contacts_report

    rfbm = None
    if args.fbm_bundles:
        rfbm = RfbmComparison(args.fbm_fibers, args.fbm_bundles, args.fbm_thresholds, args.fbm_seed)
    result = contacts_report(
        args.run_dir,
        band=args.band,
        bootstrap=args.bootstrap,
        seed=args.seed,
        rfbm=rfbm,
        allow_truncated_tail=args.allow_truncated_tail,
        plot=args.plot,
        network=args.network,
        vtk=args.vtk,
    )
    return emit(result, args.json, lambda r: table(contacts_rows(r)))
