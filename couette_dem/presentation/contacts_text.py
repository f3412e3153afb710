"""Text report of the contact forces (``couette-dem contacts``), for :func:`couette_dem.presentation.text.table`."""

from __future__ import annotations

from couette_dem.presentation.text import Row, fmt


def _ci_scheme(nf: dict) -> str:
    if nf.get("tail_rate_ci_block") is None:
        return nf["tail_rate_ci_method"]
    return f"{nf['tail_rate_ci_resampling']}, blocks of {nf['tail_rate_ci_block']}"


def _block_rows(prefix: str, r: dict) -> list[Row]:
    nf = r["normal_force"]
    fab = r["fabric"]
    st = r["stress"]
    rows = [
        (f"{prefix}contacts per snapshot", fmt(r["n_contacts_mean"])),
        (f"{prefix}mean normal force (N)", f"{fmt(nf['mean'])} ({nf['n_tensile']} of {nf['n']} <= 0 left out)"),
        (
            f"{prefix}tail rate of f/<f> above 1",
            f"{fmt(nf['tail_rate'])}   95 % CI {fmt(nf['tail_rate_ci'])} ({_ci_scheme(nf)}; {nf['n_tail']} contacts)",
        ),
        (f"{prefix}stretched exponent beta", f"{fmt(nf['tail_beta'])} +- {fmt(nf['tail_beta_stderr'])}"),
        (f"{prefix}strong contacts: fraction", fmt(r["strong_fraction"])),
        (
            f"{prefix}strong share of force / shear stress / pressure",
            f"{fmt(r['strong_force_share'])} / {fmt(r['strong_shear_stress_share'])} / "
            f"{fmt(r['strong_pressure_share'])}",
        ),
        (
            f"{prefix}fabric anisotropy (all/strong/weak), 3D (5/2)(l1-l3)",
            f"{fmt(fab['anisotropy'])} / {fmt((fab['strong'] or {}).get('anisotropy'))} / "
            f"{fmt((fab['weak'] or {}).get('anisotropy'))}",
        ),
        (
            f"{prefix}fabric major direction (r, theta, z)",
            f"{fmt(fab['direction'])}, {fmt(fab['angle_from_vertical_deg'])} deg from vertical",
        ),
        (f"{prefix}stress zz / z-theta (Pa)", f"{fmt(st['tensor'][2][2])} / {fmt(st['tensor'][2][1])}"),
        (f"{prefix}shear-to-normal sigma_z,theta/sigma_zz", fmt(st["shear_to_normal"])),
    ]
    return rows


def contacts_rows(result: dict) -> list[Row]:
    """The report of ``contacts``: forces (N), stresses (Pa), tail rates, fabric and the RFBM
    comparison, for the bed and the band under the plate (JSON-ready ``result``)."""
    tc = result["torque_check"]
    rows = [("snapshots", f"{result['n_snapshots']} (steps {result['steps'][0]} .. {result['steps'][-1]})")]
    rows += _block_rows("bed: ", result)
    rows.append(("", ""))
    band = result["band"]
    rows.append(("band thickness (m)", f"{fmt(band['thickness'])} ({result['band_source']}: {result['band_note']})"))
    rows += _block_rows("band: ", band)
    rows.append(("", ""))
    rows.append(("mu_eff = |<contact torque>| / (M g r_eff)", fmt(result.get("mu_eff"))))
    rows.append(("torque balance, largest relative error", fmt(tc["relative_error"])))
    rows.append(("  without the contact torques", fmt(tc["centres_only_relative_error"])))
    wb = result.get("weight_balance")
    if wb:
        rows.append(("wall support / weight - 1 (mean)", fmt(wb["relative_error_mean"])))
    rf = result.get("rfbm")
    if rf:
        rows.append(("", ""))
        rows.append(("RFBM", f"N = {rf['n_fibers']}, {rf['n_bundles']} bundles, {rf['thresholds']}"))
        rows.append(("compared", rf["compared"]))
        rows.append(("reference", rf["reference"]))
        rows.append(("tail KS distance contacts / RFBM loads", fmt(rf["ks_distance"])))
        rows.append(("tail KS distance contacts / exp(-x), rate 1", fmt(rf["ks_distance_paper"])))
        rows.append(
            (
                "tail rate contacts - loads",
                f"{fmt(rf['tail_rate_difference'])} +- {fmt(rf['tail_rate_difference_halfwidth'])}",
            )
        )
    rows.append(("contacts file", result["contacts_h5"]))
    for note in result.get("notes", []):
        rows.append(("note", note))
    return rows
