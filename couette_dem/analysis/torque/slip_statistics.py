"""The statistics of a trace's slip records (:mod:`couette_dem.analysis.torque.slip_records`).

:func:`summarize_slips` turns the records into JSON-ready statistics: the moments of the onset
and arrest torques, the drops and the creep with moving-block bootstrap intervals over the
slips (:mod:`couette_dem.stats.timeseries`), the spread ratio ``std(f_s) / std(arrest)`` with
the skew it implies (the sign of the skew of ``|f_r|`` is set by which end of the sawtooth
varies more), and the drop sizes' power law against an exponential and a log-normal (the
``powerlaw`` package, Clauset, Shalizi and Newman 2009). :func:`slips_report` is the
analysis' ``slips`` entry.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from couette_dem.analysis.torque.slip_records import SlipRecords
from couette_dem.stats.fits import describe
from couette_dem.stats.timeseries import autocorrelation_time, block_bootstrap_moments, block_indices, block_length

#: fewest drops the power law is fitted to
MIN_DROPS = 10
#: significance of a likelihood-ratio preference between two laws of the drop sizes
PREFERENCE_P = 0.1


def summarize_slips(records: SlipRecords, *, bootstrap: int = 200, seed: int = 0, confidence: float = 0.95) -> dict:
    """JSON-ready statistics of the slip records.

    Returns
    -------
    dict
        ``n_slips``; ``onset_torque``, ``arrest_torque``, ``drop`` (N m) and ``creep_angle``
        (rad), each ``{n, mean, std, skewness, ci, autocorrelation_time, block}``: ``ci`` the
        ``confidence`` intervals of mean, std and skewness from a moving-block bootstrap over
        the slips (blocks of :func:`~couette_dem.stats.timeseries.block_length` slips; 1 is the
        i.i.d. bootstrap), ``autocorrelation_time`` in slips; ``spread_ratio``
        (:func:`spread_ratio`); ``drop_distribution`` (:func:`drop_distribution`);
        ``micro_slips`` (``total``, ``per_slip``, ``slips_with``, ``angle`` in rad). Undefined
        values are NaN (None once through :func:`~couette_dem.analysis.torque.analyze.plain_numbers`).
    """
    rng = np.random.default_rng(seed)
    out: dict = {"n_slips": len(records)}
    for name in ("onset_torque", "arrest_torque", "drop", "creep_angle"):
        out[name] = _moments(getattr(records, name), bootstrap, rng, confidence)
    out["spread_ratio"] = spread_ratio(records, bootstrap=bootstrap, seed=seed, confidence=confidence)
    out["drop_distribution"] = drop_distribution(records.drop)
    counts = records.micro_slips
    out["micro_slips"] = {
        "total": int(counts.sum()),
        "per_slip": float(counts.mean()) if counts.size else math.nan,
        "slips_with": int(np.count_nonzero(counts)),
        "angle": float(records.micro_slip_angle.sum()),
    }
    return out


def _interval(draws: np.ndarray, confidence: float) -> list[float]:
    draws = draws[np.isfinite(draws)]
    if draws.size == 0:
        return [math.nan, math.nan]
    tail = 50.0 * (1.0 - confidence)
    return [float(np.percentile(draws, tail)), float(np.percentile(draws, 100.0 - tail))]


def _moments(values: np.ndarray, bootstrap: int, rng: np.random.Generator, confidence: float) -> dict:
    x = values[np.isfinite(values)]
    d = describe(x)
    out = {k: d[k] for k in ("n", "mean", "std", "skewness")}
    nan2 = [math.nan, math.nan]
    out.update(ci={"mean": nan2, "std": nan2, "skewness": nan2}, autocorrelation_time=math.nan, block=None)
    if x.size >= 3 and np.ptp(x) > 0:
        tau = autocorrelation_time(x)
        block = block_length(x, tau)
        out.update(autocorrelation_time=tau, block=block)
        if bootstrap > 0:
            draws = block_bootstrap_moments([x], bootstrap, [block], rng)
            out["ci"] = {k: _interval(draws[k], confidence) for k in ("mean", "std", "skewness")}
    return out


def spread_ratio(records: SlipRecords, *, bootstrap: int = 200, seed: int = 0, confidence: float = 0.95) -> dict:
    """``std(onset torque) / std(arrest torque)`` over the slips and what it implies for the skew.

    Returns ``{"value", "ci", "block", "skew_expected"}``: the interval from a moving-block
    bootstrap of the slips (onset and arrest of a slip kept together; blocks of the longer of
    their :func:`~couette_dem.stats.timeseries.block_length`), and a one-line reading: above 1
    a variable top over a tight floor, a right skew of ``|f_r|`` expected; below 1 left.
    """
    ok = np.isfinite(records.onset_torque) & np.isfinite(records.arrest_torque)
    top, floor = records.onset_torque[ok], records.arrest_torque[ok]
    out: dict = {"value": math.nan, "ci": [math.nan, math.nan], "block": None, "skew_expected": None}
    if top.size < 3 or np.ptp(floor) == 0:
        out["skew_expected"] = f"undefined: {top.size} slips, the arrest torques do not vary"
        return out
    value = float(np.std(top, ddof=1) / np.std(floor, ddof=1))
    block = max(block_length(top), block_length(floor)) if np.ptp(top) > 0 else block_length(floor)
    out.update(value=value, block=block)
    if bootstrap > 0:
        idx = block_indices(top.size, bootstrap, block, np.random.default_rng(seed))
        with np.errstate(divide="ignore", invalid="ignore"):
            draws = np.std(top[idx], axis=1, ddof=1) / np.std(floor[idx], axis=1, ddof=1)
        out["ci"] = _interval(draws, confidence)
    out["skew_expected"] = _skew_reading(value, out["ci"])
    return out


def _skew_reading(value: float, ci: list[float]) -> str:
    lo, hi = ci
    if value > 1:
        text = f"right: the onset torques vary {value:.3g}x more than the arrest torques"
        text += " (a variable top over a tight floor)"
    else:
        text = f"left: the arrest torques vary {1 / value:.3g}x more than the onset torques"
        text += " (a tight ceiling over variable drops)"
    if math.isfinite(lo) and lo <= 1 <= hi:
        text += f"; undecided, the interval [{lo:.3g}, {hi:.3g}] holds 1"
    return text


def drop_distribution(drops: np.ndarray, min_drops: int = MIN_DROPS) -> dict:
    """The drop sizes' power law against an exponential and a log-normal (``powerlaw.Fit``:
    ``xmin`` by the smallest Kolmogorov-Smirnov distance, then the normalised log-likelihood
    ratios).

    Returns
    -------
    dict
        ``n`` (positive drops), ``alpha``, ``xmin`` (N m), ``n_tail`` (drops >= xmin),
        ``exponential`` and ``lognormal`` ({``R``, ``p``, ``preferred``}: R > 0 favours the
        power law; ``preferred`` is the law that wins at p < :data:`PREFERENCE_P`, else
        "undecided"), ``preferred`` (the power law when it wins over both, else a law that
        wins over it, else "undecided") and ``note``; all None but ``n`` and ``note`` when there
        are fewer than ``min_drops`` drops.
    """
    x = np.asarray(drops, dtype=float)
    x = x[np.isfinite(x) & (x > 0)]
    out: dict = dict.fromkeys(("alpha", "xmin", "n_tail", "exponential", "lognormal", "preferred"))
    out.update(n=int(x.size), note=None)
    if x.size < min_drops or np.ptp(x) == 0:
        out["note"] = f"{x.size} distinct positive drops: at least {min_drops} needed for the power law"
        return out
    import powerlaw  # slow to import (2 s): only when drops are fitted

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        fit = powerlaw.Fit(x, verbose=False)
        for alt in ("exponential", "lognormal"):
            r, p = fit.distribution_compare("power_law", alt, normalized_ratio=True)
            winner = "undecided" if not p < PREFERENCE_P else ("power_law" if r > 0 else alt)
            out[alt] = {"R": float(r), "p": float(p), "preferred": winner}
    out.update(alpha=float(fit.power_law.alpha), xmin=float(fit.power_law.xmin), n_tail=int(np.sum(x >= fit.xmin)))
    winners = [out[a]["preferred"] for a in ("exponential", "lognormal")]
    rivals = sorted((out[a]["p"], a) for a in ("exponential", "lognormal") if out[a]["preferred"] == a)
    out["preferred"] = "power_law" if winners == ["power_law"] * 2 else (rivals[0][1] if rivals else "undecided")
    out["note"] = f"power law fitted to the {out['n_tail']} drops >= xmin of {x.size}"
    return out


def slips_report(
    records: SlipRecords, theta: np.ndarray, slips: np.ndarray, dt: float, v_stick: float, v_slip: float, **summary
) -> dict:
    """``result["slips"]`` of the analysis: the thresholds (rad/s), ``size`` (rad) and
    ``duration`` (s) between the smoothed start and end of each slip, and the ``arrest_torque``,
    ``drop``, ``creep_angle``, ``spread_ratio``, ``drop_distribution`` and ``micro_slips`` of
    :func:`summarize_slips` (``summary``: its keyword arguments)."""
    summary_ = summarize_slips(records, **summary)
    keys = ("arrest_torque", "drop", "creep_angle", "spread_ratio", "drop_distribution", "micro_slips")
    return {
        "v_stick": v_stick,
        "v_slip": v_slip,
        "size": _describe(theta[slips[:, 1]] - theta[slips[:, 0]]),
        "duration": _describe(dt * (slips[:, 1] - slips[:, 0])),
        **{k: summary_[k] for k in keys},
    }


def _describe(values: np.ndarray) -> dict:
    d = describe(values)
    return {k: d[k] for k in ("n", "mean", "std", "skewness")}
