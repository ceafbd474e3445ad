"""The rotor's nonlinear analyses: periodic orbits (shooting and HB), equilibria, Hopf points, whirl cycles."""
