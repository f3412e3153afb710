"""Sweeps over omega0 x kappa, with the real engine on grainless scenes (seconds each): every
point is checked against the analytic torsional oscillator."""

import json
import math

import numpy as np
import pytest

from couette_dem.analysis import storage
from couette_dem.analysis.torque import checks
from couette_dem.cli import main
from couette_dem.common.errors import ConfigError, OutputExistsError
from couette_dem.studies.sweep import point_name, run_sweep

from . import scenes

BASE = {k: dict(v) for k, v in scenes.CALIBRATION.items()}
BASE["run"]["measure_time"] = 0.8
OMEGAS = [0.05, 0.1]
KAPPAS = [0.15, 0.6]


@pytest.mark.engine
def test_sweep_points_match_the_oscillator_and_jobs_do_not_matter(tmp_path):
    rows = run_sweep(BASE, OMEGAS, KAPPAS, tmp_path / "a", jobs=2, bootstrap=0)
    assert [r["point"] for r in rows] == [point_name(w, k) for w in OMEGAS for k in KAPPAS]
    inertia = BASE["plate"]["moment_of_inertia"]
    for row in rows:
        tr = storage.read_trace(tmp_path / "a" / row["point"])
        assert tr.attrs["drive_omega"] == row["omega"] and tr.attrs["spring_constant"] == row["spring_constant"]
        fig = checks.oscillator_figures(tr["time"], tr["deflection"], inertia, row["spring_constant"], row["omega"])
        assert abs(fig["period_relative_error"]) < 0.01
        # amplitude omega0 sqrt(I/kappa): the drive of this point, not of the base scene
        amp = np.max(np.abs(tr["deflection"]))
        assert amp == pytest.approx(row["omega"] * math.sqrt(inertia / row["spring_constant"]), rel=0.01)
    table = json.loads((tmp_path / "a" / "sweep.json").read_text())
    assert table["units"]["mean_torque"] == "N m" and len(table["points"]) == 4
    assert (tmp_path / "a" / "sweep.csv").read_text().count("\n") == 5
    assert (tmp_path / "a" / "sweep.png").stat().st_size > 0
    # one job at a time gives the same traces: the serial engine is deterministic
    run_sweep(BASE, OMEGAS[:1], KAPPAS, tmp_path / "b", jobs=1, bootstrap=0, plot=False)
    for k in KAPPAS:
        name = point_name(OMEGAS[0], k)
        a = storage.read_trace(tmp_path / "a" / name)["deflection"]
        b = storage.read_trace(tmp_path / "b" / name)["deflection"]
        assert np.array_equal(a, b)


@pytest.mark.engine
def test_resume_keeps_finished_points(tmp_path):
    out = tmp_path / "s"
    run_sweep(BASE, OMEGAS[:1], KAPPAS, out, bootstrap=0, plot=False)
    kept = out / point_name(OMEGAS[0], KAPPAS[0]) / "trace.h5"
    stamp = kept.stat().st_mtime_ns
    gone = out / point_name(OMEGAS[0], KAPPAS[1])
    for p in sorted(gone.rglob("*"), reverse=True):
        p.unlink() if p.is_file() else p.rmdir()
    gone.rmdir()
    rows = run_sweep(BASE, OMEGAS[:1], KAPPAS, out, resume=True, bootstrap=0, plot=False)
    assert kept.stat().st_mtime_ns == stamp  # not run again
    assert (gone / "trace.h5").is_file() and len(rows) == 2


def test_bad_point_refused_before_anything_is_written(tmp_path):
    with pytest.raises(ConfigError) as err:
        run_sweep(BASE, [0.05], [0.15, 0.0], tmp_path / "s")
    assert "sweep point w0.05_k0: drive.spring_constant" in str(err.value) and "> 0" in str(err.value)
    assert not (tmp_path / "s").exists()
    with pytest.raises(ConfigError, match="--jobs"):
        run_sweep(BASE, [0.05], [0.15], tmp_path / "s", jobs=0)
    with pytest.raises(ConfigError, match="distinct"):
        run_sweep(BASE, [0.05, 0.05], [0.15], tmp_path / "s")
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "notes.txt").write_text("keep")
    with pytest.raises(OutputExistsError):
        run_sweep(BASE, [0.05], [0.15], tmp_path / "s")
    with pytest.raises(OutputExistsError, match="not a couette_dem sweep folder"):
        run_sweep(BASE, [0.05], [0.15], tmp_path / "s", force=True)
    assert (tmp_path / "s" / "notes.txt").read_text() == "keep"


def test_sweep_cli_errors(tmp_path, capsys):
    path = scenes.write(tmp_path, BASE)
    rc = main(["sweep", str(path), "--omega", "0.05", "--spring-constant", "-1", "--out", str(tmp_path / "o")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "drive.spring_constant" in err and "-1.0" in err and "> 0" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.engine
def test_dask_scheduler_gives_the_same_traces(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        rows = run_sweep(
            BASE, OMEGAS[:1], KAPPAS, tmp_path / "d", scheduler=cluster.scheduler_address, bootstrap=0, plot=False
        )
    run_sweep(BASE, OMEGAS[:1], KAPPAS, tmp_path / "l", bootstrap=0, plot=False)
    assert [r["point"] for r in rows] == [point_name(OMEGAS[0], k) for k in KAPPAS]
    for row in rows:
        a = storage.read_trace(tmp_path / "d" / row["point"])["deflection"]
        b = storage.read_trace(tmp_path / "l" / row["point"])["deflection"]
        assert np.array_equal(a, b)


def test_a_rows_rigidity_is_absent_where_the_shape_is_not_a_resolved_lognormal():
    """A sliding plate with white Gaussian torque noise: its log-normal fit sits at (or near)
    the Gaussian limit, f0 ~ -1e4 N m. The row carries no f0 and says why."""
    from couette_dem.analysis.torque import analyze as analysis
    from couette_dem.scene import config
    from couette_dem.studies.sweep import _row

    rng = np.random.default_rng(12)
    t = np.arange(0.0, 20.0, 1e-3)
    deflection = 0.3 + 0.01 * rng.standard_normal(t.size)
    result = analysis.analyze_arrays(
        t, 0.5 * t - deflection, deflection, inertia=0.0, spring_constant=2.0, drive_omega=0.5, bootstrap=50, window=7
    )
    assert result["preferred"] == "gaussian"
    row = _row("p", config.scene_from_dict(BASE), result, 1.0)
    assert row["lognormal_f0"] is None
    assert "gaussian" in row["f0_absent"]
    assert row["effective_sample_size"] == pytest.approx(result["n_fit"], rel=0.1)
