"""Tests of ``couette_dem.engine``."""
