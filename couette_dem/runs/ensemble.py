"""Seed ensembles: one scene run with several seeds at once, each on its own core, slips pooled.

A stick-slip answer is a distribution of slips (their static torques f_s), and its cost is
the engine time per slip. Independent seeds, each a serial run on its own core, beat one run on
several MPI ranks (no halo exchange), at the price of one transient and one prepared bed per seed,
which :func:`run_ensemble` counts in the cost. :func:`pool` joins the runs' slips (each run's
start-up transient left out, :func:`couette_dem.analysis.torque.analyze.analyze_trace`), :func:`intervals`
gives a sample's bootstrap intervals of the f_s statistics and :func:`compare` says whether two
samples' statistics differ (a bootstrap interval of the difference that excludes 0).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Literal

import numpy as np

from couette_dem.analysis.torque import analyze as analysis
from couette_dem.common.errors import ConfigError
from couette_dem.runs.folder import RunFolder
from couette_dem.scene import config
from couette_dem.scene.library import with_overrides
from couette_dem.scene.plan import make_plan
from couette_dem.stats import fits as stats
from couette_dem.stats import timeseries

#: The compared statistics of the static torques.
STATISTICS = ("mean", "std", "skewness")


def _run_seed(folder: str, text: str, beds: str | None) -> dict:
    """Run one seed serially (in a worker process): wall times of the whole run and of its
    measuring stage (s); the difference is the prepared bed's (0 when it was in the store)."""
    from couette_dem.runs.run import run_scene

    scene = config.scene_from_dict(config.parse_toml(text, source=folder), source=folder)
    start = time.monotonic()
    outcome = run_scene(scene, folder, scene_text=text, ranks=1, force=True, progress=False, plot=False, beds=beds)
    return {
        "folder": folder,
        "seed": scene.run.seed,
        "total_time": time.monotonic() - start,
        "measure_time": outcome.wall_time,
    }


def require_empty(out: str | Path, field: str = "out") -> None:
    """Refuse an ensemble folder ``out`` that holds anything (:class:`ConfigError` naming
    ``field``): nothing on disk is overwritten."""
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        raise ConfigError(field, str(out), "an empty or new folder (nothing on disk is overwritten)")


def run_ensemble(
    base: dict,
    seeds: list[int],
    out: str | Path,
    *,
    jobs: int = 2,
    beds: str | Path | None = None,
    say: Callable[[str], None] = print,
) -> list[dict]:
    """Run scene dict ``base`` once per seed (``run.seed``), ``jobs`` serial runs at a time.

    Returns one dict per seed: ``folder``, ``seed``, ``total_time`` (s, bed preparation
    included) and ``measure_time`` (s, the measuring run's engine time). Refuses repeated
    seeds and an ``out`` folder that holds anything, before any engine starts.
    """
    seeds = [int(s) for s in seeds]
    if len(set(seeds)) != len(seeds) or not seeds:
        raise ConfigError("seeds", seeds, "one or more distinct integers")
    if jobs < 1:
        raise ConfigError("jobs", jobs, "an integer >= 1")
    out = Path(out)
    require_empty(out)
    scenes = {}
    for seed in seeds:
        data = with_overrides(base, run__seed=seed)
        make_plan(config.scene_from_dict(data))  # every seed's scene and plan hold before any engine starts
        scenes[seed] = config.dumps_toml(data)
    out.mkdir(parents=True, exist_ok=True)
    tasks = [(str(out / f"seed_{seed}"), scenes[seed], None if beds is None else str(beds)) for seed in seeds]
    say(f"{len(seeds)} seeds, {jobs} at a time, one core each")
    if jobs == 1:
        return [_run_seed(*t) for t in tasks]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(_run_seed, *zip(*tasks)))


def slips(folder: str | Path, skip: float | Literal["auto"] = "auto") -> dict:
    """The slips of one run folder after its transient: ``static_torque`` (N m, one per slip),
    ``n_slips``, ``analysed_s`` (s of trace after the transient) and ``mu_eff``. ``skip`` is the
    transient: ``"auto"`` (found by MSER-5, :func:`couette_dem.analysis.torque.analyze.analyze_trace`)
    or the seconds left out, the same for runs to be compared at equal analysed time."""
    result = analysis.analyze_trace(RunFolder(folder).trace(), skip=skip, keep_series=True)
    series = result["series"]
    return {
        "static_torque": np.asarray(series["static_torque"], dtype=float),
        "n_slips": int(result["n_slips"]),
        "analysed_s": result["n_samples"] * result["sample_interval"],
        "mu_eff": (result.get("scaling") or {}).get("mu_eff"),
    }


def pool(samples: list[dict]) -> dict:
    """Join the slips of several runs: ``static_torque`` (all f_s, N m), ``n_slips``,
    ``analysed_s`` (s) and the f_s statistics (:data:`STATISTICS`)."""
    f_s = np.concatenate([s["static_torque"] for s in samples]) if samples else np.empty(0)
    described = stats.describe(f_s)
    return {
        "static_torque": f_s,
        "n_slips": int(f_s.size),
        "analysed_s": float(sum(s["analysed_s"] for s in samples)),
        **{k: described[k] for k in STATISTICS},
    }


