"""The Results page is generated from the published studies: a one-at-a-time study published as
``skew_sensitivity`` gets the section "Which physics sets the sign of the skew" (its knobs'
table, its figure, every point, with the machine and date it was published with); without that
folder the page has no such section. From a sweep folder written by hand; no engine runs."""

import importlib.util
import json
import shutil
from pathlib import Path

import numpy as np

from couette_dem.common import files
from couette_dem.studies import bed_effect
from couette_dem.studies.figures import study_report
from couette_dem.studies.time_since_start import skew_by_window
from tests.studies.test_sensitivity import ROWS, write_sweep
from tests.studies.test_time_since_start import beds as synthetic_beds

ROOT = Path(__file__).resolve().parents[2]
HEADING = "## Which physics sets the sign of the skew"
PUBLISHED = {"sweep_file": "scripts/studies/skew_sensitivity.toml", "date": "2026-01-02T03:04:05+00:00"}


def _generator():
    spec = importlib.util.spec_from_file_location("gen_results", ROOT / "docs" / "gen_results.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _publish(data: Path, name: str, with_table: bool = True) -> Path:
    """A study folder under ``data/studies`` as publish_study leaves it: its tables, study.json,
    figures and stamp (``with_table=False``: as published before there was a sensitivity table)."""
    folder = write_sweep(data / "studies" / name)
    shutil.copyfile(ROOT / "scripts" / "stickslip_fast.toml", folder / files.SWEEP_SCENE)
    study_report(folder)
    if not with_table:
        (folder / files.SENSITIVITY_JSON).unlink()
    (folder / files.PUBLISHED_JSON).write_text(json.dumps({**PUBLISHED, "machine": "Test CPU 9000, 2 cores"}))
    return folder


def test_the_sensitivity_section_from_a_published_study(tmp_path):
    _publish(tmp_path, "skew_sensitivity")
    page = _generator().render(tmp_path)
    section = page[page.index(HEADING) :]
    assert page.count(HEADING) == 1 and "## Study `skew_sensitivity`" not in page
    assert "published 2026-01-02T03:04:05+00:00 from a run on Test CPU 9000, 2 cores" in section
    assert "`scripts/studies/skew_sensitivity.toml`" in section
    figure = "(data/studies/skew_sensitivity/sensitivity.png)"
    assert f"![skew_sensitivity: skewness of abs(f_r) against each knob]{figure}" in section
    knobs = [line for line in section.splitlines() if line.startswith("| grains.friction | 0.3 |")]
    assert knobs == [
        "| grains.friction | 0.3 | 0.2 -> 0.5 | 0.6 [0.459, 0.741] | 2 [1.53, 2.47] | toward positive "
        "| 0.2: -0.2 [-0.341, -0.0586]; 0.5: 0.4 [0.259, 0.541] |"
    ]
    rows = [line for line in section.splitlines() if line.startswith(("| base |", "| grains.friction | `"))]
    assert len(rows) == 3 and rows[0].startswith("| base | base scene | -0.6 [-0.7, -0.5] | reflected_lognormal |")
    assert "| undecided | undecided (0.2) |" in rows[2] and "| 2.5 (4) |" in rows[2]
    assert f"8 of {len(ROWS)} points decided" in section and "\nCost: " in section


def test_no_section_without_the_study_and_a_plain_one_without_its_table(tmp_path):
    gen = _generator()
    assert HEADING not in gen.render(tmp_path)
    other = _publish(tmp_path, "another_name")
    page = gen.render(tmp_path)
    assert HEADING not in page and "## Study `another_name`" in page and "sensitivity.png" in page
    shutil.rmtree(other)
    _publish(tmp_path, "skew_sensitivity", with_table=False)
    page = gen.render(tmp_path)
    assert HEADING in page and "No `sensitivity.json` was published with `skew_sensitivity`" in page
    assert "| friction0.2 |" in page


def test_the_bed_effect_sits_inside_the_sensitivity_section_against_its_base(tmp_path):
    _publish(tmp_path, "skew_sensitivity")
    beds = tmp_path / "studies" / "bed_effect"
    beds.mkdir(parents=True)
    # the base's skewness is -0.6 [-0.7, -0.5] (ROWS); three more beds far outside its interval
    points = [
        {
            "point": f"seed_offset{i}",
            "prepare.seed_offset": i,
            "skewness": s,
            "skewness_low": s - 0.1,
            "skewness_high": s + 0.1,
            "replicas": 4,
            "n_slips": 10,
        }
        for i, s in ((1, 0.2), (2, -1.4), (3, -0.1))
    ]
    (beds / "sweep.json").write_text(json.dumps({"units": {}, "mode": "grid", "points": points}))
    assert _generator().render(tmp_path).count("Does the bed move the skew?") == 0  # not yet judged
    assert bed_effect.publish(beds, tmp_path / "studies" / "skew_sensitivity") == ["bed_effect.json", "bed_effect.png"]
    assert (beds / "bed_effect.png").stat().st_size > 10_000
    page = _generator().render(tmp_path)
    assert "## Study `bed_effect`" not in page
    section = page[page.index("### Does the bed move the skew?") :]
    assert page.index(HEADING) < page.index("### Does the bed move the skew?")
    assert "| base | 0 | -0.6 [-0.7, -0.5] |" in section and "| seed_offset2 | 2 | -1.4 [-1.5, -1.3] |" in section
    assert "Over the 4 beds, Cochran's Q" in section and "(random-effects mean, 95 %): undecided in sign." in section
    assert "![each bed's skewness of abs(f_r)](data/studies/bed_effect/bed_effect.png)" in section
    # the sensitivity rows carry no bed keys: every change is widened as on a bed of its own
    friction = next(line for line in section.splitlines() if line.startswith("| grains.friction | 0.5 |"))
    assert "unknown (as its own)" in friction and friction.endswith("(not resolved) |")
    assert "Each knob's change from the base at the upper bounds, over its values: grains.friction [" in section

    # the skewness by the time since a run started, from the bench's JSON beside the studies

    def kicked(rng, t, branch):  # branches skewed left for 1.6 s after their start, normal after
        return np.where(branch & (t < 1.6), -rng.gamma(2.0, size=t.size), rng.standard_normal(t.size))

    win = skew_by_window(synthetic_beds(np.random.default_rng(1), 12, kicked), 0.8, bootstrap=200)
    (tmp_path / "bench").mkdir()
    (tmp_path / "bench" / "skew_windows.json").write_text(
        json.dumps({"points": ["bed_effect/seed_offset1"], "runs": 48, "date": "2026-01-02", "command": "cmd", **win})
    )
    section = _generator().render(tmp_path).split("### Does the bed move the skew?")[1]
    assert "**Is the left skew the kick's?**" in section and "| 0-0.8 | -" in section
    assert "The skewness drifts in the branches: a point's skip must outlast that transient." in section
    assert "made by `cmd`; `docs/data/bench/skew_windows.json`" in section
