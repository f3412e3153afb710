"""``couette-dem report``'s optional parts: the fiber bundle section (``--fbm SPEC``) and the 3D
renders of the bed and of the strong force network (pyvista off screen), on the small real run
folder of tests/data/contacts (its particle snapshot is the setup dump ``exact_atoms.dump``)."""

from __future__ import annotations

import base64
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from couette_dem.cli import main
from couette_dem.common import files
from couette_dem.presentation import render3d

DATA = Path(__file__).parents[1] / "data" / "contacts"


def _folder(tmp_path: Path, *, particles: bool = True, contacts: bool = True) -> Path:
    folder = tmp_path / "run"
    folder.mkdir()
    for name in ("trace.h5", "provenance.json", "scene.toml"):
        shutil.copy(DATA / name, folder / name)
    if contacts:
        for name in ("contacts.dump", "wall_contacts.dump"):
            shutil.copy(DATA / name, folder / name)
    if particles:
        shutil.copy(DATA / "exact_atoms.dump", folder / "particles.dump")
    return folder


def _section(page: str, title: str) -> str:
    found = re.search(rf"<h2>{re.escape(title)}</h2>(.*?)</section>", page, re.S)
    assert found, f"no section {title!r}"
    return found.group(1)


def _absent(page: str) -> list[str]:
    return re.findall(r'<p class="note absent">([^<]*)</p>', page)


def _colours(png: Path) -> int:
    from PIL import Image

    img = np.asarray(Image.open(png).convert("RGB"))
    return len(np.unique(img.reshape(-1, 3), axis=0))


# ------------------------------------------------------------------ --fbm
@pytest.mark.parametrize(
    ("spec", "says"),
    [("weibul:shape=2", "did you mean 'weibull'"), ("weibull:shape=-1", "a number > 0"), ("gumbel:lo=1", "one of")],
)
def test_a_bad_fbm_spec_is_refused_before_anything_is_written(tmp_path, capsys, spec, says):
    folder = _folder(tmp_path)
    before = sorted(p.name for p in folder.iterdir())
    assert main(["report", str(folder), "--fbm", "exponential", "--fbm", spec]) == 2
    err = capsys.readouterr().err
    assert f"--fbm = {spec!r} is invalid" in err and says in err
    assert "weibull:shape=1.5,scale=1" in err and "lognormal" in err  # what is allowed
    assert sorted(p.name for p in folder.iterdir()) == before


