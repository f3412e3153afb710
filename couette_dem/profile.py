"""Where the bed shears: velocity, packing and order profiles of the bed from particle snapshots.

Input are snapshots of all atoms (``dump custom`` columns ``id type x y z vx vy vz radius``,
SI units; atom types 1 plate bead, 2 free grain, 3 glued floor grain), e.g. from
:func:`couette_dem.dumps.iter_snapshots`; any object ``s`` with ``s["x"]`` etc. will do (a
dict of arrays too). The cell axis is z, the floor the plane z = 0. Everything is
time-averaged over the snapshots given.

Definitions
-----------
Bins
    Horizontal slabs ``[k h, (k+1) h)`` from the floor up, ``h`` = ``bin_width`` (default a
    quarter of a grain diameter d). A grain belongs to the bin of its centre.
Velocity profile ``v_theta``
    Per bin, the mean angular velocity of the free grains, omega_g = v_theta / r with
    v_theta = (x vy - y vx) / r, over all grains and snapshots in the bin, divided by the
    plate's mean angular velocity over the same snapshots (a ratio of time averages, so that a
    plate at rest in a stick phase does not blow the ratio up). The plate's angular velocity of
    a snapshot is that of a rigid rotation fitted to its beads,
    Omega = sum(x vy - y vx) / sum(x^2 + y^2).
Packing fraction ``phi``
    Per bin, the volume of the free grains' spheres that lies inside the slab (exact
    spherical-cap slices), over the annulus area pi (Ro^2 - Ri^2) times h, averaged over the
    snapshots.
Shear band
    From the normalised profile u(z) of the populated bins (mean height of their grain centres)
    and the floor point (z_f, 0): z_f = 0 on a flat floor, the mean height of the glued grains'
    centres on a rough one, both at rest. ``u_top`` is the mean of u over the top layer (bins
    within one d of the highest populated bin). Scanning down from the top, z90, z50 and z10
    are the first heights where u falls below 0.9, 0.5 and 0.1 u_top (linear interpolation).
    ``center`` = z50 / d, measured from the floor plane z = 0; ``width`` = (z90 - z10) / d. An
    exponential decay below the plate, u = exp(-(H - z) / lambda), gives
    width = lambda ln 9 / d; a linear profile over a bed of height H gives 0.8 H / d; a bed that
    slides on a flat floor as a block gives a band between the floor and the lowest grains
    (width ~0.5, center ~0.3).
Slips
    ``floor_slip`` = u of the bottom layer (bins within one d of the lowest populated bin): ~1
    when the whole bed slides on the floor, 0 when the floor holds it. ``plate_slip`` =
    1 - u_top: 0 when the top grains move with the plate.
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
Order of the bed
    The bulk is the part of the channel at least ``bulk_margin`` (default 2 d) from the floor
    plane, from the plate's bead bottoms (or the top of the bed without a plate) and from both
    channel walls. ``packing_fraction`` = the grain volume of the centres inside the bulk over
    the bulk's volume (unbiased for a homogeneous bulk); ``layering_amplitude`` is taken from
    phi(z) of the bins whose centres lie in the bulk's height range: a / c of the
    least-squares fit phi = c + a cos(2 pi z / lambda + p) over the bulk bins, the largest
    over lambda in [0.7, 1.3] d (fcc (111) layers: 0.816 d), needs a bulk of at least 2 d;
    ``q6`` = the global Steinhardt order of all bonds of the bulk's grains (neighbours, any
    free grain, within 1.2 d):
    q6m = mean over bonds of Y6m(bond direction), Q6 = sqrt(4 pi / 13 sum_m |q6m|^2), per
    snapshot, averaged: 0.5745 for fcc, 0.4848 for hcp, ~1/sqrt(bonds) for random points.
    It falls for a polycrystal of several orientations, so ``q6_local``, the mean over bulk
    grains of the same quantity from each grain's own bonds, is reported as well (0.5745 for
    fcc, 0.4848 for hcp; for disordered beds it depends on the number of neighbours: ~0.35-0.45
    for dense random packings, 0.54 for sparse random points): read it against a reference.
    All None when the bed is too thin (or the channel too narrow) to have a bulk.
"""

import math
from pathlib import Path

import numpy as np
from scipy import special
from scipy.spatial import cKDTree

from .errors import InputDataError, ReadError

#: gravitational acceleration, m/s2 (the deck's ``fix gravity``)
GRAVITY = 9.81

PLATE_BEAD, GRAIN, FLOOR_GRAIN = 1, 2, 3

#: columns every snapshot must have
COLUMNS = ("type", "x", "y", "z", "vx", "vy", "vz", "radius")

