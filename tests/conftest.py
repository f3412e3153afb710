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


def pytest_collection_modifyitems(config, items):
    if shutil.which("liggghts"):
        return
    skip = pytest.mark.skip(reason="LIGGGHTS is not installed: 'apt-get install liggghts' enables the engine tests")
    for item in items:
        if "engine" in item.keywords:
            item.add_marker(skip)
