"""The analyses of a run from Python: torque statistics, the bed's profile, contact forces, a fit.

Each verb calls the library function behind its command (``analyze``:
:func:`couette_dem.runs.analyses.analyze_run`, ``profile``: :func:`couette_dem.runs.profile.profile_report`,
``contacts``: :func:`couette_dem.runs.contacts.contacts_report`, ``fit``:
:func:`couette_dem.runs.analyses.fit_values`) and returns a typed record: its headline numbers
as fields, and under ``data`` the whole result exactly as the command's ``--json`` prints it
(NaN and infinities as None).
"""

from __future__ import annotations

import os
from pathlib import Path

from numpy.typing import ArrayLike

from couette_dem.analysis.bed.accumulator import BIN_WIDTH
from couette_dem.analysis.storage import Trace
from couette_dem.api.records import BedProfile, ContactStatistics, ShapeVerdict, TorqueStatistics
from couette_dem.common.errors import ConfigError
from couette_dem.runs.analyses import BOOTSTRAP
from couette_dem.runs.contacts import DEFAULT_RFBM, RfbmComparison
from couette_dem.runs.profile import BULK_MARGIN

#: what the analyses take for a run: its folder (a path, a ``RunFolder``, an opened ``Run`` or its ``RunRecord``)
RunLike = str | os.PathLike


def analyze(
    source: RunLike | Trace,
    *,
    bootstrap: int = BOOTSTRAP,
    seed: int = 0,
    window: int | None = None,
    angle_noise: float | None = None,
    omega_c: float | None = None,
    skip: float | str = "auto",
    plot: str | Path | None = None,
) -> TorqueStatistics:
    """The torque statistics of a run, as ``couette-dem analyze``: eq. 1, slips, f_s, f_d, the
    fits of eqs. 2 and 3 and the shape of |f|.

    Parameters
    ----------
    source : str, PathLike (a run folder, its ``trace.h5``, a ``Run``) or Trace
        A folder's slip records are written to its ``slips.csv``; a trace in memory's are not.
    bootstrap, seed : int
        Resamples of the confidence intervals (0: none) and their seed.
    window : int, optional
        Savitzky-Golay window, samples (odd; default a tenth of the plate's period).
    angle_noise : float, optional
        White noise of the angle, rad (default: estimated from the data).
    omega_c : float, optional
        Velocity above which f_d follows a power law, rad/s.
    skip : float or 'auto'
        Start of the trace left out, s, or 'auto': the transient that MSER-5 finds.
    plot : str or PathLike, optional
        PNG of the histogram of |f| with both fits.

    Returns
    -------
    TorqueStatistics
        ``data`` equals ``couette-dem analyze SOURCE --json`` with the same options.

    Raises
    ------
    ReadError, InputDataError, ConfigError
        Naming the file or the option, for a missing trace, one too short or a bad option.

    Examples
    --------
    >>> import couette_dem as cd
    >>> stats = cd.analyze("cal_run", bootstrap=0)  # doctest: +SKIP
    >>> stats.preferred, stats.n_samples  # doctest: +SKIP
    ('undecided', 500)
    """
    from couette_dem.runs.analyses import analyze_run

    target = source if isinstance(source, Trace) else os.fspath(source)
    result = analyze_run(
        target,
        bootstrap=bootstrap,
        seed=seed,
        window=window,
        angle_noise=angle_noise,
        omega_c=omega_c,
        skip=skip,
        plot=plot,
    )
    return TorqueStatistics.from_result(result)


def profile(
    run: RunLike,
    *,
    bin_width: float = BIN_WIDTH,
    bulk_margin: float = BULK_MARGIN,
    skip_snapshots: int = 0,
    skip: float = 0.0,
    plot: str | Path | None = None,
    vtk: str | Path | None = None,
) -> BedProfile:
    """Where the bed shears, as ``couette-dem profile``: velocity, packing and order profiles
    of the run's particle snapshots (the scene asks for them with ``output.particles_every``).

    Parameters
    ----------
    run : str or PathLike
        The run folder (or its ``Run``).
    bin_width : float
        Bin height, grain diameters.
    bulk_margin : float
        Distance of the bulk from floor, plate and walls, grain diameters.
    skip_snapshots : int
        Snapshots left out at the start.
    skip : float
        Start of the trace left out for mu_eff, s.
    plot : str or PathLike, optional
        PNG of velocity and packing fraction against height.
    vtk : str or PathLike, optional
        Folder for each snapshot as a VTK point cloud (and a ``.pvd`` collection).

    Returns
    -------
    BedProfile
        ``data`` equals ``couette-dem profile RUN --json`` with the same options.

    Raises
    ------
    ReadError
        When the folder has no particle snapshots (naming the scene key that asks for them).

    Examples
    --------
    >>> import couette_dem as cd
    >>> bed = cd.profile("bed_run")  # doctest: +SKIP
    >>> bed.z.shape == bed.v_theta.shape  # doctest: +SKIP
    True
    """
    from couette_dem.runs.profile import profile_report

    result = profile_report(
        os.fspath(run),
        bin_width_d=bin_width,
        bulk_margin=bulk_margin,
        skip=skip_snapshots,
        trace_skip=skip,
        vtk=vtk,
        plot=plot,
    )
    return BedProfile.from_result(result)


