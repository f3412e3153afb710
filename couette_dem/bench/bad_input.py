"""Bad input, generated: hypothesis strategies of broken scene and sweep files, and the judge of
what the package makes of them.

Scene files and sweep files are made from the valid shipped ones (:data:`SCENE_FILES`,
:data:`SWEEP_FILES`) by one change each: a value replaced (wrong type, out of range, not
finite, huge), a key misspelt or moved, a table replaced or emptied, or the TOML text itself
broken; sweep files also by their ``base`` (missing, a folder, the sweep itself, a chain of
sweeps) and their axes. Each example is a :class:`Case`: the files to write and what a refusal
must name. :func:`judge` runs one through the function given for its kind (``couette-dem
check``'s :func:`couette_dem.studies.scene_plan.check_report` for a scene,
:func:`couette_dem.studies.spec.read_sweep_file` for a sweep file) and says whether it was
accepted, refused in one clear line, or escaped as a traceback. ``tests/bench/test_bad_input.py`` runs
a few hundred examples, ``scripts/bad_input_bench.py`` many more (:func:`run_many`).

Needs the test extras (hypothesis, tomli-w); nothing else of the package imports this module.
"""

from __future__ import annotations

import copy
import math
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import tomli_w
from hypothesis import strategies as st

from couette_dem.common.errors import ConfigError, CouetteError, printable
from couette_dem.scene import config
from couette_dem.scene.sections import SECTIONS

#: the repository (its ``scripts/`` hold the example scenes and studies; absent from an installed package)
ROOT = Path(__file__).resolve().parents[2]

#: the shipped scenes mutated (the paper's cell is left out: its 5e5 grains take seconds a plan)
SCENE_FILES = sorted((ROOT / "couette_dem" / "scene" / "library").glob("*.toml")) + sorted(
    p for p in (ROOT / "scripts").glob("*.toml") if p.name != "paper_cell.toml"
)
#: the shipped sweep files mutated
SWEEP_FILES = sorted((ROOT / "scripts" / "studies").glob("*.toml"))

#: section -> key -> dataclass field of every scene key
FIELDS = {name: {f.name: f for f in fields(cls)} for name, cls in SECTIONS.items()}
DOTTED = [f"{s}.{k}" for s, keys in FIELDS.items() for k in keys]

#: modules a refusal must not have entered: the engine, the bed store, runs (a pour, a bed, a launch)
FORBIDDEN = ("couette_dem/engine/", "couette_dem/beds/", "couette_dem/runs/")
FORBIDDEN_FUNCTIONS = ("pour", "random_pour_positions", "grains")

#: longest refusal line accepted as clear (characters)
MAX_LINE = 2000


def _scene_data(path: Path) -> dict:
    return config.parse_toml(path.read_text(), source=path.name)


SCENES = {p.stem: _scene_data(p) for p in SCENE_FILES}
SWEEPS = {p.stem: _scene_data(p) for p in SWEEP_FILES}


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


@dataclass
class Outcome:
    """What the package made of a :class:`Case`.

    Attributes
    ----------
    verdict : str
        "accepted", "refused" (a project error in one clear line, naming what it must) or
        "traceback" (anything else: an exception that is not the project's, a message of many
        lines or none naming the key, a refusal that entered the engine's or the beds' code).
    message : str
        The refusal's line, or the traceback's text.
    seconds : float
        Wall time of the check, s.
    """

    verdict: str
    message: str
    seconds: float
    error: str = field(default="")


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


def _text(data: dict) -> bytes:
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
        raw, how = draw(broken_text(_text(SCENES[name])))
        return Case("scene", {"input.toml": raw}, f"{name}: {how}")
    data, mutation, expect = draw(scene_dicts())
    return Case("scene", {"input.toml": _text(data)}, mutation, expect)


# -- sweep mutations


