"""A linear bearing as a force function, through the same interface as the seal and the ball bearing.

    F = −(K(Ω) x + C(Ω) ẋ)      on x = (v, w)

with K and C the 2×2 (possibly cross-coupled) coefficients of a :class:`~rotorgen.runtime.model.rotor.LinearBearing`.
Tabulated in speed, each entry is interpolated linearly between the table's speeds and held
constant outside them (as :meth:`LinearBearing.coefficients` does in NumPy), written as a sum of
piecewise-linear "hat" functions in plain CasADi arithmetic, so that it is differentiable by AD
and generates to C.
"""

import casadi as ca
import numpy as np


def _interpolated(values, speeds, Omega):
    """Σ_k values[k] h_k(Ω): linear interpolation in ``speeds`` (increasing), constant outside."""
    s = np.asarray(speeds, float)
    if len(s) == 1:
        return ca.DM(values[0])
    S = ca.fmin(ca.fmax(Omega, s[0]), s[-1])
    out = 0
    for k in range(len(s)):
        rise = (S - s[k - 1]) / (s[k] - s[k - 1]) if k > 0 else 1
        fall = (s[k + 1] - S) / (s[k + 1] - s[k]) if k < len(s) - 1 else 1
        out += ca.DM(values[k]) * ca.fmax(0, ca.fmin(rise, fall))
    return out


def coefficients(bearing, Omega):
    """(K, C) of the bearing at speed ``Omega`` (rad/s or SX): 2×2 CasADi matrices on (v, w)."""
    if bearing.speeds is None:
        return ca.DM(np.asarray(bearing.K, float)), ca.DM(np.asarray(bearing.C, float))
    n = len(bearing.speeds)
    K = np.asarray(bearing.K, float).reshape(n, 2, 2)
    C = np.asarray(bearing.C, float).reshape(n, 2, 2)
    return _interpolated(K, bearing.speeds, Omega), _interpolated(C, bearing.speeds, Omega)


def force_function(bearing, name):
    """The bearing's force on the shaft, the named ``casadi.Function`` ``linear_bearing_<name>``.

    Inputs: ``x`` (2: v, w; m), ``xd`` (2; m/s), ``Omega`` (1; rad/s).  Output: ``F`` (2: force on
    v, on w; N) = −(K(Ω) x + C(Ω) ẋ).
    """
    x, xd, Omega = ca.SX.sym("x", 2), ca.SX.sym("xd", 2), ca.SX.sym("Omega")
    K, C = coefficients(bearing, Omega)
    F = -(ca.mtimes(K, x) + ca.mtimes(C, xd))
    return ca.Function(f"linear_bearing_{name}", [x, xd, Omega], [F], ["x", "xd", "Omega"], ["F"])
