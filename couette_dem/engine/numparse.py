"""Compiled parsing of whitespace-separated decimal numbers, correctly rounded (for the dump
readers of :mod:`couette_dem.engine.dumps`).

Every value equals ``float(token)`` (round to nearest, ties to even):

* Clinger's fast path when the decimal significand ``w`` is below 2**53 and the power of ten
  ``q`` is in [-22, 22] (two exact doubles, one correctly rounded operation);
* otherwise the Eisel-Lemire algorithm with a 128-bit truncated table of powers of five, as in
  the fast_float library (Lemire, "Number parsing at a gigabyte per second", Softw. Pract.
  Exp. 51, 2021). Mushtak & Lemire, "Fast number parsing without fallback" (Softw. Pract. Exp.
  53, 2023), proved it correctly rounded for every significand of up to 19 digits, so it needs
  no slow path;
* tokens neither handles (more than 19 significant digits, subnormal results, ``nan`` /
  ``inf``) are converted afterwards with numpy's own string cast: they are rare in engine
  output.

A block is parsed in one pass over its bytes, without a Python call per line or per value.
"""

import numba
import numpy as np

OK, ERR_EOF, ERR_TOKEN, ERR_TOO_MANY, ERR_TOO_FEW, ERR_FALLBACK_FULL = range(6)

MESSAGES = {
    ERR_TOKEN: "not a number",
    ERR_TOO_MANY: "more values than columns",
    ERR_TOO_FEW: "fewer values than columns",
    ERR_EOF: "cut short (no newline at its end)",
}

NEWLINE = b"\n"


def _power_of_five_table():
    """High, low 64-bit words of 5**q normalised to 128 bits (truncated), q in [-342, 308]."""
    words = []
    for q in range(-342, 0):
        p = 5**-q
        z = (p - 1).bit_length()  # smallest z with 2**z >= p
        if q >= -27:
            c = 2 ** (z + 127) // p + 1
        else:
            c = 2 ** (2 * z + 128) // p + 1
            while c >= 1 << 128:
                c //= 2
        words.append(c)
    for q in range(309):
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


POW5 = _power_of_five_table()
POW10 = np.array([10.0**k for k in range(23)])
_ASK = np.uint64(0xFFFFFFFFFFFFFFFF)  # not a result of _eisel_lemire: "convert it yourself"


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
        n, w = n + 32, w << np.uint64(32)
    if w < (np.uint64(1) << np.uint64(48)):
        n, w = n + 16, w << np.uint64(16)
    if w < (np.uint64(1) << np.uint64(56)):
        n, w = n + 8, w << np.uint64(8)
    if w < (np.uint64(1) << np.uint64(60)):
        n, w = n + 4, w << np.uint64(4)
    if w < (np.uint64(1) << np.uint64(62)):
        n, w = n + 2, w << np.uint64(2)
    if w < (np.uint64(1) << np.uint64(63)):
        n += 1
    return n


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


@numba.njit(cache=True, inline="always")
def _exponent(buf, pos):
    """Digits of an exponent after 'e' / 'E' and its sign: (pos, value, ok)."""
    esign = 1
    if buf[pos] == 45 or buf[pos] == 43:
        esign = -1 if buf[pos] == 45 else 1
        pos += 1
    start, e = pos, 0
    while 48 <= buf[pos] <= 57:
        if e < 100000:
            e = e * 10 + (buf[pos] - 48)
        pos += 1
    return pos, esign * e, pos > start


@numba.njit(cache=True)
def last_newline(buf, pos, end):
    """Position of the last newline in ``buf[pos:end]``, or -1."""
    k = end - 1
    while k >= pos and buf[k] != 10:
        k -= 1
    return k if k >= pos else -1


@numba.njit(cache=True)
def find_newlines(buf, pos, end, n):
    """Position just past the ``n``-th newline from ``pos``, or -1; and how many were seen."""
    seen = 0
    while pos < end:
        if buf[pos] == 10:
            seen += 1
            if seen == n:
                return pos + 1, seen
        pos += 1
    return -1, seen


@numba.njit(cache=True, inline="always")
def _letters(buf, pos):
    """Position after the ASCII letters at ``pos``."""
    while (65 <= buf[pos] <= 90) or (97 <= buf[pos] <= 122):
        pos += 1
    return pos


@numba.njit(cache=True, inline="always")
def _slow_bits(w, q, pow5):
    """IEEE bits of w * 10**q (w > 0) off Clinger's fast path: infinity above 1e308, Eisel-Lemire
    in range, _ASK below (or for a subnormal result)."""
    if q > 308:
        return np.uint64(0x7FF0000000000000)
    if q < -342:
        return _ASK
    return _eisel_lemire(w, q, pow5)


