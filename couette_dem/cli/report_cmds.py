"""Sub-command ``report``: one self-contained HTML page of a run folder or a sweep folder.

A run folder's page (:func:`couette_dem.runs.run_page.run_report`) and a sweep folder's
(:func:`couette_dem.studies.sweep_page.sweep_report`, which makes the study's figures and
``study.json`` first when the sweep has none yet). ``--json`` prints what was written as JSON; otherwise
the page's path, its sections and what the folder lacks.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from couette_dem.common import files
from couette_dem.common.errors import ReadError
from couette_dem.runs.page_panels import FBM_BUNDLES, FBM_FIBERS, fbm_specs

from .args import add_bootstrap, add_json, count
from .output import emit


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``report`` to the ``couette-dem`` parser."""
    p = subparsers.add_parser(
        "report",
        help="one self-contained HTML page of a run or sweep folder (figures embedded)",
        description="Write DIR/report.html (or --out): for a run folder its summary (provenance, "
        "derived numbers, the scene key by key with where each value came from), the torque "
        "statistics with the trace and distribution figures, the bed profile (with particle "
        "snapshots), the contact forces (with contact snapshots) and 3D renders (pyvista, off screen) of "
        "the bed coloured by velocity and of the strong force network; for a sweep folder its "
        f"points, omega_c, Mohr-Coulomb and the study's figures ({files.STUDY_SUMMARY_JSON} and "
        "the figures are made first when missing). With --fbm, either kind gets the fiber bundle "
        "model's Fig. 3 analogue: bundle strengths with the log-normal and Gaussian fits and the "
        "shape verdict, the load tails with the exponential fit, and the numbers in a table. The "
        "PNGs embedded are written beside the page; the page says which parts the folder lacks and "
        "how to get them.",
    )
    p.add_argument("dir", metavar="DIR", help=f"run folder ({files.PROVENANCE}) or sweep folder ({files.SWEEP_JSON})")
    p.add_argument("--out", default=None, metavar="FILE.html", help=f"the page (default DIR/{files.REPORT_HTML})")
    p.add_argument(
        "--fbm",
        action="append",
        default=None,
        metavar="SPEC",
        help="add the fiber bundle section for this threshold family, a SPEC as 'couette-dem fbm --thresholds' "
        "takes (uniform, exponential, weibull:shape=1.5,scale=1, gumbel:loc=1,scale=1, gumbel_min:..., "
        "lognormal:sigma=1,scale=1); repeat it for several families in one figure",
    )
    p.add_argument(
        "--fbm-bundles",
        type=count(10),
        default=FBM_BUNDLES,
        metavar="M",
        help=f"bundles of N = {FBM_FIBERS} fibers per --fbm family (default {FBM_BUNDLES}: about a second each)",
    )
    p.add_argument("--no-3d", action="store_true", help="leave out the 3D renders (a run folder's)")
    add_bootstrap(p, f"the torque intervals when a run has no {files.ANALYSIS_JSON}")
    add_json(p, "what was written")
    p.set_defaults(func=cmd_report)


def _text(result: dict) -> str:
    lines = [f"report: {result['html']}", f"sections: {', '.join(result['sections'])}"]
    lines.append(f"figures: {len(result['figures'])}")
    lines += [f"absent: {text}" for text in result["absent"]]
    return "\n".join(lines)


def cmd_report(args: argparse.Namespace) -> int:
    specs = fbm_specs(args.fbm)  # a bad SPEC stops here, before anything is read or written
    folder = Path(args.dir)
    if not folder.is_dir():
        raise ReadError(f"no run or sweep folder at {folder}; nothing was written")
    if (folder / files.SWEEP_JSON).is_file():
        from couette_dem.studies.sweep_page import sweep_report

        result = sweep_report(folder, out=args.out, fbm=specs, fbm_bundles=args.fbm_bundles)
    else:
        from couette_dem.runs.run_page import run_report

        result = run_report(
            folder,
            out=args.out,
            bootstrap=args.bootstrap,
            seed=args.seed,
            fbm=specs,
            fbm_bundles=args.fbm_bundles,
            renders=not args.no_3d,
        )
    return emit(result, args.json, _text)
