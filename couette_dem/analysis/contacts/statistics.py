"""Contact-force statistics of a whole run: :func:`analyze`, which puts together everything
``couette-dem contacts`` prints, for the whole bed and for the shear band (measured from
particle snapshots, or a fixed layer under the plate); the cell it needs to know
(:class:`CellGeometry`), the plate's torque summed from the contacts against the trace's
(:func:`torque_check`), the effective friction, and the fiber bundle loads the forces are
compared with (:func:`rfbm_loads`).

The force distributions and their tails are in :mod:`couette_dem.analysis.contacts.distribution`,
the strong network, the fabric and the stress of a set of snapshots in
:mod:`couette_dem.analysis.contacts.network`; the rows of one snapshot in
:mod:`couette_dem.analysis.contacts.pairs` (its docstring states the conventions: signs,
cylindrical components, the stress), Newton's third law on them in
:mod:`couette_dem.analysis.contacts.balance`. SI units: m, N, N m, m3, Pa; normalised forces
are dimensionless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as sps

from couette_dem.analysis.contacts.balance import plate_torque, radii_by_id, vertical_support
from couette_dem.analysis.contacts.distribution import compare_distributions, fit_tail, normalised_forces
from couette_dem.analysis.contacts.network import band_ranges, in_band, network_measures
from couette_dem.analysis.contacts.pairs import PairContacts, WallContacts
from couette_dem.analysis.contacts.tensors import annulus_volume
from couette_dem.common.errors import InputDataError
from couette_dem.geometry.constants import GRAVITY, effective_radius


def effective_friction(
    contact_torque: ArrayLike, plate_mass: float, inner_radius: float, outer_radius: float, g: float = GRAVITY
) -> float:
    """``|mean contact torque| / (M g r_eff)`` of the plate (dimensionless)."""
    t = np.asarray(contact_torque, dtype=float)
    return float(abs(np.mean(t)) / (plate_mass * g * effective_radius(inner_radius, outer_radius)))


def rfbm_loads(
    n_fibers: int = 100, n_bundles: int = 2000, thresholds: str = "exponential:scale=1", seed: int = 2003
) -> np.ndarray:
    """Fiber loads just before the final rupture of random-load-sharing bundles, over their
    bundle's mean (:func:`couette_dem.fbm.run_bundles`, dimensionless)."""
    from couette_dem.fbm import run_bundles

    result = run_bundles(n_fibers, n_bundles, thresholds, "random", seed, keep_loads=n_bundles)
    loads = result.loads[np.isfinite(result.loads)]
    return loads


# ------------------------------------------------------------------------------ a whole run
@dataclass(frozen=True)
class CellGeometry:
    """What the analysis needs to know of the cell (SI units).

    Attributes
    ----------
    inner_radius, outer_radius : float
        Channel walls (m).
    grain_diameter, plate_bead_diameter : float
        m.
    plate_mass : float
        kg.
    n_plate, n_floor, n_grains : int
        Atom counts; ids are 1..n_plate for the plate beads, then the floor grains, then the
        free grains.
    grain_density : float
        kg/m3 (for the bed's weight).
    """

    inner_radius: float
    outer_radius: float
    grain_diameter: float
    plate_bead_diameter: float
    plate_mass: float
    n_plate: int
    n_floor: int
    n_grains: int
    grain_density: float = 2500.0

    @property
    def radius_by_id(self) -> np.ndarray:
        return radii_by_id(
            self.n_plate, self.n_floor, self.n_grains, 0.5 * self.plate_bead_diameter, 0.5 * self.grain_diameter
        )

    @property
    def weight(self) -> float:
        """Weight of the free grains and the plate (N)."""
        m_grain = self.grain_density * math.pi * self.grain_diameter**3 / 6
        return (self.n_grains * m_grain + self.plate_mass) * GRAVITY


def _force_block(groups, bootstrap, seed):
    x, labels = normalised_forces(groups)
    positive = np.concatenate([np.asarray(f)[np.asarray(f) > 0] for f in groups]) if groups else np.zeros(0)
    n_all = int(sum(np.size(f) for f in groups))
    out = {
        "mean": float(positive.mean()) if positive.size else math.nan,
        "n": n_all,
        "n_tensile": int(n_all - positive.size),
    }
    try:
        tail = fit_tail(x, labels, bootstrap=bootstrap, seed=seed)
    except InputDataError as err:
        tail = None
        out["tail_note"] = str(err)
    out.update(
        {
            "tail_rate": tail["rate"] if tail else None,
            "tail_rate_ci": tail["rate_ci"] if tail else None,
            "tail_rate_ci_method": tail["rate_ci_method"] if tail else None,
            "tail_rate_ci_resampling": tail["rate_ci_resampling"] if tail else None,
            "tail_rate_ci_block": tail["rate_ci_block"] if tail else None,
            "tail_beta": tail["beta"] if tail else None,
            "tail_beta_stderr": tail["beta_stderr"] if tail else None,
            "n_tail": tail["n"] if tail else 0,
        }
    )
    return out, x, labels


