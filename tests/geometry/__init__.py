"""Tests of ``couette_dem.geometry``."""
