"""Fiber bundle models: ELS against Daniels/Smith and brute force, RFBM against the plain-Python
loop and its conservation law, reproducibility, burst exponent, Fig. 3, healing, bad SPECs."""

import functools
import math

import numpy as np
import pytest
from scipy import optimize, special, stats

from couette_dem.common.errors import ConfigError, InputDataError
from couette_dem.fbm import (
    daniels_asymptotics,
    drive_with_healing,
    els_cascade,
    els_strength,
    figure3,
    fit_burst_exponent,
    fit_load_tail,
    parse_thresholds,
    rfbm_run,
    run_bundles,
    smith_mean,
)
from couette_dem.fbm import reference as ref
from couette_dem.fbm.rfbm import load_step
from couette_dem.fbm.thresholds import STREAM_SHARING, USES_ISF, bundle_uniforms, stream_key

# ---------------------------------------------------------------- thresholds and streams


def test_closed_forms_match_scipy():
    u = np.concatenate([np.geomspace(1e-300, 1e-3, 300), np.linspace(0.001, 0.999, 999)])
    for spec in (
        "uniform:low=0.5,high=2",
        "exponential:scale=2,loc=0.1",
        "weibull:shape=1.5,scale=3",
        "weibull:shape=2,scale=3",
        "gumbel:loc=1,scale=0.2",
        "gumbel_min:loc=1,scale=0.3",
        "lognormal:sigma=0.7,scale=2",
    ):
        d = parse_thresholds(spec)
        expected = d.frozen.isf(u) if d.family in USES_ISF else d.frozen.ppf(u)
        np.testing.assert_allclose(d.from_uniform(u), expected, rtol=1e-12, atol=1e-12)
        assert parse_thresholds(d.spec).params == d.params
        # the drawn thresholds follow the distribution
        x = d.draw(3, 0, 20, 1000).ravel()
        assert stats.kstest(x, d.frozen.cdf).pvalue > 1e-3


def test_draw_is_the_closed_form_of_the_same_uniforms_in_place():
    for spec in (
        "uniform:low=-1,high=2",
        "exponential:scale=2,loc=0.1",
        "weibull:shape=1.5",
        "weibull:shape=2",
        "gumbel:loc=1,scale=0.2",
        "gumbel_min:loc=1,scale=0.3",
        "lognormal:sigma=0.7,scale=2",
    ):
        d = parse_thresholds(spec)
        u = bundle_uniforms(3, 10, 50, 40)
        kept = u.copy()
        np.testing.assert_array_equal(d.draw(3, 10, 50, 40), d.from_uniform(u))
        np.testing.assert_array_equal(u, kept)  # from_uniform leaves its argument alone
        assert np.ndim(d.from_uniform(0.25)) == 0 and d.from_uniform(0.25) == d.from_uniform([0.25])[0]


def test_uniform_streams_are_uniform_and_keyed_by_bundle():
    u = bundle_uniforms(7, 0, 200, 500)
    assert u.min() > 0 and u.max() < 1
    assert stats.kstest(u.ravel(), "uniform").pvalue > 1e-3
    # rows are keyed by the global bundle index, not by their position in the call
    np.testing.assert_array_equal(bundle_uniforms(7, 150, 10, 500), u[150:160])
    assert not np.array_equal(bundle_uniforms(8, 0, 1, 500)[0], u[0])
    # neighbouring bundles are not correlated
    assert abs(np.corrcoef(u[:-1].ravel(), u[1:].ravel())[0, 1]) < 0.01


