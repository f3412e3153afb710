"""Tests of ``couette_dem.analysis.contacts``."""
