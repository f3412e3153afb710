"""Shared fixtures. Tests marked ``engine`` run the real LIGGGHTS binary."""

import os
import shutil
import tempfile

import pytest

# one store of prepared beds for the whole session, apart from the user's: tests of the same
# cell share a bed, as runs do
os.environ.setdefault("COUETTE_DEM_BEDS", tempfile.mkdtemp(prefix="couette_test_beds_"))
# and no calibration of the cost model from the user's cache: the tests see the defaults
os.environ["COUETTE_DEM_CACHE"] = tempfile.mkdtemp(prefix="couette_test_cache_")


def pytest_collection_modifyitems(config, items):
    if shutil.which("liggghts"):
        return
    skip = pytest.mark.skip(reason="LIGGGHTS is not installed: 'apt-get install liggghts' enables the engine tests")
    for item in items:
        if "engine" in item.keywords:
            item.add_marker(skip)