def _unmix64(z):
    """Inverse of the SplitMix64 finaliser (:func:`couette_dem.fbm.reference.mix64_py`)."""
    mask = (1 << 64) - 1

    def unshift(y, s):
        x = y
        for _ in range(64 // s + 1):
            x = y ^ (x >> s)
        return x

    z = unshift(z, 31) * pow(0x94D049BB133111EB, -1, 1 << 64) & mask
    z = unshift(z, 27) * pow(0xBF58476D1CE4E5B9, -1, 1 << 64) & mask
    return unshift(z, 30)


def _seed_whose_first_draw_is_the_last(stream):
    """The run seed whose bundle 0 mixes its first counter of ``stream`` to 2**64 - 1, the top
    of the 53-bit lattice: key = mix64(mix64(mix64(seed) ^ stream*salt) + 0) and draw 0 mixes
    key + gamma, each step inverted."""
    mask, gamma, salt = (1 << 64) - 1, 0x9E3779B97F4A7C15, 0xD1B54A32D192ED03
    key = (_unmix64(mask) - gamma) & mask
    return _unmix64(_unmix64(_unmix64(key)) ^ (stream * salt & mask))


def test_no_uniform_is_one_at_the_top_of_the_lattice():
    """(k + 1/2) 2**-53 rounds to exactly 1.0 for k = 2**53 - 1 (the half is below the spacing
    of doubles above 2**52): a draw of 1.0 would make a threshold exactly ``high`` (uniform) or
    loc (exponential), and the RFBM's pick int(u * n) = n a slot past the intact fibers, whose
    share of the load is then lost. The crafted seeds make that draw the first of bundle 0."""
    assert ((2**53 - 1) + 0.5) * 2.0**-53 == 1.0
    seed = _seed_whose_first_draw_is_the_last(0)
    assert seed == 9433806330880340045
    assert (
        ref.mix64_py((stream_key(np.uint64(seed), np.uint64(0), np.uint64(0)) + 0x9E3779B97F4A7C15) % 2**64)
        == 2**64 - 1
    )
    u = bundle_uniforms(seed, 0, 1, 3)
    assert u[0, 0] == 1.0 - 2.0**-53 and u.max() < 1.0 and u.min() > 0.0
    assert int(u[0, 0] * 1000) == 999
    # the pure-Python reference draws the same value
    assert ref.uniform_py(int(stream_key(np.uint64(seed), np.uint64(0), np.uint64(0))), 0) == u[0, 0]
    # the sharing stream: the first failure of bundle 0 draws the last value
    seed = _seed_whose_first_draw_is_the_last(STREAM_SHARING)
    x = bundle_uniforms(3, 0, 1, 50)
    strength, _, error, _, _ = rfbm_run(x, seed, check=True)
    assert error[0] < 1e-12, error  # all the load stays on the intact fibers
    assert strength[0] > 0


# ---------------------------------------------------------------- equal load sharing


@pytest.mark.parametrize("spec", ["uniform", "weibull:shape=2,scale=1"])
def test_els_against_daniels_and_smith(spec):
    """Mean of S/N within the Monte Carlo error of Smith's mean (N = 1e4, where the correction is
    ~15 standard errors), std within that of Daniels' std (N = 1e5: at N = 1e4 it can still be 2-4 %
    low, its finite-N correction decays slowly)."""
    a = daniels_asymptotics(spec)
    n, m = 10_000, 4_000
    s = run_bundles(n, m, spec, "equal", seed=11, keep_loads=0).strength
    se_mean = s.std(ddof=1) / np.sqrt(m)
    assert abs(s.mean() - smith_mean(a, n)) < 3 * se_mean
    assert abs(s.mean() - a["sigma_c"]) > 10 * se_mean  # the correction is needed and seen
    n, m = 100_000, 1_000
    s = run_bundles(n, m, spec, "equal", seed=12, keep_loads=0).strength
    assert abs(s.mean() - smith_mean(a, n)) < 3 * s.std(ddof=1) / np.sqrt(m)
    std_pred = a["std_sqrt_n"] / np.sqrt(n)
    print(
        f"\n{spec}, N = 1e5: mean - Smith = {(s.mean() - smith_mean(a, n)) / (s.std(ddof=1) / np.sqrt(m)):+.2f} "
        f"standard errors; std / Daniels = {s.std(ddof=1) / std_pred:.3f} +- {1 / np.sqrt(2 * (m - 1)):.3f}"
    )
    assert abs(s.std(ddof=1) / std_pred - 1) < 3 / np.sqrt(2 * (m - 1))


def test_daniels_asymptotics_closed_forms():
    a = daniels_asymptotics("uniform")
    assert a["sigma_c"] == pytest.approx(0.25, rel=1e-9)
    assert a["std_sqrt_n"] == pytest.approx(0.25, rel=1e-7)
    assert a["b"] == pytest.approx(2 ** (-5 / 3), rel=1e-5)
    for m_, s_ in ((2.0, 1.0), (5.0, 2.0)):
        a = daniels_asymptotics(f"weibull:shape={m_},scale={s_}")
        xs, c = s_ * m_ ** (-1 / m_), np.exp(-1 / m_)
        assert a["sigma_c"] == pytest.approx(xs * c, rel=1e-9)
        assert a["std_sqrt_n"] == pytest.approx(xs * np.sqrt(c * (1 - c)), rel=1e-6)
        assert a["b"] == pytest.approx(s_ * m_ ** -(1 / m_ + 1 / 3) * np.exp(-1 / (3 * m_)), rel=1e-5)


@pytest.mark.parametrize("spec", ["uniform", "weibull:shape=3", "gumbel_min:loc=0.3,scale=0.3", "lognormal:sigma=1"])
def test_els_formula_equals_cascade_bundle_by_bundle(spec):
    x = parse_thresholds(spec).draw(5, 0, 3000, 64)
    s_formula = els_strength(x)
    s_cascade, final, hist = els_cascade(x)
    np.testing.assert_array_equal(s_formula, s_cascade)
    # the brute-force loop (explicit shares, unsorted) agrees too, bursts included
    hist_py = np.zeros_like(hist)
    for b in range(200):
        s_py, bursts = ref.els_bundle_py(list(x[b]))
        assert s_py == pytest.approx(s_formula[b], rel=1e-12, abs=1e-300)
        np.add.at(hist_py, bursts, 1)
    _, _, hist200 = els_cascade(x[:200])
    np.testing.assert_array_equal(hist_py, hist200)
    # every fiber breaks once: bursts plus final cascades account for all of them
    assert hist @ np.arange(hist.size) + final.sum() == x.size


def test_els_single_bundle_and_known_value():
    assert els_strength([0.1, 0.2, 0.9]) == pytest.approx(0.9)  # max(3*0.1, 2*0.2, 1*0.9)
    assert els_strength([0.5, 0.6]) == pytest.approx(1.0)


@pytest.mark.parametrize("spec", ["uniform", "weibull:shape=2"])
def test_els_bursts_follow_five_halves(spec):
    """Hemmer-Hansen: D(Delta) ~ Delta^(-5/2); fitted over [10, 1000] on 4 bundles of 5e5 fibers."""
    x = parse_thresholds(spec).draw(3, 0, 4, 500_000)
    _, _, hist = els_cascade(x)
    fit = fit_burst_exponent(hist, 10, 1000)
    print(f"\n{spec}: burst exponent {fit['exponent']:.3f} +- {fit['stderr']:.3f} over {fit['n']} bursts")
    assert fit["n"] > 5000
    assert abs(fit["exponent"] - 2.5) < 0.1


# ---------------------------------------------------------------- random load sharing


@pytest.mark.parametrize(
    "spec", ["weibull:shape=2", "exponential", "gumbel_min:loc=0.5,scale=0.3", "lognormal:sigma=1"]
)
def test_rfbm_kernel_equals_plain_python(spec):
    x = parse_thresholds(spec).draw(9, 0, 150, 40)
    s, k, _err, loads, hist = rfbm_run(x, np.uint64(9), keep=150, check=True)
    hist_py = np.zeros_like(hist)
    for b in range(150):
        record = []
        s_py, before, bursts = ref.rfbm_bundle_py(list(x[b]), ref.stream_key_py(9, STREAM_SHARING, b), record)
        assert s_py == pytest.approx(s[b], rel=1e-12)
        assert len(before) == k[b]
        np.testing.assert_allclose(np.sort(np.array(before) / (s_py / k[b])), np.sort(loads[b, : k[b]]), rtol=1e-9)
        np.add.at(hist_py, bursts, 1)
        for force, total in record:  # the Python loop conserves the load as well
            assert total == pytest.approx(force, rel=1e-12)
    np.testing.assert_array_equal(hist, hist_py)


def _bundle_by_steps(x, key):
    """One bundle driven by :func:`load_step` step after step (the kernel writes the steps out
    in one loop and cuts the final cascade short): strength, n_final, loads, bursts."""
    n = x.size
    slack, saved = x.copy(), np.empty(n)
    ids, pos, queue = np.arange(n), np.arange(n), np.zeros(n, dtype=np.int64)
    inq = np.zeros(n, dtype=np.bool_)
    hist = np.zeros(n + 1, dtype=np.int64)
    offset, force, counter = 0.0, 0.0, np.uint64(0)
    while True:
        n_start, n, offset, force, counter = load_step(
            x, slack, ids, pos, queue, inq, saved, n, offset, force, key, counter, True, True
        )
        counter = np.uint64(counter)  # returned as a Python int: keep the stream's type
        if n == 0:
            return force, n_start, saved[:n_start] / (force / n_start), hist
        hist[n_start - n] += 1


@pytest.mark.parametrize(
    "spec",
    [
        "exponential",
        "weibull:shape=5",
        "gumbel:loc=0.3,scale=0.5",
        "uniform",
        "lognormal:sigma=1",
        "gumbel:loc=1,scale=0.2",
    ],
)
def test_rfbm_kernel_equals_load_step_bit_for_bit(spec):
    """The compiled kernel gives the numbers of the step function the healing bundle uses, to
    the last bit (thresholds below zero included: Gumbel loc 0.3)."""
    x = parse_thresholds(spec).draw(13, 0, 400, 50)
    s, k, _, loads, hist = rfbm_run(x, np.uint64(13), keep=400)
    hist_steps = np.zeros_like(hist)
    for b in range(400):
        key = np.uint64(stream_key(np.uint64(13), np.uint64(STREAM_SHARING), np.uint64(b)))
        s_b, k_b, loads_b, h_b = _bundle_by_steps(x[b].copy(), key)
        assert s_b == s[b] and k_b == k[b]
        np.testing.assert_array_equal(loads_b, loads[b, :k_b])
        hist_steps += h_b
    np.testing.assert_array_equal(hist, hist_steps)


@pytest.mark.parametrize("spec", ["weibull:shape=1.5", "exponential", "gumbel:loc=1,scale=1", "lognormal:sigma=0.5"])
def test_rfbm_conserves_load_through_every_cascade(spec):
    res = run_bundles(100, 3000, spec, "random", seed=4, check=True)
    print(f"\n{spec}: largest relative load error through any cascade {res.conservation_error:.2g}")
    # round-off: ~1e-16 per operation, a few hundred operations on the loads of a bundle; a lost
    # share (q != 1 - p, a dropped survivor) would show as an error of order 1e-2
    assert res.conservation_error < 1e-11
    # and the accounting closes: every fiber broke once
    assert res.burst_hist @ np.arange(101) + res.n_final.sum() == 100 * 3000
    # loads before the final rupture are positive and average 1; a bundle may be luckier than
    # with equal sharing, but the random sharing concentrates load and weakens it on average
    assert res.loads.min() >= 0
    assert res.loads.mean() == pytest.approx(1.0, rel=1e-9)
    els = run_bundles(100, 3000, spec, "equal", seed=4).strength
    assert res.strength.mean() < els.mean() - 10 * els.std() / np.sqrt(els.size)


def test_rfbm_reproducible_across_chunks_threads_and_calls():
    kw = dict(keep_loads=40)
    a = run_bundles(60, 301, "weibull:shape=2", "random", seed=123, chunk=1000, threads=1, **kw)
    b = run_bundles(60, 301, "weibull:shape=2", "random", seed=123, chunk=7, threads=2, **kw)
    c = run_bundles(60, 301, "weibull:shape=2", "random", seed=123, chunk=64, **kw)
    for other in (b, c):
        np.testing.assert_array_equal(a.strength, other.strength)
        np.testing.assert_array_equal(a.n_final, other.n_final)
        np.testing.assert_array_equal(a.loads, other.loads)
        np.testing.assert_array_equal(a.burst_hist, other.burst_hist)
    d = run_bundles(60, 301, "weibull:shape=2", "random", seed=124, **kw)
    assert not np.array_equal(a.strength, d.strength)
    # a frozen scipy distribution goes through ppf of the same uniforms
    g1 = run_bundles(30, 50, stats.gamma(2.0, scale=0.5), "random", seed=5, chunk=9)
    g2 = run_bundles(30, 50, stats.gamma(2.0, scale=0.5), "random", seed=5, chunk=50)
    np.testing.assert_array_equal(g1.strength, g2.strength)


def test_rfbm_two_fibers_exact():
    # two fibers: the weaker breaks at F = 2 x1 and hands everything to the other, which holds
    # iff x1 + (x1) <= x2, i.e. 2 x1 < x2; then F grows to x2
    x = np.array([[0.3, 1.0], [0.4, 0.7]])
    s, _k, _, _, _ = rfbm_run(x, np.uint64(0))
    np.testing.assert_allclose(s, [1.0, 0.8])


# ---------------------------------------------------------------- fits


def test_fit_load_tail_recovers_parameters():
    rng = np.random.default_rng(0)
    e = 1.0 + rng.exponential(1 / 2.5, 200_000)
    fit = fit_load_tail(e)
    assert fit["rate"] == pytest.approx(2.5, rel=0.01)
    assert abs(fit["beta"] - 1) < 3 * fit["beta_stderr"]
    assert fit["beta_stderr"] < 0.02
    # stretched exponential p(s) ~ exp(-(s/s0)^beta): s = s0 G^(1/beta), G ~ Gamma(1/beta)
    for beta in (0.6, 1.6):
        s = 0.5 * rng.gamma(1 / beta, size=2_000_000) ** (1 / beta)
        fit = fit_load_tail(s[s > 1])
        assert abs(fit["beta"] - beta) < 4 * fit["beta_stderr"]
        assert fit["s0"] == pytest.approx(0.5, rel=0.05)


def test_fit_load_tail_leaves_out_loads_at_the_mean():
    """Fibers that never received a transfer carry the mean load to round-off: not a tail."""
    rng = np.random.default_rng(5)
    at_mean = 1.0 + rng.normal(0.0, 1e-15, 500_000)  # last-digit scatter of S / n
    tail = 1.0 + rng.exponential(1 / 3.0, 20_000)
    fit = fit_load_tail(np.concatenate([at_mean, tail]))
    assert fit["n"] == 20_000 and fit["n_at_threshold"] == 500_000
    assert fit["rate"] == pytest.approx(3.0, rel=0.03)
    assert abs(fit["beta"] - 1) < 4 * fit["beta_stderr"] and not fit["beta_at_bound"]


def test_fit_load_tail_flags_a_fit_on_its_bound():
    rng = np.random.default_rng(6)
    s = 1.0 + np.exp(rng.normal(-6.0, 3.0, 50_000))  # log-normal excess: far fatter than any beta
    fit = fit_load_tail(s)
    assert fit["beta_at_bound"] and np.isnan(fit["beta_stderr"])


def _fit_stretched_nelder_mead(loads, threshold=1.0):
    """The stretched-exponential fit as first written, kept as the independent reference: a
    Nelder-Mead search in (ln s0, ln beta) on the -log-likelihood summed over every load."""
    s = np.asarray(loads, dtype=float)
    s = s[np.isfinite(s)]
    tail = s[s > threshold + 1e-9 * max(abs(threshold), 1.0)]
    n = tail.size

    def log_norm(s0, beta):
        a = 1.0 / beta
        z = (threshold / s0) ** beta
        q = special.gammaincc(a, z)
        log_q = (
            math.log(q) if q > 1e-290 else ((a - 1) * math.log(z) - z - special.gammaln(a) + math.log1p((a - 1) / z))
        )
        return math.log(s0) - math.log(beta) + special.gammaln(a) + log_q

    def nll(theta):
        s0, beta = math.exp(theta[0]), math.exp(theta[1])
        if not 0.05 < beta < 20.0:
            return 1e300
        return float(np.sum((tail / s0) ** beta)) + n * log_norm(s0, beta)

    start = np.array([math.log(float(np.mean(tail - threshold))), 0.0])
    res = optimize.minimize(nll, start, method="Nelder-Mead", options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 4000})
    h = 1e-3
    hess = np.empty((2, 2))
    for i in range(2):
        for j in range(2):
            ei, ej = np.eye(2)[i] * h, np.eye(2)[j] * h
            hess[i, j] = (nll(res.x + ei + ej) - nll(res.x + ei - ej) - nll(res.x - ei + ej) + nll(res.x - ei - ej)) / (
                4 * h * h
            )
    beta = math.exp(res.x[1])
    return {
        "s0": math.exp(res.x[0]),
        "beta": beta,
        "loglik_stretched": -float(res.fun),
        "beta_stderr": beta * math.sqrt(np.linalg.inv(hess)[1, 1]),
        "nll": nll,
    }


