"""The trace analysis against exactly solvable traces.

The reference is the spring-block model with Coulomb friction: the plate sticks until the spring
torque reaches the static level f_s, then slides against the constant kinetic torque f_k, and
sticks again when its velocity returns to zero. Between those events the motion is a harmonic
oscillation, so every quantity the analysis measures is known in closed form.
"""

import json
import math
import re

import numpy as np
import pytest

from couette_dem.analysis import storage
from couette_dem.analysis.torque import analyze as analysis
from couette_dem.analysis.torque.friction import fit_friction_law, fit_power_law, friction_law
from couette_dem.analysis.torque.slips import dynamic_points
from couette_dem.analysis.torque.smoothing import default_window, savgol_derivatives
from couette_dem.common.errors import ConfigError, InputDataError
from couette_dem.stats.timeseries import autocorrelation_time

#: plate and drive of the synthetic experiment (inertia kg m2, kappa N m/rad, omega0 rad/s)
PLATE = dict(inertia=0.03, spring_constant=2.0, drive_omega=0.03)
F_S, F_K = 0.70, 0.55  # N m


def spring_block(n_slips, *, f_s=F_S, f_k=F_K, inertia=0.03, kappa=2.0, omega0=0.03, rate=1000.0, noise=1e-4, seed=0):
    """Exact Coulomb spring-block trace with white angle noise.

    Returns time (s), noisy theta (rad), the exact friction torque of the medium (N m, <= 0)
    and the exact slip duration (s) and size (rad). The trace starts in a stick phase and ends
    half-way through the stick after the last slip.
    """
    w = math.sqrt(kappa / inertia)
    u0 = (f_s - f_k) / kappa  # deflection above the kinetic equilibrium at onset, rad
    alpha = math.atan2(u0 * w, omega0)
    t_slip = (2.0 * math.pi - 2.0 * alpha) / w  # plate velocity back to zero
    d_end = (2.0 * f_k - f_s) / kappa  # deflection at arrest (energy conservation)
    t_stick = (f_s / kappa - d_end) / omega0
    cycle = t_stick + t_slip
    t_first = 0.3 * t_stick
    t = np.arange(0.0, t_first + n_slips * cycle - 0.5 * t_stick, 1.0 / rate)
    tau = t - t_first
    k = np.floor(tau / cycle)
    ph = tau - k * cycle
    t_on = t_first + k * cycle
    in_slip = (tau >= 0) & (ph < t_slip)
    u = u0 * np.cos(w * ph) + omega0 / w * np.sin(w * ph)
    theta_slip = omega0 * t - (u + f_k / kappa)
    theta_stuck = omega0 * (t_on + t_slip) - d_end
    theta = np.where(tau < 0, omega0 * t_first - f_s / kappa, np.where(in_slip, theta_slip, theta_stuck))
    friction = np.where(in_slip, -f_k, -kappa * (omega0 * t - theta))
    noisy = theta + np.random.default_rng(seed).normal(0.0, noise, t.size)
    return t, noisy, friction, {"duration": t_slip, "size": omega0 * t_slip + 2.0 * u0}


@pytest.fixture(scope="module")
def stick_slip():
    t, theta, friction, exact = spring_block(12)
    res = analysis.analyze_arrays(
        t, theta, PLATE["drive_omega"] * t - theta, **PLATE, contact_torque=friction, bootstrap=50, seed=1
    )
    return res, exact


def test_stick_slip_levels_and_count(stick_slip):
    res, exact = stick_slip
    print(
        f"\nslips {res['n_slips']} of 12; f_s {res['static_torque']['mean']:.5f} against {F_S}; "
        f"kinetic {res['dynamic_torque']['mean']:.5f} against {F_K}"
    )
    assert res["n_slips"] == 12
    assert res["static_torque"]["n"] == 12
    assert res["static_torque"]["mean"] == pytest.approx(F_S, rel=0.02)
    assert res["dynamic_torque"]["mean"] == pytest.approx(F_K, rel=0.02)
    # one value per slip, each close: the 2 % holds slip by slip, not only on average
    assert res["static_torque"]["std"] < 0.005 and res["dynamic_torque"]["std"] < 0.005
    assert res["slips"]["size"]["mean"] == pytest.approx(exact["size"], rel=0.01)
    assert res["slips"]["duration"]["mean"] == pytest.approx(exact["duration"], rel=0.02)


