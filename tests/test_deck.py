"""Geometry, data file, templates and readers, without the engine."""

import math

import numpy as np
import pytest

from couette_dem import geometry
from couette_dem.common.errors import ReadError
from couette_dem.engine import deck, readers, trace
from couette_dem.engine.data_file import data_file_text
from couette_dem.engine.state import Bed
from couette_dem.engine.templates import DeckTemplateError, fmt_number, render
from couette_dem.scene import config, derived
from couette_dem.scene.plan import make_plan

from . import scenes

#: a prepared bed as the measuring deck sees it (no engine: the file is never read here)
BED = Bed(key="k", folder=__import__("pathlib").Path("/beds/k"), step=1000, plate_angle=0.25, report={})


@pytest.mark.parametrize("inertia", [0.014, 0.0276, 0.040])
def test_bead_masses_hit_mass_and_inertia(inertia):
    layer = geometry.plate_layer(0.10, 0.18, 0.001, 0.002)
    m = geometry.bead_masses(layer, 1.3, inertia)
    assert np.all(m > 0)
    assert m.sum() == pytest.approx(1.3, rel=1e-12)
    i_z = np.sum(m * (layer.radius2 + 0.4 * 0.001**2))
    assert i_z == pytest.approx(inertia, rel=1e-9)
    # centre of mass on the axis
    com = (m[:, None] * layer.xy).sum(axis=0) / m.sum()
    assert np.hypot(*com) < 1e-12


def test_bead_masses_refuse_unreachable():
    layer = geometry.plate_layer(0.03, 0.05, 0.001, 0.002)
    lo, hi = geometry.inertia_bounds(layer, 0.3)
    with pytest.raises(ValueError):
        geometry.bead_masses(layer, 0.3, 1.01 * hi)
    with pytest.raises(ValueError):
        geometry.bead_masses(layer, 0.3, 0.99 * lo)


def test_pour_positions_count_and_no_overlap():
    pos = geometry.pour_positions(0.03, 0.05, 3000, 0.002, seed=7)
    assert pos.shape == (3000, 3)
    r = np.hypot(pos[:, 0], pos[:, 1])
    assert r.min() >= 0.03 + 0.001 and r.max() <= 0.05 - 0.001
    assert pos[:, 2].min() >= 0.001
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(pos).query(pos, k=2)
    assert dist[:, 1].min() > 0.002  # no two grains touch at insertion
    assert np.array_equal(pos, geometry.pour_positions(0.03, 0.05, 3000, 0.002, seed=7))


def test_data_file_masses(tmp_path):
    scene, _ = scenes.scene(scenes.TINY_BED)
    info = make_plan(scene)
    lines = data_file_text(info).splitlines()
    atoms = np.array([[float(x) for x in ln.split()] for ln in lines[lines.index("Atoms") + 2 :]])
    plate = atoms[atoms[:, 1] == 1]
    grains = atoms[atoms[:, 1] == 2]
    assert len(plate) == info.n_plate and len(grains) == info.n_grains == derived.n_grains(scene)
    vol = math.pi * plate[:, 2] ** 3 / 6
    mass = plate[:, 3] * vol
    assert mass.sum() == pytest.approx(0.3, rel=1e-12)
    r2 = plate[:, 4] ** 2 + plate[:, 5] ** 2
    assert np.sum(mass * (r2 + 0.1 * plate[:, 2] ** 2)) == pytest.approx(5e-4, rel=1e-9)
    marker = atoms[atoms[:, 0] == info.marker_id][0]
    assert marker[5] == 0.0 and marker[4] > 0
    # the plate starts above the poured grains
    assert plate[:, 6].min() - plate[0, 2] / 2 > grains[:, 6].max() + 0.001