#: file names of the particle snapshots in a run folder, in the order looked for
PARTICLE_FILES = ("particles.dump", "particles.dump.gz")

#: default bin width, grain diameters
BIN_WIDTH = 0.25

#: neighbour cut-off of the bond-orientational order, grain diameters
Q6_CUTOFF = 1.2

#: periods searched for the layering of phi(z), grain diameters
LAYER_PERIODS = np.linspace(0.7, 1.3, 61)

#: the band fractions of u_top that define z90, z50, z10
BAND_LEVELS = (0.9, 0.5, 0.1)

#: smallest share of the fullest bin's grain count that a bin needs to enter the band analysis
MIN_BIN_SHARE = 0.02


# ----------------------------------------------------------------- geometry and kinematics
def annulus_area(inner_radius, outer_radius):
    """Area pi (Ro^2 - Ri^2) of the channel's cross-section, m2 (radii in m)."""
    return math.pi * (outer_radius**2 - inner_radius**2)


def effective_radius(inner_radius, outer_radius):
    """Torque radius (2/3)(Ro^3 - Ri^3)/(Ro^2 - Ri^2) of a uniform shear stress on the annulus,
    m; also the area-mean radius of the annulus (radii in m)."""
    return 2.0 / 3.0 * (outer_radius**3 - inner_radius**3) / (outer_radius**2 - inner_radius**2)


def azimuthal_velocity(x, y, vx, vy):
    """Azimuthal velocity v_theta = (x vy - y vx) / r, m/s (positions m, velocities m/s)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return (x * np.asarray(vy, float) - y * np.asarray(vx, float)) / np.hypot(x, y)


def rigid_angular_velocity(x, y, vx, vy):
    """Angular velocity about z of the rigid rotation that fits the velocities best, rad/s:
    sum(x vy - y vx) / sum(x^2 + y^2) (exact for a rigid body turning about the axis)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return float(np.sum(x * np.asarray(vy, float) - y * np.asarray(vx, float)) / np.sum(x * x + y * y))


def _volume_below(t, radius):
    """Volume of a sphere of ``radius`` below a plane at height ``t`` above its centre, m3."""
    t = np.clip(t, -radius, radius)
    return math.pi * (radius + t) ** 2 * (2.0 * radius - t) / 3.0


def slab_volume(zc, radius, z_lo, z_hi):
    """Volume of the spheres (centre heights ``zc``, radii ``radius``, m) between the planes
    ``z_lo`` and ``z_hi`` (m), exactly (spherical caps); m3, broadcast."""
    zc = np.asarray(zc, float)
    return _volume_below(np.asarray(z_hi) - zc, radius) - _volume_below(np.asarray(z_lo) - zc, radius)


def packing_fraction_profile(z, radius, edges, area):
    """Packing fraction in each horizontal slab of one configuration.

    Parameters
    ----------
    z, radius : array_like
        Sphere centre heights and radii, m.
    edges : array_like
        Slab edges, m, increasing (n + 1 values for n slabs).
    area : float
        Cross-section of the container, m2.

    Returns
    -------
    numpy.ndarray
        Volume of the spheres inside each slab over the slab's volume (n values).
    """
    edges = np.asarray(edges, float)
    z = np.asarray(z, float)[:, None]
    r = np.broadcast_to(np.asarray(radius, float), z.shape[:1])[:, None]
    vol = slab_volume(z, r, edges[None, :-1], edges[None, 1:]).sum(axis=0)
    return vol / (area * np.diff(edges))


# ----------------------------------------------------------------- bond-orientational order
def _y6(theta, phi):
    """Y_6^m(theta polar, phi azimuth) for m = 0..6, shape (7, n)."""
    m = np.arange(7)[:, None]
    if hasattr(special, "sph_harm_y"):  # scipy >= 1.15: sph_harm_y(n, m, polar, azimuth)
        return special.sph_harm_y(6, m, theta[None, :], phi[None, :])
    return special.sph_harm(m, 6, phi[None, :], theta[None, :])  # older: (m, n, azimuth, polar)


def _q_from_qm(qm):
    """sqrt(4 pi / 13 sum_{m=-6..6} |q6m|^2) from the m >= 0 components (|q_-m| = |q_m|)."""
    power = np.abs(qm[0]) ** 2 + 2.0 * np.sum(np.abs(qm[1:]) ** 2, axis=0)
    return np.sqrt(4.0 * math.pi / 13.0 * power)