def test_eq1_reconstructs_the_friction(stick_slip):
    res, _ = stick_slip
    rec = res["reconstruction"]
    assert rec["correlation"] > 0.98
    assert abs(rec["relative_bias"]) < 0.01
    # |f_r| lives between the arrest level (2 f_k - f_s) and f_s
    assert 2 * F_K - F_S - 0.01 < res["reaction_torque"]["mean"] < F_S


def test_noise_level_is_measured_and_propagated(stick_slip):
    der = stick_slip[0]["derivative"]
    assert der["angle_noise"] == pytest.approx(1e-4, rel=0.1)
    # window: a tenth of the natural period 2 pi sqrt(I / kappa) = 0.770 s, odd, in samples
    assert der["window_samples"] == 77
    assert der["torque_noise"] < 0.01 * F_K


def test_json_serialisable_and_keys(stick_slip):
    res, _ = stick_slip
    text = json.dumps(res, allow_nan=False)
    back = json.loads(text)
    for key in (
        "n_samples",
        "reaction_torque",
        "lognormal",
        "gaussian",
        "preferred",
        "n_slips",
        "static_torque",
        "dynamic_torque",
        "friction_law",
        "reconstruction",
    ):
        assert key in back
    assert set(back["lognormal"]["ci"]) == {"sigma", "f0", "fbar", "skewness"}
    assert back["friction_law"] is None  # all f_d at one velocity: eq. 3 is not identifiable


def test_measured_deflection_with_its_own_noise():
    t, theta, _, _ = spring_block(6, seed=3)
    clean = theta - np.random.default_rng(3).normal(0.0, 1e-4, t.size)
    deflection = PLATE["drive_omega"] * t - clean + np.random.default_rng(4).normal(0, 1e-4, t.size)
    res = analysis.analyze_arrays(t, theta, deflection, **PLATE, bootstrap=0)
    assert res["n_slips"] == 6
    assert res["static_torque"]["mean"] == pytest.approx(F_S, rel=0.02)
    assert res["dynamic_torque"]["mean"] == pytest.approx(F_K, rel=0.02)


def test_skip_leaves_out_the_start_exactly():
    """skip = the same analysis on the trace cut at that time; a transient there is gone."""
    t, theta, _, _ = spring_block(8, seed=7)
    deflection = PLATE["drive_omega"] * t - theta
    theta_t = theta.copy()
    theta_t[:2000] += 0.02 * np.exp(-t[:2000] / 0.3)  # a start-up transient, first 2 s only
    cut = int(np.searchsorted(t, t[0] + 2.0))
    skipped = analysis.analyze_arrays(t, theta_t, PLATE["drive_omega"] * t - theta_t, **PLATE, bootstrap=0, skip=2.0)
    sliced = analysis.analyze_arrays(t[cut:], theta[cut:], deflection[cut:], **PLATE, bootstrap=0)
    assert skipped["skipped_s"] == 2.0 and skipped["n_samples"] == t.size - cut
    for key in ("reaction_torque", "static_torque", "dynamic_torque"):
        assert skipped[key] == sliced[key]
    assert skipped["n_slips"] == sliced["n_slips"]
    with pytest.raises(ConfigError, match="skip = 100.0"):
        analysis.analyze_arrays(t, theta, deflection, **PLATE, bootstrap=0, skip=100.0)
    with pytest.raises(ConfigError, match="skip = -1.0"):
        analysis.analyze_arrays(t, theta, deflection, **PLATE, bootstrap=0, skip=-1.0)


def test_sliding_regime_has_no_slips():
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 20.0, 1e-3)
    omega0 = 0.5
    velocity = omega0 * (1 + 0.2 * np.sin(2 * np.pi * 0.7 * t) + 0.1 * np.sin(2 * np.pi * 1.9 * t))
    theta = np.cumsum(velocity) * 1e-3 + rng.normal(0, 1e-4, t.size)
    res = analysis.analyze_arrays(
        t, theta, omega0 * t - theta, inertia=0.03, spring_constant=2.0, drive_omega=omega0, bootstrap=0
    )
    assert res["n_slips"] == 0
    assert res["static_torque"]["mean"] is None and res["static_torque"]["lognormal"] is None
    assert res["dynamic_torque"]["n"] > 30  # both kinds of velocity extrema are theta'' = 0
    json.dumps(res, allow_nan=False)


