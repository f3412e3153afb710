"""Tests of ``couette_dem.stats``."""
