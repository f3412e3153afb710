"""The sensitivity table of a one-at-a-time study, from a sweep folder written by hand: each
point's row under its knob, each knob's change of the skewness (per unit of the knob) with an
interval worked out here from the points' own, and ``couette-dem study`` writing it. No engine."""

import base64
import json
import math
import shutil
from pathlib import Path

import pytest

from couette_dem.common import files
from couette_dem.common.errors import ConfigError
from couette_dem.studies import pooling
from couette_dem.studies.figures import study_report
from couette_dem.studies.sensitivity import read_sensitivity, sensitivity, write_sensitivity
from couette_dem.studies.sensitivity_answer import spread_link
from couette_dem.studies.sweep_page import sweep_report

ROOT = Path(__file__).resolve().parents[2]
HALF = 0.1  # half-width of every symmetric skewness interval below (-)

KNOBS = {
    "grains.friction": ["grains.friction"],
    "drive.spring_constant": ["drive.spring_constant"],
    "rolling": ["grains.rolling_friction", "grains.rolling_friction_coefficient"],
    "deeper": ["cell.fill_height", "cell.frozen_below"],
}
BASE = {
    "grains.friction": 0.3,
    "drive.spring_constant": 0.5,
    "grains.rolling_friction": "off",
    "grains.rolling_friction_coefficient": None,
    "cell.fill_height": 0.01,
    "cell.frozen_below": None,
}
UNITS = {"grains.friction": "-", "drive.spring_constant": "N m/rad", "cell.fill_height": "m", "cell.frozen_below": "-"}


def _row(point, moved, skew, low=None, high=None, **stats):
    """A pooled row: every knob key (the base's unless moved), the skewness and its interval
    (HALF either side unless given), a decided reflected log-normal unless told otherwise."""
    row = {"point": point, **BASE, **moved, **dict.fromkeys(pooling.STATISTICS_UNITS)}
    if skew is not None:
        low = skew - HALF if low is None else low
        high = skew + HALF if high is None else high
    row.update(skewness=skew, skewness_low=low, skewness_high=high, status="done", stop_reason="target reached")
    row.update(preferred="reflected_lognormal", skew_sign="negative", skew_sign_p=0.01, n_slips=40)
    row.update(spread_ratio=0.6, spread_ratio_low=0.5, spread_ratio_high=0.7, creep_angle_mean=0.02)
    row.update(mu_eff=0.35, mu_eff_low=0.33, mu_eff_high=0.37, core_seconds=3600.0, bed_core_seconds=1800.0)
    row.update(mean_torque=None if skew is None else 0.3, omega=0.1, spring_constant=row["drive.spring_constant"])
    if skew is None:  # a point not measured yet has no statistics
        row.update({k: None for k in pooling.STATISTICS_UNITS if k not in ("status", "stop_reason")})
    row.update(stats)
    return row


def _friction(mu):  # a knob of known slope: 2 per unit of friction
    return -0.6 + 2.0 * (mu - 0.3)


def _spring(k):  # 0.5 per N m/rad, positive at the stiffest spring
    return -0.6 + 0.5 * (k - 0.5)


