"""The Performance page is generated, never typed: ``docs/gen_performance.py`` fills each
placeholder of ``docs/templates/performance.md`` with the table of the benchmark's JSON under
``docs/data/bench/`` (headed by its machine, date and command), or with the command that writes
it when the file is absent; every benchmark's ``--result FILE`` writes such a file. No engine runs."""

import importlib.util
import json
from pathlib import Path

import pytest

from couette_dem.bench import record
from couette_dem.cli import main
from couette_dem.common.machine import command_line, describe

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"


def _generator():
    spec = importlib.util.spec_from_file_location("gen_performance", DOCS / "gen_performance.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _engine_result() -> dict:
    return {
        "machine": {
            "processor": "Test CPU 9000",
            "cpu_count": 2,
            "memory_gb": 8.0,
            "os": "Debian GNU/Linux 12 (bookworm)",
            "engine": "LIGGGHTS-PUBLIC 3.8.0",
            "load_average": [0.25, 0.5, 0.5],
        },
        "date": "2026-01-02T03:04:05+00:00",
        "command": "couette-dem bench engine scripts/demo.toml --result docs/data/bench/engine.json",
        "version": "0.1.0",
        "scene": "scripts/demo.toml",
        "n_atoms": 7457,
        "total_steps": 29500,
        "measure_time": 0.5,
        "repeats": 2,
        "by_ranks": [
            {"ranks": 1, "wall_time": 41.7, "atom_steps_per_s": 6.3e6, "ratio": 1.0, "peak_rss_mb": 181.3},
            {"ranks": 2, "wall_time": 23.2, "atom_steps_per_s": 1.14e7, "ratio": 1.8, "peak_rss_mb": 120.0},
        ],
    }


def test_a_benchmark_json_becomes_a_table_headed_by_its_machine_date_and_command(tmp_path):
    gen = _generator()
    bench = tmp_path / "bench"
    bench.mkdir()
    (bench / "engine.json").write_text(json.dumps(_engine_result()))
    template = tmp_path / "performance.md"
    template.write_text("# Performance\n\nProse.\n\n{{ bench engine }}\n\nMore prose.\n")
    page = gen.render(template, bench)
    assert page.startswith("# Performance\n") and gen.NOTICE in page and "Prose." in page and "More prose." in page
    assert "{{" not in page
    head = next(line for line in page.splitlines() if line.startswith("*Measured"))
    for text in ("2026-01-02T03:04:05+00:00", "Test CPU 9000", "2 cores", "8.0 GB", "Debian GNU/Linux 12"):
        assert text in head
    assert "engine LIGGGHTS-PUBLIC 3.8.0" in head and "load average 0.25 at the start" in head
    assert "`couette-dem bench engine scripts/demo.toml --result docs/data/bench/engine.json`" in head
    assert "(couette_dem 0.1.0)" in head
    rows = [line for line in page.splitlines() if line.startswith("| ")]
    assert rows[0] == "| ranks | wall s (median) | atom-steps/s (median) | ratio | peak RSS MB |"
    assert rows[1:] == ["| 1 | 41.7 | 6.3e6 | 1 | 181 |", "| 2 | 23.2 | 1.14e7 | 1.8 | 120 |"]
    assert "7,457 atoms" in page


def test_an_absent_benchmark_json_says_which_command_writes_it(tmp_path):
    gen = _generator()
    template = tmp_path / "performance.md"
    template.write_text(
        "# Performance\n\n{{ bench timestep }}\n\n{{ bench speed_error }}\n\n{{ bench speed_error deck }}\n"
    )
    page = gen.render(template, tmp_path / "no_such_folder")
    command, _ = gen.BENCHMARKS["timestep"]
    assert f"*Not measured yet: `{command}` writes `docs/data/bench/timestep.json`" in page
    assert "--result docs/data/bench/speed_error.json" in page
    assert "*Not measured yet (`docs/data/bench/speed_error.json`, above).*" in page
    assert "|" not in page and "Measured" not in page


def test_every_benchmark_renders_a_sparse_result_and_names_its_own_file():
    gen = _generator()
    for name, (command, render_one) in gen.BENCHMARKS.items():
        assert f"--result docs/data/bench/{name}.json" in command, name
        for part in (None, "presets", "deck", "profile", "static_torques"):
            assert isinstance(render_one({}, part), list), (name, part)


def test_an_unknown_placeholder_is_refused(tmp_path):
    gen = _generator()
    template = tmp_path / "t.md"
    template.write_text("# T\n\n{{ bench no_such_bench }}\n")
    with pytest.raises(ValueError, match="no such benchmark"):
        gen.render(template, tmp_path)


def test_the_template_names_only_known_benchmarks_and_the_page_is_current():
    gen = _generator()
    names = {m.group(1) for m in gen.PLACEHOLDER.finditer(gen.TEMPLATE.read_text())}
    assert names and names <= set(gen.BENCHMARKS)
    assert gen.PAGE.read_text() == gen.render(), (
        "docs/performance.md differs from its template and docs/data/bench/: run `python3 docs/gen_performance.py`"
        " (mkdocs build does it too)"
    )


def test_the_stamp_describes_the_machine_the_date_and_the_command():
    s = record.stamp()
    m = s["machine"]
    assert m["processor"] and m["cpu_count"] and m["os"] and "memory_gb" in m and m["engine"] is None
    assert s["date"].endswith("+00:00") and s["version"] and "command" in s
    assert set(describe()) <= set(m)
    assert command_line(["/usr/bin/couette-dem", "bench", "dumps", "--out", "a b"]) == (
        "couette-dem bench dumps --out 'a b'"
    )
    assert command_line(["scripts/bench_still_base.py", "--json"]) == "python3 scripts/bench_still_base.py --json"
    assert command_line(["/x/couette_dem/__main__.py", "check"]) == "python3 -m couette_dem check"
    full = record.with_stamp({"machine": {"processor": "mine"}, "date": "then"}, s)
    assert full["date"] == "then" and full["machine"]["processor"] == "mine" and full["machine"]["os"] == m["os"]


def test_bench_dumps_result_writes_the_stamped_json_the_page_reads(tmp_path, capsys):
    path = tmp_path / "bench" / "dumps.json"
    argv = ["bench", "dumps", "--snapshots", "2", "--rows", "30", "--repeats", "1", "--result", str(path), "--json"]
    assert main(argv) == 0
    printed = json.loads(capsys.readouterr().out)
    res = json.loads(path.read_text())
    assert res == printed and res["rows"] > 0 and res["machine"]["cpu_count"] and res["date"].endswith("+00:00")
    assert {"command", "version"} <= set(res) and "memory_gb" in res["machine"]
    gen = _generator()
    template = tmp_path / "t.md"
    template.write_text("# T\n\n{{ bench dumps }}\n")
    page = gen.render(template, path.parent)
    assert "*Measured " in page and "| `couette_dem.engine.dumps` |" in page and "| `numpy.loadtxt` |" in page
