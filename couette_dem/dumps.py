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
rounded (every value equals ``float(token)``), so ids written as integers stay exact integers
in the float64 array. Files compressed with gzip are read directly (recognised by their first
bytes, whatever their name).

Errors
------
A malformed file (a header that is not the dump format, a token that is not a number, a line
with the wrong number of values, more lines than the header announced) raises
:class:`~couette_dem.errors.ReadError` naming the file and the line. A file that ends inside a
snapshot (a run killed while the engine was writing, a gzip stream cut short) raises
``ReadError`` too, by default: a snapshot cut short is never returned. With
``allow_truncated_tail=True`` the complete snapshots before it are yielded and the incomplete
last one is dropped with a :class:`TruncatedTailWarning` that says where the file ends. A line
that does not end with a newline counts as cut short (the engine ends every line with one; a
number cut in its middle would otherwise look valid).

Readers are pure functions of a path: they never write. :func:`truncate_dump` (for a resumed
run, which appends to its dumps) is the one writer here.
"""

import math
import warnings
import zlib
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from .errors import ReadError

__all__ = ["Snapshot", "iter_snapshots", "read_snapshots", "scan_snapshots", "truncate_dump",
           "TruncatedTailWarning"]

NEWLINE = b"\n"
#: bytes read from the file (or produced by the decompressor) at a time
CHUNK_BYTES = 1 << 22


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
            raise KeyError(f"no column {name!r} in the snapshot of step {self.step}; "
                           f"columns: {', '.join(self.columns)}") from None
        return self.data[:, k]

    def __len__(self):
        return int(self.data.shape[0])


# ---------------------------------------------------------------------------------------------
# correctly rounded decimal -> float64, compiled
#
# Clinger's fast path when the significand w < 2**53 and the power of ten q is in [-22, 22]
# (two exact doubles, one correctly rounded operation); otherwise the Eisel-Lemire algorithm
# with a 128-bit truncated table of powers of five, as in the fast_float library (Lemire,
# "Number parsing at a gigabyte per second", Softw. Pract. Exp. 51, 2021). Mushtak & Lemire,
# "Fast number parsing without fallback" (Softw. Pract. Exp. 53, 2023), proved it correctly
# rounded for every 19-digit significand, so it needs no slow path. Tokens neither handles
# (more than 19 significant digits, subnormal results, nan / inf) go back to the caller, which
# converts them with numpy's own string cast: they are rare in engine output.

_OK, _ERR_EOF, _ERR_TOKEN, _ERR_TOO_MANY, _ERR_TOO_FEW, _ERR_FALLBACK_FULL = range(6)


def _power_of_five_table():
    """High, low 64-bit words of 5**q normalised to 128 bits (truncated), q in [-342, 308]."""
    words = []
    for q in range(-342, 0):
        p = 5 ** -q
        z = (p - 1).bit_length()  # smallest z with 2**z >= p
        if q >= -27:
            c = 2 ** (z + 127) // p + 1
        else:
            c = 2 ** (2 * z + 128) // p + 1
            while c >= 1 << 128:
                c //= 2
        words.append(c)
    for q in range(0, 309):
        p = 5**q
        while p < 1 << 127:
            p *= 2
        while p >= 1 << 128:
            p //= 2
        words.append(p)
    table = np.empty(2 * len(words), dtype=np.uint64)
    for k, c in enumerate(words):
        table[2 * k] = c >> 64
        table[2 * k + 1] = c & ((1 << 64) - 1)
    return table


_POW5 = _power_of_five_table()
_POW10 = np.array([10.0**k for k in range(23)])


@numba.njit(cache=True, inline="always")
def _mul128(a, b):
    m32 = np.uint64(0xFFFFFFFF)
    s32 = np.uint64(32)
    a_lo, a_hi = a & m32, a >> s32
    b_lo, b_hi = b & m32, b >> s32
    p0, p1, p2, p3 = a_lo * b_lo, a_lo * b_hi, a_hi * b_lo, a_hi * b_hi
    mid = (p0 >> s32) + (p1 & m32) + (p2 & m32)
    lo = (p0 & m32) | (mid << s32)
    hi = p3 + (p1 >> s32) + (p2 >> s32) + (mid >> s32)
    return hi, lo


@numba.njit(cache=True, inline="always")
def _leading_zeros(w):
    n = 0
    if w < (np.uint64(1) << np.uint64(32)):
        n += 32
        w = w << np.uint64(32)
    if w < (np.uint64(1) << np.uint64(48)):
        n += 16
        w = w << np.uint64(16)
    if w < (np.uint64(1) << np.uint64(56)):
        n += 8
        w = w << np.uint64(8)
    if w < (np.uint64(1) << np.uint64(60)):
        n += 4
        w = w << np.uint64(4)
    if w < (np.uint64(1) << np.uint64(62)):
        n += 2
        w = w << np.uint64(2)
    if w < (np.uint64(1) << np.uint64(63)):
        n += 1
    return n


_ASK = np.uint64(0xFFFFFFFFFFFFFFFF)  # not a result of _eisel_lemire: "convert it yourself"


@numba.njit(cache=True, inline="always")
def _eisel_lemire(w, q, pow5):
    """IEEE bits of w * 10**q correctly rounded, 0 < w < 10**19, -342 <= q <= 308; or _ASK."""
    lz = _leading_zeros(w)
    w = w << np.uint64(lz)
    idx = 2 * (q + 342)
    hi, lo = _mul128(w, pow5[idx])
    if (hi & np.uint64(0x1FF)) == np.uint64(0x1FF):
        hi2, _ = _mul128(w, pow5[idx + 1])
        lo = lo + hi2
        if hi2 > lo:
            hi = hi + np.uint64(1)
    upperbit = hi >> np.uint64(63)
    shift = upperbit + np.uint64(9)
    mantissa = hi >> shift
    power2 = (((152170 + 65536) * q) >> 16) + 63 + np.int64(upperbit) - lz + 1023
    if power2 <= 0:
        return _ASK  # subnormal
    if lo <= np.uint64(1) and -4 <= q <= 23 and (mantissa & np.uint64(3)) == np.uint64(1):
        if (mantissa << shift) == hi:
            mantissa = mantissa & np.uint64(0xFFFFFFFFFFFFFFFE)  # exactly halfway: to even
    mantissa = (mantissa + (mantissa & np.uint64(1))) >> np.uint64(1)
    if mantissa >= (np.uint64(2) << np.uint64(52)):
        mantissa = np.uint64(1) << np.uint64(52)
        power2 += 1
    if power2 >= 2047:
        return np.uint64(0x7FF0000000000000)  # inf
    return (mantissa & np.uint64(0x000FFFFFFFFFFFFF)) | (np.uint64(power2) << np.uint64(52))


@numba.njit(cache=True)
def _find_newlines(buf, pos, end, n):
    """Position just past the ``n``-th newline from ``pos``, or -1; and how many were seen."""
    seen = 0
    while pos < end:
        if buf[pos] == 10:
            seen += 1
            if seen == n:
                return pos + 1, seen
        pos += 1
    return -1, seen


@numba.njit(cache=True)
def _parse_block(buf, pos, end, nrows, ncols, out, bits, fallback, pow5, pow10):
    """Parse ``nrows`` lines of ``ncols`` numbers from ``buf[pos:end]`` into ``out``.

    ``buf[end - 1]`` must be a newline: it stops every scan, so the inner loops need no bound
    checks. ``bits`` is ``out`` viewed as uint64 (the Eisel-Lemire path writes IEEE bits).
    Returns (status, pos, row, col, n_fallback): the row / column of the offending token on
    error; the tokens to convert by the caller as rows (row, col, start, stop) of ``fallback``.
    """
    nfb = 0
    for row in range(nrows):
        col = 0
        while True:
            c = buf[pos]
            while c == 32 or c == 9 or c == 13:
                pos += 1
                c = buf[pos]
            if c == 10:
                pos += 1
                break
            if col >= ncols:
                return _ERR_TOO_MANY, pos, row, col, nfb
            start = pos
            neg = c == 45
            if neg or c == 43:
                pos += 1
                c = buf[pos]
            w = np.uint64(0)
            ndig = 0  # significant digits kept in w; 99: a dropped digit was not 0
            exp10 = 0
            seen = 0
            while c == 48:  # leading zeros
                seen += 1
                pos += 1
                c = buf[pos]
            while 48 <= c <= 57:
                if ndig < 19:
                    w = w * np.uint64(10) + np.uint64(c - 48)
                    ndig += 1
                else:
                    exp10 += 1
                    if c != 48:
                        ndig = 99
                seen += 1
                pos += 1
                c = buf[pos]
            dot = c == 46
            if dot:
                pos += 1
                c = buf[pos]
                if w == np.uint64(0):
                    while c == 48:
                        exp10 -= 1
                        seen += 1
                        pos += 1
                        c = buf[pos]
                while 48 <= c <= 57:
                    if ndig < 19:
                        w = w * np.uint64(10) + np.uint64(c - 48)
                        ndig += 1
                        exp10 -= 1
                    elif c != 48:
                        ndig = 99
                    seen += 1
                    pos += 1
                    c = buf[pos]
            special = False
            if seen == 0:
                if dot:
                    return _ERR_TOKEN, pos, row, col, nfb
                body = pos  # nan / inf in any case, as printf writes them: for the caller
                while (65 <= c <= 90) or (97 <= c <= 122):
                    pos += 1
                    c = buf[pos]
                if pos == body:
                    return _ERR_TOKEN, pos, row, col, nfb
                special = True
            elif c == 101 or c == 69:
                pos += 1
                c = buf[pos]
                esign = 1
                if c == 45 or c == 43:
                    if c == 45:
                        esign = -1
                    pos += 1
                    c = buf[pos]
                edig = 0
                e = 0
                while 48 <= c <= 57:
                    if e < 100000:
                        e = e * 10 + (c - 48)
                    edig += 1
                    pos += 1
                    c = buf[pos]
                if edig == 0:
                    return _ERR_TOKEN, pos, row, col, nfb
                exp10 += esign * e
            if not (c == 32 or c == 9 or c == 13 or c == 10):
                return _ERR_TOKEN, pos, row, col, nfb
            ok = True
            value = 0.0
            if special or ndig == 99:
                ok = False
            elif w != np.uint64(0):
                if w <= (np.uint64(1) << np.uint64(53)) and -22 <= exp10 <= 22:
                    if exp10 >= 0:
                        value = float(w) * pow10[exp10]
                    else:
                        value = float(w) / pow10[-exp10]
                elif exp10 < -342:
                    ok = False
                elif exp10 > 308:
                    value = math.inf
                else:
                    b = _eisel_lemire(w, exp10, pow5)
                    if b == _ASK:
                        ok = False
                    else:
                        bits[row, col] = (b | (np.uint64(1) << np.uint64(63))) if neg else b
                        col += 1
                        continue
            if ok:
                out[row, col] = -value if neg else value
            else:
                if nfb >= fallback.shape[0]:
                    return _ERR_FALLBACK_FULL, pos, row, col, nfb
                fallback[nfb, 0] = row
                fallback[nfb, 1] = col
                fallback[nfb, 2] = start
                fallback[nfb, 3] = pos
                nfb += 1
            col += 1
        if col != ncols:
            return _ERR_TOO_FEW, pos, row, col, nfb
    return _OK, pos, nrows, 0, nfb


def parse_numbers(text, ncols):
    """Parse whitespace-separated numbers, ``ncols`` a line, into a float64 array.

    The compiled parser of the dump readers on its own (for tests and other text formats):
    every value equals ``float(token)``.

    Parameters
    ----------
    text : bytes or str
        Whole lines, each ending with a newline.
    ncols : int

    Returns
    -------
    numpy.ndarray of shape (n_lines, ncols)

    Raises
    ------
    ValueError
        On a token that is not a number or a line with another number of values.
    """
    raw = text.encode() if isinstance(text, str) else bytes(text)
    end = raw.rfind(b"\n") + 1
    if raw[end:].strip():
        raise ValueError(f"line {raw.count(NEWLINE) + 1}: {_MESSAGES[_ERR_EOF]}")
    buf = np.frombuffer(raw, dtype=np.uint8)
    data, status, where = _parse_rows(buf, 0, end, raw.count(NEWLINE), ncols)
    if status != _OK:
        raise ValueError(f"line {where[0] + 1}: {_MESSAGES[status]}")
    return data


_MESSAGES = {
    _ERR_TOKEN: "not a number",
    _ERR_TOO_MANY: "more values than columns",
    _ERR_TOO_FEW: "fewer values than columns",
    _ERR_EOF: "cut short (no newline at its end)",
}


def _parse_rows(buf, pos, end, nrows, ncols):
    """(data, status, (row, col, pos)) for a block; converts the fallback tokens."""
    out = np.empty((nrows, ncols), dtype=np.float64)
    cap = 1024
    while True:
        fallback = np.empty((cap, 4), dtype=np.int64)
        status, stop, row, col, nfb = _parse_block(buf, pos, end, nrows, ncols, out, out.view(np.uint64),
                                                   fallback, _POW5, _POW10)
        if status != _ERR_FALLBACK_FULL:
            break
        cap = max(4 * cap, nrows * ncols)
    if status != _OK:
        return None, status, (row, col, stop)
    if nfb:
        fb = fallback[:nfb]
        tokens = np.array([bytes(buf[a:b]) for a, b in fb[:, 2:]])
        try:
            with np.errstate(over="ignore"):
                out[fb[:, 0], fb[:, 1]] = tokens.astype(np.float64)
        except ValueError:
            for (r, c, a, b), tok in zip(fb, tokens):
                try:
                    float(tok)
                except ValueError:
                    return None, _ERR_TOKEN, (int(r), int(c), int(b))
            raise
    return out, _OK, (nrows, 0, stop)


# ---------------------------------------------------------------------------------------------
# streaming


class _Stream:
    """Bytes of a plain or gzip file, buffered; tracks the line number of the read position."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.is_file():
            raise ReadError(f"no dump file at {self.path}")
        self._file = open(self.path, "rb")
        magic = self._file.read(2)
        self._file.seek(0)
        self._inflate = zlib.decompressobj(wbits=31) if magic == b"\x1f\x8b" else None
        self.buf = b""
        self.pos = 0
        self.line = 1  # line number of buf[pos]
        self.eof = False
        self.cut = False  # a gzip stream that ends before its end-of-stream marker

    def close(self):
        self._file.close()

    def more(self):
        """Append the next chunk to the buffer; False at the end of the file."""
        if self.eof:
            return False
        chunk = self._read()
        if not chunk:
            self.eof = True
            return False
        self.buf = self.buf[self.pos:] + chunk
        self.pos = 0
        return True

    def _read(self):
        if self._inflate is None:
            return self._file.read(CHUNK_BYTES)
        out = b""
        while not out:
            raw = self._file.read(CHUNK_BYTES // 4)
            if not raw:
                if not self._inflate.eof:
                    self.cut = True
                return self._inflate.flush() if not self._inflate.eof else b""
            try:
                out = self._inflate.decompress(raw)
                while self._inflate.eof and self._inflate.unused_data:
                    # a file of several gzip members (e.g. appended with gzip >>)
                    rest = self._inflate.unused_data
                    self._inflate = zlib.decompressobj(wbits=31)
                    out += self._inflate.decompress(rest)
            except zlib.error as err:
                raise ReadError(f"{self.path}: corrupt gzip data ({err})") from err
        return out

    def readline(self):
        """The next line without its newline; None at the end of the file (or of a cut line)."""
        while True:
            k = self.buf.find(b"\n", self.pos)
            if k >= 0:
                line = self.buf[self.pos:k]
                self.pos = k + 1
                self.line += 1
                return line
            if not self.more():
                return None

    def at_end(self):
        """True if only blank space is left."""
        while True:
            rest = self.buf[self.pos:]
            if rest.strip():
                return False
            self.pos = len(self.buf)
            if not self.more():
                return True

    def lines_ahead(self, n):
        """End offset of the next ``n`` lines in ``buf`` (reading more as needed), or None."""
        arr = np.frombuffer(self.buf, dtype=np.uint8)
        start, need = self.pos, n
        scan = self.pos
        while True:
            if need == 0:
                return scan
            stop, seen = _find_newlines(arr, scan, len(self.buf), need)
            if stop >= 0:
                return stop
            need -= seen
            consumed = len(self.buf) - start
            if not self.more():
                return None
            arr = np.frombuffer(self.buf, dtype=np.uint8)
            start, scan = 0, consumed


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
    label = item[len("ITEM: NUMBER OF "):].strip()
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
    stop = stream.lines_ahead(n)
    if stop is None:
        where = stream.line + stream.buf.count(b"\n", stream.pos)
        raise _Truncated(where, f"the snapshot ends after {where - first_line} of its {n} lines")
    data = None
    if parse:
        arr = np.frombuffer(stream.buf, dtype=np.uint8)
        data, status, (row, col, at) = _parse_rows(arr, stream.pos, stop, n, ncols)
        if status != _OK:
            line = first_line + row
            text = stream.buf[stream.pos:stop].split(b"\n")[row].decode("ascii", "replace").strip()
            if status == _ERR_TOKEN:
                what = f"value {col + 1} is not a number"
            elif status == _ERR_TOO_MANY:
                what = f"more than {ncols} values"
            else:
                what = f"{col} values, {ncols} expected"
            _fail(stream, line, f"{what} in {text[:80]!r}")
    stream.pos = stop
    stream.line += n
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
    stream = _Stream(path)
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
                raise ReadError(msg + " (allow_truncated_tail=True drops it)") from None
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
    stream = _Stream(path)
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
    stream = _Stream(path)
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
            offset_now = stream._file.tell() - len(stream.buf) + stream.pos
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
            chunk = src.read(min(CHUNK_BYTES, left))
            if not chunk:
                break
            dst.write(chunk)
            left -= len(chunk)
    tmp.replace(path)
    return kept
