"""The end of a start-up transient, and a drift test for a prepared bed.

Truncation point: MSER-5
------------------------
The marginal standard error rule (White 1997; White, Cobb & Spratt 2000). The series
y_1..y_n is cut into k = n // b consecutive batches of b samples (b = 5: MSER-5; the last
n - k b samples are left out) with means B_1..B_k. For every truncation point d (in batches),

    MSER(d) = sum_{j > d} (B_j - mean_{j > d} B)^2 / (k - d)^2 ,

the squared standard error of the mean of the kept batches as if they were independent; the
truncation point is d* = argmin MSER(d) over d <= k / 2 (the first half: at the very end of a
series MSER falls spuriously as few batches remain). The transient ends at sample d* b. Dropping
one more batch pays while its deviation from the kept mean exceeds about sqrt(2) times the
spread of the batch means, so the detected end is where the transient's bias has fallen to
about the noise of one batch mean. ``at_search_limit`` says that d* lies in the last 5 % of
the searched half: the transient may not be over, measure longer.

For a run's trace (:func:`trace_transient_end`) the end is the later of the torque's and the
plate height's; a plate-height cut that removes less than ``height_tolerance`` (1 % of a 2 mm
grain) of bias is a wander of the plate, not a settling, and does not count.

Drift test
----------
For a bed prepared by pre-shear: the last ``window`` samples are split into two halves, whose
means differ by ``drift``, with standard error ``se`` = sqrt(se_1^2 + se_2^2) from block means
(:func:`couette_dem.stats.fits.block_standard_error`, 10 blocks per half; honest while a block, a
twentieth of the window, is much longer than the correlation time). The tolerance is the
largest drift accepted (rtol times |mean|, or ``atol``). The test is one of equivalence (two
one-sided tests): the series is stationary when

    |drift| + z se < tolerance ,

i.e. when the one-sided upper confidence bound of |drift| lies inside the tolerance: the
series is *shown* to be flat within the tolerance. z is the one-sided (1 - alpha) quantile of
Student's t with the Welch-Satterthwaite degrees of freedom of the two block errors (18 for
equal halves of 10 blocks: z = 1.734 at alpha = 5 %), so that a series whose true drift equals
the tolerance is passed with probability <= alpha. A quiet series with a small real drift
passes (a drift the noise cannot explain is not a failure when it is well inside the
tolerance); a noisy window does not pass, however small its drift, until it is long enough
for its bound to fit: its ``verdict`` is "undecided", not yet stationary. "drifting" means
|drift| - z se >= tolerance (the drift is shown to exceed the tolerance).

Measured on AR(1) series of 4000 samples, correlation time 19 samples (tests/analysis/torque/test_stationarity.py):
a drift of 0.3 tolerance with se ~0.08 tolerance is passed for every seed; a drift of 1.5
tolerances never; a drift of 0.3 tolerance with se ~0.6 tolerance 2.75 % of the time
(undecided); a drift equal to the tolerance 4.95 % (white noise 4.8 %). The level holds while a
block is much longer than the correlation time: with blocks of 2 (1) correlation times the
false-pass rate at the tolerance rises to ~7 % (~9.5 %). A ramp within the halves widens the
block means' spread, and so the bound: a ramping series is passed less often than a step of the
same drift (conservative).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as _sps

from couette_dem.common.errors import InputDataError
from couette_dem.stats.timeseries import block_standard_error

if TYPE_CHECKING:  # annotations only: storage (and h5py) is not needed to test a series
    from couette_dem.analysis.storage import Trace

#: batch size of MSER-5
MSER_BATCH = 5

#: fewest batches MSER accepts
MIN_BATCHES = 10

#: a truncation point this close to the end of the searched range (fraction of it) is flagged
SEARCH_LIMIT_MARGIN = 0.05

#: default tolerance of the plate height's drift, m (1 % of a 2 mm grain; assumption)
HEIGHT_TOLERANCE = 2e-5

#: one-sided level of the drift test: the largest chance of passing a series whose true drift
#: equals the tolerance
DRIFT_ALPHA = 0.05


def _series(series: ArrayLike, minimum: int) -> np.ndarray:
    y = np.asarray(series, dtype=float).ravel()
    if y.size < minimum:
        raise InputDataError(f"too few samples: {y.size} given, at least {minimum} needed")
    bad = ~np.isfinite(y)
    if bad.any():
        raise InputDataError(
            f"{int(bad.sum())} of {y.size} values are NaN or infinite (first at index {int(np.flatnonzero(bad)[0])})"
        )
    return y


def mser_statistic(series: ArrayLike, batch: int = MSER_BATCH) -> np.ndarray:
    """MSER(d) for every truncation point d = 0..k-1 (in batches), unit of the series squared.

    Parameters
    ----------
    series : array_like
        Samples, equally spaced in time (any unit).
    batch : int
        Batch size b (5 for MSER-5).

    Returns
    -------
    numpy.ndarray
        MSER(d), length k = n // b (the last value, one batch left, is 0).
    """
    if int(batch) != batch or batch < 1:
        raise InputDataError(f"batch = {batch!r}: must be a positive integer")
    y = _series(series, MIN_BATCHES * batch)
    k = y.size // batch
    means = y[: k * batch].reshape(k, batch).mean(axis=1)
    means = means - means.mean()  # sums of squares without cancellation
    kept = k - np.arange(k)
    s1 = np.cumsum(means[::-1])[::-1]
    s2 = np.cumsum((means**2)[::-1])[::-1]
    ss = np.maximum(s2 - s1**2 / kept, 0.0)
    return ss / kept**2


def transient_end(
    series: ArrayLike,
    dt: float = 1.0,
    *,
    method: str = "mser5",
    batch: int | None = None,
    max_fraction: float = 0.5,
    t0: float = 0.0,
) -> dict:
    """Truncation point of a start-up transient by MSER (see the module docstring).

    Parameters
    ----------
    series : array_like
        Samples, equally spaced in time (e.g. |contact torque| in N m, plate height in m).
    dt : float
        Sample interval, s.
    method : {"mser5", "mser"}
        "mser5": batches of 5; "mser": batches of ``batch`` samples.
    batch : int, optional
        Batch size for ``method="mser"`` (default 5).
    max_fraction : float
        Largest truncation searched, as a fraction of the series (default the first half).
    t0 : float
        Time of the first sample, s.

    Returns
    -------
    dict
        ``index`` (first sample of the stationary part), ``time`` (t0 + index dt, s),
        ``method``, ``batch``, ``n``, ``truncated_fraction`` (index / n), ``at_search_limit``
        (bool), ``mean`` and ``std`` of the samples kept (unit of the series), ``mser`` (the
        minimum, unit squared).
    """
    if method == "mser5":
        if batch not in (None, MSER_BATCH):
            raise InputDataError(f"method 'mser5' uses batches of {MSER_BATCH}, not {batch}")
        batch = MSER_BATCH
    elif method == "mser":
        batch = MSER_BATCH if batch is None else batch
    else:
        raise InputDataError(f"method = {method!r} is not a valid option; choose 'mser5' or 'mser'")
    if not 0 < max_fraction < 1:
        raise InputDataError(f"max_fraction = {max_fraction}: must lie in (0, 1)")
    if not dt > 0:
        raise InputDataError(f"dt = {dt}: must be > 0")
    y = np.asarray(series, dtype=float).ravel()
    stat = mser_statistic(y, batch)
    k = stat.size
    d_max = max(int(math.floor(max_fraction * k)), 1)
    d = int(np.argmin(stat[: d_max + 1]))
    index = d * batch
    kept = y[index:]
    return {
        "index": index,
        "time": float(t0 + index * dt),
        "method": method,
        "batch": int(batch),
        "n": int(y.size),
        "truncated_fraction": index / y.size,
        "at_search_limit": bool(d >= (1.0 - SEARCH_LIMIT_MARGIN) * d_max),
        "mean": float(kept.mean()),
        "std": float(kept.std(ddof=1)),
        "mser": float(stat[d]),
    }


def trace_transient_end(
    trace: Trace,
    *,
    method: str = "mser5",
    batch: int | None = None,
    max_fraction: float = 0.5,
    height_tolerance: float = HEIGHT_TOLERANCE,
) -> dict:
    """End of the transient of a run's trace: the later of the MSER truncation points of the
    torque magnitude |contact_torque| and of the plate height.

    A plate-height transient counts only if it matters: when the mean height before MSER's
    truncation point differs from the mean after it by less than ``height_tolerance`` (the
    plate wanders, it does not settle), the height is taken as level from the start (its
    ``index`` 0, ``levelled_within_tolerance`` true).

    Parameters
    ----------
    trace : couette_dem.analysis.storage.Trace
        With ``time`` (s), ``contact_torque`` (N m), ``plate_height`` (m).
    method, batch, max_fraction
        As :func:`transient_end`.
    height_tolerance : float
        Smallest settling of the plate height counted as a transient, m (default 1 % of a
        2 mm grain).

    Returns
    -------
    dict
        ``index``, ``time`` (s, on the trace's time axis), ``method``, ``limited_by``
        ("torque" or "plate_height"), ``at_search_limit`` (either), ``torque`` and
        ``plate_height`` (the two :func:`transient_end` results, times on the trace's axis).
    """
    t = np.asarray(trace["time"], dtype=float)
    if t.size < 2:
        raise InputDataError(f"a trace of {t.size} samples has no time step")
    dt = float(np.median(np.diff(t)))
    parts = {}
    for name, values in (("torque", np.abs(trace["contact_torque"])), ("plate_height", trace["plate_height"])):
        try:
            res = transient_end(values, dt, method=method, batch=batch, max_fraction=max_fraction)
        except InputDataError as err:
            raise InputDataError(f"{name}: {err}") from err
        if name == "plate_height":
            y = np.asarray(values, dtype=float)
            i = res["index"]
            res["bias"] = float(abs(y[:i].mean() - y[i:].mean())) if i > 0 else 0.0
            res["levelled_within_tolerance"] = res["bias"] < height_tolerance
            if res["levelled_within_tolerance"]:
                res.update(index=0, truncated_fraction=0.0, at_search_limit=False)
        res["time"] = float(t[res["index"]])
        parts[name] = res
    which = max(parts, key=lambda key: parts[key]["index"])
    return {
        "index": parts[which]["index"],
        "time": parts[which]["time"],
        "method": method,
        "limited_by": which,
        "at_search_limit": any(p["at_search_limit"] for p in parts.values()),
        **parts,
    }


def drift_bound_factor(se_first: float, se_second: float, n_blocks: int, alpha: float = DRIFT_ALPHA) -> float:
    """One-sided (1 - alpha) quantile of Student's t for the difference of two block means.

    Parameters
    ----------
    se_first, se_second : float
        Block standard errors of the two halves' means (unit of the series).
    n_blocks : int
        Blocks per half (each error has n_blocks - 1 degrees of freedom).
    alpha : float
        One-sided level, in (0, 0.5).

    Returns
    -------
    float
        z with the Welch-Satterthwaite degrees of freedom (se^4 / sum se_i^4 / (n_blocks - 1)),
        2 (n_blocks - 1) when both errors vanish; 1.734 for equal errors, 10 blocks, 5 %.
    """
    if not 0 < alpha < 0.5:
        raise InputDataError(f"alpha = {alpha}: must lie in (0, 0.5)")
    quartic = se_first**4 + se_second**4
    dof = (se_first**2 + se_second**2) ** 2 * (n_blocks - 1) / quartic if quartic > 0 else 2.0 * (n_blocks - 1)
    return float(_sps.t.ppf(1.0 - alpha, dof))


def is_stationary(
    series: ArrayLike,
    *,
    window: int | None = None,
    z: float | None = None,
    alpha: float = DRIFT_ALPHA,
    rtol: float | None = 0.02,
    atol: float | None = None,
    n_blocks: int = 10,
    dt: float | None = None,
) -> dict:
    """Equivalence test of the drift of the last ``window`` samples (see the module docstring):
    stationary when |drift| + z se < tolerance.

    Parameters
    ----------
    series : array_like
        Samples, equally spaced in time (any unit).
    window : int, optional
        Number of samples at the end to test; default all.
    z : float, optional
        Factor of the drift's confidence bound, in standard errors; default the one-sided
        (1 - ``alpha``) Student t quantile (:func:`drift_bound_factor`, ~1.73).
    alpha : float
        One-sided level when ``z`` is not given: the chance of passing a series whose true
        drift equals the tolerance (default 5 %).
    rtol : float or None
        Largest drift accepted, relative to |mean| (used unless ``atol`` is given).
    atol : float, optional
        Largest drift accepted, unit of the series (e.g. m for a plate height, whose mean has
        an arbitrary origin).
    n_blocks : int
        Blocks per half for the standard errors.
    dt : float, optional
        Sample interval, s: adds ``drift_rate`` (unit per s).

    Returns
    -------
    dict
        ``stationary`` (bool: ``bound`` < ``tolerance``), ``verdict`` ("stationary",
        "drifting" when |drift| - z se >= tolerance, else "undecided"), ``drift`` (mean of the
        second half minus the first's), ``se`` (its standard error), ``bound`` (|drift| + z se),
        ``z_score`` (drift / se), ``tolerance`` (the drift accepted at most), ``relative_drift``
        (drift / |mean|, None for a zero mean), ``mean``, ``n`` (samples tested), ``z`` (as
        used), ``alpha``, ``rtol``, ``atol``, and ``drift_rate`` with ``dt``; all in the unit of
        the series except the dimensionless ratios.
    """
    if z is not None and not z > 0:
        raise InputDataError(f"z = {z}: must be > 0")
    if atol is None and (rtol is None or not rtol > 0):
        raise InputDataError(f"rtol = {rtol}: must be > 0 (or give atol)")
    if atol is not None and not atol > 0:
        raise InputDataError(f"atol = {atol}: must be > 0")
    y = _series(series, 4 * n_blocks)
    if window is not None:
        if int(window) != window or window < 4 * n_blocks:
            raise InputDataError(f"window = {window!r}: must be an integer >= {4 * n_blocks}")
        if window > y.size:
            raise InputDataError(f"window = {window} samples is longer than the series ({y.size})")
        y = y[-int(window) :]
    half = y.size // 2
    first, second = y[:half], y[-half:]
    drift = float(second.mean() - first.mean())
    se_first, se_second = block_standard_error(first, n_blocks), block_standard_error(second, n_blocks)
    se = math.hypot(se_first, se_second)
    z = drift_bound_factor(se_first, se_second, n_blocks, alpha) if z is None else float(z)
    mean = float(y.mean())
    if atol is not None:
        tolerance = float(atol)
    else:
        assert rtol is not None  # checked on entry: without atol, rtol > 0
        tolerance = rtol * abs(mean)
    bound = abs(drift) + z * se
    verdict = "stationary" if bound < tolerance else "drifting" if abs(drift) - z * se >= tolerance else "undecided"
    out = {
        "stationary": verdict == "stationary",
        "verdict": verdict,
        "drift": drift,
        "se": se,
        "bound": bound,
        "z_score": drift / se if se > 0 else (0.0 if drift == 0 else math.copysign(math.inf, drift)),
        "tolerance": tolerance,
        "relative_drift": drift / abs(mean) if mean != 0 else None,
        "mean": mean,
        "n": int(y.size),
        "z": z,
        "alpha": float(alpha),
        "rtol": rtol,
        "atol": atol,
    }
    if dt is not None:
        out["drift_rate"] = drift / (half * dt)
    return out


def trace_is_stationary(
    trace: Trace,
    *,
    window: float | None = None,
    z: float | None = None,
    alpha: float = DRIFT_ALPHA,
    rtol: float = 0.02,
    height_tolerance: float = HEIGHT_TOLERANCE,
) -> dict:
    """Drift test of a trace's torque magnitude (relative tolerance) and plate height
    (absolute tolerance), over the last ``window`` seconds (default all).

    Parameters
    ----------
    trace : couette_dem.analysis.storage.Trace
    window : float, optional
        Seconds at the end of the trace.
    z, alpha, rtol
        As :func:`is_stationary` (rtol for the torque).
    height_tolerance : float
        Largest drift of the plate height accepted, m.

    Returns
    -------
    dict
        ``stationary`` (both), ``window_s``, ``torque`` and ``plate_height`` (the
        :func:`is_stationary` results).
    """
    t = np.asarray(trace["time"], dtype=float)
    dt = float(np.median(np.diff(t)))
    n = t.size if window is None else int(round(window / dt))
    if window is not None and not window > 0:
        raise InputDataError(f"window = {window} s: must be > 0")
    torque = is_stationary(np.abs(trace["contact_torque"]), window=n, z=z, alpha=alpha, rtol=rtol, dt=dt)
    height = is_stationary(trace["plate_height"], window=n, z=z, alpha=alpha, atol=height_tolerance, dt=dt)
    return {
        "stationary": torque["stationary"] and height["stationary"],
        "window_s": n * dt,
        "torque": torque,
        "plate_height": height,
    }
