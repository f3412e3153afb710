"""Statistics of the contact forces over a run's snapshots: P(f/<f>) and its tail, the
comparison of the tail with the fiber bundle model's, and :func:`analyze`, which puts together
everything ``couette-dem contacts`` prints, for the whole bed and for the shear band (measured
from particle snapshots, or a fixed layer under the plate). The strong network, the fabric and
the stress of a set of snapshots are in :mod:`couette_dem.analysis.contacts.network`.

The rows, the conservation checks and the tensors of one snapshot are in
:mod:`couette_dem.analysis.contacts.pairs` (its docstring states the conventions: signs, cylindrical
components, the stress). SI units: m, N, N m, m3, Pa; normalised forces are dimensionless.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as sps

from couette_dem.analysis.contacts.network import band_ranges, in_band, network_measures
from couette_dem.analysis.contacts.pairs import (
    PairContacts,
    WallContacts,
    annulus_volume,
    plate_torque,
    radii_by_id,
    vertical_support,
)
from couette_dem.common.errors import InputDataError
from couette_dem.geometry.constants import GRAVITY, effective_radius
from couette_dem.stats.timeseries import block_indices, block_length


# ---------------------------------------------------------------------- force distributions
def normalised_forces(groups: Sequence[ArrayLike]) -> tuple[np.ndarray, np.ndarray]:
    """``f / <f>`` of each group (snapshot) of positive normal forces, pooled.

    Parameters
    ----------
    groups : sequence of array_like
        Normal forces (N) of each snapshot; values <= 0 are left out.

    Returns
    -------
    (x, labels) : ndarrays
        The pooled normalised forces and the index of the group each came from.
    """
    xs, labels = [], []
    for k, f in enumerate(groups):
        f = np.asarray(f, dtype=float)
        f = f[np.isfinite(f) & (f > 0)]
        if f.size:
            xs.append(f / f.mean())
            labels.append(np.full(f.size, k))
    if not xs:
        return np.zeros(0), np.zeros(0, dtype=int)
    return np.concatenate(xs), np.concatenate(labels)


def log_histogram(x: ArrayLike, bins: int = 30, lo: float | None = None, hi: float | None = None) -> dict:
    """Probability density of ``x`` on logarithmically spaced bins.

    Returns
    -------
    dict
        ``edges``, ``centres`` (geometric), ``density`` (integrates to the fraction of ``x``
        inside [lo, hi]).
    """
    x = np.asarray(x, dtype=float)
    x = x[x > 0]
    lo = lo if lo is not None else max(x.min(), 1e-4) if x.size else 1e-3
    hi = hi if hi is not None else x.max() * 1.0001 if x.size else 10.0
    edges = np.geomspace(lo, hi, bins + 1)
    counts, _ = np.histogram(x, edges)
    density = counts / (max(x.size, 1) * np.diff(edges))
    return {"edges": edges, "centres": np.sqrt(edges[1:] * edges[:-1]), "density": density}


#: fewest groups (snapshots) for a bootstrap over groups; with fewer the interval assumes
#: independent contacts
MIN_GROUPS_BOOTSTRAP = 5


def tail_rate_interval(
    excess: ArrayLike, labels: ArrayLike | None = None, *, level: float = 0.95, bootstrap: int = 1000, seed: int = 0
) -> dict:
    """Exponential rate of ``excess`` (values of ``x - 1`` above 0) and its interval.

    Maximum likelihood: ``rate = n / sum(excess)``. With independent values ``2 rate S``
    follows chi2(2n), which gives an exact interval. Contacts within a snapshot are
    correlated (they share one force network), and so are the snapshots of one run, taken a
    few strain units apart at most: with at least :data:`MIN_GROUPS_BOOTSTRAP` groups the
    interval is a percentile bootstrap that resamples whole snapshots in moving blocks
    (:func:`couette_dem.stats.fits.block_indices`), the block twice the integrated
    autocorrelation time of the snapshots' mean excess in snapshot order
    (:func:`couette_dem.stats.fits.block_length`; 1, the i.i.d. bootstrap of snapshots, for an
    uncorrelated series). An i.i.d. resampling of a series with autocorrelation time tau
    gives an interval too narrow by about sqrt(tau).

    Parameters
    ----------
    excess : array_like
        ``x - 1`` of the values above the mean (dimensionless).
    labels : array_like of int, optional
        The snapshot of each value; snapshots are ordered in time by their label.
    level : float
        Confidence level.
    bootstrap, seed : int
        Resamples and their seed.

    Returns
    -------
    dict
        ``rate``, ``ci`` (low, high), ``method`` ("snapshot bootstrap" or "chi2 (independent
        contacts)"), ``resampling`` ("moving-block over snapshots" or "none"), ``block``
        (snapshots per block; None with chi2), ``n``, ``n_groups``.
    """
    e = np.asarray(excess, dtype=float)
    n = e.size
    if n < 2:
        raise InputDataError(f"tail rate: {n} values above the mean, need at least 2")
    s = float(e.sum())
    rate = n / s
    alpha = 1.0 - level
    n_groups = 0 if labels is None else int(np.unique(labels).size)
    block = None
    if labels is not None and n_groups >= MIN_GROUPS_BOOTSTRAP and bootstrap > 0:
        _, inv = np.unique(labels, return_inverse=True)
        counts = np.bincount(inv, minlength=n_groups).astype(float)
        sums = np.bincount(inv, weights=e, minlength=n_groups)
        block = block_length(sums / counts)
        idx = block_indices(n_groups, bootstrap, block, np.random.default_rng(seed))
        den = sums[idx].sum(axis=1)
        rates = np.where(den > 0, counts[idx].sum(axis=1) / np.where(den > 0, den, 1.0), np.nan)
        lo, hi = np.nanquantile(rates, [alpha / 2, 1 - alpha / 2])
        method, resampling = "snapshot bootstrap", "moving-block over snapshots"
    else:
        lo = sps.chi2.ppf(alpha / 2, 2 * n) / (2 * s)
        hi = sps.chi2.ppf(1 - alpha / 2, 2 * n) / (2 * s)
        method, resampling = "chi2 (independent contacts)", "none"
    return {
        "rate": rate,
        "ci": [float(lo), float(hi)],
        "method": method,
        "resampling": resampling,
        "block": block,
        "n": int(n),
        "n_groups": n_groups,
    }


def fit_tail(
    x: ArrayLike, labels: ArrayLike | None = None, *, threshold: float = 1.0, bootstrap: int = 1000, seed: int = 0
) -> dict:
    """Tail of ``x = f/<f>`` above ``threshold``: exponential rate with interval, stretched beta.

    ``p(x) ~ exp(-rate x)`` (rate by maximum likelihood of ``x - threshold``, interval by
    :func:`tail_rate_interval`) and ``p(x) ~ exp(-(x/s0)**beta)`` (maximum likelihood,
    normalised on ``x > threshold``, with the standard error of beta from the Hessian;
    :func:`couette_dem.fbm.fits.fit_load_tail`, the fit used for the fiber loads too).
    Reference: sheared 3D glass beads give rates ~1.4-1.9 (Mueth, Jaeger & Nagel 1998; Blair
    et al. 2001).

    Returns
    -------
    dict
        ``n``, ``threshold``, ``rate``, ``rate_ci``, ``rate_ci_method``, ``rate_ci_resampling``,
        ``rate_ci_block`` (snapshots), ``beta``,
        ``beta_stderr``, ``s0``, ``beta_at_bound``, ``ks_pvalue`` (of the exponential; not
        corrected for correlations).
    """
    from couette_dem.fbm.fits import fit_load_tail

    x = np.asarray(x, dtype=float)
    keep = x > threshold
    interval = tail_rate_interval(
        x[keep] - threshold, None if labels is None else np.asarray(labels)[keep], bootstrap=bootstrap, seed=seed
    )
    fit = fit_load_tail(x, threshold)
    return {
        "n": fit["n"],
        "threshold": float(threshold),
        "rate": fit["rate"],
        "rate_ci": interval["ci"],
        "rate_ci_method": interval["method"],
        "rate_ci_resampling": interval["resampling"],
        "rate_ci_block": interval["block"],
        "beta": fit["beta"],
        "beta_stderr": fit["beta_stderr"],
        "s0": fit["s0"],
        "beta_at_bound": fit["beta_at_bound"],
        "ks_pvalue": fit["ks_pvalue"],
    }


def effective_friction(
    contact_torque: ArrayLike, plate_mass: float, inner_radius: float, outer_radius: float, g: float = GRAVITY
) -> float:
    """``|mean contact torque| / (M g r_eff)`` of the plate (dimensionless)."""
    t = np.asarray(contact_torque, dtype=float)
    return float(abs(np.mean(t)) / (plate_mass * g * effective_radius(inner_radius, outer_radius)))


# ------------------------------------------------------------------------- fiber bundles
def rfbm_loads(
    n_fibers: int = 100, n_bundles: int = 2000, thresholds: str = "exponential:scale=1", seed: int = 2003
) -> np.ndarray:
    """Fiber loads just before the final rupture of random-load-sharing bundles, over their
    bundle's mean (:func:`couette_dem.fbm.run_bundles`, dimensionless)."""
    from couette_dem.fbm import run_bundles

    result = run_bundles(n_fibers, n_bundles, thresholds, "random", seed, keep_loads=n_bundles)
    loads = result.loads[np.isfinite(result.loads)]
    return loads


