"""Do a point's replicas scatter as their intervals say? The skewness intervals checked on the data.

A pooled point's interval of the skewness of |f_r| comes from each replica's moving-block
bootstrap (:mod:`couette_dem.studies.pooling`). The same bootstrap on one replica alone gives
that replica's skewness a standard error; the replicas of one point are independent draws of the
same thing (a trunk and its branches, cut by their decorrelation skip as the pooled row is), so
their variance should match the mean of those errors squared: ``Q = (k - 1) var(y) /
mean(s^2)`` is chi^2 with ``k - 1`` degrees of freedom when the errors are right. (Cochran's Q,
weighted by ``1 / s_i^2``, is not used: a replica's bootstrap error grows with its own
skewness, and weights that follow the estimate inflate Q even for honest errors.) Over many
points the Qs add up, and their sum over its degrees of freedom is the factor by which the
bootstrap's variance falls short (the **inflation**, 1 when honest), with the interval
``[Q / chi^2_{df, 0.975}, Q / chi^2_{df, 0.025}]``.

Why it is not 1: the bootstrap variance of a sample skewness converges slowly for a skewed law,
as it rests on the sample's sixth moment. On i.i.d. gamma(2) samples the plain bootstrap's
variance falls short by 1.6x at n = 100, 1.3x at 400 and 1.05x at 2000
(``tests/studies/test_replica_scatter.py`` measures it).

:func:`point_scatter` does one point from its run folders, :func:`calibration` a set of sweep
folders (every point with two or more replicas of at least :data:`MIN_SAMPLES` samples each).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from couette_dem.common import files, jsonio
from couette_dem.stats import fits, timeseries
from couette_dem.studies import pooling

#: a replica with fewer thinned samples of |f_r| is left out (its skewness is hardly defined)
MIN_SAMPLES = 10


def replica_skewness(rep: dict, bootstrap: int = 300, seed: int = 0) -> tuple[float, float] | None:
    """A :func:`~couette_dem.studies.pooling.replica`'s skewness of |f_r| and its standard error
    from its own moving-block bootstrap (blocks of ``2 tau``, as pooling resamples it); None below
    :data:`MIN_SAMPLES` samples or without a spread."""
    x = np.asarray(rep["torque"], dtype=float)
    if x.size < MIN_SAMPLES:
        return None
    block = timeseries.block_length(x, rep["tau"])
    boot = timeseries.block_bootstrap_moments([x], bootstrap, [block], np.random.default_rng(seed))["skewness"]
    se = float(np.nanstd(boot, ddof=1))
    value = fits.describe(x)["skewness"]
    if not (np.isfinite(se) and se > 0 and value is not None and np.isfinite(value)):
        return None
    return float(value), se


def point_scatter(reps: list[dict], *, bootstrap: int = 300, seed: int = 0, skip: float | str = "auto") -> dict | None:
    """One point's replicas against their own errors.

    Parameters
    ----------
    reps : list of dict
        Its finished replicas (:func:`couette_dem.studies.pooling.replica`), branches cut by their
        ``skip`` (s, or "auto": measured, as the sweep does).
    bootstrap, seed : int
        Resamples and seed of each replica's bootstrap.

    Returns
    -------
    dict or None
        ``k``; ``sd``, the replicas' standard deviation of their skewness (-); ``rms_se``, the
        root mean square of their bootstrap errors (-); ``q = (k - 1) sd^2 / rms_se^2``, chi^2 with
        ``k - 1`` degrees of freedom when the errors are right, and its ``p_value``; None with
        fewer than two usable replicas.
    """
    measured = [
        m for m in (replica_skewness(r, bootstrap, seed) for r in pooling.cut_at_skip(reps, skip)[0]) if m is not None
    ]
    if len(measured) < 2:
        return None
    y, s = (np.array(v) for v in zip(*measured))
    k, sd, mean_var = len(y), float(np.std(y, ddof=1)), float(np.mean(s**2))
    q = (k - 1) * sd**2 / mean_var
    return {
        "k": k,
        "q": q,
        "p_value": float(stats.chi2.sf(q, k - 1)),
        "sd": sd,
        "rms_se": float(np.sqrt(mean_var)),
    }


def _skip(folder: Path) -> float | str:
    spec = jsonio.read_json(folder / files.SWEEP_SPEC) if (folder / files.SWEEP_SPEC).is_file() else {}
    return (spec.get("branch") or {}).get("skip", "auto")


def calibration(
    folders: list[str | Path], *, bootstrap: int = 300, seed: int = 0, level: float = 0.95
) -> dict[str, Any]:
    """Every point of the sweep folders with two or more replicas, and their Qs summed.

    Returns
    -------
    dict
        ``points`` (each :func:`point_scatter`'s dict with ``study`` and ``point``), ``left_out``
        (points that could not be read, with why), and ``q``, ``df``, ``p_value`` (of the sum
        against chi^2_df), ``inflation`` (Q / df: the replicas' variance over their bootstrap's,
        -) with ``inflation_low``/``inflation_high`` at ``level``.
    """
    points, left_out = [], []
    for folder in map(Path, folders):
        skip = _skip(folder)
        for point in sorted(p for p in folder.iterdir() if p.is_dir()):
            found = pooling.finished_replicas(point)
            if len(found) < 2:
                continue
            try:
                scatter = point_scatter(
                    [pooling.replica(p) for _, p in found], bootstrap=bootstrap, seed=seed, skip=skip
                )
            except pooling.UndecorrelatedBranches as err:
                left_out.append({"study": folder.name, "point": point.name, "why": str(err)})
                continue
            if scatter is not None:
                points.append({"study": folder.name, "point": point.name, **scatter})
    q = float(sum(p["q"] for p in points))
    df = int(sum(p["k"] - 1 for p in points))
    out: dict[str, Any] = {"points": points, "left_out": left_out, "q": q, "df": df, "level": level}
    if df:
        a = (1.0 - level) / 2.0
        out.update(
            p_value=float(stats.chi2.sf(q, df)),
            inflation=q / df,
            inflation_low=q / float(stats.chi2.ppf(1.0 - a, df)),
            inflation_high=q / float(stats.chi2.ppf(a, df)),
        )
    return out
