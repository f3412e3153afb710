"""The ``fbm`` and ``fbm-bench`` commands and the Fig. 3 script."""

import importlib.util
import json
import os
from pathlib import Path

import pytest

from couette_dem.cli import main
from couette_dem.fbm import run_bundles

ROOT = Path(__file__).resolve().parents[1]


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


def test_figure3_script(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("fbm_figure3", ROOT / "scripts" / "fbm_figure3.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    png, table = tmp_path / "f.png", tmp_path / "t.json"
    assert module.main(["--bundles", "1500", "--out", str(png), "--json", str(table)]) == 0
    assert png.exists()
    rows = json.loads(table.read_text())
    assert len(rows) == 4 and all("tail_beta" in r and "preferred" in r for r in rows)
    assert "preferred" in capsys.readouterr().out
    assert module.main(["--families", "weibull:shape=-1", "--out", str(png)]) == 2