def test_a_polydisperse_bed_has_the_requested_sizes():
    """The grains the engine is given (the data file's, floor grains apart) are uniform on
    [d (1 - p), d (1 + p)] (Kolmogorov-Smirnov; the sizes are stratified, so the statistic is
    far below its 1 % critical value), their mean d; the floor grains keep d."""
    from scipy import stats

    d, p = 0.002, 0.15
    scene, _ = scenes.scene(scenes.TINY_BED, grains__polydispersity=p, cell__rough_bottom=True)
    plan = make_plan(scene)
    lines = data_file_text(plan).splitlines()
    atoms = np.array([[float(x) for x in ln.split()] for ln in lines[lines.index("Atoms") + 2 :]])
    sizes, floor = atoms[atoms[:, 1] == 2, 2], atoms[atoms[:, 1] == 3, 2]
    assert len(sizes) == plan.n_grains > 1000 and len(floor) == plan.n_floor > 0
    assert sizes.min() >= d * (1 - p) and sizes.max() <= d * (1 + p)
    test = stats.kstest(sizes, stats.uniform(loc=d * (1 - p), scale=2 * p * d).cdf)
    assert test.statistic < 0.2 * 1.63 / math.sqrt(len(sizes)) and test.pvalue > 0.99
    assert sizes.mean() == pytest.approx(d, rel=1e-3) and np.all(floor == d)


def test_templates_are_strict():
    with pytest.raises(DeckTemplateError, match="needs a value for @{"):
        render("physics", {"E": 1})


def test_deck_has_only_needed_blocks(tmp_path):
    cal, _ = scenes.scene(scenes.CALIBRATION)
    text = deck.build_deck(make_plan(cal))
    assert "wall/gran" not in text and "nve/sphere" not in text and "force 1 off off off" in text
    assert "@{" not in text
    bed, _ = scenes.scene(scenes.TINY_BED)
    text = deck.build_deck(make_plan(bed), BED)
    assert "zcylinder" in text and "force 1 off off on" in text and "mesh/surface" not in text
    assert "soft_particles" not in text
    mesh, _ = scenes.scene(scenes.TINY_BED, cell__walls="mesh")
    assert "mesh/surface" in deck.build_deck(make_plan(mesh), BED)
    # the engine's stiffness guard: glass (70 GPa) needs hard_particles, 1 MPa soft_particles
    glass, _ = scenes.scene(scenes.TINY_BED, grains__youngs_modulus=7e10, numerics__timestep_fraction=0.2)
    assert "hard_particles  yes" in deck.build_deck(make_plan(glass), BED)
    soft, _ = scenes.scene(scenes.TINY_BED, grains__youngs_modulus=1e6, numerics__soft_particles=True)
    text = deck.build_deck(make_plan(soft), BED)
    assert "soft_particles  yes" in text and "hard_particles" not in text


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # meshio probing for binary STL
def test_wall_meshes_written(tmp_path):
    import meshio

    paths = geometry.write_wall_meshes(tmp_path, 0.03, 0.05, 0.02, n_segments=64)
    inner = meshio.read(paths["inner"])
    r = np.hypot(inner.points[:, 0], inner.points[:, 1])
    assert np.allclose(r, 0.03, rtol=1e-6)
    assert len(inner.cells_dict["triangle"]) == 128


def test_read_trace_text(tmp_path):
    p = tmp_path / "trace.txt"
    p.write_text("100 0.1 0.2 0.3 0.4 0.5\n200 0.2 0.2 0.3 0.4 0.5\n300 0.3 0.2")
    raw = trace.read_trace_text(p, timestep=1e-5, start_step=0, spring_constant=2.0)
    assert np.allclose(raw["time"], [1e-3, 2e-3])  # the cut last row is dropped
    assert list(raw) == [*trace.UNITS, "step"] and np.allclose(raw["spring_torque"], [0.6, 0.6])  # kappa * deflection
    p.write_text("100 0.1 0.2 0.3 0.4 0.5\nxx\n300 0.3 0.2 0.3 0.4 0.5\n")
    with pytest.raises(ReadError, match=":2: malformed"):
        trace.read_trace_text(p, timestep=1e-5, start_step=0, spring_constant=2.0)
    p.write_text("200 0.1 0.2 0.3 0.4 0.5\n100 0.3 0.2 0.3 0.4 0.5\n")
    with pytest.raises(ReadError, match="do not increase"):
        trace.read_trace_text(p, timestep=1e-5, start_step=0, spring_constant=2.0)


