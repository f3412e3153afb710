"""Tests of ``couette_dem.beds``."""
