"""Tests of ``couette_dem.analysis.torque``."""
