"""The deck's templates and the input files of one engine invocation.

Each template ``liggghts_inputs/<name>.in`` is filled by strict substitution (:func:`render`): a
placeholder ``@{name}`` without a value is an error (:class:`DeckTemplateError`), never silently
left in the deck. ``@`` is the delimiter because LIGGGHTS itself expands ``$name`` and
``${name}``. Numbers are written by :func:`fmt_number`. An :class:`InputSet` holds the rendered
files in memory until a run folder is written.
"""

from __future__ import annotations

import string
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from couette_dem.common.files import DECK_FILE


class DeckTemplateError(KeyError):
    """A template placeholder has no value (a bug in the deck writer, never a user error)."""


class _AtTemplate(string.Template):
    delimiter = "@"


#: The templates of the source tree this package was imported from, if it is one: an editable
#: install maps ``couette_dem.liggghts_inputs`` to the tree it was installed from, which need not
#: be the tree whose modules are imported (another checkout on PYTHONPATH).
_SOURCE_TEMPLATES = Path(__file__).resolve().parents[2] / "liggghts_inputs"


def template_text(name: str) -> str:
    """Text of the template ``liggghts_inputs/<name>.in``: the source tree's, else the package's."""
    source = _SOURCE_TEMPLATES / f"{name}.in"
    if source.is_file():
        return source.read_text()
    return resources.files("couette_dem.liggghts_inputs").joinpath(f"{name}.in").read_text()


def render(name: str, values: dict) -> str:
    """Fill template ``name`` strictly: every ``@{key}`` must be in ``values``."""
    try:
        return _AtTemplate(template_text(name)).substitute(values)
    except KeyError as err:
        raise DeckTemplateError(f"template {name}.in needs a value for @{{{err.args[0]}}}") from None


@dataclass
class InputSet:
    """The engine's input files of one invocation, in memory.

    Attributes
    ----------
    files : dict of str -> str
        File name (relative to the run folder) -> text.
    deck : str
        Name of the deck among ``files``: the file the engine is started on.
    """

    files: dict = field(default_factory=dict)
    deck: str = DECK_FILE

    def __getitem__(self, name: str) -> str:
        return self.files[name]

    def write(self, folder: str | Path) -> list[Path]:
        """Write every file into ``folder`` (which must exist); returns the paths written."""
        folder = Path(folder)
        paths = []
        for name, text in self.files.items():
            path = folder / name
            path.write_text(text)
            paths.append(path)
        return paths


def fmt_number(x: float) -> str:
    """``x`` as the deck writes it: the shortest text that reads back to the same float."""
    return repr(float(x))
