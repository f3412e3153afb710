"""The mkdocs hook of the site: before every build, the generated pages are written again.

Each generator (``gen_scene_reference.py``, ``gen_results.py``, ``gen_performance.py``, in this
folder) has a ``render()`` giving its page's Markdown and a ``PAGE`` naming it; this hook loads
them by path (mkdocs loads hooks by path, not as a package) and writes each page whose text
changed. Run on its own (``python3 docs/hooks.py``) it writes them without building the site;
each generator run on its own writes its page only.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

DOCS = Path(__file__).resolve().parent

#: the generators, by module name (``DOCS/NAME.py``)
GENERATORS = ("gen_scene_reference", "gen_results", "gen_performance")


def load(name: str) -> ModuleType:
    """The generator ``DOCS/NAME.py``, loaded by path."""
    spec = importlib.util.spec_from_file_location(name, DOCS / f"{name}.py")
    assert spec is not None and spec.loader is not None, name
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_page(text: str, path: Path) -> bool:
    """Write ``text`` to ``path`` if it differs from what is there; True if it was written."""
    if path.is_file() and path.read_text() == text:
        return False
    path.write_text(text)
    return True


def on_pre_build(config, **kwargs) -> None:
    """mkdocs hook: regenerate every page before the documentation files are collected."""
    for name in GENERATORS:
        module = load(name)
        write_page(module.render(), Path(config["docs_dir"]) / module.PAGE.name)


if __name__ == "__main__":
    for name in GENERATORS:
        module = load(name)
        print(f"{module.PAGE}: {'written' if write_page(module.render(), module.PAGE) else 'unchanged'}")
