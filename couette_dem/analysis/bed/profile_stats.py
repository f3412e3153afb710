"""The shear band of a velocity profile, and intervals of the band and the slips over snapshots.

The band and the slips (:func:`shear_band`; definitions in :mod:`couette_dem.analysis.bed.profile`) come from
the time-averaged profile of the snapshots, a ratio of time averages. They fluctuate from
snapshot to snapshot (two realisations of the demo cell gave plate slips of 0.07 and 0.20), so
each gets an interval over the snapshots.

Intervals
---------
From the spread of batch estimates (batch means, with a Student t): the snapshots are cut into
K consecutive batches (``numpy.array_split``), each batch's bin sums give its own profile and
band, exactly as the run's (the bins used, the top and bottom layers, the crossings), and the
interval of each measure is

    run's estimate +- t_{K-1}(1 - (1 - confidence) / 2) sd(batch estimates) / sqrt(K) .

A batch must be longer than the snapshots' correlation: K = (snapshots) // (4 tau), kept
between 5 and 10, where tau is the integrated autocorrelation time
(:func:`couette_dem.stats.fits.autocorrelation_time`) of the per-snapshot series, the largest over
the plate's angular velocity and each measure of a snapshot's own profile. When the snapshots
are too few for 5 batches of 2 tau (``short_batches``), the interval may be too narrow. Below
:data:`MIN_SNAPSHOTS` snapshots there is none.

Measured coverage of a nominal 95 % (tests/analysis/bed/test_profile.py's synthetic runs of known truth: a
profile u = p exp(-(H - z) / 1.5 d) + q whose p and q are AR(1) across snapshots; 100 seeds
each, the range over the four measures): 95-97 % for 40 snapshots and 91-96 % for 160 with
uncorrelated snapshots, 96-99 % and 91-96 % at a correlation time of 3 snapshots, 88-93 %
(batches flagged short) and 92-95 % at 9. A moving-block bootstrap over snapshots (percentile,
:func:`couette_dem.stats.fits.block_indices`, blocks of :func:`couette_dem.stats.fits.block_length`)
covered less on such runs, 72-77 % for 40 snapshots and 84-91 % for 160 at a correlation time
of 4 snapshots: it is not used.

The interval is over the snapshots of one run, i.e. over time in one bed: the spread between
beds poured from different seeds is not in it (compare runs for that).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as _sps

from couette_dem.common.errors import InputDataError
from couette_dem.stats.timeseries import autocorrelation_time

#: the band fractions of u_top that define z90, z50, z10
BAND_LEVELS = (0.9, 0.5, 0.1)

#: thickness of the top and bottom layers of grains (the grains at the plate, at the floor),
#: grain diameters: a layer of one d would reach into the band of a bed sheared at the plate
SLIP_LAYER = 0.5

#: smallest share of the fullest bin's grain count that a bin needs to enter the band analysis
MIN_BIN_SHARE = 0.02

#: two-sided confidence of the intervals
CONFIDENCE = 0.95

#: fewest and most batches of consecutive snapshots for the intervals
MIN_BATCHES, MAX_BATCHES = 5, 10

#: fewest snapshots that get an interval (two per batch)
MIN_SNAPSHOTS = 2 * MIN_BATCHES

#: length of a batch, in integrated autocorrelation times of the snapshots, when there are
#: enough snapshots; a batch shorter than 2 of them is flagged (``short_batches``)
BATCH_TAUS = 4.0

#: the measures with an interval: output key -> key of :func:`shear_band`
MEASURES = {"plate_slip": "plate_slip", "floor_slip": "floor_slip", "band_centre": "center", "band_width": "width"}


def _crossing(z: np.ndarray, u: np.ndarray, level: float) -> float | None:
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


def shear_band(
    z: ArrayLike,
    u: ArrayLike,
    diameter: float,
    *,
    weights: ArrayLike | None = None,
    floor_height: float = 0.0,
    layer: float = SLIP_LAYER,
) -> dict:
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
        Thickness of the top and bottom layers, grain diameters (default 1/2).

    Returns
    -------
    dict
        ``center`` (z50 / d) and ``width`` ((z90 - z10) / d), grain diameters, both from the
        floor plane; ``z90``, ``z50``, ``z10`` (m); ``u_top``, ``u_bottom`` (the layer means);
        ``plate_slip`` = 1 - u_top; ``floor_slip`` = u_bottom. See the definitions in
        :mod:`couette_dem.analysis.bed.profile`. Band values are None when u_top <= 0 (nothing moves with
        the plate).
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
    out: dict[str, float | None] = {
        "center": None,
        "width": None,
        "z90": None,
        "z50": None,
        "z10": None,
        "u_top": u_top,
        "u_bottom": u_bottom,
        "plate_slip": 1.0 - u_top,
        "floor_slip": u_bottom,
    }
    if not u_top > 0:
        return out
    zs = np.append(z[::-1], floor_height)
    us = np.append(u[::-1], 0.0)
    z90, z50, z10 = (_crossing(zs, us, f * u_top) for f in BAND_LEVELS)
    # every level is > 0 and the floor point has u = 0: the profile crosses each of them
    assert z90 is not None and z50 is not None and z10 is not None
    out.update(z90=z90, z50=z50, z10=z10, center=z50 / diameter, width=(z90 - z10) / diameter)
    return out


def used_bins(counts: np.ndarray) -> np.ndarray:
    """The bins that enter the band analysis: at least one grain and :data:`MIN_BIN_SHARE` of
    the fullest bin's count (bool mask)."""
    return counts >= max(1.0, MIN_BIN_SHARE * float(counts.max()))


