"""The HTML report of a run folder or of a sweep folder (``couette-dem report``).

:func:`run_report` reads what a run folder holds and makes one section for each part it has:
the summary (provenance, derived numbers, headline torque statistics), the torque statistics with the
trace and distribution figures, the bed profile (when the folder has particle snapshots), the
contact forces (when it has contact snapshots), 3D renders of the bed and of the strong force
network (:mod:`couette_dem.runs.page_panels`), on request the fiber bundle model's Fig. 3
analogue, and the scene key by key with where each value came from. What the folder lacks is
said at the top of the page, with how to get it. A sweep folder's page is
:func:`couette_dem.studies.sweep_page.sweep_report`'s. Pages are built by
:mod:`couette_dem.presentation.html`; the PNGs they embed are written beside the page.
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path

from couette_dem.common import files, jsonio
from couette_dem.common.errors import CouetteError, ReadError
from couette_dem.presentation import html
from couette_dem.presentation.text import fmt
from couette_dem.runs import page_panels
from couette_dem.runs.analyses import BOOTSTRAP
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.page_rows import derived_rows, provenance_rows, scene_rows, table_rows, torque_headline
from couette_dem.runs.provenance import Provenance
from couette_dem.runs.record import PlanNumbers

#: what the page says when a part is missing, by part
ABSENT = {
    "provenance": f"no {files.PROVENANCE} in this run: engine version, ranks and wall time are unknown",
    "trace": f"no {files.TRACE} in this run (it did not finish): no torque statistics, trace or distribution",
    "particles": "no particle dump in this run: run with output.particles_every to get the velocity and "
    "packing profiles and the 3D render of the bed",
    "contacts": "no contact dump in this run: run with output.contacts_every to get the contact-force "
    "distributions and the 3D render of the strong force network",
    "no_renders": "no 3D renders: left out on request (--no-3d)",
    "no_grains": "no grains in this scene (the plate on its spring alone), so no particle dump and no contact "
    "dump: no bed profile and no contact forces (a scene with grains and output.particles_every / "
    "output.contacts_every gives them)",
}


def now() -> str:
    """The time, for the page's subtitle."""
    return datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def write_page(
    path: Path, kind: str, folder: Path, parts: list[html.Section], absent: list[str], figures: list[Path]
) -> dict:
    """Write the page of a ``kind`` ("run" or "sweep") folder to ``path``; returns what was
    written: ``html``, ``kind``, ``sections``, ``figures``, ``absent``."""
    title = f"{kind.capitalize()} report: {folder.name}"
    path.write_text(html.render_page(title, f"{folder.resolve()} - made {now()}", parts, absent))
    return {
        "html": str(path),
        "kind": kind,
        "sections": [s.title for s in parts],
        "figures": [str(f) for f in figures],
        "absent": absent,
    }


# ---------------------------------------------------------------------------- the parts
def _torque(
    run: RunFolder, folder: Path, bootstrap: int, figures: list[Path], seed: int = 0
) -> tuple[dict, html.Section]:
    """The torque statistics (``analysis.json`` if present, else computed now) and their figures."""
    from couette_dem.analysis.torque import analyze
    from couette_dem.presentation.slip_figures import plot_slips
    from couette_dem.presentation.torque_text import analysis_rows
    from couette_dem.presentation.trace_figures import plot_torque_distribution, plot_trace

    trace = run.trace()
    section = html.Section("Torque statistics", anchor="torque")
    if run.analysis_json.is_file():
        stats = jsonio.read_json(run.analysis_json, "analysis file")
        fitted = analyze.analyze_trace(trace, bootstrap=0, keep_series=True, skip=float(stats.get("skipped_s") or 0))
        source = f"from {files.ANALYSIS_JSON} (the series of the distribution recomputed with the same skip)"
    else:
        fitted = analyze.analyze_trace(trace, bootstrap=bootstrap, seed=seed, keep_series=True)
        stats = {k: v for k, v in fitted.items() if k != "series"}
        source = f"computed now from {files.TRACE} ({bootstrap} bootstrap resamples; none saved in the folder)"
    section.blocks.append(html.Note(f"Statistics {source}. Torques are magnitudes |f| = -f_r, N m."))
    section.blocks.append(
        html.Table(table_rows(analysis_rows(stats)), caption="reaction torque |f_r|, slips, f_s, f_d")
    )
    png = plot_trace(trace, folder / files.REPORT_TRACE)
    figures.append(png)
    section.blocks.append(
        html.Figure(
            png,
            "The trace against time: plate and motor angles, spring deflection, "
            "spring and contact torques, plate height.",
        )
    )
    values = (fitted.get("series") or {}).get("fitted_reaction_torque")
    if values is not None and len(values):
        png = plot_torque_distribution(
            values, stats, folder / files.REPORT_DISTRIBUTION, title=f"|f_r|, {run.path.name}"
        )
        figures.append(png)
        verdict = (
            f"shape verdict: {stats.get('preferred')} on {fmt(stats.get('effective_sample_size'))} effective "
            f"samples (autocorrelation time {fmt(stats.get('autocorrelation_time'))} s)"
        )
        section.blocks.append(
            html.Figure(
                png,
                "Distribution of |f_r| with the log-normal (eq. 2), reflected log-normal and Gaussian fits; "
                f"{verdict}.",
            )
        )
    else:
        section.blocks.append(html.Note("no fitted samples of |f_r|: no distribution figure", "absent"))
    records = (fitted.get("series") or {}).get("slip_records")
    if records is not None and len(records):
        png = plot_slips(records, fitted["slips"], folder / files.REPORT_SLIPS, title=f"slips, {run.path.name}")
        figures.append(png)
        reading = (fitted["slips"].get("spread_ratio") or {}).get("skew_expected")
        section.blocks.append(
            html.Figure(
                png,
                "Both ends of the sawtooth, slip by slip (left: which varies more sets the sign of the "
                f"skew of |f_r|; {reading}), and the drop sizes on log axes with the power law and an "
                "exponential (right).",
            )
        )
    return stats, section


