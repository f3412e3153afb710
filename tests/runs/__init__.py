"""Tests of ``couette_dem.runs``."""
