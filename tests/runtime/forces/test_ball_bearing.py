"""The Hertzian ball bearing (paper Eqs. 14–17, NOTES.md's Eq. 16) and the linear bearing's force function.

Expected numbers come from Eqs. 14–17 evaluated here ball by ball in plain Python (and their
derivative, differentiated by hand), from closed forms (the cage ratio), from SciPy's root finder
and central differences (the static load and its tangent stiffness), or from NumPy's ``interp``
(the tabulated linear bearing).
"""

import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from rotorgen.runtime.forces import ball_bearing
from rotorgen.runtime.forces.base import INPUTS
from rotorgen.runtime.forces.ball_bearing import BallBearing
from rotorgen.runtime.forces.linear_bearing import LinearBearing

# The paper's bearing (Table 1): 8 balls, r_i = 0.031 m, R = 0.049 m, clearance 20 µm, C_b = 13.34e9 N/m^1.5.
N_B, R_I, R_O, R0, C_B = 8, 0.031, 0.049, 20e-6, 13.34e9
BEARING = BallBearing(node=1, n_balls=N_B, contact_stiffness=C_B, clearance=R0, inner_race_radius=R_I, outer_race_radius=R_O)
CAGE = R_I / (R_I + R_O)  # fixed outer race, rolling without slip (NOTES.md)


def hertz_by_hand(x, phi):
    """(F_v, F_w), ∂(F_v, F_w)/∂(v, w) and the number of loaded balls, from Eqs. 14–17 ball by ball."""
    v, w = x
    F_v = F_w = 0.0
    J = [[0.0, 0.0], [0.0, 0.0]]
    loaded = 0
    for j in range(1, N_B + 1):
        theta = CAGE * phi + 2 * math.pi * (j - 1) / N_B  # Eq. 17 with ω_cage t = c φ
        delta = w * math.cos(theta) + v * math.sin(theta) - R0  # Eq. 16
        if delta > 0:  # H = 1
            loaded += 1
            F_w += -C_B * delta**1.5 * math.cos(theta)  # Eq. 14
            F_v += -C_B * delta**1.5 * math.sin(theta)  # Eq. 15
            # d/dq of −C_b δ^{3/2} (sin θ, cos θ) with ∂δ/∂v = sin θ, ∂δ/∂w = cos θ
            k = 1.5 * C_B * math.sqrt(delta)
            s, c = math.sin(theta), math.cos(theta)
            J[0][0] -= k * s * s
            J[0][1] -= k * s * c
            J[1][0] -= k * c * s
            J[1][1] -= k * c * c
    return np.array([F_v, F_w]), np.array(J), loaded


def evaluate(f, x, phi, xd=(0.0, 0.0)):
    out = f(x=x, xd=xd, phi=phi)
    return np.asarray(out["F"]).ravel(), int(out["n_contact"])


def test_names():
    f = BEARING.function("front")
    assert f.name() == "ball_bearing_front"
    assert f.name_in() == list(INPUTS) and f.name_out() == ["F", "n_contact", "deflection", "margin"]


@pytest.mark.parametrize("x", [(0.0, 30e-6), (20e-6, -25e-6), (3e-6, 2e-6)])
def test_largest_deflection_and_the_limit_margin_by_hand(x):
    """deflection = max_j δ_j of Eq. 16 ball by ball (negative inside the clearance); with max_deflection the
    margin is 1 − max δ_j / max_deflection (the bearing's limit), without it +inf (no limit)."""
    phi = 0.3
    v, w = x
    hand = max(w * math.cos(CAGE * phi + 2 * math.pi * j / N_B) + v * math.sin(CAGE * phi + 2 * math.pi * j / N_B) - R0
               for j in range(N_B))
    out = BEARING.function("front")(x=x, xd=(0, 0), phi=phi)
    assert float(out["deflection"]) == pytest.approx(hand, rel=1e-12, abs=1e-20) and float(out["margin"]) == math.inf
    limited = BallBearing(**{**BEARING.__dict__, "max_deflection": 8e-6})
    out = limited.function("front")(x=x, xd=(0, 0), phi=phi)
    assert float(out["margin"]) == pytest.approx(1 - hand / 8e-6, rel=1e-12)