ROWS = [
    _row("base", {}, -0.6),
    _row("friction0.2", {"grains.friction": 0.2}, _friction(0.2)),
    _row(
        "friction0.5",
        {"grains.friction": 0.5},
        _friction(0.5),
        preferred="undecided",
        skew_sign="undecided",
        skew_sign_p=0.2,
        core_seconds=7200.0,
        effective_sample_size=100.0,
        needed_effective_samples=300.0,
        sign_needed_effective_samples=200.0,
        stop_reason="budget spent, target (skew_sign) not reached",
    ),
    _row("spring_constant0.27", {"drive.spring_constant": 0.27}, _spring(0.27)),
    _row("spring_constant1", {"drive.spring_constant": 1.0}, _spring(1.0)),
    _row("spring_constant2", {"drive.spring_constant": 2.0}, _spring(2.0), preferred="lognormal", skew_sign="positive"),
    _row(
        "rolling_friction_coefficient0.02_rolling_frictionepsd2",
        {"grains.rolling_friction": "epsd2", "grains.rolling_friction_coefficient": 0.02},
        -0.5,
    ),
    _row(
        "rolling_friction_coefficient0.1_rolling_frictionepsd2",
        {"grains.rolling_friction": "epsd2", "grains.rolling_friction_coefficient": 0.1},
        -0.1,
        low=-0.3,
        high=0.0,
    ),
    _row("fill_height0.02_frozen_below5", {"cell.fill_height": 0.02, "cell.frozen_below": 5.0}, -0.5),
    _row(
        "fill_height0.03_frozen_below10",
        {"cell.fill_height": 0.03, "cell.frozen_below": 10.0},
        None,
        status="pending",
        stop_reason=None,
    ),
]


def write_sweep(folder: Path, rows=ROWS, mode="one_at_a_time") -> Path:
    """A one-at-a-time sweep folder's sweep_spec.json and sweep.json, by hand."""
    folder.mkdir(parents=True, exist_ok=True)
    spec = {"source": "by hand", "mode": mode, "knobs": KNOBS, "axes": {}, "points": {}}
    (folder / files.SWEEP_SPEC).write_text(json.dumps(spec))
    sweep = {"units": {"point": "-", **UNITS, **pooling.STATISTICS_UNITS}, "mode": mode, "points": rows}
    (folder / files.SWEEP_JSON).write_text(json.dumps(sweep))
    return folder


def test_one_row_per_point_under_its_knob_the_base_first(tmp_path):
    table = read_sensitivity(write_sweep(tmp_path / "sweep"))
    assert [r.point for r in table.rows] == [r["point"] for r in ROWS]
    assert [r.knob for r in table.rows] == ["base"] + ["grains.friction"] * 2 + ["drive.spring_constant"] * 3 + [
        "rolling"
    ] * 2 + ["deeper"] * 2
    base, low_mu, high_mu = table.rows[:3]
    assert base.values == BASE and base.x is None
    assert low_mu.values == {"grains.friction": 0.2} and low_mu.x == 0.2
    deeper = table.rows[-2]
    assert deeper.values == {"cell.fill_height": 0.02, "cell.frozen_below": 5.0} and deeper.x == 0.02
    assert table.rows[6].x is None  # the rolling knob is no number at its base
    s = high_mu.statistics
    assert s["skewness"] == pytest.approx(-0.2) and s["preferred"] == "undecided" and s["n_slips"] == 40
    assert s["spread_ratio_low"] == 0.5 and s["mu_eff_high"] == 0.37 and s["creep_angle_mean"] == 0.02
    # 2 measuring + 0.5 bed core-hours; 200 more effective samples at 2 core-hours per 100
    assert s["core_hours"] == pytest.approx(2.5) and not s["decided"] and s["core_hours_needed"] == pytest.approx(4.0)
    assert base.statistics["core_hours"] == pytest.approx(1.5) and base.statistics["core_hours_needed"] is None
    assert table.rows[-1].statistics["status"] == "pending" and table.rows[-1].statistics["skewness"] is None


