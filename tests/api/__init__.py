"""Tests of ``couette_dem.api``."""
