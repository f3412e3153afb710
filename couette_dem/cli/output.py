"""What every command prints: its result as JSON (:mod:`couette_dem.common.jsonio`'s policy) or
as text made from the same JSON-ready result."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from couette_dem.common import jsonio


def emit(result: Any, as_json: bool, text: Callable[[Any], str]) -> int:
    """Print ``result`` as JSON, or ``text(result)``, both of the JSON-ready copy; returns 0."""
    clean = jsonio.jsonable(result)
    print(jsonio.dumps(clean) if as_json else text(clean))
    return 0