def bond_order_q6(points, cutoff, centres=None):
    """Steinhardt bond-orientational order Q6 of a set of points.

    Parameters
    ----------
    points : array_like, shape (n, 3)
        Positions, m (any length unit).
    cutoff : float
        Two points closer than this are bonded (neighbours), same unit as ``points``.
    centres : array_like of bool, shape (n,), optional
        The points whose bonds count (e.g. grains away from the walls); default all. Their
        neighbours may be any point.

    Returns
    -------
    dict
        ``global``: Q6 of the mean of Y6m over every bond of a centre (a bond between two
        centres counts twice; Y6m is even, so bond directions do not matter): 0.5745 for fcc,
        0.4848 for hcp, ~0 for random points. ``local``: the mean over centres with at least one
        bond of each centre's own q6 (from its bonds only). ``n_bonds``: bonds counted (pairs
        times centres in them), ``n_centres``: centres with a bond. None values without bonds.
    """
    points = np.asarray(points, float)
    n = len(points)
    centres = np.ones(n, bool) if centres is None else np.asarray(centres, bool)
    empty = {"global": None, "local": None, "n_bonds": 0, "n_centres": 0}
    if n < 2 or not centres.any():
        return empty
    pairs = cKDTree(points).query_pairs(cutoff, output_type="ndarray")
    if len(pairs) == 0:
        return empty
    weight = centres[pairs[:, 0]].astype(float) + centres[pairs[:, 1]]
    keep = weight > 0
    pairs, weight = pairs[keep], weight[keep]
    if len(pairs) == 0:
        return empty
    bond = points[pairs[:, 1]] - points[pairs[:, 0]]
    length = np.linalg.norm(bond, axis=1)
    theta = np.arccos(np.clip(bond[:, 2] / length, -1.0, 1.0))
    phi = np.arctan2(bond[:, 1], bond[:, 0])
    y = _y6(theta, phi)  # (7, bonds)
    qm_global = (y * weight).sum(axis=1) / weight.sum()
    # per point: sum of Y6m over its bonds (each pair belongs to both of its ends)
    sums = np.zeros((7, n), complex)
    for end in (0, 1):
        idx = pairs[:, end]
        for m in range(7):
            sums[m] += np.bincount(idx, weights=y[m].real, minlength=n) \
                + 1j * np.bincount(idx, weights=y[m].imag, minlength=n)
    nb = np.bincount(pairs.ravel(), minlength=n)
    own = centres & (nb > 0)
    q_local = _q_from_qm(sums[:, own] / nb[own])
    return {"global": float(_q_from_qm(qm_global[:, None])[0]), "local": float(q_local.mean()),
            "n_bonds": int(weight.sum()), "n_centres": int(own.sum())}


# ----------------------------------------------------------------- profile analyses
def _crossing(z, u, level):
    """First height, scanning the points (z, u) in the order given, where u falls below
    ``level`` (linear interpolation); None if it never does."""
    below = np.flatnonzero(u < level)
    if below.size == 0:
        return None
    i = int(below[0])
    if i == 0:
        return float(z[0])
    z0, z1, u0, u1 = z[i - 1], z[i], u[i - 1], u[i]
    return float(z0 + (level - u0) * (z1 - z0) / (u1 - u0))


def shear_band(z, u, diameter, *, weights=None, floor_height=0.0, layer=1.0):
    """Centre, width and slips of the shear band from a normalised velocity profile.

    Parameters
    ----------
    z : array_like
        Heights of the profile points (populated bins), m, increasing, measured from the
        floor plane.
    u : array_like
        Grain angular velocity over the plate's at those heights (dimensionless).
    diameter : float
        Grain diameter d, m.
    weights : array_like, optional
        Weights of the points in the layer means (grain counts); default equal.
    floor_height : float
        Height of the floor's rest point (u = 0), m: 0 for a flat floor, the glued grains'
        centre height for a rough one.
    layer : float
        Thickness of the top and bottom layers, grain diameters.

    Returns
    -------
    dict
        ``center`` (z50 / d) and ``width`` ((z90 - z10) / d), grain diameters, both from the
        floor plane; ``z90``, ``z50``, ``z10`` (m); ``u_top``, ``u_bottom`` (the layer means);
        ``plate_slip`` = 1 - u_top; ``floor_slip`` = u_bottom. See the module's definitions.
        Band values are None when u_top <= 0 (nothing moves with the plate).
    """
    z = np.asarray(z, float)
    u = np.asarray(u, float)
    w = np.ones_like(z) if weights is None else np.asarray(weights, float)
    if z.size == 0:
        raise InputDataError("no populated bins: no velocity profile to analyse")
    top = z >= z[-1] - layer * diameter
    bottom = z <= z[0] + layer * diameter
    u_top = float(np.average(u[top], weights=w[top]))
    u_bottom = float(np.average(u[bottom], weights=w[bottom]))
    out = {"center": None, "width": None, "z90": None, "z50": None, "z10": None,
           "u_top": u_top, "u_bottom": u_bottom, "plate_slip": 1.0 - u_top, "floor_slip": u_bottom}
    if not u_top > 0:
        return out
    zs = np.append(z[::-1], floor_height)
    us = np.append(u[::-1], 0.0)
    z90, z50, z10 = (_crossing(zs, us, f * u_top) for f in BAND_LEVELS)
    out.update(z90=z90, z50=z50, z10=z10, center=z50 / diameter, width=(z90 - z10) / diameter)
    return out


