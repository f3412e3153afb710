"""The figure and tables of a sensitivity study: for the shipped study's own knobs
(``scripts/studies/skew_sensitivity.toml``, expanded as ``couette-dem sweep`` expands it) and
rows of made-up statistics, one panel per knob on a shared skewness axis with nothing drawn over
anything, and a Markdown table of a row per point and one of a row per knob. No engine."""

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from couette_dem.common import files, jsonio
from couette_dem.presentation.layout import overlaps
from couette_dem.presentation.sensitivity import answer_lines, knob_table, points_table
from couette_dem.studies import pooling, table
from couette_dem.studies.sensitivity import write_sensitivity
from couette_dem.studies.sweep_file import read_sweep_file

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "scripts" / "studies" / "skew_sensitivity.toml"
VERDICTS = ("reflected_lognormal", "lognormal", "gaussian", "undecided")


@pytest.fixture
def caught_figures(monkeypatch):
    """The matplotlib figures the code saves, kept to check their layout."""
    caught = []
    save = Figure.savefig

    def keep(fig, *args, **kwargs):
        caught.append(fig)
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return caught


def _study_folder(folder: Path) -> Path:
    """The shipped study's sweep folder as its sweep writes it, each point given a skewness."""
    spec = read_sweep_file(STUDY)
    rng = np.random.default_rng(11)
    rows = []
    for k, point in enumerate(spec.points):
        skew = float(rng.uniform(-0.8, 0.4))
        half = float(rng.uniform(0.05, 0.3))
        row = {"point": point.name, **point.values, **dict.fromkeys(pooling.STATISTICS_UNITS)}
        row.update(skewness=skew, skewness_low=skew - half, skewness_high=skew + 0.8 * half, status="done")
        row.update(preferred=VERDICTS[k % 4], skew_sign="negative" if skew + 0.8 * half < 0 else "undecided")
        row.update(core_seconds=1800.0 * (1 + k % 3), bed_core_seconds=900.0, n_slips=10 + k)
        rows.append(row)
    rows[-1].update(skewness=None, skewness_low=None, skewness_high=None, status="running", preferred=None)
    folder.mkdir()
    jsonio.write_json(folder / files.SWEEP_SPEC, spec.as_dict())
    table.write_table(rows, folder, spec)
    return folder


def test_one_panel_per_knob_on_one_axis_and_nothing_over_anything(tmp_path, caught_figures):
    folder = _study_folder(tmp_path / "sweep")
    write_sensitivity(folder)
    (fig,) = caught_figures
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 8 and all(ax.get_shared_y_axes().joined(panels[0], ax) for ax in panels)
    titles = [ax.get_title(loc="left").splitlines()[0] for ax in panels]
    assert titles[0] == "grains.youngs_modulus (3 points)" and titles[-1] == "wider (2 points, 1 not measured)"
    assert panels[0].get_xscale() == "log" and panels[2].get_xscale() == "linear"  # 3-30 MPa; friction 0.2-0.5
    assert [t.get_text() for t in panels[5].get_xticklabels()] == ["off\n-", "epsd2\n0.02", "epsd2\n0.1"]
    assert overlaps(fig) == []
    png = (folder / files.SENSITIVITY_PLOT).read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000


def test_the_tables_have_a_row_per_point_and_per_knob(tmp_path):
    folder = _study_folder(tmp_path / "sweep")
    write_sensitivity(folder)
    data = jsonio.read_json(folder / files.SENSITIVITY_JSON)
    points, knobs = points_table(data), knob_table(data)
    assert len(points) == 2 + len(read_sweep_file(STUDY).points) and len(knobs) == 2 + 8
    assert points[2].startswith("| base | base scene |")
    youngs = knobs[2].split(" | ")
    assert youngs[:3] == ["| grains.youngs_modulus", "3e6", "3e6 -> 3e7"] and youngs[4].endswith("per decade")
    assert knobs[-1].startswith("| wider (`cell.outer_radius`, `plate.mass`) | 0.05, 1 | - |")  # one of 2 measured


def test_the_answer_says_what_moves_the_skew_and_what_is_left(tmp_path):
    folder = _study_folder(tmp_path / "sweep")
    write_sensitivity(folder)
    data = jsonio.read_json(folder / files.SENSITIVITY_JSON)
    lines = answer_lines(data)
    a = data["answer"]
    assert lines[0].startswith("\n**The answer as it stands.** ")  # a paragraph of its own after the knob table
    assert "Every change is from the base's skewness, " in lines[0]
    if a["toward_positive"]:
        assert "Moves the skew toward positive (the paper's sign): " + a["toward_positive"][0] in lines[0]
    else:
        assert "No knob moves the skew toward positive" in lines[0]
    rows = [ln for ln in lines if ln.startswith("| ") and not ln.startswith("| knob")]
    assert [r.split(" | ")[0][2:] for r in rows] == [k["knob"] for k in data["knobs"]]
    assert f"on {len(data['rows'])} points" in lines[-1] and "1 of them without an estimate yet" in lines[-1]
    # a knob whose change from the base is resolved upward is named with that change
    up = {**data, "answer": {**a, "toward_positive": ["grains.friction"], "toward_negative": []}}
    friction = next(k for k in data["knobs"] if k["knob"] == "grains.friction")
    for c in [*friction["changes"], friction["overall"]]:
        c["toward"] = "not resolved"
    friction["changes"][1]["toward"] = "positive"
    c = friction["changes"][1]
    shown = f"0.5: {c['difference']:.3g} [{c['low']:.3g}, {c['high']:.3g}]"
    assert f"toward positive (the paper's sign): grains.friction ({shown})." in answer_lines(up)[0]
    for rho, p, said in ((0.6, 0.01, "rises with"), (-0.7, 0.001, "falls with"), (0.3, 0.3, "has no resolved")):
        link = {**data, "answer": {**a, "spread_link": {"points": 12, "spearman": rho, "p_value": p}}}
        assert f"Over the 12 points, the skewness {said}" in answer_lines(link)[0]
    assert answer_lines({"rows": [], "knobs": []}) == []  # a table written before it had an answer
