"""The rotor's equations: the assembled matrices and the CasADi residual with its Jacobians."""
