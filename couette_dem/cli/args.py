"""Argument types shared by the sub-commands: one rule, one wording for every count and range.

Each type converts the text and refuses a bad value at parse time, so that a command never
starts its work (an engine, a sweep) on an argument it would reject later. argparse prints the
message as ``couette-dem CMD: error: argument --NAME: ...`` and exits with code 2.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def count(minimum: int = 0) -> Callable[[str], int]:
    """An integer >= ``minimum`` (e.g. ``count(1)`` for ranks, ``count(0)`` for bootstrap)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: must be an integer >= {minimum}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} is invalid: must be an integer >= {minimum}")
        return value

    parse.__name__ = f"integer >= {minimum}"
    return parse


def real(minimum: float = -math.inf, *, strict: bool = False) -> Callable[[str], float]:
    """A finite number >= ``minimum`` (> with ``strict``)."""
    rule = f"must be a finite number {'>' if strict else '>='} {minimum:g}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: {rule}") from None
        if not math.isfinite(value) or value < minimum or (strict and value == minimum):
            raise argparse.ArgumentTypeError(f"{value!r} is invalid: {rule}")
        return value

    parse.__name__ = "number"
    return parse


def add_force_resume(parser: argparse.ArgumentParser, *, force_help: str, resume_help: str) -> None:
    """``--force`` and ``--resume``, which exclude each other."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--resume", action="store_true", help=resume_help)
    group.add_argument("--force", action="store_true", help=force_help)


#: the default of every ``--bootstrap``: resamples of a bootstrap confidence interval
BOOTSTRAP = 200


def add_bootstrap(
    parser: argparse.ArgumentParser, what: str = "the confidence intervals", seed_help: str = "bootstrap seed"
) -> None:
    """``--bootstrap N`` (resamples for ``what``; default :data:`BOOTSTRAP`, 0: none) and ``--seed``."""
    parser.add_argument(
        "--bootstrap",
        type=count(0),
        default=BOOTSTRAP,
        metavar="N",
        help=f"bootstrap resamples for {what} (default {BOOTSTRAP}; 0: none)",
    )
    parser.add_argument("--seed", type=int, default=0, help=f"{seed_help} (default 0)")


def add_json(parser: argparse.ArgumentParser, what: str = "the result") -> None:
    """``--json``: print ``what`` as JSON (:mod:`couette_dem.common.jsonio`) instead of text."""
    parser.add_argument("--json", action="store_true", help=f"print {what} as JSON (NaN and infinities as null)")


def add_result(parser: argparse.ArgumentParser, target: str) -> None:
    """``--result FILE``: write a benchmark's result as JSON to FILE, stamped with the machine,
    the UTC date, the command line and the package's version (:func:`couette_dem.bench.record.stamp`);
    ``target`` is the file the docs are generated from (e.g. ``docs/data/bench/engine.json``)."""
    parser.add_argument(
        "--result",
        default=None,
        metavar="FILE",
        help=f"also write the result as JSON to FILE, with the machine, date and command line "
        f"(the docs are generated from {target})",
    )


#: where the prepared beds are when ``--beds`` is not given (:mod:`couette_dem.common.settings`)
BEDS_DEFAULT = "$COUETTE_DEM_BEDS or ~/.cache/couette_dem/beds; 'couette-dem check' shows it"


def add_beds(parser: argparse.ArgumentParser, default: str = BEDS_DEFAULT) -> None:
    """``--beds DIR``: the store of prepared beds."""
    parser.add_argument("--beds", default=None, metavar="DIR", help=f"store of prepared beds (default: {default})")


def seconds_or_auto(text: str) -> float | str:
    """A number of seconds >= 0, or 'auto' (the end of the transient found by MSER-5)."""
    if text == "auto":
        return text
    try:
        return real(0.0)(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: must be a number of seconds >= 0 or 'auto'") from None
