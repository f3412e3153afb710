"""The launcher's guards against an engine that has finished but does not let go.

These use small shell scripts in place of the engine, because the behaviour under test is the
launcher's (pipes, process groups, timers), not the engine's; the real engine's error path is
tested in test_engine.py.
"""

import os
import time

import pytest

from couette_dem.common.errors import EngineError
from couette_dem.engine import runner
from couette_dem.engine.runner import EngineProfile, launch


def _script(tmp_path, body):
    path = tmp_path / "fake_engine.sh"
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(0o755)
    (tmp_path / "in.deck").write_text("run 10\n")
    return EngineProfile(executable=str(path))


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:
        return f.read().split()[2] != "Z"


def test_helper_holding_the_pipe_does_not_stall_the_launch(tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "DRAIN_GRACE", 1.0)
    profile = _script(tmp_path, 'sleep 60 &\necho $! > helper.pid\necho "Total wall time: 0:00:01"\nexit 0\n')
    start = time.monotonic()
    result = launch(profile, "in.deck", tmp_path, progress=False)
    elapsed = time.monotonic() - start
    assert result.returncode == 0 and "Total wall time" in result.output
    assert elapsed < 20  # without the guard this waits for the helper: 60 s
    time.sleep(0.3)
    assert not _alive(int((tmp_path / "helper.pid").read_text()))  # the helper was killed too


def test_engine_that_reports_an_error_but_hangs_is_stopped(tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "ERROR_GRACE", 1.0)
    profile = _script(tmp_path, 'echo "run 10"\necho "ERROR: Something broke (./src/x.cpp:1)"\nsleep 60\n')
    start = time.monotonic()
    with pytest.raises(EngineError, match="Something broke") as info:
        launch(profile, "in.deck", tmp_path, progress=False)
    assert time.monotonic() - start < 20
    assert info.value.deck_line == "run 10"


def test_engine_gets_no_standard_input(tmp_path):
    profile = _script(tmp_path, 'if read line; then echo "read: $line"; else echo "stdin empty"; fi\n')
    result = launch(profile, "in.deck", tmp_path, progress=False, timeout=30)
    assert "stdin empty" in result.output


def test_serial_engine_runs_as_isolated_singleton():
    if "OMPI_MCA_ess_singleton_isolated" in os.environ:
        pytest.skip("the variable is set in this environment")
    assert EngineProfile().environment(1)["OMPI_MCA_ess_singleton_isolated"] == "1"
    assert "OMPI_MCA_ess_singleton_isolated" not in EngineProfile().environment(2)  # mpirun is the daemon


def test_output_that_is_not_utf8_is_read_through(tmp_path):
    """A byte that is not UTF-8 in the engine's output (seen in a real run) must not stop the
    reading: the lines after it, and the engine's exit, still arrive."""
    profile = _script(
        tmp_path,
        "printf 'before \\277\\376 bytes\\n'\necho 'COUETTE_PROGRESS measure 5'\n"
        "echo 'ERROR: Illegal run command (x.cpp:1)'\nexit 1\n",
    )
    start = time.monotonic()
    with pytest.raises(EngineError, match="Illegal run command"):
        launch(profile, "in.deck", tmp_path, progress=False, timeout=60)
    assert time.monotonic() - start < 30
    screen = (tmp_path / "screen.txt").read_text()
    assert "before \ufffd\ufffd bytes" in screen and "COUETTE_PROGRESS measure 5" in screen
