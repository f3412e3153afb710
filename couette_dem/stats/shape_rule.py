"""The shape rule, vectorised over samples, and its simulated power.

The rule (:mod:`couette_dem.stats.shape` applies it to one sample; its docstring says why each
part is as it is) sorts a sample of ``n_eff`` effective values into one of :data:`VERDICTS`
from three numbers: the likelihood ratio per sample of the shifted log-normal of eq. 2 (f > f0,
skewed right) against a Gaussian, the same ratio of the reflected log-normal (f_max - f
log-normal, f < f_max, skewed left), and the sample skewness g1.

* ``lognormal`` when ``D+ = 2 (ll_lognormal - ll_gaussian) n_eff / n`` exceeds the ``1 - 2
  level`` quantile of chi-square(1) (5.41 at ``level = 0.01``), ``reflected_lognormal`` when
  ``D-`` of the reflected law does; the larger wins if both do. The Gaussian is the sigma -> 0
  boundary of both, where each D is 0 for the half of the Gaussian samples skewed the other way
  and chi-square(1) for the rest: a Gaussian is called log-normal with probability ``level``,
  and reflected log-normal with probability ``level`` (measured: tests/test_shape.py).
* ``gaussian`` when ``|g1| + z_(1 - level) se(n_eff) < gaussian_skewness`` (an equivalence test
  excluding every law of skewness ``|gamma| >= 0.5``), unless a skewed law is called.
* ``undecided`` otherwise.

Power
-----
:func:`power` simulates the rule on independent samples of a log-normal of shape ``sigma``
(``sigma > 0``), of its reflection (``sigma < 0``: ``-exp(|sigma| z)``) or of a Gaussian
(``sigma = 0``); :func:`power_table` tabulates it over shapes and effective sizes, shipped as
:data:`POWER_TABLE` (written by ``scripts/power_table.py``), which
:func:`needed_from_table` reads to say how many effective samples a decision at 90 % power needs.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy import special
from scipy import stats as sps

from couette_dem.stats import fits, lognormal_rows

#: probability that the rule calls a Gaussian log-normal (and, separately, reflected log-normal),
#: that it calls a law of skewness ``GAUSSIAN_SKEWNESS`` Gaussian, and that the sign test calls a
#: Gaussian's skewness positive (and, separately, negative)
LEVEL = 0.01
#: skewness below which a law counts as Gaussian (a log-normal of sigma < 0.165)
GAUSSIAN_SKEWNESS = 0.5
#: power at which :func:`needed_effective_samples` sizes a decision
POWER = 0.9
VERDICTS = ("lognormal", "reflected_lognormal", "gaussian", "undecided")
#: the skewed verdict of each sign of the skewness
SKEWED = {1: "lognormal", -1: "reflected_lognormal"}
SIGNS = ("positive", "negative", "undecided")


def skewness_se(n_eff: np.ndarray | float) -> np.ndarray:
    """Standard error of the sample skewness of ``n_eff`` independent Gaussian values."""
    m = np.maximum(np.asarray(n_eff, dtype=float), 3.0 + 1e-9)
    return np.sqrt(6.0 * m * (m - 1.0) / ((m - 2.0) * (m + 1.0) * (m + 3.0)))


def threshold(level: float) -> float:
    """Critical D: ``P(D > c) = level`` for the half chi-square(1) mixture."""
    return float(sps.chi2.isf(2.0 * level, 1))


def verdicts(
    lr_right: np.ndarray,
    lr_left: np.ndarray,
    skewness: np.ndarray,
    n_eff: np.ndarray | float,
    level: float,
    gaussian_skewness: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rule, vectorised: (verdict index into :data:`VERDICTS`, D+, D-, the skewness' bound).

    ``lr_right`` and ``lr_left`` are the log-likelihood ratios per sample of the log-normal and
    of the reflected log-normal against the Gaussian; ``n_eff`` the effective sample size.
    """
    d_right = 2.0 * np.maximum(lr_right, 0.0) * n_eff
    d_left = 2.0 * np.maximum(lr_left, 0.0) * n_eff
    bound = np.abs(skewness) + special.ndtri(1.0 - level) * skewness_se(n_eff)
    c = threshold(level)
    right = (d_right > c) & (d_right >= d_left)
    left = (d_left > c) & ~right
    gaussian = bound < gaussian_skewness
    verdict = np.where(right, 0, np.where(left, 1, np.where(gaussian, 2, 3)))
    return verdict, d_right, d_left, bound


def sample_skewness(x: np.ndarray) -> np.ndarray:
    """Plain moment skewness g1 of each row of ``x`` (rows are samples)."""
    dev = x - x.mean(axis=-1, keepdims=True)
    m2 = np.mean(dev**2, axis=-1)
    return np.mean(dev**3, axis=-1) / np.where(m2 > 0, m2, np.inf) ** 1.5


