"""The key-value tables of a run folder's page (:mod:`couette_dem.runs.run_page`): the scene key
by key with where each value came from, the provenance, the plan's derived numbers, and the
torque statistics in a few lines; values with their units (SI, from the plan's summary).
"""

from __future__ import annotations

from dataclasses import MISSING, fields
from typing import Any

from couette_dem.presentation.text import Row, fmt
from couette_dem.presentation.torque_text import bound_rows
from couette_dem.runs.folder import RunFolder
from couette_dem.runs.provenance import Provenance
from couette_dem.scene import presets
from couette_dem.scene.plan import SUMMARY_UNITS
from couette_dem.scene.sections import SECTIONS

#: the derived numbers shown in the summary, in order (units from SUMMARY_UNITS)
DERIVED_KEYS = (
    "timestep",
    "timestep_fraction_of_rayleigh",
    "rayleigh_time",
    "plate_edge_velocity",
    "effective_radius",
    "normal_load",
    "spring_period",
    "expected_sliding_torque",
    "n_grains",
    "n_plate_beads",
    "n_atoms",
    "n_samples",
    "total_steps",
)


def table_rows(rows: list[Row]) -> list[tuple[str, str]]:
    """Text-report rows without their blank separator lines."""
    return [(label, value) for label, value in rows if label]


def _with_unit(value: object, unit: str) -> str:
    text = fmt(value)
    return text if not unit or unit == "-" or text == "-" else f"{text} {unit}"


def scene_rows(run: RunFolder) -> list[tuple[str, str, str, str]]:
    """Every key of the run's scene as (section.key, value, unit, origin): "file" when the
    folder's ``scene.toml`` gives it, "preset NAME" when ``numerics.preset`` fills it in, else
    "default".

    Raises
    ------
    ReadError, ConfigError
        Without ``scene.toml``, or when it is not a valid scene.
    """
    from couette_dem.scene import config

    scene = run.scene()
    given = config.parse_toml(run.scene_text(), source=str(run.scene_file))
    preset = presets.PRESETS.get(scene.numerics.preset, {})
    out = []
    for section, cls in SECTIONS.items():
        mine = given.get(section) or {}
        for f in fields(cls):
            value = getattr(getattr(scene, section), f.name)
            if f.name in mine:
                origin = "file"
            elif (section, f.name) in preset:
                origin = f"preset {scene.numerics.preset}"
            else:
                origin = "default" if f.default is not MISSING else "derived"
            shown = "(derived)" if value is None else fmt(value) if isinstance(value, (int, float)) else str(value)
            out.append((f"{section}.{f.name}", shown, f.metadata["unit"], origin))
    return out


def provenance_rows(prov: Provenance) -> list[tuple[str, str]]:
    """Engine version, ranks, wall time, host, dates and hashes of a run's provenance."""
    values = (
        ("engine", prov.engine_version, ""),
        ("couette_dem", prov.couette_dem_version, ""),
        ("MPI ranks", prov.ranks, ""),
        ("engine wall time", prov.wall_time_s, "s"),
        ("throughput", prov.atom_steps_per_s, "atom-steps/s"),
        ("host", prov.host, ""),
        ("platform", prov.platform, ""),
        ("CPUs", prov.cpu_count, ""),
        ("started", prov.started, ""),
        ("finished", prov.finished, ""),
        ("scene sha256", prov.scene_sha256, ""),
    )
    rows = [(label, _with_unit(value, unit)) for label, value, unit in values if value is not None]
    if prov.invocations:
        rows.append(("engine invocations", str(len(prov.invocations))))
    if prov.bed is not None and prov.bed.key:
        rows.append(("prepared bed", f"{prov.bed.key} ({prov.bed.folder})"))
    return rows


def derived_rows(derived: dict[str, Any], stats: dict | None, profile: dict | None) -> list[tuple[str, str]]:
    """The derived numbers of the plan (time step, plate-edge velocity, ...) with mu_eff from the
    torque statistics and the inertial number from the bed profile when those exist."""
    rows = [(key, _with_unit(derived[key], SUMMARY_UNITS.get(key, ""))) for key in DERIVED_KEYS if key in derived]
    scaling = (stats or {}).get("scaling") or {}
    if scaling.get("mu_eff") is not None:
        rows.append(("mu_eff = |f| / (M g r_eff) (torque statistics)", fmt(scaling["mu_eff"])))
    if profile is not None:
        if profile.get("mu_eff") is not None:
            rows.append(("mu_eff (bed profile)", fmt(profile["mu_eff"])))
        rows.append(("inertial number of the band (bed profile)", fmt(profile.get("inertial_number"))))
    return rows


def torque_headline(stats: dict) -> list[tuple[str, str]]:
    """The torque statistics in a few lines, with their intervals (N m): mean, std and skewness
    of |f_r|, the log-normal's parameters, the shape verdict, slips and mu_eff."""
    rt = stats.get("reaction_torque") or {}
    rows = [
        ("|f_r| mean / std / skewness", f"{fmt(rt.get('mean'))} / {fmt(rt.get('std'))} / {fmt(rt.get('skewness'))}")
    ]
    logn = stats.get("lognormal") or {}
    ci = logn.get("ci") or {}
    for key in ("fbar", "f0", "sigma"):
        if key in logn:
            rows.append(
                (
                    f"log-normal {key}",
                    fmt(logn[key]) + (f" [{fmt(ci[key][0])}, {fmt(ci[key][1])}]" if ci.get(key) else ""),
                )
            )
    rows.append(
        ("shape", f"{fmt(stats.get('preferred'))} ({fmt(stats.get('effective_sample_size'))} effective samples)")
    )
    sign = stats.get("skew_sign") or {}
    if sign:
        rows.append(("sign of the skewness", f"{sign['sign']} (one-sided p = {fmt(sign['p_value'])})"))
    rows += bound_rows(stats, intervals=False)
    rows.append(("slips", fmt(stats.get("n_slips"))))
    ratio = (stats.get("slips") or {}).get("spread_ratio") or {}
    if ratio.get("skew_expected"):
        rows.append(("spread ratio std(f_s) / std(arrest)", f"{fmt(ratio.get('value'))}: {ratio['skew_expected']}"))
    return rows
