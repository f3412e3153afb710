"""Streamed readers of LIGGGHTS / LAMMPS text dumps: ``dump custom`` (``ITEM: ATOMS``) and
``dump local`` (``ITEM: ENTRIES``).

A dump is a sequence of snapshots::

    ITEM: TIMESTEP
    12980
    ITEM: NUMBER OF ENTRIES
    5922
    ITEM: BOX BOUNDS ff ff ff
    -0.054 0.054
    -0.054 0.054
    -0.004 0.05158
    ITEM: ENTRIES c_contacts[1] c_contacts[2] ...
    <5922 lines of numbers>

:func:`iter_snapshots` yields one :class:`Snapshot` at a time (only one is held in memory);
the row count may change from one snapshot to the next (contacts open and close, grains are
inserted or lost). Each data block is parsed in one compiled pass over its bytes, correctly
rounded (every value equals ``float(token)``; :mod:`couette_dem.engine.numparse`), so ids written as
integers stay exact integers in the float64 array. Files compressed with gzip
are read directly (recognised by their first
bytes, whatever their name).

Errors
------
A malformed file (a header that is not the dump format, a token that is not a number, a line
with the wrong number of values, more lines than the header announced) raises
:class:`~couette_dem.common.errors.ReadError` naming the file and the line. A file that ends inside a
snapshot (a run killed while the engine was writing, a gzip stream cut short) raises
``ReadError`` too, by default: a snapshot cut short is never returned. With
``allow_truncated_tail=True`` the complete snapshots before it are yielded and the incomplete
last one is dropped with a :class:`TruncatedTailWarning` that says where the file ends. A line
that does not end with a newline counts as cut short (the engine ends every line with one; a
number cut in its middle would otherwise look valid).

Readers are pure functions of a path: they never write. :func:`truncate_dump` (for a resumed
run, which appends to its dumps) is the one writer here.
"""

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from couette_dem.common.errors import ReadError
from couette_dem.engine import byte_stream, numparse
from couette_dem.engine.byte_stream import ByteStream

__all__ = [
    "Snapshot",
    "TruncatedTailWarning",
    "iter_snapshots",
    "read_snapshots",
    "scan_snapshots",
    "truncate_dump",
]


class TruncatedTailWarning(UserWarning):
    """The dump ends inside a snapshot, which was dropped (``allow_truncated_tail=True``)."""


@dataclass(frozen=True, eq=False)
class Snapshot:
    """One snapshot of a dump.

    Attributes
    ----------
    step : int
        Time step of the snapshot.
    kind : str
        ``"atoms"`` (``dump custom``: ``ITEM: ATOMS ...``) or ``"entries"`` (``dump local``:
        ``ITEM: ENTRIES ...``, or any other label given with ``dump_modify label``).
    columns : tuple of str
        Column names from the ``ITEM: ATOMS`` / ``ITEM: ENTRIES`` line, as written (for a
        ``dump local`` of a compute these are ``c_ID[1]``, ``c_ID[2]``, ...).
    data : numpy.ndarray
        Shape ``(n, len(columns))``, float64, in the engine's units (SI for ``units si``).
    box : numpy.ndarray
        Shape ``(3, 2)``: lo, hi of x, y, z (m for ``units si``); for a triclinic box the
        bounding box as written (its tilt factors are not kept).
    """

    step: int
    kind: str
    columns: tuple
    data: np.ndarray
    box: np.ndarray

    def __getitem__(self, name):
        """One column by name (a view into ``data``)."""
        try:
            k = self.columns.index(name)
        except ValueError:
            raise KeyError(
                f"no column {name!r} in the snapshot of step {self.step}; columns: {', '.join(self.columns)}"
            ) from None
        return self.data[:, k]

    def __len__(self):
        return int(self.data.shape[0])


def _fail(stream, line, what):
    raise ReadError(f"{stream.path}:{line}: {what}")


class _Truncated(Exception):
    def __init__(self, line, what):
        self.line, self.what = line, what


def _header_line(stream, expect):
    line = stream.readline()
    if line is None:
        raise _Truncated(stream.line, f"the file ends where {expect} was expected")
    return line.decode("ascii", "replace").strip()


def _int_line(stream, what):
    n = stream.line
    text = _header_line(stream, what)
    try:
        value = int(text)
    except ValueError:
        _fail(stream, n, f"expected {what} (an integer), found {text[:60]!r}")
    return value


