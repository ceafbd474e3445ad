"""Studies of many runs: the sweep runner (Dask), its task types, bifurcation diagrams."""
