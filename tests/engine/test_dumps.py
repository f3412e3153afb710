"""Dump readers (couette_dem.engine.dumps) on small real LIGGGHTS files (tests/data/contacts, see its
README) and on their truncated, malformed and compressed versions."""

import gzip
import random

import numpy as np
import pytest

from couette_dem.common.errors import ReadError
from couette_dem.engine import byte_stream, dumps, numparse
from tests.analysis.contacts.test_contacts import DATA

CONTACTS = DATA / "contacts.dump"


def _reference(path):
    """An independent parse: every token through Python's float, line by line."""
    lines = path.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        assert lines[i] == "ITEM: TIMESTEP"
        step, n = int(lines[i + 1]), int(lines[i + 3])
        box = [[float(v) for v in lines[i + 5 + k].split()[:2]] for k in range(3)]
        cols = lines[i + 8].split()[2:]
        rows = [[float(v) for v in ln.split()] for ln in lines[i + 9 : i + 9 + n]]
        out.append((step, cols, np.array(rows).reshape(n, len(cols)), np.array(box)))
        i += 9 + n
    return out


def _bits(a):
    return np.ascontiguousarray(a).view(np.uint64)


def test_real_local_dump_equals_float_of_every_token():
    snaps = dumps.read_snapshots(CONTACTS)
    ref = _reference(CONTACTS)
    assert [s.step for s in snaps] == [r[0] for r in ref] == [16520, 17700, 18880]
    assert [len(s) for s in snaps] == [597, 602, 610]  # the row count changes
    for s, (_step, cols, data, box) in zip(snaps, ref):
        assert s.kind == "entries"
        assert s.columns == tuple(cols) == tuple(f"c_contacts[{k}]" for k in range(1, 17))
        assert s.data.dtype == np.float64 and s.data.shape == (len(s), 16)
        assert np.array_equal(_bits(s.data), _bits(data))  # bit for bit
        assert np.array_equal(s.box, box) and s.box.shape == (3, 2)
        ids = s["c_contacts[7]"]
        assert np.all(ids == np.rint(ids)) and ids.min() >= 1


def test_real_atoms_dump_and_columns():
    (s,) = dumps.read_snapshots(DATA / "exact_atoms.dump")
    assert s.kind == "atoms" and s.step == 19470
    assert s.columns[:6] == ("id", "type", "radius", "mass", "x", "y")
    assert np.array_equal(s["id"], np.arange(1, len(s) + 1))
    assert set(np.unique(s["type"])) == {1.0, 2.0}
    with pytest.raises(KeyError, match="no column 'vz2'.*columns: id, type, radius"):
        s["vz2"]
    with pytest.raises(AttributeError):
        s.step = 3  # frozen


def test_gzip_is_transparent_whatever_the_name(tmp_path):
    plain = dumps.read_snapshots(CONTACTS)
    packed = dumps.read_snapshots(DATA / "contacts.dump.gz")
    renamed = tmp_path / "contacts.bin"
    renamed.write_bytes((DATA / "contacts.dump.gz").read_bytes())
    for other in (packed, dumps.read_snapshots(renamed)):
        assert [s.step for s in other] == [s.step for s in plain]
        for a, b in zip(plain, other):
            assert np.array_equal(_bits(a.data), _bits(b.data))
    # two gzip members one after the other (gzip >> file) read as one stream
    two = tmp_path / "two.dump.gz"
    two.write_bytes((DATA / "contacts.dump.gz").read_bytes() + gzip.compress(CONTACTS.read_bytes()))
    assert len(dumps.read_snapshots(two)) == 6


def test_streaming_with_tiny_chunks_gives_the_same_arrays(monkeypatch):
    whole = dumps.read_snapshots(CONTACTS)
    for size in (7, 1000, 65536):
        monkeypatch.setattr(byte_stream, "CHUNK_BYTES", size)
        it = dumps.iter_snapshots(CONTACTS)
        first = next(it)  # a generator: one snapshot at a time
        rest = list(it)
        for a, b in zip(whole, [first] + rest):
            assert a.step == b.step and np.array_equal(_bits(a.data), _bits(b.data))
        gz = dumps.read_snapshots(DATA / "contacts.dump.gz")
        assert np.array_equal(_bits(gz[-1].data), _bits(whole[-1].data))


def test_steps_filter_skips_unparsed():
    only = dumps.read_snapshots(CONTACTS, steps=[17700, 99])
    assert [s.step for s in only] == [17700]
    assert dumps.scan_snapshots(CONTACTS) == [(16520, 597), (17700, 602), (18880, 610)]