def layering(z, phi, diameter, periods=LAYER_PERIODS):
    """Relative amplitude of the density layering phi(z) = c + a cos(2 pi z / lambda + p).

    Parameters
    ----------
    z, phi : array_like
        Bin centres (m) and packing fractions of the bins to use (the bulk).
    diameter : float
        Grain diameter d, m.
    periods : array_like
        Periods lambda tried, grain diameters.

    Returns
    -------
    dict
        ``amplitude`` a / c of the least-squares fit, the largest over ``periods``;
        ``period`` (grain diameters) where it is found; None values with fewer than 5 bins.
    """
    z, phi = np.asarray(z, float), np.asarray(phi, float)
    if z.size < 5:
        return {"amplitude": None, "period": None}
    best = (-1.0, None)
    for lam in periods:
        arg = 2.0 * math.pi * z / (lam * diameter)
        basis = np.column_stack([np.ones_like(z), np.cos(arg), np.sin(arg)])
        coef, *_ = np.linalg.lstsq(basis, phi, rcond=None)
        amp = math.hypot(coef[1], coef[2]) / coef[0] if coef[0] > 0 else math.nan
        if amp > best[0]:
            best = (amp, float(lam))
    return {"amplitude": float(best[0]), "period": best[1]}


def inertial_number(shear_rate, diameter, pressure, density):
    """Inertial number I = gamma_dot d / sqrt(P / rho) (shear rate 1/s, diameter m, pressure
    Pa, density kg/m3); dimensionless."""
    return shear_rate * diameter / math.sqrt(pressure / density)


def effective_friction(contact_torque, plate_mass, inner_radius, outer_radius, gravity=GRAVITY):
    """Effective friction of the bed under the plate from the trace.

    Parameters
    ----------
    contact_torque : array_like
        Torque of the grains on the plate, N m (<= 0 on average).
    plate_mass : float
        Plate mass M, kg.
    inner_radius, outer_radius : float
        Channel radii Ri, Ro, m.
    gravity : float
        m/s2.

    Returns
    -------
    dict
        ``mu_eff`` = |mean torque| / (M g r_eff) and its block standard error ``mu_eff_se``
        (10 blocks; None under 20 samples), ``r_eff`` (m), ``mean_torque`` (N m, signed).
    """
    from .stats import block_standard_error

    tq = np.asarray(contact_torque, float)
    tq = tq[np.isfinite(tq)]
    if tq.size == 0:
        raise InputDataError("no finite contact torque samples")
    r_eff = effective_radius(inner_radius, outer_radius)
    scale = plate_mass * gravity * r_eff
    se = block_standard_error(tq) / scale if tq.size >= 20 else None
    return {"mu_eff": abs(float(tq.mean())) / scale, "mu_eff_se": se, "r_eff": r_eff,
            "mean_torque": float(tq.mean())}


# ----------------------------------------------------------------- accumulation over snapshots
def snapshot_columns(snapshot):
    """The columns of :data:`COLUMNS` of one snapshot as float arrays (a dict)."""
    kind = getattr(snapshot, "kind", "atoms")
    if kind != "atoms":
        raise InputDataError(f"snapshot at step {getattr(snapshot, 'step', '?')} holds {kind!r}, "
                             "not atoms: particle snapshots are needed")
    out, missing = {}, []
    for name in COLUMNS:
        try:
            out[name] = np.asarray(snapshot[name], dtype=float)
        except (KeyError, IndexError, ValueError):
            missing.append(name)
    if missing:
        have = getattr(snapshot, "columns", None)
        raise InputDataError(f"snapshot at step {getattr(snapshot, 'step', '?')} lacks columns "
                             f"{missing}" + (f" (it has {list(have)})" if have is not None else "")
                             + f"; needed: {' '.join(COLUMNS)}")
    return out


