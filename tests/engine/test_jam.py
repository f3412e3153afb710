"""Grains wedged at the plate's rims: the geometry's rule, the plan's refusal, the step the drive
makes too coarse, and the monitor's diagnosis of a stopped run (a jam or a step instability)."""

import math

import numpy as np
import pytest

from couette_dem.beds.prepare import ensure_bed
from couette_dem.common.errors import ConfigError, UnstableRunError
from couette_dem.engine.diagnose import Atoms, classify, diagnose
from couette_dem.engine.watch import Sample, Watch, parse_monitor
from couette_dem.geometry import rim_wedge
from couette_dem.geometry.wedge import wedge_angle
from couette_dem.scene import stability
from couette_dem.scene.plan import make_plan
from tests import scenes

MM = 1e-3


# ------------------------------------------------------------------ the geometry's rule
def test_the_issue_scene_wedges_and_a_clearance_well_inside_the_safe_range_does_not():
    """d = 2 mm grains and beads, mu = 0.3, squeezed by the monitor's 0.2 d = 0.4 mm: L = 1.6 mm,
    alpha_lock = max(2 atan 0.3, asin(1 / 1.6)) = 38.68 degrees, c_wedge = 1.6 cos(alpha_lock)
    - 0.4 mm = 0.849 mm; a grain passes freely from 2 mm."""
    rule = rim_wedge(2 * MM, 2 * MM, 0.0, 0.3, 0.3, squeeze=0.4 * MM)
    assert math.degrees(rule.lock_angle) == pytest.approx(math.degrees(math.asin(1 / 1.6)))
    onset = 1.6 * MM * math.cos(math.asin(1 / 1.6)) - 0.4 * MM
    (unsafe,) = rule.unsafe
    assert unsafe.low == pytest.approx(onset) and onset == pytest.approx(0.849 * MM, abs=1e-6)
    assert unsafe.high == pytest.approx(2 * MM)
    assert rule.wedges(1.0 * MM)  # the issue's scene
    assert not rule.wedges(0.4 * MM) and not rule.wedges(2.5 * MM)
    assert "0 <= clearance < 0.849 mm" in rule.allowed() and "clearance >= 2 mm" in rule.allowed()
    # the wedged grain of the issue: 0.7 mm from the wall, its centre 1.3 mm from the bead's axis
    # and 1.6 mm from its centre: wedge angle 35.7 degrees, below the lock angle
    alpha = wedge_angle(1.0 * MM, 1.0 * MM, 1.0 * MM, 0.3 * MM, 0.4 * MM)
    assert math.degrees(alpha) == pytest.approx(math.degrees(math.acos(1.3 / 1.6)))
    assert alpha < rule.lock_angle


def test_friction_and_polydispersity_widen_the_wedging_range():
    rigid = rim_wedge(2 * MM, 2 * MM, 0.0, 0.3, 0.3)
    # rigid grains: the friction lock, 2 atan 0.3 = 33.4 degrees, beats asin(1/2) = 30
    assert rigid.unsafe[0].low == pytest.approx(2 * MM * math.cos(2 * math.atan(0.3)))
    assert not rigid.wedges(1.0 * MM)
    rough = rim_wedge(2 * MM, 2 * MM, 0.0, 0.6, 0.6)
    assert rough.unsafe[0].low < rigid.unsafe[0].low
    poly = rim_wedge(2 * MM, 2 * MM, 0.1, 0.3, 0.3)
    assert poly.unsafe[0].low < rigid.unsafe[0].low and poly.unsafe[0].high == pytest.approx(2.2 * MM)
    slippery = rim_wedge(2 * MM, 2 * MM, 0.0, 0.3, 0.05)  # the smaller coefficient counts
    assert slippery.unsafe[0].low == pytest.approx(2 * MM * math.cos(math.asin(0.5)))


# ------------------------------------------------------------------ the plan's refusals
def test_the_plan_refuses_a_wedging_clearance_before_anything_is_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scene, _ = scenes.scene(
        scenes.TINY_BED, numerics__allow_rim_wedge=False, drive__omega=0.6, plate__radial_clearance=1e-3
    )
    with pytest.raises(ConfigError) as info:
        make_plan(scene)
    err = info.value
    assert err.field == "plate.radial_clearance" and err.value == pytest.approx(1e-3)
    assert "a grain of d = 2 mm" in str(err) and "between the rim bead and the inner (or outer) wall" in str(err)
    assert "0 <= clearance < 0.849 mm" in str(err) and "numerics.allow_rim_wedge = true" in str(err)
    assert list(tmp_path.iterdir()) == []
    safe, _ = scenes.scene(scenes.TINY_BED, numerics__allow_rim_wedge=False, plate__radial_clearance=0.5e-3)
    make_plan(safe)


