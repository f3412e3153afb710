"""Tests of ``couette_dem.presentation``."""
