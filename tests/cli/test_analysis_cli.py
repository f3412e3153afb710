"""The ``analyze``, ``analyze-trace`` and ``fit`` commands, good and bad input."""

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

from couette_dem.analysis import storage
from couette_dem.cli import main
from tests.analysis.torque.test_analysis import F_K, F_S, PLATE, spring_block

DATA = Path(__file__).parents[1] / "data" / "analysis"
OMEGA0 = PLATE["drive_omega"]
PLATE_ARGS = ["--inertia", "0.03", "--spring-constant", "2.0", "--omega", str(OMEGA0)]


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A 1 kHz CSV recording of 4 slips, angle only (deflection derived)."""
    t, theta, friction, _ = spring_block(4, seed=2)
    path = tmp_path_factory.mktemp("rec") / "recording.csv"
    np.savetxt(path, np.column_stack([t, theta]), delimiter=",", header="time,theta", comments="", fmt="%.7f")
    return path, (t, theta, friction)


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_fit_json_and_table(tmp_path, capsys):
    values = sps.lognorm(0.5, loc=0.3, scale=0.33).rvs(400, random_state=1)
    path = tmp_path / "values.txt"
    np.savetxt(path, values)
    code, out, err = run(capsys, "fit", str(path), "--json", "--bootstrap", "30")
    assert code == 0, err
    res = json.loads(out)
    assert res["preferred"] == "lognormal"
    assert res["n_samples"] == 400
    assert res["lognormal"]["sigma"] == pytest.approx(0.5, rel=0.2)
    assert set(res["lognormal"]["ci"]) == {"sigma", "f0", "fbar", "skewness"}
    assert {"mean", "std", "ks_pvalue"} <= set(res["gaussian"])
    code, out, _ = run(capsys, "fit", str(path), "--bootstrap", "0", "--plot", str(tmp_path / "fit.png"))
    assert code == 0
    assert "shape" in out and "lognormal" in out
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # signed reaction torques (all <= 0) are fitted as magnitudes, and the output says so
    np.savetxt(tmp_path / "signed.txt", -values)
    code, out, _ = run(capsys, "fit", str(tmp_path / "signed.txt"), "--json", "--bootstrap", "0")
    signed = json.loads(out)
    assert signed["values"].startswith("magnitudes")
    assert signed["lognormal"]["sigma"] == pytest.approx(res["lognormal"]["sigma"])


def test_analyze_trace_json(recording, tmp_path, capsys):
    path, _ = recording
    png = tmp_path / "fr.png"
    code, out, err = run(
        capsys, "analyze-trace", str(path), *PLATE_ARGS, "--json", "--bootstrap", "20", "--plot", str(png)
    )
    assert code == 0, err
    res = json.loads(out)
    assert res["n_slips"] == 4
    assert res["deflection_source"] == "omega0*t - theta"
    assert res["static_torque"]["mean"] == pytest.approx(F_S, rel=0.02)
    assert res["dynamic_torque"]["mean"] == pytest.approx(F_K, rel=0.02)
    for key in ("mean", "std", "skewness"):
        assert key in res["reaction_torque"]
    assert res["preferred"] in ("lognormal", "gaussian", "undecided")
    assert res["evidence"]["decision_effective_sample_size"] <= res["n_fit"]
    assert "reconstruction" not in res
    assert png.stat().st_size > 1000


def test_analyze_run_dir_matches_analyze_trace(recording, tmp_path, capsys):
    path, (_, _, friction) = recording
    t, theta = np.loadtxt(path, delimiter=",", skiprows=1).T  # the rounded values of the CSV
    deflection = OMEGA0 * t - theta
    data = {
        "time": t,
        "theta": theta,
        "omega": np.gradient(theta, t),
        "deflection": deflection,
        "spring_torque": 2.0 * deflection,
        "contact_torque": friction,
        "plate_height": np.zeros_like(t),
    }
    attrs = {"moment_of_inertia": 0.03, "spring_constant": 2.0, "drive_omega": OMEGA0, "sample_rate": 1000.0}
    storage.write_trace(tmp_path / "trace.h5", data, attrs)
    code, out, err = run(capsys, "analyze", str(tmp_path), "--json", "--bootstrap", "20")
    assert code == 0, err
    from_run = json.loads(out)
    assert from_run["reconstruction"]["correlation"] > 0.98
    code, out, _ = run(capsys, "analyze-trace", str(path), *PLATE_ARGS, "--json", "--bootstrap", "20")
    from_csv = json.loads(out)
    assert from_run["n_slips"] == from_csv["n_slips"] == 4
    assert from_run["lognormal"] == from_csv["lognormal"]
    code, out, _ = run(capsys, "analyze", str(tmp_path), "--bootstrap", "0")
    assert code == 0 and "slips" in out and "eq. 1 vs contact torque" in out
    # --skip: the first slip of the recording is left out, by both commands alike
    code, out, _ = run(capsys, "analyze", str(tmp_path), "--json", "--bootstrap", "0", "--skip", "3")
    later = json.loads(out)
    code, out, _ = run(capsys, "analyze-trace", str(path), *PLATE_ARGS, "--json", "--bootstrap", "0", "--skip", "3")
    assert json.loads(out)["n_slips"] == later["n_slips"] < 4
    assert later["skipped_s"] == 3.0 and later["n_samples"] == int(np.count_nonzero(t >= t[0] + 3))


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["analyze-trace", str(DATA / "empty.csv"), *PLATE_ARGS], "empty file"),
        (["analyze-trace", str(DATA / "missing_theta.csv"), *PLATE_ARGS], "missing column 'theta'"),
        (["analyze-trace", str(DATA / "nonmonotonic_time.csv"), *PLATE_ARGS], "line 4"),
        (["analyze-trace", str(DATA / "nan_theta.csv"), *PLATE_ARGS], "line 3, column 'theta'"),
        (["analyze-trace", str(DATA / "units_semicolon.csv"), *PLATE_ARGS], "too few samples"),
        (
            [
                "analyze-trace",
                str(DATA / "units_semicolon.csv"),
                "--inertia",
                "0.03",
                "--spring-constant",
                "-2",
                "--omega",
                "0.03",
            ],
            "--spring-constant: -2.0 is invalid",
        ),
        (["fit", str(DATA / "few_values.txt")], "too few samples for a fit"),
        (["fit", str(DATA / "values_nan.txt")], "line 5"),
        (["fit", str(DATA / "two_columns.csv")], "--column"),
        (["fit", str(DATA / "empty.csv")], "empty file"),
        (["analyze", str(DATA / "no_such_run")], "no trace file"),
        (["analyze-trace", str(DATA / "units_semicolon.csv"), *PLATE_ARGS, "--skip", "-1"], "--skip: -1.0 is invalid"),
    ],
)
def test_bad_input_exits_2_with_one_line(argv, fragment, capsys):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"couette-dem {argv[0]}: error:")
    assert fragment in lines[0]
    assert "Traceback" not in err


def test_analyze_run_with_nan(tmp_path, capsys):
    t = np.arange(0.0, 1.0, 1e-3)
    data = {k: np.zeros_like(t) for k in storage.TRACE_DATASETS}
    data["time"] = t
    data["theta"][10] = np.nan
    attrs = {"moment_of_inertia": 0.03, "spring_constant": 2.0, "drive_omega": 0.03, "sample_rate": 1000.0}
    storage.write_trace(tmp_path / "trace.h5", data, attrs)
    code, _, err = run(capsys, "analyze", str(tmp_path))
    assert code == 2
    assert str(tmp_path) in err and "'theta'" in err and "NaN" in err
