"""The ``fbm`` and ``fbm-bench`` commands and the Fig. 3 table (what scripts/fbm_figure3.py writes)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from couette_dem.cli import main
from couette_dem.common.errors import CouetteError
from couette_dem.fbm import run_bundles
from couette_dem.fbm.figure import FIGURE3_FAMILIES, figure3, format_table, table_rows


def test_fbm_json_keys_and_values(capsys):
    assert (
        main(
            [
                "fbm",
                "--fibers",
                "100",
                "--bundles",
                "3000",
                "--thresholds",
                "weibull:shape=1.5",
                "--sharing",
                "random",
                "--seed",
                "7",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    for key in ("mean", "std", "skewness"):
        assert key in out["strength"]
    for key in ("sigma", "f0", "fbar", "ks_pvalue"):
        assert key in out["lognormal"]
    assert out["preferred"] in ("lognormal", "gaussian")
    assert set(out["load_tail"]) >= {"rate", "beta"}
    assert "exponent" in out["bursts"]
    assert out["elapsed_s"] > 0
    # the command reports the library's numbers
    res = run_bundles(100, 3000, "weibull:shape=1.5", "random", 7)
    assert out["strength"]["mean"] == pytest.approx(res.strength.mean(), rel=1e-12)


def test_fbm_equal_sharing_text(capsys):
    assert main(["fbm", "--fibers", "50", "--bundles", "500", "--thresholds", "uniform", "--sharing", "equal"]) == 0
    text = capsys.readouterr().out
    assert "equal sharing, N = 50" in text and "strength S/N" in text


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--fibers", "1"], ["--fibers: 1 is invalid", ">= 2"]),
        (["--thresholds", "cauchy"], ["unknown family", "weibull"]),
        (["--thresholds", "weibull:scale=-2"], ["weibull.scale", "> 0"]),
        (["--thresholds", "gumbel:loc=1,width=2"], ["width", "scale"]),
        (["--bundles", "0"], ["--bundles: 0 is invalid", ">= 1"]),
    ],
)
def test_fbm_bad_arguments_exit_2_with_message(capsys, argv, words):
    assert main(["fbm", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("couette-dem fbm: error:")
    for w in words:
        assert w in err


def test_fbm_bench_reports_ratio_and_machine(capsys):
    assert (
        main(
            [
                "fbm-bench",
                "--bundles",
                "2000",
                "--python-bundles",
                "20",
                "--repeats",
                "1",
                "--els-bundles",
                "2000",
                "--sizes",
                "50",
                "3000",
                "--scan-max",
                "50",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["agree"] is True
    assert out["ratio"] > 10  # the compiled kernel beats the plain loop by far
    # the machine is this one, and the figures are consistent with one another
    assert out["machine"]["cpu_count"] == os.cpu_count()
    assert out["els_fibers"] == 2000 * out["fibers"]
    assert out["ratio"] == pytest.approx(out["rfbm_kernel_bundles_per_s"] / out["python_bundles_per_s"])
    assert out["time_1e6_bundles_s"] == pytest.approx(1e6 / out["rfbm_run_bundles_per_s"])
    small, large = out["kernel_sizes"]  # the two kernels side by side where the scan is timed, the heap alone above
    assert (small["fibers"], small["agree"], small["auto"]) == (50, True, "scan")
    assert small["ratio"] == pytest.approx(small["heap_bundles_per_s"] / small["scan_bundles_per_s"])
    assert (large["fibers"], large["scan_bundles_per_s"], large["auto"]) == (3000, None, "heap")
    assert large["heap_bundles_per_s"] > 0


def test_figure3_rows_table_and_figure(tmp_path):
    """What ``scripts/fbm_figure3.py`` prints and writes: the figure, the table as JSON (the
    rows without their arrays) and as text; a bad threshold family is refused before any run."""
    png = tmp_path / "f.png"
    rows = figure3(100, 1500, FIGURE3_FAMILIES, seed=2003, png=png)
    assert png.exists()
    table = json.loads(json.dumps(table_rows(rows)))
    assert len(table) == 4 and all("tail_beta" in r and "preferred" in r for r in table)
    assert all("strength" not in r and "loads" not in r for r in table)
    assert "preferred" in format_table(rows)
    with pytest.raises(CouetteError, match="shape"):
        figure3(100, 1500, ["weibull:shape=-1"], seed=2003, png=png)


def _fresh_cache_env(cache):
    """This environment with numba's cache in the folder ``cache`` (a process of its own reads it)."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["NUMBA_CACHE_DIR"] = str(cache)
    return env


def _couette(argv, env):
    done = subprocess.run([sys.executable, "-m", "couette_dem", *argv], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_fbm_warm_up_fills_the_cache_and_changes_no_result(tmp_path, capsys):
    """The warm-up writes the kernels' cache indexes where numba is told to cache, a run that
    loads them gives what a run in this process gives, and an index older than the sources is
    emptied at import (numba alone would not see a callee in another module change)."""
    env = _fresh_cache_env(tmp_path)
    res = json.loads(_couette(["fbm", "--warm-up", "--json"], env))
    assert res["cache"] and all(Path(c).parent == tmp_path for c in res["cache"])
    names = {p.name.split("-")[0] for p in tmp_path.rglob("*.nbi")}
    expected = {"rfbm_heap._rfbm_rows", "rfbm.rfbm_bundle", "els._cascade_rows", "thresholds._uniform_rows"}
    assert expected | {"healing._heal_kernel"} <= names
    assert res["cached"] == len(names) <= res["kernels"]
    argv = ["fbm", "--fibers", "20", "--bundles", "300", "--bootstrap", "0", "--json"]
    after = json.loads(_couette(argv, env))
    assert main(argv) == 0
    here = json.loads(capsys.readouterr().out)
    after.pop("elapsed_s"), here.pop("elapsed_s")
    assert after == here
    for index in tmp_path.rglob("*.nbi"):
        os.utime(index, (0, 0))
    done = subprocess.run([sys.executable, "-c", "import couette_dem.fbm"], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert all(index.stat().st_mtime > 0 for index in tmp_path.rglob("*.nbi"))


def test_kernel_dependencies_follow_the_calls():
    from couette_dem.fbm import els, healing, rfbm, rfbm_heap, thresholds
    from couette_dem.fbm.warmup import dependencies, kernels

    assert dependencies(rfbm) == {rfbm, thresholds}
    assert dependencies(rfbm_heap) == {rfbm_heap, rfbm, thresholds}
    assert dependencies(healing) == {healing, rfbm, thresholds}
    assert dependencies(els) == {els}
    assert rfbm.rfbm_bundle in kernels([rfbm]) and thresholds.uniform_at not in kernels([rfbm])
