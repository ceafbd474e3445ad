"""Time integration of the nonlinear rotor and the post-processing of its histories."""
