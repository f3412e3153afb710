"""Shared fixtures. Tests marked ``engine`` run the real LIGGGHTS binary."""

import shutil

import pytest


def pytest_collection_modifyitems(config, items):
    if shutil.which("liggghts"):
        return
    skip = pytest.mark.skip(reason="LIGGGHTS is not installed: 'apt-get install liggghts' enables the engine tests")
    for item in items:
        if "engine" in item.keywords:
            item.add_marker(skip)