@pytest.mark.parametrize("x", [(0.0, 30e-6), (20e-6, -25e-6), (-35e-6, 5e-6)])
def test_force_and_jacobian_match_eqs_14_to_17(x):
    phi = 0.3
    f = BEARING.function("front")
    F, n = evaluate(f, x, phi)
    F_hand, J_hand, n_hand = hertz_by_hand(x, phi)
    assert n == n_hand and n_hand > 0
    np.testing.assert_allclose(F, F_hand, rtol=1e-12)
    J = np.asarray(f.jacobian()(x=x, xd=[0, 0], phi=phi)["jac_F_x"])
    np.testing.assert_allclose(J, J_hand, rtol=1e-12, atol=1e-12 * np.abs(J_hand).max())


def test_no_force_inside_the_clearance():
    f = BEARING.function("front")
    rng = np.random.default_rng(7)
    for _ in range(50):
        angle, radius, phi = rng.uniform(0, 2 * np.pi), rng.uniform(0, 0.999 * R0), rng.uniform(-10, 10)
        F, n = evaluate(f, (radius * math.sin(angle), radius * math.cos(angle)), phi)
        assert n == 0 and np.all(F == 0.0)
    # Only the damping acts then: −c ẋ.
    damped = BallBearing(**{**BEARING.__dict__, "damping": 250.0}).function("damped")
    F, _ = evaluate(damped, (0.0, 0.0), 0.0, xd=(0.1, -0.2))
    np.testing.assert_allclose(F, [-25.0, 50.0], rtol=1e-15)


def test_force_is_c1_at_contact_onset():
    """At φ = 0 the ball at θ = 0 has δ = w − r0, exactly 0 at w = r0 (the others are unloaded): the
    force and its Jacobian (AD, through d √d with d = max(δ, 0)) are zero and finite there, the limits
    of 1.5 C_b √δ from either side, and its second derivative in w is finite (zero) as well."""
    import casadi as ca

    f = BEARING.function("front")
    x = ca.SX.sym("x", 2)
    F = f(x=x, xd=ca.DM.zeros(2), phi=0.0)["F"]
    derivatives = ca.Function("d", [x], [ca.jacobian(F, x), ca.jacobian(ca.jacobian(F[1], x), x)])
    J, H = (np.asarray(a) for a in derivatives([0.0, R0]))
    F0, loaded = evaluate(f, (0.0, R0), 0.0)
    assert np.all(F0 == 0.0) and loaded == 0
    assert np.all(J == 0.0) and np.all(H == 0.0)
    # just past the onset, δ = 1e-12 m: ∂F_w/∂w = −1.5 C_b √δ (Eq. 14, only the ball at θ = 0 loaded)
    J_past = np.asarray(derivatives([0.0, R0 + 1e-12])[0])
    assert J_past[1, 1] == pytest.approx(-1.5 * C_B * math.sqrt(1e-12), rel=1e-3)


def test_cage_and_varying_compliance_frequency():
    """c = r_i/(r_i + R) = 0.031/0.080 = 0.3875, N_b c = 3.1 (NOTES.md)."""
    assert ball_bearing.cage_ratio(BEARING) == pytest.approx(0.3875, rel=1e-15)
    Omega = 1000 * 2 * math.pi / 60
    assert ball_bearing.varying_compliance_frequency(BEARING, Omega) == pytest.approx(3.1 * Omega / (2 * math.pi), rel=1e-15)


def test_force_is_periodic_in_the_spin_angle():
    """The balls' pattern repeats when the cage has turned by 2π/N_b: φ period 2π/(N_b c)."""
    f = BEARING.function("front")
    period = 2 * math.pi / (N_B * CAGE)
    x = (20e-6, -25e-6)
    # (offset from φ = 0, where the ball at θ = π/2 has δ = v − r0 = 0 exactly and its count is a knife edge)
    for phi in 0.01 + np.linspace(0, period, 7):
        F0, n0 = evaluate(f, x, phi)
        F1, n1 = evaluate(f, x, phi + period)
        F3, n3 = evaluate(f, x, phi + 3 * period)
        np.testing.assert_allclose(F1, F0, rtol=1e-9)
        np.testing.assert_allclose(F3, F0, rtol=1e-9)
        assert n0 == n1 == n3
    # and it does vary within a period (the varying compliance)
    forces = [evaluate(f, x, phi)[0] for phi in np.linspace(0, period, 9)]
    assert np.ptp([F[0] for F in forces]) > 1e-3 * np.abs(forces[0]).max()