def _profile(run: RunFolder, folder: Path, figures: list[Path]) -> tuple[dict | None, html.Section]:
    from couette_dem.presentation.profile_figures import plot_profile
    from couette_dem.presentation.profile_text import profile_rows
    from couette_dem.runs.profile import run_profile

    section = html.Section("Bed profile", anchor="profile")
    try:
        result = run_profile(run.path)
    except CouetteError as err:
        section.blocks.append(html.Note(f"the bed profile could not be made: {err}", "warning"))
        return None, section
    plot_profile(result, folder / files.REPORT_PROFILE, title=f"bed profile, {run.path.name}")
    figures.append(folder / files.REPORT_PROFILE)
    section.blocks.append(html.Table(table_rows(profile_rows(result, result["diameter"])), caption="shear band, order"))
    section.blocks.append(
        html.Figure(
            folder / files.REPORT_PROFILE,
            "Grain angular velocity over the plate's and packing fraction against height (shear band shaded).",
        )
    )
    return result, section


def _contacts(run: RunFolder, folder: Path, figures: list[Path]) -> html.Section:
    from couette_dem.presentation.contacts_text import contacts_rows
    from couette_dem.runs.contacts import contacts_report

    section = html.Section("Contact forces", anchor="contacts")
    plot = folder / files.REPORT_CONTACTS
    try:
        result = contacts_report(run.path, plot=plot)  # the force network: in the 3D renders
    except CouetteError as err:
        section.blocks.append(html.Note(f"the contact forces could not be analysed: {err}", "warning"))
        return section
    section.blocks.append(html.Table(table_rows(contacts_rows(result)), caption="normal forces, bed and band"))
    figures.append(plot)
    section.blocks.append(
        html.Figure(plot, "P(f/<f>) of the bed and of the band under the plate against the fiber bundle model's loads.")
    )
    section.blocks.append(html.Note(f"the contact snapshots were written to {run.contacts_h5}"))
    return section


def _summary(run: RunFolder, prov: Provenance | None, stats: dict | None, profile: dict | None) -> list[html.Section]:
    """The summary (provenance, derived numbers, headline torque statistics) and the scene's section."""
    tables = []
    if prov is not None:
        tables.append(html.Table(provenance_rows(prov), caption="provenance"))
    derived = prov.derived if prov is not None else None
    if not derived:
        derived = run.plan().summary()
    tables.append(html.Table(derived_rows(derived, stats, profile), caption="derived numbers"))
    if stats is not None:
        tables.append(html.Table(torque_headline(stats), caption="torque statistics [95 % intervals]"))
    scene = html.Section("Scene", anchor="scene")
    try:
        rows = scene_rows(run)
    except CouetteError as err:
        scene.blocks.append(html.Note(f"the scene could not be read: {err}", "warning"))
    else:
        scene.blocks.append(
            html.Note(
                f"Every key of {files.SCENE_COPY}'s scene: 'file' when the file gives it, "
                "'preset' when numerics.preset fills it in, else the documented default "
                "('(derived)': computed from the others)."
            )
        )
        scene.blocks.append(html.Table(rows, headers=("key", "value", "unit", "from")))
    return [html.Section("Summary", [html.Columns(tables)], anchor="summary"), scene]