def test_lognormal_torque_is_recovered_end_to_end():
    """A sliding plate whose medium torque is a correlated shifted log-normal process (eq. 2
    with sigma = 0.4, f0 = 0.3 N m, fbar = 0.63 N m, correlation ~0.1 s). The deflection is set
    by eq. 1; the angle carries 1e-4 rad of noise. The analysis must find the law back, inside
    its block-bootstrap intervals."""
    from scipy import ndimage

    rng = np.random.default_rng(3)
    dt, inertia, kappa, omega0 = 1e-3, 0.03, 2.0, 0.5
    t = np.arange(0.0, 120.0, dt)
    z = ndimage.gaussian_filter1d(rng.normal(size=t.size), 50)
    truth = {"sigma": 0.4, "f0": 0.3, "fbar": 0.63}
    magnitude = truth["f0"] + (truth["fbar"] - truth["f0"]) * np.exp(truth["sigma"] * z / z.std())
    w = 2 * np.pi * 0.9
    theta = omega0 * t + 0.02 * np.sin(w * t)
    deflection = (inertia * -0.02 * w**2 * np.sin(w * t) + magnitude) / kappa
    noisy = theta + rng.normal(0.0, 1e-4, t.size)
    res = analysis.analyze_arrays(
        t, noisy, deflection, inertia=inertia, spring_constant=kappa, drive_omega=omega0, bootstrap=200, seed=0
    )
    assert res["preferred"] == "lognormal"
    assert res["n_slips"] == 0
    for key, value in truth.items():
        lo, hi = res["lognormal"]["ci"][key]
        assert lo <= value <= hi, (key, res["lognormal"])
    # the correlation is seen: z's autocorrelation is exp(-k^2 / (4 s^2)) (s = 50 samples), the
    # log-normal's (exp(sigma^2 rho) - 1) / (exp(sigma^2) - 1); its integral is the truth
    k = np.arange(-2000, 2001)
    rho = np.exp(-(k**2) / (4 * 50.0**2))
    tau_true = np.sum(np.expm1(0.4**2 * rho) / np.expm1(0.4**2)) * dt
    assert res["autocorrelation_time"] == pytest.approx(tau_true, rel=0.2)
    assert res["effective_sample_size"] == pytest.approx(res["n_fit"] * res["fit_spacing"] / tau_true, rel=0.2)


def test_reaction_torque_of_a_smooth_motion():
    """Eq. 1 on theta = A sin(w t) + omega0 t: f_r = -I A w^2 sin(w t) - kappa deflection."""
    t = np.arange(0.0, 10.0, 1e-3)
    amp, w = 0.05, 2 * np.pi * 1.3
    theta = amp * np.sin(w * t) + 0.1 * t
    deflection = 0.1 * t - theta
    dt = 1e-3
    window = default_window(dt, 0.03, 2.0)
    _, vel, acc = savgol_derivatives(theta, dt, window)
    f_r = analysis.reaction_torque(acc, deflection, 0.03, 2.0)
    exact = -0.03 * amp * w**2 * np.sin(w * t) - 2.0 * deflection
    inner = slice(window, -window)
    np.testing.assert_allclose(f_r[inner], exact[inner], atol=0.02 * 0.03 * amp * w**2)
    velocity = amp * w * np.cos(w * t) + 0.1
    np.testing.assert_allclose(vel[inner], velocity[inner], atol=1e-4 * amp * w)


def test_friction_law_refit():
    """Eq. 3 with the paper's values, sampled over 3 decades of velocity with noise."""
    rng = np.random.default_rng(6)
    truth = {"f0": 0.63, "gamma": 0.19, "w_f": 0.043}
    v = 10 ** rng.uniform(-3, 0.5, 400)
    f_d = friction_law(v, **truth) + rng.normal(0, 0.003, v.size)
    fit = fit_friction_law(v, f_d)
    print("\neq. 3 refit: " + ", ".join(f"{k} {fit[k]:.5f} {fit['ci'][k]}" for k in truth))
    for key, value in truth.items():
        lo, hi = fit["ci"][key]
        assert lo <= value <= hi, (key, fit)
        assert hi - lo < 0.2 * value  # informative intervals, not just wide ones
    assert fit["residual_std"] == pytest.approx(0.003, rel=0.15)
    assert fit_friction_law(v[:5], f_d[:5]) is None


def test_power_law_exponent():
    rng = np.random.default_rng(7)
    v = 10 ** rng.uniform(-1, 0.5, 200)
    f_d = 0.8 * v**1.9 * np.exp(rng.normal(0, 0.02, v.size))
    fit = fit_power_law(np.r_[v, 0.01 * v], np.r_[f_d, f_d], omega_c=0.1, f0=0.0)
    assert fit["n_points"] == 200
    assert fit["exponent"] == pytest.approx(1.9, abs=4 * fit["exponent_std"] + 0.01)
    assert fit["prefactor"] == pytest.approx(0.8, rel=0.05)


def test_autocorrelation_time_of_ar1():
    rng = np.random.default_rng(8)
    phi = 0.9
    x = np.empty(200_000)
    x[0] = 0.0
    e = rng.normal(size=x.size)
    for i in range(1, x.size):  # small loop, exact AR(1)
        x[i] = phi * x[i - 1] + e[i]
    assert autocorrelation_time(x) == pytest.approx((1 + phi) / (1 - phi), rel=0.1)


def test_analyze_trace_reads_attributes(tmp_path):
    t, theta, friction, _ = spring_block(4, noise=0.0)
    omega0 = PLATE["drive_omega"]
    data = {
        "time": t,
        "theta": theta,
        "omega": np.gradient(theta, t),
        "deflection": omega0 * t - theta,
        "spring_torque": 2.0 * (omega0 * t - theta),
        "contact_torque": friction,
        "plate_height": np.zeros_like(t),
    }
    attrs = {"moment_of_inertia": 0.03, "spring_constant": 2.0, "drive_omega": omega0, "sample_rate": 1000.0}
    storage.write_trace(tmp_path / "trace.h5", data, attrs)
    res = analysis.analyze_trace(storage.read_trace(tmp_path), bootstrap=0)
    assert res["n_slips"] == 4
    assert res["reconstruction"]["correlation"] > 0.98
    assert res["static_torque"]["mean"] == pytest.approx(F_S, rel=0.02)


def _shorten(n):
    def change(d):
        for key in ("time", "theta", "deflection"):
            d[key] = d[key][:n]

    return change


def _set(key, index, value):
    def change(d):
        d[key][index] = value(d) if callable(value) else value

    return change


@pytest.mark.parametrize(
    "change, error, fragment",
    [
        (_set("theta", 100, np.nan), InputDataError, "'theta': 1 NaN"),
        (_set("time", 50, lambda d: d["time"][48]), InputDataError, "not strictly increasing at sample 50"),
        (_set("time", slice(500, None), lambda d: d["time"][500:] + 0.01), InputDataError, "not uniformly sampled"),
        (lambda d: d.update(inertia=-1.0), ConfigError, "inertia = -1.0"),
        (lambda d: d.update(spring_constant=0.0), ConfigError, "spring_constant"),
        (lambda d: d.update(window=8), ConfigError, "window = 8"),
        (_shorten(10), InputDataError, "too few samples"),
        (_shorten(200), InputDataError, "77-sample derivative window"),
        (_shorten(300), InputDataError, "too few samples for a fit of |f_r|"),
    ],
)
def test_bad_input(change, error, fragment):
    t = np.arange(0.0, 2.0, 1e-3)
    args = {"time": t.copy(), "theta": 0.01 * t, "deflection": 0.02 * t, **PLATE}
    change(args)
    with pytest.raises(error, match=re.escape(fragment)):
        analysis.analyze_arrays(args.pop("time"), args.pop("theta"), args.pop("deflection"), bootstrap=0, **args)


@pytest.mark.parametrize("seed", range(1, 6))
@pytest.mark.parametrize("omega0", [0.01, 0.1])
def test_slip_count_is_exact_for_every_noise_draw(seed, omega0):
    t, theta, _, _ = spring_block(5, omega0=omega0, seed=seed)
    plate = dict(PLATE, drive_omega=omega0)
    res = analysis.analyze_arrays(t, theta, omega0 * t - theta, **plate, bootstrap=0)
    assert res["n_slips"] == 5
    assert res["static_torque"]["mean"] == pytest.approx(F_S, rel=0.02)
    assert res["dynamic_torque"]["mean"] == pytest.approx(F_K, rel=0.02)


def test_dynamic_points_interpolate_each_zero_once():
    acc = np.array([1.0, 0.0, -1.0, -2.0, 1.0, 2.0])
    vel = np.arange(6.0) + 1.0
    moving = np.array([True, True, True, True, True, False])
    f_d, v = dynamic_points(acc, vel, 10.0 * vel, moving)
    np.testing.assert_allclose(v, [2.0, 4.0 + 2.0 / 3.0])  # exact zero, then a crossing
    np.testing.assert_allclose(f_d, 10.0 * v)
    moving[3] = False  # a crossing touching a still sample does not count
    assert dynamic_points(acc, vel, 10.0 * vel, moving)[1].tolist() == [2.0]


