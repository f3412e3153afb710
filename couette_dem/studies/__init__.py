"""Studies over many runs: sweeps of the drive and the spring, ensembles of seeds."""
