"""Bad input judged: what the package makes of a broken scene or sweep file, one case or many.

The cases are made by the hypothesis strategies of :mod:`couette_dem.bench.bad_scenes` (scene
files) and :mod:`couette_dem.bench.bad_sweeps` (sweep files). :func:`judge` runs one through the
function given for its kind (``couette-dem check``'s
:func:`couette_dem.studies.scene_plan.check_report` for a scene,
:func:`couette_dem.studies.sweep_file.read_sweep_file` for a sweep file) and says whether it was
accepted, refused in one clear line, or escaped as a traceback. ``tests/bench/test_bad_input.py``
runs a few hundred examples, ``scripts/bad_input_bench.py`` many more (:func:`run_many`).

Needs the test extras (hypothesis, tomli-w); nothing else of the package imports this module.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from couette_dem.bench.bad_scenes import Case, scene_cases
from couette_dem.bench.bad_sweeps import sweep_cases
from couette_dem.common.errors import ConfigError, CouetteError, printable

#: modules a refusal must not have entered: the engine, the bed store, runs (a pour, a bed, a launch)
FORBIDDEN = ("couette_dem/engine/", "couette_dem/beds/", "couette_dem/runs/")
FORBIDDEN_FUNCTIONS = ("pour", "random_pour_positions", "grains")

#: longest refusal line accepted as clear (characters)
MAX_LINE = 2000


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
    :func:`couette_dem.studies.sweep_file.read_sweep_file` (given by the caller: this room does not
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