def test_the_plan_refuses_a_step_the_drive_makes_too_coarse():
    """At 30 rad/s the tiny bed's plate edge moves at 1.5 m/s: its Hertz impact on a grain lasts
    ~2.4e-4 s, and 0.2 Rayleigh times (3.4e-6 s... x 5) is more than 0.3 of it."""
    scene, _ = scenes.scene(scenes.TINY_BED, drive__omega=30.0, numerics__timestep_fraction=1.0)
    with pytest.raises(ConfigError) as info:
        make_plan(scene)
    err = info.value
    assert err.field == "numerics.timestep_fraction" and "Hertz time" in str(err)
    g = scene.grains
    t_h = stability.hertz_time(g.diameter, g.density, g.youngs_modulus, g.poisson_ratio, 30.0 * 0.05)
    bound = float(str(err).split("a step <= ")[1].split(" s")[0])
    assert bound == pytest.approx(stability.MAX_HERTZ_FRACTION * t_h, rel=1e-3)
    make_plan(scenes.scene(scenes.TINY_BED, drive__omega=30.0, numerics__timestep_fraction=0.2)[0])


# ------------------------------------------------------------------ the diagnosis
LIMITS = stability.Limits(n_grains=100, max_overlap=4e-4, max_rms_speed=1.5, timestep=1.7e-5, hint="lower the step")


def _samples(overlaps, speeds):
    return [Sample(100 * (k + 1), 100, v, o) for k, (o, v) in enumerate(zip(overlaps, speeds))]


def test_steady_growth_at_low_speed_is_a_jam_and_sudden_growth_at_high_speed_a_step():
    jam = _samples(np.linspace(1.1e-4, 4.1e-4, 16), [0.02] * 16)
    assert classify(jam, LIMITS) == "jam"
    step = _samples([1e-5, 1.2e-5, 1.1e-5, 2e-4, 9e-4], [0.05, 0.05, 0.06, 0.9, 1.4])
    assert classify(step, LIMITS) == "step"
    assert classify(_samples([1e-5] * 5, [0.05, 0.05, 0.05, 0.05, 2.0]), LIMITS) == "step"  # speed bound
    assert classify(_samples([3.9e-4, 4.1e-4], [0.02, 0.02]), LIMITS) == "unclear"  # too few samples
    d = diagnose(step, LIMITS)
    assert d.kind == "step" and "lower the step" in d.hint


def test_the_monitor_line_names_the_pair_and_the_wall_of_a_wedged_grain():
    """The issue's wedge: grain at r = 3.07 cm (0.3 mm into the inner wall at 3.00 cm) under plate
    bead 7 at r = 3.20 cm, 0.93 mm higher, overlapping it by 0.40 mm."""
    atoms = Atoms(
        n_plate=10,
        n_floor=5,
        bead_radius=1e-3,
        grain_radii=np.full(100, 1e-3),
        inner_radius=0.03,
        outer_radius=0.05,
        clearance_advice="plate.radial_clearance = 1 mm; grains are pushed away for ...",
    )
    watch = Watch(LIMITS, atoms=atoms)
    h = math.sqrt(1.6**2 - 1.3**2) * MM
    for k, overlap in enumerate(np.linspace(1.1e-4, 4.1e-4, 16)):
        line = f"COUETTE_MONITOR {1000 * (k + 1)} 100 0.02 {float(overlap)!r} 20 7 0.0307 0 0.004 0.032 0 {0.004 + h!r}"
        reason = watch(line)
    assert reason is not None and "largest overlap reached" in reason
    assert "plate bead 7 and grain 20" in reason or "grain 20 and plate bead 7" in reason
    assert "the inner wall (overlap 0.3 mm)" in reason
    assert watch.diagnosis.kind == "jam"
    assert "a grain is wedged" in watch.hint and "plate.radial_clearance" in watch.hint
    assert "lowering the time step will not help" in watch.hint
    sample = parse_monitor("COUETTE_MONITOR 10 100 0.1 -1e+20 -1e+20 -1e+20 0 0 0 0 0 0")
    assert sample.pair is None and sample.max_overlap == 0.0  # no contact: no pair
    assert parse_monitor("COUETTE_MONITOR 10 100 0.1 1e-5").pair is None  # a deck of before


@pytest.mark.engine
def test_a_run_stopped_by_the_monitor_names_the_pair_from_the_engine(tmp_path):
    """Forced: a limit of 0.1 % of a diameter stops the tiny bed's pour at its first sample; the
    pair the engine reports is a touching pair of the plan's atoms, 2 mm apart less its overlap."""
    scene, _ = scenes.scene(scenes.TINY_BED, numerics__max_overlap=0.001, run__settle_time=0.03)
    plan = make_plan(scene)
    with pytest.raises(UnstableRunError) as info:
        ensure_bed(plan, store=tmp_path / "beds", progress=False)
    text = str(info.value)
    assert "largest overlap reached" in text and "the largest overlap is between grain" in text
    overlap = float(text.split("reached ")[1].split(" m")[0])
    r = float(text.split(" at r = ")[1].split(" cm")[0]) / 100
    assert 0.002 * 0.001 < overlap < 0.002 and plan.scene.cell.inner_radius < r < plan.scene.cell.outer_radius
