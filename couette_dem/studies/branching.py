"""When branched replicas have forgotten their common start: the decorrelation of sibling branches.

Branches of one trunk (:mod:`couette_dem.runs.branch`) start from the same state and differ by a
tiny kick; the flow's chaos amplifies it until their torques are independent. Their samples
may be pooled as independent only after that time. :func:`decorrelation` measures it on the
contact torques of two or more sibling branches sampled on one clock (the same start step and
sample interval, which branches of one trunk share): in consecutive windows it takes the
correlation coefficient of each pair's torques, averaged over pairs, and returns the start of
the first window from which every later window's coefficient stays inside the band of two
independent series, ``z / sqrt(n_eff)`` with ``n_eff`` the window's effective sample size
(``z = 2.58``, a 99 % band per window). That stretch must span at least
:data:`MIN_TAIL_WINDOWS` windows: one last window inside the band shows nothing for good. Two
copies of one run never decorrelate (``decorrelated`` False), nor do branches that keep a common
part to their ends (such as the bed below the sheared layer, which a kick hardly stirs):
``late_correlation`` is then their largest coefficient in the run's second half, against ``band``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from couette_dem.stats.timeseries import autocorrelation_time

#: half-width of the noise band in standard errors of a correlation coefficient
BAND_Z = 2.58
#: fewest effective samples in a window
MIN_WINDOW_EFFECTIVE = 20
#: fewest windows, at the end of the branches, that must lie inside the band
MIN_TAIL_WINDOWS = 2


def _window_correlation(a: np.ndarray, b: np.ndarray) -> float:
    sa, sb = np.std(a), np.std(b)
    if sa == 0 or sb == 0:
        return 1.0 if np.array_equal(a, b) else 0.0
    return float(np.mean((a - a.mean()) * (b - b.mean())) / (sa * sb))


def decorrelation(series: list[np.ndarray], dt: float, *, window: int | None = None) -> dict:
    """The time after which sibling branches' torques are uncorrelated (see the module docstring).

    Parameters
    ----------
    series : list of array_like
        Contact torques of two or more sibling branches, N m, on one clock (sample 0 at the
        branch start); cut to the shortest.
    dt : float
        Sample interval, s.
    window : int, optional
        Window length, samples; default ``MIN_WINDOW_EFFECTIVE`` autocorrelation times (at least 20
        samples) and at most a fifth of the series.

    Returns
    -------
    dict
        ``time`` (s from the branch start to the end of the first window inside the band for
        good, None when the branches never decorrelate),
        ``decorrelated`` (bool), ``window`` (samples), ``window_s`` (s), ``band`` (the noise
        half-width of a window's coefficient), ``starts_s`` (window starts, s),
        ``correlation`` (mean coefficient over pairs in each window), ``pairs``, and
        ``late_correlation`` and ``late_time_s`` (the coefficient of largest size in the second
        half of the windows, and its window's start, s).
    """
    if len(series) < 2:
        raise ValueError("decorrelation needs at least two sibling branches")
    n = min(len(s) for s in series)
    xs = [np.asarray(s, dtype=float)[:n] for s in series]
    tau = max(1.0, float(np.median([autocorrelation_time(x) for x in xs])))
    if window is None:
        window = max(20, math.ceil(MIN_WINDOW_EFFECTIVE * tau))
    window = int(min(window, max(n // 5, 2)))
    band = BAND_Z / math.sqrt(max(window / tau, 1.0)) / math.sqrt(len(xs) * (len(xs) - 1) / 2)
    starts = list(range(0, n - window + 1, window))
    pairs = list(itertools.combinations(range(len(xs)), 2))
    corr = np.array(
        [np.mean([_window_correlation(xs[i][s : s + window], xs[j][s : s + window]) for i, j in pairs]) for s in starts]
    )
    inside = np.abs(corr) <= band
    # the first window from which every later one is inside the band
    first = None
    for k in range(len(starts) - MIN_TAIL_WINDOWS + 1):
        if inside[k:].all():
            first = k
            break
    half = len(starts) // 2
    late = half + int(np.argmax(np.abs(corr[half:])))
    return {
        "time": None if first is None else (starts[first] + window) * dt,
        "decorrelated": first is not None,
        "window": window,
        "window_s": window * dt,
        "band": band,
        "starts_s": [s * dt for s in starts],
        "correlation": corr.tolist(),
        "pairs": len(pairs),
        "late_correlation": float(corr[late]),
        "late_time_s": starts[late] * dt,
    }
