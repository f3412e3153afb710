"""Readers of measured recordings and value columns: good files and broken ones."""

import gzip
from pathlib import Path

import numpy as np
import pytest

from couette_dem.analysis.torque.recordings import read_recording, read_values
from couette_dem.common.errors import InputDataError

DATA = Path(__file__).parents[2] / "data" / "analysis"


def test_units_comments_and_semicolons():
    data = read_recording(DATA / "units_semicolon.csv")
    assert set(data) == {"time", "theta", "deflection"}
    np.testing.assert_array_equal(data["time"], [0.0, 0.001, 0.002])
    np.testing.assert_array_equal(data["deflection"], [0.0, 0.009, 0.018])


def test_gzip_round_trip(tmp_path):
    t = np.arange(100) * 1e-3
    theta = 0.01 * t**2
    path = tmp_path / "rec.csv.gz"
    with gzip.open(path, "wt") as fh:
        fh.write("time,theta\n")
        np.savetxt(fh, np.column_stack([t, theta]), delimiter=",", fmt="%.17g")
    data = read_recording(path)
    assert "deflection" not in data
    np.testing.assert_array_equal(data["theta"], theta)


def test_numpy_savetxt_header_is_read(tmp_path):
    """numpy.savetxt writes its header as a comment ('# time,theta,deflection')."""
    t = np.arange(1, 6) * 1e-3
    path = tmp_path / "rec.csv"
    np.savetxt(path, np.column_stack([t, 0.1 * t, 0.2 * t]), delimiter=",", header="time,theta,deflection", fmt="%.17g")
    assert path.read_text().startswith("# time,theta,deflection")
    data = read_recording(path)
    np.testing.assert_array_equal(data["time"], t)
    np.testing.assert_array_equal(data["deflection"], 0.2 * t)
    values = tmp_path / "values.txt"
    np.savetxt(values, np.column_stack([t, 2 * t]), header="a b")
    np.testing.assert_array_equal(read_values(values, column="b"), 2 * t)
    # only the comment right above the data can be the header; here it is not one
    other = tmp_path / "other.csv"
    other.write_text("# time,theta\n# recorded on bench 2\n0.001,0.0\n0.002,0.1\n")
    with pytest.raises(InputDataError, match="line 3: no header"):
        read_recording(other)
    numbers = tmp_path / "numbers.csv"
    numbers.write_text("# 1,2\n0.001,0.0\n0.002,0.1\n")
    with pytest.raises(InputDataError, match="no header"):
        read_recording(numbers)


@pytest.mark.parametrize(
    "name, fragments",
    [
        ("empty.csv", ["empty.csv", "empty file"]),
        ("header_only.csv", ["header only"]),
        ("missing_theta.csv", ["missing column 'theta'"]),
        ("nonmonotonic_time.csv", ["line 4", "'time'", "increase strictly"]),
        ("nan_theta.csv", ["line 3", "'theta'", "nan"]),
        ("text_cell.csv", ["line 4", "'theta'", "'abc' is not a number"]),
        ("ragged.csv", ["line 3", "3 fields"]),
        ("no_header.csv", ["line 1", "no header"]),
        ("does_not_exist.csv", ["no such file"]),
    ],
)
def test_broken_recordings(name, fragments):
    with pytest.raises(InputDataError) as info:
        read_recording(DATA / name)
    msg = str(info.value)
    assert name in msg
    for fragment in fragments:
        assert fragment in msg


def test_values_text_and_npy(tmp_path):
    np.testing.assert_array_equal(read_values(DATA / "few_values.txt"), [1.1, 1.3, 0.9])
    np.testing.assert_array_equal(read_values(DATA / "two_columns.csv", column="f_d"), [0.55, 0.56])
    np.testing.assert_array_equal(read_values(DATA / "two_columns.csv", column=0), [0.70, 0.71])
    arr = np.linspace(0.5, 1.5, 7)
    np.save(tmp_path / "v.npy", arr)
    np.testing.assert_array_equal(read_values(tmp_path / "v.npy"), arr)
    np.save(tmp_path / "m.npy", np.column_stack([arr, 2 * arr]))
    np.testing.assert_array_equal(read_values(tmp_path / "m.npy", column=1), 2 * arr)


@pytest.mark.parametrize(
    "name, column, fragments",
    [
        ("two_columns.csv", None, ["several columns", "f_s", "--column"]),
        ("two_columns.csv", "f_x", ["no column 'f_x'"]),
        ("two_columns.csv", 5, ["out of range"]),
        ("values_nan.txt", None, ["line 5", "nan"]),
        ("empty.csv", None, ["empty file"]),
    ],
)
def test_broken_values(name, column, fragments):
    with pytest.raises(InputDataError) as info:
        read_values(DATA / name, column=column)
    for fragment in [name, *fragments]:
        assert fragment in str(info.value)


def test_broken_npy(tmp_path):
    (tmp_path / "bad.npy").write_bytes(b"not an array")
    with pytest.raises(InputDataError, match="bad.npy: not a readable"):
        read_values(tmp_path / "bad.npy")
    np.save(tmp_path / "nan.npy", np.array([1.0, np.nan]))
    with pytest.raises(InputDataError, match="first at index 1"):
        read_values(tmp_path / "nan.npy")
