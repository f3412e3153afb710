"""Benchmarks of the engine runs: speed against error, the stability map, the cost model of a scene."""
