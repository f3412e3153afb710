"""The torque analyses of a run folder or of a measured recording, as the commands give them.

``analyze`` (:func:`analyze_run`), ``analyze-trace`` (:func:`analyze_recording`), ``fit``
(:func:`fit_file`; of values in memory :func:`fit_values`) and ``stationarity``
(:func:`stationarity_report`): each reads its input, runs :mod:`couette_dem.analysis.torque`,
names the input in the errors it raises, draws the figure asked for and returns the result
dict (torques as magnitudes ``|f| = -f_r``, N m).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from couette_dem.analysis import storage
from couette_dem.analysis.torque import analyze as analysis
from couette_dem.analysis.torque import recordings, stationarity
from couette_dem.common import files, jsonio
from couette_dem.common.errors import ConfigError, InputDataError
from couette_dem.runs.folder import RunFolder
from couette_dem.stats import fits as stats
from couette_dem.stats import shape

#: resamples of the bootstrap intervals, when a caller does not say (0 turns them off)
BOOTSTRAP = 200


def read_run_trace(path: str | Path) -> storage.Trace:
    """The trace of a run folder, or of a ``trace.h5`` given itself.

    Raises
    ------
    ReadError
        Naming the file when it is missing or not of the schema.
    """
    return RunFolder(path).trace() if Path(path).is_dir() else storage.read_trace(path)


def analyze_run(
    path: str | Path | storage.Trace,
    *,
    bootstrap: int = BOOTSTRAP,
    seed: int = 0,
    window: int | None = None,
    angle_noise: float | None = None,
    omega_c: float | None = None,
    skip: float | str = "auto",
    plot: str | Path | None = None,
    write_slips: bool = True,
) -> dict:
    """:func:`couette_dem.analysis.torque.analyze.analyze_trace` of a run's trace, its slip
    records written to ``slips.csv`` in the run folder (beside a ``trace.h5`` given itself).

    Parameters
    ----------
    path : str, Path or Trace
        Run folder holding ``trace.h5``, or the file, or a trace in memory
        (:class:`couette_dem.analysis.storage.Trace`; its slip records are not written).
    bootstrap, seed : int
        Resamples of the confidence intervals (0: none) and their seed.
    window : int, optional
        Savitzky-Golay window, samples (odd).
    angle_noise : float, optional
        White noise of the angle, rad (default: estimated).
    omega_c : float, optional
        Velocity above which f_d is fitted by a power law, rad/s.
    skip : float or 'auto'
        Seconds left out at the start, or the transient MSER-5 finds.
    plot : str or Path, optional
        PNG of the histogram of |f| with both fits (when the log-normal was fitted).
    write_slips : bool
        Write the slip records (:func:`couette_dem.analysis.storage.write_slips_csv`); the
        result names the file under ``slips_file``.

    Raises
    ------
    InputDataError
        Naming ``path`` when the trace cannot be analysed.
    """
    trace = path if isinstance(path, storage.Trace) else read_run_trace(path)
    name = "trace" if isinstance(path, storage.Trace) else str(path)
    options = _options(bootstrap, seed, window, angle_noise, omega_c, skip, plot)
    try:
        result = analysis.analyze_trace(trace, **options)
    except InputDataError as err:
        raise InputDataError(f"{name}: {err}") from err
    slips = None
    if write_slips and not isinstance(path, storage.Trace):
        slips = RunFolder(Path(path) if Path(path).is_dir() else Path(path).parent).slips_csv
    return _with_plot(result, plot, title=f"reaction torque, {_short(path)}", slips=slips)


def _short(path: str | Path | storage.Trace) -> str:
    """A figure title's name of what was analysed: the run folder's (or the file's) own name,
    not its whole path, which can run past the figure's edge."""
    if isinstance(path, storage.Trace):
        return "trace"
    path = Path(path)
    return path.parent.name if path.name == files.TRACE and path.parent.name else path.name


def analyze_recording(
    path: str | Path,
    *,
    inertia: float,
    spring_constant: float,
    omega: float,
    bootstrap: int = BOOTSTRAP,
    seed: int = 0,
    window: int | None = None,
    angle_noise: float | None = None,
    omega_c: float | None = None,
    skip: float = 0.0,
    plot: str | Path | None = None,
    slips: str | Path | None = None,
) -> dict:
    """The analysis of :func:`analyze_run` on a CSV recording of time (s), theta (rad) and,
    when measured, deflection (rad; else ``omega t - theta``).

    Parameters
    ----------
    path : str or Path
    inertia : float
        Plate moment of inertia, kg m2.
    spring_constant : float
        Torsion spring constant kappa, N m/rad.
    omega : float
        Driving angular velocity omega0, rad/s.
    bootstrap, seed, window, angle_noise, omega_c, skip, plot
        As :func:`analyze_run` (``skip`` in seconds only).
    slips : str or Path, optional
        CSV file to write the slip records to (:func:`couette_dem.analysis.storage.write_slips_csv`),
        named in the result under ``slips_file``.

    Returns
    -------
    dict
        The result, with ``deflection_source`` ('measured' or 'omega0*t - theta').
    """
    for flag, out in (("--slips", slips), ("--plot", plot)):
        if out is not None and Path(out).resolve() == Path(path).resolve():
            raise ConfigError(flag, str(out), f"a file other than the recording {path}, which it would overwrite")
    data = recordings.read_recording(path)
    deflection = data.get("deflection")
    if deflection is None:
        deflection = omega * data["time"] - data["theta"]
    options = _options(bootstrap, seed, window, angle_noise, omega_c, skip, plot)
    try:
        result = analysis.analyze_arrays(
            data["time"],
            data["theta"],
            deflection,
            inertia=inertia,
            spring_constant=spring_constant,
            drive_omega=omega,
            **options,
        )
    except InputDataError as err:
        raise InputDataError(f"{path}: {err}") from err
    result["deflection_source"] = "measured" if "deflection" in data else "omega0*t - theta"
    return _with_plot(result, plot, title=f"reaction torque, {_short(path)}", slips=slips)


def fit_file(
    path: str | Path,
    *,
    column: str | int | None = None,
    independent: bool = False,
    bootstrap: int = BOOTSTRAP,
    seed: int = 0,
    plot: str | Path | None = None,
) -> dict:
    """Eq. 2 and a Gaussian fitted to one column of values (:func:`couette_dem.stats.shape.compare_fits`),
    read as a time series unless ``independent``; values all <= 0 (reaction torques) are fitted
    as magnitudes, and ``values`` says so.

    Parameters
    ----------
    path : str or Path
        Text (one value a line), CSV or ``.npy``.
    column : str or int, optional
        Column name or 0-based index, if several.
    independent : bool
        The values are independent draws (autocorrelation time 1).
    bootstrap, seed : int
        Resamples of the confidence intervals (0: none) and their seed.
    plot : str or Path, optional
        PNG of the histogram with both fits.
    """
    values = recordings.read_values(path, column=column)
    return fit_values(values, independent=independent, bootstrap=bootstrap, seed=seed, plot=plot, name=str(path))


def fit_values(
    values: ArrayLike,
    *,
    independent: bool = False,
    bootstrap: int = BOOTSTRAP,
    seed: int = 0,
    plot: str | Path | None = None,
    name: str = "values",
) -> dict:
    """:func:`fit_file` of values in memory.

    Parameters
    ----------
    values : array_like
        One-dimensional, finite numbers (e.g. torques, N m), in time order unless ``independent``.
    independent, bootstrap, seed, plot
        As :func:`fit_file`.
    name : str
        What the values are, for the messages and the figure's title.

    Raises
    ------
    InputDataError
        Naming ``name`` when the values are not a 1-D array of finite numbers, or too few.
    """
    try:
        values = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise InputDataError(f"{name}: must be numbers ({err})") from err
    if values.ndim != 1:
        raise InputDataError(f"{name}: must be one-dimensional, got the shape {values.shape}")
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise InputDataError(
            f"{name}: {bad.size} of the {values.size} values are not finite (NaN or infinite), "
            f"the first at index {bad[0]}"
        )
    flipped = bool(values.size and np.all(values <= 0) and np.any(values < 0))
    if flipped:
        values = -values
    try:
        result = shape.compare_fits(values, bootstrap=bootstrap, seed=seed, independent=independent)
    except InputDataError as err:
        raise InputDataError(f"{name}: {err}") from err
    result = jsonio.jsonable({"summary": stats.describe(values), **result})
    result["values"] = "magnitudes of the values (all were <= 0)" if flipped else "as read"
    if plot:
        from couette_dem.presentation.trace_figures import plot_torque_distribution

        plot_torque_distribution(values, result, plot, title=name)
    return result


def stationarity_report(
    path: str | Path,
    *,
    window: float | None = None,
    z: float | None = None,
    rtol: float = 0.02,
    height_tolerance: float = stationarity.HEIGHT_TOLERANCE,
) -> dict:
    """End of a run's start-up transient and drift of its last window.

    Parameters
    ----------
    path : str or Path
        Run folder holding ``trace.h5``, or the file.
    window : float, optional
        Length of the tested window at the end, s (default the whole trace).
    z : float, optional
        Factor of the drift's confidence bound, standard errors.
    rtol : float
        Largest relative drift of the torque accepted.
    height_tolerance : float
        Largest drift of the plate height accepted, m.

    Returns
    -------
    dict
        ``transient`` (:func:`couette_dem.analysis.torque.stationarity.trace_transient_end`) and
        ``drift`` (:func:`~couette_dem.analysis.torque.stationarity.trace_is_stationary`).
    """
    trace = read_run_trace(path)
    try:
        return {
            "transient": stationarity.trace_transient_end(trace),
            "drift": stationarity.trace_is_stationary(
                trace, window=window, z=z, rtol=rtol, height_tolerance=height_tolerance
            ),
        }
    except InputDataError as err:
        raise InputDataError(f"{path}: {err}") from err


def _options(
    bootstrap: int,
    seed: int,
    window: int | None,
    angle_noise: float | None,
    omega_c: float | None,
    skip: float | str,
    plot: str | Path | None,
) -> dict:
    return {
        "bootstrap": bootstrap,
        "seed": seed,
        "window": window,
        "angle_noise": angle_noise,
        "omega_c": omega_c,
        "keep_series": True,  # the slip records and the figure's samples; dropped from the result
        "skip": skip,
    }


def _with_plot(result: dict, plot: str | Path | None, title: str, slips: str | Path | None = None) -> dict:
    """``result`` without its series, the torque distribution drawn to ``plot`` when asked and
    fitted, the slip records written to ``slips`` when given, and the static torques set beside
    the random fiber bundles' strengths (``yield_vs_rfbm``,
    :func:`couette_dem.analysis.yield_fbm.compare_yield_with_rfbm`)."""
    from couette_dem.analysis.yield_fbm import compare_yield_with_rfbm

    series = result.pop("series", None)
    if series is not None:
        result["yield_vs_rfbm"] = compare_yield_with_rfbm(series["static_torque"])
    if slips is not None and series is not None:
        result["slips_file"] = str(storage.write_slips_csv(slips, series["slip_records"]))
    if plot and series is not None and result["lognormal"]:
        from couette_dem.presentation.trace_figures import plot_torque_distribution

        plot_torque_distribution(series["fitted_reaction_torque"], result, plot, title=title)
    return result