def test_engine_output_parsing():
    out = (
        "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled x)\nunits si\nfix a all bogus\n"
        "ERROR: Invalid fix style (./src/modify.cpp:123)\n"
    )
    assert readers.engine_error(out) == "Invalid fix style"
    assert readers.offending_line(out, ["units si", "fix a all bogus"]) == "fix a all bogus"
    assert readers.engine_version(out).startswith("LIGGGHTS-PUBLIC 3.8.0")
    assert (
        readers.engine_error("ERROR on proc 1: Lost atoms: original 10 current 9 (x.cpp:1)")
        == "Lost atoms: original 10 current 9"
    )
    assert readers.progress("COUETTE_PROGRESS measure 1200") == ("measure", 1200)


def test_preload_starts_the_motor_ahead_and_keeps_the_deflection_identity():
    """drive.preload = p: the motor starts p x 0.4 M g r_eff / kappa ahead of the bed's plate
    angle, and theta's offset grows by the same angle, so that deflection = omega0 t - theta."""
    plain = make_plan(scenes.scene(scenes.TINY_BED)[0])
    loaded = make_plan(scenes.scene(scenes.TINY_BED, drive__preload=0.8)[0])
    s = loaded.scene
    delta0 = 0.8 * 0.4 * s.plate.mass * 9.81 * derived.effective_radius(s) / s.drive.spring_constant
    assert derived.preload_angle(s) == pytest.approx(delta0, rel=1e-3)
    assert loaded.preload_angle == derived.preload_angle(s) and plain.preload_angle == 0.0
    a = deck._bed_motor(plain, BED)
    b = deck._bed_motor(loaded, BED)
    assert float(b["theta_offset"]) - float(a["theta_offset"]) == pytest.approx(delta0, rel=1e-6)
    assert b["motor_angle"].startswith(fmt_number(BED.plate_angle + derived.preload_angle(s)) + "+")
    assert f"variable        a equal {b['motor_angle']}" in deck.build_deck(loaded, BED)
    with pytest.raises(config.ConfigError, match=r"drive.preload = 1.2 is invalid: must lie in \[0, 0.95\]"):
        scenes.scene(scenes.TINY_BED, drive__preload=1.2)


def test_deck_formats_the_plans_numbers():
    """The deck computes no number of its own: the lay's speeds and drag, the skin, the gap,
    the progress interval and the pre-shear's drive are the plan's, formatted."""
    from pathlib import Path

    assert "derived" not in Path(deck.__file__).read_text()
    scene, _ = scenes.scene(scenes.TINY_BED, prepare__omega=0.1, prepare__spring_constant=50.0)
    plan = make_plan(scene)
    v = deck.common_values(plan)
    for key, value in (
        ("skin", plan.neighbor_skin),
        ("gap", plan.plate_gap),
        ("gravity", plan.gravity),
        ("lay_speed", plan.lay_speed),
        ("landed_speed", plan.landed_speed),
        ("lay_drag", plan.lay_drag),
        ("settle_speed", plan.settle_speed),
    ):
        assert v[key] == fmt_number(value), key
    assert v["progress_every"] == plan.progress_every and v["lay_chunks"] == plan.lay_checks == 20
    text = deck.build_prepare_deck(plan, "bed.restart")
    assert f"fix             lay_drag plate viscous {fmt_number(plan.lay_drag)}\n" in text
    assert f'if              "${{plate_speed}} < {fmt_number(plan.landed_speed)}"' in text
    assert f"neighbor        {fmt_number(plan.neighbor_skin)} bin" in text
    chunk = deck.build_preshear_deck(
        plan, "bed.restart", start_step=10, motor_angle=0.5, chunk_steps=100, trace_file="t.txt", bed_restart="b"
    )
    assert f"+{fmt_number(plan.preshear_omega)}*(step-10)*" in chunk and plan.preshear_omega == 0.1
    assert f"variable        kappa equal {fmt_number(plan.preshear_spring_constant)}" in chunk


