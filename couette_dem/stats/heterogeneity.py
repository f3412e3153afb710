"""Do estimates that should agree differ by more than their own errors allow? Between-unit variance.

Given ``k`` estimates ``y_i`` of one quantity, each with its standard error ``s_i`` (the
statistic of one sweep point, each point on a prepared bed of its own, its error from the
point's own resampling), the random-effects model reads ``y_i = mu + b_i + e_i`` with
``b_i ~ N(0, tau^2)`` the unit's own offset (here: the bed's) and ``e_i ~ N(0, s_i^2)``.
:func:`heterogeneity` gives

* **Cochran's Q**, ``sum w_i (y_i - ybar_w)^2`` with ``w_i = 1 / s_i^2``, and its p-value from
  chi^2 with ``k - 1`` degrees of freedom: small when the estimates scatter more than their
  errors say (Cochran 1954);
* **tau^2**, the DerSimonian-Laird moment estimate ``max(0, (Q - (k - 1)) / (S1 - S2 / S1))``
  (``S1 = sum w_i``, ``S2 = sum w_i^2``; DerSimonian & Laird 1986), and its **Q-profile
  interval**: the tau^2 at which the generalised ``Q(tau^2) = sum (y_i - ybar(tau^2))^2 /
  (s_i^2 + tau^2)`` meets the chi^2_{k-1} quantiles of the level (Viechtbauer 2007). ``Q(tau^2)``
  falls with tau^2, so each bound is one root (scipy's ``brentq``), and a bound is 0 where
  ``Q(0)`` is already below its quantile (both are when the estimates agree more closely than
  their errors predict: :attr:`Heterogeneity.closer_than_errors`);
* **I^2**, ``max(0, (Q - (k - 1)) / Q)``: the share of the scatter that is between units.

The errors are taken as known (as every method of this family does): from a few replicas, each
``s_i`` is itself uncertain, which makes Q's test somewhat liberal. Measured in
``tests/stats/test_heterogeneity.py``: the interval's coverage of a known tau^2 and the false
alarms of Q's test on estimates with none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize, stats

from couette_dem.common.errors import CouetteError


@dataclass(frozen=True)
class Heterogeneity:
    """How far ``k`` estimates of one quantity scatter beyond their own errors.

    Attributes
    ----------
    k : int
        Estimates compared.
    q, p_value : float
        Cochran's Q (-) and its chi^2_{k-1} upper-tail p-value: the chance of a Q this large
        if the estimates differed by their errors alone.
    tau2, tau2_low, tau2_high : float
        The between-unit variance, DerSimonian-Laird, and its Q-profile interval at ``level``
        (the estimates' unit squared).
    i2 : float
        The share of Q beyond its degrees of freedom (-, 0 to 1).
    mean, mean_low, mean_high : float
        The random-effects mean, weights ``1 / (s_i^2 + tau2)``, with its Wald interval (the
        estimates' unit).
    level : float
        Two-sided level of the intervals.
    closer_than_errors : bool
        Q lies below the lower chi^2_{k-1} quantile of the level: the estimates agree more
        closely than their errors predict, and the Q-profile interval of tau^2 is {0} (the
        errors may be overstated); a bound of 0 then says little.
    """

    k: int
    q: float
    p_value: float
    tau2: float
    tau2_low: float
    tau2_high: float
    i2: float
    mean: float
    mean_low: float
    mean_high: float
    level: float
    closer_than_errors: bool

    @property
    def tau(self) -> float:
        """sqrt(tau2): the between-unit standard deviation (the estimates' unit)."""
        return math.sqrt(self.tau2)

    @property
    def tau_high(self) -> float:
        """sqrt(tau2_high): its upper bound at ``level``."""
        return math.sqrt(self.tau2_high)


def generalised_q(y: np.ndarray, s: np.ndarray, tau2: float) -> float:
    """``sum (y_i - ybar)^2 / (s_i^2 + tau2)``, ``ybar`` weighted by the same weights (-)."""
    w = 1.0 / (s**2 + tau2)
    mean = float(np.sum(w * y) / np.sum(w))
    return float(np.sum(w * (y - mean) ** 2))


def _root(y: np.ndarray, s: np.ndarray, target: float) -> float:
    """The tau^2 >= 0 at which the generalised Q equals ``target`` (0 if Q(0) is below it)."""
    if generalised_q(y, s, 0.0) <= target:
        return 0.0
    high = max(float(np.var(y, ddof=1)), float(np.max(s**2)), 1e-12)
    while generalised_q(y, s, high) > target:
        high *= 4.0
    return float(optimize.brentq(lambda t: generalised_q(y, s, t) - target, 0.0, high, xtol=1e-12 * high))


def heterogeneity(values: ArrayLike, standard_errors: ArrayLike, *, level: float = 0.95) -> Heterogeneity:
    """Cochran's Q, tau^2 with its Q-profile interval, I^2 and the random-effects mean.

    Parameters
    ----------
    values : array_like
        The ``k >= 2`` estimates (any unit).
    standard_errors : array_like
        Their standard errors (same unit, each > 0 and finite).
    level : float
        Two-sided level of the intervals (0 < level < 1).

    Returns
    -------
    Heterogeneity
    """
    y = np.asarray(values, dtype=float)
    s = np.asarray(standard_errors, dtype=float)
    if y.ndim != 1 or y.shape != s.shape or y.size < 2:
        raise CouetteError(f"heterogeneity needs two or more estimates with one error each (got {y.size}, {s.size})")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(s)) and np.all(s > 0)):
        raise CouetteError(f"heterogeneity needs finite estimates and errors > 0 (errors {s.tolist()})")
    if not 0.0 < level < 1.0:
        raise CouetteError(f"heterogeneity's level must lie in (0, 1), not {level}")
    k, df = int(y.size), int(y.size) - 1
    w = 1.0 / s**2
    q = generalised_q(y, s, 0.0)
    s1, s2 = float(np.sum(w)), float(np.sum(w**2))
    tau2 = max(0.0, (q - df) / (s1 - s2 / s1))
    alpha = 1.0 - level
    tau2_low = _root(y, s, float(stats.chi2.ppf(1.0 - alpha / 2.0, df)))
    tau2_high = _root(y, s, float(stats.chi2.ppf(alpha / 2.0, df)))
    wr = 1.0 / (s**2 + tau2)
    mean = float(np.sum(wr * y) / np.sum(wr))
    half = float(stats.norm.ppf(1.0 - alpha / 2.0)) / math.sqrt(float(np.sum(wr)))
    return Heterogeneity(
        k=k,
        q=q,
        p_value=float(stats.chi2.sf(q, df)),
        tau2=tau2,
        tau2_low=tau2_low,
        tau2_high=tau2_high,
        i2=max(0.0, (q - df) / q) if q > 0 else 0.0,
        mean=mean,
        mean_low=mean - half,
        mean_high=mean + half,
        level=level,
        closer_than_errors=q < float(stats.chi2.ppf(alpha / 2.0, df)),
    )
