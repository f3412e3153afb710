"""Tests of ``couette_dem.analysis.bed``."""