def test_still_base_lines_only_with_the_key():
    """The measuring deck from a bed freezes the base only when the scene has one; the bed's
    decks and a resumed run (its restart files hold the frozen types) never freeze it."""
    deep = dict(cell__fill_height=0.012)
    plain = make_plan(scenes.scene(scenes.TINY_BED, **deep)[0])
    zero = make_plan(scenes.scene(scenes.TINY_BED, **deep, cell__frozen_below=0)[0])
    still = make_plan(scenes.scene(scenes.TINY_BED, **deep, cell__frozen_below=2.0)[0])
    text, frozen = deck.build_deck(plain, BED), deck.build_deck(still, BED)
    assert deck.build_deck(zero, BED) == text and "frozen" not in text
    assert "variable        monitor_n equal count(grains)\n" in text
    # the freeze block comes after the restart and the type groups, before the walls and the integrator
    region = f"region          frozen_base block INF INF INF INF INF {fmt_number(still.frozen_height)} units box"
    order = [
        "read_restart",
        "group           floor type 3",
        region,
        "group           frozen intersect frozen_zone grains",
        "set             group frozen type 3",
        "set             group frozen vx 0.0 vy 0.0 vz 0.0 omegax 0.0 omegay 0.0 omegaz 0.0",
        "group           grains delete",
        "group           grains type 2",
        'print           "COUETTE_FROZEN n_frozen ${n_frozen} n_moving ${n_moving}"',
        "fix             wall_floor grains wall/gran",
        "fix             integrate grains nve/sphere",
    ]
    at = 0
    for line in order:  # each after the one before
        at = frozen.index(line, at)
    # the frozen grains are type 3: physics.in already drops type 3 3 pairs from the list
    assert "exclude type 3 3" in frozen and "variable        monitor_n equal count(grains)+count(frozen)\n" in frozen
    # everything else is the same deck, line for line
    block = render("freeze", {"frozen_height": fmt_number(still.frozen_height)})
    assert frozen.replace(block + "\n", "").replace("count(grains)+count(frozen)", "count(grains)") == text
    # the bed is the same: its decks do not freeze
    assert deck.build_prepare_deck(still, "b") == deck.build_prepare_deck(plain, "b")
    kw = dict(start_step=10, motor_angle=0.5, chunk_steps=100, trace_file="t.txt", bed_restart="b")
    assert deck.build_preshear_deck(still, "r", **kw) == deck.build_preshear_deck(plain, "r", **kw)
    resume = deck.build_resume_deck(still, "restart/state.100.restart", BED)
    assert "region          frozen_base" not in resume and "count(grains)+count(frozen)" in resume


NEIGHBOUR_FIELDS = ("neighbor_every", "neighbor_check", "sort_every", "sort_binsize")


def test_neighbour_and_sort_lines_only_when_set():
    """Unset, the deck keeps the engine's own neighbour and sorting settings (text unchanged);
    each field set writes its keyword, the sort line after the neighbour settings, in every stage."""
    scene, _ = scenes.scene(scenes.TINY_BED)
    assert all(getattr(scene.numerics, f) is None for f in NEIGHBOUR_FIELDS)
    plain = make_plan(scene)
    assert deck.neighbour_values(scene.numerics) == {"neigh_options": "", "sort_line": ""}
    default_text = deck.build_deck(plain, BED)
    assert "neigh_modify    delay 0 exclude type 1 1 exclude type 3 3 exclude type 1 3\n" in default_text
    neigh = [ln for ln in default_text.splitlines() if ln.startswith(("neigh_modify", "atom_modify"))]
    assert neigh == [
        "atom_modify     map array",
        "neigh_modify    delay 0 exclude type 1 1 exclude type 3 3 exclude type 1 3",
    ]
    set_, _ = scenes.scene(
        scenes.TINY_BED,
        numerics__neighbor_every=2,
        numerics__neighbor_check=False,
        numerics__sort_every=100,
        numerics__sort_binsize=0.001,
    )
    plan = make_plan(set_)
    line = "neigh_modify    delay 0 every 2 check no exclude type 1 1 exclude type 3 3 exclude type 1 3\n"
    sort = "atom_modify     sort 100 0.001\n"
    for text in (deck.build_deck(plan, BED), deck.build_prepare_deck(plan, "bed.restart")):
        assert line + sort in text
        assert text.index("atom_modify     map array") < text.index(sort)  # map before the box, sort after
    only_sort, _ = scenes.scene(scenes.TINY_BED, numerics__sort_every=0)
    text = deck.build_deck(make_plan(only_sort), BED)
    assert "delay 0 exclude type 1 1 exclude type 3 3 exclude type 1 3\natom_modify     sort 0 0.0\n" in text
    only_check, _ = scenes.scene(scenes.TINY_BED, numerics__neighbor_check=True)
    assert "neigh_modify    delay 0 check yes exclude" in deck.build_deck(make_plan(only_check), BED)
