"""Two optional parts of the report page (``couette-dem report``): the fiber bundle model's
Fig. 3 analogue (``--fbm SPEC``) and the 3D renders of a run folder.

:func:`fbm_specs` checks the ``--fbm`` values with the parser of ``couette-dem fbm
--thresholds`` (:func:`couette_dem.fbm.thresholds.parse_thresholds`) before anything is
written; :func:`fbm_section` runs the random-load-sharing bundles of each family
(:func:`couette_dem.fbm.run_bundles`, :func:`couette_dem.fbm.summarize`) and shows the figure
(:mod:`couette_dem.presentation.fbm_panel`) beside its numbers. :func:`renders_section` draws the
last particle snapshot's bed and the last contact snapshot's strong network
(:mod:`couette_dem.presentation.render3d`), saying on the page what it could not draw and why.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from couette_dem.common import files
from couette_dem.common.errors import ConfigError

if TYPE_CHECKING:  # annotations only: the command line reads this module's defaults, kept light
    from couette_dem.presentation import html
    from couette_dem.runs.folder import RunFolder

#: fibers per bundle, bundles per family and seed of the page's bundles unless told otherwise:
#: the paper's N, few enough bundles to take about a second a family
FBM_FIBERS = 100
FBM_BUNDLES = 5_000
FBM_SEED = 2003


def fbm_specs(values: str | Sequence[str] | None) -> list[str]:
    """The ``--fbm`` values (one SPEC or several) as canonical threshold SPECs (``couette-dem fbm
    --thresholds``'s).

    Raises
    ------
    ConfigError
        Naming ``--fbm``, the value and what is allowed, for the first bad value.
    """
    from couette_dem.fbm.thresholds import FAMILIES, parse_thresholds

    out = []
    for value in [values] if isinstance(values, str) else values or ():
        try:
            out.append(parse_thresholds(value).spec)
        except ConfigError as err:
            rest = str(err).removeprefix(f"{err.field} = {err.value!r} is invalid: {err.allowed}").strip()
            hint = rest[1:-1] if rest.startswith("(") else ""
            what = str(err.field).removeprefix("thresholds").strip()
            if what:  # a parameter's value
                details = [f"{what} = {err.value!r} must be {err.allowed}", hint]
            else:  # the SPEC's form: its family list is said below
                said = str(err.allowed).startswith(("family one of", "a SPEC"))
                details = ["" if said else str(err.allowed), hint]
            raise ConfigError(
                "--fbm",
                value,
                f"a threshold SPEC family[:key=value,...] as 'couette-dem fbm --thresholds' takes, family one of "
                f"{sorted(FAMILIES)} (e.g. weibull:shape=1.5,scale=1)",
                "; ".join(d for d in details if d),
            ) from None
    return out


def fbm_section(
    specs: Sequence[str],
    folder: Path,
    figures: list[Path],
    *,
    bundles: int = FBM_BUNDLES,
    fibers: int = FBM_FIBERS,
    seed: int = FBM_SEED,
) -> tuple[html.Section, list[dict]]:
    """The Fig. 3 section for the threshold ``specs`` (checked by :func:`fbm_specs`): the PNG
    ``folder/report_fbm.png`` beside the table of fits, verdicts and samples; returns it and the
    families' :func:`couette_dem.fbm.summarize` results."""
    from couette_dem.fbm import run_bundles, summarize
    from couette_dem.presentation import html
    from couette_dem.presentation.fbm_panel import fbm_table, plot_fbm
    from couette_dem.presentation.text import fmt

    t0 = time.perf_counter()
    runs = []
    for spec in specs:
        res = run_bundles(fibers, bundles, spec, "random", seed, keep_loads=bundles)
        runs.append((res, summarize(res)))
    png = plot_fbm(runs, folder / files.REPORT_FBM, title=f"fiber bundles, random load sharing, M = {bundles}")
    figures.append(png)
    headers, rows = fbm_table([s for _, s in runs])
    section = html.Section("Fiber bundle model (Fig. 3)", anchor="fbm")
    section.blocks.append(
        html.Note(
            f"Random load sharing, N = {fibers} fibers, M = {bundles} bundles per threshold family, seed {seed} "
            f"({fmt(time.perf_counter() - t0)} s in all). The paper's figure and 'couette-dem fbm' use more "
            "bundles (--fbm-bundles M here). S/N is the load per fiber at failure in units of the thresholds' "
            "scale; the shape verdict is decided on the bundles, which are independent samples."
        )
    )
    caption = (
        "Top: bundle strengths S/N with the shifted log-normal (solid) and Gaussian (dashed) fits. Bottom: loads "
        "of the fibers intact before the final rupture over their bundle's mean, with the exponential fitted "
        "above the mean."
    )
    section.blocks.append(
        html.Columns([html.Figure(png, caption), html.Table(rows, headers=headers, caption="fits and shape verdict")])
    )
    return section, [s for _, s in runs]


# ---------------------------------------------------------------------------- 3D renders
def _last(snapshots: Any) -> Any:
    last = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for last in snapshots:  # noqa: B007 - the last one is wanted
            pass
    return last


def _last_step(path: Path) -> int | None:
    from couette_dem.engine import dumps

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        index = dumps.scan_snapshots(path, allow_truncated_tail=True)
    return index[-1][0] if index else None


def _bed(run: RunFolder, folder: Path, figures: list[Path], section: html.Section) -> None:
    from couette_dem.presentation import html, render3d
    from couette_dem.presentation.text import fmt

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a last snapshot cut short is left out
        snaps = run.particle_snapshots(allow_truncated_tail=True)
        columns, u_mean, n, step = render3d.mean_azimuthal_velocity(snaps)
    png = folder / files.REPORT_BED_3D
    label = "mean u_theta (m/s)" if n > 1 else "u_theta (m/s)"
    out = render3d.render_bed(columns, png, title=f"bed, step {step}", u_theta=u_mean, label=label)
    figures.append(png)
    lo, hi = out["velocity_range"]
    what = f"averaged over the {n} particle snapshots" if n > 1 else "of the last particle snapshot"
    section.blocks.append(
        html.Figure(
            png,
            f"The bed at step {step} (the last particle snapshot): {out['n_grains']} grains drawn as spheres of "
            f"their radii, coloured by their azimuthal velocity u_theta {what} ({fmt(lo)} to {fmt(hi)} m/s, "
            "1st to 99th percentile); floor grains dark grey, plate beads light grey (over the far half only). "
            f"The quarter of the annulus facing the camera is cut away (rendered in {fmt(out['elapsed_s'])} s).",
        )
    )


def _network(run: RunFolder, folder: Path, figures: list[Path], section: html.Section) -> None:
    from couette_dem.analysis.contacts.pairs import pair_contacts
    from couette_dem.presentation import html, render3d
    from couette_dem.presentation.text import fmt

    step = _last_step(run.contacts_dump)
    if step is None:
        section.blocks.append(html.Note(f"{run.contacts_dump} holds no complete snapshot: no network", "warning"))
        return
    pairs = pair_contacts(_last(run.contact_snapshots(steps=[step], allow_truncated_tail=True)))
    try:
        cell = run.scene().cell
        radii: tuple[float, float] | None = (cell.inner_radius, cell.outer_radius)
    except Exception:  # the picture does without the floor's exact radii
        radii = None
    png = folder / files.REPORT_NETWORK
    out = render3d.render_strong_network(pairs, png, radii=radii, title=f"strong network, step {pairs.step}")
    figures.append(png)
    section.blocks.append(
        html.Figure(
            png,
            f"The strong force network at step {pairs.step} (last contact snapshot): the {out['n_strong']} of "
            f"{out['n_contacts']} contacts whose normal force exceeds the mean {fmt(out['mean_force'])} N, drawn "
            f"between the grain centres, colour and thickness by the force, saturating at the strong forces' 99th "
            f"percentile {fmt(out['top_force'])} N (the largest: {fmt(out['max_force'])} N); the weak contacts "
            f"thin and grey (rendered in {fmt(out['elapsed_s'])} s).",
        )
    )


def renders_section(
    run: RunFolder, folder: Path, figures: list[Path], absent: list[str], *, particles: bool, contacts: bool
) -> html.Section | None:
    """The 3D renders of the bed (``particles``: the folder has particle snapshots) and of the
    strong network (``contacts``: it has contact snapshots); None when there is nothing to
    draw or rendering does not work here (then ``absent`` says why and what to install)."""
    from couette_dem.presentation import html, render3d

    if not (particles or contacts):
        return None
    problem = render3d.offscreen_problem()
    if problem is not None:
        absent.append(
            f"no 3D renders: off-screen rendering does not work on this machine: {problem}. It needs pyvista with "
            f"VTK's EGL or OSMesa back end (on Debian: apt-get install {render3d.SYSTEM_PACKAGES})"
        )
        return None
    section = html.Section("3D renders", anchor="renders")
    for wanted, draw, what in ((particles, _bed, "bed"), (contacts, _network, "strong force network")):
        if not wanted:
            continue
        try:
            draw(run, folder, figures, section)
        except Exception as err:  # a picture is optional: the page says why it is missing
            section.blocks.append(html.Note(f"the {what} could not be rendered: {err}", "warning"))
    return section