@st.composite
def sweep_cases(draw) -> Case:
    """A sweep file of one change: its base, an axis, a table or key, or its TOML text."""
    name = draw(st.sampled_from(sorted(SWEEPS)))
    sweep = copy.deepcopy(SWEEPS[name])
    base_name = Path(sweep["base"]).name
    base = copy.deepcopy(SCENES[Path(base_name).stem])
    sweep["base"] = "input_base.toml"
    extra: dict[str, bytes] = {}
    how = draw(st.sampled_from(["base", "base_scene", "axis", "axis_key", "table", "key", "text", "huge"]))
    expect = None
    if how == "base":
        target = draw(st.sampled_from(["missing", "folder", "itself", "chain", "nasty", "empty", "nul", "long"]))
        value = {
            "missing": "nope.toml",
            "folder": ".",
            "itself": "input.toml",
            "chain": "input_chain.toml",
            "empty": "",
            "nul": "base\x00.toml",
            "long": "x" * 5000 + ".toml",
        }
        sweep["base"] = draw(values) if target == "nasty" else value[target]
        if target == "chain":
            extra["input_chain.toml"] = _text({**sweep, "base": "input.toml"})
        mutation = f"{name}: base = {sweep['base']!r}"
    elif how == "base_scene":
        base, mutation, _ = draw(scene_dicts())
        mutation = f"{name}: base {mutation}"
    elif how in ("axis", "axis_key"):
        axes = sweep.setdefault("sweep", {})
        key = draw(st.sampled_from(sorted(axes) + DOTTED))
        if how == "axis":
            axes[key] = draw(st.one_of(values, st.lists(values, max_size=3)))
            mutation = f"{name}: [sweep] {key!r} = {axes[key]!r}"
        else:
            new = misspell(draw, key)
            axes[new] = axes.pop(key, [1.0])
            mutation = f"{name}: [sweep] {key!r} -> {new!r}"
            expect = None if new in DOTTED else new
    elif how == "table":
        table = draw(st.sampled_from(["set", "beds", "branch", "until", "sweep"]))
        current = sweep.get(table)
        if isinstance(current, dict) and current and draw(st.booleans()):
            key = draw(st.sampled_from(sorted(current)))
            current[key] = draw(values)
            mutation = f"{name}: [{table}] {key} = {current[key]!r}"
        else:
            sweep[table] = draw(
                st.one_of(values, st.just({}), st.dictionaries(st.text(max_size=8), values, max_size=2))
            )
            mutation = f"{name}: [{table}] = {sweep[table]!r}"
    elif how == "key":
        key = draw(st.sampled_from(sorted(sweep)))
        new = misspell(draw, key)
        sweep[new] = sweep.pop(key)
        mutation = f"{name}: {key} -> {new!r}"
    elif how == "huge":
        n = draw(st.sampled_from([3, 30, 1000]))
        axes = {k: [v * (1 + i / n) for i in range(n)] for k, v in (("drive.omega", 0.1), ("plate.mass", 1.0))}
        sweep["sweep"] = {**axes, "drive.spring_constant": [0.5 + i for i in range(n)]}
        mutation = f"{name}: a grid of {n}^3 points"
    if how == "text":
        raw, what = draw(broken_text(_text(sweep)))
        mutation = f"{name}: {what}"
    else:
        raw = _text(sweep)
    return Case("sweep", {"input.toml": raw, "input_base.toml": _text(base), **extra}, mutation, expect)


# -- the judge


def _entered(tb: traceback.StackSummary) -> str:
    for frame in tb:
        where = frame.filename.replace("\\", "/")
        if any(part in where for part in FORBIDDEN) or ("couette_dem/" in where and frame.name in FORBIDDEN_FUNCTIONS):
            return f"{frame.name} ({where}:{frame.lineno})"
    return ""


def judge(case: Case, folder: Path, checks: Mapping[str, Callable[[Path], Any]]) -> Outcome:
    """Check ``case`` in ``folder`` (written there) and say what became of it (:class:`Outcome`).

    ``checks`` maps a case's kind ("scene", "sweep") to the function that reads and checks such
    a file: :func:`couette_dem.studies.scene_plan.check_report` and
    :func:`couette_dem.studies.spec.read_sweep_file` (given by the caller: this room does not
    import the studies). A refusal counts as clear when it is a
    :class:`CouetteError` whose message is one line of at most :data:`MAX_LINE` characters, names
    its field (a :class:`ConfigError`'s field is in the message) and, where the case says, the key
    changed; and when it was raised before the engine's, the bed store's or the runs' code was
    entered, and before any pour.
    """
    path = case.write(folder)
    check = checks[case.kind]
    start = time.perf_counter()
    try:
        check(path)
    except CouetteError as err:
        seconds = time.perf_counter() - start
        line = str(err)
        problem = _refusal_problem(err, line, case)
        entered = _entered(traceback.extract_tb(err.__traceback__))
        if entered:
            problem = f"refused after entering {entered}"
        if problem:
            return Outcome("traceback", f"{problem}: {line}", seconds, type(err).__name__)
        return Outcome("refused", line, seconds)
    except Exception as err:  # what the tests are for: anything else is a bug
        return Outcome("traceback", traceback.format_exc(), time.perf_counter() - start, type(err).__name__)
    return Outcome("accepted", "", time.perf_counter() - start)