def test_each_knob_changes_the_skew_by_its_known_slope(tmp_path):
    knobs = {k.knob: k for k in read_sensitivity(write_sweep(tmp_path / "sweep")).knobs}
    both = math.hypot(HALF, HALF)  # two independent symmetric intervals
    friction = knobs["grains.friction"]
    assert friction.x_key == "grains.friction" and friction.points == ["base", "friction0.2", "friction0.5"]
    assert friction.x == [0.3, 0.2, 0.5]
    down, up = friction.changes
    assert down.difference == pytest.approx(-0.2) and up.difference == pytest.approx(0.4)
    assert down.per_unit == pytest.approx(2.0) and up.per_unit == pytest.approx(2.0)
    assert (down.per_unit_low, down.per_unit_high) == pytest.approx((2.0 - both / 0.1, 2.0 + both / 0.1))
    o = friction.overall
    assert (o.start, o.end) == ("friction0.2", "friction0.5")
    assert (o.difference, o.low, o.high) == pytest.approx((0.6, 0.6 - both, 0.6 + both))
    assert (o.per_unit, o.per_unit_low, o.per_unit_high) == pytest.approx((2.0, 2.0 - both / 0.3, 2.0 + both / 0.3))
    assert o.toward == "positive"
    spring = knobs["drive.spring_constant"]
    assert spring.x_unit == "N m/rad" and spring.overall.start == "spring_constant0.27"
    assert spring.overall.end == "spring_constant2"  # the base sits between the ends
    assert spring.overall.per_unit == pytest.approx(0.5) and spring.overall.toward == "positive"
    # the spring spans 7.4-fold: a knob over decades, whose slope reads per decade; friction does not
    assert spring.log_scale and not friction.log_scale
    o, decades = spring.overall, math.log10(2 / 0.27)
    assert (o.per_decade, o.per_decade_low, o.per_decade_high) == pytest.approx(
        (o.difference / decades, o.low / decades, o.high / decades)
    )
    assert o.per_decade == pytest.approx(0.5 * (2 - 0.27) / decades)


def test_a_knob_that_is_no_number_and_one_with_a_point_not_measured(tmp_path):
    knobs = {k.knob: k for k in read_sensitivity(write_sweep(tmp_path / "sweep")).knobs}
    rolling = knobs["rolling"]
    assert rolling.x_key is None and rolling.x == [None, None, None] and rolling.x_unit == "-"
    o = rolling.overall  # base -0.6 +- 0.1 to -0.1 in [-0.3, 0.0]: the sides it moves toward
    assert o.start == "base" and o.per_unit is None
    assert (o.difference, o.low, o.high) == pytest.approx((0.5, 0.5 - math.hypot(0.2, 0.1), 0.5 + math.hypot(0.1, 0.1)))
    assert o.toward == "positive"
    deeper = knobs["deeper"]
    assert deeper.x_key == "cell.fill_height" and deeper.x_unit == "m"  # frozen_below is none at the base
    assert deeper.changes[1].difference is None and deeper.changes[1].toward == "no interval"
    o = deeper.overall
    assert (o.start, o.end) == ("base", "fill_height0.02_frozen_below5")
    assert o.per_unit == pytest.approx(10.0) and o.toward == "not resolved"  # 0.1 +- 0.14


def test_refuses_a_sweep_of_another_mode_without_a_base_or_moving_two_knobs(tmp_path):
    with pytest.raises(ConfigError, match="one_at_a_time") as err:
        read_sensitivity(write_sweep(tmp_path / "grid", mode="grid"))
    assert err.value.field == "sweep_spec.json: mode" and err.value.value == "grid"
    with pytest.raises(ConfigError, match="a row of the point 'base'"):
        read_sensitivity(write_sweep(tmp_path / "nobase", rows=ROWS[1:]))
    two = _row("odd", {"grains.friction": 0.2, "drive.spring_constant": 1.0}, -0.5)
    with pytest.raises(ConfigError, match="a point that moves one knob") as err:
        sensitivity({"mode": "one_at_a_time", "knobs": KNOBS}, {"points": [ROWS[0], two]})
    assert err.value.value == ["grains.friction", "drive.spring_constant"]
    with pytest.raises(ConfigError, match="sweep_spec.json"):
        read_sensitivity(tmp_path)