class ProfileAccumulator:
    """Sums over snapshots for :func:`bed_profile` (bins grow upwards as needed).

    Parameters
    ----------
    inner_radius, outer_radius : float
        Channel radii, m.
    diameter : float
        Grain diameter d, m.
    bin_width : float, optional
        Bin height, m; default d / 4.
    bulk_margin : float
        Distance of the bulk from the floor plane and from the plate, grain diameters.
    plate_omega : float, optional
        Plate angular velocity (rad/s) for snapshots without plate beads.
    """

    def __init__(self, inner_radius, outer_radius, diameter, *, bin_width=None, bulk_margin=2.0,
                 plate_omega=None):
        if not 0 < inner_radius < outer_radius:
            raise InputDataError(f"channel radii {inner_radius}, {outer_radius} m: need 0 < Ri < Ro")
        if not diameter > 0:
            raise InputDataError(f"grain diameter {diameter} m: must be > 0")
        self.ri, self.ro, self.d = float(inner_radius), float(outer_radius), float(diameter)
        self.h = float(bin_width) if bin_width else BIN_WIDTH * self.d
        if not self.h > 0:
            raise InputDataError(f"bin width {bin_width} m: must be > 0")
        self.margin = float(bulk_margin) * self.d
        self.fallback_omega = plate_omega
        self.area = annulus_area(self.ri, self.ro)
        self.sums = {k: np.zeros(0) for k in ("n", "z", "omega", "fluct2", "volume")}
        self.plate_omega, self.bed_top, self.steps, self.q6 = [], [], [], []
        self.floor_z, self.grain_volume, self.n_grains, self.bulk_phi = [], [], [], []

    def _grow(self, n):
        for key, arr in self.sums.items():
            if arr.size < n:
                self.sums[key] = np.concatenate([arr, np.zeros(n - arr.size)])

    def add(self, cols, step=None):
        """Add one snapshot given as a dict of the :data:`COLUMNS` arrays (SI units)."""
        kind = np.rint(cols["type"]).astype(int)
        grain, plate, floor = kind == GRAIN, kind == PLATE_BEAD, kind == FLOOR_GRAIN
        if not grain.any():
            raise InputDataError(f"snapshot at step {step}: no free grains (type {GRAIN})")
        x, y, z = (cols[k][grain] for k in ("x", "y", "z"))
        vx, vy, vz = (cols[k][grain] for k in ("vx", "vy", "vz"))
        rad = cols["radius"][grain]
        if plate.any():
            om_p = rigid_angular_velocity(cols["x"][plate], cols["y"][plate], cols["vx"][plate],
                                          cols["vy"][plate])
            top = float(np.min(cols["z"][plate] - cols["radius"][plate]))
        elif self.fallback_omega is not None:
            om_p = float(self.fallback_omega)
            top = float(np.max(z + rad))
        else:
            raise InputDataError(f"snapshot at step {step}: no plate beads (type {PLATE_BEAD}) to "
                                 "take the plate's angular velocity from, and none given")
        self.plate_omega.append(om_p)
        self.bed_top.append(top)
        self.steps.append(step)
        self.floor_z.append(float(np.mean(cols["z"][floor])) if floor.any() else 0.0)
        self.grain_volume.append(float(np.sum(4.0 / 3.0 * math.pi * rad**3)))
        self.n_grains.append(int(grain.sum()))

        r = np.hypot(x, y)
        vr = (x * vx + y * vy) / r
        vt = (x * vy - y * vx) / r
        om = vt / r
        k = np.floor(np.maximum(z, 0.0) / self.h).astype(int)
        k_lo = np.floor(np.maximum(z - rad, 0.0) / self.h).astype(int)
        k_hi = np.floor(np.maximum(z + rad, 0.0) / self.h).astype(int)
        nb = int(max(k.max(), k_hi.max())) + 1
        self._grow(nb)
        cnt = np.bincount(k, minlength=nb).astype(float)
        safe = np.where(cnt > 0, cnt, 1.0)
        mean_vr = np.bincount(k, vr, nb) / safe
        mean_vz = np.bincount(k, vz, nb) / safe
        mean_om = np.bincount(k, om, nb) / safe
        fl2 = (vr - mean_vr[k]) ** 2 + (vt - mean_om[k] * r) ** 2 + (vz - mean_vz[k]) ** 2
        s = self.sums
        s["n"][:nb] += cnt
        s["z"][:nb] += np.bincount(k, z, nb)
        s["omega"][:nb] += np.bincount(k, om, nb)
        s["fluct2"][:nb] += np.bincount(k, fl2, nb)
        for j in range(int((k_hi - k_lo).max()) + 1):
            kb = k_lo + j
            sel = kb <= k_hi
            vol = slab_volume(z[sel], rad[sel], kb[sel] * self.h, (kb[sel] + 1) * self.h)
            s["volume"][:nb] += np.bincount(kb[sel], vol, nb)

        bulk = ((z >= self.margin) & (z <= top - self.margin)
                & (r >= self.ri + self.margin) & (r <= self.ro - self.margin))
        bulk_volume = (math.pi * ((self.ro - self.margin) ** 2 - (self.ri + self.margin) ** 2)
                       * (top - 2.0 * self.margin))
        if bulk_volume > 0 and self.ro - self.ri > 2.0 * self.margin:
            self.bulk_phi.append(float(np.sum(4.0 / 3.0 * math.pi * rad[bulk] ** 3)) / bulk_volume)
        if bulk.any():
            pts = np.column_stack([x, y, z])
            self.q6.append(bond_order_q6(pts, Q6_CUTOFF * self.d, centres=bulk))

    # ------------------------------------------------------------------ results
    def result(self, *, density=None, plate_mass=None, gravity=GRAVITY):
        """The profile and its measures, a JSON-ready dict (see :func:`bed_profile`)."""
        ns = len(self.plate_omega)
        if ns == 0:
            raise InputDataError("no snapshots to average")
        s = self.sums
        nb = int(np.flatnonzero(s["volume"] > 0).max()) + 1
        n, vol = s["n"][:nb], s["volume"][:nb]
        filled = n > 0
        safe = np.where(filled, n, 1.0)
        om_p = float(np.mean(self.plate_omega))
        centres = (np.arange(nb) + 0.5) * self.h
        z_mean = np.where(filled, s["z"][:nb] / safe, np.nan)
        om_bin = np.where(filled, s["omega"][:nb] / safe, np.nan)
        u = om_bin / om_p if om_p != 0 else np.full(nb, np.nan)
        temp = np.where(filled, s["fluct2"][:nb] / (3.0 * safe), np.nan)
        phi = vol / (self.area * self.h * ns)
        top = float(np.mean(self.bed_top))
        floor_z = float(np.mean(self.floor_z))

        used = n >= max(1.0, MIN_BIN_SHARE * n.max())
        band = shear_band(z_mean[used], u[used], self.d, weights=n[used], floor_height=floor_z)
        t_band, gamma_dot, pressure, inertial = None, None, None, None
        if band["z50"] is not None:
            zu, nu, tu = z_mean[used], n[used], temp[used]
            inside = (zu >= band["z10"]) & (zu <= band["z90"])
            if not inside.any():
                inside = np.arange(zu.size) == int(np.argmin(np.abs(zu - band["z50"])))
            t_band = float(np.average(tu[inside], weights=nu[inside]))
            thick = band["z90"] - band["z10"]
            if thick > 0:
                r_m = effective_radius(self.ri, self.ro)
                gamma_dot = 0.8 * band["u_top"] * abs(om_p) * r_m / thick
            if density is not None and plate_mass is not None:
                lo = np.clip(np.arange(nb) * self.h, band["z50"], None)
                hi = np.clip((np.arange(nb) + 1) * self.h, band["z50"], None)
                overburden = density * gravity * float(np.sum(phi * (hi - lo)))
                pressure = plate_mass * gravity / self.area + overburden
                if gamma_dot is not None:
                    inertial = inertial_number(gamma_dot, self.d, pressure, density)

        bulk = (centres >= self.margin) & (centres <= top - self.margin)
        packing = float(np.mean(self.bulk_phi)) if self.bulk_phi else None
        span = float(np.ptp(centres[bulk])) if bulk.any() else 0.0
        layer = (layering(centres[bulk], phi[bulk], self.d) if span >= 2 * self.d
                 else {"amplitude": None, "period": None})
        q6g = [q["global"] for q in self.q6 if q["global"] is not None]
        q6l = [q["local"] for q in self.q6 if q["local"] is not None]

        def clean(a):
            return [None if not np.isfinite(v) else float(v) for v in a]

        return {
            "n_snapshots": ns,
            "steps": [int(v) if v is not None else None for v in self.steps],
            "bin_width": self.h,
            "bin_width_d": self.h / self.d,
            "z": clean(centres),
            "z_mean": clean(z_mean),
            "counts": clean(n / ns),
            "v_theta": clean(u),
            "omega_grains": clean(om_bin),
            "phi": clean(phi),
            "granular_temperature_profile": clean(temp),
            "plate_omega": om_p,
            "plate_omega_std": float(np.std(self.plate_omega)),
            "plate_edge_velocity_measured": abs(om_p) * self.ro,
            "bed_top": top,
            "floor_height": floor_z,
            "n_grains": int(round(np.mean(self.n_grains))),
            "bed_packing_fraction": float(np.mean(self.grain_volume)) / (self.area * top),
            "shear_band": {"center": band["center"], "width": band["width"],
                           "z10": band["z10"], "z50": band["z50"], "z90": band["z90"],
                           "u_top": band["u_top"], "u_bottom": band["u_bottom"]},
            "floor_slip": band["floor_slip"],
            "plate_slip": band["plate_slip"],
            "granular_temperature": t_band,
            "shear_rate": gamma_dot,
            "pressure": pressure,
            "inertial_number": inertial,
            "bulk": {"z_min": self.margin, "z_max": top - self.margin,
                     "r_min": self.ri + self.margin, "r_max": self.ro - self.margin,
                     "margin_d": self.margin / self.d, "n_bins": int(bulk.sum()),
                     "n_snapshots": len(self.bulk_phi)},
            "packing_fraction": packing,
            "layering_amplitude": layer["amplitude"],
            "layering_period": layer["period"],
            "q6": float(np.mean(q6g)) if q6g else None,
            "q6_local": float(np.mean(q6l)) if q6l else None,
            "q6_snapshots": len(q6g),
            "q6_bonds": int(np.mean([q["n_bonds"] for q in self.q6])) if self.q6 else 0,
        }