def _refusal_problem(err: CouetteError, line: str, case: Case) -> str:
    if "\n" in line or "\r" in line:
        return "a refusal of many lines"
    if len(line) > MAX_LINE:
        return f"a refusal of {len(line)} characters"
    if isinstance(err, ConfigError):
        if not err.field or printable(err.field) not in line:
            return "a refusal naming no field"
        if case.expect is not None and case.expect not in str(err.field):
            return f"a refusal naming {err.field!r}, not {case.expect!r}"
    return ""


# -- many examples (scripts/bad_input_bench.py)


class _Hang(BaseException):
    """An example ran past its time (a BaseException: :func:`judge` must not take it for a refusal)."""


def _alarm(signum, frame):
    raise _Hang


def run_many(
    examples: int,
    checks: Mapping[str, Callable[[Path], Any]],
    seed: int = 0,
    hang_seconds: float = 60.0,
    sweep_share: float = 0.3,
) -> dict:
    """Judge ``examples`` generated cases (a ``sweep_share`` of them sweep files) with ``checks``
    (as :func:`judge`) and count them.

    Each runs in a folder of its own; one that takes longer than ``hang_seconds`` (s) is stopped
    (SIGALRM) and counted a hang. Returns the counts (``tried``, ``accepted``, ``refused``,
    ``tracebacks``, ``hangs``, also per kind), the wall time of them all (``seconds``, s), the
    slowest refusal and acceptance (their ``seconds``, s, the change made and the message) and,
    under ``found``, each traceback's or hang's change and last line.
    """
    import signal
    import tempfile

    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as with_seed

    result: dict[str, Any] = {"tried": 0, "accepted": 0, "refused": 0, "tracebacks": 0, "hangs": 0, "by_kind": {}}
    slowest: dict[str, Any] = {"refused": None, "accepted": None}
    found: list[dict] = []

    def one(case: Case) -> None:
        signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, hang_seconds)
        start = time.perf_counter()
        try:
            with tempfile.TemporaryDirectory(prefix="bad_input_") as tmp:
                outcome = judge(case, Path(tmp), checks)
        except _Hang:
            outcome = Outcome("hang", "", time.perf_counter() - start)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        verdict = "hang" if outcome.seconds > hang_seconds else outcome.verdict
        kind = result["by_kind"].setdefault(case.kind, {"tried": 0, "accepted": 0, "refused": 0, "tracebacks": 0})
        key = {"traceback": "tracebacks", "hang": "hangs"}.get(verdict, verdict)
        result["tried"] += 1
        result[key] += 1
        kind["tried"] += 1
        kind[key] = kind.get(key, 0) + 1
        if verdict in slowest and (slowest[verdict] is None or outcome.seconds > slowest[verdict]["seconds"]):
            slowest[verdict] = {"seconds": outcome.seconds, "input": case.mutation, "message": outcome.message}
        if verdict in ("traceback", "hang") and len(found) < 50:
            last = (outcome.message.strip().splitlines() or [""])[-1]
            found.append({"verdict": verdict, "input": case.mutation, "error": outcome.error, "last_line": last})

    quiet = settings(deadline=None, database=None, phases=[Phase.generate], suppress_health_check=list(HealthCheck))
    began = time.perf_counter()
    n_sweeps = round(examples * sweep_share)
    for strategy, n in ((scene_cases(), examples - n_sweeps), (sweep_cases(), n_sweeps)):
        if n:
            with_seed(seed)(settings(quiet, max_examples=n)(given(strategy)(one)))()
    result.update(
        seconds=time.perf_counter() - began,
        slowest_refusal=slowest["refused"],
        slowest_acceptance=slowest["accepted"],
        found=found,
    )
    return result
