"""Readers of measured data: a recording of plate angle and spring deflection, a column of values.

Pure functions of a path; every problem raises :class:`couette_dem.common.errors.InputDataError` with
the file, the column and the line (1-based, as an editor shows it) at fault. Files ending in
``.gz`` are decompressed transparently.

Recording format (CSV with a header line; ``,`` ``;`` tab or blanks as separators; lines
starting with ``#`` are comments, except that a commented line of column names right above the
first data line is the header, as ``numpy.savetxt`` writes it)::

    time,theta,deflection
    0.000,0.000000,0.000000
    0.001,0.000001,0.000009

``time`` in s, ``theta`` (plate angle, laboratory frame) in rad, ``deflection`` (spring
deflection ``omega0 t - theta``) in rad, optional. Column names are case-insensitive and may
carry a unit in brackets (``time [s]``, ``theta (rad)``), which is ignored.
"""

from __future__ import annotations

import gzip
import re
from pathlib import Path

import numpy as np

from couette_dem.common.errors import InputDataError

#: column name -> unit of a recording
RECORDING_COLUMNS = {"time": "s", "theta": "rad", "deflection": "rad"}
REQUIRED_COLUMNS = ("time", "theta")


def _lines(path: str | Path) -> tuple[list[tuple[int, str]], list[tuple[int, str]]]:
    """Non-blank lines of a text file as (line number, stripped text), and which are data.

    Returns ``(data, everything)``: the non-comment lines, and all of them, comments included
    (for a header that ``numpy.savetxt`` writes as a comment).
    """
    everything = _all_lines(path)
    return [(n, t) for n, t in everything if not t.startswith("#")], everything


def _all_lines(path: str | Path) -> list[tuple[int, str]]:
    """Non-blank lines of a text file, comments included, as (line number, stripped text)."""
    path = Path(path)
    if not path.is_file():
        raise InputDataError(f"{path}: no such file")
    opener = gzip.open if path.suffix == ".gz" else open
    try:
        with opener(path, "rt", encoding="utf-8-sig") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError, EOFError) as err:
        raise InputDataError(f"{path}: cannot be read as text ({err})") from err
    out = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped:
            out.append((number, stripped))
    return out


def _commented_header(everything: list[tuple[int, str]], first_data_line: int) -> str | None:
    """Header text from a comment line right above the first data line, or None.

    ``everything`` is the second value of :func:`_lines`. ``numpy.savetxt(..., header="time,theta")``
    writes its header as ``# time,theta``.
    """
    above = [t for n, t in everything if n < first_data_line]
    if not above or not above[-1].startswith("#"):
        return None
    text = above[-1].lstrip("#").strip()
    cells = _split(text, _delimiter(text))
    if not cells or any(_is_number(c) for c in cells):
        return None
    return text


def _delimiter(line: str) -> str | None:
    for sep in (",", ";", "\t"):
        if sep in line:
            return sep
    return None  # blanks


def _split(line: str, sep: str | None) -> list[str]:
    return [c.strip() for c in (line.split(sep) if sep else line.split())]


def _column_name(raw: str) -> str:
    name = re.sub(r"[\[(].*?[\])]", "", raw).strip().strip('"').strip("'").strip()
    return name.lower()


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _parse_table(path: str | Path, rows: list[tuple[int, str]], sep: str | None, names: list[str]) -> np.ndarray:
    """Numbers of ``rows`` (list of (line, text)) as a 2-D float array, checked cell by cell."""
    width = len(names)
    try:
        table = np.loadtxt([text for _, text in rows], delimiter=sep, ndmin=2, dtype=np.float64)
        if table.shape[1] != width:
            raise ValueError("width")
    except ValueError:
        for number, text in rows:  # find the first bad cell to name it
            cells = _split(text, sep)
            if len(cells) != width:
                raise InputDataError(f"{path}, line {number}: {len(cells)} fields, the header has {width}") from None
            for name, cell in zip(names, cells):
                if not _is_number(cell):
                    raise InputDataError(f"{path}, line {number}, column {name!r}: {cell!r} is not a number") from None
        raise
    bad = ~np.isfinite(table)
    if bad.any():
        i, j = map(int, np.argwhere(bad)[0])
        raise InputDataError(
            f"{path}, line {rows[i][0]}, column {names[j]!r}: value {float(table[i, j])} "
            f"({int(bad.sum())} NaN or infinite values in all)"
        )
    return table