def rule_statistics(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lr_right, lr_left, g1) of each row of ``x``: the log-likelihood ratios per sample of the
    log-normal and of the reflected log-normal against the Gaussian, and the skewness."""
    gauss = fits._gaussian_loglik(x.std(axis=1), x.shape[1])
    right = (lognormal_rows.fit_rows(x)["loglik"] - gauss) / x.shape[1]
    left = (lognormal_rows.fit_rows(-x)["loglik"] - gauss) / x.shape[1]
    return right, left, sample_skewness(x)


def needed_effective_samples(
    lr_right: float,
    lr_left: float,
    skewness: float,
    *,
    level: float = LEVEL,
    gaussian_skewness: float = GAUSSIAN_SKEWNESS,
    power: float = POWER,
) -> dict:
    """Effective samples for a decision at ``power``, if the law is what the data suggest.

    Toward the skewed law of the skewness' sign (``lognormal`` for a positive skewness,
    ``reflected_lognormal`` for a negative one) when ``|skewness| >= gaussian_skewness / 2`` and
    that law's likelihood ratio ``lr`` is positive: ``D`` is about noncentral chi-square(1) of
    noncentrality ``2 n_eff lr``, so ``n_eff = (z_(1 - level) + z_power)^2 / (2 lr)``. Toward
    Gaussian otherwise: ``|g1| + z se < gaussian_skewness`` with probability ``power`` when
    ``se = (gaussian_skewness - |skewness|) / (z_(1 - level) + z_power)``, i.e.
    ``n_eff = 6 (z_(1 - level) + z_power)^2 / (gaussian_skewness - |skewness|)^2``. A planning
    figure: the skewness and the ratio it starts from are estimates.
    """
    zsum = special.ndtri(1.0 - level) + special.ndtri(power)
    g = float(skewness)
    lr = lr_right if g >= 0 else lr_left
    if abs(g) >= 0.5 * gaussian_skewness and lr > 0:
        toward = SKEWED[1 if g >= 0 else -1]
        return {"toward": toward, "effective_samples": float(zsum**2 / (2.0 * lr))}
    gap = max(gaussian_skewness - abs(g), 0.05 * gaussian_skewness)
    return {"toward": "gaussian", "effective_samples": float(6.0 * zsum**2 / gap**2)}


# ---------------------------------------------------------------- power
def _draw(sigma: float, shape: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """Samples of a log-normal of shape ``sigma`` (reflected for ``sigma < 0``, Gaussian at 0)."""
    z = rng.standard_normal(shape)
    if sigma == 0:
        return z
    return np.exp(sigma * z) if sigma > 0 else -np.exp(-sigma * z)


def correct_verdict(sigma: float) -> str:
    """The verdict the rule should give a law of signed shape ``sigma``."""
    return "gaussian" if sigma == 0 else SKEWED[1 if sigma > 0 else -1]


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
    shape ``sigma`` (``sigma < 0``: reflected, f_max - f log-normal of shape ``|sigma|``; 0: a
    Gaussian).

    Returns each of :data:`VERDICTS` -> fraction of ``reps`` draws, and ``correct`` (the
    rate of :func:`correct_verdict`).
    """
    rng = np.random.default_rng(seed)
    counts = np.zeros(len(VERDICTS))
    done = 0
    while done < reps:
        m = min(chunk, reps - done)
        right, left, g1 = rule_statistics(_draw(sigma, (m, int(n_eff)), rng))
        v = verdicts(right, left, g1, float(n_eff), level, gaussian_skewness)[0]
        counts += np.bincount(v, minlength=len(VERDICTS))
        done += m
    rates = dict(zip(VERDICTS, (counts / reps).tolist()))
    rates["correct"] = rates[correct_verdict(sigma)]
    return rates


#: the shipped power table (:func:`power_table`, written by scripts/power_table.py)
POWER_TABLE = Path(__file__).with_name("shape_power.json")
#: the shipped table's signed shapes sigma (dimensionless: a log-normal's, its reflection's
#: below 0, a Gaussian at 0) and effective sample sizes
_POSITIVE = [0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.7, 1.0]
POWER_SIGMAS = [-s for s in reversed(_POSITIVE)] + [0.0] + _POSITIVE
POWER_SIZES = [10, 20, 30, 50, 100, 200, 300, 500, 1000, 2000, 3000]


def power_table(sigmas: list[float], sizes: list[int], *, reps: int = 500, seed: int = 0) -> dict:
    """:func:`power` over signed ``sigmas`` x ``sizes`` (effective samples): ``{"sigmas",
    "sizes", "reps", "level", "gaussian_skewness"}`` and each of :data:`VERDICTS` as nested
    lists [sigma][size] of verdict rates."""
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
    signed shape ``sigma`` (negative: the reflected log-normal): toward its skewed verdict where
    that row's rate of it reaches the goal, else toward Gaussian where its Gaussian rate does
    (the rows' nearest ``sigma``, interpolated in between). None outside the table."""
    if table is None:
        table = _shipped_power_table()
        if table is None:
            return None
    sigmas, sizes = np.asarray(table["sigmas"]), np.asarray(table["sizes"], dtype=float)
    if not sigmas[0] <= sigma <= sigmas[-1]:
        return None
    i = int(np.clip(np.searchsorted(sigmas, sigma), 1, sigmas.size - 1))
    w = float(np.clip((sigma - sigmas[i - 1]) / (sigmas[i] - sigmas[i - 1]), 0.0, 1.0))
    skewed = SKEWED[1 if sigma >= 0 else -1]
    for toward in (skewed, "gaussian"):
        if toward not in table:
            continue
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