def test_written_beside_the_table_and_by_the_study_of_a_one_at_a_time_sweep(tmp_path):
    folder = write_sweep(tmp_path / "sweep")
    assert write_sensitivity(folder) == [files.SENSITIVITY_JSON, files.SENSITIVITY_PLOT]
    data = json.loads((folder / files.SENSITIVITY_JSON).read_text())
    assert [r["point"] for r in data["rows"]] == [r["point"] for r in ROWS]
    assert data["knobs"][0]["overall"]["toward"] == "positive" and data["knobs"][0]["changes"][0]["per_unit"] == 2.0
    assert (folder / files.SENSITIVITY_PLOT).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (folder / files.SENSITIVITY_PLOT).unlink()
    shutil.copyfile(ROOT / "scripts" / "stickslip_fast.toml", folder / files.SWEEP_SCENE)  # the cost's base scene
    report = study_report(folder)
    assert report["tables"] == [files.SENSITIVITY_JSON] and files.SENSITIVITY_PLOT in report["figures"]
    assert (folder / files.SENSITIVITY_PLOT).is_file()
    assert json.loads((folder / files.STUDY_SUMMARY_JSON).read_text())["tables"] == [files.SENSITIVITY_JSON]
    sweep_report(folder)  # the sweep's HTML page shows the figure
    png = base64.b64encode((folder / files.SENSITIVITY_PLOT).read_bytes()).decode()
    assert png in (folder / files.REPORT_HTML).read_text()
    grid = write_sweep(tmp_path / "grid", mode="grid")
    shutil.copyfile(ROOT / "scripts" / "stickslip_fast.toml", grid / files.SWEEP_SCENE)
    assert study_report(grid)["tables"] == [] and not (grid / files.SENSITIVITY_JSON).exists()


def test_the_answer_names_each_side_bounds_each_knob_and_sums_the_cost(tmp_path):
    """Worked out from ROWS: friction moves the skew both ways (0.2: -0.2, 0.5: +0.4, each
    +- 0.14), the spring up (+0.25 and +0.75 from the base), rolling up at 0.1 (+0.5, low
    0.28), the deeper bed not resolved (+0.1 +- 0.14, its second point not measured)."""
    answer = read_sensitivity(write_sweep(tmp_path / "sweep")).as_dict()["answer"]
    both = math.hypot(HALF, HALF)
    bounds = {b["knob"]: b for b in answer["bounds"]}
    assert [b["knob"] for b in answer["bounds"]] == ["grains.friction", "drive.spring_constant", "rolling", "deeper"]
    assert {k: b["toward"] for k, b in bounds.items()} == {
        "grains.friction": "both",
        "drive.spring_constant": "positive",
        "rolling": "positive",
        "deeper": "not resolved",
    }
    assert answer["toward_positive"] == ["grains.friction", "drive.spring_constant", "rolling"]
    assert answer["toward_negative"] == ["grains.friction"]
    assert (bounds["grains.friction"]["low"], bounds["grains.friction"]["high"]) == pytest.approx(
        (-0.2 - both, 0.4 + both)
    )
    spring = bounds["drive.spring_constant"]  # 0.27: -0.115, 1: +0.25, 2: +0.75 from the base
    assert (spring["low"], spring["high"]) == pytest.approx((0.5 * (0.27 - 0.5) - both, 0.75 + both))
    assert (bounds["deeper"]["low"], bounds["deeper"]["high"]) == pytest.approx((0.1 - both, 0.1 + both))
    assert answer["positive_points"] == ["spring_constant2"]
    # friction0.5 is undecided (4 core-hours still needed), the deeper 15 d point not measured (no estimate)
    assert (answer["points"], answer["decided"], answer["unestimated"]) == (10, 8, 1)
    assert answer["core_hours_needed"] == pytest.approx(4.0)
    assert bounds["grains.friction"]["undecided"] == 1 and bounds["grains.friction"]["core_hours_needed"] == 4.0
    assert bounds["grains.friction"]["core_hours"] == pytest.approx(1.5 + 2.5)
    assert bounds["rolling"]["undecided"] == 0 and bounds["rolling"]["core_hours_needed"] is None
    spent = sum((r.get("core_seconds") or 0.0) + (r.get("bed_core_seconds") or 0.0) for r in ROWS) / 3600
    assert answer["core_hours"] == pytest.approx(spent)
    assert answer["spread_link"] is None  # every point's spread ratio is 0.6