def band_of_sums(
    counts: np.ndarray,
    z_sum: np.ndarray,
    omega_sum: np.ndarray,
    plate_omega: float,
    floor_height: float,
    diameter: float,
) -> dict | None:
    """:func:`shear_band` of a profile given by its bin sums over snapshots.

    Parameters
    ----------
    counts, z_sum, omega_sum : numpy.ndarray
        Per bin: grains counted, the sum of their centre heights (m) and of their angular
        velocities (rad/s), over the snapshots.
    plate_omega : float
        The plate's mean angular velocity over the same snapshots, rad/s.
    floor_height : float
        Mean height of the floor's rest point, m.
    diameter : float
        Grain diameter, m.

    Returns
    -------
    dict or None
        As :func:`shear_band`; None when the plate is at rest or no bin has grains.
    """
    if plate_omega == 0 or not counts.any():
        return None
    used = used_bins(counts)
    n = counts[used]
    return shear_band(
        z_sum[used] / n, omega_sum[used] / n / plate_omega, diameter, weights=n, floor_height=floor_height
    )


def _measures(band: dict | None) -> list[float]:
    """The values of :data:`MEASURES` of a band (NaN where undefined)."""
    if band is None:
        return [math.nan] * len(MEASURES)
    return [math.nan if band[k] is None else float(band[k]) for k in MEASURES.values()]


