"""One record per slip, against exact spring-block traces with a chosen onset and arrest torque
for every slip (tests/spring_block.py): the two ends of the sawtooth that set the sign of the
torque's skew, the stick between slips, the summaries, the CSV and the commands."""

import json
import math

import numpy as np
import pytest

from couette_dem.analysis import storage
from couette_dem.analysis.torque import analyze as analysis
from couette_dem.analysis.torque import slip_records as sr
from couette_dem.analysis.torque import slip_statistics
from couette_dem.cli import main
from couette_dem.common.errors import ReadError
from tests.spring_block import PLATE, paper_like, spring_block_slips, tight_ceiling

OMEGA0 = PLATE["drive_omega"]
KINDS = {"paper_like": paper_like, "tight_ceiling": tight_ceiling}


def analysed(t, theta, **kw):
    res = analysis.analyze_arrays(t, theta, OMEGA0 * t - theta, **PLATE, bootstrap=0, keep_series=True, **kw)
    return res, res["series"]["slip_records"]


@pytest.fixture(scope="module", params=sorted(KINDS))
def kind(request):
    onset, arrest = KINDS[request.param](25, seed=4)
    t, theta, truth = spring_block_slips(onset, arrest, seed=4)
    res, records = analysed(t, theta)
    return request.param, res, records, truth


def test_every_slip_with_both_ends_of_the_sawtooth(kind):
    name, res, rec, truth = kind
    err_s = np.max(np.abs(rec.onset_torque / truth.onset_torque - 1.0))
    err_a = np.max(np.abs(rec.arrest_torque / truth.arrest_torque - 1.0))
    print(f"\n{name}: max relative error f_s {err_s:.2e}, arrest {err_a:.2e}")
    assert len(rec) == res["n_slips"] == truth.onset_torque.size
    assert err_s < 5e-3 and err_a < 1e-2
    np.testing.assert_array_equal(rec.drop, rec.onset_torque - rec.arrest_torque)
    np.testing.assert_allclose(rec.onset_time, truth.onset_time, atol=0.05)
    np.testing.assert_allclose(rec.arrest_time, truth.arrest_time, atol=0.05)
    np.testing.assert_allclose(rec.duration, truth.duration, rtol=0.1)
    np.testing.assert_allclose(rec.slip_angle, truth.slip_angle, rtol=0.02)
    np.testing.assert_allclose(rec.peak_velocity, truth.peak_velocity, rtol=0.05)
    # a pure stick: no creep (the noise of two stick lines, ~1e-4 rad) and no micro-slips
    assert math.isnan(rec.creep_angle[0])
    assert np.max(np.abs(rec.creep_angle[1:])) < 5e-4
    assert rec.micro_slips.sum() == 0


def test_the_spread_ratio_reads_the_skew(kind):
    name, res, _, _ = kind
    ratio = res["slips"]["spread_ratio"]
    skew = res["reaction_torque"]["skewness"]
    if name == "paper_like":
        assert ratio["value"] > 1 and skew > 0 and ratio["skew_expected"].startswith("right")
    else:
        assert ratio["value"] < 1 and skew < 0 and ratio["skew_expected"].startswith("left")
    keys = {"arrest_torque", "drop", "creep_angle", "spread_ratio", "drop_distribution", "micro_slips"}
    assert keys <= set(res["slips"])
    json.dumps({k: v for k, v in res.items() if k != "series"}, allow_nan=False)


def test_summary_intervals_over_the_slips(kind):
    _, _, rec, truth = kind
    s = slip_statistics.summarize_slips(rec, bootstrap=200, seed=1)
    assert s["n_slips"] == 25
    for key in ("onset_torque", "arrest_torque", "drop", "creep_angle"):
        assert set(s[key]) >= {"n", "mean", "std", "skewness", "ci"}
        lo, hi = s[key]["ci"]["mean"]
        assert lo <= s[key]["mean"] <= hi
    assert s["creep_angle"]["n"] == 24  # the first slip has no arrest before it
    lo, hi = s["arrest_torque"]["ci"]["mean"]
    assert lo < truth.arrest_torque.mean() < hi
    lo, hi = s["spread_ratio"]["ci"]
    assert lo <= s["spread_ratio"]["value"] <= hi and (hi < 1 or lo > 1)
    dist = s["drop_distribution"]
    assert dist["n"] == 25 and dist["alpha"] > 1 and dist["xmin"] > 0
    for alt in ("exponential", "lognormal"):
        assert set(dist[alt]) == {"R", "p", "preferred"} and 0 <= dist[alt]["p"] <= 1
    assert dist["preferred"] in ("power_law", "exponential", "lognormal", "undecided")


