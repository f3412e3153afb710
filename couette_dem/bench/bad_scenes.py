"""Broken scene files, generated: hypothesis strategies that make them from the shipped scenes.

Each is a shipped scene (:data:`SCENE_FILES`) changed once: a value replaced (wrong type, out of
range, not finite, huge), a key misspelt or moved, a table replaced or emptied, or the TOML text
itself broken. Each example is a :class:`Case`: the files to write and what a refusal must name.
The values, the misspellings and the broken texts here also make the broken sweep files of
:mod:`couette_dem.bench.bad_sweeps`; :mod:`couette_dem.bench.bad_input` judges them.

Needs the test extras (hypothesis, tomli-w); nothing else of the package imports this module.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import tomli_w
from hypothesis import strategies as st

from couette_dem.scene import config
from couette_dem.scene.sections import SECTIONS

#: the repository (its ``scripts/`` hold the example scenes and studies; absent from an installed package)
ROOT = Path(__file__).resolve().parents[2]

#: the shipped scenes mutated (the paper's cell is left out: its 5e5 grains take seconds a plan)
SCENE_FILES = sorted((ROOT / "couette_dem" / "scene" / "library").glob("*.toml")) + sorted(
    p for p in (ROOT / "scripts").glob("*.toml") if p.name != "paper_cell.toml"
)

#: section -> key -> dataclass field of every scene key
FIELDS = {name: {f.name: f for f in fields(cls)} for name, cls in SECTIONS.items()}
DOTTED = [f"{s}.{k}" for s, keys in FIELDS.items() for k in keys]


def read_toml(path: Path) -> dict:
    """The tables of the TOML file ``path`` (a shipped scene or sweep file)."""
    return config.parse_toml(path.read_text(), source=path.name)


SCENES = {p.stem: read_toml(p) for p in SCENE_FILES}


@dataclass
class Case:
    """One generated input: the files to write and what a refusal of it must name.

    Attributes
    ----------
    kind : str
        "scene" (checked as ``couette-dem check FILE``) or "sweep" (read as a sweep file).
    files : dict
        File name -> bytes, written into one folder; the first is the one checked.
    mutation : str
        What was changed, for reports.
    expect : str or None
        A refusal must name this (its field contains it), where the change alone is wrong
        whatever the rest of the file says (a wrong type, a misspelt key); None: any field.
    """

    kind: str
    files: dict[str, bytes]
    mutation: str
    expect: str | None = None

    def write(self, folder: Path) -> Path:
        """Write the files into ``folder``; the path of the one checked."""
        for name, content in self.files.items():
            (folder / name).write_bytes(content)
        return folder / next(iter(self.files))


# -- values


NASTY_FLOATS = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 5e-324, 1e-300, 1e300, 1.7976931348623157e308, 1e12]
NASTY_INTS = [0, -1, 1, 2**31, 2**63 - 1, -(2**63), 10**12, 10**30, 10**400]
NASTY_TEXT = ["", " ", "nan", "inf", "1e12", "true", "none", "🙂", "ﬁll", "\u202egrid", "a\nb", "\x00", "mesh "]

scalars = st.one_of(
    st.sampled_from(NASTY_FLOATS),
    st.floats(),
    st.sampled_from(NASTY_INTS),
    st.integers(),
    st.booleans(),
    st.sampled_from(NASTY_TEXT),
    st.text(max_size=12),
    st.dates(),
    st.datetimes(),
    st.times(),
)
values = st.one_of(
    scalars,
    scalars,
    st.lists(scalars, max_size=3),
    st.dictionaries(st.text(min_size=1, max_size=6), scalars, max_size=2),
)
#: factors a valid number is scaled by: far off, negative, zero
FACTORS = [0.0, -1.0, 1e-12, 1e-6, 0.1, 0.5, 2.0, 10.0, 1e6, 1e12, 1e300]


def wrong_for(section: str, key: str, value: Any) -> bool:
    """True where ``value`` is wrong for the scene key whatever the rest of the scene: its type
    is not the key's, it is not finite, or it is not one of the key's choices."""
    meta = FIELDS[section][key].metadata
    types = meta["types"]
    if isinstance(value, bool):
        return bool not in types
    if not isinstance(value, types):
        return True
    if isinstance(value, float) and not math.isfinite(value):
        return True
    return meta["choices"] is not None and value not in meta["choices"]


@st.composite
def new_value(draw, old: Any) -> Any:
    """A value to put where ``old`` stood: a nasty one, or ``old`` scaled far off."""
    if isinstance(old, int | float) and not isinstance(old, bool) and draw(st.booleans()):
        scaled = old * draw(st.sampled_from(FACTORS))
        return int(scaled) if isinstance(old, int) and math.isfinite(scaled) else scaled
    return draw(values)


def misspell(draw, word: str) -> str:
    """``word`` changed by one edit of the kind people (and their editors) make."""
    how = draw(st.sampled_from(["drop", "double", "swap", "upper", "hyphen", "space", "lookalike", "suffix"]))
    i = draw(st.integers(0, max(len(word) - 1, 0)))
    if how == "drop" and len(word) > 1:
        return word[:i] + word[i + 1 :]
    if how == "double":
        return word[: i + 1] + word[i:]
    if how == "swap" and len(word) > 1:
        j = min(i + 1, len(word) - 1)
        chars = list(word)
        chars[i], chars[j] = chars[j], chars[i]
        return "".join(chars) if chars != list(word) else word + "s"
    if how == "upper":
        return word.upper() if word != word.upper() else word.lower()
    if how == "hyphen":
        return word.replace("_", "-") if "_" in word else word + "-"
    if how == "space":
        return word + " "
    if how == "lookalike":
        return word.replace("o", "\u03bf", 1) if "o" in word else word.replace("a", "\u0430", 1) + "\u00e9"
    return word + draw(st.sampled_from(["s", "_", "2", "\u00e9", "_m"]))


def toml_bytes(data: dict) -> bytes:
    """``data`` written as TOML, UTF-8."""
    return tomli_w.dumps(data).encode()


# -- scene mutations


@st.composite
def scene_dicts(draw) -> tuple[dict, str, str | None]:
    """(scene dict, what changed, what a refusal must name) of a shipped scene, one change made."""
    name = draw(st.sampled_from(sorted(SCENES)))
    data = copy.deepcopy(SCENES[name])
    how = draw(st.sampled_from(["value", "value", "value", "drop", "key", "move", "table", "section"]))
    present = [(s, k) for s, keys in data.items() if isinstance(keys, dict) for k in keys]
    if how == "value" or not present:
        section, key = draw(st.sampled_from(present + [tuple(d.split(".")) for d in DOTTED]))
        old = data.get(section, {}).get(key, FIELDS[section][key].default)
        value = draw(new_value(old))
        data.setdefault(section, {})[key] = value
        expect = f"{section}.{key}" if wrong_for(section, key, value) else None
        return data, f"{name}: {section}.{key} = {value!r}", expect
    section, key = draw(st.sampled_from(present))
    if how == "drop":
        del data[section][key]
        return data, f"{name}: {section}.{key} dropped", None
    if how in ("key", "move"):
        value = data[section].pop(key)
        if how == "key":
            new = misspell(draw, key)
            data[section][new] = value
            return data, f"{name}: {section}.{key} -> {new!r}", None if new in FIELDS[section] else f"{section}.{new}"
        where = draw(st.sampled_from(["", *(s for s in SECTIONS if s != section)]))
        if not where:
            data[key] = value
            return data, f"{name}: {section}.{key} moved to the top", key
        data.setdefault(where, {})[key] = value
        return data, f"{name}: {section}.{key} moved to [{where}]", None if key in FIELDS[where] else f"{where}.{key}"
    if how == "table":
        value = draw(st.one_of(scalars, st.just({}), st.lists(scalars, max_size=2)))
        data[section] = value
        return data, f"{name}: [{section}] = {value!r}", None if value == {} else section
    new = misspell(draw, section) if draw(st.booleans()) else draw(st.text(min_size=1, max_size=8))
    if new in SECTIONS:
        data[new] = {**data.get(new, {}), key: {"nested": 1.0}}
        return data, f"{name}: {new}.{key} made a table", f"{new}.{key}"
    data[new] = data.pop(section)
    return data, f"{name}: [{section}] -> [{new!r}]", new


@st.composite
def broken_text(draw, text: bytes) -> tuple[bytes, str]:
    """``text`` broken as a file can be: cut short, a character inserted, a line doubled, bytes
    that are not UTF-8, a NUL."""
    how = draw(st.sampled_from(["cut", "insert", "double", "bytes", "nul", "empty", "digits"]))
    i = draw(st.integers(0, len(text)))
    if how == "cut":
        return text[:i], f"cut at {i}"
    if how == "insert":
        c = draw(st.sampled_from(list("[]{}=\"'#.,\n\\") + ["\u00e9", "\u2028", "\ufeff"]))
        return text[:i] + c.encode() + text[i:], f"{c!r} inserted at {i}"
    if how == "double":
        lines = text.splitlines(keepends=True) or [b"x = 1\n"]
        j = draw(st.integers(0, len(lines) - 1))
        return b"".join(lines[: j + 1] + lines[j:]), f"line {j + 1} doubled"
    if how == "bytes":
        junk = draw(st.binary(min_size=1, max_size=4).filter(lambda b: not _utf8(b)))
        return text[:i] + junk + text[i:], f"bytes {junk!r} at {i}"
    if how == "nul":
        return text[:i] + b"\x00" + text[i:], f"NUL at {i}"
    if how == "digits":  # an integer of more digits than Python converts (4300)
        return b"[run]\nseed = " + b"7" * 5000 + b"\n" + text, "an integer of 5000 digits"
    return b"", "empty file"


def _utf8(raw: bytes) -> bool:
    try:
        raw.decode()
    except UnicodeDecodeError:
        return False
    return True


@st.composite
def scene_cases(draw) -> Case:
    """A scene file of one change (:func:`scene_dicts`), or one whose TOML text is broken."""
    if draw(st.integers(0, 5)) == 0:
        name = draw(st.sampled_from(sorted(SCENES)))
        raw, how = draw(broken_text(toml_bytes(SCENES[name])))
        return Case("scene", {"input.toml": raw}, f"{name}: {how}")
    data, mutation, expect = draw(scene_dicts())
    return Case("scene", {"input.toml": toml_bytes(data)}, mutation, expect)
