"""The forces acting on the rotor besides its shaft and discs: one module per kind (seals, bearings)."""
