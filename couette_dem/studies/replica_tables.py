"""The replica tables of a sweep file: ``[until]`` (when a point has run enough), ``[branch]``
(how its later replicas branch from its first), each read into a typed record, and ``[beds]``
(which points get beds of their own), with their keys checked (:mod:`couette_dem.studies.sweep_file`
reads the rest of the file)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from couette_dem.common.errors import ConfigError

TARGETS = ("shape", "skew_sign", "f_s")
#: keys of the [until] table, with what each allows
UNTIL_KEYS = {
    "target": f"one of {', '.join(TARGETS)}",
    "f_s_relative_half_width": "a number in (0, 1): the half-width of f_s's interval over f_s",
    "budget_core_seconds": "a number > 0: core-seconds (the engines' CPU time) a point may spend measuring",
    "budget_simulated_seconds": "a number > 0: simulated seconds of measuring a point may spend",
    "max_replicas": "an integer in [1, 1000]",
    "base": "a table of the base point's own budget_core_seconds, budget_simulated_seconds and max_replicas "
    "(a one_at_a_time sweep: every knob is compared with it)",
}
#: keys of the [until.base] table: the budget the base point of a one-at-a-time sweep has instead
BASE_KEYS = ("budget_core_seconds", "budget_simulated_seconds", "max_replicas")


@dataclass(frozen=True)
class Until:
    """When a point has run enough: its target and its budget (see the module docstring).

    Attributes
    ----------
    target : str
        "shape" (the shape verdict of |f_r| is decided: log-normal, reflected log-normal or
        Gaussian), "skew_sign" (the sign of |f_r|'s skewness is decided, or its verdict is) or
        "f_s" (the interval of the mean static torque is narrow enough).
    f_s_relative_half_width : float
        With target "f_s": the half-width of the 95 % interval of mean f_s over mean f_s, -.
    budget_core_seconds : float or None
        Core-seconds a point may spend measuring in all, s: its engines' CPU time
        (:attr:`couette_dem.runs.record.RunCost.core_seconds`; wall time x ranks where a run
        did not record it).
    budget_simulated_seconds : float or None
        Simulated measuring time a point may spend in all, s.
    max_replicas : int
        Replicas a point may have in all.
    base : Until or None
        The base point's own (``[until.base]``: its budget and ``max_replicas``, the rest as
        here) in a one-at-a-time sweep, where every knob's change is measured from the base, so
        that its interval enters every comparison; None: the base has the others' budget.
    """

    target: str = "shape"
    f_s_relative_half_width: float = 0.05
    budget_core_seconds: float | None = None
    budget_simulated_seconds: float | None = None
    max_replicas: int = 16
    base: Until | None = None


#: keys of the [branch] table, with what each allows
BRANCH_KEYS = {
    "perturbation": "a number in (0, 0.1]: the kick's rms per velocity component over the plate-edge speed",
    "skip": "'auto' or a number >= 0: seconds of each branch left out",
}


@dataclass(frozen=True)
class Branch:
    """How a point's later replicas branch from its first (see the module docstring).

    Attributes
    ----------
    perturbation : float
        Standard deviation of the kick per velocity component over the plate-edge speed, -.
    skip : float or str
        Seconds left out at the start of each branch, or "auto".
    """

    perturbation: float = 1e-3
    skip: float | str = "auto"


def read_branch(table: Any, source: str) -> Branch | None:
    if table is None:
        return None
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [branch]", table, "a table")
    for key, value in table.items():
        if key not in BRANCH_KEYS:
            raise ConfigError(f"{source}: branch.{key}", value, f"unknown key; allowed: {', '.join(BRANCH_KEYS)}")
    branch = Branch(**table)
    if not (number(branch.perturbation) and 0 < branch.perturbation <= 0.1):
        raise ConfigError(f"{source}: branch.perturbation", branch.perturbation, BRANCH_KEYS["perturbation"])
    if not (branch.skip == "auto" or (number(branch.skip) and float(branch.skip) >= 0)):
        raise ConfigError(f"{source}: branch.skip", branch.skip, BRANCH_KEYS["skip"])
    return branch


def read_until(table: Any, source: str) -> Until | None:
    if table is None:
        return None
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [until]", table, "a table")
    for key, value in table.items():
        if key not in UNTIL_KEYS:
            raise ConfigError(f"{source}: until.{key}", value, f"unknown key; allowed: {', '.join(UNTIL_KEYS)}")
    own = {k: v for k, v in table.items() if k != "base"}
    until = _checked(Until(**own), own, source, "until")
    if "base" not in table:
        return until
    base = table["base"]
    if not isinstance(base, dict):
        raise ConfigError(f"{source}: until.base", base, UNTIL_KEYS["base"])
    for key, value in base.items():
        if key not in BASE_KEYS:
            raise ConfigError(f"{source}: until.base.{key}", value, f"unknown key; allowed: {', '.join(BASE_KEYS)}")
    merged = {**own, **base}
    return replace(until, base=_checked(Until(**merged), merged, source, "until.base"))


def _checked(until: Until, table: dict, source: str, prefix: str) -> Until:
    """``until``, or ConfigError naming ``prefix``.key, its value and what is allowed."""
    checks = {
        "target": until.target in TARGETS,
        "f_s_relative_half_width": number(until.f_s_relative_half_width) and 0 < until.f_s_relative_half_width < 1,
        "budget_core_seconds": until.budget_core_seconds is None
        or (number(until.budget_core_seconds) and until.budget_core_seconds > 0),
        "budget_simulated_seconds": until.budget_simulated_seconds is None
        or (number(until.budget_simulated_seconds) and until.budget_simulated_seconds > 0),
        "max_replicas": isinstance(until.max_replicas, int)
        and not isinstance(until.max_replicas, bool)
        and 1 <= until.max_replicas <= 1000,
    }
    for key, ok in checks.items():
        if not ok:
            raise ConfigError(f"{source}: {prefix}.{key}", getattr(until, key), UNTIL_KEYS[key])
    if until.budget_core_seconds is None and until.budget_simulated_seconds is None:
        raise ConfigError(
            f"{source}: [{prefix}]", table, "a budget: budget_core_seconds or budget_simulated_seconds (or both)"
        )
    return until


def number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


#: keys of the [beds] table, with what each allows
BEDS_KEYS = {"distinct_by": "a list of swept dotted keys: points that differ in them get beds of their own"}


def read_beds(table: Any, swept: list[str], source: str) -> list[str]:
    """The [beds] table's ``distinct_by`` keys, each one of the ``swept`` keys (``run.seed`` is none)."""
    if table is None:
        return []
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [beds]", table, "a table")
    for key, value in table.items():
        if key not in BEDS_KEYS:
            raise ConfigError(f"{source}: beds.{key}", value, f"unknown key; allowed: {', '.join(BEDS_KEYS)}")
    keys = table.get("distinct_by", [])
    if not isinstance(keys, list) or not all(isinstance(k, str) and k in swept for k in keys):
        raise ConfigError(f"{source}: beds.distinct_by", keys, f"a list of swept keys ({', '.join(swept)})")
    return keys