@numba.njit(cache=True)
def parse_block(buf, pos, end, nrows, ncols, out, bits, fallback, pow5, pow10):
    """Parse ``nrows`` lines of ``ncols`` numbers from ``buf[pos:end]`` into ``out``.

    ``buf[end - 1]`` must be a newline: it stops every scan within a line, so the inner loops
    need no bound checks; if ``end`` comes before ``nrows`` lines, the status is ERR_EOF with the
    number of complete rows. ``bits`` is ``out`` viewed as uint64 (the Eisel-Lemire path writes
    IEEE bits). A number's significand keeps at most 19 significant digits (in ``w``), the others
    shift its power of ten ``q`` (``ndig`` 99 when one of them was not 0: then, as for nan, inf
    and subnormal results, the caller converts the token). Returns (status, pos, row, col,
    n_fallback): the row / column of the offending token on error; the tokens for the caller as
    rows (row, col, start, stop) of ``fallback``.
    """
    nfb = 0
    for row in range(nrows):
        if pos >= end:
            return ERR_EOF, pos, row, 0, nfb
        col = 0
        while True:
            while buf[pos] == 32 or buf[pos] == 9 or buf[pos] == 13:
                pos += 1
            c = buf[pos]
            if c == 10:
                pos += 1
                break
            if col >= ncols:
                return ERR_TOO_MANY, pos, row, col, nfb
            start, neg = pos, c == 45
            pos += 1 if neg or c == 43 else 0
            c = buf[pos]
            w = np.uint64(0)
            ndig = q = seen = 0
            while c == 48:
                seen, pos = seen + 1, pos + 1
                c = buf[pos]
            while 48 <= c <= 57:
                if ndig < 19:
                    w = w * np.uint64(10) + np.uint64(c - 48)
                    ndig += 1
                else:
                    q += 1
                    ndig = 99 if c != 48 else ndig
                seen, pos = seen + 1, pos + 1
                c = buf[pos]
            dot = c == 46
            if dot:
                pos, c = pos + 1, buf[pos + 1]
                while c == 48 and w == np.uint64(0):
                    q, seen, pos = q - 1, seen + 1, pos + 1
                    c = buf[pos]
                while 48 <= c <= 57:
                    if ndig < 19:
                        w = w * np.uint64(10) + np.uint64(c - 48)
                        ndig += 1
                        q -= 1
                    elif c != 48:
                        ndig = 99
                    seen, pos = seen + 1, pos + 1
                    c = buf[pos]
            kind = 2 if ndig == 99 else 0
            if seen == 0:  # nan / inf in any case, as printf writes them: for the caller
                body, pos = pos, _letters(buf, pos)
                if dot or pos == body:
                    return ERR_TOKEN, pos, row, col, nfb
                kind, c = 2, buf[pos]
            elif c == 101 or c == 69:
                pos, e, ok = _exponent(buf, pos + 1)
                if not ok:
                    return ERR_TOKEN, pos, row, col, nfb
                q, c = q + e, buf[pos]
            if not (c == 32 or c == 9 or c == 13 or c == 10):
                return ERR_TOKEN, pos, row, col, nfb
            if kind == 0:
                if w == np.uint64(0):
                    out[row, col] = -0.0 if neg else 0.0
                elif w <= (np.uint64(1) << np.uint64(53)) and -22 <= q <= 22:
                    v = float(w) * pow10[q] if q >= 0 else float(w) / pow10[-q]
                    out[row, col] = -v if neg else v
                else:
                    b = _slow_bits(w, q, pow5)
                    if b == _ASK:
                        kind = 2
                    else:
                        bits[row, col] = (b | (np.uint64(1) << np.uint64(63))) if neg else b
            if kind == 2:
                if nfb == fallback.shape[0]:
                    return ERR_FALLBACK_FULL, pos, row, col, nfb
                fallback[nfb, 0], fallback[nfb, 1], fallback[nfb, 2], fallback[nfb, 3] = row, col, start, pos
                nfb += 1
            col += 1
        if col != ncols:
            return ERR_TOO_FEW, pos, row, col, nfb
    return OK, pos, nrows, 0, nfb


def parse_rows(buf, pos, end, nrows, ncols):
    """(data, status, (row, col, pos)) of a block ending with a newline; converts the tokens
    the kernel hands back with numpy's string cast."""
    out = np.empty((nrows, ncols), dtype=np.float64)
    cap = 1024
    while True:
        fallback = np.empty((cap, 4), dtype=np.int64)
        status, stop, row, col, nfb = parse_block(
            buf, pos, end, nrows, ncols, out, out.view(np.uint64), fallback, POW5, POW10
        )
        if status != ERR_FALLBACK_FULL:
            break
        cap = max(4 * cap, nrows * ncols)
    if status != OK:
        return None, status, (row, col, stop)
    if nfb:
        fb = fallback[:nfb]
        tokens = np.array([bytes(buf[a:b]) for a, b in fb[:, 2:]])
        try:
            with np.errstate(over="ignore"):
                out[fb[:, 0], fb[:, 1]] = tokens.astype(np.float64)
        except ValueError:
            for (r, c, _, b), tok in zip(fb, tokens):
                try:
                    float(tok)
                except ValueError:
                    return None, ERR_TOKEN, (int(r), int(c), int(b))
            raise
    return out, OK, (nrows, 0, stop)


def parse_numbers(text, ncols):
    """Parse whitespace-separated numbers, ``ncols`` a line, into a float64 array.

    Parameters
    ----------
    text : bytes or str
        Whole lines, each ending with a newline.
    ncols : int

    Returns
    -------
    numpy.ndarray of shape (n_lines, ncols); every value equals ``float(token)``.

    Raises
    ------
    ValueError
        On a token that is not a number, a line with another number of values, or a last line
        without its newline.
    """
    raw = text.encode() if isinstance(text, str) else bytes(text)
    end = raw.rfind(NEWLINE) + 1
    if raw[end:].strip():
        raise ValueError(f"line {raw.count(NEWLINE) + 1}: {MESSAGES[ERR_EOF]}")
    buf = np.frombuffer(raw, dtype=np.uint8)
    data, status, where = parse_rows(buf, 0, end, raw.count(NEWLINE), ncols)
    if status != OK:
        raise ValueError(f"line {where[0] + 1}: {MESSAGES[status]}")
    return data