def _stretched_sample(rng, n, s0, beta, t):
    """Exact draws of p(s) ~ exp(-(s/s0)^beta) on s > t: s = s0 Y^(1/beta), Y ~ Gamma(1/beta)
    above (t/s0)^beta, by inversion of the regularised upper incomplete gamma function."""
    a = 1.0 / beta
    q_t = special.gammaincc(a, (t / s0) ** beta) if t > 0 else 1.0
    return s0 * special.gammainccinv(a, rng.uniform(size=n) * q_t) ** a


@functools.lru_cache(maxsize=1)
def _tail_samples():
    rng = np.random.default_rng(21)
    x = parse_thresholds("weibull:shape=1.5").draw(4, 0, 2000, 100)
    _, _, _, loads, _ = rfbm_run(x, np.uint64(4), keep=2000)
    return {
        "exponential": (1.0 + rng.exponential(1 / 2.5, 50_000), 1.0),
        "beta 0.6": (_stretched_sample(rng, 50_000, 0.5, 0.6, 1.0), 1.0),
        "beta 1.6": (_stretched_sample(rng, 50_000, 0.5, 1.6, 1.0), 1.0),
        "threshold 0": (_stretched_sample(rng, 50_000, 0.5, 0.8, 0.0), 0.0),
        "threshold 1.5": (_stretched_sample(rng, 30_000, 0.7, 1.2, 1.5), 1.5),
        "with ties": (
            np.concatenate([1.0 + rng.normal(0.0, 1e-15, 100_000), 1.0 + rng.exponential(1 / 3.0, 20_000)]),
            1.0,
        ),
        "RFBM weibull 1.5": (loads[np.isfinite(loads)], 1.0),
    }


