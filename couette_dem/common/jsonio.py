"""The one JSON policy of the package: what a result becomes in a ``.json`` file or on stdout.

:func:`jsonable` makes any result JSON-ready, the same way for every command and writer:

=============================================  ==========================================
in the result                                  in the JSON
=============================================  ==========================================
dict (keys made strings), list, tuple, set     object, array (a set sorted when it can be)
numpy array                                    nested arrays
numpy integer / floating / bool scalar         number / boolean
float NaN, +inf, -inf (Python or numpy)        ``null`` (the JSON has no such numbers)
:class:`pathlib.Path` (any ``os.PathLike``)    its string
dataclass instance                             object of its fields
anything else not JSON-native                  ``str(value)``
=============================================  ==========================================

The output therefore never holds ``NaN`` or ``Infinity`` and is read by any JSON parser.
:func:`dumps` and :func:`write_json` apply it (indent 2); :func:`read_json` reads a file back
with an error that names it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from couette_dem.common.errors import ReadError

#: indentation of every JSON the package writes or prints
INDENT = 2


def jsonable(obj: Any) -> Any:
    """A JSON-ready copy of ``obj`` under the package's policy (see the module's table).

    Parameters
    ----------
    obj : any
        A result: nested dicts, lists, numpy scalars and arrays, paths, numbers.

    Returns
    -------
    any
        Made only of dict, list, str, int, float (finite), bool and None.
    """
    if obj is None or isinstance(obj, (str, bool)):
        return obj
    if isinstance(obj, dict):
        return {_key(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, (set, frozenset)):
        try:
            items = sorted(obj)
        except TypeError:
            items = list(obj)
        return [jsonable(v) for v in items]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, np.generic):
        return jsonable(obj.item())
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return jsonable({f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)})
    return str(obj)


def _key(key: Any) -> str:
    """A dict key as JSON has it: a string (numpy scalars by their Python value)."""
    if isinstance(key, str):
        return key
    if isinstance(key, np.generic):
        key = key.item()
    if isinstance(key, os.PathLike):
        return os.fspath(key)
    return json.dumps(key) if isinstance(key, (bool, type(None))) else str(key)


def dumps(obj: Any) -> str:
    """``obj`` as JSON text under the package's policy (indent 2, no NaN)."""
    return json.dumps(jsonable(obj), indent=INDENT, allow_nan=False)


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as JSON (:func:`dumps`, a newline at the end) to ``path``, atomically.

    The text goes to ``PATH.tmp`` first and replaces ``path`` only when whole, so a reader
    never sees half a file (and a full disk leaves ``path`` as it was, the temporary removed).

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(dumps(obj) + "\n")
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read_json(path: str | Path, what: str = "JSON file") -> Any:
    """The JSON in ``path``.

    Parameters
    ----------
    path : str or Path
    what : str
        What the file is, for the message ('provenance file', ...).

    Raises
    ------
    ReadError
        Naming the file when it is missing or not valid JSON.
    """
    path = Path(path)
    if not path.is_file():
        raise ReadError(f"no {what} at {path}")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ReadError(f"{path}: not valid JSON ({err})") from err
