"""Dimensionless numbers for comparing a scaled cell with the paper's: mu_eff, the plate-edge
velocity and the normal load (the like-with-like comparison of the torque statistics)."""

from __future__ import annotations

from couette_dem.geometry.constants import GRAVITY, effective_radius


def scaling(magnitude_mean: float, plate_mass: float | None, cell_radii: tuple | None, drive_omega: float) -> dict:
    """Dimensionless numbers for comparing a scaled cell with the paper's.

    ``mu_eff`` = mean |f_r| / (M g r_eff), r_eff = (2/3)(Ro^3 - Ri^3)/(Ro^2 - Ri^2) (0.1438 m in the
    paper's cell); ``plate_edge_velocity`` = omega0 Ro (m/s). None where the mass or the radii
    are not known (a recording analysed without them).
    """
    out: dict[str, float | None] = {
        "mu_eff": None,
        "effective_radius": None,
        "plate_edge_velocity": None,
        "normal_load": None,
    }
    if cell_radii is not None:
        out["effective_radius"] = effective_radius(*cell_radii)
        out["plate_edge_velocity"] = drive_omega * cell_radii[1]
    if plate_mass is not None:
        out["normal_load"] = plate_mass * GRAVITY
        if out["effective_radius"]:
            out["mu_eff"] = magnitude_mean / (plate_mass * GRAVITY * out["effective_radius"])
    return out