def bed_profile(snapshots, *, inner_radius, outer_radius, diameter, density=None, plate_mass=None,
                contact_torque=None, drive_omega=None, plate_omega=None, bin_width=None,
                bulk_margin=2.0, skip=0, hook=None, gravity=GRAVITY):
    """Time-averaged profiles of the bed and where it shears.

    Parameters
    ----------
    snapshots : iterable
        Particle snapshots (:class:`couette_dem.dumps.Snapshot` or dicts of arrays with the
        columns of :data:`COLUMNS`, SI units); read once, in order.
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

    Returns
    -------
    dict
        JSON-ready; lengths m, velocities m/s, angular velocities rad/s, temperature m2/s2,
        pressure Pa, shear rate 1/s; band centre and width in grain diameters. Keys: ``z`` (bin
        centres), ``z_mean`` (mean centre height of the bin's grains), ``counts`` (grains per
        snapshot), ``v_theta`` (omega_grain / omega_plate), ``omega_grains``, ``phi``,
        ``granular_temperature_profile``, ``shear_band`` {center, width, z10, z50, z90, u_top,
        u_bottom}, ``floor_slip``, ``plate_slip``, ``granular_temperature`` (band),
        ``shear_rate``, ``pressure``, ``inertial_number``, ``mu_eff``, ``mu_eff_se``,
        ``r_eff``, ``mean_contact_torque``, ``plate_omega`` (mean), ``plate_omega_std``,
        ``plate_edge_velocity`` (omega0 Ro), ``plate_edge_velocity_measured`` (|Omega| Ro),
        ``bed_top``, ``floor_height``, ``n_grains``, ``bed_packing_fraction`` (grain volume
        over annulus area times bed_top), ``bulk``, ``packing_fraction``,
        ``layering_amplitude``, ``layering_period`` (d), ``q6``, ``q6_local``,
        ``q6_snapshots``, ``q6_bonds``, ``n_snapshots``, ``steps``, ``bin_width``,
        ``bin_width_d``, ``diameter``. Undefined values are None. Definitions: see the module docstring.
    """
    acc = ProfileAccumulator(inner_radius, outer_radius, diameter, bin_width=bin_width,
                             bulk_margin=bulk_margin, plate_omega=plate_omega)
    for i, snap in enumerate(snapshots):
        if i < skip:
            continue
        acc.add(snapshot_columns(snap), step=getattr(snap, "step", None))
        if hook is not None:
            hook(snap)
    if not acc.plate_omega:
        raise InputDataError(f"no particle snapshots to analyse (skip = {skip})")
    out = acc.result(density=density, plate_mass=plate_mass, gravity=gravity)
    out["mu_eff"] = out["mu_eff_se"] = out["mean_contact_torque"] = None
    out["r_eff"] = effective_radius(inner_radius, outer_radius)
    if contact_torque is not None and plate_mass is not None:
        fr = effective_friction(contact_torque, plate_mass, inner_radius, outer_radius, gravity)
        out.update(mu_eff=fr["mu_eff"], mu_eff_se=fr["mu_eff_se"], mean_contact_torque=fr["mean_torque"])
    out["plate_edge_velocity"] = None if drive_omega is None else abs(drive_omega) * outer_radius
    out["diameter"] = float(diameter)
    return out


