"""Tests of ``couette_dem.cli``."""
