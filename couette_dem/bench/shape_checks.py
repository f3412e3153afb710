"""The shape decision of ``couette-dem fit --json`` on series whose law and correlation are known
(``scripts/shape_checks.py``).

:func:`shape_checks` writes Gaussian AR(1) series (integrated autocorrelation times ``taus``),
log-normal ones bounded below (``f0 + exp(sigma z)`` of a Gaussian AR(1) z, skewed right) and
reflected ones bounded above (``f_max - exp(sigma z)``, skewed left), ``seeds`` of each, fits
each file as the ``fit`` command does (:func:`couette_dem.runs.analyses.fit_file`: values in file
order, no options but no intervals), and counts how often each verdict and each sign of the
skewness came out and the effective sample size against the true ``n / tau``.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from couette_dem.common import jsonio
from couette_dem.runs.analyses import fit_file


def ar1(n: int, tau: float, rng: np.random.Generator) -> np.ndarray:
    """Unit-variance Gaussian AR(1) series of ``n`` values and integrated autocorrelation time
    ``tau`` (samples)."""
    rho = (tau - 1.0) / (tau + 1.0)
    burn = int(20 * tau) + 100
    return lfilter([1.0], [1.0, -rho], rng.standard_normal(n + burn))[burn:] * math.sqrt(1.0 - rho * rho)


def fit(path: Path) -> dict:
    """What ``couette-dem fit PATH --json --bootstrap 0`` prints, as a dict."""
    return jsonio.jsonable(fit_file(path, bootstrap=0))


def case(
    label: str, make: Callable[[np.random.Generator], np.ndarray], tau: float, seeds: int, samples: int, folder: Path
) -> dict:
    """The verdicts, skew signs and effective sample sizes of ``seeds`` series ``make(rng)``
    (``samples`` values of autocorrelation time ``tau``), written into ``folder``."""
    verdicts, signs, ess = [], [], []
    for seed in range(seeds):
        path = folder / f"{label}_{seed}.txt"
        np.savetxt(path, make(np.random.default_rng(seed + 1000 * len(label))))
        res = fit(path)
        verdicts.append(res["preferred"])
        signs.append(res["skew_sign"]["sign"])
        ess.append(res.get("effective_sample_size"))
    counts = {v: verdicts.count(v) for v in sorted(set(verdicts))}
    ratio = [e / (samples / tau) for e in ess if e is not None]
    return {
        "case": label,
        "tau": tau,
        "verdicts": counts,
        "signs": {v: signs.count(v) for v in sorted(set(signs))},
        "ess_ratio_median": float(np.median(ratio)) if ratio else None,
        "ess_within_20pct": float(np.mean(np.abs(np.array(ratio) - 1) < 0.2)) if ratio else None,
    }


def _gaussian(samples: int, tau: float) -> Callable[[np.random.Generator], np.ndarray]:
    """Gaussian AR(1) series of mean 0.63 and std 0.05 (N m)."""
    return lambda rng: 0.63 + 0.05 * ar1(samples, tau, rng)


def _lognormal(samples: int, tau: float, sigma: float, sign: float) -> Callable[[np.random.Generator], np.ndarray]:
    """Log-normal series of shape ``sigma`` bounded below at 0.63 (``sign`` 1) or reflected,
    bounded above (``sign`` -1)."""
    return lambda rng: 0.63 + sign * 0.33 * np.exp(sigma * ar1(samples, tau, rng))


def shape_checks(seeds: int, samples: int, taus: list[float], sigma: float) -> list[dict]:
    """One row (:func:`case`) per Gaussian of each ``taus``, then the log-normal and the
    reflected log-normal of shape ``sigma`` at ~300 effective samples."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for tau in taus:
            rows.append(case(f"gaussian_tau{tau:g}", _gaussian(samples, tau), tau, seeds, samples, folder))
        tau = samples / 300.0  # ~300 effective samples
        for name, sign in (("lognormal", 1.0), ("reflected_lognormal", -1.0)):
            make = _lognormal(samples, tau, sigma, sign)
            rows.append(case(f"{name}_sigma{sigma:g}", make, tau, seeds, samples, folder))
    return rows


def format_rows(rows: list[dict]) -> str:
    """One line per case: its verdicts, signs and effective sample sizes."""
    return "\n".join(
        f"{r['case']:28s} tau {r['tau']:6.1f}  verdicts {r['verdicts']}  signs {r['signs']}  ESS/true median "
        f"{r['ess_ratio_median'] if r['ess_ratio_median'] is None else round(r['ess_ratio_median'], 3)}"
        f"  within 20 %: {r['ess_within_20pct']}"
        for r in rows
    )
