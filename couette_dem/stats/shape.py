"""Which law a sample follows: shifted log-normal (eq. 2), its reflection, Gaussian, or undecided.

One rule for every distribution the package fits (|f_r|, f_s, f_d, fiber-bundle strengths),
decided on the **effective** sample size, so that a correlated time series is not counted as
many independent values. The vectorised rule and its power are :mod:`couette_dem.stats.shape_rule`'s.

The laws
--------
* ``lognormal``: eq. 2, ``f - f0`` log-normal, f > f0, a long tail at large values (the
  paper's stick-slip torques); f0 is the rigidity.
* ``reflected_lognormal``: eq. 2 mirrored, ``f_max - f`` log-normal, f < f_max, a long tail at
  small values; f_max is the ceiling. The log-normal bounded below cannot fit a left-skewed
  sample (its fit collapses to the Gaussian limit), its mirror can.
* ``gaussian``: the limit sigma -> 0 of both.

The rule
--------
For ``n`` values with integrated autocorrelation time ``tau`` (samples;
:func:`couette_dem.stats.timeseries.autocorrelation_time`, 1 for independent values):

* ``tau = max(tau_x, tau_s)``, the larger of the autocorrelation time of the values and that
  of their skewness score ``z^3 - 3 z`` (``z`` standardised). Near the Gaussian the
  log-likelihood ratio of either skewed law against the Gaussian is the squared sum of that
  score over ``6 n``, so the ratio of a correlated series is inflated by ``tau_s``; for an AR(1)
  series ``tau_s < tau_x`` (rho^3 decays faster than rho), for an oscillating one (a spring's)
  ``tau_s`` can be about twice ``tau_x``. Taking the larger keeps the rule's error rates at or
  below nominal for both. ``n_eff = n / tau`` (``decision_effective_sample_size``); the
  reported ``effective_sample_size`` is ``n / tau_x``, the values' own.
* **Log-normal** when ``D+ = 2 (ll_lognormal - ll_gaussian) n_eff / n`` exceeds the
  ``1 - 2 level`` quantile of chi-square(1) (5.41 at ``level = 0.01``); **reflected
  log-normal** when ``D-``, the same statistic of the reflected law, does (the larger wins if
  both do). The Gaussian is the ``sigma -> 0`` boundary of both laws, where each D is 0 for
  the half of the Gaussian samples skewed the other way and chi-square(1) for the other half:
  the rule calls a Gaussian log-normal with probability ``level``, and reflected log-normal
  with probability ``level``.
* **Gaussian** when the data exclude every law of skewness ``|gamma| >= gaussian_skewness``
  (0.5 by default: a log-normal of sigma < 0.165, whose density differs from the Gaussian's by
  a few per cent of its peak): an equivalence test (two one-sided tests at ``level``),
  ``|g1| + z_(1 - level) se < gaussian_skewness``, with ``g1`` the sample skewness and
  ``se = sqrt(6 n_eff (n_eff - 1) / ((n_eff - 2)(n_eff + 1)(n_eff + 3)))`` its standard error
  for a Gaussian of ``n_eff`` independent values.
* Both can hold for a large sample of a slightly skewed law: it is then the skewed law (its
  skewness is resolved), with ``evidence["within_gaussian_tolerance"]`` true.
* Otherwise **undecided**, with the effective sample size a decision at 90 % power would need.

The sign of the skewness
------------------------
The paper's own question, answered apart from the law (:func:`skew_sign`): a one-sided test of
``g1`` on ``n_eff`` values, ``z = g1 / se``, with ``se`` the Gaussian's standard error scaled by
``sqrt(max(v, 6) / 6)``, ``v`` the sample's variance of the influence function of the skewness,
``z^3 - 3 z - (3/2) g1 (z^2 - 1)`` (the delta method's variance of g1 at the sample's own law:
6 for a Gaussian, 2.06 for a uniform, more for heavy tails). The floor at the Gaussian's keeps
Gaussian and light-tailed samples at or below ``level`` (measured: tests/stats/test_shape.py); a
symmetric law with heavy tails is called skewed more often (Student-t(5): ~5 % a side at 100
values, ~2.5 % at 300), where a sawtooth torque, bounded on both sides, has none. A variance
estimated under symmetry instead (the score ``z^3 - 3 z`` alone) held t(5) at 1 % but is
inflated by the very tail it tests for: it left a skewness of -1.6 on 120 effective samples
undecided. ``positive`` when ``P(Z > z) < level``,
``negative`` when ``P(Z < z) < level``, else ``undecided`` with the effective samples that a
decision at 90 % power would need if the skewness is the observed one.

The decision never depends on the bootstrap: resamples only give intervals (the evidence's
``lr_per_effective_sample_ci`` and the fits' ``ci``), from a moving-block bootstrap with blocks
of ``2 tau`` (:func:`couette_dem.stats.timeseries.block_length`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import special
from scipy import stats as sps

from couette_dem.stats import fits as stats
from couette_dem.stats.shape_rule import (
    GAUSSIAN_SKEWNESS,
    LEVEL,
    POWER,
    VERDICTS,
    needed_effective_samples,
    needed_from_table,
    sample_skewness,
    skewness_se,
    threshold,
    verdicts,
)
from couette_dem.stats.timeseries import autocorrelation_time, block_length

__all__ = ["GAUSSIAN_SKEWNESS", "LEVEL", "VERDICTS", "ceiling", "compare_fits", "decide", "rigidity", "skew_sign"]


def autocorrelation_times(x: np.ndarray) -> tuple[float, float]:
    """(tau_x, tau_s): autocorrelation times (samples) of the values and of their skewness
    score ``z^3 - 3 z``."""
    z = (x - x.mean()) / x.std()
    return autocorrelation_time(x), autocorrelation_time(z**3 - 3.0 * z)


def skew_sign(x: ArrayLike, n_eff: float, *, level: float = LEVEL, power: float = POWER) -> dict:
    """The sign of the skewness of ``x``, one-sided on ``n_eff`` effective values (module docstring).

    Returns
    -------
    dict
        ``sign`` ("positive", "negative" or "undecided"), ``skewness`` (g1), ``z``, ``se`` (the
        skewness' standard error on ``n_eff``), ``p_value`` (one-sided, of the observed sign:
        the probability of a skewness at least this far from 0 on that side if the law were
        symmetric), ``level``, ``score_variance`` (v) and, when undecided,
        ``needed_effective_samples`` (in all, for a decision at ``power`` if the skewness is g1;
        None at g1 = 0).
    """
    arr = np.asarray(x, dtype=float).ravel()
    g1 = float(sample_skewness(arr))
    z_std = (arr - arr.mean()) / arr.std()
    # the influence function of g1 at the sample's own law (the delta method's variance of g1)
    v = float(np.mean((z_std**3 - 3.0 * z_std - 1.5 * g1 * (z_std**2 - 1.0)) ** 2))
    se = float(skewness_se(n_eff)) * float(np.sqrt(max(v, 6.0) / 6.0))
    z = g1 / se
    p = float(sps.norm.sf(abs(z)))
    sign = "undecided" if p >= level else ("positive" if z > 0 else "negative")
    out: dict[str, Any] = {
        "sign": sign,
        "skewness": g1,
        "z": z,
        "se": se,
        "p_value": p,
        "level": level,
        "score_variance": v,
    }
    if sign == "undecided":
        zsum = special.ndtri(1.0 - level) + special.ndtri(power)
        out["needed_effective_samples"] = float(max(v, 6.0) * zsum**2 / g1**2) if g1 else None
    return out


def _evidence(
    d_right: float, d_left: float, bound: float, g1: float, n_eff: float, level: float, gaussian_skewness: float
) -> dict[str, Any]:
    """The numbers behind a verdict (see :func:`decide`)."""
    d = max(d_right, d_left)
    return {
        "statistic": d,
        "statistic_lognormal": d_right,
        "statistic_reflected": d_left,
        "threshold": threshold(level),
        "p_value": float(0.5 * sps.chi2.sf(d, 1)) if d > 0 else 1.0,
        "skewness": g1,
        "skewness_se": float(skewness_se(n_eff)),
        "skewness_bound": bound,
        "gaussian_skewness": gaussian_skewness,
        "level": level,
        "within_gaussian_tolerance": bool(bound < gaussian_skewness),
    }


def decide(
    x: ArrayLike,
    lognormal: dict,
    gaussian: dict,
    reflected: dict | None = None,
    *,
    independent: bool = False,
    autocorrelation_time: float | None = None,
    level: float = LEVEL,
    gaussian_skewness: float = GAUSSIAN_SKEWNESS,
) -> dict:
    """The shape verdict of the values ``x`` given the fits (see the module docstring).

    Parameters
    ----------
    x : array_like
        The fitted values in their order (a time series unless ``independent``); unit of the
        fits (e.g. N m).
    lognormal, gaussian : dict
        :func:`couette_dem.stats.fits.fit_shifted_lognormal` and
        :func:`couette_dem.stats.fits.fit_gaussian` of ``x``.
    reflected : dict, optional
        :func:`couette_dem.stats.fits.reflect_lognormal` of the log-normal fit of ``-x``
        (fitted here when not given).
    independent : bool
        The values are independent draws (fiber bundles): tau = 1.
    autocorrelation_time : float, optional
        tau_x of the values, samples, when known better than from ``x`` alone (the score's is
        still estimated).
    level, gaussian_skewness : float
        The rule's error rate and the skewness below which a law counts as Gaussian.

    Returns
    -------
    dict
        ``preferred`` (one of :data:`VERDICTS`), ``skew_sign`` (:func:`skew_sign`),
        ``effective_sample_size`` (n / tau_x), ``autocorrelation_time`` (tau_x, samples) and
        ``evidence``: ``statistic`` (the larger of ``statistic_lognormal`` D+ and
        ``statistic_reflected`` D-), ``threshold``, ``p_value`` (of that statistic under a
        Gaussian, for its own law), ``lr_per_effective_sample`` (D per effective sample of the
        law on the skewness' side), ``skewness`` (g1), ``skewness_se``, ``skewness_bound``,
        ``gaussian_skewness``, ``level``, ``score_autocorrelation_time`` (tau_s),
        ``decision_effective_sample_size``, ``power_effective_samples`` and ``power_samples``
        (what a decision at 90 % power needs in all if the law is the fitted one, effective
        and in samples of ``x``) and, when undecided, ``needed_toward``,
        ``needed_effective_samples`` and ``needed_samples`` (how many more).
    """
    arr = np.asarray(x, dtype=float).ravel()
    n = arr.size
    if reflected is None:
        reflected = stats.reflect_lognormal(stats.fit_shifted_lognormal(-arr))
    if independent:
        tau_x = tau_s = 1.0
    else:
        tau_x, tau_s = autocorrelation_times(arr)
        if autocorrelation_time is not None:
            tau_x = max(float(autocorrelation_time), 1.0)
    tau = max(tau_x, tau_s)
    n_eff = n / tau
    lr_right = max(float(lognormal["loglik"] - gaussian["loglik"]) / n, 0.0)
    lr_left = max(float(reflected["loglik"] - gaussian["loglik"]) / n, 0.0)
    g1 = float(sample_skewness(arr))
    verdict, d_right, d_left, bound = verdicts(
        np.array(lr_right), np.array(lr_left), np.array(g1), n_eff, level, gaussian_skewness
    )
    preferred = VERDICTS[int(verdict)]
    evidence = _evidence(float(d_right), float(d_left), float(bound), g1, n_eff, level, gaussian_skewness)
    side = 1 if g1 >= 0 else -1
    fit = lognormal if side > 0 else reflected
    evidence.update(
        lr_per_effective_sample=2.0 * (lr_right if side > 0 else lr_left),
        score_autocorrelation_time=tau_s,
        decision_effective_sample_size=n_eff,
    )
    need = None
    if level == LEVEL and gaussian_skewness == GAUSSIAN_SKEWNESS:
        need = needed_from_table(0.0 if fit.get("gaussian_limit") else side * float(fit["sigma"]))
    if need is None:
        need = needed_effective_samples(lr_right, lr_left, g1, level=level, gaussian_skewness=gaussian_skewness)
    # what a decision at 90 % power takes if the law is the fitted one, in all
    evidence.update(power_effective_samples=need["effective_samples"], power_samples=need["effective_samples"] * tau)
    if preferred == "undecided":
        more = max(need["effective_samples"] - n_eff, 0.0)
        evidence.update(needed_toward=need["toward"], needed_effective_samples=more, needed_samples=more * tau)
    sign = skew_sign(arr, n_eff, level=level)
    if sign["sign"] == "undecided" and sign.get("needed_effective_samples") is not None:
        more = max(sign["needed_effective_samples"] - n_eff, 0.0)
        sign.update(needed_effective_samples=more, needed_samples=more * tau)
    return {
        "preferred": preferred,
        "skew_sign": sign,
        "effective_sample_size": n / tau_x,
        "autocorrelation_time": tau_x,
        "evidence": evidence,
    }


def compare_fits(
    x: ArrayLike,
    *,
    bootstrap: int = 200,
    confidence: float = 0.95,
    seed: int | None = None,
    independent: bool = False,
    autocorrelation_time: float | None = None,
    level: float = LEVEL,
    gaussian_skewness: float = GAUSSIAN_SKEWNESS,
) -> dict:
    """Fit the three laws to ``x`` and decide between them (:func:`decide`).

    Parameters
    ----------
    x : array_like
        Values in their order (e.g. torque magnitudes |f| in N m, a time series unless
        ``independent``).
    bootstrap : int
        Resamples for the intervals only (0: none); moving blocks of ``2 tau`` values for a
        series, i.i.d. for independent values. Each skewed law whose likelihood ratio is
        positive is refitted on the same resamples; one whose ratio is 0 (its fit the Gaussian
        limit of a sample skewed the other way) is not, and its ``ci`` stays empty.
    confidence : float
        Two-sided level of the intervals, in (0, 1).
    seed : int, optional
        Seed of the resampling.
    independent, autocorrelation_time, level, gaussian_skewness
        As in :func:`decide`.

    Returns
    -------
    dict
        ``n_samples``, ``preferred``, ``skew_sign``, ``effective_sample_size``,
        ``autocorrelation_time`` (samples), ``evidence`` (see :func:`decide`; with
        ``lr_per_effective_sample_ci`` when resampled), ``lognormal``
        (:func:`couette_dem.stats.fits.fit_shifted_lognormal`), ``reflected_lognormal``
        (:func:`couette_dem.stats.fits.reflect_lognormal`), ``gaussian``, ``rigidity``
        (:func:`rigidity`), ``ceiling`` (:func:`ceiling`) and ``resampling`` (scheme, block in
        samples, resamples).
    """
    arr = stats._as_samples(x)
    logn = stats.fit_shifted_lognormal(arr)
    refl_raw = stats.fit_shifted_lognormal(-arr)
    gauss = stats.fit_gaussian(arr)
    out: dict[str, Any] = {"n_samples": int(arr.size)}
    out.update(
        decide(
            arr,
            logn,
            gauss,
            stats.reflect_lognormal(refl_raw),
            independent=independent,
            level=level,
            autocorrelation_time=autocorrelation_time,
            gaussian_skewness=gaussian_skewness,
        )
    )
    tau = max(out["autocorrelation_time"], out["evidence"]["score_autocorrelation_time"])
    block = 1 if independent else block_length(arr, tau)
    out["resampling"] = {
        "scheme": "i.i.d. bootstrap" if block <= 1 else "moving-block bootstrap",
        "block": block,
        "resamples": int(bootstrap),
        "confidence": confidence,
    }
    if bootstrap:
        # a law whose ratio is 0 (its fit the Gaussian limit of a sample skewed the other way) has
        # nothing to resample: only the others are refitted, on the same resamples
        ev = out["evidence"]
        boots = {}
        for fit, values, statistic in ((logn, arr, "statistic_lognormal"), (refl_raw, -arr, "statistic_reflected")):
            if ev[statistic] > 0:
                boots[statistic] = stats.bootstrap_lognormal(values, int(bootstrap), block=block, seed=seed)
                fit["ci"] = stats.lognormal_intervals(boots[statistic], confidence)
        side = boots.get("statistic_lognormal" if ev["skewness"] >= 0 else "statistic_reflected")
        if side is not None:
            lr = 2.0 * np.maximum(side["loglik"] - side["gaussian_loglik"], 0.0) / arr.size
            alpha = 0.5 * (1.0 - confidence)
            ev["lr_per_effective_sample_ci"] = [float(np.quantile(lr, alpha)), float(np.quantile(lr, 1.0 - alpha))]
    out.update(lognormal=logn, reflected_lognormal=stats.reflect_lognormal(refl_raw), gaussian=gauss)
    out["rigidity"] = rigidity(out)
    out["ceiling"] = ceiling(out)
    return out


def _bound_of(result: dict, verdict: str, fit_key: str, key: str, what: str, open_end: int) -> dict:
    """The bound ``key`` of the fit ``fit_key`` where ``verdict`` is preferred and resolved."""
    fit = result.get(fit_key) or {}
    ci = fit.get("ci", {}).get(key)
    limit = "-inf" if open_end == 0 else "+inf"
    if result["preferred"] != verdict:
        law = {"lognormal": "log-normal", "reflected_lognormal": "reflected log-normal"}[verdict]
        reason = f"shape is {result['preferred']}: {what} is defined only for a {law}"
    elif fit.get("gaussian_limit"):
        reason = f"the fit is the Gaussian limit ({key} -> {limit})"
    elif ci is not None and ci[open_end] is None:
        reason = f"its interval reaches the Gaussian limit ({key} -> {limit})"
    else:
        return {key: fit[key], "ci": ci, "reason": None}
    return {key: None, "ci": None, "reason": reason}


def rigidity(result: dict) -> dict:
    """The rigidity f0 of eq. 2 where it exists, else why not.

    f0 exists only where the log-normal is preferred and its interval excludes the Gaussian
    limit (f0 -> -inf): a fit in that limit, or an interval open below, gives ``f0 = None``.
    Returns ``{"f0", "ci", "reason"}`` (N m, the unit of the values; ``reason`` None where f0
    exists).
    """
    return _bound_of(result, "lognormal", "lognormal", "f0", "f0", 0)


def ceiling(result: dict) -> dict:
    """The ceiling f_max of the reflected log-normal where it exists, else why not.

    f_max exists only where the reflected log-normal is preferred and its interval excludes the
    Gaussian limit (f_max -> +inf). Returns ``{"f_max", "ci", "reason"}`` (unit of the values).
    """
    return _bound_of(result, "reflected_lognormal", "reflected_lognormal", "f_max", "the ceiling f_max", 1)
