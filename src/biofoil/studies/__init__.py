"""Studies: validation, training sweeps, the error map, tuning, benchmarks."""
