"""Rolling resistance of the grains (``grains.rolling_friction``): the scene's checks, the deck's
lines, the bed key, and, with the real engine, a grain rolling on the floor.

A sphere rolling without slip on a flat floor loses nothing to smooth-sphere contacts: it
rolls on at its speed v0. Against a rolling torque capped at mu_r F_n R (every model of
:mod:`couette_dem.scene.rolling` at full mobilisation; on a wall R* = R), with F_n = m g and
the floor's friction keeping it from slipping, it decelerates at a = mu_r g / (1 + I / m R^2)
= (5/7) mu_r g and stops after v0^2 / (2 a).
"""

import math

import numpy as np
import pytest

from couette_dem.beds.store import bed_inputs, bed_key
from couette_dem.common.errors import ConfigError
from couette_dem.common.files import DATA_FILE
from couette_dem.engine import deck, dumps
from couette_dem.engine.data_file import data_file_text
from couette_dem.engine.runner import EngineProfile, launch
from couette_dem.engine.templates import render
from couette_dem.scene import config
from couette_dem.scene.plan import make_plan

from . import scenes

#: the rolling keys of each model the scene allows (mu_r, and eta_r for epsd)
MODELS = {
    "cdt": {"grains__rolling_friction": "cdt", "grains__rolling_friction_coefficient": 0.05},
    "epsd2": {"grains__rolling_friction": "epsd2", "grains__rolling_friction_coefficient": 0.05},
    "epsd": {
        "grains__rolling_friction": "epsd",
        "grains__rolling_friction_coefficient": 0.05,
        "grains__rolling_viscous_damping": 0.3,
    },
}


def _tiny(**overrides):
    return scenes.scene(scenes.TINY_BED, **overrides)[0]


# ------------------------------------------------------------------ the scene's checks
@pytest.mark.parametrize(
    "grains,key,value,allowed",
    [
        ({"rolling_friction": "epsd2"}, "grains.rolling_friction", "'epsd2'", "needs grains.rolling_friction_coeff"),
        ({"rolling_friction_coefficient": 0.1}, "grains.rolling_friction_coefficient", "0.1", "only with a rolling"),
        (
            {"rolling_friction": "epsd", "rolling_friction_coefficient": 0.1},
            "grains.rolling_friction",
            "'epsd'",
            "needs grains.rolling_viscous_damping",
        ),
        (
            {"rolling_friction": "cdt", "rolling_friction_coefficient": 0.1, "rolling_viscous_damping": 0.3},
            "grains.rolling_viscous_damping",
            "0.3",
            "only with grains.rolling_friction = 'epsd' (not 'cdt')",
        ),
        (
            {"rolling_friction": "epsd2", "rolling_friction_coefficient": 1.5},
            "grains.rolling_friction_coefficient",
            "1.5",
            "must lie in [0, 1]",
        ),
        (
            {"rolling_friction": "epsd2", "rolling_friction_coefficient": -0.01},
            "grains.rolling_friction_coefficient",
            "-0.01",
            "must lie in [0, 1]",
        ),
        (
            {"rolling_friction": "epsd3", "rolling_friction_coefficient": 0.1},
            "grains.rolling_friction",
            "'epsd3'",
            "must be one of 'off', 'cdt', 'epsd', 'epsd2'",
        ),
        (
            {"rolling_friction": "epsd", "rolling_friction_coefficient": 0.1, "rolling_viscous_damping": 2.0},
            "grains.rolling_viscous_damping",
            "2.0",
            "must lie in [0, 1]",
        ),
    ],
)
def test_rolling_keys_are_refused_alone_or_out_of_range(grains, key, value, allowed):
    with pytest.raises(ConfigError) as info:
        config.scene_from_dict({"grains": grains})
    text = str(info.value)
    assert key in text and value in text and allowed in text, text


# ------------------------------------------------------------------ the deck
@pytest.mark.parametrize("model", sorted(MODELS))
@pytest.mark.parametrize("walls", ["primitive", "mesh"])
def test_the_deck_names_the_model_and_its_coefficients(model, walls):
    plan = make_plan(_tiny(cell__walls=walls, **MODELS[model]))
    text = deck.build_prepare_deck(plan, "bed.restart")
    lines = text.splitlines()
    assert "pair_style      gran model hertz tangential history rolling_friction " + model in lines
    walls_lines = [line for line in lines if " wall/gran " in line]
    assert walls_lines and all(f"tangential history rolling_friction {model} " in line for line in walls_lines)
    assert (
        "fix             m5 all property/global coefficientRollingFriction peratomtypepair 4 " + " ".join(["0.05"] * 16)
        in lines
    )
    damper = [line for line in lines if "coefficientRollingViscousDamping" in line]
    assert damper == (
        [
            "fix             m6 all property/global coefficientRollingViscousDamping peratomtypepair 4 "
            + " ".join(["0.3"] * 16)
        ]
        if model == "epsd"
        else []
    )


def test_off_writes_no_rolling_word():
    text = deck.build_prepare_deck(make_plan(_tiny()), "bed.restart")
    assert "olling" not in text and "pair_style      gran model hertz tangential history\n" in text


