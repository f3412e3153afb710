"""The shape verdicts of the torque statistics: describe() and the shape decision of a set of
torques (|f_r|, f_s, f_d; N m, magnitudes), the decision taken on the values as a series in
their order (:mod:`couette_dem.stats.shape`); for |f_r|, on every ``window``-th sample (rules in
:mod:`couette_dem.analysis.torque.analyze`'s docstring).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from couette_dem.common.errors import InputDataError
from couette_dem.stats import fits as stats
from couette_dem.stats import shape


def summary(values: np.ndarray) -> dict:
    """``n``, ``mean``, ``std`` and ``skewness`` of ``values`` (their unit; skewness unitless)."""
    d = stats.describe(values)
    return {"n": d["n"], "mean": d["mean"], "std": d["std"], "skewness": d["skewness"]}


#: the keys of a shape decision (:func:`couette_dem.stats.shape.compare_fits`) a distribution reports
SHAPE_KEYS = (
    "preferred",
    "skew_sign",
    "effective_sample_size",
    "autocorrelation_time",
    "evidence",
    "rigidity",
    "resampling",
    "lognormal",
    "reflected_lognormal",
    "gaussian",
    "ceiling",
)


def distribution(values: np.ndarray, *, bootstrap: int, seed: int) -> dict:
    """describe() plus the shape decision (:func:`couette_dem.stats.shape.compare_fits`, the values
    taken as a series in their order) when there are enough values, else its keys set to None.
    ``autocorrelation_time`` is in values (slips for f_s, dynamic points for f_d)."""
    out = summary(values)
    if len(values) >= stats.MIN_SAMPLES and np.ptp(values) > 0:
        fits = shape.compare_fits(values, bootstrap=bootstrap, seed=seed)
        out.update({k: fits[k] for k in SHAPE_KEYS})
    else:
        out.update(dict.fromkeys(SHAPE_KEYS))
    return out


@dataclass(frozen=True)
class TorqueFit:
    """The distribution of |f_r|: statistics of every sample, fits of the thinned ones."""

    summary: dict  # n, mean, std (N m) and skewness of every sample
    fits: dict  # distribution() of the thinned samples
    thinned: np.ndarray  # every window-th |f_r|, N m
    window: int  # samples between thinned ones
    dt: float  # sampling interval, s

    def report(self) -> dict:
        """The |f_r| keys of :func:`~couette_dem.analysis.torque.analyze.analyze_arrays`; times in
        seconds of the trace."""
        spacing = self.window * self.dt
        fits = {k: self.fits[k] for k in SHAPE_KEYS}
        tau = fits["autocorrelation_time"]
        evidence = fits["evidence"]
        if evidence:
            evidence["power_time"] = evidence["power_samples"] * spacing
            if "needed_samples" in evidence:
                evidence["needed_time"] = evidence["needed_samples"] * spacing
        return {
            "reaction_torque": self.summary,
            "n_fit": int(self.thinned.size),
            "fit_spacing": spacing,
            **fits,
            "autocorrelation_time": None if tau is None else tau * spacing,
        }


def fit_reaction_torque(magnitude: np.ndarray, window: int, dt: float, bootstrap: int, seed: int) -> TorqueFit:
    """Mean, std and skewness of every |f_r| sample (away from the filter's edges); the shape
    decision on every window-th one (independent filter noise), whose autocorrelation sets the
    effective sample size and the bootstrap's blocks."""
    thinned = magnitude[::window]
    if thinned.size < stats.MIN_SAMPLES:
        raise InputDataError(
            f"too few samples for a fit of |f_r|: {magnitude.size + window - 1} samples with a {window}-sample "
            f"window leave {thinned.size} independent ones, at least {stats.MIN_SAMPLES} needed "
            f"(record longer or choose a smaller window)"
        )
    fits = distribution(thinned, bootstrap=bootstrap, seed=seed)
    return TorqueFit(summary(magnitude), fits, thinned, window, dt)