def _network_block(pair_sets, wall_sets, volumes, bootstrap, seed):
    """Forces, strong network, fabric and stress of a list of (selected) snapshots."""
    normal_force, x, labels = _force_block([p.normal_force for p in pair_sets], bootstrap, seed)
    return {"normal_force": normal_force, **network_measures(pair_sets, wall_sets, volumes)}, x, labels


def analyze(
    pairs: list[PairContacts],
    geometry: CellGeometry,
    *,
    walls: list[WallContacts] | None = None,
    trace: dict | None = None,
    band: float | None = None,
    shear_band: dict | None = None,
    rfbm: dict | None = None,
    bootstrap: int = 1000,
    seed: int = 0,
) -> dict:
    """Contact-force statistics of a run's snapshots, for the whole bed and the band under the plate.

    Parameters
    ----------
    pairs : list of PairContacts
        One per snapshot.
    geometry : CellGeometry
    walls : list of WallContacts, optional
        The wall contacts of the same steps (mesh walls); in the stress and the weight balance.
    trace : dict, optional
        ``step`` (int array), ``contact_torque`` (N m) and ``plate_height`` (m) of the run's
        trace; needed for the torque check, the band and the control volumes (without it the
        bed's top is the highest contact).
    band : float, optional
        Thickness of a band under the plate's bead centres (m); overrides ``shear_band``.
    shear_band : dict, optional
        The measured shear band, ``z10`` and ``z90`` (m, from the floor plane): the
        ``shear_band`` of :func:`couette_dem.analysis.bed.profile.bed_profile` (particle snapshots). The
        band is then [z10, z90], where the normalised velocity falls from 0.9 to 0.1 of the
        plate's; without it (or with no band in it),
        :data:`couette_dem.analysis.contacts.network.BAND_DIAMETERS` grain diameters under the
        plate's bead centres. ``band_source`` says which.
    rfbm : dict, optional
        ``loads`` (RFBM loads over their mean) and a description (``n_fibers``,
        ``n_bundles``, ``thresholds``, ``seed``); compared with the bed's forces.
    bootstrap, seed : int
        Resamples (over snapshots) for the tail-rate intervals.

    Returns
    -------
    dict
        ``n_snapshots``, ``steps``, ``n_contacts_mean``, ``normal_force`` {mean (N),
        tail_rate, tail_rate_ci, tail_rate_ci_resampling, tail_rate_ci_block, tail_beta, ...},
        ``strong_fraction``, ``strong_force_share``, ``strong_shear_stress_share``,
        ``strong_pressure_share`` (:func:`couette_dem.analysis.contacts.network.network_measures`),
        ``fabric`` {anisotropy, anisotropy_convention, direction, strong, weak}, ``stress``
        {tensor (Pa), shear_to_normal, ...}, ``mu_eff``, ``torque_check`` {relative_error,
        ...}, ``band`` {the same for the contacts whose midpoint lies in the band, with
        ``thickness`` (m) and ``z_range`` (m, per snapshot)}, ``band_source`` ("given",
        "profile" or "fixed") and ``band_note``, ``weight_balance`` (with walls), ``rfbm``
        (with ``rfbm``: :func:`couette_dem.analysis.contacts.distribution.compare_distributions`,
        tails only), ``units``.
    """
    if not pairs:
        raise InputDataError("contact analysis: no snapshots")
    g = geometry
    steps = [p.step for p in pairs]
    wall_sets: list[WallContacts | None] = list(walls) if walls is not None else [None] * len(pairs)
    if len(wall_sets) != len(pairs) or any(w is not None and w.step != p.step for w, p in zip(wall_sets, pairs)):
        raise InputDataError(
            "contact analysis: the wall-contact snapshots are not those of the pair "
            f"contacts (steps {[w.step if w else None for w in wall_sets][:5]}... against "
            f"{steps[:5]}...)"
        )
    heights, torques = _trace_at(trace, steps)
    tops = [heights.get(p.step, float(np.max(p.midpoint[:, 2])) if len(p) else 0.0) for p in pairs]
    # whole bed: floor (z = 0) to the plate's bead centres
    volumes = [annulus_volume(g.inner_radius, g.outer_radius, 0.0, top) for top in tops]
    bed, x_bed, lab_bed = _network_block(pairs, wall_sets, volumes, bootstrap, seed)
    ranges, source, note = band_ranges(tops, g.grain_diameter, band, shear_band)
    band_pairs, band_walls = in_band(pairs, wall_sets, ranges)
    band_out, x_band, lab_band = _network_block(
        band_pairs,
        band_walls,
        [annulus_volume(g.inner_radius, g.outer_radius, lo, hi) for lo, hi in ranges],
        bootstrap,
        seed,
    )
    band_out["thickness"] = float(np.mean([hi - lo for lo, hi in ranges]))
    band_out["z_range"] = [list(r) for r in ranges]
    out = {
        "n_snapshots": len(pairs),
        "steps": steps,
        **bed,
        "band": band_out,
        "band_source": source,
        "band_note": note,
        "torque_check": torque_check(pairs, g.n_plate, g.radius_by_id, torques),
    }
    if trace is not None:
        out["mu_eff"] = effective_friction(trace["contact_torque"], g.plate_mass, g.inner_radius, g.outer_radius)
        at = [torques[s] for s in steps if s in torques]
        out["mu_eff_snapshots"] = effective_friction(at, g.plate_mass, g.inner_radius, g.outer_radius) if at else None
    if walls is not None:
        floor = (g.n_plate + 1, g.n_plate + g.n_floor) if g.n_floor else None
        support = [vertical_support(w, p, floor) for w, p in zip(walls, pairs)]
        out["weight_balance"] = {
            "weight": g.weight,
            "support": support,
            "relative_error": [float(s / g.weight - 1) for s in support],
            "relative_error_mean": float(np.mean(support) / g.weight - 1),
            "note": "support - weight = the bed's and plate's total m a_z at that instant (0 only at rest)",
        }
    if rfbm is not None:
        cmp = compare_distributions(x_bed, lab_bed, rfbm["loads"], bootstrap=bootstrap, seed=seed)
        loads = np.asarray(rfbm["loads"], dtype=float)
        cmp["band_ks_distance"] = (
            float(sps.ks_2samp(x_band[x_band > 1] - 1, loads[loads > 1 + 1e-9] - 1).statistic)
            if np.count_nonzero(x_band > 1)
            else None
        )
        out["rfbm"] = {**{k: v for k, v in rfbm.items() if k != "loads"}, **cmp}
    out["units"] = {
        "normal_force.mean": "N",
        "stress.tensor": "Pa",
        "band.thickness": "m",
        "torque": "N m",
        "weight_balance.weight": "N",
        "normalised forces": "f/<f> (1)",
    }
    out["_series"] = {"x_bed": x_bed, "labels_bed": lab_bed, "x_band": x_band, "labels_band": lab_band}
    return out