# ----------------------------------------------------------------- run folders
def find_particle_dump(run_dir):
    """Path of a run's particle snapshots (``particles.dump`` or ``.gz``).

    Raises
    ------
    ReadError
        When the run folder holds none: the scene must ask for them.
    """
    run_dir = Path(run_dir)
    for name in PARTICLE_FILES:
        if (run_dir / name).is_file():
            return run_dir / name
    raise ReadError(f"{run_dir} has no particle snapshots ({' or '.join(PARTICLE_FILES)}): the "
                    "scene must ask for them with [output] particles_every = SECONDS")


def run_profile(run_dir, *, bin_width_d=BIN_WIDTH, bulk_margin=2.0, skip=0, trace_skip=0.0,
                hook=None):
    """:func:`bed_profile` of a run folder: ``particles.dump`` (or ``.gz``), ``scene.toml``
    (radii, grain diameter and density, plate mass) and ``trace.h5`` (contact torque for
    mu_eff after ``trace_skip`` seconds, drive omega0, plate mass). A snapshot cut short at
    the end of the dump (a run still going, or killed) is left out, and ``truncated_tail``
    says so.

    Parameters
    ----------
    run_dir : str or Path
    bin_width_d : float
        Bin height, grain diameters (default 1/4).
    bulk_margin : float
        Grain diameters.
    skip : int
        Snapshots left out at the start.
    trace_skip : float
        Seconds of the trace left out at the start (for mu_eff).
    hook : callable, optional
        Called with each snapshot used.

    Returns
    -------
    dict
        As :func:`bed_profile`, plus ``run_dir``, ``particle_file``, ``trace_skip_s``,
        ``truncated_tail`` (bool).
    """
    import warnings

    from . import config, dumps, storage

    run_dir = Path(run_dir)
    path = find_particle_dump(run_dir)
    scene = config.load_scene(run_dir / "scene.toml")
    trace = storage.read_trace(run_dir)
    keep = trace["time"] >= trace["time"][0] + trace_skip
    if not keep.any():
        raise InputDataError(f"{run_dir}: trace_skip = {trace_skip} s leaves no trace samples")
    mass = float(trace.attrs.get("plate_mass", scene.plate.mass))
    diameter = scene.grains.diameter
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", dumps.TruncatedTailWarning)
        snaps = dumps.iter_snapshots(path, allow_truncated_tail=True)
        try:
            out = bed_profile(snaps, inner_radius=scene.cell.inner_radius,
                              outer_radius=scene.cell.outer_radius, diameter=diameter,
                              density=scene.grains.density, plate_mass=mass,
                              contact_torque=trace["contact_torque"][keep],
                              drive_omega=float(trace.attrs["drive_omega"]),
                              bin_width=bin_width_d * diameter, bulk_margin=bulk_margin,
                              skip=skip, hook=hook)
        except InputDataError as err:
            raise InputDataError(f"{path}: {err}") from err
    truncated = any(issubclass(w.category, dumps.TruncatedTailWarning) for w in caught)
    out.update(run_dir=str(run_dir), particle_file=str(path), trace_skip_s=float(trace_skip),
               truncated_tail=truncated)
    return out