def _read_header(stream):
    """(step, kind, label, columns, box, n, first data line), or None at the end of the file."""
    if stream.at_end():
        return None
    n0 = stream.line
    first = _header_line(stream, "ITEM: TIMESTEP")
    if first != "ITEM: TIMESTEP":
        hint = ""
        if n0 > 1 and first[:1] in "+-.0123456789":
            hint = " (the snapshot before has more lines than its 'NUMBER OF' line says)"
        _fail(stream, n0, f"expected 'ITEM: TIMESTEP' (the start of a snapshot), found {first[:60]!r}{hint}")
    step = _int_line(stream, "the time step")
    n1 = stream.line
    item = _header_line(stream, "ITEM: NUMBER OF ...")
    while item in ("ITEM: TIME", "ITEM: UNITS"):  # written by newer LAMMPS; not needed here
        _header_line(stream, "its value")
        n1 = stream.line
        item = _header_line(stream, "ITEM: NUMBER OF ...")
    if not item.startswith("ITEM: NUMBER OF "):
        _fail(stream, n1, f"expected 'ITEM: NUMBER OF ATOMS' or 'ENTRIES', found {item[:60]!r}")
    label = item[len("ITEM: NUMBER OF ") :].strip()
    n = _int_line(stream, f"the number of {label.lower()}")
    if n < 0:
        _fail(stream, stream.line - 1, f"negative number of {label.lower()} ({n})")
    n2 = stream.line
    item = _header_line(stream, "ITEM: BOX BOUNDS")
    if not item.startswith("ITEM: BOX BOUNDS"):
        _fail(stream, n2, f"expected 'ITEM: BOX BOUNDS', found {item[:60]!r}")
    box = np.empty((3, 2))
    for k in range(3):
        nk = stream.line
        parts = _header_line(stream, "a line of box bounds").split()
        try:
            if len(parts) not in (2, 3):
                raise ValueError
            box[k] = [float(parts[0]), float(parts[1])]
        except ValueError:
            _fail(stream, nk, f"expected 'lo hi' box bounds, found {' '.join(parts)[:60]!r}")
    n3 = stream.line
    item = _header_line(stream, f"ITEM: {label}")
    words = item.split()
    if len(words) < 2 or words[0] != "ITEM:" or words[1] != label:
        _fail(stream, n3, f"expected 'ITEM: {label} <columns>', found {item[:60]!r}")
    columns = tuple(words[2:])
    if not columns:
        _fail(stream, n3, f"no column names after 'ITEM: {label}'")
    kind = "atoms" if label == "ATOMS" else "entries"
    return step, kind, columns, box, n


def _read_block(stream, n, ncols, parse):
    """Parse (or skip) the next ``n`` lines; returns the array or None when skipped."""
    first_line = stream.line
    if not parse:
        stop = stream.lines_ahead(n)
        if stop is None:
            where = stream.line + stream.newlines_left()
            raise _Truncated(where, f"the snapshot ends after {where - first_line} of its {n} lines")
        stream.pos, stream.line = stop, stream.line + n
        return None
    # read about as much as the block should take (from the last block's line length), then
    # parse up to the last complete line; the parser says when that was not enough
    want = int(n * stream.line_bytes * 1.05) + 256
    if stream.stop - stream.pos < want:
        stream.more(want - (stream.stop - stream.pos))
    while True:
        end = numparse.last_newline(stream.arr, stream.pos, stream.stop) + 1
        data, status, (row, col, stop) = numparse.parse_rows(stream.arr, stream.pos, max(end, stream.pos), n, ncols)
        if status != numparse.ERR_EOF:
            break
        if not stream.more(stream.stop - stream.pos):
            raise _Truncated(first_line + row, f"the snapshot ends after {row} of its {n} lines")
    if status != numparse.OK:
        line = first_line + row
        text = stream.arr[stream.pos : end].tobytes().split(b"\n")[row].decode("ascii", "replace").strip()
        if status == numparse.ERR_TOKEN:
            what = f"value {col + 1} is not a number"
        elif status == numparse.ERR_TOO_MANY:
            what = f"more than {ncols} values"
        else:
            what = f"{col} values, {ncols} expected"
        _fail(stream, line, f"{what} in {text[:80]!r}")
    if n:
        stream.line_bytes = (stop - stream.pos) / n
    stream.pos, stream.line = stop, stream.line + n
    return data