def _bin_arrays(bins: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> list[np.ndarray]:
    """The per-snapshot bin sums as three (snapshots, bins) arrays, zero-padded upwards."""
    nb = max(b[0].size for b in bins)
    return [np.array([np.pad(b[j], (0, nb - b[j].size)) for b in bins]) for j in range(3)]


def band_intervals(
    bins: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
    plate_omega: ArrayLike,
    floor_height: ArrayLike,
    diameter: float,
    *,
    confidence: float = CONFIDENCE,
) -> dict:
    """Intervals of the slips and of the band's centre and width over snapshots (see the
    module docstring).

    Parameters
    ----------
    bins : list of (counts, z_sum, omega_sum)
        One per snapshot, in time order: its bins' grain counts, sums of centre heights (m) and
        of angular velocities (rad/s), from the floor up (arrays may differ in length).
    plate_omega, floor_height : array_like
        Per snapshot: the plate's angular velocity (rad/s), the floor's rest height (m).
    diameter : float
        Grain diameter d, m.
    confidence : float
        Two-sided confidence, in (0, 1).

    Returns
    -------
    dict
        ``plate_slip_ci``, ``floor_slip_ci`` (dimensionless), ``band_centre_ci``,
        ``band_width_ci`` (grain diameters): [low, high], or None (too few snapshots, or the
        measure undefined in the run or in a batch); ``resampling``: {``scheme`` (a sentence),
        ``method`` ("t-interval of batch estimates", or None), ``confidence``,
        ``n_snapshots``, ``tau`` (the largest integrated autocorrelation time of the
        per-snapshot series, snapshots), ``batches``, ``batch_snapshots`` (the shortest batch),
        ``short_batches`` (batches shorter than 2 tau: the interval may be too narrow),
        ``undefined_batches`` (per measure, the batches where it is undefined, e.g. a plate at
        rest)}.
    """
    if not 0 < confidence < 1:
        raise InputDataError(f"confidence = {confidence}: must lie in (0, 1)")
    ns = len(bins)
    out: dict[str, list[float] | None] = {f"{key}_ci": None for key in MEASURES}
    info: dict[str, Any] = {
        "method": None,
        "confidence": float(confidence),
        "n_snapshots": ns,
        "tau": None,
        "batches": 0,
        "batch_snapshots": 0,
        "short_batches": False,
    }
    if ns < MIN_SNAPSHOTS:
        info["scheme"] = f"none: {ns} snapshots, an interval needs at least {MIN_SNAPSHOTS}"
        return {**out, "resampling": info}
    counts, z_sum, om_sum = _bin_arrays(bins)
    om_p, floor = np.asarray(plate_omega, float), np.asarray(floor_height, float)

    def estimate(sel: np.ndarray | slice) -> list[float]:
        return _measures(
            band_of_sums(
                counts[sel].sum(axis=0),
                z_sum[sel].sum(axis=0),
                om_sum[sel].sum(axis=0),
                float(om_p[sel].mean()),
                float(floor[sel].mean()),
                diameter,
            )
        )

    own = np.array([estimate(slice(i, i + 1)) for i in range(ns)])
    series = [om_p] + [own[:, j] for j in range(own.shape[1]) if np.isfinite(own[:, j]).all()]
    tau = max(autocorrelation_time(x) for x in series)
    k = int(min(MAX_BATCHES, max(MIN_BATCHES, ns // math.ceil(BATCH_TAUS * tau))))
    batches = np.array([estimate(idx) for idx in np.array_split(np.arange(ns), k)])
    run = np.array(estimate(slice(None)))
    half = _sps.t.ppf(0.5 + 0.5 * confidence, k - 1) * batches.std(axis=0, ddof=1) / math.sqrt(k)
    for j, key in enumerate(MEASURES):
        if np.isfinite(run[j]) and np.isfinite(batches[:, j]).all():
            out[f"{key}_ci"] = [float(run[j] - half[j]), float(run[j] + half[j])]
    short = ns // k < 2.0 * tau
    note = "; the batches are shorter than twice that: it may be too narrow" if short else ""
    undefined = {key: int(np.sum(~np.isfinite(batches[:, j]))) for j, key in enumerate(MEASURES)}
    if any(undefined.values()):
        note += "; no interval for " + ", ".join(
            f"the {key.replace('_', ' ')} (undefined in {n} of {k} batches)" for key, n in undefined.items() if n
        )
    info.update(
        method="t-interval of batch estimates",
        tau=float(tau),
        batches=k,
        batch_snapshots=ns // k,
        short_batches=bool(short),
        undefined_batches=undefined,
        scheme=f"{100 * confidence:g} % Student t interval from {k} batches of {ns // k}"
        f"{'+' if ns % k else ''} consecutive snapshots (correlation time {tau:.2g} "
        f"snapshot{'' if tau == 1 else 's'}{note})",
    )
    return {**out, "resampling": info}
