"""From a trace (plate angle, spring deflection) to the torque statistics of Dalton et al.

The same function serves a simulated trace and a measured 1 kHz recording.

Sign convention
---------------
Eq. 1, ``f_r = I theta'' + kappa (theta - omega0 t) = I theta'' - kappa * deflection``, is the
reaction torque of the medium on the plate; it opposes the drive, ``f_r <= 0``. Every torque
statistic and fit reported here is of the **magnitude** ``|f| = -f_r`` (N m), as the paper's
eq. 2 (``f > f0``) requires.

Derivatives
-----------
``theta'`` and ``theta''`` come from a cubic Savitzky-Golay filter (least-squares cubic over a
sliding window of ``window`` samples; uniform sampling required). The default window is the
odd number of samples closest to a tenth of the plate's natural period ``2 pi sqrt(I/kappa)``
(at least 7): that loses less than 1 % of the amplitude of ``theta''`` at the natural
frequency, while the white angle noise ``eps`` (1e-4 rad at 1 kHz in the experiment) reaches
``theta''`` multiplied by the filter's noise gain ``||c2|| / dt**2`` (reported in
``derivative``). The deflection term needs no derivative. ``eps`` is estimated from the data
(robust spread of ``theta`` minus its smoothed value) unless given.

Slips
-----
With ``sigma_v = eps ||c1|| / dt`` the velocity noise of the filter, the plate *sticks* where
``theta' < v_stick = omega0 / 2 + 3 sigma_v`` and *slips* where ``theta' > v_slip = 2 omega0 +
5 sigma_v``. A slip runs from the last stick sample before the velocity exceeds ``v_slip`` to
the first stick sample after; slips cut by the start or end of the trace are not counted. A
plate that never sticks is sliding: ``n_slips = 0`` and the static torque statistics are
``None`` (NaN in Python). ``f_s`` is ``kappa`` times the deflection at the slip's onset,
found on the raw angle (:func:`static_torques`): while stuck ``theta'' = 0``, so no derivative
enters, and the smoothed velocity, which rises up to half a window early, only brackets it.
``f_d`` is ``|f_r|`` at the
zero crossings of ``theta''`` (linear interpolation; there ``|f_r| = kappa * deflection``)
where the plate moves (``theta' > v_stick``), at least half a window away from a stick sample,
so that the kink at slip onset and arrest does not enter.

Correlation
-----------
Consecutive samples are correlated (by the filter over one window, by the dynamics over
longer). The shape of ``|f_r|`` is decided (:mod:`couette_dem.stats.shape`) on every ``window``-th
sample (independent filter noise), taken as a series: its autocorrelation time
(``autocorrelation_time``, s) makes its ``n_fit`` values worth ``effective_sample_size``
independent ones, and the decision and the moving-block bootstrap of the intervals count
those. ``f_s`` (in slip order) and ``f_d`` (in time order) are decided the same way, their
autocorrelation times in slips and points. An undecided verdict says how many more effective
samples, and for ``|f_r|`` how many more simulated seconds (``evidence["needed_time"]``), a
decision at 90 % power would need.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from couette_dem.analysis.torque import stationarity
from couette_dem.analysis.torque.friction import OMEGA_C, fit_friction_law, fit_power_law, scaled_omega_c
from couette_dem.analysis.torque.scaling import scaling
from couette_dem.analysis.torque.slip_records import measure_slips
from couette_dem.analysis.torque.slip_statistics import slips_report
from couette_dem.analysis.torque.slips import slips_and_dynamic_points
from couette_dem.analysis.torque.smoothing import check_positive, check_series, plate_derivatives
from couette_dem.analysis.torque.verdicts import distribution, fit_reaction_torque
from couette_dem.common.errors import ConfigError
from couette_dem.geometry.constants import effective_radius


def reaction_torque(acceleration, deflection, inertia: float, spring_constant: float) -> np.ndarray:
    """Eq. 1: ``f_r = I theta'' - kappa * deflection`` (N m; <= 0 when it opposes the drive).

    Parameters
    ----------
    acceleration : array_like
        ``theta''``, rad/s2.
    deflection : array_like
        Spring deflection ``omega0 t - theta``, rad.
    inertia : float
        kg m2.
    spring_constant : float
        N m/rad.
    """
    return inertia * np.asarray(acceleration) - spring_constant * np.asarray(deflection)


def analyze_arrays(
    time,
    theta,
    deflection,
    *,
    inertia: float,
    spring_constant: float,
    drive_omega: float,
    contact_torque=None,
    bootstrap: int = 200,
    seed: int = 0,
    window: int | None = None,
    angle_noise: float | None = None,
    omega_c: float | None = None,
    keep_series: bool = False,
    skip: float = 0.0,
    plate_mass: float | None = None,
    cell_radii: tuple | None = None,
) -> dict:
    """Torque statistics of one trace (eqs. 1-3), as a JSON-ready dict.

    Parameters
    ----------
    time : array_like
        Time, s; strictly increasing and uniform.
    theta : array_like
        Plate angle in the laboratory frame, rad.
    deflection : array_like
        Spring deflection ``omega0 t - theta``, rad.
    inertia : float
        Plate moment of inertia I, kg m2 (>= 0).
    spring_constant : float
        Spring constant kappa, N m/rad (> 0).
    drive_omega : float
        Motor angular velocity omega0, rad/s (> 0).
    contact_torque : array_like, optional
        Directly summed torque of the grains on the plate, N m (simulations): adds
        ``reconstruction``.
    bootstrap : int
        Bootstrap resamples for the confidence intervals of the fits.
    seed : int
        Seed of the bootstrap.
    window : int, optional
        Savitzky-Golay window, samples (odd, >= 7); default
        :func:`~couette_dem.analysis.torque.smoothing.default_window`.
    angle_noise : float, optional
        White noise of the angle, rad; default estimated from the data.
    omega_c : float, optional
        Velocity above which the power law of f_d is fitted, rad/s. Default: the paper's
        0.1 rad/s at equal plate-edge velocity, i.e. scaled by the paper's effective radius
        over the cell's (:func:`couette_dem.analysis.torque.friction.scaled_omega_c`) when ``cell_radii`` are
        given, else 0.1. Reported as ``omega_c``.
    skip : float
        Leave out the first ``skip`` seconds of the trace (from its first sample), e.g. the
        transient before the first slip; s, >= 0. The result reports it as ``skipped_s``.
    plate_mass : float, optional
        Plate mass M, kg; with ``cell_radii`` gives ``scaling`` ``mu_eff`` (see
        :func:`~couette_dem.analysis.torque.scaling.scaling`).
    cell_radii : tuple of float, optional
        Inner and outer channel radii, m.
    keep_series : bool
        Also return numpy arrays under ``"series"`` (not JSON-serialisable): ``time``,
        ``velocity``, ``acceleration``, ``reaction_torque`` (f_r, signed), the fitted
        ``fitted_reaction_torque`` magnitudes, ``slips`` (start, end indices),
        ``static_torque``, ``slip_records`` (:class:`~couette_dem.analysis.torque.slip_records.SlipRecords`),
        ``dynamic_torque`` and ``dynamic_velocity``.

    Returns
    -------
    dict
        Keys ``n_samples`` (analysed, after ``skip``), ``skipped_s``, ``sample_interval`` (s),
        ``sign_convention``, ``derivative``,
        ``reaction_torque`` (describe of |f_r|), ``n_fit`` (samples fitted, one every
        ``fit_spacing`` s), ``autocorrelation_time`` (s), ``effective_sample_size``,
        ``preferred`` (:data:`couette_dem.stats.shape.VERDICTS`), ``skew_sign``, ``evidence``,
        ``rigidity``, ``ceiling``, ``resampling``, ``lognormal``, ``reflected_lognormal``,
        ``gaussian`` (the shape of |f_r|, see :func:`couette_dem.stats.shape.compare_fits`),
        ``n_slips``, ``slips`` (:func:`.slip_statistics.slips_report`),
        ``static_torque``, ``dynamic_torque`` (each describe + fits, None where undefined),
        ``friction_law``, ``power_law`` (None when not fittable), ``reconstruction`` (with
        ``contact_torque``). Torques in N m, magnitudes.

    Raises
    ------
    InputDataError, ConfigError
        Bad arrays (NaN, non-monotonic time, too short) or parameters.
    """
    if omega_c is None:
        omega_c = scaled_omega_c(effective_radius(*cell_radii)) if cell_radii else OMEGA_C
    inertia = check_positive("inertia", inertia, allow_zero=True)
    kappa = check_positive("spring_constant", spring_constant)
    omega0 = check_positive("drive_omega", drive_omega)
    arrays, dt = _prepare(time, theta, deflection, contact_torque, skip)
    der = plate_derivatives(arrays["theta"], dt, window, angle_noise, inertia, kappa)
    f_r = reaction_torque(der.acceleration, arrays["deflection"], inertia, kappa)
    mag = -f_r
    fit = fit_reaction_torque(mag[der.inner], der.window, dt, bootstrap, seed)
    v_stick = 0.5 * omega0 + 3.0 * der.velocity_noise
    v_slip = 2.0 * omega0 + 5.0 * der.velocity_noise
    slips, f_d, v_d = slips_and_dynamic_points(der.velocity, der.acceleration, mag, der.half, v_stick, v_slip)
    records = measure_slips(
        arrays["time"],
        arrays["theta"],
        arrays["deflection"],
        der.velocity,
        slips,
        spring_constant=kappa,
        drive_omega=omega0,
        dt=dt,
        v_stick=v_stick,
        v_slip=v_slip,
        angle_noise=der.angle_noise,
        half=der.half,
    )
    f_s = records.onset_torque
    theta_ = arrays["theta"]
    result = {
        "n_samples": int(theta_.size),
        "skipped_s": skip,
        "sample_interval": dt,
        "sign_convention": "torques are magnitudes |f| = -f_r in N m (f_r <= 0 opposes the drive)",
        "derivative": der.report(inertia),
        **fit.report(),
        "n_slips": int(len(slips)),
        "slips": slips_report(records, theta_, slips, dt, v_stick, v_slip, bootstrap=bootstrap, seed=seed),
        "static_torque": distribution(f_s, bootstrap=bootstrap, seed=seed),
        "dynamic_torque": distribution(f_d, bootstrap=bootstrap, seed=seed),
        "friction_law": fit_friction_law(v_d, f_d),
        "power_law": fit_power_law(v_d, f_d, omega_c),
        "omega_c": omega_c,
        "scaling": scaling(float(np.mean(mag[der.inner])), plate_mass, cell_radii, omega0),
    }
    if contact_torque is not None:
        result["reconstruction"] = _reconstruction(mag[der.inner], -arrays["contact_torque"][der.inner])
    result = plain_numbers(result)
    if keep_series:
        result["series"] = {
            "time": arrays["time"],
            "velocity": der.velocity,
            "acceleration": der.acceleration,
            "reaction_torque": f_r,
            "fitted_reaction_torque": fit.thinned,
            "slips": slips,
            "static_torque": f_s,
            "slip_records": records,
            "dynamic_torque": f_d,
            "dynamic_velocity": v_d,
        }
    return result


def _prepare(time, theta, deflection, contact_torque, skip: float) -> tuple[dict, float]:
    """Checked float64 columns (``time``, ``theta``, ``deflection`` [, ``contact_torque``]) from
    ``skip`` seconds on, and the sampling interval (s)."""
    cols = {"theta": theta, "deflection": deflection}
    if contact_torque is not None:
        cols["contact_torque"] = contact_torque
    skip = check_positive("skip", skip, allow_zero=True)
    arrays, dt = check_series(time, **cols)
    if skip > 0:
        t = arrays["time"]
        keep = t >= t[0] + skip - 1e-9 * dt
        if np.count_nonzero(keep) == 0:
            raise ConfigError("skip", skip, f"must be shorter than the trace ({t[-1] - t[0]:g} s)")
        arrays = {k: v[keep] for k, v in arrays.items()}
    return arrays, dt


def _reconstruction(eq1: np.ndarray, contact: np.ndarray) -> dict:
    """Eq. 1 against the directly summed contact torque (both magnitudes, N m)."""
    corr = float(np.corrcoef(eq1, contact)[0, 1]) if np.std(eq1) > 0 and np.std(contact) > 0 else math.nan
    return {
        "correlation": corr,
        "relative_bias": (eq1.mean() - contact.mean()) / abs(contact.mean()) if contact.mean() else math.nan,
    }


def analyze_trace(trace, *, skip: float | Literal["auto"] = "auto", **kw) -> dict:
    """:func:`analyze_arrays` on a :class:`couette_dem.analysis.storage.Trace` (uses its contact torque).

    ``skip="auto"`` (the default) leaves out the start-up transient that MSER-5 finds in the
    trace's torque magnitude and plate height (:func:`couette_dem.analysis.torque.stationarity.trace_transient_end`,
    the later of the two), reported under ``transient``; a number of seconds overrides it.
    Other keyword arguments are passed on; ``inertia``, ``spring_constant``, ``drive_omega``,
    ``plate_mass`` and the cell's radii default to the trace's attributes.
    """
    attrs = trace.attrs
    params = {
        "inertia": attrs["moment_of_inertia"],
        "spring_constant": attrs["spring_constant"],
        "drive_omega": attrs["drive_omega"],
        "contact_torque": trace["contact_torque"],
        "plate_mass": attrs.get("plate_mass"),
        "cell_radii": (attrs["inner_radius"], attrs["outer_radius"]) if "outer_radius" in attrs else None,
    }
    params.update(kw)
    transient = None
    if skip == "auto":
        transient = stationarity.trace_transient_end(trace)
        skip = float(transient["time"] - trace["time"][0])
    result = analyze_arrays(trace["time"], trace["theta"], trace["deflection"], skip=skip, **params)
    result["transient"] = plain_numbers(_transient_report(transient)) if transient else None
    return result


def _transient_report(transient: dict) -> dict:
    keys = ("index", "time", "truncated_fraction", "at_search_limit")
    return {
        "method": "MSER-5 of |contact torque| and plate height, the later",
        "skipped_s_from": transient["time"],
        "limited_by": transient["limited_by"],
        "at_search_limit": transient["at_search_limit"],
        **{name: {k: transient[name][k] for k in keys} for name in ("torque", "plate_height")},
    }


def plain_numbers(obj):
    """The result with numpy scalars as Python numbers and NaN / inf as None (arrays kept), so
    that it compares and prints plainly; writing JSON is :mod:`couette_dem.common.jsonio`'s."""
    if isinstance(obj, dict):
        return {k: plain_numbers(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain_numbers(v) for v in obj]
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj
