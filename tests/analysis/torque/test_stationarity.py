"""End of a transient (MSER-5) and the drift test, on synthetic series of known truth.

The noise is AR(1), x_i = a x_{i-1} + e_i, of stationary standard deviation sigma. The "true
end" of a transient is where its deviation from the final level falls to one sigma: for an
exponential relaxation A exp(-t / tau), t_true = tau ln(A / sigma); for a linear ramp of slope s
that ends at t_end, t_true = t_end - sigma / s.
"""

import numpy as np
import pytest
from scipy.signal import lfilter

from couette_dem.analysis.storage import Trace
from couette_dem.analysis.torque import stationarity as st
from couette_dem.common.errors import InputDataError

DT = 1e-3  # s


def ar1(n, a, sigma, rng):
    """AR(1) noise of n samples, coefficient a, stationary standard deviation sigma."""
    e = rng.normal(0.0, sigma * np.sqrt(1.0 - a * a), n)
    e[0] = rng.normal(0.0, sigma)  # start in the stationary state
    return lfilter([1.0], [1.0, -a], e)


def test_mser_statistic_by_hand():
    y = np.array([9.0] * 5 + [1.0, 2.0, 3.0, 1.0, 3.0] * 2 + [2.0] * 45)
    stat = st.mser_statistic(y, batch=5)
    means = y.reshape(-1, 5).mean(axis=1)
    for d in (0, 1, 3):
        kept = means[d:]
        assert stat[d] == pytest.approx(np.sum((kept - kept.mean()) ** 2) / kept.size**2)
    res = st.transient_end(y, dt=0.01, t0=2.0)
    # batch means 9, 2, 2, 2, ...: only the first batch goes
    assert res["index"] == 5 and res["time"] == pytest.approx(2.05)
    assert res["mean"] == pytest.approx(2.0) and res["mser"] == pytest.approx(0.0)


@pytest.mark.parametrize("a", [0.0, 0.9])
def test_exponential_relaxation_end(a):
    """MSER-5 ends within [t_true - tau, t_true + 3 tau] for every seed, the median within
    half a tau of t_true - 0.5 tau .. t_true + tau."""
    n, tau, amp, sigma = 5000, 0.2, 10.0, 1.0
    t = np.arange(n) * DT
    t_true = tau * np.log(amp / sigma)
    found = []
    for seed in range(30):
        y = 5.0 + amp * np.exp(-t / tau) + ar1(n, a, sigma, np.random.default_rng(seed))
        res = st.transient_end(y, DT)
        assert res["method"] == "mser5" and res["batch"] == 5
        assert not res["at_search_limit"]
        found.append(res["time"])
    off = (np.array(found) - t_true) / tau
    assert off.min() >= -1.0 and off.max() <= 3.0, off
    assert -0.5 <= np.median(off) <= 1.0, np.median(off)


def test_ramp_then_plateau_end():
    """Ramp of slope s to t_end = 1.5 s: the end is found within [t_true - 1.5 u, t_true + 2 u],
    u = sigma / s = 0.2 s (the time the ramp takes to change by one sigma)."""
    n, t_end, slope, sigma = 6000, 1.5, 5.0, 1.0
    t = np.arange(n) * DT
    u = sigma / slope
    t_true = t_end - u
    found = []
    for seed in range(30):
        y = 3.0 + slope * np.clip(t_end - t, 0.0, None) + ar1(n, 0.9, sigma, np.random.default_rng(seed))
        found.append(st.transient_end(y, DT)["time"])
    off = (np.array(found) - t_true) / u
    assert off.min() >= -1.5 and off.max() <= 2.0, off
    assert abs(np.median(off)) <= 0.5


def test_stationary_series_is_barely_truncated():
    fractions = [
        st.transient_end(5.0 + ar1(5000, 0.9, 1.0, np.random.default_rng(100 + s)), DT)["truncated_fraction"]
        for s in range(100)
    ]
    assert np.percentile(fractions, 95) < 0.03
    assert max(fractions) < 0.1


def test_transient_longer_than_half_is_flagged():
    """A relaxation still far from its end at half the series: the truncation sits at the
    search limit and says so."""
    n = 2000
    t = np.arange(n) * DT
    y = 100.0 * np.exp(-t / 1.0) + ar1(n, 0.5, 0.1, np.random.default_rng(3))
    res = st.transient_end(y, DT)
    assert res["at_search_limit"]
    assert res["index"] >= 0.95 * n // 2 - 5


def test_trace_transient_end_takes_the_later():
    n = 6000
    t = (np.arange(n) + 1) * DT
    rng = np.random.default_rng(7)
    torque = -(0.1 + 0.05 * np.exp(-t / 0.05) + ar1(n, 0.8, 0.002, rng))  # ends ~0.16 s
    height = 7e-3 + 2e-4 * (1.0 - np.exp(-t / 0.3)) + ar1(n, 0.9, 2e-6, rng)  # ends ~1.4 s
    zeros = np.zeros(n)
    trace = Trace(
        data={
            "time": t,
            "theta": zeros,
            "omega": zeros,
            "deflection": zeros,
            "spring_torque": zeros,
            "contact_torque": torque,
            "plate_height": height,
        },
        attrs={"sample_rate": 1000.0},
    )
    res = st.trace_transient_end(trace)
    assert res["limited_by"] == "plate_height"
    true_height = 0.3 * np.log(2e-4 / 2e-6)
    assert true_height - 0.3 <= res["time"] <= true_height + 0.9
    assert 0.05 * np.log(0.05 / 0.002) - 0.05 <= res["torque"]["time"] <= 0.05 * np.log(25) + 0.15
    assert res["time"] == pytest.approx(t[res["index"]])


def test_a_plate_that_wanders_within_the_tolerance_does_not_set_the_transient():
    """A slow wander of the plate height (a random walk of 5 um steps per 0.1 s, ~15 um in all:
    below 1 % of a grain) would let MSER cut at its search limit; it is not counted, and the
    torque's transient sets the end. A 50 um settling is counted."""
    n = 2000
    t = (np.arange(n) + 1) * DT
    rng = np.random.default_rng(3)
    torque = -(0.15 + 0.01 * np.exp(-t / 0.1) + ar1(n, 0.8, 0.002, rng))  # ends ~0.16 s
    wander = np.repeat(np.cumsum(rng.choice([-5e-6, 5e-6], n // 100)), 100)
    zeros = np.zeros(n)

    def trace(height):
        return Trace(
            data={
                "time": t,
                "theta": zeros,
                "omega": zeros,
                "deflection": zeros,
                "spring_torque": zeros,
                "contact_torque": torque,
                "plate_height": height,
            },
            attrs={"sample_rate": 1000.0},
        )

    level = 0.0108 + wander + ar1(n, 0.9, 2e-6, rng)
    res = st.trace_transient_end(trace(level))
    assert res["limited_by"] == "torque" and res["plate_height"]["levelled_within_tolerance"]
    assert res["plate_height"]["bias"] < st.HEIGHT_TOLERANCE and res["plate_height"]["index"] == 0
    assert 0.1 * np.log(0.01 / 0.002) - 0.1 <= res["time"] <= 0.1 * np.log(5) + 0.25
    settling = level + 5e-5 * np.exp(-t / 0.2)  # 50 um, ends ~0.2 ln(50e-6 / 2e-6) = 0.64 s
    res = st.trace_transient_end(trace(settling))
    assert res["limited_by"] == "plate_height" and not res["plate_height"]["levelled_within_tolerance"]
    assert res["time"] > 0.3


# The drift test is one of equivalence: a series passes when it is shown flat within the
# tolerance. A noisy stationary series that cannot show it is "undecided", not a false alarm,
# so its power and its false passes are tested, on series of known drift.
TOL = 0.02  # the default rtol, of a series of mean ~1


def drift_pass_rate(drift, sigma, seeds, *, shape="ramp", a=0.9, n=4000, base=0, **kw):
    """Share of ``seeds`` AR(1) series (coefficient a, standard deviation sigma, mean 1) with a
    trend whose half means differ by ``drift`` (a linear ramp, or a step between the halves)
    that :func:`is_stationary` passes; and the last result."""
    trend = np.linspace(0.0, 2.0 * drift, n) if shape == "ramp" else np.r_[np.zeros(n // 2), np.full(n - n // 2, drift)]
    passed = []
    for s in range(seeds):
        res = st.is_stationary(1.0 + trend + ar1(n, a, sigma, np.random.default_rng(base + s)), **kw)
        passed.append(res["stationary"])
    return float(np.mean(passed)), res


def test_drift_quiet_series_with_a_small_real_drift_is_stationary():
    """Power: a quiet series (sigma 0.01, se of the drift ~0.08 tol) with a real drift of
    0.3 tol, many standard errors but well inside the tolerance, is shown flat within it
    (measured on these seeds: 100 %; the rule |drift| < min(3 se, tol) passed 22.5 %). So is
    the same series without drift."""
    rate, res = drift_pass_rate(0.3 * TOL, 0.01, 200)
    assert rate >= 0.99, rate
    assert res["verdict"] == "stationary" and res["bound"] < res["tolerance"]
    assert abs(res["z_score"]) > 3.0  # a drift the noise cannot explain, yet small enough
    assert drift_pass_rate(0.0, 0.01, 200, base=500)[0] == 1.0


def test_drift_above_the_tolerance_is_never_passed():
    """A drift of 1.5 tol is never passed, quiet (sigma 0.01) or noisy (sigma 0.05, se ~0.4
    tol: the rule |drift| < min(3 se, tol) passed 7.5 % of these, whenever the noise pulled
    the drift under the tolerance); nor is a ramp of 0.1 (half means 0.05 = 2.5 tol apart).
    The quiet one is shown to drift."""
    assert drift_pass_rate(1.5 * TOL, 0.05, 400, base=1000)[0] == 0.0
    assert drift_pass_rate(0.05, 0.05, 100, base=5000)[0] == 0.0
    rate, res = drift_pass_rate(1.5 * TOL, 0.01, 200)
    assert rate == 0.0
    assert res["verdict"] == "drifting"


def test_noisy_window_is_undecided_not_stationary():
    """A noisy series (sigma 0.1, se of the drift ~0.6 tol) whose drift, 0.3 tol, is inside
    the tolerance: its bound does not fit, the window is undecided, not yet stationary
    (measured on these seeds: passed 2.75 %; the rule |drift| < min(3 se, tol) passed 79 %)."""
    rate, res = drift_pass_rate(0.3 * TOL, 0.1, 400, base=2000)
    assert rate <= 0.05, rate
    assert res["se"] > 0.4 * TOL
    assert res["verdict"] == "undecided" and not res["stationary"]


def test_false_pass_rate_at_the_tolerance_is_at_most_the_level():
    """A true drift equal to the tolerance (a step between the halves, atol = 0.02, AR(1)
    noise of correlation time 19 samples against blocks of 200) is passed at most at the
    nominal one-sided level, 5 % (z = 1.734, Student t with 18 degrees of freedom), within two
    binomial standard errors of the seeds: quiet (sigma 0.02, se ~0.1 tol; measured 4.95 % of
    these 2000 seeds, white noise 4.8 %) or noisy (sigma 0.08, se ~0.45 tol; measured 3.0 %,
    the bound then also reaches -tol; the rule |drift| < min(3 se, tol) passed 51 % of these,
    all whose drift fell under the tolerance)."""
    for sigma, seeds in ((0.08, 1000), (0.02, 2000)):
        rate, res = drift_pass_rate(TOL, sigma, seeds, shape="step", base=7000, atol=TOL)
        assert rate <= 0.05 + 2.0 * np.sqrt(0.05 * 0.95 / seeds), (sigma, rate)
        if sigma == 0.02:
            assert rate >= 0.02  # the bound is not so wide that it never decides
    assert res["z"] == pytest.approx(1.734, abs=0.01) and res["alpha"] == 0.05


def test_relative_tolerance_caps_a_noisy_window():
    """Noise so large that a 10 % drift lies within 3 standard errors: the window is not shown
    flat within the relative tolerance (2 %), so it is not stationary; a loose tolerance (100 %)
    holds the drift's bound and lets it through."""
    n = 400
    y = 1.0 + np.r_[np.zeros(n // 2), np.full(n // 2, 0.1)] + ar1(n, 0.0, 2.0, np.random.default_rng(4))
    res = st.is_stationary(y)
    assert abs(res["z_score"]) < 3.0
    assert not res["stationary"]
    assert st.is_stationary(y, rtol=1.0)["stationary"]


def test_drift_numbers_and_window():
    y = np.r_[np.zeros(5000), np.ones(500), 2.0 + 0.01 * np.sin(np.arange(500))]
    res = st.is_stationary(y, window=500, atol=0.1, dt=0.01)
    assert res["n"] == 500 and res["stationary"]
    res = st.is_stationary(y, window=1000, atol=0.1, dt=0.01)
    assert res["drift"] == pytest.approx(1.0, abs=1e-3)
    assert res["drift_rate"] == pytest.approx(1.0 / 5.0, rel=1e-3)
    assert not res["stationary"]


def test_bad_input():
    with pytest.raises(InputDataError, match="too few"):
        st.transient_end(np.ones(20), DT)
    with pytest.raises(InputDataError, match="NaN"):
        st.transient_end(np.r_[np.ones(100), np.nan], DT)
    with pytest.raises(InputDataError, match="not a valid option"):
        st.transient_end(np.ones(100), DT, method="welch")
    with pytest.raises(InputDataError, match="longer than the series"):
        st.is_stationary(np.ones(100), window=200)


def test_preshear_message_says_what_held_the_bed_back():
    """The longest pre-shear ended without a steady bed: the warning names the test that held
    it back, its bound against the tolerance, and the knob that would help (a longer chunk
    for an undecided window, a longer pre-shear for a drift)."""
    from couette_dem.beds import prepare

    rng = np.random.default_rng(1)
    noisy = st.is_stationary(0.1 + ar1(400, 0.0, 0.02, rng), rtol=0.02)
    flat = st.is_stationary(7e-3 + ar1(400, 0.0, 1e-7, rng), atol=2e-5)
    ramp = st.is_stationary(7e-3 + np.linspace(0.0, 1e-4, 400) + ar1(400, 0.0, 1e-7, rng), atol=2e-5)
    assert (noisy["verdict"], flat["verdict"], ramp["verdict"]) == ("undecided", "stationary", "drifting")
    text = prepare._not_steady_message({"chunks": 3, "time": 1.5, "torque_test": noisy, "height_test": flat})
    assert "3 chunks, 1.5 s" in text and "mean |torque|" in text and "prepare.chunk_time" in text
    assert "plate height" not in text
    text = prepare._not_steady_message({"chunks": 3, "time": 1.5, "torque_test": flat, "height_test": ramp})
    assert "plate height drift 5" in text and "prepare.preshear_time" in text and "|torque|" not in text