def read_recording(path: str | Path) -> dict[str, np.ndarray]:
    """Read a measured recording (see the module docstring for the format).

    Parameters
    ----------
    path : str or Path
        CSV file (``.gz`` allowed).

    Returns
    -------
    dict of str -> numpy.ndarray
        ``time`` (s), ``theta`` (rad) and, when present, ``deflection`` (rad); other numeric
        columns are returned too, under their lower-case names.

    Raises
    ------
    InputDataError
        Missing or empty file, no data lines, a required column missing, a cell that is not a
        number or is NaN, or ``time`` not strictly increasing.
    """
    lines, everything = _lines(path)
    if not lines:
        raise InputDataError(f"{path}: empty file (expected a header line naming {', '.join(REQUIRED_COLUMNS)})")
    header_line, header = lines[0]
    rows = lines[1:]
    if all(_is_number(c) for c in _split(header, _delimiter(header))):
        commented = _commented_header(everything, header_line)
        if commented is not None:
            header, rows = commented, lines
    sep = _delimiter(header)
    names = [_column_name(c) for c in _split(header, sep)]
    if all(_is_number(c) for c in _split(header, sep)):
        raise InputDataError(
            f"{path}, line {header_line}: no header line; the first line must name the columns "
            f"(at least {', '.join(REQUIRED_COLUMNS)})"
        )
    missing = [c for c in REQUIRED_COLUMNS if c not in names]
    if missing:
        raise InputDataError(
            f"{path}: missing column {missing[0]!r} (header has {names}; required: "
            f"{list(REQUIRED_COLUMNS)}, optional: ['deflection'])"
        )
    dup = sorted({c for c in names if names.count(c) > 1})
    if dup:
        raise InputDataError(f"{path}: column {dup[0]!r} appears more than once in the header")
    if not rows:
        raise InputDataError(f"{path}: header only, no data lines")
    table = _parse_table(path, rows, sep, names)
    data = {name: table[:, j].copy() for j, name in enumerate(names)}
    steps = np.diff(data["time"])
    back = np.flatnonzero(steps <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise InputDataError(
            f"{path}, line {rows[i][0]}, column 'time': {float(data['time'][i])} does not follow "
            f"{float(data['time'][i - 1])} (time must increase strictly)"
        )
    return data


def read_values(path: str | Path, column: str | int | None = None) -> np.ndarray:
    """Read one column of values: a ``.npy`` array, or a text / CSV file.

    Parameters
    ----------
    path : str or Path
        ``.npy`` (1-D, or 2-D with ``column`` an index), or text with one number a line, or a
        CSV / whitespace table with or without a header line (``.gz`` allowed).
    column : str or int, optional
        Column name (needs a header) or 0-based index; required when there are several.

    Returns
    -------
    numpy.ndarray
        1-D float64, finite.

    Raises
    ------
    InputDataError
        Missing or empty file, an unknown or ambiguous column, a cell that is not a number or
        is NaN.
    """
    path = Path(path)
    if path.suffix == ".npy":
        return _read_npy(path, column)
    lines, everything = _lines(path)
    if not lines:
        raise InputDataError(f"{path}: empty file (expected one number a line)")
    sep = _delimiter(lines[0][1])
    first = _split(lines[0][1], sep)
    has_header = not all(_is_number(c) for c in first)
    rows = lines[1:] if has_header else lines
    commented = None if has_header else _commented_header(everything, lines[0][0])
    named = [] if commented is None else _split(commented, _delimiter(commented))
    if len(named) == len(first):
        first, has_header = named, True
    names = [_column_name(c) for c in first] if has_header else [str(j) for j in range(len(first))]
    if not rows:
        raise InputDataError(f"{path}: header only, no values")
    j = _pick_column(path, names, column, has_header)
    table = _parse_table(path, rows, sep, names)
    return table[:, j].copy()


def _pick_column(path: Path, names: list[str], column: str | int | None, has_header: bool) -> int:
    if column is None:
        if len(names) == 1:
            return 0
        shown = names if has_header else f"{len(names)} unnamed columns"
        raise InputDataError(f"{path}: several columns ({shown}); choose one with --column")
    if isinstance(column, str) and not column.lstrip("-").isdigit():
        key = _column_name(column)
        if key not in names:
            raise InputDataError(f"{path}: no column {column!r}; columns are {names}")
        return names.index(key)
    j = int(column)
    if not 0 <= j < len(names):
        raise InputDataError(f"{path}: column index {j} out of range (0..{len(names) - 1})")
    return j


def _read_npy(path: Path, column: str | int | None) -> np.ndarray:
    if not path.is_file():
        raise InputDataError(f"{path}: no such file")
    try:
        arr = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as err:
        raise InputDataError(f"{path}: not a readable .npy array ({err})") from err
    if arr.dtype.kind not in "iuf":
        raise InputDataError(f"{path}: array of dtype {arr.dtype}, numbers expected")
    if arr.ndim == 2 and arr.shape[1] == 1 and column is None:
        arr = arr[:, 0]
    elif arr.ndim == 2:
        if column is None:
            raise InputDataError(f"{path}: {arr.shape[1]} columns; choose one with --column")
        j = int(column)
        if not 0 <= j < arr.shape[1]:
            raise InputDataError(f"{path}: column index {j} out of range (0..{arr.shape[1] - 1})")
        arr = arr[:, j]
    elif arr.ndim != 1:
        raise InputDataError(f"{path}: array of shape {arr.shape}, one column expected")
    arr = arr.astype(np.float64)
    if arr.size == 0:
        raise InputDataError(f"{path}: empty array")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise InputDataError(f"{path}: {bad.size} NaN or infinite values (first at index {int(bad[0])})")
    return arr