def output_path(out: str | Path | None, default_dir: Path) -> Path:
    """The page's path (``out``, else ``default_dir/report.html``), its folder made."""
    path = Path(out) if out else default_dir / files.REPORT_HTML
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def run_report(
    run_dir: str | Path,
    *,
    out: str | Path | None = None,
    bootstrap: int = BOOTSTRAP,
    seed: int = 0,
    fbm: str | Sequence[str] | None = None,
    fbm_bundles: int = page_panels.FBM_BUNDLES,
    renders: bool = True,
) -> dict:
    """Write the HTML report of a run folder and the PNGs it embeds (beside the page).

    Parameters
    ----------
    run_dir : str or Path
        The run folder.
    out : str or Path, optional
        The page (default ``RUN_DIR/report.html``).
    bootstrap : int
        Resamples of the torque statistics' intervals when they are computed here (the folder
        has no ``analysis.json``).
    seed : int
        Seed of those resamples.
    fbm : sequence of str, optional
        Threshold SPECs (``couette-dem fbm --thresholds``'s) of the fiber bundle section
        (:func:`couette_dem.runs.page_panels.fbm_section`; none: no such section).
    fbm_bundles : int
        Bundles per family of that section.
    renders : bool
        Draw the 3D renders of the bed and of the strong network when their snapshots exist.

    Returns
    -------
    dict
        ``html`` (the page), ``kind`` ("run"), ``sections`` (titles), ``figures`` (PNGs
        embedded), ``absent`` (what the folder lacks, each with how to get it) and, with
        ``fbm``, ``fbm`` (each family's :func:`couette_dem.fbm.summarize`).

    Raises
    ------
    ConfigError
        For a bad ``fbm`` SPEC, before anything is written.
    ReadError
        When ``run_dir`` is not a run folder (no provenance, no scene copy).
    """
    specs = page_panels.fbm_specs(fbm)
    run = RunFolder(run_dir)
    if not run.path.is_dir() or not run.is_run():
        raise ReadError(
            f"{run.path} is not a run folder (no {files.PROVENANCE} or {files.SCENE_COPY}) nor a sweep folder "
            f"(no {files.SWEEP_JSON}); nothing was written"
        )
    path = output_path(out, run.path)
    if renders and (run.particles.is_file() or run.contacts_dump.is_file()):
        from couette_dem.presentation import render3d

        render3d.start_probe()  # its test render runs while the torque and the profile are analysed
    figures: list[Path] = []
    absent: list[str] = []
    parts: list[html.Section] = []
    prov = run.provenance() if run.provenance_file.is_file() else None
    if prov is None:
        absent.append(ABSENT["provenance"])
    stats = profile = None
    if run.trace_file.is_file():
        try:
            stats, section = _torque(run, path.parent, bootstrap, figures, seed)
        except CouetteError as err:
            section = html.Section("Torque statistics", [html.Note(f"not analysed: {err}", "warning")], "torque")
        parts.append(section)
    else:
        absent.append(ABSENT["trace"])
    counted = None if prov is None else PlanNumbers.of(prov).n_grains
    grains = bool(1 if counted is None else counted)
    if not grains:
        absent.append(ABSENT["no_grains"])
    elif run.particles.is_file() and run.trace_file.is_file():
        profile, section = _profile(run, path.parent, figures)
        parts.append(section)
    else:
        absent.append(ABSENT["particles"])
    if grains and run.contacts_dump.is_file() and run.trace_file.is_file():
        parts.append(_contacts(run, path.parent, figures))
    elif grains:
        absent.append(ABSENT["contacts"])
    have = {"particles": grains and run.particles.is_file(), "contacts": grains and run.contacts_dump.is_file()}
    if renders:
        rendered = page_panels.renders_section(run, path.parent, figures, absent, **have)
        parts += [rendered] if rendered is not None else []
    elif any(have.values()):
        absent.append(ABSENT["no_renders"])
    summaries = None
    if specs:
        section, summaries = page_panels.fbm_section(specs, path.parent, figures, bundles=fbm_bundles)
        parts.append(section)
    summary, scene = _summary(run, prov, stats, profile)
    parts = [summary, *parts, scene]
    result = write_page(path, "run", run.path, parts, absent, figures)
    return result if summaries is None else {**result, "fbm": summaries}
