"""Tests of ``couette_dem.studies``."""