def iter_snapshots(path, *, steps=None, allow_truncated_tail=False):
    """Yield the snapshots of a dump file one at a time.

    Parameters
    ----------
    path : str or Path
        A text dump (``dump custom`` or ``dump local``), plain or gzip-compressed.
    steps : collection of int, optional
        Yield only the snapshots of these time steps (the others are skipped unparsed).
    allow_truncated_tail : bool
        If the file ends inside a snapshot, drop that snapshot with a
        :class:`TruncatedTailWarning` instead of raising.

    Yields
    ------
    Snapshot

    Raises
    ------
    ReadError
        If the file is missing, malformed (the message names the file and the line), or ends
        inside a snapshot (unless ``allow_truncated_tail``).
    """
    wanted = None if steps is None else {int(s) for s in steps}
    stream = ByteStream(path)
    try:
        while True:
            try:
                header = _read_header(stream)
                if header is None:
                    if stream.cut:
                        raise _Truncated(stream.line, "the gzip stream ends before its end marker")
                    return
                step, kind, columns, box, n = header
                data = _read_block(stream, n, len(columns), wanted is None or step in wanted)
            except _Truncated as cut:
                msg = f"{stream.path}:{cut.line}: truncated: {cut.what}"
                if allow_truncated_tail:
                    warnings.warn(msg + "; that snapshot was dropped", TruncatedTailWarning, stacklevel=2)
                    return
                raise ReadError(
                    msg + " (allow_truncated_tail=True, or couette-dem contacts --allow-truncated-tail, drops it)"
                ) from None
            if data is not None:
                yield Snapshot(step=step, kind=kind, columns=columns, data=data, box=box)
    finally:
        stream.close()


def read_snapshots(path, steps=None, *, allow_truncated_tail=False):
    """All snapshots of a dump (or those of ``steps``) as a list; see :func:`iter_snapshots`."""
    return list(iter_snapshots(path, steps=steps, allow_truncated_tail=allow_truncated_tail))


def scan_snapshots(path, *, allow_truncated_tail=False):
    """(step, number of rows) of every snapshot, without parsing the data (a quick index).

    Raises
    ------
    ReadError
        As :func:`iter_snapshots` (header errors and truncation only: data lines are counted,
        not checked).
    """
    out = []
    stream = ByteStream(path)
    try:
        while True:
            try:
                header = _read_header(stream)
                if header is None:
                    if stream.cut:
                        raise _Truncated(stream.line, "the gzip stream ends before its end marker")
                    return out
                step, _, columns, _, n = header
                _read_block(stream, n, len(columns), False)
            except _Truncated as cut:
                msg = f"{stream.path}:{cut.line}: truncated: {cut.what}"
                if allow_truncated_tail:
                    warnings.warn(msg + "; that snapshot was dropped", TruncatedTailWarning, stacklevel=2)
                    return out
                raise ReadError(msg) from None
            out.append((step, n))
    finally:
        stream.close()


def truncate_dump(path, upto_step):
    """Keep only the snapshots of ``path`` up to time step ``upto_step`` (a plain text dump).

    For a resumed run: the engine appends to its dumps from the restart's step on, so the
    snapshots written after that step by the killed run must go first. The file is rewritten
    atomically; an incomplete last snapshot is dropped too.

    Returns
    -------
    int
        Snapshots kept.
    """
    path = Path(path)
    if not path.is_file():
        return 0
    keep_bytes = 0
    kept = 0
    stream = ByteStream(path)
    if stream._inflate is not None:
        stream.close()
        raise ReadError(f"{path}: truncate_dump works on plain text dumps, not gzip")
    try:
        offset = 0
        while True:
            try:
                header = _read_header(stream)
                if header is None:
                    break
                step, _, columns, _, n = header
                _read_block(stream, n, len(columns), False)
            except _Truncated:
                break
            offset_now = stream.offset()
            if step > upto_step:
                break
            offset = offset_now
            kept += 1
        keep_bytes = offset
    finally:
        stream.close()
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(path, "rb") as src, open(tmp, "wb") as dst:
        left = keep_bytes
        while left > 0:
            chunk = src.read(min(byte_stream.CHUNK_BYTES, left))
            if not chunk:
                break
            dst.write(chunk)
            left -= len(chunk)
    tmp.replace(path)
    return kept
