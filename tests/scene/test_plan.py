"""The plan of a scene and the input files rendered from it, without the engine."""

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from couette_dem import geometry
from couette_dem.beds.prepare import bed_key
from couette_dem.cli import main
from couette_dem.engine import deck, resources, trace
from couette_dem.engine.data_file import data_file_text
from couette_dem.scene import derived, time_steps
from couette_dem.scene import library as shipped
from couette_dem.scene import numbers as plan_numbers
from couette_dem.scene import plan as plans
from couette_dem.scene.plan import Plan, make_plan
from tests import scenes
from tests.engine.test_deck import BED


def test_plan_is_computed_once_and_immutable():
    scene, _ = scenes.scene(scenes.TINY_BED)
    plan = make_plan(scene)
    with pytest.raises(AttributeError):
        plan.timestep = 1.0
    with pytest.raises(TypeError):
        plan.steps["measure"] = 1
    with pytest.raises(ValueError):
        plan.grains[0, 0] = 0.0
    # the plan's numbers are the scene's formulas, evaluated once
    assert plan.timestep == time_steps.timestep(scene)
    assert dict(plan.steps) == time_steps.stage_steps(scene)
    assert plan.n_grains == derived.n_grains(scene) == len(plan.grains)
    s = plan.summary()
    assert s["total_steps"] == sum(plan.steps.values())
    # the measuring run's clock starts at 0 with the motor
    assert s["motor_start_step"] == 0 and s["measure_start_step"] == plan.steps["spinup"]
    assert s["measure_end_step"] == plan.steps["spinup"] + plan.steps["measure"]
    # settling is checked every twentieth of its longest time
    assert s["settle_steps"] == 20 * s["settle_check_steps"] >= scene.run.settle_time / plan.timestep
    assert s["n_samples"] * plan.sample_every == plan.steps["measure"]
    assert s["atom_steps"] == s["n_atoms"] * s["total_steps"]
    # r_eff of the 3/5 cm annulus, and the plate's edge speed omega0 Ro
    assert s["effective_radius"] == pytest.approx(2 / 3 * (0.05**3 - 0.03**3) / (0.05**2 - 0.03**2))
    assert s["plate_edge_velocity"] == pytest.approx(0.2 * 0.05)
    # the plate starts above every poured grain
    assert plan.plate_z - scene.plate.bead_diameter / 2 > plan.grains[:, 2].max() + scene.grains.diameter / 2


def test_rendered_decks_are_filled_and_consistent():
    scene, _ = scenes.scene(scenes.TINY_BED)
    plan = make_plan(scene)
    prep = deck.render_prepare_inputs(plan, "bed.restart")
    assert set(prep.files) == {deck.DATA_FILE, deck.PREPARE_DECK_FILE} and prep.deck == deck.PREPARE_DECK_FILE
    text = prep[deck.PREPARE_DECK_FILE]
    assert "@{" not in text
    # settling: at most 20 checks of the rms speed, each after a chunk of the planned length
    assert "variable        settle_i loop 20\n" in text
    assert f"run             {plan.settle_chunk}\n" in text
    # landing: the plate's speed checked every twentieth of the longest lay
    assert f"run             {plan.lay_chunk}\n" in text and text.count("loop 20\n") == 2
    assert plan.steps["lay"] == 20 * plan.lay_chunk
    assert "write_restart   bed.restart" in text and text.index("write_restart") > text.index("COUETTE_LAID")
    assert f"gravity {derived.GRAVITY!r} vector" in text
    # the data file holds every atom of the plan, plate beads first
    data = prep[deck.DATA_FILE].splitlines()
    assert f"{plan.n_atoms} atoms" in data
    rows = data[data.index("Atoms") + 2 :]
    assert len(rows) == plan.n_atoms
    assert all(r.split()[1] == "1" for r in rows[: plan.n_plate])

    inputs = deck.render_inputs(plan, BED)
    assert set(inputs.files) == {deck.DECK_FILE}  # the state comes from the bed
    text = inputs[deck.DECK_FILE]
    assert "@{" not in text and "read_restart    /beds/k/bed.restart" in text
    # the clock starts at 0 right before the first run; spin-up and measure as planned
    lines = text.splitlines()
    first_run = next(i for i, ln in enumerate(lines) if ln.startswith("run "))
    assert lines[first_run - 1] == "reset_timestep  0" and text.count("reset_timestep") == 1
    assert lines[first_run] == f"run             {plan.steps['spinup']}"
    assert f"run             {plan.steps['measure']}" in lines
    assert f"fix             trace all print {plan.sample_every} " in text
    # the trace line prints one variable per trace column, in the order the reader expects
    line = next(ln for ln in lines if ln.startswith("fix             trace"))
    printed = line.split('"')[1].split()
    assert printed == ["${" + c.variable + "}" for c in trace.PRINTED]
    # the motor starts from the bed's plate angle, so the spring starts relaxed
    assert f"variable        a equal {BED.plate_angle!r}+{scene.drive.omega!r}*(step-0)*{plan.timestep!r}" in text
    with pytest.raises(ValueError, match="prepared bed"):
        deck.build_deck(plan)  # a scene with grains is never measured from its loose pour


