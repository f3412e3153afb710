"""Tests of ``couette_dem.bench``."""