def test_truncated_file_raises_by_default_and_can_drop_the_tail():
    path = DATA / "contacts_truncated.dump"
    with pytest.raises(ReadError, match=r"contacts_truncated.dump:916: truncated: .*300 of its 602 lines"):
        dumps.read_snapshots(path)
    with pytest.warns(dumps.TruncatedTailWarning, match="contacts_truncated.dump:916"):
        snaps = dumps.read_snapshots(path, allow_truncated_tail=True)
    assert [s.step for s in snaps] == [16520]
    assert np.array_equal(snaps[0].data, dumps.read_snapshots(CONTACTS)[0].data)


def test_cut_inside_the_header_and_a_last_line_without_newline(tmp_path):
    text = CONTACTS.read_bytes()
    second = text.index(b"ITEM: TIMESTEP", 10)
    cut = tmp_path / "cut.dump"
    cut.write_bytes(text[: second + 40])  # inside the second header
    with pytest.raises(ReadError, match="cut.dump:.*truncated"):
        dumps.read_snapshots(cut)
    with pytest.warns(dumps.TruncatedTailWarning):
        assert len(dumps.read_snapshots(cut, allow_truncated_tail=True)) == 1
    # all rows there but the last without its newline: a number may be cut, so it counts as cut
    nonl = tmp_path / "nonl.dump"
    nonl.write_bytes(text.rstrip(b"\n "))
    with pytest.raises(ReadError, match="truncated"):
        dumps.read_snapshots(nonl)


def test_truncated_gzip(tmp_path):
    raw = (DATA / "contacts.dump.gz").read_bytes()
    cut = tmp_path / "cut.dump.gz"
    cut.write_bytes(raw[: int(len(raw) * 0.8)])
    with pytest.raises(ReadError, match="truncated"):
        dumps.read_snapshots(cut)
    with pytest.warns(dumps.TruncatedTailWarning):
        snaps = dumps.read_snapshots(cut, allow_truncated_tail=True)
    assert [s.step for s in snaps] == [16520, 17700]
    bad = tmp_path / "bad.gz"
    bad.write_bytes(raw[:2000] + bytes(200) + raw[2200:])
    with pytest.raises(ReadError, match="bad.gz"):
        dumps.read_snapshots(bad)


def test_malformed_token_is_named_by_line():
    with pytest.raises(ReadError, match=r"contacts_malformed.dump:209: value 10 is not a number in '0.0287"):
        dumps.read_snapshots(DATA / "contacts_malformed.dump")
    # also when the malformed snapshot is the last one (never returned as an array)
    with pytest.raises(ReadError):
        dumps.read_snapshots(DATA / "contacts_malformed.dump", allow_truncated_tail=True)


def _edit(tmp_path, old, new, count=1):
    text = CONTACTS.read_text()
    assert old in text
    path = tmp_path / "edited.dump"
    path.write_text(text.replace(old, new, count))
    return path


def test_row_counts_that_disagree_with_the_header(tmp_path):
    more = _edit(tmp_path, "ITEM: NUMBER OF ENTRIES\n597\n", "ITEM: NUMBER OF ENTRIES\n596\n")
    with pytest.raises(ReadError, match=r"edited.dump:606: expected 'ITEM: TIMESTEP'.*more lines than"):
        dumps.read_snapshots(more)
    fewer = _edit(tmp_path, "ITEM: NUMBER OF ENTRIES\n597\n", "ITEM: NUMBER OF ENTRIES\n598\n")
    with pytest.raises(ReadError, match=r"edited.dump:607: value 1 is not a number in 'ITEM: TIMESTEP'"):
        dumps.read_snapshots(fewer)


def test_wrong_number_of_values_and_bad_headers(tmp_path):
    lines = CONTACTS.read_text().splitlines(keepends=True)
    short = tmp_path / "short.dump"
    lines_short = list(lines)
    lines_short[20] = " ".join(lines[20].split()[:15]) + "\n"
    short.write_text("".join(lines_short))
    with pytest.raises(ReadError, match=r"short.dump:21: 15 values, 16 expected"):
        dumps.read_snapshots(short)
    long = tmp_path / "long.dump"
    lines_long = list(lines)
    lines_long[30] = lines[30].rstrip() + " 1.5\n"
    long.write_text("".join(lines_long))
    with pytest.raises(ReadError, match=r"long.dump:31: more than 16 values"):
        dumps.read_snapshots(long)
    for bad, where in (
        ("ITEM: TIMESTEP\n16520\n", "ITEM: TIMESTEP\nabc\n"),
        ("ITEM: BOX BOUNDS ff ff ff\n", "ITEM: BOX\n"),
        ("ITEM: ENTRIES c_contacts[1]", "ITEM: ATOMS c_contacts[1]"),
    ):
        path = _edit(tmp_path, bad, where)
        with pytest.raises(ReadError, match="edited.dump:[0-9]+: expected"):
            dumps.read_snapshots(path)
    text = tmp_path / "text.txt"
    text.write_text("hello\nworld\n")
    with pytest.raises(ReadError, match=r"text.txt:1: expected 'ITEM: TIMESTEP'"):
        dumps.read_snapshots(text)


