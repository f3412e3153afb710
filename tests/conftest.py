"""Shared fixtures. Tests marked ``engine`` run the real LIGGGHTS binary.

The suite runs on pytest-xdist workers (``-n 2``, pyproject.toml). Engines are kept from
oversubscribing the cores: every ``engine`` test holds a shared lock on one file of the test
session while it runs, and a test marked ``cores(2)`` (two ranks, or two replicas at once) holds it
exclusively, so that it never runs beside another engine.
"""

import fcntl
import os
import shutil
import tempfile
from pathlib import Path

import pytest

# one folder for the whole test session, shared by its xdist workers (their run id is common)
_SESSION = Path(tempfile.gettempdir()) / f"couette_test_{os.environ.get('PYTEST_XDIST_TESTRUNUID', os.getpid())}"
_SESSION.mkdir(exist_ok=True)
# one store of prepared beds, apart from the user's: tests of the same cell share a bed, as runs
# do (the store's locks let one worker prepare a bed while another waits for it)
os.environ.setdefault("COUETTE_DEM_BEDS", str(_SESSION / "beds"))
# and no calibration of the cost model from the user's cache: the tests see the defaults
os.environ["COUETTE_DEM_CACHE"] = tempfile.mkdtemp(prefix="couette_test_cache_")


def pytest_configure(config):
    config.addinivalue_line("markers", "cores(n): the engine test uses n cores at once (n > 1: runs alone)")
    # the files go to the workers in collection order (LONGEST_FIRST below), not reordered by
    # their number of tests: xdist's default puts the many quick tests first and the long files last
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Hold the session's engine lock, shared or (for ``cores(n > 1)``) exclusive, around an engine
    test: its set-up (module fixtures that run the engine included), call and tear-down."""
    if "engine" not in item.keywords:
        yield
        return
    marker = item.get_closest_marker("cores")
    exclusive = marker is not None and int(marker.args[0]) > 1
    with open(_SESSION / "engine.lock", "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


#: the test files that take longest (half a minute to four minutes each on the project's 2-core
#: VM), longest first, handed to the workers before the others: with ``--dist loadfile`` a worker
#: takes one file at a time in collection order, and a long file taken last would run alone at
#: the end while the other worker idles. Files with tests that hold both cores alone (``cores(2)``)
#: alternate with files that run no engine, which go on beside them.
LONGEST_FIRST = (
    "engine/test_engine.py",
    "stats/test_shape.py",
    "runs/test_report.py",
    "stats/test_stats.py",
    "studies/test_branch.py",
    "project/test_structure.py",
    "studies/test_sweep.py",
    "fbm/test_fbm.py",
    "studies/test_slurm.py",
    "fbm/test_fbm_cli.py",
    "runs/test_faults.py",
    "stats/test_intervals.py",
    "runs/test_ensemble.py",
    "api/test_python_api.py",
    "analysis/contacts/test_contacts.py",
    "bench/test_bad_input.py",
)
_TESTS = Path(__file__).resolve().parent


def _file_rank(item) -> int:
    try:
        name = Path(item.path).resolve().relative_to(_TESTS).as_posix()
    except ValueError:
        return len(LONGEST_FIRST)
    return LONGEST_FIRST.index(name) if name in LONGEST_FIRST else len(LONGEST_FIRST)


def pytest_collection_modifyitems(config, items):
    items.sort(key=_file_rank)  # stable: the other files keep their order, and every file its tests' order
    if shutil.which("liggghts"):
        return
    skip = pytest.mark.skip(reason="LIGGGHTS is not installed: 'apt-get install liggghts' enables the engine tests")
    for item in items:
        if "engine" in item.keywords:
            item.add_marker(skip)