def test_preshear_chunk_deck_continues_the_bed():
    scene, _ = scenes.scene(
        scenes.TINY_BED, prepare__preshear_time=1.0, prepare__omega=0.3, prepare__spring_constant=2.0
    )
    plan = make_plan(scene)
    text = deck.build_preshear_deck(
        plan,
        "bed.0.restart",
        start_step=12345,
        motor_angle=0.7,
        chunk_steps=plan.preshear_chunk,
        trace_file="preshear.txt",
        bed_restart="bed.restart",
    )
    assert "@{" not in text and "read_restart    bed.0.restart" in text
    lines = text.splitlines()
    # no restart files of its own, no clock reset; the pre-shear's drive, continuing its motor
    assert "restart         0" in lines and "reset_timestep" not in text
    assert "variable        a equal 0.7+0.3*(step-12345)*" + repr(plan.timestep) in lines
    assert "variable        kappa equal 2.0" in lines
    assert f"run             {plan.preshear_chunk}" in lines
    assert "append preshear.txt" in text
    assert lines.index("write_restart   bed.restart") > lines.index(f"run             {plan.preshear_chunk}")


def test_outputs_only_when_asked():
    scene, _ = scenes.scene(scenes.TINY_BED, numerics__monitor_interval=0.0)
    text = deck.build_deck(make_plan(scene), BED)
    assert "dump" not in text and "pair/gran/local" not in text and "COUETTE_MONITOR" not in text
    # the stability monitor is on by default, every monitor_interval, and dumps nothing
    plan = make_plan(scenes.scene(scenes.TINY_BED)[0])
    text = deck.build_deck(plan, BED)
    assert "dump" not in text and plan.monitor_every == round(0.01 / plan.timestep)
    assert f'fix             monitor all print {plan.monitor_every} "COUETTE_MONITOR' in text
    scene, _ = scenes.scene(scenes.TINY_BED, output__particles_every=0.01, output__contacts_every=0.05)
    plan = make_plan(scene)
    assert plan.particles_every == 10 * plan.sample_every and plan.contacts_every == 50 * plan.sample_every
    lines = deck.build_deck(plan, BED).splitlines()
    dump = next(i for i, ln in enumerate(lines) if ln.startswith("dump            particles"))
    assert f"custom {plan.particles_every} particles.dump id type x y z vx vy vz radius" in lines[dump]
    # particles are dumped from the measuring stage on (defined after the spin-up's run)
    spinup = lines.index(f"run             {plan.steps['spinup']}")
    assert spinup < dump < lines.index(f"run             {plan.steps['measure']}")
    # contact computes stand before the first run (the engine takes them only there)
    assert (
        next(i for i, ln in enumerate(lines) if ln.startswith("compute         contacts all pair/gran/local")) < spinup
    )
    # the engine takes one pair/gran/local compute only: the monitor reads the contacts' overlaps
    computes = [ln for ln in lines if ln.startswith("compute") and "pair/gran/local" in ln]
    assert computes == [deck.CONTACTS_COMPUTE]
    (reduce,) = [ln for ln in lines if ln.startswith("compute         monitor_overlap all reduce max")]
    # the pair's ids (7, 8) and centres (1-6) taken at the row of the largest overlap (16)
    assert reduce.split("max ")[1].startswith("c_contacts[7] c_contacts[8] c_contacts[1]")
    assert "c_contacts[16] replace 1 9 " in reduce and reduce.endswith("replace 8 9")
    assert "wall/gran/local" not in "\n".join(lines)  # primitive walls have no wall contacts
    mesh, _ = scenes.scene(scenes.TINY_BED, cell__walls="mesh", output__contacts_every=0.05)
    assert "wall/gran/local" in deck.build_deck(make_plan(mesh), BED)


def test_bed_key_depends_on_the_bed_only():
    scene, _ = scenes.scene(scenes.TINY_BED)
    key = bed_key(make_plan(scene))
    for same in (
        {"drive__omega": 0.05},
        {"drive__spring_constant": 2.0},
        {"run__measure_time": 1.0},
        {"run__spinup_time": 0.5},
        {"numerics__ranks": 2},
        {"output__particles_every": 0.01},
        {"numerics__monitor_interval": 0.001},
        {"numerics__max_overlap": 0.2},
    ):
        assert bed_key(make_plan(scenes.scene(scenes.TINY_BED, **same)[0])) == key, same
    for other in (
        {"run__seed": 7},
        {"grains__friction": 0.5},
        {"plate__mass": 0.4},
        {"cell__rough_bottom": True},
        {"run__settle_time": 0.2},
        {"prepare__preshear_time": 1.0},
        {"numerics__timestep_fraction": 0.1},
        {"plate__passage_margin": 0.05},
        {"plate__rim_margin": 0.15},
    ):
        assert bed_key(make_plan(scenes.scene(scenes.TINY_BED, **other)[0])) != key, other
    # with pre-shear, the pre-shear's drive matters, the measuring drive does not
    pre = dict(prepare__preshear_time=1.0, prepare__omega=0.3, prepare__spring_constant=1.0)
    key = bed_key(make_plan(scenes.scene(scenes.TINY_BED, **pre)[0]))
    assert bed_key(make_plan(scenes.scene(scenes.TINY_BED, **pre, drive__omega=0.05)[0])) == key
    assert bed_key(make_plan(scenes.scene(scenes.TINY_BED, **{**pre, "prepare__omega": 0.2})[0])) != key


def test_rim_margin_follows_the_hertz_overlap_of_the_plates_load():
    """The rims' default margin is twice the Hertz overlap at ten times the weight per bead (soft
    grains overlap more: delta ~ E^(-2/3)), never below the interior's passage_margin; the layer
    honours both: no reachable point beyond the interior's reach, none at the walls beyond the rims'."""
    soft, _ = scenes.scene(scenes.TINY_BED, grains__youngs_modulus=3e6, numerics__soft_particles=True)
    g, p, c = soft.grains, soft.plate, soft.cell
    a = p.bead_diameter / 2
    band = math.pi * ((c.outer_radius - p.radial_clearance - a) ** 2 - (c.inner_radius + p.radial_clearance + a) ** 2)
    force = 10 * p.mass * 9.81 / (0.58 * band / (math.pi * a * a))
    e_star = g.youngs_modulus / (2 * (1 - g.poisson_ratio**2))
    # Hertz: F = (4/3) E* sqrt(R*) delta^(3/2), R* = a/2 for equal spheres
    delta = (force / (4 / 3 * e_star * math.sqrt(a / 2))) ** (2 / 3)
    assert derived.rim_margin(soft) == pytest.approx(2 * delta / (2 * a), rel=1e-12)
    stiff, _ = scenes.scene(scenes.TINY_BED, grains__youngs_modulus=3e7)
    assert derived.rim_margin(stiff) == pytest.approx(max(0.02, derived.rim_margin(soft) * 10 ** (-2 / 3)))
    glass, _ = scenes.scene(scenes.TINY_BED, grains__youngs_modulus=7e10, numerics__timestep_fraction=0.1)
    assert derived.rim_margin(glass) == glass.plate.passage_margin == 0.02
    given, _ = scenes.scene(scenes.TINY_BED, plate__rim_margin=0.2, plate__passage_margin=0.05)
    assert derived.rim_margin(given) == 0.2
    from couette_dem import geometry

    for sc in (soft, given):
        layer, rim, inner = derived.plate_layer(sc), derived.rim_margin(sc), sc.plate.passage_margin
        rg = sc.grains.diameter / 2
        _points, dist, on_edge = geometry.largest_gaps(layer.xy, c.inner_radius + rg, c.outer_radius - rg, 1e-5)
        assert dist.max() < (1 - inner) * (a + rg) + 1e-5
        assert dist[on_edge].max() < (1 - rim) * (a + rg) + 1e-5  # at the walls: the rims' reach
    assert make_plan(soft).summary()["plate_rim_margin"] == derived.rim_margin(soft)


def test_resume_deck_continues_the_measuring_stage(tmp_path):
    scene, _ = scenes.scene(scenes.TINY_BED)
    plan = make_plan(scene)
    inputs = deck.render_resume_inputs(plan, "restart/state.1000.restart", BED)
    assert inputs.deck == deck.RESUME_DECK_FILE and list(inputs.files) == [deck.RESUME_DECK_FILE]
    text = inputs[deck.RESUME_DECK_FILE]
    assert "@{" not in text
    assert "read_restart    restart/state.1000.restart" in text and "read_data" not in text
    # every fix is defined again (the engine stores none of them), and the run ends where planned
    for fix in (
        "fix             plate_body plate rigid",
        "fix             spring1 driver1 addforce",
        "fix             spring3 driver3 addforce",
        "fix             integrate grains nve/sphere",
        "fix             trace all print",
    ):
        assert fix in text
    assert f"run             {plan.measure_end_step} upto" in text
    assert "thermo_modify   lost error" in text and "reset_timestep" not in text
    # the motor keeps the phase of the run's bed
    assert f"variable        a equal {BED.plate_angle!r}+" in text
    written = inputs.write(tmp_path)
    assert [p.name for p in written] == [deck.RESUME_DECK_FILE]
    assert (tmp_path / deck.RESUME_DECK_FILE).read_text() == text


def test_calibration_plan_has_no_grains_and_no_walls():
    scene, _ = scenes.scene(scenes.CALIBRATION)
    plan = make_plan(scene)
    assert not plan.has_grains and plan.n_floor == 0
    text = deck.render_inputs(plan)[deck.DECK_FILE]
    assert "wall/gran" not in text and "COUETTE_SETTLED" not in text
    # with no grains, a 2000th of the spring period at most, a whole number per sample
    assert plan.timestep <= 2 * math.pi * math.sqrt(4e-4 / 0.15) / 2000 + 1e-15 or scene.numerics.timestep
    assert 1e-3 / plan.timestep == pytest.approx(round(1e-3 / plan.timestep))


def test_mesh_scene_renders_its_stl_files():
    scene, _ = scenes.scene(scenes.TINY_BED, cell__walls="mesh")
    plan = make_plan(scene)
    assert set(deck.MESH_FILES.values()) <= set(deck.render_prepare_inputs(plan, "b").files)
    inputs = deck.render_inputs(plan, BED)
    assert set(deck.MESH_FILES.values()) <= set(inputs.files)
    assert inputs["wall_inner.stl"].startswith("solid")


