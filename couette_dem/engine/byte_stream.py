"""Bytes of a plain or gzip file, read in chunks into one reused numpy buffer, for the streamed
dump reader (:mod:`couette_dem.engine.dumps`), which parses them with
:mod:`couette_dem.engine.numparse`; the stream keeps the line number of its read position, so
that every error names the line.
"""

import zlib
from pathlib import Path

import numpy as np

from couette_dem.common.errors import ReadError
from couette_dem.engine import numparse

#: bytes read from the file (or produced by the decompressor) at a time
CHUNK_BYTES = 1 << 22


class ByteStream:
    """Bytes of a plain or gzip file in a reused numpy buffer (``arr[pos:stop]`` not read yet);
    tracks the line number of the read position."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.is_file():
            raise ReadError(f"no dump file at {self.path}")
        self._file = open(self.path, "rb")
        magic = self._file.read(2)
        self._file.seek(0)
        self._inflate = zlib.decompressobj(wbits=31) if magic == b"\x1f\x8b" else None
        self.arr = np.empty(0, dtype=np.uint8)
        self.pos = self.stop = 0
        self.line = 1  # line number of arr[pos]
        self.eof = False
        self.cut = False  # a gzip stream that ends before its end-of-stream marker
        self.line_bytes = 100.0  # bytes per data line of the last block (a guess at first)

    def close(self):
        self._file.close()

    def offset(self):
        """File offset of ``arr[pos]`` (plain files)."""
        return self._file.tell() - (self.stop - self.pos)

    def more(self, at_least=0):
        """Move the unread bytes to the front and read at least ``at_least`` more (one chunk at
        least), file permitting; False at the end of the file."""
        if self.eof:
            return False
        rest = self.stop - self.pos
        want = max(CHUNK_BYTES, at_least)
        if self.arr.size < rest + want:
            grown = np.empty(rest + want, dtype=np.uint8)
            grown[:rest] = self.arr[self.pos : self.stop]
            self.arr = grown
        elif rest:
            self.arr[:rest] = self.arr[self.pos : self.stop].copy()
        self.pos, self.stop = 0, rest
        got = self._fill(self.stop + want)
        if not got:
            self.eof = True
        return got > 0

    def _fill(self, upto):
        """Read into ``arr[stop:upto]``; the number of bytes read (0 at the end)."""
        view = memoryview(self.arr)
        start = self.stop
        while self.stop < upto:
            if self._inflate is None:
                n = self._file.readinto(view[self.stop : upto])
            else:
                chunk = self._inflate_some(upto - self.stop)
                n = len(chunk)
                if n > upto - self.stop:  # keep all of it: grow
                    del view
                    self.arr = np.concatenate([self.arr[: self.stop], np.zeros(n, np.uint8)])
                    view = memoryview(self.arr)
                    upto = self.stop + n
                self.arr[self.stop : self.stop + n] = np.frombuffer(chunk, dtype=np.uint8)
            if not n:
                break
            self.stop += n
        return self.stop - start

    def _inflate_some(self, size):
        out = b""
        while not out:
            raw = self._file.read(max(1, size // 4))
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
            k, _ = numparse.find_newlines(self.arr, self.pos, self.stop, 1)
            if k >= 0:
                line = self.arr[self.pos : k - 1].tobytes()
                self.pos = k
                self.line += 1
                return line
            if not self.more():
                return None

    def at_end(self):
        """True if only blank space is left."""
        while True:
            rest = self.arr[self.pos : self.stop]
            if np.any((rest != 32) & (rest != 10) & (rest != 9) & (rest != 13)):
                return False
            self.pos = self.stop
            if not self.more():
                return True

    def newlines_left(self):
        """Newlines in the unread bytes."""
        return int(np.count_nonzero(self.arr[self.pos : self.stop] == 10))

    def lines_ahead(self, n):
        """Offset in ``arr`` just after the next ``n`` lines (reading more as needed), or None."""
        need, scan = n, self.pos
        while need:
            stop, seen = numparse.find_newlines(self.arr, scan, self.stop, need)
            if stop >= 0:
                return stop
            need -= seen
            done = self.stop - self.pos
            if not self.more():
                return None
            scan = self.pos + done
        return scan
