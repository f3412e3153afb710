"""Text report of a bed profile (``couette-dem profile``), for :func:`couette_dem.presentation.text.table`."""

from __future__ import annotations

from couette_dem.presentation.text import Row, fmt, interval

#: edge velocities of the paper's plate (Ro = 0.18 m), m/s: at its slow drive 0.01 rad/s and
#: at omega_c ~ 0.1 rad/s
PAPER_EDGE_VELOCITY = {"slow drive": 0.01 * 0.18, "omega_c": 0.1 * 0.18}


def profile_rows(r: dict, diameter: float) -> list[Row]:
    """The report of ``profile``: the shear band and slips (grain diameters ``d``), velocities (m/s),
    temperature (m2/s2), pressure (Pa) and the bed's order."""
    band = r["shear_band"]
    edge = ", ".join(f"{fmt(v)} m/s at the {k}" for k, v in PAPER_EDGE_VELOCITY.items())
    rows = [
        ("snapshots", f"{r['n_snapshots']} ({r['particle_file']}), {r['n_grains']} grains"),
        (
            "bins",
            f"{fmt(r['bin_width_d'])} d = {fmt(r['bin_width'])} m, floor to "
            f"{fmt(r['bed_top'] / diameter)} d (plate beads' bottom)",
        ),
        ("plate omega mean / std", f"{fmt(r['plate_omega'])} / {fmt(r['plate_omega_std'])} rad/s"),
        (
            "shear band centre / width",
            f"{fmt(band['center'])} d{interval(r.get('band_centre_ci'))} / {fmt(band['width'])} d"
            f"{interval(r.get('band_width_ci'))} from the floor "
            f"(u falls to 0.9 / 0.5 / 0.1 of u_top = {fmt(band['u_top'])})",
        ),
        (
            "floor slip / plate slip",
            f"{fmt(r['floor_slip'])}{interval(r.get('floor_slip_ci'))} / "
            f"{fmt(r['plate_slip'])}{interval(r.get('plate_slip_ci'))}",
        ),
        ("  intervals", r["resampling"]["scheme"] if r.get("resampling") else "-"),
        (
            "grains above the plate",
            "first / last snapshot: "
            + " / ".join(str(v) for v in (r["grains_above_plate"][:1] + r["grains_above_plate"][-1:]))
            or "-",
        ),
        ("granular temperature (band)", f"{fmt(r['granular_temperature'])} m2/s2"),
        ("shear rate / pressure (band)", f"{fmt(r['shear_rate'])} 1/s / {fmt(r['pressure'])} Pa"),
        ("inertial number (band)", fmt(r["inertial_number"])),
        ("mu_eff", f"{fmt(r['mu_eff'])} +- {fmt(r['mu_eff_se'])} (r_eff {fmt(r['r_eff'])} m)"),
        (
            "plate edge velocity omega0 Ro",
            f"{fmt(r['plate_edge_velocity'])} m/s (measured {fmt(r['plate_edge_velocity_measured'])}; paper {edge})",
        ),
        ("bed packing fraction", f"{fmt(r['bed_packing_fraction'])} (all grains, floor to plate)"),
    ]
    bulk = r["bulk"]
    if r["packing_fraction"] is None:
        rows.append(
            (
                "bulk",
                f"none: the bed is thinner than twice the margin of "
                f"{fmt(bulk['margin_d'])} d (or the channel narrower)",
            )
        )
    else:
        rows += [
            ("bulk packing fraction", fmt(r["packing_fraction"])),
            ("layering amplitude / period", f"{fmt(r['layering_amplitude'])} / {fmt(r['layering_period'])} d"),
            ("Q6 global / local", f"{fmt(r['q6'])} / {fmt(r['q6_local'])} (fcc 0.5745, hcp 0.4848)"),
        ]
    if r.get("truncated_tail"):
        rows.append(("note", "the dump's last snapshot is cut short (a run going on, or killed): left out"))
    if r.get("vtk"):
        rows.append(("VTK", r["vtk"]))
    if r.get("plot"):
        rows.append(("plot", r["plot"]))
    return rows
