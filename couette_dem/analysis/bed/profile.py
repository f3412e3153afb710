"""Where the bed shears: velocity, packing and order profiles of the bed from particle snapshots.

Input are snapshots of all atoms (``dump custom`` columns ``id type x y z vx vy vz radius``,
SI units; atom types 1 plate bead, 2 free grain, 3 glued floor grain), e.g. from
:func:`couette_dem.engine.dumps.iter_snapshots`; any object ``s`` with ``s["x"]`` etc. will do (a
dict of arrays too). The cell axis is z, the floor the plane z = 0. Everything is
time-averaged over the snapshots given.

The sums over snapshots (:class:`ProfileAccumulator`) and :func:`bed_profile` are here; the
formulas they use (annulus area, the plate's rigid rotation, inertial number, effective
friction) are in :mod:`couette_dem.analysis.bed.measures`, the band and its intervals in
:mod:`couette_dem.analysis.bed.profile_stats`, the order of the bed in
:mod:`couette_dem.analysis.bed.order`.

Definitions
-----------
Bins
    Horizontal slabs ``[k h, (k+1) h)`` from the floor up, ``h`` = ``bin_width`` (default a
    quarter of a grain diameter d). A grain belongs to the bin of its centre.
Velocity profile ``v_theta``
    Per bin, the mean angular velocity of the free grains, omega_g = v_theta / r with v_theta =
    (x vy - y vx) / r, over all grains and snapshots in the bin, divided by the plate's mean
    angular velocity over the same snapshots (a ratio of time averages, so that a plate at rest
    in a stick phase does not blow the ratio up). The plate's angular velocity of a snapshot is
    that of a rigid rotation fitted to its beads, Omega = sum(x vy - y vx) / sum(x^2 + y^2).
Packing fraction ``phi``
    Per bin, the volume of the free grains' spheres that lies inside the slab (exact
    spherical-cap slices), over the annulus area pi (Ro^2 - Ri^2) times h, averaged over the
    snapshots.
Shear band
    From the normalised profile u(z) of the populated bins (mean height of their grain centres)
    and the floor point (z_f, 0): z_f = 0 on a flat floor, the mean height of the glued grains'
    centres on a rough one, both at rest. ``u_top`` is the grain-weighted mean of u over the
    top layer (bins within half a d of the highest populated bin: the grains at the plate).
    Scanning down from the top, z90, z50 and z10 are the first heights where u falls below
    0.9, 0.5 and 0.1 u_top (linear interpolation). ``center`` = z50 / d, measured from the
    floor plane z = 0; ``width`` = (z90 - z10) / d. An exponential decay below the plate,
    u = exp(-(H - z) / lambda), gives width = lambda ln 9 / d whatever u_top; a linear profile
    u = z / H gives 0.8 u_top H / d; a bed that slides on a flat floor as a block gives a band
    between the floor and the lowest grains (width 0.5, centre 0.31).
Slips
    ``floor_slip`` = u of the bottom layer (bins within half a d of the lowest populated bin):
    ~1 when the whole bed slides on the floor, 0 when the floor holds it. ``plate_slip`` =
    1 - u_top: 0 when the top grains move with the plate.
Intervals (:mod:`couette_dem.analysis.bed.profile_stats`)
    ``plate_slip_ci``, ``floor_slip_ci``, ``band_centre_ci``, ``band_width_ci``: 95 % intervals
    over the snapshots (over time in one run, not between beds): Student t intervals from the
    spread of the band of 5-10 batches of consecutive snapshots, each about four correlation
    times of the snapshots long when there are enough of them; ``resampling`` says how
    (batches, their length, the correlation time), or why there is none (under 10 snapshots).
Granular temperature
    T = <|v - <v>_bin|^2> / 3 (m2/s2), the fluctuation about the bin's mean flow of the same
    snapshot (mean radial and vertical velocity and mean angular velocity times r), averaged
    over grains and snapshots; ``granular_temperature`` is the grain-weighted mean over the
    bins between z10 and z90 (the bin nearest z50 if none lies there).
Inertial number
    I = gamma_dot d / sqrt(P / rho) in the band, gamma_dot = 0.8 u_top |Omega| r_m / (z90 - z10)
    (the mean velocity gradient across the band at the area-mean radius r_m =
    (2/3)(Ro^3 - Ri^3)/(Ro^2 - Ri^2), time-averaged), P = M g / A + rho g int_{z50} phi dz at
    the band centre: the plate's weight over the annulus area plus the grains above (no wall
    friction, i.e. no Janssen screening), rho the grains' material density.
Effective friction
    mu_eff = |mean contact torque| / (M g r_eff), r_eff = (2/3)(Ro^3 - Ri^3)/(Ro^2 - Ri^2): a
    uniform shear stress mu_eff M g / A over the plate gives exactly this torque. From the
    trace, with a block standard error (10 blocks).
Order of the bed (:mod:`couette_dem.analysis.bed.order`)
    The bulk is the part of the channel at least ``bulk_margin`` (default 2 d) from the floor
    plane, from the plate's bead bottoms (or the top of the bed without a plate) and from both
    walls. ``packing_fraction``: the volume of the grains centred in the bulk over its volume
    (unbiased for a homogeneous bulk). ``layering_amplitude`` (and ``layering_period``, d): of
    phi(z) over the bins in the bulk's height range, at least 2 d of them. ``q6``: the global
    Steinhardt Q6 of all bonds (neighbours within 1.2 d) of the bulk's grains per snapshot,
    averaged (fcc 0.5745, hcp 0.4848, random ~0); ``q6_local``: the mean of the grains' own q6.
    None when the bed is too thin (or the channel too narrow) to have a bulk.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from numpy.typing import ArrayLike

from couette_dem.analysis.bed.accumulator import ProfileAccumulator, snapshot_columns
from couette_dem.analysis.bed.measures import effective_friction
from couette_dem.common.errors import InputDataError
from couette_dem.geometry.constants import GRAVITY, effective_radius


def bed_profile(
    snapshots: Iterable[Any],
    *,
    inner_radius: float,
    outer_radius: float,
    diameter: float,
    density: float | None = None,
    plate_mass: float | None = None,
    contact_torque: ArrayLike | None = None,
    drive_omega: float | None = None,
    plate_omega: float | None = None,
    bin_width: float | None = None,
    bulk_margin: float = 2.0,
    skip: int = 0,
    hook: Callable[[Any], object] | None = None,
    gravity: float = GRAVITY,
    confidence: float = 0.95,
) -> dict:
    """Time-averaged profiles of the bed and where it shears.

    Parameters
    ----------
    snapshots : iterable
        Particle snapshots (:class:`couette_dem.engine.dumps.Snapshot` or dicts of arrays with the
        columns of :data:`~couette_dem.analysis.bed.accumulator.COLUMNS`, SI units); read once, in order.
    inner_radius, outer_radius : float
        Channel radii Ri, Ro, m.
    diameter : float
        Grain diameter d, m.
    density : float, optional
        Grain material density, kg/m3 (for the pressure and the inertial number).
    plate_mass : float, optional
        Plate mass M, kg (for the pressure and mu_eff).
    contact_torque : array_like, optional
        The trace's contact torque, N m (for mu_eff).
    drive_omega : float, optional
        Motor angular velocity omega0, rad/s (for ``plate_edge_velocity`` = omega0 Ro).
    plate_omega : float, optional
        Plate angular velocity, rad/s, for snapshots without plate beads.
    bin_width : float, optional
        Bin height, m (default d / 4).
    bulk_margin : float
        Distance of the bulk from the floor plane and the plate, grain diameters (default 2).
    skip : int
        Leave out the first ``skip`` snapshots.
    hook : callable, optional
        Called with each snapshot used (e.g. to write it out).
    gravity : float
        m/s2.
    confidence : float
        Of the intervals of the slips and of the band over snapshots (t-intervals of batches of
        consecutive snapshots; :func:`couette_dem.analysis.bed.profile_stats.band_intervals`).

    Returns
    -------
    dict
        JSON-ready; lengths m, velocities m/s, angular velocities rad/s, temperature m2/s2, pressure Pa,
        shear rate 1/s; band centre and width in grain diameters. Keys: ``z`` (bin centres), ``z_mean``
        (mean centre height of the bin's grains), ``counts`` (grains per snapshot), ``v_theta``
        (omega_grain / omega_plate), ``omega_grains``, ``phi``, ``granular_temperature_profile``,
        ``shear_band`` {center, width, z10, z50, z90, u_top, u_bottom}, ``floor_slip``, ``plate_slip``,
        their intervals over snapshots ``plate_slip_ci``, ``floor_slip_ci``, ``band_centre_ci``,
        ``band_width_ci`` ([low, high] or None) and how they were made, ``resampling``,
        ``granular_temperature`` (band), ``shear_rate``, ``pressure``, ``inertial_number``, ``mu_eff``,
        ``mu_eff_se``, ``r_eff``, ``mean_contact_torque``, ``plate_omega`` (mean), ``plate_omega_std``,
        ``plate_edge_velocity`` (omega0 Ro), ``plate_edge_velocity_measured`` (|Omega| Ro), ``bed_top``,
        ``floor_height``, ``n_grains``, ``bed_packing_fraction`` (grain volume over annulus area times
        bed_top), ``bulk``, ``packing_fraction``, ``layering_amplitude``, ``layering_period`` (d),
        ``q6``, ``q6_local``, ``q6_snapshots``, ``q6_bonds``, ``n_snapshots``, ``steps``, ``bin_width``,
        ``bin_width_d``, ``diameter``. Undefined values are None. Definitions: see the module docstring.
    """
    acc = ProfileAccumulator(
        inner_radius, outer_radius, diameter, bin_width=bin_width, bulk_margin=bulk_margin, plate_omega=plate_omega
    )
    for i, snap in enumerate(snapshots):
        if i < skip:
            continue
        acc.add(snapshot_columns(snap), step=getattr(snap, "step", None))
        if hook is not None:
            hook(snap)
    if not acc.per_snapshot["plate_omega"]:
        raise InputDataError(f"no particle snapshots to analyse (skip = {skip})")
    out = acc.result(density=density, plate_mass=plate_mass, gravity=gravity, confidence=confidence)
    out["mu_eff"] = out["mu_eff_se"] = out["mean_contact_torque"] = None
    out["r_eff"] = effective_radius(inner_radius, outer_radius)
    if contact_torque is not None and plate_mass is not None:
        fr = effective_friction(contact_torque, plate_mass, inner_radius, outer_radius, gravity)
        out.update(mu_eff=fr["mu_eff"], mu_eff_se=fr["mu_eff_se"], mean_contact_torque=fr["mean_torque"])
    out["plate_edge_velocity"] = None if drive_omega is None else abs(drive_omega) * outer_radius
    out["diameter"] = float(diameter)
    return out