@pytest.mark.parametrize("name", list(_tail_samples()))
def test_fit_load_tail_equals_the_nelder_mead_reference(name):
    """The profile-likelihood fit finds the optimum of the direct two-parameter search, with
    the same error bar, to far below that error bar, and is a stationary point of the full
    -log-likelihood."""
    loads, t = _tail_samples()[name]
    new = fit_load_tail(loads, t)
    old = _fit_stretched_nelder_mead(loads, t)
    print(
        f"\n{name}: beta {new['beta']:.8f} (Nelder-Mead {old['beta']:.8f}) +- {new['beta_stderr']:.5f}, "
        f"s0 {new['s0']:.8f} ({old['s0']:.8f})"
    )
    assert abs(new["beta"] - old["beta"]) < 1e-3 * new["beta_stderr"]
    assert new["s0"] == pytest.approx(old["s0"], rel=1e-5)
    assert new["beta_stderr"] == pytest.approx(old["beta_stderr"], rel=1e-4)
    assert new["loglik_stretched"] >= old["loglik_stretched"] - 1e-9 * abs(old["loglik_stretched"])
    assert new["loglik_stretched"] == pytest.approx(
        -old["nll"]([math.log(new["s0"]), math.log(new["beta"])]), rel=1e-12
    )
    h = 1e-5
    theta = np.array([math.log(new["s0"]), math.log(new["beta"])])
    for e in np.eye(2) * h:
        slope = (old["nll"](theta + e) - old["nll"](theta - e)) / (2 * h)
        assert abs(slope) < 1e-3 * math.sqrt(new["n"])


