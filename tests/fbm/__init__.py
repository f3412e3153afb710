"""Tests of ``couette_dem.fbm``."""