def _values(sample) -> np.ndarray:
    """The f_s (N m) of a :func:`pool` dict, or ``sample`` itself as a float array."""
    x = np.asarray(sample["static_torque"] if isinstance(sample, dict) else sample, dtype=float)
    if x.size < 3:
        raise ConfigError("values", int(x.size), "at least 3 slips for intervals")
    return x


def _bootstrap_statistics(x: np.ndarray, resamples: int, rng: np.random.Generator, block: int) -> dict:
    """Mean, std (ddof 1) and adjusted skewness G1 of ``resamples`` moving-block resamples of the
    slips ``x`` in their order, blocks of ``block`` slips (:func:`_scheme`; 1, i.e. i.i.d., for
    uncorrelated slips): {name: array (resamples,)}."""
    return timeseries.block_bootstrap_moments([x], resamples, [block], rng)


def _percentiles(values: np.ndarray, confidence: float) -> list[float]:
    a = (1.0 - confidence) / 2.0
    return [float(np.nanquantile(values, a)), float(np.nanquantile(values, 1.0 - a))]


def intervals(values: np.ndarray, *, confidence: float = 0.95, resamples: int = 4000, seed: int = 0) -> dict:
    """Percentile bootstrap intervals of the mean, std and skewness of ``values`` (slips are
    resampled in blocks over their serial correlation): {name: [low, high]}, in the unit of
    ``values`` (skewness dimensionless), and ``resampling``. To ask whether two samples differ,
    use :func:`compare` instead: whether one sample's estimate falls in the other's interval is
    not a test of equal laws."""
    x = _values(values)
    scheme = _scheme(x)
    boot = _bootstrap_statistics(x, resamples, np.random.default_rng(seed), scheme["block"])
    return {**{name: _percentiles(boot[name], confidence) for name in STATISTICS}, "resampling": scheme}


def _scheme(x: np.ndarray) -> dict:
    """The resampling of :func:`_bootstrap_statistics` for the slips ``x``."""
    block = timeseries.block_length(x)
    return {
        "scheme": "moving-block bootstrap of the slips in order" if block > 1 else "i.i.d. bootstrap",
        "block": block,
    }


def compare(sample, reference, *, confidence: float = 0.95, resamples: int = 4000, seed: int = 0) -> dict:
    """Whether the f_s statistics of ``sample`` and ``reference`` differ.

    Both samples are bootstrapped independently (moving blocks of slips in their order,
    i.i.d. where the slips are uncorrelated) and the
    percentile interval of the difference of each statistic, sample minus reference, is
    taken at ``confidence``; a difference is flagged only when that interval excludes 0.
    Asking instead whether the sample's estimate lies inside the reference's own interval
    flags two samples of the same law ~17 % of the time at 95 % (the difference of two equal
    estimates spreads sqrt(2) times wider than either): see ``tests/test_ensemble.py``.

    Parameters
    ----------
    sample, reference : dict or array_like
        :func:`pool` dicts (their ``static_torque``, N m) or the f_s themselves; at least
        3 slips each.
    confidence : float
        Level of the difference intervals.
    resamples : int
        Bootstrap resamples of each sample.
    seed : int
        Seed of the two (independent) bootstrap streams.

    Returns
    -------
    dict
        {name: bool} for each of :data:`STATISTICS`, True when no difference is detected
        (the interval holds 0); ``all`` (True when none differs); ``difference`` {name:
        sample minus reference estimate} and ``difference_intervals`` {name: [low, high]},
        N m for the mean and std, dimensionless for the skewness.
    """
    x, y = _values(sample), _values(reference)
    rng_x, rng_y = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    sx, sy = _scheme(x), _scheme(y)
    bx = _bootstrap_statistics(x, resamples, rng_x, sx["block"])
    by = _bootstrap_statistics(y, resamples, rng_y, sy["block"])
    dx, dy = stats.describe(x), stats.describe(y)
    iv = {k: _percentiles(bx[k] - by[k], confidence) for k in STATISTICS}
    same = {k: bool(iv[k][0] <= 0.0 <= iv[k][1]) for k in STATISTICS}
    return {
        **same,
        "all": all(same.values()),
        "difference": {k: dx[k] - dy[k] for k in STATISTICS},
        "difference_intervals": iv,
        "resampling": {"sample": sx, "reference": sy},
    }


def slips_per_core_hour(n_slips: int, core_seconds: float) -> float:
    """Slips per hour of one core: ``n_slips`` over ``core_seconds`` (wall time x cores, s)."""
    if core_seconds <= 0:
        raise ConfigError("core_seconds", core_seconds, "a positive time")
    return 3600.0 * n_slips / core_seconds