def test_fbm_section_shows_the_figure_beside_its_numbers(tmp_path, capsys):
    folder = _folder(tmp_path, particles=False, contacts=False)
    argv = ["report", str(folder), "--json", "--no-3d", "--bootstrap", "0"]
    argv += ["--fbm", "weibull:shape=1.5", "--fbm", "lognormal:sigma=1,scale=1", "--fbm-bundles", "800"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    page = Path(out["html"]).read_text()
    section = _section(page, "Fiber bundle model (Fig. 3)")
    png = folder / files.REPORT_FBM
    assert str(png) in out["figures"] and base64.b64encode(png.read_bytes()).decode() in section
    assert '<div class="columns figure-row">' in section  # the table beside the figure
    assert "M = 800 bundles" in section and "N = 100 fibers" in section
    fams = [s["thresholds"] for s in out["fbm"]]
    assert fams == ["weibull:shape=1.5,scale=1", "lognormal:sigma=1,scale=1"]
    from couette_dem.presentation.text import fmt

    for s in out["fbm"]:
        assert s["bundles"] == 800 and s["strength"]["n"] == 800
        for value in (s["lognormal"]["sigma"], s["gaussian"]["std"], s["load_tail"]["rate"]):
            assert f"<td>{fmt(value)}</td>" in section
        assert s["preferred"] in ("lognormal", "gaussian", "undecided")
        assert f"<td>{s['preferred']}</td>" in section
        assert s["evidence"]["decision_effective_sample_size"] == 800  # the bundles are independent
    for label in ("shape verdict", "likelihood ratio D", "independent samples (bundles)", "exponential rate"):
        assert f"<td>{label}" in section
    # the broad log-normal thresholds give a clearly skewed strength: the verdict is log-normal
    assert out["fbm"][1]["preferred"] == "lognormal"
    assert "no 3D renders: left out on request (--no-3d)" not in _absent(page)  # no snapshots to leave out


def test_fbm_figure_is_tidy_and_draws_both_fits_and_the_tail():
    from couette_dem.fbm import run_bundles, summarize
    from couette_dem.presentation.fbm_panel import fbm_figure
    from couette_dem.presentation.layout import overlaps

    res = run_bundles(100, 400, "exponential", "random", 1, keep_loads=400)
    fig = fbm_figure([(res, summarize(res))], title="one family")
    assert overlaps(fig) == []
    top, bottom = fig.axes
    assert [line.get_linestyle() for line in top.get_lines()] == ["-", "--"]  # log-normal, Gaussian
    assert bottom.get_yscale() == "log" and len(bottom.get_lines()) == 2  # the loads and their exponential


def test_sweep_page_gets_the_fbm_section(tmp_path):
    folder = tmp_path / "sweep"
    folder.mkdir()
    (folder / files.SWEEP_JSON).write_text(json.dumps({"mode": "grid", "axes": {}, "points": []}))
    (folder / files.STUDY_SUMMARY_JSON).write_text("{}")
    assert main(["report", str(folder), "--fbm", "exponential", "--fbm-bundles", "300"]) == 0
    page = (folder / files.REPORT_HTML).read_text()
    section = _section(page, "Fiber bundle model (Fig. 3)")
    assert base64.b64encode((folder / files.REPORT_FBM).read_bytes()).decode() in section
    assert "exponential:scale=1,loc=0" in section.replace("\u200b", "")


# ------------------------------------------------------------------ 3D renders
def test_mean_azimuthal_velocity_is_matched_by_atom_id(tmp_path):
    """Two snapshots of three atoms on the x axis at r = 0.03 m, their order swapped in the
    second: each atom's mean u_theta is the mean of its own two velocities."""
    from couette_dem.engine import dumps

    def snap(step, rows):
        head = "ITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n-0.04 0.04\n-0.04 0.04\n0 0.01\n"
        body = "\n".join(f"{i} 2 0.03 0 {z} 0 {v} 0 0.001" for i, z, v in rows)
        return f"ITEM: TIMESTEP\n{step}\n{head}ITEM: ATOMS id type x y z vx vy vz radius\n{body}\n"

    path = tmp_path / "particles.dump"
    path.write_text(
        snap(10, [(1, 0.001, 0.1), (2, 0.002, 0.2), (3, 0.003, 0.3)])
        + snap(20, [(3, 0.003, 0.5), (1, 0.001, 0.3), (2, 0.002, 0.0)])
    )
    columns, u, n, step = render3d.mean_azimuthal_velocity(dumps.iter_snapshots(path))
    assert n == 2 and step == 20
    assert np.allclose(columns["z"], [0.003, 0.001, 0.002])  # the last snapshot's atoms, in its order
    assert np.allclose(u, [0.4, 0.2, 0.1])


def test_renders_of_the_bed_and_the_strong_network(tmp_path):
    if render3d.offscreen_problem() is not None:
        pytest.skip(f"off-screen rendering does not work here: {render3d.offscreen_problem()}")
    folder = _folder(tmp_path)
    assert main(["report", str(folder), "--bootstrap", "0"]) == 0
    page = (folder / files.REPORT_HTML).read_text()
    section = _section(page, "3D renders")
    for name, least in ((files.REPORT_BED_3D, 200), (files.REPORT_NETWORK, 50)):
        png = folder / name
        from PIL import Image

        assert Image.open(png).size == render3d.WINDOW
        assert _colours(png) > least, name  # shaded spheres or tubes, a colour bar: not a blank picture
        assert base64.b64encode(png.read_bytes()).decode() in section
        assert png.stat().st_size < 400_000  # modest: the page stays small
    assert "445 grains" in section and "averaged over" not in section  # one snapshot: its own velocities
    assert "whose normal force exceeds the mean" in section
    from couette_dem.analysis.contacts import network
    from couette_dem.analysis.contacts.pairs import pair_contacts
    from couette_dem.engine import dumps

    last = pair_contacts(dumps.read_snapshots(folder / "contacts.dump")[-1])
    assert f"the {int(network.strong_mask(last).sum())} of {len(last)} contacts" in section
    assert "Contact forces</h2>" in page and not _absent(page)


def test_a_folder_without_snapshots_says_the_renders_are_absent(tmp_path):
    folder = _folder(tmp_path, particles=False, contacts=False)
    assert main(["report", str(folder), "--bootstrap", "0"]) == 0
    page = (folder / files.REPORT_HTML).read_text()
    absent = " ".join(_absent(page))
    assert "no particle dump" in absent and "output.particles_every" in absent and "3D render of the bed" in absent
    assert "no contact dump" in absent and "3D render of the strong force network" in absent
    assert "3D renders</h2>" not in page
    assert not (folder / files.REPORT_BED_3D).exists() and not (folder / files.REPORT_NETWORK).exists()


def test_rendering_that_cannot_work_is_an_absent_part(tmp_path, monkeypatch):
    monkeypatch.setattr(render3d, "offscreen_problem", lambda: "a test render failed (no EGL display)")
    folder = _folder(tmp_path)
    assert main(["report", str(folder), "--bootstrap", "0"]) == 0
    page = (folder / files.REPORT_HTML).read_text()
    (why,) = [a for a in _absent(page) if a.startswith("no 3D renders")]
    assert "no EGL display" in why and render3d.SYSTEM_PACKAGES in why
    assert "3D renders</h2>" not in page and "Bed profile</h2>" in page


def test_a_render_that_fails_leaves_a_warning_and_the_rest(tmp_path, monkeypatch):
    if render3d.offscreen_problem() is not None:
        pytest.skip(f"off-screen rendering does not work here: {render3d.offscreen_problem()}")

    def broken(*args, **kwargs):
        raise RuntimeError("the OpenGL context went away")

    monkeypatch.setattr(render3d, "render_bed", broken)
    folder = _folder(tmp_path)
    assert main(["report", str(folder), "--bootstrap", "0"]) == 0
    section = _section((folder / files.REPORT_HTML).read_text(), "3D renders")
    assert "the bed could not be rendered: the OpenGL context went away" in section
    assert base64.b64encode((folder / files.REPORT_NETWORK).read_bytes()).decode() in section
