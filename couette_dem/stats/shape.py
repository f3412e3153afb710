"""Which law a sample follows: shifted log-normal (eq. 2), Gaussian, or undecided.

One rule for every distribution the package fits (|f_r|, f_s, f_d, fiber-bundle strengths),
decided on the **effective** sample size, so that a correlated time series is not counted as
many independent values.

The rule
--------
For ``n`` values with integrated autocorrelation time ``tau`` (samples;
:func:`couette_dem.stats.timeseries.autocorrelation_time`, 1 for independent values):

* ``tau = max(tau_x, tau_s)``, the larger of the autocorrelation time of the values and that
  of their skewness score ``z^3 - 3 z`` (``z`` standardised). Near the Gaussian the
  log-likelihood ratio of the two laws is the squared sum of that score over ``6 n``, so the
  ratio of a correlated series is inflated by ``tau_s``; for an AR(1) series ``tau_s < tau_x``
  (rho^3 decays faster than rho), for an oscillating one (a spring's) ``tau_s`` can be about
  twice ``tau_x``. Taking the larger keeps the rule's error rates at or below nominal for both.
  ``n_eff = n / tau`` (``decision_effective_sample_size``); the reported
  ``effective_sample_size`` is ``n / tau_x``, the values' own.
* **Log-normal** when the likelihood-ratio statistic on the effective samples,
  ``D = 2 (ll_lognormal - ll_gaussian) n_eff / n``, exceeds the ``1 - 2 level`` quantile of
  chi-square with 1 degree of freedom (5.41 at ``level = 0.01``). The Gaussian is the
  ``sigma -> 0`` boundary of eq. 2, where ``D`` is 0 for half of all Gaussian samples (those of
  negative skewness) and chi-square(1) for the other half: the rule calls a Gaussian
  log-normal with probability ``level`` (measured: tests/test_shape.py).
* **Gaussian** when the data exclude every law of skewness ``|gamma| >= gaussian_skewness``
  (0.5 by default: a log-normal of sigma < 0.165, whose density differs from the Gaussian's by
  a few per cent of its peak): an equivalence test (two one-sided tests at ``level``),
  ``|g1| + z_(1 - level) se < gaussian_skewness``, with ``g1`` the sample skewness and
  ``se = sqrt(6 n_eff (n_eff - 1) / ((n_eff - 2)(n_eff + 1)(n_eff + 3)))`` its standard error
  for a Gaussian of ``n_eff`` independent values.
* Both can hold for a large sample of a slightly skewed law: it is then log-normal (its
  skewness is resolved), with ``evidence["within_gaussian_tolerance"]`` true.
* Otherwise **undecided**, with the effective sample size a decision at 90 % power would need
  (:func:`needed_effective_samples`).

The decision never depends on the bootstrap: resamples only give intervals (the evidence's
``lr_per_effective_sample_ci`` and the log-normal parameters' ``ci``), from a moving-block
bootstrap with blocks of ``2 tau`` (:func:`couette_dem.stats.timeseries.block_length`).

Power
-----
:func:`power` simulates the rule on independent samples of a log-normal of shape sigma (sigma
= 0: a Gaussian) of a given effective size, the table of the README; the rule's statistics
depend on the data only through ``n_eff``, which the AR(1) tests in tests/test_shape.py check.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import special
from scipy import stats as sps

from couette_dem.stats import fits as stats
from couette_dem.stats.timeseries import autocorrelation_time, block_length

#: probability that the rule calls a Gaussian log-normal (and a law of skewness
#: ``GAUSSIAN_SKEWNESS`` Gaussian)
LEVEL = 0.01
#: skewness below which a law counts as Gaussian (a log-normal of sigma < 0.165)
GAUSSIAN_SKEWNESS = 0.5
#: power at which :func:`needed_effective_samples` sizes a decision
POWER = 0.9
VERDICTS = ("lognormal", "gaussian", "undecided")


def _skewness_se(n_eff: np.ndarray | float) -> np.ndarray:
    """Standard error of the sample skewness of ``n_eff`` independent Gaussian values."""
    m = np.maximum(np.asarray(n_eff, dtype=float), 3.0 + 1e-9)
    return np.sqrt(6.0 * m * (m - 1.0) / ((m - 2.0) * (m + 1.0) * (m + 3.0)))


def _threshold(level: float) -> float:
    """Critical D: ``P(D > c) = level`` for the half chi-square(1) mixture."""
    return float(sps.chi2.isf(2.0 * level, 1))


def _verdicts(
    lr_per_sample: np.ndarray, skewness: np.ndarray, n_eff: np.ndarray | float, level: float, gaussian_skewness: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised rule: (verdict index into :data:`VERDICTS`, D, the skewness' bound)."""
    d = 2.0 * np.maximum(lr_per_sample, 0.0) * n_eff
    bound = np.abs(skewness) + special.ndtri(1.0 - level) * _skewness_se(n_eff)
    lognormal = d > _threshold(level)
    gaussian = bound < gaussian_skewness
    return np.where(lognormal, 0, np.where(gaussian, 1, 2)), d, bound


