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
``None`` (NaN in Python). ``f_s`` is the largest ``|f_r|`` from the end of the previous slip
(or the start of the trace) to the first sample above ``v_slip``. ``f_d`` is ``|f_r|`` at the
zero crossings of ``theta''`` (linear interpolation; there ``|f_r| = kappa * deflection``)
where the plate moves (``theta' > v_stick``), at least half a window away from a stick sample,
so that the kink at slip onset and arrest does not enter.

Correlation
-----------
Consecutive samples are correlated (by the filter over one window, by the dynamics over
longer). The distribution fits of ``|f_r|`` use every ``window``-th sample (independent
noise) and a moving-block bootstrap with blocks of twice the integrated autocorrelation time
of that series; ``effective_sample_size`` is its length over that block.
"""

import math

import numpy as np
from scipy import optimize, signal, special

from . import stats
from .errors import ConfigError, InputDataError

POLYORDER = 3
MIN_WINDOW = 7
MAX_WINDOW = 1001
#: fewest (f_d, v) points for the friction law and the power law
MIN_LAW_POINTS = 10
#: default critical velocity above which the power law of f_d is fitted, rad/s (paper: ~0.1)
OMEGA_C = 0.1


# ---------------------------------------------------------------- input checks and filter
def _check_positive(name, value, allow_zero=False):
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, value, "must be a number") from None
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise ConfigError(name, value, ">= 0 required" if allow_zero else "> 0 required")
    return value


def check_series(time, **columns):
    """Validate equal-length finite 1-D arrays with strictly increasing, uniform ``time``.

    Returns the arrays as float64 and the sampling interval (s). Uniform means every interval
    within 5 % of the mean one (Savitzky-Golay assumes a uniform grid).
    """
    time = np.asarray(time, dtype=np.float64)
    out = {}
    for name, arr in {"time": time, **columns}.items():
        arr = np.asarray(arr, dtype=np.float64)
        if arr.ndim != 1 or arr.size != time.size:
            raise InputDataError(f"column {name!r} has shape {arr.shape}, expected ({time.size},)")
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise InputDataError(
                f"column {name!r}: {bad.size} NaN or infinite values (first at sample {bad[0]})"
            )
        out[name] = arr
    if time.size < 3 * MIN_WINDOW:
        raise InputDataError(f"too few samples: {time.size}, at least {3 * MIN_WINDOW} needed")
    steps = np.diff(time)
    back = np.flatnonzero(steps <= 0)
    if back.size:
        i = back[0] + 1
        raise InputDataError(
            f"column 'time' is not strictly increasing at sample {i} "
            f"({float(time[i - 1])} s then {float(time[i])} s)"
        )
    dt = float(np.mean(steps))
    off = np.flatnonzero(np.abs(steps - dt) > 0.05 * dt)
    if off.size:
        i = off[0] + 1
        raise InputDataError(
            f"column 'time' is not uniformly sampled: interval {float(steps[off[0]]):.6g} s at "
            f"sample {i}, mean {dt:.6g} s (resample to a uniform grid first)"
        )
    return out, dt


def default_window(dt, inertia, spring_constant):
    """Odd window (samples) nearest a tenth of the natural period 2 pi sqrt(I/kappa); >= 7.

    Parameters
    ----------
    dt : float
        Sampling interval, s.
    inertia : float
        Plate moment of inertia, kg m2.
    spring_constant : float
        Spring constant, N m/rad.
    """
    period = 2.0 * math.pi * math.sqrt(inertia / spring_constant)
    n = int(round(0.1 * period / dt))
    n += 1 - n % 2
    return int(min(max(n, MIN_WINDOW), MAX_WINDOW))


def savgol_derivatives(theta, dt, window):
    """Smoothed angle, velocity and acceleration by a cubic Savitzky-Golay filter.

    Parameters
    ----------
    theta : numpy.ndarray
        Plate angle, rad, uniformly sampled.
    dt : float
        Sampling interval, s.
    window : int
        Odd window length, samples.

    Returns
    -------
    tuple of numpy.ndarray
        ``theta`` (rad), ``theta'`` (rad/s), ``theta''`` (rad/s2).
    """
    kw = dict(window_length=window, polyorder=POLYORDER, delta=dt, mode="interp")
    return (
        signal.savgol_filter(theta, deriv=0, **kw),
        signal.savgol_filter(theta, deriv=1, **kw),
        signal.savgol_filter(theta, deriv=2, **kw),
    )


def noise_gains(window, dt):
    """White-noise gains of the filter: (velocity, acceleration) noise per rad of angle noise.

    Returns ``||c1|| / dt`` (1/s) and ``||c2|| / dt**2`` (1/s2).
    """
    c1 = signal.savgol_coeffs(window, POLYORDER, deriv=1, use="dot")
    c2 = signal.savgol_coeffs(window, POLYORDER, deriv=2, use="dot")
    return float(np.linalg.norm(c1) / dt), float(np.linalg.norm(c2) / dt**2)


def estimate_angle_noise(theta, theta_smooth, window):
    """White angle noise (rad) from the residual of the smoothing, robust to slip edges.

    For white noise of std ``eps`` the residual has variance ``eps**2 (1 - c0)``, c0 being the
    central smoothing coefficient; the spread is the normalised median absolute deviation.
    """
    c0 = signal.savgol_coeffs(window, POLYORDER, deriv=0, use="dot")[window // 2]
    res = theta - theta_smooth
    mad = np.median(np.abs(res - np.median(res)))
    return float(1.4826 * mad / math.sqrt(1.0 - c0))


def reaction_torque(acceleration, deflection, inertia, spring_constant):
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


# ---------------------------------------------------------------- slips, f_s, f_d
def detect_slips(velocity, v_stick, v_slip):
    """Slips as (start, end) sample indices; see the module docstring for the rule.

    Parameters
    ----------
    velocity : numpy.ndarray
        ``theta'``, rad/s.
    v_stick, v_slip : float
        Thresholds, rad/s, ``v_stick < v_slip``.

    Returns
    -------
    numpy.ndarray of int, shape (n_slips, 2)
        ``start`` is the last stick sample before the slip, ``end`` the first one after.
    """
    stick = np.flatnonzero(velocity < v_stick)
    fast = velocity > v_slip
    edges = np.diff(fast.astype(np.int8))
    run_starts = np.flatnonzero(edges == 1) + 1
    if fast[0]:
        run_starts = np.r_[0, run_starts]
    if stick.size == 0 or run_starts.size == 0:
        return np.empty((0, 2), dtype=int)
    before = np.searchsorted(stick, run_starts) - 1
    after = np.searchsorted(stick, run_starts)
    ok = (before >= 0) & (after < stick.size)
    pairs = np.column_stack([stick[before[ok]], stick[after[ok]]])
    return np.unique(pairs, axis=0) if pairs.size else np.empty((0, 2), dtype=int)


def static_torques(magnitude, velocity, slips, v_slip, begin=0):
    """``f_s`` of each slip: max ``|f_r|`` from the previous slip's end to the first fast sample.

    ``begin`` is where the search for the first slip starts (past the filter's edge samples).
    Returns ``(f_s, index)`` arrays (N m, sample index of the maximum).
    """
    values, where = [], []
    prev_end = begin
    for start, end in slips:
        fast = np.flatnonzero(velocity[start:end] > v_slip)
        stop = start + (fast[0] if fast.size else 0) + 1
        k = prev_end + int(np.argmax(magnitude[prev_end:stop]))
        values.append(magnitude[k])
        where.append(k)
        prev_end = end
    return np.asarray(values, dtype=float), np.asarray(where, dtype=int)


def dynamic_points(acceleration, velocity, magnitude, moving):
    """Zero crossings of ``theta''`` inside ``moving``; returns ``(f_d, v)`` (N m, rad/s)."""
    a0, a1 = acceleration[:-1], acceleration[1:]
    cross = np.flatnonzero((a0 * a1 < 0) & moving[:-1] & moving[1:])
    exact = np.flatnonzero((acceleration == 0) & moving)
    w = a0[cross] / (a0[cross] - a1[cross])
    f_d = np.r_[magnitude[cross] + w * (magnitude[cross + 1] - magnitude[cross]), magnitude[exact]]
    v = np.r_[velocity[cross] + w * (velocity[cross + 1] - velocity[cross]), velocity[exact]]
    order = np.argsort(np.r_[cross + w, exact])
    return f_d[order], v[order]


# ---------------------------------------------------------------- friction laws
def friction_law(v, f0, gamma, w_f):
    """Eq. 3: ``f_d(v) = f0 + gamma (v - 2 w_f ln(1 + v / w_f))``.

    Parameters
    ----------
    v : array_like
        Plate velocity, rad/s (>= 0).
    f0 : float
        N m.
    gamma : float
        N m s/rad.
    w_f : float
        rad/s.
    """
    v = np.asarray(v, dtype=float)
    return f0 + gamma * (v - 2.0 * w_f * np.log1p(v / w_f))


def fit_friction_law(v, f_d, *, confidence=0.95):
    """Least-squares fit of eq. 3 to ``f_d`` (N m) against ``v`` (rad/s).

    Returns ``None`` when it cannot be fitted: fewer than :data:`MIN_LAW_POINTS` points with
    ``v > 0``, a velocity range under one decade, or no convergence. Otherwise a dict with
    ``f0`` (N m), ``gamma`` (N m s/rad), ``w_f`` (rad/s), ``ci`` (normal-approximation
    intervals from the covariance at ``confidence``), ``residual_std`` (N m), ``n_points``.
    """
    v = np.asarray(v, dtype=float)
    f_d = np.asarray(f_d, dtype=float)
    keep = np.isfinite(v) & np.isfinite(f_d) & (v > 0)
    v, f_d = v[keep], f_d[keep]
    if v.size < MIN_LAW_POINTS or v.max() < 10.0 * v.min():
        return None
    vmed = float(np.median(v))
    p0 = [float(np.median(f_d[v <= vmed])), 1.0, 0.3 * vmed]
    p0[1] = max(float(np.ptp(f_d) / np.ptp(v)), 1e-12) if np.ptp(v) > 0 else 1.0
    try:
        popt, pcov = optimize.curve_fit(
            friction_law, v, f_d, p0=p0,
            bounds=([-np.inf, 0.0, 1e-6 * v.min()], [np.inf, np.inf, 10.0 * v.max()]),
            maxfev=20000,
        )
    except (RuntimeError, ValueError, optimize.OptimizeWarning):
        return None
    err = np.sqrt(np.clip(np.diag(pcov), 0.0, np.inf))
    if not np.all(np.isfinite(err)):
        return None
    z = float(special.ndtri(0.5 + 0.5 * confidence))
    names = ("f0", "gamma", "w_f")
    res = f_d - friction_law(v, *popt)
    return {
        **{k: float(p) for k, p in zip(names, popt)},
        "ci": {k: [float(p - z * e), float(p + z * e)] for k, p, e in zip(names, popt, err)},
        "residual_std": float(np.std(res, ddof=3)),
        "n_points": int(v.size),
    }


def fit_power_law(v, f_d, omega_c=OMEGA_C):
    """Exponent beta of ``f_d = A v**beta`` for ``v > omega_c`` (log-log least squares).

    Returns ``None`` with fewer than :data:`MIN_LAW_POINTS` points above ``omega_c`` or a range
    of v under a factor 2; else ``exponent``, ``exponent_std``, ``prefactor`` (N m (s/rad)^beta),
    ``omega_c`` (rad/s), ``n_points``.
    """
    v = np.asarray(v, dtype=float)
    f_d = np.asarray(f_d, dtype=float)
    keep = (v > omega_c) & (f_d > 0)
    if keep.sum() < MIN_LAW_POINTS or v[keep].max() < 2.0 * v[keep].min():
        return None
    lv, lf = np.log(v[keep]), np.log(f_d[keep])
    (beta, lna), cov = np.polyfit(lv, lf, 1, cov=True)
    return {
        "exponent": float(beta),
        "exponent_std": float(math.sqrt(max(cov[0, 0], 0.0))),
        "prefactor": float(math.exp(lna)),
        "omega_c": float(omega_c),
        "n_points": int(keep.sum()),
    }


# ---------------------------------------------------------------- correlation
def autocorrelation_time(x):
    """Integrated autocorrelation time (samples) with Sokal's self-consistent window (c = 5)."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    n = x.size
    if n < 4 or not np.any(x):
        return 1.0
    size = 1 << (2 * n - 1).bit_length()
    spec = np.fft.rfft(x, size)
    acf = np.fft.irfft(spec * np.conj(spec), size)[:n]
    acf /= acf[0]
    tau = 2.0 * np.cumsum(acf) - 1.0
    m = np.arange(n)
    window = np.flatnonzero(m >= 5.0 * tau)
    tau_int = tau[window[0]] if window.size else tau[-1]
    return float(max(tau_int, 1.0))


# ---------------------------------------------------------------- the analysis
def _summary(values):
    d = stats.describe(values)
    return {"n": d["n"], "mean": d["mean"], "std": d["std"], "skewness": d["skewness"]}


def _distribution(values, *, bootstrap, seed, block=None):
    """describe() plus compare_fits() when there are enough values, else fits set to None."""
    out = _summary(values)
    if len(values) >= stats.MIN_SAMPLES and np.ptp(values) > 0:
        fits = stats.compare_fits(values, bootstrap=bootstrap, seed=seed, block=block)
        out.update(lognormal=fits["lognormal"], gaussian=fits["gaussian"],
                   preferred=fits["preferred"])
    else:
        out.update(lognormal=None, gaussian=None, preferred=None)
    return out


def analyze_arrays(time, theta, deflection, *, inertia, spring_constant, drive_omega,
                   contact_torque=None, bootstrap=200, seed=0, window=None, angle_noise=None,
                   omega_c=OMEGA_C, keep_series=False, skip=0.0):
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
        Savitzky-Golay window, samples (odd, >= 7); default :func:`default_window`.
    angle_noise : float, optional
        White noise of the angle, rad; default estimated from the data.
    omega_c : float
        Velocity above which the power law of f_d is fitted, rad/s.
    skip : float
        Leave out the first ``skip`` seconds of the trace (from its first sample), e.g. the
        transient before the first slip; s, >= 0. The result reports it as ``skipped_s``.
    keep_series : bool
        Also return numpy arrays under ``"series"`` (not JSON-serialisable): ``time``,
        ``velocity``, ``acceleration``, ``reaction_torque`` (f_r, signed), the fitted
        ``fitted_reaction_torque`` magnitudes, ``slips`` (start, end indices),
        ``static_torque``, ``dynamic_torque`` and ``dynamic_velocity``.

    Returns
    -------
    dict
        Keys ``n_samples`` (analysed, after ``skip``), ``skipped_s``, ``sample_interval`` (s), ``sign_convention``, ``derivative``,
        ``reaction_torque`` (describe of |f_r|), ``n_fit`` (samples fitted),
        ``autocorrelation_time`` (s), ``effective_sample_size``, ``lognormal``,
        ``gaussian``, ``preferred`` (fits of |f_r|), ``n_slips``, ``slips``,
        ``static_torque``, ``dynamic_torque`` (each describe + fits, None where undefined),
        ``friction_law``, ``power_law`` (None when not fittable), ``reconstruction`` (with
        ``contact_torque``). Torques in N m, magnitudes.

    Raises
    ------
    InputDataError, ConfigError
        Bad arrays (NaN, non-monotonic time, too short) or parameters.
    """
    inertia = _check_positive("inertia", inertia, allow_zero=True)
    kappa = _check_positive("spring_constant", spring_constant)
    omega0 = _check_positive("drive_omega", drive_omega)
    cols = {"theta": theta, "deflection": deflection}
    if contact_torque is not None:
        cols["contact_torque"] = contact_torque
    skip = _check_positive("skip", skip, allow_zero=True)
    arrays, dt = check_series(time, **cols)
    if skip > 0:
        t = arrays["time"]
        keep = t >= t[0] + skip - 1e-9 * dt
        if np.count_nonzero(keep) == 0:
            raise ConfigError("skip", skip, f"must be shorter than the trace ({t[-1] - t[0]:g} s)")
        arrays = {k: v[keep] for k, v in arrays.items()}
    theta, deflection = arrays["theta"], arrays["deflection"]
    n = theta.size

    if window is None:
        window = default_window(dt, inertia, kappa)
        if window > n // 3:
            raise InputDataError(
                f"too few samples: {n}, the default {window}-sample derivative window (a tenth "
                f"of the natural period 2 pi sqrt(I/kappa)) needs at least {3 * window}"
            )
    window = int(window)
    if window < MIN_WINDOW or window % 2 == 0 or window > n // 3:
        raise ConfigError("window", window, f"an odd number of samples in [{MIN_WINDOW}, {n // 3}]")
    smooth, vel, acc = savgol_derivatives(theta, dt, window)
    if angle_noise is None:
        angle_noise = estimate_angle_noise(theta, smooth, window)
    angle_noise = _check_positive("angle_noise", angle_noise, allow_zero=True)
    gain_v, gain_a = noise_gains(window, dt)
    sigma_v = angle_noise * gain_v
    v_stick = 0.5 * omega0 + 3.0 * sigma_v
    v_slip = 2.0 * omega0 + 5.0 * sigma_v

    f_r = reaction_torque(acc, deflection, inertia, kappa)
    mag = -f_r
    half = window // 2
    inner = slice(half, n - half)  # drop the filter's edge samples

    # |f_r| distribution: every window-th sample, block bootstrap over its correlation time
    thinned = mag[inner][::window]
    if thinned.size < stats.MIN_SAMPLES:
        raise InputDataError(
            f"too few samples for a fit of |f_r|: {n} samples with a {window}-sample window "
            f"leave {thinned.size} independent ones, at least {stats.MIN_SAMPLES} needed "
            f"(record longer or choose a smaller window)"
        )
    tau = autocorrelation_time(thinned)
    block = int(min(max(1, math.ceil(2.0 * tau)), max(1, thinned.size // 5)))
    fr = _distribution(thinned, bootstrap=bootstrap, seed=seed, block=block)

    slips = detect_slips(vel, v_stick, v_slip)
    f_s, _ = static_torques(mag, vel, slips, v_slip, begin=half)
    moving = vel > v_stick
    if slips.size:
        # keep half a window clear of any stick sample (the kink at onset and arrest)
        stuck = np.convolve((~moving).astype(float), np.ones(2 * half + 1), mode="same") > 0
        moving &= ~stuck
    moving[:half] = False
    moving[n - half:] = False
    f_d, v_d = dynamic_points(acc, vel, mag, moving)

    result = {
        "n_samples": int(n),
        "skipped_s": skip,
        "sample_interval": dt,
        "sign_convention": "torques are magnitudes |f| = -f_r in N m (f_r <= 0 opposes the drive)",
        "derivative": {
            "method": "savitzky-golay",
            "polyorder": POLYORDER,
            "window_samples": window,
            "window_s": window * dt,
            "angle_noise": angle_noise,
            "velocity_noise": sigma_v,
            "torque_noise": inertia * angle_noise * gain_a,
        },
        "reaction_torque": {k: fr[k] for k in ("mean", "std", "skewness")},
        "n_fit": int(thinned.size),
        "autocorrelation_time": tau * window * dt,
        "effective_sample_size": float(thinned.size / max(2.0 * tau, 1.0)),
        "lognormal": fr["lognormal"],
        "gaussian": fr["gaussian"],
        "preferred": fr["preferred"],
        "n_slips": int(len(slips)),
        "slips": {
            "v_stick": v_stick,
            "v_slip": v_slip,
            "size": _summary(theta[slips[:, 1]] - theta[slips[:, 0]]),
            "duration": _summary(dt * (slips[:, 1] - slips[:, 0])),
        },
        "static_torque": _distribution(f_s, bootstrap=bootstrap, seed=seed),
        "dynamic_torque": _distribution(f_d, bootstrap=bootstrap, seed=seed),
        "friction_law": fit_friction_law(v_d, f_d),
        "power_law": fit_power_law(v_d, f_d, omega_c),
    }
    result["reaction_torque"]["n"] = int(n - 2 * half)
    if contact_torque is not None:
        ct = -arrays["contact_torque"][inner]
        m = mag[inner]
        corr = float(np.corrcoef(m, ct)[0, 1]) if np.std(m) > 0 and np.std(ct) > 0 else math.nan
        result["reconstruction"] = {
            "correlation": corr,
            "relative_bias": (m.mean() - ct.mean()) / abs(ct.mean()) if ct.mean() else math.nan,
        }
    result = to_json(result)
    if keep_series:
        result["series"] = {
            "time": arrays["time"], "velocity": vel, "acceleration": acc, "reaction_torque": f_r,
            "fitted_reaction_torque": thinned,
            "slips": slips, "static_torque": f_s, "dynamic_torque": f_d, "dynamic_velocity": v_d,
        }
    return result


def analyze_trace(trace, **kw):
    """:func:`analyze_arrays` on a :class:`couette_dem.storage.Trace` (uses its contact torque).

    Keyword arguments are passed on; ``inertia``, ``spring_constant``, ``drive_omega`` default
    to the trace's attributes.
    """
    attrs = trace.attrs
    params = {
        "inertia": attrs["moment_of_inertia"],
        "spring_constant": attrs["spring_constant"],
        "drive_omega": attrs["drive_omega"],
        "contact_torque": trace["contact_torque"],
    }
    params.update(kw)
    return analyze_arrays(trace["time"], trace["theta"], trace["deflection"], **params)


def to_json(obj):
    """Recursively turn numpy scalars into Python numbers and NaN / inf into None."""
    if isinstance(obj, dict):
        return {k: to_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_json(v) for v in obj]
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj
