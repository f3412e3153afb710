"""Bad input, generated: scene files and sweep files made from the shipped ones by one change
each (:mod:`couette_dem.bench.bad_scenes`, :mod:`couette_dem.bench.bad_sweeps`) are accepted, or
refused in one clear line naming the key, before any pour, bed or engine; never a traceback. The
cases hypothesis found are kept below as examples of their own. ``scripts/bad_input_bench.py``
runs many more of them."""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings

from couette_dem.bench import bad_scenes, bad_sweeps
from couette_dem.bench.bad_input import judge
from couette_dem.bench.bad_scenes import Case
from couette_dem.studies.scene_plan import check_report
from couette_dem.studies.sweep_file import read_sweep_file

CHECKS = {"scene": check_report, "sweep": read_sweep_file}

#: a few hundred examples in all, the same each run (derandomised), no deadline (the
#: pytest-timeout of each test stops a hang instead)
settings.register_profile(
    "bad-input",
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
)
PROFILE = settings.get_profile("bad-input")


def _files(folder: Path) -> set:
    return {p.relative_to(folder) for p in folder.rglob("*")} if folder.is_dir() else set()


def _stores() -> list[Path]:
    """The bed store and the cache of this session (tests/conftest.py), which a check must not write."""
    return [Path(os.environ[k]) for k in ("COUETTE_DEM_BEDS", "COUETTE_DEM_CACHE") if k in os.environ]


def _judged(case: Case):
    stores = {p: _files(p) for p in _stores()}
    with tempfile.TemporaryDirectory(prefix="bad_input_") as tmp:
        folder = Path(tmp)
        outcome = judge(case, folder, CHECKS)
        written = _files(folder) - {Path(name) for name in case.files}
    assert outcome.verdict != "traceback", f"{case.mutation}\n{outcome.message}"
    assert not written, f"{case.mutation}: the check wrote {sorted(map(str, written))}"
    assert {p: _files(p) for p in stores} == stores, f"{case.mutation}: the check wrote to the bed store or cache"
    return outcome


@pytest.mark.timeout(600)
@settings(PROFILE, max_examples=220)
@given(bad_scenes.scene_cases())
def test_a_scene_changed_once_is_accepted_or_refused_in_one_line_naming_the_key(case):
    _judged(case)


@pytest.mark.timeout(600)
@settings(PROFILE, max_examples=45)  # each expands and plans a sweep; the benchmark tries thousands
@given(bad_sweeps.sweep_cases())
def test_a_sweep_file_changed_once_is_accepted_or_refused_in_one_line_naming_the_key(case):
    _judged(case)


def _scene(name: str, **changes) -> bytes:
    data = {s: dict(v) for s, v in bad_scenes.SCENES[name].items()}
    for dotted, value in changes.items():
        section, key = dotted.split("__")
        data.setdefault(section, {})[key] = value
    return tomli_w.dumps(data).encode()


def _sweep(name: str = "fig2", scene: bytes | None = None, extra: dict | None = None, **changes) -> dict:
    sweep = {k: (dict(v) if isinstance(v, dict) else v) for k, v in bad_sweeps.SWEEPS[name].items()}
    sweep["base"] = "input_base.toml"
    sweep.update(changes)
    files = {"input.toml": tomli_w.dumps(sweep).encode(), "input_base.toml": scene or _scene("stickslip_fast")}
    return {**files, **(extra or {})}


#: (what, case, the field a refusal names, words of its message): each was a traceback, a hang
#: or a vague message before it was fixed
FOUND = [
    ("scene not UTF-8", Case("scene", {"s.toml": b"[cell]\n\x84 = 1\n"}, ""), "scene", "UTF-8"),
    ("[numerics] a time", Case("scene", {"s.toml": b"numerics = 12:46:57\n"}, ""), "numerics", "[section]"),
    ("[numerics] a boolean", Case("scene", {"s.toml": b"numerics = true\n"}, ""), "numerics", "[section]"),
    ("preset a table", Case("scene", {"s.toml": b"[numerics.preset]\na = 1\n"}, ""), "numerics.preset", "type str"),
    ("5000 digits", Case("scene", {"s.toml": b"[run]\nseed = " + b"7" * 5000 + b"\n"}, ""), "scene", "valid TOML"),
    (
        "an int beyond a float",
        Case("scene", {"s.toml": _scene("tiny_bed", cell__fill_height=10**400)}, ""),
        "cell.fill_height",
        "beyond a float's range",
    ),
    (
        "a 0.3 m channel (23 s to build a layer the spring refused anyway)",
        Case("scene", {"s.toml": _scene("stickslip_deep_frozen", cell__outer_radius=0.3)}, ""),
        "drive.spring_constant",
        "more than pi/2",
    ),
    (
        "a 1 m channel (266 s for the same)",
        Case("scene", {"s.toml": _scene("stickslip_deep_frozen", cell__outer_radius=1)}, ""),
        "cell.outer_radius",
        "beyond the 100,000",
    ),
    (
        "a 100 m channel",
        Case("scene", {"s.toml": _scene("demo", cell__outer_radius=100.0)}, ""),
        "cell.outer_radius",
        "beyond the 100,000",
    ),
    (
        "a bed a metre deep",
        Case("scene", {"s.toml": _scene("tiny_bed", cell__fill_height=1e3)}, ""),
        "cell.fill_height",
        "beyond the 10,000,000",
    ),
    (
        "a measure of 1e30 s",
        Case("scene", {"s.toml": _scene("tiny_bed", run__measure_time=1e30)}, ""),
        "run.measure_time",
        "2^31 - 1",
    ),
    (
        "a chunk of 1e308 s",
        Case("scene", {"s.toml": _scene("tiny_bed", prepare__chunk_time=1e308)}, ""),
        "prepare.chunk_time",
        "2^31 - 1",
    ),
    ("sweep not UTF-8", Case("sweep", {"w.toml": b'base = "\xc0"\n'}, ""), "sweep file", "UTF-8"),
    ("base the sweep itself", Case("sweep", _sweep(base="input.toml"), ""), "base", "not a sweep"),
    (
        "a chain of bases",
        Case(
            "sweep",
            _sweep(extra={"chain.toml": b'base = "input.toml"\n[sweep]\n"run.seed" = [1]\n'}, base="chain.toml"),
            "",
        ),
        "base",
        "not a sweep",
    ),
    (
        "a misspelt axis that [beds] names (refused as beds.distinct_by)",
        Case("sweep", _sweep(sweep={"drive.spring_constant ": [0.5, 1.0], "drive.omega": [0.1]}), ""),
        "'drive.spring_constant '",
        "a key of [drive]",
    ),
    ("base with a NUL", Case("sweep", _sweep(base="b\x00.toml"), ""), "base", "existing scene file"),
    ("base too long a name", Case("sweep", _sweep(base="x" * 5000), ""), "base", "existing scene file"),
    (
        "[set] into a base section that is no table",
        Case("sweep", _sweep(scene=b"run = 5\n"), ""),
        "base [run]",
        "a table of keys",
    ),
    ("seeds of lists", Case("sweep", _sweep("mohr_coulomb", sweep={"run.seed": [[1], [2]]}), ""), "run.seed", "int"),
    (
        "beds apart by lists",
        Case("sweep", _sweep(sweep={"drive.spring_constant": [[0.5], [1.0]], "drive.omega": [0.1]}), ""),
        "drive.spring_constant",
        "type float",
    ),
    (
        "a grid of 1e9 runs",
        Case(
            "sweep",
            _sweep("mohr_coulomb", sweep={k: list(range(1, 1001)) for k in ("drive.omega", "plate.mass", "run.seed")}),
            "",
        ),
        "[sweep]",
        "at most 10,000 runs",
    ),
]


@pytest.mark.parametrize(("case", "field", "words"), [c[1:] for c in FOUND], ids=[c[0] for c in FOUND])
def test_what_hypothesis_found_is_refused_in_one_line_naming_the_key(case, field, words):
    outcome = _judged(case)
    assert outcome.verdict == "refused", case.mutation
    assert field in outcome.message and words in outcome.message, outcome.message


def _cli(*argv, cwd):
    env = {**os.environ, "PYTHONPATH": str(bad_scenes.ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "couette_dem", *argv], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )


def test_couette_dem_check_refuses_a_bad_scene_in_one_line_and_exit_code_2(tmp_path):
    (tmp_path / "scene.toml").write_bytes(b"[cell]\n\x84 = 1\n")
    done = _cli("check", "scene.toml", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr and "UTF-8" in lines[0], done.stderr
    assert done.stdout == "" and sorted(p.name for p in tmp_path.iterdir()) == ["scene.toml"]


def test_couette_dem_sweep_refuses_a_circular_base_before_making_its_folder(tmp_path):
    for name, content in _sweep(base="input.toml").items():
        (tmp_path / name).write_bytes(content)
    done = _cli("sweep", "input.toml", "--out", "out", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr and "not a sweep file" in lines[0], done.stderr
    assert not (tmp_path / "out").exists()
