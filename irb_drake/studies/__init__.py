"""Studies built on the rest: the paper's Section V, other schemes, benchmarks, the parameter sweep, the soak."""
