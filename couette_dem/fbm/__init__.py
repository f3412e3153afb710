"""Fiber bundle models: equal (democratic) and random load sharing, with healing.

Dalton et al. model force chains as fibers: a bundle with random load sharing (RFBM, see
:mod:`couette_dem.fbm.rfbm` for the rule and our reading of it) gives a log-normal
distribution of bundle strengths and an exponential tail of the fiber loads before failure
(their Fig. 3, N = 100).

Public API
----------
parse_thresholds, as_thresholds, Thresholds
    Threshold distributions from SPEC strings (``"weibull:shape=2,scale=1"``) or frozen
    scipy.stats distributions.
run_bundles, FBMResult, summarize
    M bundles of N fibers loaded to failure (``sharing="random"`` or ``"equal"``), and the
    summary printed by ``couette-dem fbm``.
els_strength, els_cascade, daniels_asymptotics, smith_mean
    Equal load sharing: the exact sorted formula, the explicit cascade, the large-N theory.
rfbm_run
    The compiled random-sharing kernel on an array of thresholds.
drive_with_healing, HealingTrace
    A bundle whose fibers heal, driven in stick-slip.
fit_load_tail, fit_burst_exponent
    Exponential / stretched-exponential tail fit; discrete power-law burst exponent.
figure3
    The reproduction of the paper's Fig. 3 (table and PNG).
benchmark
    Compiled kernels against the plain-Python loop.
warm_up
    Compile every kernel ahead of the first command (``couette-dem fbm --warm-up``).
"""

from __future__ import annotations

from typing import Any

from .els import daniels_asymptotics, els_cascade, els_strength, smith_mean
from .fits import fit_burst_exponent, fit_load_tail
from .healing import HealingTrace, drive_with_healing
from .rfbm_heap import rfbm_run
from .run import FBMResult, run_bundles, summarize
from .thresholds import FAMILIES, Thresholds, as_thresholds, parse_thresholds
from .warmup import drop_stale_caches, warm_up

drop_stale_caches()  # before any kernel compiles: see couette_dem.fbm.warmup


def figure3(*args: Any, **kwargs: Any) -> list[dict]:
    """Reproduce Fig. 3 of the paper; see :func:`couette_dem.fbm.figure.figure3`."""
    from .figure import figure3 as _figure3

    return _figure3(*args, **kwargs)


def benchmark(*args: Any, **kwargs: Any) -> dict:
    """Benchmark the kernels; see :func:`couette_dem.fbm.bench.benchmark`."""
    from .bench import benchmark as _benchmark

    return _benchmark(*args, **kwargs)


__all__ = [
    "FAMILIES",
    "FBMResult",
    "HealingTrace",
    "Thresholds",
    "as_thresholds",
    "benchmark",
    "daniels_asymptotics",
    "drive_with_healing",
    "els_cascade",
    "els_strength",
    "figure3",
    "fit_burst_exponent",
    "fit_load_tail",
    "parse_thresholds",
    "rfbm_run",
    "run_bundles",
    "smith_mean",
    "summarize",
    "warm_up",
]