def test_the_skewness_against_the_spread_ratio_by_rank():
    """Spearman's rho by its formula for ranks without ties, 1 - 6 sum d^2 / (n (n^2 - 1))."""
    spread = [0.5, 0.7, 0.9, 1.2, 2.0, 0.6]
    skew = [-0.9, -0.5, -0.6, 0.1, 0.3, -0.2]
    ranks_x = [sorted(spread).index(v) for v in spread]
    ranks_y = [sorted(skew).index(v) for v in skew]
    n = len(spread)
    rho = 1 - 6 * sum((a - b) ** 2 for a, b in zip(ranks_x, ranks_y)) / (n * (n * n - 1))
    stats = [{"spread_ratio": x, "skewness": y} for x, y in zip(spread, skew)]
    stats.append({"spread_ratio": None, "skewness": 0.5})  # a point without slips enough: left out
    link = spread_link(stats)
    assert link.points == n and link.spearman == pytest.approx(rho) and 0 < link.p_value < 0.2
    perfect = spread_link([{"spread_ratio": x, "skewness": -x} for x in (0.3, 0.5, 0.9, 1.4, 2.2, 3.0, 4.1)])
    assert perfect.spearman == pytest.approx(-1.0) and perfect.p_value < 0.01
    assert spread_link(stats[:2]) is None and spread_link([{"spread_ratio": 0.6, "skewness": y} for y in skew]) is None


def test_each_point_costs_its_atom_steps_per_simulated_second_against_the_base(tmp_path):
    """The base does 1e8 atom-steps per simulated second; friction 0.2 half as many (a step twice
    as long), friction 0.5 twice as many; every spring point half as many, so the spring alone
    is cheaper at every value and the answer says so beside its bounds. A row without the rate
    (pooled before it was kept) has no ratio."""
    from couette_dem.presentation.sensitivity import answer_lines, points_table

    work = {"base": 1e8, "friction0.2": 5e7, "friction0.5": 2e8} | {
        f"spring_constant{k}": 5e7 for k in ("0.27", "1", "2")
    }
    rows = [dict(r, atom_steps_per_simulated_s=work.get(r["point"]), analysed_s=10.0) for r in ROWS]
    data = read_sensitivity(write_sweep(tmp_path / "sweep", rows)).as_dict()
    stats = {r["point"]: r["statistics"] for r in data["rows"]}
    assert stats["base"]["atom_steps_per_s"] == pytest.approx(1e8) and stats["base"]["work_ratio"] == 1.0
    assert stats["friction0.2"]["work_ratio"] == pytest.approx(0.5) and stats["friction0.5"]["work_ratio"] == 2.0
    assert stats["base"]["core_s_per_s"] == pytest.approx(360.0)  # 3600 core-s over 10 s
    assert stats["fill_height0.02_frozen_below5"]["work_ratio"] is None
    bounds = {b["knob"]: b for b in data["answer"]["bounds"]}
    assert (bounds["grains.friction"]["work_ratio_low"], bounds["grains.friction"]["work_ratio_high"]) == (0.5, 2.0)
    assert bounds["drive.spring_constant"]["work_ratio_high"] == pytest.approx(0.5)
    assert bounds["deeper"]["work_ratio_low"] is None
    text = "\n".join(answer_lines(data))
    assert "| grains.friction | both | [" in text and "| 0.5-2 |" in text
    cheaper = next(line for line in text.splitlines() if line.startswith("Cheaper"))
    assert "drive.spring_constant (0.5 of its work" in cheaper and "grains.friction" not in cheaper
    assert any("| 0.5 |" in line and "friction" in line for line in points_table(data))