def _sample_skewness(x: np.ndarray) -> np.ndarray:
    """Plain moment skewness g1 of each row of ``x`` (rows are samples)."""
    dev = x - x.mean(axis=-1, keepdims=True)
    m2 = np.mean(dev**2, axis=-1)
    return np.mean(dev**3, axis=-1) / np.where(m2 > 0, m2, np.inf) ** 1.5


def autocorrelation_times(x: np.ndarray) -> tuple[float, float]:
    """(tau_x, tau_s): autocorrelation times (samples) of the values and of their skewness
    score ``z^3 - 3 z``."""
    z = (x - x.mean()) / x.std()
    return autocorrelation_time(x), autocorrelation_time(z**3 - 3.0 * z)


def needed_effective_samples(
    lr_per_sample: float,
    skewness: float,
    *,
    level: float = LEVEL,
    gaussian_skewness: float = GAUSSIAN_SKEWNESS,
    power: float = POWER,
) -> dict:
    """Effective samples for a decision at ``power``, if the law is what the data suggest.

    Toward log-normal when ``|skewness| >= gaussian_skewness / 2`` and the likelihood ratio is
    positive: ``D`` is about noncentral chi-square(1) of noncentrality ``2 n_eff lr``, so
    ``n_eff = (z_(1 - level) + z_power)^2 / (2 lr)``. Toward Gaussian otherwise:
    ``|g1| + z se < gaussian_skewness`` with probability ``power`` when
    ``se = (gaussian_skewness - |skewness|) / (z_(1 - level) + z_power)``, i.e.
    ``n_eff = 6 (z_(1 - level) + z_power)^2 / (gaussian_skewness - |skewness|)^2``. A
    planning figure: the skewness and the ratio it starts from are estimates.
    """
    zsum = special.ndtri(1.0 - level) + special.ndtri(power)
    g = abs(float(skewness))
    if g >= 0.5 * gaussian_skewness and lr_per_sample > 0:
        return {"toward": "lognormal", "effective_samples": float(zsum**2 / (2.0 * lr_per_sample))}
    gap = max(gaussian_skewness - g, 0.05 * gaussian_skewness)
    return {"toward": "gaussian", "effective_samples": float(6.0 * zsum**2 / gap**2)}


