"""Figures (PNG) of runs, sweeps, profiles, contacts and benchmarks."""