@pytest.mark.parametrize("beta, s0", [(0.9, 0.4), (1.5, 0.6)])
def test_fit_load_tail_intervals_cover_the_truth(beta, s0):
    """200 samples of 2000 stretched-exponential loads above the mean: beta +- 1.96 stderr holds
    the true beta about 95 % of the time (0.94 measured for both), and s0 is unbiased."""
    rng = np.random.default_rng(11)
    fits = [fit_load_tail(_stretched_sample(rng, 2000, s0, beta, 1.0)) for _ in range(200)]
    betas = np.array([f["beta"] for f in fits])
    errors = np.array([f["beta_stderr"] for f in fits])
    coverage = np.mean(np.abs(betas - beta) <= 1.96 * errors)
    s0s = np.array([f["s0"] for f in fits])
    print(
        f"\nbeta {beta}: coverage of the 95 % interval {coverage:.3f}; "
        f"mean stderr {errors.mean():.4f}, spread of beta {betas.std(ddof=1):.4f}"
    )
    assert 0.90 <= coverage <= 0.99  # binomial sd 0.015 at 200 samples
    assert errors.mean() == pytest.approx(betas.std(ddof=1), rel=0.2)
    assert abs(s0s.mean() - s0) < 4 * s0s.std(ddof=1) / np.sqrt(s0s.size)
    assert not any(f["beta_at_bound"] for f in fits)