def test_too_few_drops_for_a_power_law():
    dist = slip_statistics.drop_distribution(np.array([0.1, 0.2, 0.15]))
    assert dist["alpha"] is None and dist["exponential"] is None and dist["n"] == 3
    assert "at least 10" in dist["note"]


def test_creep_while_stuck_is_measured():
    onset, arrest = tight_ceiling(12, seed=2)
    creep = 0.2 * OMEGA0  # rad/s, below v_stick: the plate creeps, it does not slip
    t, theta, truth = spring_block_slips(onset, arrest, creep=creep, seed=2)
    res, rec = analysed(t, theta)
    assert len(rec) == 12 and rec.micro_slips.sum() == 0
    np.testing.assert_allclose(rec.creep_angle[1:], truth.creep_angle[1:], rtol=0.05, atol=5e-4)
    assert np.max(np.abs(rec.onset_torque / truth.onset_torque - 1.0)) < 1e-2
    assert np.max(np.abs(rec.arrest_torque / truth.arrest_torque - 1.0)) < 1e-2
    assert res["slips"]["creep_angle"]["mean"] == pytest.approx(np.nanmean(truth.creep_angle), rel=0.05)


def test_a_burst_in_the_stick_is_a_micro_slip():
    """A smooth step of 0.01 rad over 0.5 s (peak 0.04 rad/s: above v_stick, below v_slip)
    in the middle of the stick before slip 5."""
    onset, arrest = paper_like(8, seed=3)
    t, theta, truth = spring_block_slips(onset, arrest, seed=3)
    mid, size, length = 0.5 * (truth.arrest_time[4] + truth.onset_time[5]), 0.01, 0.5
    s = np.clip((t - mid + length / 2) / length, 0.0, 1.0)
    theta = theta + size * (s - np.sin(2 * np.pi * s) / (2 * np.pi))
    _, rec = analysed(t, theta)
    assert len(rec) == 8
    assert rec.micro_slips.tolist() == [0, 0, 0, 0, 0, 1, 0, 0]
    assert rec.micro_slip_angle[5] == pytest.approx(size, rel=0.3)


def test_csv_round_trip_is_exact(kind, tmp_path):
    _, _, rec, _ = kind
    path = storage.write_slips_csv(tmp_path / "slips.csv", rec)
    head = path.read_text().splitlines()[1]
    assert head.startswith("onset_time [s],onset_torque [N m],")
    back = storage.read_slips_csv(path)
    for name in sr.SLIP_COLUMNS:
        np.testing.assert_array_equal(getattr(back, name), getattr(rec, name))
    assert back.micro_slips.dtype.kind == "i"
    path.write_text(path.read_text().replace(repr(rec.drop[2].item()), "x", 1))
    with pytest.raises(ReadError, match="line 5, column 'drop'"):
        storage.read_slips_csv(path)


@pytest.mark.parametrize(("name", "verdict"), [("paper_like", "lognormal"), ("tight_ceiling", "reflected_lognormal")])
def test_analyze_trace_finds_every_slip_and_the_law_of_each_kind(name, verdict, tmp_path, capsys):
    """``analyze-trace`` on a recording of 60 exact slips: every slip, f_s within 0.5 %, the
    arrest within 1 %, and the verdict of the sawtooth's own skew (variable tops over a tight
    floor: log-normal; a tight ceiling over exponential drops: reflected log-normal)."""
    onset, arrest = KINDS[name](60, seed=6)
    t, theta, truth = spring_block_slips(onset, arrest, seed=6)
    rec_csv, out_csv = tmp_path / "recording.csv", tmp_path / "slips.csv"
    np.savetxt(rec_csv, np.column_stack([t, theta]), delimiter=",", header="time,theta", comments="", fmt="%.9f")
    plate = ["--inertia", "0.03", "--spring-constant", "2.0", "--omega", str(OMEGA0)]
    code = main(["analyze-trace", str(rec_csv), *plate, "--bootstrap", "0", "--json", "--slips", str(out_csv)])
    res = json.loads(capsys.readouterr().out)
    assert code == 0 and res["n_slips"] == 60
    rec = storage.read_slips_csv(out_csv)
    assert np.max(np.abs(rec.onset_torque / truth.onset_torque - 1.0)) < 5e-3
    assert np.max(np.abs(rec.arrest_torque / truth.arrest_torque - 1.0)) < 1e-2
    assert res["preferred"] == verdict
    assert res["skew_sign"]["sign"] != ("negative" if verdict == "lognormal" else "positive")
    bound = res["rigidity"]["f0"] if verdict == "lognormal" else res["ceiling"]["f_max"]
    assert bound is not None


