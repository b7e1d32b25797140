"""Studies built on the rest: the paper's Section V, the comparison of schemes, the parameter sweep, the soak,
the servo study and the fit of the reconstruction."""