def test_fit_load_tail_refuses_a_negative_threshold():
    with pytest.raises(InputDataError, match="threshold"):
        fit_load_tail(np.linspace(1, 2, 100), -1.0)


def test_fit_burst_exponent_recovers_exponent():
    rng = np.random.default_rng(1)
    d = np.arange(1, 5001)
    p = d**-2.5
    sizes = rng.choice(d, size=100_000, p=p / p.sum())
    fit = fit_burst_exponent(np.bincount(sizes), 1, 5000)
    assert abs(fit["exponent"] - 2.5) < 3 * fit["stderr"]


# ---------------------------------------------------------------- Fig. 3


def test_figure3_small(tmp_path):
    png = tmp_path / "fig3.png"
    rows = figure3(n_bundles=5000, png=png, keep_loads=3000)
    assert png.stat().st_size > 20_000
    assert [r["thresholds"].split(":")[0] for r in rows] == ["exponential", "gumbel", "weibull", "lognormal"]
    for r in rows:
        assert r["preferred"] == "lognormal", r["thresholds"]
        assert r["skewness"] > 0.1
        assert r["shape_statistic"] > r["shape_threshold"]
        assert 0.8 < r["tail_beta"] < 1.05, r["thresholds"]
        assert 1.5 < r["tail_rate"] < 2.5


