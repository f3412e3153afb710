"""``couette-dem report``: the HTML page of a run or sweep folder, its figures' layout, and the
page as a headless browser sees it (images decoded, counted by the page's own script)."""

from __future__ import annotations

import base64
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from matplotlib.figure import Figure

from couette_dem.cli import main
from couette_dem.common import files
from couette_dem.presentation import html
from couette_dem.presentation.layout import overlaps
from couette_dem.scene import config, library
from tests import scenes

CHROMIUM = shutil.which("chromium")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install chromium)")


def _browser(page: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=10000", *extra]
    return subprocess.run([*cmd, page.resolve().as_uri()], capture_output=True, text=True, timeout=120)


def _images_in_browser(page: Path) -> tuple[int, int]:
    """(loaded, total) images of the page as chromium's DOM says after load."""
    dom = _browser(page, "--dump-dom").stdout
    body = re.search(r"<body[^>]*>", dom)
    assert body, dom[:500]
    loaded = re.search(r'data-images-loaded="(\d+)"', body.group(0))
    total = re.search(r'data-images-total="(\d+)"', body.group(0))
    return int(loaded.group(1)), int(total.group(1))


@pytest.fixture
def caught_figures(monkeypatch):
    """The matplotlib figures the code saves, kept to check their layout (no pyplot: nothing to close)."""
    caught = []
    save = Figure.savefig

    def keep(fig, *args, **kwargs):
        caught.append(fig)
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return caught


def _assert_tidy(figures: list) -> None:
    assert figures
    for fig in figures:
        assert fig is not None
        assert overlaps(fig) == [], fig._suptitle.get_text() if fig._suptitle else fig.axes[0].get_title()


def _run(tmp_path: Path, base: str, name: str, **overrides) -> Path:
    from couette_dem.runs.run import run_scene

    scene, text = scenes.scene(base, **overrides)
    out = tmp_path / name
    run_scene(scene, out, scene_text=text, force=True, progress=False)
    return out


# ------------------------------------------------------------------ the layout checker
def test_overlaps_finds_text_over_another_axes_and_legends_over_legends():
    fig = Figure(figsize=(4.0, 3.0))
    left, right = fig.subplots(1, 2)
    left.plot([0, 1], [0, 1], label="a line with a long legend entry")
    right.plot([0, 1], [1, 0], label="another long legend entry")
    right.set_ylabel("a y label far too big for the gap", fontsize=28)
    left.legend(loc="upper right")
    fig.legend(loc="upper right")
    faults = overlaps(fig)
    assert any("y label" in f and "overlaps the plot of axes 0" in f for f in faults), faults
    assert any(re.fullmatch(r"legend \d overlaps legend \d", f) for f in faults), faults


def test_overlaps_passes_a_tidy_figure_with_an_inset():
    fig = Figure(figsize=(8.0, 3.5))
    left, right = fig.subplots(1, 2)
    left.plot([0, 1], [0, 1], label="line")
    left.set_xlabel("x (m)")
    left.set_ylabel("y (m)")
    left.legend(loc="upper left")
    right.plot([0, 1], [1, 0])
    right.set_title("right")
    inset = right.inset_axes((0.55, 0.55, 0.4, 0.4))
    inset.plot([0, 1], [0, 1])
    fig.suptitle("tidy")
    fig.tight_layout()
    assert overlaps(fig) == []


def test_overlaps_finds_minor_tick_labels_over_each_other_and_log_x_at_avoids_them():
    """Over less than two decades of a log axis matplotlib labels minor ticks (2x10^-2, 3x10^-2, ...),
    and on a narrow axes they collide; labelled at the points' values they do not."""
    from couette_dem.presentation.plotting import log_x_at

    omega = [0.02, 0.05, 0.1, 0.2, 0.4, 0.8]
    fig = Figure(figsize=(4.0, 2.5), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(omega, omega)
    ax.set_xscale("log")
    faults = overlaps(fig)
    assert any(re.fullmatch(r"x minor tick label .* and x minor tick label .* overlap", f) for f in faults), faults
    log_x_at(ax, omega)
    assert overlaps(fig) == []


# ------------------------------------------------------------------ the page builder
def test_page_escapes_text_and_embeds_images(tmp_path):
    png = tmp_path / "one.png"
    fig = Figure(figsize=(2, 2))
    fig.add_subplot()
    fig.savefig(png)
    section = html.Section(
        "<b>bold?</b>",
        [html.Table([("a<b", "x & y")], caption='"quoted"'), html.Figure(png, "cap <i>"), html.Note("n>1")],
    )
    page = html.render_page("t <script>", "sub", [section], absent=["no <dump>"])
    assert "<script>alert" not in page and "t &lt;script&gt;" in page
    assert "&lt;b&gt;bold?&lt;/b&gt;" in page and "a&lt;b" in page and "x &amp; y" in page
    assert "no &lt;dump&gt;" in page and "Not in this report" in page
    assert base64.b64encode(png.read_bytes()).decode() in page
    assert "naturalWidth > 0" in page and "dataset.imagesLoaded" in page and "dataset.imagesTotal" in page
    assert "http://" not in page and "https://" not in page  # nothing fetched from the network


# ------------------------------------------------------------------ bad input
def test_report_of_a_missing_folder_exits_2_naming_it(capsys):
    assert main(["report", "/nonexistent"]) == 2
    err = capsys.readouterr().err
    assert "/nonexistent" in err
    assert not Path("/nonexistent").exists()


def test_report_of_a_folder_that_is_not_ours_writes_nothing(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("not a run")
    assert main(["report", str(tmp_path)]) == 2
    assert str(tmp_path) in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


# ------------------------------------------------------------------ real runs
@pytest.mark.engine
def test_report_of_a_grainless_run_says_what_is_absent(tmp_path, capsys, caught_figures):
    run = _run(tmp_path, "calibration", "cal")
    assert main(["report", str(run), "--bootstrap", "20"]) == 0
    page = (run / files.REPORT_HTML).read_text()
    assert "Not in this report" in page
    assert "no particle dump" in page and "no contact dump" in page
    assert "Torque statistics" in page and "Bed profile</h2>" not in page and "Contact forces</h2>" not in page
    for name in (files.REPORT_TRACE, files.REPORT_DISTRIBUTION):
        assert base64.b64encode((run / name).read_bytes()).decode() in page
    assert "drive.omega" in page and ">file<" in page and ">default<" in page  # the scene, with origins
    assert "LIGGGHTS" in page  # the engine's version, from the provenance
    _assert_tidy(caught_figures)
    if CHROMIUM:
        assert _images_in_browser(run / files.REPORT_HTML) == (2, 2)


@pytest.mark.engine
@needs_chromium
def test_report_of_a_grain_run_in_a_headless_browser(tmp_path, caught_figures):
    run = _run(
        tmp_path,
        "tiny_bed",
        "bed",
        run__measure_time=0.8,
        output__particles_every=0.1,
        output__contacts_every=0.2,
    )
    out = tmp_path / "pages" / "bed.html"
    assert main(["report", str(run), "--out", str(out), "--bootstrap", "20"]) == 0
    page = out.read_text()
    for title in ("Summary", "Torque statistics", "Bed profile", "Contact forces", "Scene"):
        assert f"{title}</h2>" in page
    for name in (files.REPORT_TRACE, files.REPORT_DISTRIBUTION, files.REPORT_PROFILE, files.REPORT_CONTACTS):
        assert (out.parent / name).is_file()
    assert "inertial number" in page and "mu_eff" in page
    from couette_dem.presentation import render3d

    if render3d.offscreen_problem() is None:  # the bed by velocity and the strong network of the real run
        assert "3D renders</h2>" in page and "could not be rendered" not in page
        for name in (files.REPORT_BED_3D, files.REPORT_NETWORK):
            assert base64.b64encode((out.parent / name).read_bytes()).decode() in page
    _assert_tidy([f for f in caught_figures if f is not None])
    loaded, total = _images_in_browser(out)
    assert loaded == total > 0
    shot = Path("/tmp/report_shot.png")
    shot.unlink(missing_ok=True)
    _browser(out, f"--screenshot={shot}", "--window-size=1200,3000")
    assert shot.is_file() and shot.stat().st_size > 10_000


@pytest.mark.engine
@needs_chromium
def test_the_demos_report_in_a_headless_browser(tmp_path, caught_figures):
    """The demo scene itself (scripts/demo.toml, from its shipped bed, 0.4 s instead of 2.5 s:
    the schedule is not part of the bed), through the demo script's own commands, opened in
    chromium: every image decoded, no figure's text over another's axes, a screenshot taken."""
    data, _ = config.read_scene_file(Path(__file__).resolve().parents[2] / "scripts" / "demo.toml")
    data["run"].update(spinup_time=0.1, measure_time=0.3)
    data["numerics"]["ranks"] = 1  # one rank: the suite may share the cores with other engines
    scene_file = tmp_path / "demo.toml"
    scene_file.write_text(config.dumps_toml(data))
    run = tmp_path / "demo_run"
    assert main(["run", str(scene_file), "--out", str(run), "--force", "--no-progress"]) == 0
    assert main(["analyze", str(run), "--plot", str(run / "torque_distribution.png"), "--bootstrap", "20"]) == 0
    assert main(["profile", str(run), "--plot", str(run / "profile.png")]) == 0
    assert main(["report", str(run), "--bootstrap", "20"]) == 0
    page = (run / files.REPORT_HTML).read_text()
    for title in ("Summary", "Torque statistics", "Bed profile", "Scene"):
        assert f"{title}</h2>" in page
    assert "no contact dump" in page  # the demo writes none: said, not silently missing
    _assert_tidy([f for f in caught_figures if f is not None])
    from couette_dem.presentation import render3d

    loaded, total = _images_in_browser(run / files.REPORT_HTML)
    # the trace, the distribution, the profile, and the 3D bed where off-screen rendering works
    assert loaded == total == (4 if render3d.offscreen_problem() is None else 3)
    shot = tmp_path / "demo_report.png"
    _browser(run / files.REPORT_HTML, f"--screenshot={shot}", "--window-size=1200,2400")
    assert shot.is_file() and shot.stat().st_size > 50_000


@pytest.mark.engine
def test_report_of_a_sweep_embeds_fig2(tmp_path, caught_figures):
    from couette_dem.studies import sweep, sweep_file

    base = library.with_overrides(library.data("calibration"), run__measure_time=0.8)
    out = tmp_path / "sweep"
    sweep.run_sweep(sweep_file.grid(base, [0.05, 0.1], [0.15]), out, bootstrap=20)
    for name in (files.STUDY_SUMMARY_JSON, files.STUDY_FIG2, files.STUDY_FIG1, files.STUDY_FRICTION):
        (out / name).unlink(missing_ok=True)  # the report makes them again
    caught_figures.clear()
    assert main(["report", str(out)]) == 0
    assert (out / files.STUDY_SUMMARY_JSON).is_file()
    page = (out / files.REPORT_HTML).read_text()
    assert base64.b64encode((out / files.STUDY_FIG2).read_bytes()).decode() in page
    assert "Fig. 2" in page and "omega0.05_spring_constant0.15" in page and "omega_c" in page
    assert "no Mohr-Coulomb fit" in page  # plate.mass is not swept
    _assert_tidy([f for f in caught_figures if f is not None])
    if CHROMIUM:
        loaded, total = _images_in_browser(out / files.REPORT_HTML)
        assert loaded == total > 0


def test_overlaps_finds_a_title_cut_off_at_the_edge():
    fig = Figure(figsize=(3.0, 2.5))
    ax = fig.add_subplot()
    ax.set_title("a title much too long to fit in a figure this narrow, cut off on both sides")
    faults = overlaps(fig)
    assert any("cut off" in f for f in faults), faults
