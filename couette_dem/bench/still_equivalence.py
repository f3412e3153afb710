"""Frozen against unfrozen, paired: is a still base (``cell.frozen_below``) equivalent to
integrating the whole bed, for the statistics of the fluctuations?

The still base is made when measuring from the prepared bed, so the frozen and the unfrozen
runs of one seed start from one bed: a *paired* design. For each seed ``s`` and statistic ``x``
the paired difference is ``d_s = x_frozen / x_unfrozen - 1`` for a relative statistic (the
torque's mean and std, the std of the static torques f_s) and ``d_s = x_frozen - x_unfrozen``
for an absolute one (the torque's skewness); the bed-to-bed spread cancels in it, what is left
is the still base's effect and the run's own noise (the two runs part ways as soon as they start).

Over the seeds, :func:`paired_test` gives the mean difference with its Student-t interval, and
the two one-sided tests (TOST, Schuirmann 1987) against a stated margin ``+-m``: the difference
is *equivalent* when both one-sided tests reject at ``alpha`` (the ``1 - 2 alpha`` interval
lies inside ``(-m, m)``); *different* when, not shown equivalent, the ``1 - alpha`` interval
excludes 0 (a real effect, not shown to be within the margin); *undecided* otherwise (the
interval holds 0 and reaches past the margin: more seeds are needed, and ``seeds_needed`` says
how many the observed mean and spread ask for). :func:`seed_noise` is the unfrozen seeds' own
spread with its chi-square interval: the honest noise, from n seeds.

Everything here is a pure function of the runs' statistics (:func:`equivalence`); the runs
themselves are :func:`couette_dem.bench.still_pairs.still_equivalence`'s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats as sps

from couette_dem.common.errors import ConfigError

#: The statistics compared and whether their paired difference is relative (ratio - 1) or absolute.
STATISTICS = {"std": True, "skewness": False, "fs_std": True, "mean": True}

#: The default margins of equivalence: +-10 % for the relative statistics, +-0.25 for the skewness.
MARGINS = {"std": 0.10, "skewness": 0.25, "fs_std": 0.10, "mean": 0.10}

#: What the statistics are, for tables.
LABELS = {
    "std": "torque std",
    "skewness": "torque skewness",
    "fs_std": "f_s std",
    "mean": "mean torque",
}

#: The largest number of seeds :func:`seeds_needed` looks at.
MAX_SEEDS = 100_000


@dataclass(frozen=True)
class PairedTest:
    """One statistic's paired comparison, frozen against unfrozen, over the seeds.

    Attributes
    ----------
    statistic : str
        Its name (:data:`STATISTICS`).
    relative : bool
        True: the differences are ratios - 1 (dimensionless); False: differences in the
        statistic's own unit (the skewness: dimensionless).
    margin : float
        The margin of equivalence, +-margin, in the differences' unit.
    alpha : float
        The level of each test, dimensionless.
    seeds : tuple of int
        The seeds of the pairs (those where both runs define the statistic).
    differences : tuple of float
        The paired differences, one per seed, in the differences' unit.
    n : int
        Number of pairs.
    mean : float or None
        Their mean, in the differences' unit (None without pairs).
    sd : float or None
        Their standard deviation (ddof 1), in the differences' unit (None below 2 pairs).
    interval : tuple of float or None
        The two-sided ``1 - alpha`` Student-t interval of the mean difference, its unit.
    tost_interval : tuple of float or None
        The ``1 - 2 alpha`` interval (the one TOST holds against the margin), its unit.
    p_difference : float or None
        Two-sided p-value of no difference, dimensionless.
    p_equivalence : float or None
        TOST p-value (the larger of the two one-sided ones), dimensionless.
    verdict : str
        ``equivalent``, ``different`` or ``undecided`` (see the module's docstring).
    beyond_margin : bool
        The ``1 - alpha`` interval lies wholly past the margin on one side: an effect larger
        than the margin is shown.
    seeds_needed : int or None
        Pairs for the ``1 - 2 alpha`` interval to fit inside the margin at the observed mean and
        spread; None where the observed mean is at or past the margin (no number will do) or the
        spread is unknown.
    seeds_needed_at_zero : int or None
        The same for a true difference of 0 at the observed spread.
    """

    statistic: str
    relative: bool
    margin: float
    alpha: float
    seeds: tuple[int, ...]
    differences: tuple[float, ...]
    n: int
    mean: float | None
    sd: float | None
    interval: tuple[float, float] | None
    tost_interval: tuple[float, float] | None
    p_difference: float | None
    p_equivalence: float | None
    verdict: str
    beyond_margin: bool
    seeds_needed: int | None
    seeds_needed_at_zero: int | None


@dataclass(frozen=True)
class SeedNoise:
    """The unfrozen runs' spread of one statistic over the seeds (beds): the noise a single
    unpaired comparison carries.

    Attributes
    ----------
    statistic : str
        Its name (:data:`STATISTICS`).
    n : int
        Seeds that define it.
    mean : float or None
        Their mean, in the statistic's unit (N m for the torque's mean and std and for f_s's
        std; dimensionless for the skewness).
    mean_interval : tuple of float or None
        Its two-sided ``1 - alpha`` Student-t interval, the statistic's unit.
    sd : float or None
        The seeds' standard deviation (ddof 1), the statistic's unit (None below 2 seeds).
    sd_interval : tuple of float or None
        Its two-sided ``1 - alpha`` chi-square interval, the statistic's unit.
    noise : float or None
        The noise as the paired differences count it: ``sd / |mean|`` for a relative statistic
        (dimensionless), ``sd`` for an absolute one.
    noise_interval : tuple of float or None
        ``sd_interval`` in the same terms.
    """

    statistic: str
    n: int
    mean: float | None
    mean_interval: tuple[float, float] | None
    sd: float | None
    sd_interval: tuple[float, float] | None
    noise: float | None
    noise_interval: tuple[float, float] | None


def check_options(margins: Mapping[str, float], alpha: float) -> None:
    """Refuse a margin that is not a positive number or names no statistic, and an ``alpha``
    outside (0, 0.5) (:class:`ConfigError` naming the field, the value and what is allowed)."""
    for name, m in margins.items():
        if name not in STATISTICS:
            raise ConfigError("margin", name, "must name one of " + ", ".join(STATISTICS))
        if not (isinstance(m, (int, float)) and math.isfinite(m) and m > 0):
            raise ConfigError(f"margin of {name}", m, "must be a positive number")
    if not (isinstance(alpha, float) and 0.0 < alpha < 0.5):
        raise ConfigError("alpha", alpha, "must be a number in (0, 0.5)")


def paired_difference(frozen: float | None, unfrozen: float | None, relative: bool) -> float | None:
    """One seed's difference: ``frozen / unfrozen - 1`` if ``relative`` (dimensionless), else
    ``frozen - unfrozen`` (the statistic's unit); None where either is undefined, or the
    unfrozen value is 0 for a relative one."""
    if frozen is None or unfrozen is None or not (math.isfinite(frozen) and math.isfinite(unfrozen)):
        return None
    if relative:
        return None if unfrozen == 0 else frozen / unfrozen - 1.0
    return frozen - unfrozen


def _t_interval(mean: float, sd: float, n: int, confidence: float) -> tuple[float, float]:
    half = float(sps.t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
    return (mean - half, mean + half)


def seeds_needed(mean: float, sd: float, margin: float, alpha: float) -> int | None:
    """The fewest pairs n >= 2 whose ``1 - 2 alpha`` interval, at mean difference ``mean`` and
    spread ``sd`` (both in the differences' unit), fits inside ``(-margin, margin)``: the n with
    ``|mean| + t(1 - alpha, n - 1) sd / sqrt(n) < margin``. None where ``|mean| >= margin``, or
    no n up to :data:`MAX_SEEDS` does."""
    room = margin - abs(mean)
    if room <= 0:
        return None
    if sd == 0:
        return 2
    n = np.arange(2, MAX_SEEDS + 1)
    fits = sps.t.ppf(1.0 - alpha, n - 1) * sd / np.sqrt(n) < room
    return int(n[np.argmax(fits)]) if fits.any() else None


def paired_test(
    statistic: str,
    differences: Sequence[float],
    margin: float,
    *,
    relative: bool = True,
    alpha: float = 0.05,
    seeds: Sequence[int] | None = None,
) -> PairedTest:
    """The mean of the paired ``differences`` (one per seed, in the unit of ``margin``), its
    Student-t interval, the TOST against ``+-margin`` at ``alpha``, the verdict and the seeds
    needed (see the module's docstring and :class:`PairedTest`)."""
    d = np.asarray([float(x) for x in differences], dtype=float)
    n = int(d.size)
    mean = float(d.mean()) if n else None
    sd = float(d.std(ddof=1)) if n >= 2 else None
    interval = tost = p_diff = p_eq = None
    verdict = "undecided"
    if mean is not None and sd is not None:
        interval = _t_interval(mean, sd, n, 1.0 - alpha)
        tost = _t_interval(mean, sd, n, 1.0 - 2.0 * alpha)
        if sd == 0:  # every pair alike: the intervals are the point, the tests certain either way
            p_diff = 0.0 if mean != 0 else 1.0
            p_eq = 0.0 if abs(mean) < margin else 1.0
        else:
            p_diff = float(sps.ttest_1samp(d, 0.0).pvalue)
            p_low = float(sps.ttest_1samp(d, -margin, alternative="greater").pvalue)
            p_high = float(sps.ttest_1samp(d, margin, alternative="less").pvalue)
            p_eq = max(p_low, p_high)
        verdict = "equivalent" if p_eq < alpha else ("different" if p_diff < alpha else "undecided")
    return PairedTest(
        statistic=statistic,
        relative=relative,
        margin=margin,
        alpha=alpha,
        seeds=tuple(seeds) if seeds is not None else tuple(range(1, n + 1)),
        differences=tuple(float(x) for x in d),
        n=n,
        mean=mean,
        sd=sd,
        interval=interval,
        tost_interval=tost,
        p_difference=p_diff,
        p_equivalence=p_eq,
        verdict=verdict,
        beyond_margin=bool(interval is not None and (interval[0] > margin or interval[1] < -margin)),
        seeds_needed=None if mean is None or sd is None else seeds_needed(mean, sd, margin, alpha),
        seeds_needed_at_zero=None if sd is None else seeds_needed(0.0, sd, margin, alpha),
    )


def seed_noise(statistic: str, values: Sequence[float | None], *, relative: bool, alpha: float = 0.05) -> SeedNoise:
    """The spread of one statistic's ``values`` over the unfrozen seeds (None: undefined in
    that run, left out), with the ``1 - alpha`` intervals of its mean (Student t) and of its
    standard deviation (chi-square with n - 1 degrees of freedom); see :class:`SeedNoise`."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    n = int(x.size)
    if n < 2:
        mean = float(x[0]) if n else None
        return SeedNoise(statistic, n, mean, None, None, None, None, None)
    mean, sd = float(x.mean()), float(x.std(ddof=1))
    chi_low, chi_high = sps.chi2.ppf([1.0 - alpha / 2, alpha / 2], n - 1)
    sd_iv = (sd * math.sqrt((n - 1) / chi_low), sd * math.sqrt((n - 1) / chi_high))
    scale = abs(mean) if relative and mean != 0 else 1.0
    return SeedNoise(
        statistic,
        n,
        mean,
        _t_interval(mean, sd, n, 1.0 - alpha),
        sd,
        sd_iv,
        sd / scale,
        (sd_iv[0] / scale, sd_iv[1] / scale),
    )


def equivalence(
    unfrozen: Mapping[int, Mapping[str, float | None]],
    frozen: Mapping[float, Mapping[int, Mapping[str, float | None]]],
    *,
    margins: Mapping[str, float] | None = None,
    alpha: float = 0.05,
    paired_unfrozen: Mapping[float, Mapping[int, Mapping[str, float | None]]] | None = None,
) -> dict:
    """The equivalence table of a still base at each depth.

    Parameters
    ----------
    unfrozen : mapping
        Seed -> the unfrozen run's statistics (:data:`STATISTICS`' names: ``mean`` and ``std``
        of the torque in N m, its ``skewness`` dimensionless, ``fs_std`` the static torques'
        std in N m; None where a run does not define one).
    frozen : mapping
        Moving depth (grain diameters) -> seed -> the frozen run's statistics, same keys.
    margins : mapping, optional
        Statistic -> margin (differences' unit), over :data:`MARGINS`.
    alpha : float
        Level of each test, dimensionless (default 0.05: 90 % TOST intervals, 95 % difference intervals).
    paired_unfrozen : mapping, optional
        Moving depth -> seed -> the unfrozen run's statistics over the window of its pair at that
        depth (where the two runs of a pair are analysed after one transient); default
        ``unfrozen`` at every depth. The seeds' noise is ``unfrozen``'s in any case.

    Returns
    -------
    dict
        ``margins``, ``alpha``, ``noise`` (statistic -> :class:`SeedNoise` as a dict) and
        ``depths``: per depth {``moving`` (d), ``tests`` (statistic -> :class:`PairedTest` as a
        dict)}, in the order of ``frozen``.
    """
    margins = {**MARGINS, **(margins or {})}
    check_options(margins, alpha)
    noise = {
        name: asdict(seed_noise(name, [run.get(name) for run in unfrozen.values()], relative=rel, alpha=alpha))
        for name, rel in STATISTICS.items()
    }
    depths = []
    for moving, runs in frozen.items():
        base = (paired_unfrozen or {}).get(moving, unfrozen)
        tests = {}
        for name, rel in STATISTICS.items():
            pairs = [
                (seed, diff)
                for seed in sorted(runs)
                if seed in base
                and (diff := paired_difference(runs[seed].get(name), base[seed].get(name), rel)) is not None
            ]
            tests[name] = asdict(
                paired_test(
                    name,
                    [d for _, d in pairs],
                    margins[name],
                    relative=rel,
                    alpha=alpha,
                    seeds=[s for s, _ in pairs],
                )
            )
        depths.append({"moving": moving, "tests": tests})
    return {"margins": margins, "alpha": alpha, "noise": noise, "depths": depths}


def verdicts(table: Mapping) -> dict:
    """Per depth (``moving``, d, as a string), the statistics' verdicts of an
    :func:`equivalence` table, and whether every statistic is equivalent there (``all``)."""
    out = {}
    for depth in table["depths"]:
        v = {name: test["verdict"] for name, test in depth["tests"].items()}
        out[f"{depth['moving']:g}"] = {**v, "all": all(x == "equivalent" for x in v.values())}
    return out
