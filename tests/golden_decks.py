"""The engine input files of four scenes, rendered for the byte-for-byte deck test.

Every input set a scene's runs write (the bed's fill, its first pre-shear chunk, the
measuring run from a prepared bed, and its resume deck; for the calibration scene, which has
no grains, the measuring run and its resume deck), rendered with fixed stand-ins for what
only a run knows (the bed's folder, step and plate angle). ``python3 -m tests.golden_decks``
writes them under ``tests/data/decks``; ``tests/project/test_golden_decks.py`` renders them again and
compares byte for byte, so that moving code cannot change what the engine is given.
"""

from __future__ import annotations

from pathlib import Path

from couette_dem.common.files import BED_RESTART, PRESHEAR_TRACE
from couette_dem.engine import deck
from couette_dem.engine.state import Bed
from couette_dem.scene import config
from couette_dem.scene import library as scenes
from couette_dem.scene import plan as plans

ROOT = Path(__file__).resolve().parent.parent
STORED = Path(__file__).resolve().parent / "data" / "decks"

#: scene name -> its TOML (a path under the project, or a shipped scene's name)
SCENES = {
    "demo": "scripts/demo.toml",
    "stickslip": "scripts/stickslip.toml",
    "tiny_bed": "tiny_bed",
    "calibration": "calibration",
}

#: what only a run knows, fixed
BED = {
    "key": "0123456789abcdef0123",
    "folder": Path("/beds/0123456789abcdef0123"),
    "step": 123456,
    "plate_angle": 0.0123456789,
    "report": {},
}
RESTART = "restart/state.150000.restart"


def _scene(source: str) -> config.Scene:
    if source in scenes.NAMES:
        return config.scene_from_dict(scenes.data(source))
    return config.load_scene(ROOT / source)


def render_all() -> dict[str, str]:
    """Relative path -> text of every rendered input file of every scene."""
    out: dict[str, str] = {}
    for name, source in SCENES.items():
        plan = plans.make_plan(_scene(source))
        sets = {}
        bed = None
        if plan.has_grains:
            bed = Bed(**BED)
            sets["prepare"] = deck.render_prepare_inputs(plan, BED_RESTART).files
            sets["preshear"] = {
                "in.preshear.0": deck.build_preshear_deck(
                    plan,
                    "bed.0.restart",
                    start_step=BED["step"],
                    motor_angle=BED["plate_angle"],
                    chunk_steps=plan.preshear_chunk,
                    trace_file=PRESHEAR_TRACE,
                    bed_restart=BED_RESTART,
                )
            }
        sets["measure"] = deck.render_inputs(plan, bed).files
        sets["resume"] = deck.render_resume_inputs(plan, RESTART, bed).files
        for kind, files in sets.items():
            for file, text in files.items():
                out[f"{name}/{kind}/{file}"] = text
    return out


if __name__ == "__main__":
    for rel, text in render_all().items():
        path = STORED / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        print(path.relative_to(ROOT))