@pytest.mark.parametrize("omega0", [0.001, 0.003, 0.01, 0.03, 0.1, 0.3])
def test_static_torque_is_unbiased_at_every_drive(omega0):
    """f_s is kappa times the deflection at the onset: on the exact trace it is F_S whatever the
    drive (the largest smoothed |f_r| before the slip was low by up to kappa omega0 W dt / 2,
    -1 % at 0.1 rad/s, and read as velocity weakening)."""
    t, theta, _, _ = spring_block(6, omega0=omega0, noise=0.0)
    res = analysis.analyze_arrays(
        t,
        theta,
        omega0 * t - theta,
        inertia=0.03,
        spring_constant=2.0,
        drive_omega=omega0,
        bootstrap=0,
        keep_series=True,
    )
    f_s = res["series"]["static_torque"]
    assert f_s.size == 6
    assert np.max(np.abs(f_s / F_S - 1.0)) < 2e-3


def test_static_torque_with_the_experiments_angle_noise():
    """1e-4 rad of white angle noise (the paper's): f_s within 0.5 % at 0.001-0.1 rad/s."""
    for omega0 in (0.001, 0.01, 0.1):
        t, theta, _, _ = spring_block(6, omega0=omega0, noise=1e-4, seed=3)
        res = analysis.analyze_arrays(
            t,
            theta,
            omega0 * t - theta,
            inertia=0.03,
            spring_constant=2.0,
            drive_omega=omega0,
            bootstrap=0,
            keep_series=True,
        )
        assert abs(res["series"]["static_torque"].mean() / F_S - 1.0) < 5e-3, omega0


def test_effective_sample_size_of_white_torque_noise_is_the_sample_count():
    """A sliding plate whose spring torque is white noise: the fitted samples are independent,
    so their effective number is their number (the old n / (2 tau) gave half)."""
    rng = np.random.default_rng(12)
    t = np.arange(0.0, 20.0, 1e-3)
    deflection = 0.3 + 0.01 * rng.standard_normal(t.size)
    theta = 0.5 * t - deflection
    res = analysis.analyze_arrays(
        t, theta, deflection, inertia=0.0, spring_constant=2.0, drive_omega=0.5, bootstrap=0, window=7
    )
    assert res["effective_sample_size"] == pytest.approx(res["n_fit"], rel=0.1)
    assert res["autocorrelation_time"] == pytest.approx(res["fit_spacing"], rel=0.1)
    assert res["preferred"] == "gaussian"


def test_omega_c_defaults_to_the_papers_at_equal_plate_edge_velocity():
    t, theta, _, _ = spring_block(3, noise=0.0)
    res = analysis.analyze_arrays(
        t, theta, PLATE["drive_omega"] * t - theta, **PLATE, bootstrap=0, plate_mass=1.0, cell_radii=(0.03, 0.05)
    )
    r_eff = (2 / 3) * (0.05**3 - 0.03**3) / (0.05**2 - 0.03**2)
    paper = (2 / 3) * (0.18**3 - 0.10**3) / (0.18**2 - 0.10**2)
    assert res["omega_c"] == pytest.approx(0.1 * paper / r_eff)
    unscaled = analysis.analyze_arrays(t, theta, PLATE["drive_omega"] * t - theta, **PLATE, bootstrap=0)
    assert unscaled["omega_c"] == 0.1


def test_a_short_correlated_trace_is_undecided_and_says_how_long_to_run():
    """Like the demo: a sliding plate with a slowly varying Gaussian torque (~0.2 s correlation),
    2 s long: too few effective samples for any verdict, and the time a decision needs is
    the missing effective samples at the measured autocorrelation time."""
    from scipy import ndimage

    rng = np.random.default_rng(21)
    t = np.arange(0.0, 2.0, 1e-3)
    z = ndimage.gaussian_filter1d(rng.normal(size=t.size), 60)
    deflection = (0.15 + 0.005 * z / z.std()) / 2.0
    res = analysis.analyze_arrays(
        t, 0.1 * t - deflection, deflection, inertia=0.0, spring_constant=2.0, drive_omega=0.1, bootstrap=0, window=13
    )
    assert res["preferred"] == "undecided"
    ev = res["evidence"]
    tau = max(res["autocorrelation_time"], ev["score_autocorrelation_time"] * res["fit_spacing"])
    assert ev["needed_time"] == pytest.approx(ev["needed_effective_samples"] * tau, rel=1e-6)
    assert ev["needed_time"] > 2.0