def decide(
    x: ArrayLike,
    lognormal: dict,
    gaussian: dict,
    *,
    independent: bool = False,
    autocorrelation_time: float | None = None,
    level: float = LEVEL,
    gaussian_skewness: float = GAUSSIAN_SKEWNESS,
) -> dict:
    """The shape verdict of the values ``x`` given both fits (see the module docstring).

    Parameters
    ----------
    x : array_like
        The fitted values in their order (a time series unless ``independent``); unit of the
        fits (e.g. N m).
    lognormal, gaussian : dict
        :func:`couette_dem.stats.fits.fit_shifted_lognormal` and
        :func:`couette_dem.stats.fits.fit_gaussian` of ``x``.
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
        ``preferred`` (one of :data:`VERDICTS`), ``effective_sample_size`` (n / tau_x),
        ``autocorrelation_time`` (tau_x, samples) and ``evidence``: ``statistic`` D,
        ``threshold``, ``p_value`` (of D under a Gaussian), ``lr_per_effective_sample``
        (``2 (ll_lognormal - ll_gaussian) / n``: D per effective sample), ``skewness`` (g1),
        ``skewness_se``, ``skewness_bound``, ``gaussian_skewness``, ``level``,
        ``score_autocorrelation_time`` (tau_s), ``decision_effective_sample_size``,
        ``power_effective_samples`` and ``power_samples`` (what a decision at 90 % power needs
        in all if the law is the fitted one, effective and in samples of ``x``) and, when
        undecided, ``needed_toward``, ``needed_effective_samples`` and ``needed_samples`` (how
        many more).
    """
    arr = np.asarray(x, dtype=float).ravel()
    n = arr.size
    if independent:
        tau_x = tau_s = 1.0
    else:
        tau_x, tau_s = autocorrelation_times(arr)
        if autocorrelation_time is not None:
            tau_x = max(float(autocorrelation_time), 1.0)
    tau = max(tau_x, tau_s)
    n_eff = n / tau
    lr = max(float(lognormal["loglik"] - gaussian["loglik"]) / n, 0.0)
    g1 = float(_sample_skewness(arr))
    verdict, d, bound = _verdicts(np.array(lr), np.array(g1), n_eff, level, gaussian_skewness)
    preferred = VERDICTS[int(verdict)]
    evidence: dict[str, Any] = {
        "statistic": float(d),
        "threshold": _threshold(level),
        "p_value": float(0.5 * sps.chi2.sf(d, 1)) if d > 0 else 1.0,
        "lr_per_effective_sample": 2.0 * lr,
        "skewness": g1,
        "skewness_se": float(_skewness_se(n_eff)),
        "skewness_bound": float(bound),
        "gaussian_skewness": gaussian_skewness,
        "level": level,
        "within_gaussian_tolerance": bool(bound < gaussian_skewness),
        "score_autocorrelation_time": tau_s,
        "decision_effective_sample_size": n_eff,
    }
    need = None
    if level == LEVEL and gaussian_skewness == GAUSSIAN_SKEWNESS:
        need = needed_from_table(0.0 if lognormal.get("gaussian_limit") else float(lognormal["sigma"]))
    if need is None:
        need = needed_effective_samples(lr, g1, level=level, gaussian_skewness=gaussian_skewness)
    # what a decision at 90 % power takes if the law is the fitted one, in all
    evidence.update(power_effective_samples=need["effective_samples"], power_samples=need["effective_samples"] * tau)
    if preferred == "undecided":
        more = max(need["effective_samples"] - n_eff, 0.0)
        evidence.update(needed_toward=need["toward"], needed_effective_samples=more, needed_samples=more * tau)
        if g1 < -0.5 * gaussian_skewness:
            evidence["note"] = "negatively skewed: neither law fits; more data will not make it log-normal"
    return {
        "preferred": preferred,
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
    """Fit both laws to ``x`` and decide between them (:func:`decide`).

    Parameters
    ----------
    x : array_like
        Values in their order (e.g. torque magnitudes |f| in N m, a time series unless
        ``independent``).
    bootstrap : int
        Resamples for the intervals only (0: none); moving blocks of ``2 tau`` values for a
        series, i.i.d. for independent values.
    confidence : float
        Two-sided level of the intervals, in (0, 1).
    seed : int, optional
        Seed of the resampling.
    independent, autocorrelation_time, level, gaussian_skewness
        As in :func:`decide`.

    Returns
    -------
    dict
        ``n_samples``, ``preferred``, ``effective_sample_size``, ``autocorrelation_time``
        (samples), ``evidence`` (see :func:`decide`; with ``lr_per_effective_sample_ci`` when
        resampled), ``lognormal`` (:func:`couette_dem.stats.fits.fit_shifted_lognormal`),
        ``gaussian``, ``rigidity`` (:func:`rigidity`) and ``resampling`` (scheme, block in
        samples, resamples).
    """
    arr = stats._as_samples(x)
    logn = stats.fit_shifted_lognormal(arr)
    gauss = stats.fit_gaussian(arr)
    out: dict[str, Any] = {"n_samples": int(arr.size)}
    out.update(
        decide(
            arr,
            logn,
            gauss,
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
        boot = stats.bootstrap_lognormal(arr, int(bootstrap), block=block, seed=seed)
        logn["ci"] = stats.lognormal_intervals(boot, confidence)
        lr = 2.0 * np.maximum(boot["loglik"] - boot["gaussian_loglik"], 0.0) / arr.size
        alpha = 0.5 * (1.0 - confidence)
        out["evidence"]["lr_per_effective_sample_ci"] = [
            float(np.quantile(lr, alpha)),
            float(np.quantile(lr, 1.0 - alpha)),
        ]
    out.update(lognormal=logn, gaussian=gauss)
    out["rigidity"] = rigidity(out)
    return out


def rigidity(result: dict) -> dict:
    """The rigidity f0 of eq. 2 where it exists, else why not.

    f0 exists only where the log-normal is preferred and its interval excludes the Gaussian
    limit (f0 -> -inf): a fit in that limit, or an interval open below, gives ``f0 = None``.
    Returns ``{"f0", "ci", "reason"}`` (N m, the unit of the values; ``reason`` None where f0
    exists).
    """
    logn = result["lognormal"]
    ci = logn.get("ci", {}).get("f0")
    if result["preferred"] != "lognormal":
        reason = f"shape is {result['preferred']}: f0 is defined only for a log-normal"
    elif logn.get("gaussian_limit"):
        reason = "the log-normal fit is the Gaussian limit (f0 -> -inf)"
    elif ci is not None and ci[0] is None:
        reason = "its interval reaches the Gaussian limit (f0 -> -inf)"
    else:
        return {"f0": logn["f0"], "ci": ci, "reason": None}
    return {"f0": None, "ci": None, "reason": reason}


#: the shipped power table (:func:`power_table`, written by scripts/power_table.py)
POWER_TABLE = Path(__file__).with_name("shape_power.json")


def power_table(sigmas: list[float], sizes: list[int], *, reps: int = 500, seed: int = 0) -> dict:
    """:func:`power` over ``sigmas`` x ``sizes`` (effective samples): ``{"sigmas", "sizes",
    "reps", "level", "gaussian_skewness", "lognormal", "gaussian", "undecided"}``, the last
    three as nested lists [sigma][size] of verdict rates."""
    rates = {k: [[0.0] * len(sizes) for _ in sigmas] for k in VERDICTS}
    for i, sigma in enumerate(sigmas):
        for j, n in enumerate(sizes):
            r = power(sigma, n, reps=reps, seed=seed + 1000 * i + j)
            for k in VERDICTS:
                rates[k][i][j] = r[k]
    return {
        "sigmas": list(sigmas),
        "sizes": list(sizes),
        "reps": reps,
        "level": LEVEL,
        "gaussian_skewness": GAUSSIAN_SKEWNESS,
        **rates,
    }


def _crossing(sizes: np.ndarray, rate: np.ndarray, target: float) -> float | None:
    """Smallest size at which ``rate`` reaches ``target`` (log-linear interpolation)."""
    above = np.flatnonzero(rate >= target)
    if not above.size:
        return None
    j = int(above[0])
    if j == 0:
        return float(sizes[0])
    x0, x1, y0, y1 = math.log(sizes[j - 1]), math.log(sizes[j]), rate[j - 1], rate[j]
    return float(math.exp(x0 + (target - y0) * (x1 - x0) / (y1 - y0)))


@lru_cache(maxsize=1)
def _shipped_power_table() -> dict | None:
    """:data:`POWER_TABLE`, read once per process (every shape decision consults it)."""
    return json.loads(POWER_TABLE.read_text()) if POWER_TABLE.exists() else None


def needed_from_table(sigma: float, table: dict | None = None, power_goal: float = POWER) -> dict | None:
    """Effective samples at which the simulated rule decides at ``power_goal`` for a law of
    shape ``sigma``: toward log-normal where that row's log-normal rate reaches the goal,
    else toward Gaussian where its Gaussian rate does (the rows' nearest ``sigma``,
    interpolated in between). None outside the table."""
    if table is None:
        table = _shipped_power_table()
        if table is None:
            return None
    sigmas, sizes = np.asarray(table["sigmas"]), np.asarray(table["sizes"], dtype=float)
    i = int(np.clip(np.searchsorted(sigmas, sigma), 1, sigmas.size - 1))
    w = float(np.clip((sigma - sigmas[i - 1]) / (sigmas[i] - sigmas[i - 1]), 0.0, 1.0))
    for toward in ("lognormal", "gaussian"):
        rows = np.asarray(table[toward])
        rate = (1.0 - w) * rows[i - 1] + w * rows[i]
        n = _crossing(sizes, rate, power_goal)
        if n is not None:
            return {"toward": toward, "effective_samples": n, "source": "simulated power table"}
    return None


#: integrated autocorrelation time of the torque |f_r| of a sheared bed, in spring periods
#: 2 pi sqrt(I / kappa): 0.32 s against a 0.116 s period on the demo's sliding plate
#: (``couette-dem analyze`` of ``bash scripts/demo.sh``, 86 fitted samples, so uncertain by tens
#: of per cent); the planning figure of :func:`decision_time`
TORQUE_CORRELATION_PERIODS = 2.8


def decision_time(spring_period: float, sigma: float = 0.2) -> dict:
    """Simulated seconds a shape decision at 90 % power needs, predicted for a scene before it
    runs: the effective samples of the power table for telling a log-normal of shape
    ``sigma`` from a Gaussian (the larger of the two directions), one every
    :data:`TORQUE_CORRELATION_PERIODS` spring periods (s). Returns ``{"effective_samples",
    "time", "sigma"}``."""
    needs = [needed_from_table(x) for x in (sigma, 0.0)]
    n = max(nd["effective_samples"] for nd in needs if nd is not None)
    return {"effective_samples": n, "time": n * TORQUE_CORRELATION_PERIODS * spring_period, "sigma": sigma}


def power(
    sigma: float,
    n_eff: int,
    *,
    reps: int = 1000,
    seed: int = 0,
    level: float = LEVEL,
    gaussian_skewness: float = GAUSSIAN_SKEWNESS,
    chunk: int = 200,
) -> dict:
    """Simulated verdict rates of the rule on ``n_eff`` independent values of a log-normal of
    shape ``sigma`` (0: a Gaussian).

    Returns ``{"lognormal", "gaussian", "undecided"}`` -> fraction of ``reps`` draws, and
    ``correct`` (the Gaussian verdict for sigma = 0, the log-normal one otherwise).
    """
    rng = np.random.default_rng(seed)
    counts = np.zeros(3)
    done = 0
    while done < reps:
        m = min(chunk, reps - done)
        z = rng.standard_normal((m, int(n_eff)))
        x = z if sigma == 0 else np.exp(sigma * z)
        ll = stats._fit_rows(x)["loglik"]
        lr = (ll - stats._gaussian_loglik(x.std(axis=1), x.shape[1])) / x.shape[1]
        v, _, _ = _verdicts(lr, _sample_skewness(x), float(n_eff), level, gaussian_skewness)
        counts += np.bincount(v, minlength=3)
        done += m
    rates = dict(zip(VERDICTS, (counts / reps).tolist()))
    rates["correct"] = rates["gaussian" if sigma == 0 else "lognormal"]
    return rates
