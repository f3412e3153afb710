"""Tests of ``couette_dem.scene``."""
