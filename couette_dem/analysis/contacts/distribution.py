"""Distributions of the contact forces over a run's snapshots: the normalised forces
``x = f/<f>`` (each over its snapshot's mean), their density on logarithmic bins, the tail's
exponential rate with an interval that resamples whole snapshots, the stretched-exponential
fit of the tail, and the comparison of the tail with the random fiber bundle's loads. The
conventions (the sign of the normal force, the normalisation) are stated in
:mod:`couette_dem.analysis.contacts.pairs`. Forces in N; normalised forces and rates are
dimensionless.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as sps

from couette_dem.common.errors import InputDataError
from couette_dem.stats.timeseries import block_indices, block_length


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
    (:func:`couette_dem.stats.timeseries.block_indices`), the block twice the integrated
    autocorrelation time of the snapshots' mean excess in snapshot order
    (:func:`couette_dem.stats.timeseries.block_length`; 1, the i.i.d. bootstrap of snapshots, for an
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