def _trace_at(trace, steps):
    """Plate height (m) and contact torque (N m) of the trace at the given steps."""
    heights, torques = {}, {}
    if trace is None:
        return heights, torques
    index = {int(s): k for k, s in enumerate(np.asarray(trace["step"], dtype=np.int64))}
    for s in steps:
        if s in index:
            heights[s] = float(trace["plate_height"][index[s]])
            torques[s] = float(trace["contact_torque"][index[s]])
    return heights, torques


def torque_check(pairs: list[PairContacts], n_plate: int, radius: np.ndarray, torques: dict[int, float]) -> dict:
    """The plate's torque summed from the contacts of each snapshot against the trace's.

    Parameters
    ----------
    pairs : list of PairContacts
    n_plate : int
    radius : ndarray
        Radius by atom id (m).
    torques : dict of int -> float
        The trace's ``contact_torque`` (N m) at the snapshots' steps.

    Returns
    -------
    dict
        ``relative_error`` (the largest in magnitude, signed), ``relative_errors``,
        ``absolute_errors`` (N m), ``error_over_term_sum`` (largest ``|difference|`` over the sum of
        the terms' magnitudes), ``contact_point_form_difference`` (``c x F`` against
        ``x x F + tau``, relative), ``centres_only_relative_error`` (leaving out the contact
        torques), ``n_plate_contacts_mean``, ``note``.
    """
    checks = [plate_torque(p, n_plate, radius) for p in pairs]
    ref = [torques.get(p.step) for p in pairs]
    diffs = [c["centre_torque"] - r if r is not None else None for c, r in zip(checks, ref)]
    rel = [d / abs(r) if d is not None and r else None for d, r in zip(diffs, ref)]
    known = [r for r in rel if r is not None]
    scaled = [abs(d) / c["absolute_sum"] for d, c in zip(diffs, checks) if d is not None and c["absolute_sum"]]

    def worst(key):
        return float(max(abs(c[key] - c["centre_torque"]) / max(abs(c["centre_torque"]), 1e-300) for c in checks))

    return {
        "relative_error": float(max(known, key=abs)) if known else None,
        "relative_errors": rel,
        "absolute_errors": diffs,
        "error_over_term_sum": float(max(scaled)) if scaled else None,
        "contact_torque_trace": ref,
        "contact_torque_contacts": [c["centre_torque"] for c in checks],
        "contact_point_form_difference": worst("contact_point"),
        "centres_only_relative_error": worst("centres_only"),
        "n_plate_contacts_mean": float(np.mean([c["n_contacts"] for c in checks])),
        "note": "the dump re-evaluates each contact with the step's final velocities, the trace sums the "
        "forces integrated in the step (velocities half a step older): the damping differs (with "
        "restitution 1, no damping, the two agree to the trace's 15 digits)",
    }