#: the decay rate of the two-receiver q-model's P(v) = 4 v exp(-2 v) (Coppersmith et al. 1996),
#: the load sharing the paper's random fiber bundle follows: its loads' tail decays at ~2
Q_MODEL_TAIL_RATE = 2.0


def compare_distributions(
    x: ArrayLike, labels: np.ndarray, loads: ArrayLike, *, bootstrap: int = 1000, seed: int = 0
) -> dict:
    """Tails of the contact forces ``x = f/<f>`` and of the RFBM loads, above their mean.

    The paper's statement (its eq. 4, ``n(s) ~ exp(-s/<s>)`` for ``s > <s>``) and the fiber
    bundle model's are about the tail: what is compared is the distribution of ``x - 1`` given
    ``x > 1`` (of ``loads - 1`` given ``loads > 1``), never the whole P(f/<f>), whose body below
    the mean neither claims anything about. The reference is the RFBM's own tail, whose rate is
    ~:data:`Q_MODEL_TAIL_RATE` (as the two-receiver q-model predicts), not the paper's
    ``exp(-x)`` with rate 1, which is reported beside it.

    Returns
    -------
    dict
        ``ks_distance`` (two-sample Kolmogorov-Smirnov distance of the two excesses),
        ``ks_distance_paper`` (contacts' excess against the unit exponential of eq. 4),
        ``loads_ks_distance_paper``, ``tail_rate_contacts`` {rate, ci, method, resampling,
        block}, ``tail_rate_loads`` {rate, ci}, ``tail_rate_difference`` (contacts - loads)
        with ``tail_rate_difference_halfwidth`` (the two 95 % half-widths in quadrature),
        ``tail_fraction_contacts`` and ``tail_fraction_loads`` (shares above the mean),
        ``compared`` and ``reference`` (what is compared, against what), ``q_model_tail_rate``,
        ``paper_tail_rate`` (1), ``n_loads``, ``loads_beta``, ``loads_beta_stderr``.
    """
    from couette_dem.fbm.fits import fit_load_tail

    x = np.asarray(x, dtype=float)
    loads = np.asarray(loads, dtype=float)
    ex_c, ex_l = x[x > 1] - 1, loads[loads > 1 + 1e-9] - 1
    tail_c = tail_rate_interval(ex_c, np.asarray(labels)[x > 1], bootstrap=bootstrap, seed=seed)
    tail_l = tail_rate_interval(ex_l)
    half = math.hypot(0.5 * (tail_c["ci"][1] - tail_c["ci"][0]), 0.5 * (tail_l["ci"][1] - tail_l["ci"][0]))
    fit_l = fit_load_tail(loads, 1.0)
    return {
        "compared": "tails above the mean: x - 1 given x > 1 (forces and loads over their means)",
        "reference": f"the RFBM loads' own tail (rate {tail_l['rate']:.3g}; the two-receiver q-model gives "
        f"{Q_MODEL_TAIL_RATE:g}), not the paper's exp(-x) (rate 1)",
        "q_model_tail_rate": Q_MODEL_TAIL_RATE,
        "paper_tail_rate": 1.0,
        "ks_distance": float(sps.ks_2samp(ex_c, ex_l).statistic),
        "ks_distance_paper": float(sps.kstest(ex_c, "expon").statistic),
        "loads_ks_distance_paper": float(sps.kstest(ex_l, "expon").statistic),
        "tail_rate_contacts": {k: tail_c[k] for k in ("rate", "ci", "method", "resampling", "block")},
        "tail_rate_loads": {"rate": tail_l["rate"], "ci": tail_l["ci"]},
        "tail_rate_difference": tail_c["rate"] - tail_l["rate"],
        "tail_rate_difference_halfwidth": half,
        "tail_fraction_contacts": float(np.mean(x > 1)),
        "tail_fraction_loads": float(np.mean(loads > 1 + 1e-9)),
        "n_loads": int(loads.size),
        "loads_beta": fit_l["beta"],
        "loads_beta_stderr": fit_l["beta_stderr"],
    }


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
        plate's; without it (or with no band in it), :data:`BAND_DIAMETERS` grain diameters
        under the plate's bead centres. ``band_source`` says which.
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
        (with ``rfbm``: :func:`compare_distributions`, tails only), ``units``.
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