# ----------------------------------------------------------------- VTK point clouds
def write_vtk_snapshot(snapshot, path):
    """Write one snapshot as a VTK point cloud (``.vtu``, one vertex cell per atom) with point
    data ``radius`` (m), ``type``, ``id`` (when present) and ``velocity`` (m/s, 3 components),
    for ParaView; returns the path."""
    import meshio

    cols = snapshot_columns(snapshot)
    pts = np.column_stack([cols["x"], cols["y"], cols["z"]])
    data = {"radius": cols["radius"], "type": np.rint(cols["type"]).astype(np.int32),
            "velocity": np.column_stack([cols["vx"], cols["vy"], cols["vz"]])}
    try:
        data["id"] = np.rint(np.asarray(snapshot["id"], float)).astype(np.int64)
    except (KeyError, IndexError, ValueError):
        pass
    cells = [("vertex", np.arange(len(pts)).reshape(-1, 1))]
    meshio.write(str(path), meshio.Mesh(pts, cells, point_data=data), binary=True)
    return Path(path)


def write_pvd(entries, path):
    """Write a ParaView collection ``.pvd`` of (step, file) pairs (files relative to it)."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "<Collection>"]
    lines += [f'  <DataSet timestep="{step}" part="0" file="{Path(f).name}"/>' for step, f in entries]
    lines += ["</Collection>", "</VTKFile>", ""]
    Path(path).write_text("\n".join(lines))
    return Path(path)