def test_check_and_plan_agree(tmp_path, capsys, monkeypatch):
    import json

    # a cache no run has calibrated yet (the session's is, by the engine tests' runs)
    monkeypatch.setenv("COUETTE_DEM_CACHE", str(tmp_path / "cache"))
    path = scenes.write(tmp_path, scenes.TINY_BED)
    assert main(["check", str(path), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    scene, _ = scenes.scene(scenes.TINY_BED)
    plan = make_plan(scene)
    cost = {
        k: printed.pop(k)
        for k in [k for k in printed if k.startswith("predicted_") or k in ("cost_model", "outputs_fit")]
    }
    assert set(printed.pop("settings")) == {"liggghts", "mpirun", "beds", "cache"}  # the machine's, not the plan's
    # where the bed comes from, and its preparation counted only when it is to be made
    bed = printed.pop("bed")
    assert bed.startswith(("to be prepared", "prepared already"))
    assert (cost["predicted_bed_wall_time"] > 0) == bed.startswith("to be prepared")
    # the split among the ranks, the deck's (couette_dem.engine.decomposition)
    from couette_dem.engine.decomposition import decomposition

    split = decomposition(plan)
    assert printed.pop("mpi_grid") == " x ".join(str(n) for n in split["grid"])
    assert printed.pop("mpi_imbalance") == pytest.approx(split["imbalance"])
    assert printed.pop("mpi_engine_grid_imbalance") == pytest.approx(split["engine_imbalance"])
    assert printed.pop("atoms_per_rank") == pytest.approx(plan.n_atoms / plan.scene.numerics.ranks)
    # the shape decision's planning figure: the power table's effective samples, one per
    # TORQUE_CORRELATION_PERIODS spring periods
    from couette_dem.stats import shape_rule as shape

    assert printed.pop("shape_decision_time") == pytest.approx(
        printed.pop("shape_decision_effective_samples") * shape.TORQUE_CORRELATION_PERIODS * plan.spring_period
    )
    assert printed == json.loads(json.dumps(plan.summary()))
    # the cost model's prediction: atom-steps over the throughput (this cache holds none: the
    # defaults, uncalibrated, with a range)
    assert cost["cost_model"].startswith("uncalibrated") and cost["outputs_fit"].startswith("yes")
    assert cost["predicted_wall_time_low"] < cost["predicted_wall_time"] < cost["predicted_wall_time_high"]
    assert cost["predicted_measure_wall_time"] == pytest.approx(
        plan.n_atoms * plan.measure_run_steps / cost["predicted_atom_steps_per_s"]
    )


# ---------------------------------------------------------------- the command line
@pytest.mark.parametrize(
    "argv, fragment",
    [
        (
            ["sweep", "S", "--omega", "0.1", "--spring-constant", "1", "--out", "o", "--bootstrap", "-1"],
            "--bootstrap: -1 is invalid: must be an integer >= 0",
        ),
        (
            ["sweep", "S", "--omega", "0.1", "--spring-constant", "1", "--out", "o", "--jobs", "0"],
            "--jobs: 0 is invalid: must be an integer >= 1",
        ),
        (["run", "S", "--out", "o", "--np", "two"], "--np: 'two' is invalid: must be an integer >= 1"),
        (["run", "S", "--out", "o", "--force", "--resume"], "not allowed with argument"),
        (
            ["sweep", "S", "--omega", "0.1", "--spring-constant", "1", "--out", "o", "--force", "--resume"],
            "not allowed with argument",
        ),
        (["analyze", "D", "--bootstrap", "-5"], "--bootstrap: -5 is invalid"),
    ],
)
def test_bad_arguments_are_refused_in_one_line(tmp_path, capsys, argv, fragment):
    path = scenes.write(tmp_path, scenes.CALIBRATION)
    argv = [str(path) if a == "S" else str(tmp_path / a) if a in ("o", "D") else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0], err
    assert not (tmp_path / "o").exists()


def test_sweep_ranks_default_to_the_scene(tmp_path, monkeypatch):
    from couette_dem.studies import sweep
    from couette_dem.studies.sweep_file import grid

    seen = []
    monkeypatch.setattr(sweep.EngineProfile, "resolve", lambda self, ranks: seen.append(ranks) or ("x", None))
    monkeypatch.setattr(
        sweep,
        "_run_replica",
        lambda *task: seen.append(task[2]) or {"folder": task[0], "status": "failed", "error": "x"},
    )
    base = shipped.with_overrides(scenes.CALIBRATION, numerics__ranks=2)
    sweep.run_sweep(grid(base, [0.05], [0.15]), tmp_path / "s", plot=False)
    assert seen == [2, None]  # the engine checked for 2 ranks; the replica runs on its scene's ranks
    seen.clear()
    sweep.run_sweep(grid(base, [0.05], [0.15]), tmp_path / "t", ranks=1, plot=False)
    assert seen == [1, 1]


def test_python_310_reads_scenes_with_tomli(tmp_path):
    """Without tomllib (Python 3.10) the package reads scenes with tomli, everywhere."""
    path = scenes.write(tmp_path, scenes.CALIBRATION)
    code = (
        "import sys; sys.modules['tomllib'] = None\n"  # import tomllib now fails as on 3.10
        "from couette_dem.scene import config, library as scenes\n"
        "from couette_dem.studies import sweep\n"
        f"s = config.load_scene({str(path)!r})\n"
        "assert config.tomllib.__name__ == 'tomli', config.tomllib\n"
        "assert scenes.data('tiny_bed')['cell']['fill_height'] == 0.004\n"
        "print(s.plate.mass)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "0.3"


def test_plate_masses_converge_where_the_line_search_used_to_stall():
    """Seed 1 of the fast stick-slip scene: the bead masses' Newton iteration used to creep at
    the dual's round-off floor and refuse a reachable moment of inertia."""
    from couette_dem.scene import config

    path = Path(__file__).parents[2] / "scripts" / "stickslip_fast.toml"
    data = config.parse_toml(path.read_text(), source=path.name)
    data["run"]["seed"] = 1
    plan = make_plan(config.scene_from_dict(data))
    m, layer = np.asarray(plan.bead_masses), plan.layer
    s = layer.radius2 + 0.4 * (layer.bead_diameter / 2) ** 2  # each bead's own 0.4 m a^2 included
    assert np.all(m > 0) and m.sum() == pytest.approx(plan.scene.plate.mass, rel=1e-12)
    assert np.abs(m @ layer.xy).max() < 1e-12  # centre of mass on the axis, kg m
    assert m @ s == pytest.approx(plan.inertia, rel=1e-10)


def test_plan_stores_its_numbers():
    """Every number of the plan is a field computed once by make_plan, none a property that
    computes it again; the deck's and the bed preparation's numbers are among them."""
    names = {f.name for f in dataclasses.fields(Plan)}
    for name in (
        "settle_chunk",
        "lay_chunk",
        "settle_speed",
        "preshear_chunk",
        "preshear_chunks",
        "particles_every",
        "contacts_every",
        "monitor_every",
        "progress_every",
        "spring_period",
        "grain_mass",
        "lay_speed",
        "landed_speed",
        "lay_drag",
        "preload_angle",
        "neighbor_skin",
        "plate_gap",
        "preshear_omega",
        "preshear_spring_constant",
    ):
        assert name in names and not isinstance(getattr(Plan, name, None), property), name
    scene, _ = scenes.scene(scenes.TINY_BED)
    plan = make_plan(scene)
    d, g = scene.grains.diameter, derived.GRAVITY
    assert plan.lay_speed == derived.lay_speed(scene) == pytest.approx(0.2 * math.sqrt(g * d))
    assert plan.landed_speed == plan_numbers.LANDED_SPEED_FRACTION * plan.lay_speed
    assert plan.lay_drag * plan.n_plate * plan.lay_speed == pytest.approx(scene.plate.mass * g)
    assert plan.preshear_chunks == time_steps.preshear_chunks(scene) == 0  # no pre-shear in the tiny bed
    assert plan.neighbor_skin == plan_numbers.NEIGHBOR_SKIN * d and plan.plate_gap == plan_numbers.PLATE_GAP * d
    assert (plan.preshear_omega, plan.preshear_spring_constant) == (0.2, 0.5)  # the drive's
    assert plan.spring_period == derived.spring_period(scene)
    given, _ = scenes.scene(
        scenes.TINY_BED,
        numerics__neighbor_skin=0.001,
        plate__gap=0.0003,
        prepare__omega=0.1,
        prepare__spring_constant=50.0,
        prepare__preshear_time=1.0,
    )
    other = make_plan(given)
    assert (other.neighbor_skin, other.plate_gap) == (0.001, 0.0003)
    assert (other.preshear_omega, other.preshear_spring_constant) == (0.1, 50.0)
    assert other.preshear_chunks == time_steps.preshear_chunks(given) == 2  # 1 s in chunks of 0.5 s


def test_still_base_is_in_the_plan_not_in_the_bed():
    deep = dict(cell__fill_height=0.012)
    plain = make_plan(scenes.scene(scenes.TINY_BED, **deep)[0])
    still = make_plan(scenes.scene(scenes.TINY_BED, **deep, cell__frozen_below=2.0)[0])
    assert plain.frozen_height == 0.0 and plain.n_frozen_grains == 0
    d = still.scene.grains.diameter
    assert still.frozen_height == pytest.approx(2.0 * d)
    # the smooth floor's bed at the settled packing, 2 of its 6 grain diameters
    assert still.n_frozen_grains == derived.n_frozen_grains(still.scene) == 2880
    assert still.n_grains == plain.n_grains == 8640
    summary, none = still.summary(), plain.summary()
    assert summary["n_moving_grains_expected"] == 8640 - 2880 and summary["frozen_height"] == still.frozen_height
    assert none["n_moving_grains_expected"] == none["n_grains"] and none["n_frozen_grains_expected"] == 0
    assert plans.SUMMARY_UNITS["frozen_height"] == "m"
    # a rough floor's grains are not counted: only the free grains above it
    rough = make_plan(scenes.scene(scenes.TINY_BED, **deep, cell__rough_bottom=True, cell__frozen_below=2.0)[0])
    assert 0 < rough.n_frozen_grains < still.n_frozen_grains
    low = make_plan(scenes.scene(scenes.TINY_BED, **deep, cell__rough_bottom=True, cell__frozen_below=1.0)[0])
    assert low.n_frozen_grains == 0
    # the base is frozen when measuring, from the same prepared bed
    assert bed_key(still) == bed_key(plain)
    # and the measuring run's predicted cost counts the moving atoms only
    rates = {1: 1.0e6}
    cost, full = resources.predict(still, rates), resources.predict(plain, rates)
    assert cost["bed"] == full["bed"]
    assert cost["measure"] == pytest.approx(full["measure"] * (still.n_atoms - 2880) / still.n_atoms)


@pytest.mark.parametrize("extra", [{}, {"grains__polydispersity": 0.1, "cell__rough_bottom": True}])
def test_lazy_pour_is_the_eager_pour(extra):
    """make_plan pours nothing; the grains, poured when first read, are those the plan used to
    pour up front (the same seed), and the plate waits above them at the height it had then."""
    scene, _ = scenes.scene(scenes.TINY_BED, **extra)
    plan = make_plan(scene)
    plan.summary()
    assert "grains" not in vars(plan)  # counts, heights and the summary need no pour
    c, g = scene.cell, scene.grains
    diameters = geometry.grain_diameters(derived.n_grains(scene), g.diameter, g.polydispersity, scene.run.seed)
    eager, top = geometry.random_pour_positions(
        c.inner_radius, c.outer_radius, len(diameters), diameters, scene.run.seed, derived.floor_height(scene)
    )
    assert np.array_equal(plan.grain_diameters, diameters)
    assert np.array_equal(plan.grains, eager) and plan.grains is plan.grains  # poured once, kept
    assert plan.plate_z == top + g.diameter + scene.plate.bead_diameter / 2
    assert plan.n_grains == len(eager) == derived.n_grains(scene)
    assert f"{plan.n_atoms} atoms" in data_file_text(plan)
