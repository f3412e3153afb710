"""The HTML report of a sweep folder (``couette-dem report SWEEP_DIR``).

:func:`sweep_report` writes one page from ``sweep.json`` (a table of its points), the study's
``study.json`` (omega_c, Mohr-Coulomb) and the study's figures that exist; it calls
:func:`couette_dem.studies.figures.study_report` first when the sweep has no ``study.json``. The
page is built by :mod:`couette_dem.presentation.html` (the figures embedded, copied beside the page
when it is written elsewhere); a run folder's page is :func:`couette_dem.runs.run_page.run_report`'s.
"""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path

from couette_dem.common import files, jsonio
from couette_dem.common.errors import ReadError
from couette_dem.presentation import html
from couette_dem.presentation.text import fmt
from couette_dem.runs import page_panels
from couette_dem.runs.run_page import output_path, write_page

#: the study's figures, in the order of the page, with their captions
STUDY_FIGURES = (
    (
        files.STUDY_FIG2,
        "Fig. 2: mean |f_r|, f0 and skewness against omega0 and the plate-edge velocity, one curve "
        "per spring, with the omega_c brackets.",
    ),
    (files.STUDY_FIG1, "Fig. 1: the slowest and the fastest drive's distributions of |f_r| on semi-log axes."),
    (
        files.STUDY_FRICTION,
        "The friction law: f_d against the plate's velocity, pooled over points, eq. 3 and the "
        "power law above omega_c.",
    ),
    (files.STUDY_MOHR_COULOMB, "Mohr-Coulomb: the mean static torque against the plate weight, with the fitted line."),
    (
        files.SENSITIVITY_PLOT,
        "One knob at a time: the skewness of |f_r| against each knob, with intervals, the base point in "
        "black (its table: sensitivity.json).",
    ),
)


def _interval_text(row: dict, key: str) -> str:
    low, high = row.get(f"{key}_low"), row.get(f"{key}_high")
    text = fmt(row.get(key))
    return text if low is None and high is None else f"{text} [{fmt(low)}, {fmt(high)}]"


def sweep_table(sweep: dict) -> html.Table:
    """One row per point of ``sweep.json``: the swept keys, mean |f_r| with its interval,
    skewness, the sign of the skewness with its one-sided p-value, the shape verdict, effective
    samples, slips, status and why it stopped."""
    axes = list(sweep.get("axes") or {})
    units = sweep.get("units") or {}
    headers = ["point", *(f"{a} ({units[a]})" if units.get(a, "-") != "-" else a for a in axes)]
    headers += ["mean |f_r| (N m) [interval]", "skewness [interval]", "skew sign (p)", "preferred"]
    headers += ["effective samples", "slips"]
    headers += ["status", "stop reason"]
    rows = []
    for r in sweep.get("points", []):
        cells = [r.get("point"), *(fmt(r.get(a)) for a in axes)]
        cells += [_interval_text(r, "mean_torque"), _interval_text(r, "skewness")]
        cells += [f"{fmt(r.get('skew_sign'))} ({fmt(r.get('skew_sign_p'))})", fmt(r.get("preferred"))]
        cells += [fmt(r.get("effective_sample_size")), fmt(r.get("n_slips")), fmt(r.get("status"))]
        cells.append(fmt(r.get("stop_reason")) + (f" ({r['error']})" if r.get("error") else ""))
        rows.append(cells)
    return html.Table(rows, headers=headers, caption=f"{len(rows)} points ({sweep.get('mode', '?')} sweep)")


def yield_table(study: dict) -> html.Table:
    """One row per point of ``study.json``: its verdict, sign, spread ratio and cost of deciding
    (:func:`couette_dem.studies.figures.paper_comparison`) and its static torques against the
    random fiber bundles."""
    from couette_dem.presentation.torque_text import yield_text

    headers = ["point", "shape", "skew sign (p)", "spread ratio [interval]", "core-hours (still needed)"]
    headers.append("f_s / <f_s> against RFBM")
    yields = study.get("yield_vs_rfbm") or {}
    rows = []
    for r in study.get("paper_comparison") or []:
        ratio = f"{fmt(r.get('spread_ratio'))} [{fmt(r.get('spread_ratio_low'))}, {fmt(r.get('spread_ratio_high'))}]"
        hours = fmt(r.get("core_hours")) + (f" ({fmt(r['core_hours_needed'])})" if r.get("core_hours_needed") else "")
        sign = f"{fmt(r.get('skew_sign'))} ({fmt(r.get('skew_sign_p'))})"
        rows.append([r["point"], fmt(r.get("preferred")), sign, ratio, hours, yield_text(yields.get(r["point"]))])
    return html.Table(rows, headers=headers, caption="why each point's skew has its sign, and its yield torque")


def omega_c_table(omega_c: dict) -> html.Table:
    """The omega_c brackets of ``study.json``: one row per spring (and pooled) and criterion."""
    rows = []
    groups = [(f"kappa = {fmt(s.get('spring_constant'))}", s) for s in omega_c.get("springs") or []]
    if omega_c.get("pooled"):
        groups.append(("pooled", omega_c["pooled"]))
    for name, group in groups:
        for criterion, c in (group.get("criteria") or {}).items():
            bracket = f"[{fmt(c.get('omega_low'))}, {fmt(c.get('omega_high'))}]"
            rows.append(
                [name, criterion, fmt(c.get("transition")), fmt(c.get("omega_c")), bracket, c.get("note") or ""]
            )
    headers = ("spring", "criterion", "transition", "omega_c (rad/s)", "bracket (rad/s)", "note")
    paper = omega_c.get("paper") or {}
    caption = "omega_c: where the stick-slip (log-normal) regime ends"
    if paper:
        caption += (
            f"; the paper: {fmt(paper.get('omega_c'))} rad/s, plate-edge velocity "
            f"{fmt(paper.get('plate_edge_velocity_c'))} m/s"
        )
    return html.Table(rows, headers=headers, caption=caption)


