"""The bed as a knob: beds' scatter of the skewness, and the sensitivity changes it widens."""

import math

import pytest

from couette_dem.common.errors import CouetteError
from couette_dem.studies.bed_effect import bed_effect, rejudge

Z = 1.959963984540054


def _row(point, offset, skew, half):
    return {
        "point": point,
        "prepare.seed_offset": offset,
        "skewness": skew,
        "skewness_low": skew - half,
        "skewness_high": skew + half,
        "replicas": 4,
        "n_slips": 12,
    }


def test_each_bed_carries_its_standard_error_and_the_base_joins_as_offset_zero():
    rows = [_row(f"seed_offset{i}", i, s, Z * 0.2) for i, s in ((1, -0.3), (2, 0.1), (3, -0.5))]
    effect = bed_effect(rows, base={"skewness": -0.2, "skewness_low": -0.2 - Z * 0.1, "skewness_high": -0.2 + Z * 0.1})
    assert [b.point for b in effect.beds] == ["base", "seed_offset1", "seed_offset2", "seed_offset3"]
    assert effect.beds[0].seed_offset == 0
    assert [b.standard_error for b in effect.beds] == pytest.approx([0.1, 0.2, 0.2, 0.2])
    h = effect.heterogeneity
    # Q by hand: weights 100, 25, 25, 25
    w, y = [100, 25, 25, 25], [-0.2, -0.3, 0.1, -0.5]
    mean = sum(a * b for a, b in zip(w, y)) / sum(w)
    assert h.q == pytest.approx(sum(a * (b - mean) ** 2 for a, b in zip(w, y)))
    assert h.k == 4 and effect.left_out == []


def test_beds_that_scatter_far_beyond_their_intervals_show_a_between_bed_variance():
    rows = [_row(f"o{i}", i, s, Z * 0.1) for i, s in enumerate([-1.0, 0.5, -0.2, 0.9, -0.8, 0.2], start=1)]
    h = bed_effect(rows).heterogeneity
    assert h.p_value < 1e-6 and h.tau2_low > 0.1 and h.tau2_high > h.tau2 > h.tau2_low


def test_a_point_without_an_interval_is_left_out_and_fewer_than_two_beds_refused():
    rows = [_row("o1", 1, -0.3, 0.4), {"point": "o2", "skewness": 0.1, "skewness_low": None, "skewness_high": None}]
    with pytest.raises(CouetteError, match="two or more beds"):
        bed_effect(rows)
    assert bed_effect([*rows, _row("o3", 3, 0.2, 0.4)]).left_out == ["o2"]


def _sensitivity(beds):
    rows = [{"point": p, "statistics": {"beds": b}} for p, b in beds.items()]
    changes = [
        {"end": "friction0.2", "difference": -0.8, "low": -1.2, "high": -0.25, "toward": "negative"},
        {"end": "spring2", "difference": -0.86, "low": -1.67, "high": -0.06, "toward": "negative"},
    ]
    return {"rows": rows, "knobs": [{"knob": "k", "changes": changes}]}


def test_a_change_on_another_bed_is_widened_by_two_beds_offsets_and_one_on_the_base_bed_kept():
    effect = bed_effect([_row("o1", 1, -0.3, 0.5), _row("o2", 2, 0.9, 0.5), _row("o3", 3, -0.9, 0.5)])
    tau2, tau2_high = effect.heterogeneity.tau2, effect.heterogeneity.tau2_high
    assert tau2 > 0
    out = rejudge(_sensitivity({"base": "A", "friction0.2": "B", "spring2": "A"}), effect)
    friction, spring = out
    assert friction["same_bed"] is False and spring["same_bed"] is True
    assert friction["low_tau"] == pytest.approx(-0.8 - math.sqrt(0.4**2 + 2 * Z**2 * tau2))
    assert friction["high_tau_high"] == pytest.approx(-0.8 + math.sqrt(0.55**2 + 2 * Z**2 * tau2_high))
    assert (spring["low_tau_high"], spring["high_tau_high"]) == pytest.approx((-1.67, -0.06))
    assert spring["toward_tau_high"] == "negative" and friction["toward_tau_high"] == "not resolved"


def test_the_bootstraps_shortfall_widens_every_change_and_leaves_less_to_the_beds():
    rows = [_row("o1", 1, -0.3, 0.5), _row("o2", 2, 0.9, 0.5), _row("o3", 3, -0.9, 0.5)]
    plain, inflated = bed_effect(rows), bed_effect(rows, inflation=1.5)
    assert inflated.heterogeneity.tau2 < plain.heterogeneity.tau2
    assert [b.standard_error for b in inflated.beds] == [b.standard_error for b in plain.beds]  # as published
    out = rejudge(_sensitivity({"base": "A", "friction0.2": "B", "spring2": "A"}), inflated, inflation_high=2.0)
    spring = out[1]
    assert spring["low_tau"] == pytest.approx(-0.86 - 0.81 * 1.5**0.5)  # same bed: the shortfall only
    assert (
        spring["high_tau_high"] == pytest.approx(-0.86 + 0.80 * 2.0**0.5)
        and spring["toward_tau_high"] == "not resolved"
    )
    friction = out[0]
    tau2 = inflated.heterogeneity.tau2
    assert friction["low_tau"] == pytest.approx(-0.8 - math.sqrt(1.5 * 0.4**2 + 2 * Z**2 * tau2))
    with pytest.raises(CouetteError, match="inflation"):
        bed_effect(rows, inflation=0.0)


def test_a_change_whose_beds_are_unknown_is_widened_as_if_on_another_bed():
    effect = bed_effect([_row("o1", 1, -0.3, 0.5), _row("o2", 2, 0.9, 0.5)])
    out = rejudge(_sensitivity({"base": None, "friction0.2": None, "spring2": None}), effect)
    assert all(c["same_bed"] is None for c in out)
    assert out[1]["low_tau_high"] < -1.67 and out[1]["high_tau_high"] > -0.06