def test_commands_write_the_slips(tmp_path, capsys):
    onset, arrest = paper_like(6, seed=5)
    t, theta, truth = spring_block_slips(onset, arrest, seed=5)
    rec_csv = tmp_path / "recording.csv"
    np.savetxt(rec_csv, np.column_stack([t, theta]), delimiter=",", header="time,theta", comments="", fmt="%.9f")
    out_csv = tmp_path / "out.csv"
    plate = ["--inertia", "0.03", "--spring-constant", "2.0", "--omega", str(OMEGA0)]
    code = main(["analyze-trace", str(rec_csv), *plate, "--bootstrap", "0", "--json", "--slips", str(out_csv)])
    res = json.loads(capsys.readouterr().out)
    assert code == 0 and res["slips_file"] == str(out_csv)
    from_trace = storage.read_slips_csv(out_csv)
    assert len(from_trace) == 6
    np.testing.assert_allclose(from_trace.arrest_torque, truth.arrest_torque, rtol=1e-2)
    # a run folder: analyze RUN_DIR writes RUN_DIR/slips.csv
    deflection = OMEGA0 * t - theta
    data = {
        "time": t,
        "theta": theta,
        "omega": np.gradient(theta, t),
        "deflection": deflection,
        "spring_torque": 2.0 * deflection,
        "contact_torque": -2.0 * deflection,
        "plate_height": np.zeros_like(t),
    }
    attrs = {"moment_of_inertia": 0.03, "spring_constant": 2.0, "drive_omega": OMEGA0, "sample_rate": 1000.0}
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    storage.write_trace(run_dir / "trace.h5", data, attrs)
    assert main(["analyze", str(run_dir), "--bootstrap", "0", "--skip", "0", "--json"]) == 0
    capsys.readouterr()
    from_run = storage.read_slips_csv(run_dir / "slips.csv")
    np.testing.assert_allclose(from_run.onset_torque, from_trace.onset_torque, rtol=1e-6)  # the CSV rounds theta


def test_the_slips_figure_draws_both_ends_and_the_drops(kind, tmp_path):
    """The report's slip figure: a PNG of two panels whose legend states each end's spread."""
    import matplotlib.image as mpimg

    from couette_dem.presentation.slip_figures import plot_slips

    name, res, rec, _ = kind
    path = plot_slips(rec, res["slips"], tmp_path / "slips.png", title=name)
    image = mpimg.imread(path)
    assert image.shape[0] > 300 and image.shape[1] > 700
    assert image[..., :3].std() > 0.05  # not a blank canvas


def test_slips_never_overwrite_the_recording(tmp_path, capsys):
    """``--slips`` (or ``--plot``) naming the recording itself is refused before anything is read
    or written, and the recording is left as it was."""
    onset, arrest = paper_like(4, seed=1)
    t, theta, _ = spring_block_slips(onset, arrest, seed=1)
    rec = tmp_path / "recording.csv"
    np.savetxt(rec, np.column_stack([t, theta]), delimiter=",", header="time,theta", comments="", fmt="%.9f")
    before = rec.read_bytes()
    plate = ["--inertia", "0.03", "--spring-constant", "2.0", "--omega", str(OMEGA0)]
    for flag in ("--slips", "--plot"):
        assert main(["analyze-trace", str(rec), *plate, flag, str(rec)]) == 2
        err = capsys.readouterr().err
        assert flag in err and "overwrite" in err
    assert rec.read_bytes() == before