# ---------------------------------------------------------------- healing


def test_healing_never_is_the_plain_bundle():
    spec = "weibull:shape=2"
    tr = drive_with_healing(100, spec, None, 3000, seed=5)
    res = run_bundles(100, 1, spec, "random", seed=5)
    assert tr.slip_strength[0] == res.strength[0]  # exactly: same kernel, same numbers
    first = tr.burst[: tr.slip_steps[0]]
    np.testing.assert_array_equal(np.bincount(first, minlength=101), res.burst_hist)
    # every later cycle is a fresh bundle without healing: same strength distribution
    many = run_bundles(100, 3000, spec, "random", seed=6).strength
    assert tr.slip_steps.size > 100
    assert stats.ks_2samp(tr.slip_strength, many).pvalue > 0.01
    # equal sharing through the same step function: the first slip is Daniels' strength
    tre = drive_with_healing(100, spec, None, 200, sharing="equal", seed=5)
    x = parse_thresholds(spec).draw(5, 0, 1, 100)
    assert tre.slip_strength[0] * 100 == pytest.approx(els_strength(x)[0], rel=1e-12)


def test_healing_stick_slip_is_stationary_and_stronger():
    spec = "weibull:shape=2"
    tr = drive_with_healing(100, spec, 3, 120_000, seed=8)
    s = tr.slip_strength
    assert s.size > 3000
    quarters = np.array_split(s, 4)
    means = np.array([q.mean() for q in quarters])
    se = np.array([q.std(ddof=1) / np.sqrt(q.size) for q in quarters])
    assert np.all(np.abs(means - s.mean()) < 4 * se)
    f = np.array_split(tr.force, 4)
    assert np.ptp([q.mean() for q in f]) < 0.02 * tr.force.mean()
    # healing fibers carry new load: the bundle yields later than without healing
    plain = drive_with_healing(100, spec, None, 60_000, seed=8).slip_strength
    assert s.mean() > plain.mean() + 10 * np.hypot(s.std() / np.sqrt(s.size), plain.std() / np.sqrt(plain.size))
    # a shorter run is a prefix of a longer one
    short = drive_with_healing(100, spec, 3, 5000, seed=8)
    np.testing.assert_array_equal(short.force, tr.force[:5000])


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "spec, words",
    [
        ("foo", ["unknown family", "weibull"]),
        ("weibul:shape=2", ["unknown family", "did you mean 'weibull'"]),
        ("weibull:scale=-1", ["weibull.scale", "-1", "> 0"]),
        ("lognormal:sigma=0", ["lognormal.sigma", "> 0"]),
        ("weibull:shap=2", ["shap", "shape"]),
        ("gumbel:loc=abc", ["gumbel.loc", "abc", "finite"]),
        ("exponential:scale=nan", ["finite"]),
        ("uniform:low=2,high=1", ["high", "low"]),
        ("weibull:shape", ["key=value"]),
        ("", ["SPEC"]),
    ],
)
def test_bad_specs_are_named(spec, words):
    with pytest.raises(ConfigError) as err:
        parse_thresholds(spec)
    for w in words:
        assert w in str(err.value)


def test_bad_parameters_are_named():
    with pytest.raises(ConfigError, match="fibers = 1"):
        run_bundles(1, 10, "uniform")
    with pytest.raises(ConfigError, match="bundles = 0"):
        run_bundles(10, 0, "uniform")
    with pytest.raises(ConfigError, match="sharing"):
        run_bundles(10, 10, "uniform", "local")
    with pytest.raises(ConfigError, match="seed"):
        run_bundles(10, 10, "uniform", seed=-3)
    with pytest.raises(ConfigError, match="delay"):
        drive_with_healing(10, "uniform", 0, 100)
    with pytest.raises(ConfigError, match="thresholds"):
        run_bundles(10, 10, 3.0)
