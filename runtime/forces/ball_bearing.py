"""The Hertzian ball bearing: paper Eqs. 14–17, with the reading in docs/paper-notes.md of Eq. 16, as a CasADi function.

Ball j (j = 1..N_b) sits at the angle, measured from w towards v (the spin direction),

    θ_j = c φ + 2π (j − 1) / N_b,   c = r_i / (r_i + R)                            (Eq. 17)

where φ is the shaft's spin angle (φ = Ω t at constant speed) and c the cage ratio: with the outer
race fixed and rolling without slip the cage turns at ω_cage = Ω r_i / (r_i + R) (r_i the inner
race radius, R the outer race radius, as the paper names them; docs/paper-notes.md).  The ball's deflection
and the bearing's force on the shaft are

    δ_j = w cos θ_j + v sin θ_j − r0                                              (Eq. 16, docs/paper-notes.md)
    F_w = −Σ_j C_b max(δ_j, 0)^(3/2) cos θ_j,   F_v = −Σ_j C_b max(δ_j, 0)^(3/2) sin θ_j   (Eqs. 14–15)

with r0 the radial clearance and C_b the Hertz contact stiffness (N/m^1.5; the paper's Table 1
"bearing damp. 13.34e9").  A ball carries load only where δ_j > 0 (Eq. 16's H); max(δ, 0)^(3/2) is
C¹ at δ = 0 and is used exactly (no smoothing; computed as d √d, d = max(δ, 0)).  An optional
viscous damping adds −c ẋ.  The stiffness varies with the ball positions at the varying-compliance
frequency N_b c Ω / (2π).
"""

import math

import casadi as ca
import numpy as np


def cage_ratio(bearing):
    """c = ω_cage / Ω = r_i / (r_i + R) (fixed outer race, rolling without slip)."""
    return bearing.inner_race_radius / (bearing.inner_race_radius + bearing.outer_race_radius)


def varying_compliance_frequency(bearing, Omega):
    """N_b c Ω / (2π), in Hz, at shaft speed ``Omega`` (rad/s): the rate at which balls pass a fixed direction."""
    return bearing.n_balls * cage_ratio(bearing) * Omega / (2 * math.pi)


def ball_angles(bearing, phi):
    """θ_j = c φ + 2π (j − 1)/N_b, j = 1..N_b (Eq. 17), at the spin angle ``phi`` (rad): a list."""
    c = cage_ratio(bearing)
    return [c * phi + 2 * math.pi * j / bearing.n_balls for j in range(bearing.n_balls)]


def deflection(bearing, v, w, theta):
    """Ball deflection δ = w cos θ + v sin θ − r0 (Eq. 16) at the ball angle ``theta``, for numbers, NumPy
    arrays (NumPy's cos, sin) or CasADi symbols (CasADi's)."""
    ops = ca if isinstance(theta, (ca.SX, ca.MX)) or isinstance(v, (ca.SX, ca.MX)) else np
    return w * ops.cos(theta) + v * ops.sin(theta) - bearing.clearance


def force_function(bearing, name):
    """The bearing's force on the shaft, the named ``casadi.Function`` ``ball_bearing_<name>``.

    Inputs: ``x`` (2: v, w; m), ``xd`` (2; m/s), ``phi`` (1; the spin angle φ, rad).
    Outputs: ``F`` (2: force on v, on w; N), Eqs. 14–17 plus −c ẋ; ``n_contact`` (1: the number
    of balls with δ_j > 0); ``deflection`` (1: the largest δ_j, m, negative while no ball touches);
    ``margin`` (1: 1 − max δ_j / max_deflection, the bearing's limit value that must stay positive;
    +inf where the bearing has no ``max_deflection``).
    """
    x, xd, phi = ca.SX.sym("x", 2), ca.SX.sym("xd", 2), ca.SX.sym("phi")
    v, w = x[0], x[1]
    F_v, F_w, n_contact, deltas = 0, 0, 0, []
    for theta in ball_angles(bearing, phi):
        delta = deflection(bearing, v, w, theta)
        deltas.append(delta)
        # max(δ, 0)^(3/2) as d √d: a square root instead of a pow (about 11 % of the transient's
        # step).  The guard √1 for an unloaded ball keeps AD's derivatives finite (√d's is infinite
        # at d = 0), and d = δ only where δ > 0 makes the derivative at δ = 0 zero, as the pow's is
        # (fmax's derivative is ½ there).
        loaded = delta > 0
        load = bearing.contact_stiffness * ca.if_else(loaded, delta, 0) * ca.sqrt(ca.if_else(loaded, delta, 1))
        F_w -= load * ca.cos(theta)
        F_v -= load * ca.sin(theta)
        n_contact += ca.if_else(loaded, 1, 0)
    F = ca.vertcat(F_v, F_w) - bearing.damping * xd
    largest = ca.mmax(ca.vertcat(*deltas))
    margin = 1 - largest / bearing.max_deflection if bearing.max_deflection else ca.SX(np.inf)
    return ca.Function(f"ball_bearing_{name}", [x, xd, phi], [F, n_contact, largest, margin], ["x", "xd", "phi"],
                       ["F", "n_contact", "deflection", "margin"])


def tangent_stiffness(bearing, x0, phi):
    """K_t = −∂F/∂x (2×2 NumPy array on (v, w), N/m) at displacement ``x0`` (m) and spin angle ``phi`` (rad), by AD.

    The stiffness the linear analyses use around an equilibrium x0 (force ≈ F(x0) − K_t (x − x0)).
    """
    f = force_function(bearing, "tangent")
    x = ca.SX.sym("x", 2)
    jac = ca.Function("ball_bearing_tangent", [x], [ca.jacobian(f(x, ca.DM.zeros(2), phi)[0], x)], ["x"], ["dF_dx"])
    return -np.array(jac(np.asarray(x0, float)), dtype=float)