def test_empty_missing_and_zero_row_snapshots(tmp_path):
    with pytest.raises(ReadError, match="no dump file at"):
        dumps.read_snapshots(tmp_path / "missing.dump")
    empty = tmp_path / "empty.dump"
    empty.write_text("")
    assert dumps.read_snapshots(empty) == []
    zero = tmp_path / "zero.dump"
    zero.write_text(
        "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ENTRIES\n0\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
        "ITEM: ENTRIES a b\nITEM: TIMESTEP\n6\nITEM: NUMBER OF ENTRIES\n1\n"
        "ITEM: BOX BOUNDS xy xz yz ff ff ff\n0 1 0\n0 1 0\n0 2 0\nITEM: ENTRIES a b\n1 -2e3\n"
    )
    a, b = dumps.read_snapshots(zero)
    assert a.data.shape == (0, 2) and len(a) == 0
    assert b.data.tolist() == [[1.0, -2000.0]] and b.box.tolist() == [[0, 1], [0, 1], [0, 2]]


def test_truncate_dump_for_a_resumed_run(tmp_path):
    path = tmp_path / "c.dump"
    path.write_bytes((DATA / "contacts_truncated.dump").read_bytes())
    assert dumps.truncate_dump(path, 17000) == 1
    assert [s.step for s in dumps.read_snapshots(path)] == [16520]
    path.write_bytes(CONTACTS.read_bytes())
    assert dumps.truncate_dump(path, 17700) == 2
    assert path.read_bytes() == CONTACTS.read_bytes()[: len(path.read_bytes())]
    assert [s.step for s in dumps.read_snapshots(path)] == [16520, 17700]


def test_parser_is_correctly_rounded():
    """Random doubles in several printf formats and random decimal strings (up to 25 digits,
    exponents -350..330): every value equals Python's float of the token, bit for bit."""
    rng = np.random.default_rng(7)
    bits = rng.integers(0, 2**63, size=30000, dtype=np.int64).astype(np.uint64)
    x = bits.view(np.float64)
    x = np.concatenate([x[np.isfinite(x)], rng.normal(size=20000) * 10.0 ** rng.integers(-12, 3, size=20000)])
    for fmt in ("%.17g", "%.15g", "%g", "%.6e", "%.20e"):
        toks = [fmt % v for v in x]
        got = numparse.parse_numbers("\n".join(toks) + "\n", 1)[:, 0]
        assert np.array_equal(_bits(got), _bits(np.array([float(t) for t in toks]))), fmt
    rnd = random.Random(3)
    toks = []
    for _ in range(20000):
        digits = "".join(rnd.choice("0123456789") for _ in range(rnd.randint(1, 25)))
        k = rnd.randint(0, len(digits))
        toks.append(
            rnd.choice(["", "-", "+"])
            + digits[:k]
            + "."
            + digits[k:]
            + (f"e{rnd.randint(-350, 330)}" if rnd.random() < 0.8 else "")
        )
    got = numparse.parse_numbers(" ".join(toks) + "\n", len(toks))[0]
    assert np.array_equal(_bits(got), _bits(np.array([float(t) for t in toks])))
    special = [
        "nan",
        "-inf",
        "inf",
        "-0",
        "1e-400",
        "4.9406564584124654e-324",
        "2.2250738585072011e-308",
        "1.7976931348623159e308",
        "9007199254740993",
        "1e23",
        ".5",
        "5.",
        "-nan",
    ]
    got = numparse.parse_numbers(" ".join(special) + "\n", len(special))[0]
    ref = np.array([float(t) for t in special])
    assert np.array_equal(np.isnan(got), np.isnan(ref))
    ok = ~np.isnan(ref)
    assert np.array_equal(_bits(got[ok]), _bits(ref[ok]))
    for bad in ("1.2.3", "1e", "-", ".", "1,5", "nanx", "0x1p3", "1e5x"):
        with pytest.raises(ValueError, match="line 1"):
            numparse.parse_numbers(bad + "\n", 1)