def contacts(
    run: RunLike,
    *,
    band: float | None = None,
    bootstrap: int = BOOTSTRAP,
    seed: int = 0,
    rfbm: RfbmComparison | None = DEFAULT_RFBM,
    allow_truncated_tail: bool = False,
    plot: str | Path | None = None,
    network: str | Path | None = None,
    vtk: str | Path | None = None,
) -> ContactStatistics:
    """The contact forces of a run, as ``couette-dem contacts``: normal-force distribution and
    tail, strong network, fabric, stress and torque balance, for the bed and the band under the
    plate; the snapshots are written to the folder's ``contacts.h5``.

    Parameters
    ----------
    run : str or PathLike
        The run folder (or its ``Run``), with contact snapshots (``output.contacts_every``).
    band : float, optional
        Thickness of the band under the plate's bead centres, m (default: the measured shear band).
    bootstrap, seed : int
        Resamples over snapshots of the tail-rate intervals (0: none) and their seed.
    rfbm : RfbmComparison or None
        The fiber bundles compared with (``--fbm-fibers``, ``--fbm-bundles``, ``--fbm-thresholds``,
        ``--fbm-seed``); None compares with none (``--fbm-bundles 0``).
    allow_truncated_tail : bool
        Drop a last snapshot cut short instead of stopping.
    plot, network, vtk : str or PathLike, optional
        PNG of the force distributions, PNG of the force network, VTK polydata of its contacts.

    Returns
    -------
    ContactStatistics
        ``data`` equals ``couette-dem contacts RUN --json`` with the same options.

    Raises
    ------
    ReadError
        When the folder has no contact snapshots, or a dump is malformed.

    Examples
    --------
    >>> import couette_dem as cd
    >>> forces = cd.contacts("bed_run", rfbm=None)  # doctest: +SKIP
    >>> forces.n_contacts_mean > 0  # doctest: +SKIP
    True
    """
    from couette_dem.runs.contacts import contacts_report

    result = contacts_report(
        os.fspath(run),
        band=band,
        bootstrap=bootstrap,
        seed=seed,
        rfbm=rfbm,
        allow_truncated_tail=allow_truncated_tail,
        plot=plot,
        network=network,
        vtk=vtk,
    )
    return ContactStatistics.from_result(result)


def fit(
    values: ArrayLike | str | Path,
    *,
    column: str | int | None = None,
    independent: bool = False,
    bootstrap: int = BOOTSTRAP,
    seed: int = 0,
    plot: str | Path | None = None,
) -> ShapeVerdict:
    """The shape of a column of values, as ``couette-dem fit``: eq. 2 (shifted log-normal), its
    reflection and a Gaussian fitted, and the verdict; values all <= 0 are fitted as magnitudes.

    Parameters
    ----------
    values : array_like, str or Path
        The values (1-D, finite; e.g. torques, N m), or a file of them (text, CSV, ``.npy``).
    column : str or int, optional
        Of a file with several columns: its name or 0-based index.
    independent : bool
        The values are independent draws; otherwise a time series, whose autocorrelation sets
        the effective sample size.
    bootstrap, seed : int
        Resamples of the confidence intervals (0: none) and their seed.
    plot : str or PathLike, optional
        PNG of the histogram with the fits.

    Returns
    -------
    ShapeVerdict
        For a file, ``data`` equals ``couette-dem fit FILE --json`` with the same options.

    Raises
    ------
    InputDataError
        For values that are not a 1-D array of finite numbers, or too few.

    Examples
    --------
    >>> import numpy as np
    >>> import couette_dem as cd
    >>> draws = np.random.default_rng(1).normal(1.0, 0.1, 2000)
    >>> cd.fit(draws, independent=True, bootstrap=0).preferred
    'gaussian'
    """
    from couette_dem.runs.analyses import fit_file, fit_values

    if isinstance(values, (str, os.PathLike)):
        result = fit_file(values, column=column, independent=independent, bootstrap=bootstrap, seed=seed, plot=plot)
        return ShapeVerdict.from_result(result)
    if column is not None:
        raise ConfigError("column", column, "None for values in memory (a column is chosen of a file)")
    return ShapeVerdict.from_result(
        fit_values(values, independent=independent, bootstrap=bootstrap, seed=seed, plot=plot)
    )