# ------------------------------------------------------------------ the bed key
def test_rolling_resistance_is_in_the_bed_key_only_when_on():
    smooth = make_plan(_tiny())
    assert not any("rolling" in k for k in bed_inputs(smooth)["grains"])  # the keys of smooth beds kept
    keys = {bed_key(smooth)}
    for model, keys_of in MODELS.items():
        rough = bed_inputs(make_plan(_tiny(**keys_of)))["grains"]
        assert rough["rolling_friction"] == model and rough["rolling_friction_coefficient"] == 0.05
        keys.add(bed_key(make_plan(_tiny(**keys_of))))
    keys.add(bed_key(make_plan(_tiny(**{**MODELS["epsd2"], "grains__rolling_friction_coefficient": 0.1}))))
    keys.add(bed_key(make_plan(_tiny(**{**MODELS["epsd"], "grains__rolling_viscous_damping": 0.5}))))
    assert len(keys) == 6


# ------------------------------------------------------------------ the engine: a grain rolling on the floor
#: rolling grains, their speed (m/s), the time they rest on the floor first and roll (s), and their
#: rolling friction
N_ROLLERS, V0, SETTLE_TIME, ROLL_TIME, MU_R = 8, 0.02, 0.02, 0.1, 0.05


def _roll(folder, plan):
    """The deck's own initialisation, contact physics and walls; then ``N_ROLLERS`` grains set on
    the floor (z = R) round the channel's middle, every other grain deleted; once they rest on
    it (``SETTLE_TIME``), each is set rolling without slip along its tangent at ``V0`` and
    integrated for ``ROLL_TIME``. Returns the distance each grain rolled (m) and the last
    snapshot."""
    folder.mkdir()
    (folder / DATA_FILE).write_text(data_file_text(plan))
    v = deck.common_values(plan)
    c, radius = plan.scene.cell, plan.scene.grains.diameter / 2
    r_mid, first = (c.inner_radius + c.outer_radius) / 2, plan.n_plate + plan.n_floor + 1
    place, spin = [], []
    for k in range(N_ROLLERS):
        th = 2 * math.pi * k / N_ROLLERS
        place.append(
            f"set             atom {first + k} x {r_mid * math.cos(th)!r} y {r_mid * math.sin(th)!r} z {radius!r} "
            "vx 0.0 vy 0.0 vz 0.0 omegax 0.0 omegay 0.0 omegaz 0.0"
        )
        vx, vy = -V0 * math.sin(th), V0 * math.cos(th)
        # no slip at the contact point -R z: omega x (-R z) = -v
        spin.append(
            f"set             atom {first + k} vx {vx!r} vy {vy!r} omegax {-vy / radius!r} omegay {vx / radius!r}"
        )
    steps = round(ROLL_TIME / plan.timestep)
    lines = [
        *place,
        f"group           rollers id {first}:{first + N_ROLLERS - 1}",
        # the plate's beads stay where they are, above the pour, never integrated (the engine wants
        # atoms of type 1)
        "group           others subtract grains rollers",
        "delete_atoms    group others compress no",
        render("integrate", v),
        f"run             {round(SETTLE_TIME / plan.timestep)}",
        *spin,
        render("reset_clock", v),
        f"dump            roll rollers custom {steps} roll.txt id x y z vx vy vz omegax omegay omegaz",
        f"run             {steps}",
    ]
    text = "\n".join([render("init_data", v), render("physics", v), render("walls_primitive", v), *lines]) + "\n"
    (folder / "in.roll").write_text(text)
    launch(EngineProfile(), "in.roll", folder, progress=False, timeout=120)
    start, end = dumps.read_snapshots(folder / "roll.txt")
    assert len(start) == len(end) == N_ROLLERS
    moved = np.hypot(end["x"] - start["x"], end["y"] - start["y"])
    return moved, end


@pytest.mark.engine
def test_a_rolling_grain_stops_where_the_rolling_torque_says(tmp_path):
    """Off, the grains roll on at V0 (in 0.1 s: 2 mm); with each model and mu_r = 0.05 they stop
    after V0^2 / (2 (5/7) mu_r g) = 0.571 mm (epsd without its damper); epsd's damper, which
    the cap does not limit, brakes the grain further while its rolling spring winds up, so it
    stops sooner. Measured: off 1.99983 mm, cdt 0.57089, epsd2 0.57087, epsd with eta_r = 0.3
    0.5253 mm, without it 0.5680 mm; every grain alike to 5e-5 (the grains are placed: no seed
    enters)."""
    free, _ = _roll(tmp_path / "off", make_plan(_tiny(cell__fill_height=0.002)))
    assert free == pytest.approx(V0 * ROLL_TIME, rel=0.01)
    stop = V0**2 / (2 * 5 / 7 * MU_R * 9.81)
    undamped = {**MODELS["epsd"], "grains__rolling_viscous_damping": 0.0}
    for model, keys in (("cdt", MODELS["cdt"]), ("epsd2", MODELS["epsd2"]), ("epsd", undamped)):
        moved, end = _roll(tmp_path / model, make_plan(_tiny(cell__fill_height=0.002, **keys)))
        assert moved == pytest.approx(stop, rel=0.02), model
        if model != "epsd":  # (undamped, its soft rolling spring rocks the stopped grain at ~0.07 V0)
            assert np.all(np.hypot(end["vx"], end["vy"]) < 0.01 * V0), model  # at rest
    damped, _ = _roll(tmp_path / "epsd_damped", make_plan(_tiny(cell__fill_height=0.002, **MODELS["epsd"])))
    assert np.all((damped > 0.8 * stop) & (damped < 0.98 * stop))