def mohr_coulomb_table(mc: dict) -> html.Table:
    """The Mohr-Coulomb fit of ``study.json``: slope, intercept, mu_eff with intervals."""
    rows = [
        ("slope (m)", _interval_text(mc, "slope")),
        ("intercept (N m)", _interval_text(mc, "intercept")),
        ("intercept is zero (within its interval)", fmt(mc.get("intercept_is_zero"))),
        ("mu_eff = slope / r_eff", _interval_text(mc, "mu_eff")),
        ("effective radius (m)", fmt(mc.get("effective_radius"))),
        ("method / points / skipped", f"{mc.get('method')} / {fmt(mc.get('n_points'))} / {fmt(mc.get('skipped'))}"),
        ("reduced chi2", fmt(mc.get("reduced_chi2"))),
    ]
    if mc.get("mu_eff_note"):
        rows.append(("note", str(mc["mu_eff_note"])))
    return html.Table(rows, caption="Mohr-Coulomb: static torque against plate weight")


def sweep_report(
    sweep_dir: str | Path,
    *,
    out: str | Path | None = None,
    fbm: str | Sequence[str] | None = None,
    fbm_bundles: int = page_panels.FBM_BUNDLES,
) -> dict:
    """Write the HTML report of a sweep folder: its table, ``study.json``'s omega_c and
    Mohr-Coulomb numbers and the study's figures that exist (copied beside the page when it is
    written elsewhere); ``study.json`` and the figures are made first when it is missing.

    Parameters
    ----------
    sweep_dir : str or Path
        The sweep folder (holding ``sweep.json``).
    out : str or Path, optional
        The page (default ``SWEEP_DIR/report.html``).
    fbm : sequence of str, optional
        Threshold SPECs of a fiber bundle section, as :func:`couette_dem.runs.run_page.run_report`'s.
    fbm_bundles : int
        Bundles per family of that section.

    Returns
    -------
    dict
        As :func:`couette_dem.runs.run_page.run_report`, with ``kind`` "sweep".

    Raises
    ------
    ConfigError
        For a bad ``fbm`` SPEC, before anything is written.
    ReadError
        When the folder holds no ``sweep.json`` or it cannot be read.
    """
    specs = page_panels.fbm_specs(fbm)
    folder = Path(sweep_dir)
    if not (folder / files.SWEEP_JSON).is_file():
        raise ReadError(f"{folder} is not a sweep folder (no {files.SWEEP_JSON}); nothing was written")
    sweep = jsonio.read_json(folder / files.SWEEP_JSON, "sweep table")
    path = output_path(out, folder)
    study_file = folder / files.STUDY_SUMMARY_JSON
    if not study_file.is_file():
        from couette_dem.studies.figures import study_report

        study_report(folder)
    study = jsonio.read_json(study_file, "study summary") if study_file.is_file() else None
    absent: list[str] = []
    table = html.Section("Points", [sweep_table(sweep)], anchor="points")
    for r in sweep.get("points", []):
        if r.get("status") == "failed":
            table.blocks.append(
                html.Note(f"point {r.get('point')} failed, left out of the study: {r.get('error')}", "warning")
            )
    regimes = html.Section("Regimes", anchor="regimes")
    if study is None:
        absent.append(
            f"no {files.STUDY_SUMMARY_JSON} in this sweep: run 'couette-dem study {folder}' for omega_c, "
            "Mohr-Coulomb and the figures"
        )
    else:
        note = study.get("omega_c_note")
        if study.get("omega_c"):
            regimes.blocks.append(omega_c_table(study["omega_c"]))
            if note:
                regimes.blocks.append(html.Note(f"omega_c: {note}", "warning"))
        else:
            absent.append(f"no omega_c estimate: {note or 'the sweep does not vary drive.omega'}")
        if study.get("paper_comparison"):
            regimes.blocks.append(yield_table(study))
        if study.get("mohr_coulomb"):
            regimes.blocks.append(mohr_coulomb_table(study["mohr_coulomb"]))
        else:
            absent.append("no Mohr-Coulomb fit: it needs plate.mass swept over at least three values with slips")
    shown = html.Section("Figures", anchor="figures")
    figures = []
    for name, caption in STUDY_FIGURES:
        src = folder / name
        if not src.is_file():
            continue
        dest = path.parent / name
        if dest.resolve() != src.resolve():
            shutil.copyfile(src, dest)
        figures.append(dest)
        shown.blocks.append(html.Figure(dest, caption))
    if not figures:
        absent.append("no study figures in this sweep (none of " + ", ".join(n for n, _ in STUDY_FIGURES) + ")")
    parts = [table] + [s for s in (regimes, shown) if s.blocks]
    if not specs:
        return write_page(path, "sweep", folder, parts, absent, figures)
    section, summaries = page_panels.fbm_section(specs, path.parent, figures, bundles=fbm_bundles)
    return {**write_page(path, "sweep", folder, [*parts, section], absent, figures), "fbm": summaries}
