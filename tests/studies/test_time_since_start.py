"""The skewness per window of time since a run started, on runs whose law in time is known."""

import numpy as np
import pytest

from couette_dem.common.errors import ConfigError
from couette_dem.studies.time_since_start import skew_by_window

DT, LENGTH = 0.01, 4.0  # s


def run(bed, branch, values):
    return {
        "bed": bed,
        "branch": {"trunk": "t"} if branch else None,
        "torque": values,
        "skipped_s": 0.0,
        "analysed_s": LENGTH,
        "folder": f"{bed}/{branch}",
    }


def beds(rng, n_beds, draw):
    """A trunk and three branches per bed; ``draw(rng, t, branch)`` gives the values at times t."""
    t = np.arange(0.0, LENGTH, DT)
    return [run(f"bed{b}", k > 0, draw(rng, t, k > 0)) for b in range(n_beds) for k in range(4)]


def test_a_kick_that_skews_the_first_seconds_left_is_found_in_the_branches_only():
    """Branches mirrored-gamma (skewness -1.4) for 1.6 s after their start, normal after; the
    trunks normal throughout."""

    def draw(rng, t, branch):
        left = 0.1 - 0.01 * rng.gamma(2.0, size=t.size)
        normal = 0.1 + 0.01 * rng.standard_normal(t.size)
        return np.where(branch & (t < 1.6), left, normal)

    out = skew_by_window(beds(np.random.default_rng(1), 12, draw), 0.8, bootstrap=300)
    assert out["beds"] == 12 and len(out["windows"]) == 5
    first, last = out["windows"][0], out["windows"][-1]
    assert first["branches"]["high"] < -0.8 and first["branches"]["runs"] == 36
    assert last["branches"]["low"] < 0 < last["branches"]["high"]
    assert out["slope"]["branches"]["low"] > 0
    assert out["slope"]["independent"]["low"] < 0 < out["slope"]["independent"]["high"]
    assert first["independent"]["samples"] == 12 * 80


def test_stationary_runs_show_no_drift_at_about_the_nominal_rate():
    """Gamma(4) values (skewness 1) at every time: each slope interval (95 %) holds 0 in most of
    20 sets of beds, and the windows' intervals hold the law's skewness."""

    def draw(rng, t, branch):
        return 0.1 + 0.01 * rng.gamma(4.0, size=t.size)

    held, covers = 0, 0
    for seed in range(20):
        out = skew_by_window(beds(np.random.default_rng(seed), 8, draw), 0.8, bootstrap=200, seed=seed)
        held += all(s["low"] < 0 < s["high"] for s in out["slope"].values())
        covers += sum(w[k]["low"] < 1.0 < w[k]["high"] for w in out["windows"] for k in ("branches", "independent"))
    assert held >= 15  # two slopes per set, each at 95 %: about 18 of 20 expected
    assert covers >= 0.85 * 20 * 10


@pytest.mark.parametrize("width", [0.0, -1.0, float("nan"), 3.0])
def test_a_bad_width_is_refused_by_name(width):
    runs = beds(np.random.default_rng(0), 2, lambda rng, t, branch: rng.standard_normal(t.size))
    with pytest.raises(ConfigError, match="width"):
        skew_by_window(runs, width)