def test_tangent_stiffness_at_a_static_load():
    """A static load W = 500 N along −v (gravity on a shaft whose v is up): the equilibrium x0 solves
    F(x0) = (W, 0) (by SciPy on the hand-written Eqs. 14–17), and the linearization's K_t = −∂F/∂x there (AD)
    equals central differences of the hand-written force; its C is the viscous damping (none here), its M zero."""
    phi, W = 0.3, 500.0
    x0 = fsolve(lambda x: (hertz_by_hand(x, phi)[0] - [W, 0.0]) / W, [-30e-6, 0.0], xtol=1e-14)
    f = BEARING.function("front")
    np.testing.assert_allclose(evaluate(f, x0, phi)[0], [W, 0.0], atol=1e-9 * W)
    K_t, C_t, M_t = BEARING.linearization(x0, 0.0, phi)
    assert np.all(C_t == 0.0) and np.all(M_t == 0.0)
    h = 1e-10
    fd = np.column_stack([-(hertz_by_hand(x0 + h * e, phi)[0] - hertz_by_hand(x0 - h * e, phi)[0]) / (2 * h) for e in np.eye(2)])
    np.testing.assert_allclose(K_t, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())
    # of the order of the paper's linear values (4e7, 1e8 N/m; NOTES.md)
    assert 1e7 < K_t[0, 0] < 1e9


# --- the linear bearing: the same interface -----------------------------------------------------------


def test_linear_bearing_force_is_minus_k_x_minus_c_xd():
    K = np.array([[1.0e7, 2.0e6], [-1.0e6, 2.0e7]])
    C = np.array([[100.0, 5.0], [-3.0, 200.0]])
    f = LinearBearing(node=0, K=K, C=C).function("rear")
    assert f.name() == "linear_bearing_rear"
    assert f.name_in() == list(INPUTS) and f.name_out() == ["F"]
    x, xd = np.array([3e-6, -1e-6]), np.array([1e-3, 2e-3])
    F = np.asarray(f(x=x, xd=xd, Omega=123.0)["F"]).ravel()
    F_hand = [-(1.0e7 * 3e-6 + 2.0e6 * -1e-6) - (100.0 * 1e-3 + 5.0 * 2e-3), -(-1.0e6 * 3e-6 + 2.0e7 * -1e-6) - (-3.0 * 1e-3 + 200.0 * 2e-3)]
    np.testing.assert_allclose(F, F_hand, rtol=1e-15)


def test_linear_bearing_interpolates_its_table():
    speeds = np.array([0.0, 100.0, 300.0])
    K = np.array([np.diag([1e7, 2e7]), np.diag([3e7, 2e7]), [[2e7, 1e6], [-1e6, 4e7]]])
    C = np.array([np.diag([10.0, 10.0]), np.diag([30.0, 20.0]), np.diag([50.0, 10.0])])
    bearing = LinearBearing(node=0, K=K, C=C, speeds=speeds)
    f = bearing.function("tab")
    x, xd = np.array([1e-6, 2e-6]), np.array([0.0, 0.0])
    # by hand: k_vv(50) = (1e7 + 3e7)/2, k_vv(200) = (3e7 + 2e7)/2, k_vw(200) = 1e6/2; constant outside
    hand = {50.0: (2e7, 0.0), 200.0: (2.5e7, 0.5e6), -10.0: (1e7, 0.0), 400.0: (2e7, 1e6)}
    for Omega, (kvv, kvw) in hand.items():
        F = np.asarray(f(x=x, xd=xd, Omega=Omega)["F"]).ravel()
        assert F[0] == pytest.approx(-(kvv * 1e-6 + kvw * 2e-6), rel=1e-14)
    # and everywhere like NumPy's interp (the model's own LinearBearing.coefficients)
    xd = np.array([1e-3, -2e-3])
    for Omega in np.linspace(-50, 400, 46):
        Kn, Cn = bearing.coefficients(Omega)
        F = np.asarray(f(x=x, xd=xd, Omega=Omega)["F"]).ravel()
        np.testing.assert_allclose(F, -(Kn @ x + Cn @ xd), rtol=1e-13)
    one = LinearBearing(node=0, K=K[:1], C=C[:1], speeds=speeds[:1])
    F = np.asarray(one.function("one")(x=x, xd=xd, Omega=500.0)["F"]).ravel()
    np.testing.assert_allclose(F, -(K[0] @ x + C[0] @ xd), rtol=1e-15)
