"""Does the skewness of |f_r| depend on the time since a run started? A check of the branch kick.

A branch starts from its trunk's restart file with a small kick (:mod:`couette_dem.runs.branch`),
and its first seconds are left out until the siblings have decorrelated
(:func:`couette_dem.studies.pooling.branch_skip`). If the kick itself, or the bed's recovery from
it, shaped the torque's law, the skewness would drift with the time since the branch began, and a
skip measured from few branches (shorter, and noisier) would move a point's skewness. The same
holds for a trunk's start after its bed's preparation.

:func:`skew_by_window` cuts every run, read from its first sample on (no skip, no MSER cut), into
windows of equal width by the time since it started, pools each window's |f_r| over the runs of
a kind (branches, and independent runs: trunks or replicas of their own), and gives each window's
skewness with its interval, and the least-squares slope of the skewness against the window's
middle time. The intervals resample **beds** (every run of a drawn bed together), because the
branches of one bed share their first seconds (that is why they are skipped) and are no
independent draws there. No drift: the slope's interval holds 0 and the windows agree.

:func:`windows` does it for given sweep points or sweeps (meant as one scene on many beds, such
as the bed study and its base: a drift across different scenes would mix their skews).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from couette_dem.common.errors import ConfigError
from couette_dem.studies import pooling

#: the two kinds of run compared: a branch (kicked from its trunk) and an independent run
KINDS = ("branches", "independent")


def _window_sums(rep: dict, width: float, n_windows: int, centre: float) -> np.ndarray:
    """A run's power sums of |f_r| - ``centre`` (N m) per window of ``width`` seconds since it
    started (sample times from its skipped and analysed seconds, evenly spaced): shape
    ``(n_windows, 4)``, the count and the sums of the first three powers."""
    x = np.asarray(rep["torque"], dtype=float) - centre
    t = rep["skipped_s"] + np.arange(x.size) * (rep["analysed_s"] / max(x.size, 1))
    k = np.floor(t / width).astype(int)
    ok = k < n_windows
    return np.stack([np.bincount(k[ok], weights=x[ok] ** p, minlength=n_windows) for p in range(4)], axis=-1)


def _skewness(sums: np.ndarray) -> np.ndarray:
    """The sample skewness (g1, -) from power sums (``(..., 4)``: count, sums of x, x^2, x^3);
    NaN where fewer than 3 samples or no spread."""
    with np.errstate(invalid="ignore", divide="ignore"):
        n = sums[..., 0]
        m = sums[..., 1] / n
        m2 = sums[..., 2] / n - m**2
        m3 = sums[..., 3] / n - 3.0 * m * sums[..., 2] / n + 2.0 * m**3
        g1 = m3 / m2**1.5
    return np.where((n > 2) & (m2 > 0), g1, np.nan)


def _slope(mid: np.ndarray, skew: np.ndarray) -> float:
    ok = np.isfinite(skew)
    return float(np.polyfit(mid[ok], skew[ok], 1)[0]) if ok.sum() >= 2 else float("nan")


def skew_by_window(
    reps: list[dict], width: float, *, bootstrap: int = 500, seed: int = 0, level: float = 0.95
) -> dict[str, Any]:
    """The skewness of |f_r| per window of time since each run started, branches and independent
    runs apart, with bed-resampled intervals (module docstring).

    Parameters
    ----------
    reps : list of dict
        Runs as :func:`couette_dem.studies.pooling.replica` reads them with ``skip=0.0``: their
        ``torque`` (N m), ``skipped_s`` and ``analysed_s`` (s), ``bed`` (key; None: a bed of its
        own) and ``branch`` (None for an independent run).
    width : float
        Window width (s); as many windows as fit in the shortest run.
    bootstrap, seed : int
        Bed resamples and their seed.
    level : float
        Confidence level of the intervals.

    Returns
    -------
    dict
        ``width_s`` (s), ``beds`` (distinct beds), ``level``, ``windows`` (each ``start_s``,
        ``end_s`` (s) and per kind ``skewness`` with ``low``/``high``, ``runs`` and ``samples``) and
        ``slope`` per kind (``value`` with ``low``/``high``, 1/s; None for a kind without runs).
    """
    if not width > 0:
        raise ConfigError("width", width, "must be a window width > 0 s")
    length = min(r["skipped_s"] + r["analysed_s"] for r in reps)
    n_windows = int(np.floor(length / width + 1e-9))
    if n_windows < 2:
        raise ConfigError("width", width, f"must leave 2 or more windows in the shortest run ({length:.3g} s)")
    keys = [str(r["bed"] if r["bed"] is not None else r.get("folder", id(r))) for r in reps]
    beds = sorted(set(keys))
    centre = float(np.mean(np.concatenate([np.asarray(r["torque"], dtype=float) for r in reps])))
    sums = {kind: np.zeros((len(beds), n_windows, 4)) for kind in KINDS}
    runs = dict.fromkeys(KINDS, 0)
    for r, key in zip(reps, keys):
        kind = KINDS[0] if r.get("branch") else KINDS[1]
        sums[kind][beds.index(key)] += _window_sums(r, width, n_windows, centre)
        runs[kind] += 1
    mid = (np.arange(n_windows) + 0.5) * width
    # each resample draws beds with replacement: its sums are the drawn beds' counts times theirs
    counts = np.random.default_rng(seed).multinomial(len(beds), np.full(len(beds), 1.0 / len(beds)), size=bootstrap)
    out: dict[str, Any] = {"width_s": width, "beds": len(beds), "level": level, "slope": {}}
    per_kind = {}
    for kind in KINDS:
        if not runs[kind]:
            out["slope"][kind] = None
            continue
        est = _skewness(sums[kind].sum(axis=0))
        boot = _skewness(np.einsum("db,bwp->dwp", counts, sums[kind]))
        low, high = pooling.percentile_interval(np.array([_slope(mid, b) for b in boot]), level)
        out["slope"][kind] = {"value": _slope(mid, est), "low": low, "high": high}
        per_kind[kind] = (est, boot, runs[kind], sums[kind][..., 0].sum(axis=0).astype(int))
    out["windows"] = [
        {
            "start_s": float(i * width),
            "end_s": float((i + 1) * width),
            **{
                kind: dict(
                    zip(("low", "high"), pooling.percentile_interval(boot[:, i], level)),
                    skewness=float(est[i]),
                    runs=n,
                    samples=int(m[i]),
                )
                for kind, (est, boot, n, m) in per_kind.items()
            },
        }
        for i in range(n_windows)
    ]
    return out


def _points(path: Path) -> list[tuple[Path, list[tuple[int, Path]]]]:
    """``path`` itself if it holds finished runs (a sweep point), else its points (a sweep), each
    with its finished runs (:func:`couette_dem.studies.pooling.finished_replicas`)."""
    found = pooling.finished_replicas(path)
    if found:
        return [(path, found)]
    inner = [(p, pooling.finished_replicas(p)) for p in sorted(path.iterdir()) if p.is_dir()] if path.is_dir() else []
    return [(p, runs) for p, runs in inner if runs]


def windows(
    folders: list[str | Path], width: float, *, bootstrap: int = 500, seed: int = 0, level: float = 0.95
) -> dict[str, Any]:
    """:func:`skew_by_window` over every finished run of the given sweep points, or of every
    point of the given sweep folders (each run read from its first sample: ``skip=0.0``), with
    the ``points`` it read (``sweep/point`` names) and its ``runs``."""
    reps, points = [], []
    for point, found in (p for f in map(Path, folders) for p in _points(f)):
        points.append(f"{point.parent.name}/{point.name}")
        reps += [pooling.replica(p, skip=0.0) for _, p in found]
    if not reps:
        raise ConfigError("folders", [str(f) for f in folders], "must hold finished runs (sweep points or sweeps)")
    return {
        "points": points,
        "runs": len(reps),
        **skew_by_window(reps, width, bootstrap=bootstrap, seed=seed, level=level),
    }
