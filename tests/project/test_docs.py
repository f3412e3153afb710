"""The README stays a newcomer's page and the docs site stays whole: the README is short and keeps
the two quick-start commands (the second is the CI's), every relative link of the README and of
the docs pages points at a file that exists (and at a heading that exists, for a page), the site
builds with ``mkdocs build --strict``, and the generated scene reference lists every scene key."""

import importlib.util
import re
import shutil
import subprocess
import sys
import unicodedata
from pathlib import Path

import pytest

from couette_dem.scene import config

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
MAX_README_LINES = 200
CI_TEST_COMMAND = "python3 -m pytest -q -n auto --dist loadfile tests"


def _quick_start():
    text = README.read_text()
    start = text.index("## Quick start")
    end = text.find("\n## ", start + 1)
    return text[start : end if end > 0 else len(text)]


def test_readme_is_short():
    n = len(README.read_text().splitlines())
    assert n < MAX_README_LINES, f"README.md has {n} lines; move detail into docs/ (at most {MAX_README_LINES - 1})"


def test_readme_quick_start_keeps_its_two_commands():
    commands = [line.strip() for line in _quick_start().splitlines() if line.startswith("    ")]
    assert commands[:2] == ["bash scripts/demo.sh", CI_TEST_COMMAND], commands


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert CI_TEST_COMMAND in [line.strip() for line in ci]


def _pages():
    return [README, *sorted(DOCS.glob("*.md"))]


def _prose(text):
    """The text without fenced blocks, indented code blocks and code spans (no links there)."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)
    text = re.sub(r"^(?: {4}|\t).*$", "", text, flags=re.M)
    return re.sub(r"`[^`\n]*`", "", text)


def _links(text):
    return re.findall(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)", _prose(text))


def _slug(heading):
    """The anchor Python-Markdown's toc gives a heading (its default slugify)."""
    value = unicodedata.normalize("NFKD", heading.replace("`", "")).encode("ascii", "ignore").decode()
    value = re.sub(r"[^\w\s-]", "", value).strip().lower()
    return re.sub(r"[-\s]+", "-", value)


def _anchors(path):
    headings = re.findall(
        r"^#{1,6}\s+(.+?)\s*#*\s*$", re.sub(r"^```.*?^```", "", path.read_text(), flags=re.M | re.S), re.M
    )
    return {_slug(h) for h in headings}


@pytest.mark.parametrize("page", _pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_point_at_existing_files(page):
    broken = []
    for target in _links(page.read_text()):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I) or target.startswith("#"):
            continue  # a URL, or an anchor of the page itself (mkdocs --strict checks those)
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve()
        if not file.exists():
            broken.append(f"{target}: no file {file.relative_to(ROOT) if file.is_relative_to(ROOT) else file}")
        elif anchor and file.suffix == ".md" and anchor not in _anchors(file):
            broken.append(f"{target}: no heading with anchor #{anchor} in {file.relative_to(ROOT)}")
    assert not broken, f"{page.relative_to(ROOT)}: " + "; ".join(broken)


def _generator():
    spec = importlib.util.spec_from_file_location("gen_scene_reference", DOCS / "gen_scene_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _reference_rows(text):
    """{(section, key): row cells} from the reference page's tables."""
    rows, section = {}, None
    for line in text.splitlines():
        if m := re.match(r"^## \[(\w+)\]$", line):
            section = m.group(1)
        elif section and (m := re.match(r"^\| `(\w+)` \|", line)):
            rows[section, m.group(1)] = line
    return rows


def test_generated_scene_reference_lists_every_key():
    gen = _generator()
    rows = _reference_rows(gen.render())
    docs = list(config.field_docs())
    assert set(rows) == {(sec, key) for sec, key, *_ in docs}
    for sec, key, default, unit, doc, source in docs:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", rows[sec, key].strip().strip("|"))]
        assert cells[1:] == [gen.shown(default), unit, gen.cell(doc), gen.cell(source)], (sec, key)


def test_scene_reference_page_is_current():
    page = DOCS / "scene_reference.md"
    assert page.is_file() and page.read_text() == _generator().render(), (
        "docs/scene_reference.md differs from the scene's fields: run `python3 docs/gen_scene_reference.py`"
        " (mkdocs build does it too)"
    )


def test_mkdocs_build_strict(tmp_path):
    if importlib.util.find_spec("mkdocs") is None:
        pytest.skip("mkdocs is not installed (pip install -e '.[test]' installs it): the docs site is not built")
    # build a copy, so that the build's generated page never rewrites the working tree
    shutil.copy(ROOT / "mkdocs.yml", tmp_path / "mkdocs.yml")
    shutil.copytree(DOCS, tmp_path / "docs")
    site = tmp_path / "site"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "mkdocs",
            "build",
            "--strict",
            "-q",
            "-f",
            str(tmp_path / "mkdocs.yml"),
            "-d",
            str(site),
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-4000:]
    reference = (site / "scene_reference" / "index.html").read_text()
    missing = [f"{sec}.{key}" for sec, key, *_ in config.field_docs() if f"<code>{key}</code>" not in reference]
    assert not missing, f"the built scene reference lacks {missing}"
