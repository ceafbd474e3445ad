"""The ball bearing's force averaged over a ball pass (``BallBearing.averaged_force``, ``averaged_hertz_force``).

Three independent references: (1) the definition, the instantaneous force of Eqs. 14–17 (the kind's own
``function``, itself checked ball by ball in test_ball_bearing.py) averaged over one ball-pass period of φ by a
4096-point periodic trapezoidal rule; (2) the circle integral (N_b/2π) ∮ f(θ) dθ by SciPy's adaptive quadrature
on the loaded arc, with the endpoint weight (ψ0² − ψ²)^{3/2}-type singularity left to QUADPACK; (3) the
arc integral J(m) in complete elliptic integrals K(m), E(m) (derived in :func:`J_elliptic`).  The Jacobian by
CasADi's AD against central differences.
"""

import math

import casadi as ca
import numpy as np
import pytest
import scipy.integrate
import scipy.special

from rotorgen.runtime.forces.ball_bearing import BallBearing, averaged_hertz_force, cage_ratio

# The paper's bearing (Table 1): 8 balls, r_i = 0.031 m, R = 0.049 m, clearance 20 µm, C_b = 13.34e9 N/m^1.5.
PAPER = dict(node=1, n_balls=8, contact_stiffness=13.34e9, inner_race_radius=0.031, outer_race_radius=0.049)
WITH_CLEARANCE = BallBearing(clearance=20e-6, damping=350.0, **PAPER)
NO_CLEARANCE = BallBearing(clearance=0.0, **PAPER)
XD = (2e-3, -1e-3)  # m/s: the damping's −c ẋ is averaged too (it does not depend on φ)


def averaged(bearing, quadrature=16):
    """casadi.Function (x, xd) -> (F̄, ∂F̄/∂x) of the bearing's averaged_force."""
    x, xd = ca.SX.sym("x", 2), ca.SX.sym("xd", 2)
    F = bearing.averaged_force(bearing.function("t"), x, xd, ca.SX.zeros(2), 0.0, "averaged", quadrature)
    return ca.Function("average", [x, xd], [F, ca.jacobian(F, x)])


def by_trapezoid(bearing, x, points=4096):
    """The mean of the instantaneous force (Eqs. 14–17 plus −c ẋ) over one ball pass 2π/(N_b c) of φ."""
    f = bearing.function("t")
    ball_pass = 2 * math.pi / (bearing.n_balls * cage_ratio(bearing))
    phi = ca.DM(np.arange(points) * ball_pass / points).T
    F = f.map(points)(np.tile(np.reshape(x, (2, 1)), points), np.tile(np.reshape(XD, (2, 1)), points), 0, phi, 0)[0]
    return np.asarray(F).mean(axis=1)


def by_scipy(bearing, x):
    """(N_b/2π) ∮ −C_b max(w cos θ + v sin θ − r0, 0)^{3/2} (sin θ, cos θ) dθ (Eqs. 14–16 for one ball over the
    circle) by QUADPACK on the loaded arc around the direction of (w, v), plus −c ẋ."""
    v, w = x
    r, r0 = math.hypot(v, w), bearing.clearance
    out = -bearing.damping * np.asarray(XD)
    if r <= r0:
        return out
    alpha, reach = math.atan2(v, w), math.acos(r0 / r)
    # δ at θ = α + ψ is r cos ψ − r0 = 2r sin((ψ0 + ψ)/2) sin((ψ0 − ψ)/2): the product form keeps its digits at the
    # arc's ends (the difference cancels there).
    load = lambda p: (2 * r * math.sin((reach + p) / 2) * math.sin((reach - p) / 2)) ** 1.5  # noqa: E731
    for k, trig in enumerate((math.sin, math.cos)):
        # epsabs 1e-13 of the integral's size: a component that vanishes by symmetry is found to that
        integral = scipy.integrate.quad(lambda p: load(p) * trig(alpha + p), -reach, reach,
                                        epsabs=1e-13 * (r - r0) ** 1.5 * reach, epsrel=1e-12, limit=200)[0]
        out[k] -= bearing.n_balls / (2 * math.pi) * bearing.contact_stiffness * integral
    return out


def J_elliptic(m):
    """J(m) = ∫_{−1}^{1} (1 − u²)^{3/2} (1 − 2m u²)/√(1 − m u²) du in complete elliptic integrals (parameter m).

    With u = sin t, J = 2 ∫_0^{π/2} cos⁴t (1 − 2m sin²t)/Δ dt, Δ = √(1 − m sin²t), and cos⁴t (1 − 2m sin²t)
    = 1 − (2 + 2m) s² + (1 + 4m) s⁴ − 2m s⁶ (s = sin t), so J = 2 [I0 − (2 + 2m) I1 + (1 + 4m) I2 − 2m I3] with
    I_n = ∫_0^{π/2} s^{2n}/Δ dt: I0 = K(m), I1 = (K − E)/m (s² = (1 − Δ²)/m), and, from
    d/dt (s^{2n−1} cos t Δ) = [(2n − 1) s^{2n−2} − 2n (1 + m) s^{2n} + (2n + 1) m s^{2n+2}]/Δ integrated over
    [0, π/2] (the bracket vanishes at both ends for n >= 1), (2n + 1) m I_{n+1} = 2n (1 + m) I_n − (2n − 1) I_{n−1}
    (derived here: expand the derivative with cos²t = 1 − s², Δ² = 1 − m s²).  It loses digits as m → 0 (the
    1/m), so it is used for m >= 0.05.
    """
    K, E = scipy.special.ellipk(m), scipy.special.ellipe(m)
    I0, I1 = K, (K - E) / m
    I2 = (2 * (1 + m) * I1 - I0) / (3 * m)
    I3 = (4 * (1 + m) * I2 - 3 * I1) / (5 * m)
    return 2 * (I0 - (2 + 2 * m) * I1 + (1 + 4 * m) * I2 - 2 * m * I3)


@pytest.fixture(scope="module")
def functions():
    return {id(b): averaged(b) for b in (WITH_CLEARANCE, NO_CLEARANCE)}


STATES = [
    (WITH_CLEARANCE, (30e-6, 10e-6), "loaded, 1.6 r0"),
    (WITH_CLEARANCE, (-50e-6, 40e-6), "loaded, 3.2 r0"),
    (WITH_CLEARANCE, (0.0, -21e-6), "edge, 1.05 r0"),
    (WITH_CLEARANCE, (14.1e-6, 14.1e-6), "unloaded, 0.997 r0"),
    (WITH_CLEARANCE, (1e-6, -2e-6), "unloaded, near the centre"),
    (NO_CLEARANCE, (30e-6, 10e-6), "no clearance"),
    (NO_CLEARANCE, (-1e-9, 2e-9), "no clearance, near the centre"),
]


@pytest.mark.parametrize("bearing, x, what", STATES, ids=[s[2] for s in STATES])
def test_average_is_the_mean_over_a_ball_pass(functions, bearing, x, what):
    """Against the 4096-point trapezoid of the instantaneous force (1e-9 of the force's size, or of the
    damping's where no ball touches) and against QUADPACK's circle integral (1e-10)."""
    F = np.asarray(functions[id(bearing)](x, XD)[0]).ravel()
    scale = max(np.abs(by_scipy(bearing, x)).max(), 1e-300)
    np.testing.assert_allclose(F, by_trapezoid(bearing, x), rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(F, by_scipy(bearing, x), rtol=0, atol=1e-10 * scale)


@pytest.mark.parametrize("x", [(0.0, 23e-6), (30e-6, 10e-6), (-80e-6, 60e-6)])
def test_arc_integral_against_elliptic_integrals(functions, x):
    """|F̄| = C_b (N_b/2π) √2 (r − r0)² r^{−1/2} J(m), m = (r − r0)/(2r) (the substitution in
    averaged_hertz_force's docstring), J in K and E (:func:`J_elliptic`) to 1e-12; the force points to the
    centre; and with no clearance, m = ½ and J(½) = (1/√2) ∫_{−π/2}^{π/2} cos^{5/2} ψ dψ = √(π/2) Γ(7/4)/Γ(9/4)
    (Wallis' integral as a Beta function, B(1/2, 7/4) = √π Γ(7/4)/Γ(9/4))."""
    b = WITH_CLEARANCE
    r = math.hypot(*x)
    m = (r - b.clearance) / (2 * r)
    assert 0.05 <= m <= 0.5
    size = b.contact_stiffness * b.n_balls / (2 * math.pi) * math.sqrt(2) * (r - b.clearance) ** 2 / math.sqrt(r)
    F = np.asarray(functions[id(b)](x, (0.0, 0.0))[0]).ravel()
    np.testing.assert_allclose(F, -size * J_elliptic(m) * np.asarray(x) / r, rtol=1e-12)
    half = math.sqrt(math.pi / 2) * math.gamma(1.75) / math.gamma(2.25)
    assert J_elliptic(0.5) == pytest.approx(half, rel=1e-13)


@pytest.mark.parametrize("m", [0.5, 0.3, 0.05])
def test_gauss_jacobi_converges_geometrically(m):
    """The n-point rule on the loaded arc against J in K and E: 16 points within 1e-13 at every m <= ½ (the
    worst, no clearance, 2e-14), 8 within 1e-7; the error falls at least 30-fold from 8 to 12 points
    (geometric convergence, the integrand's singularity at |u| = 1/√m >= √2 off [−1, 1])."""
    r = 30e-6
    b = BallBearing(clearance=r * (1 - 2 * m), **PAPER)  # the clearance where (r − r0)/(2r) = m
    x = ca.SX.sym("x", 2)
    errors = {}
    for n in (8, 12, 16):
        f = ca.Function("f", [x], [averaged_hertz_force(b, x[0], x[1], n)])
        size = b.contact_stiffness * b.n_balls / (2 * math.pi) * math.sqrt(2) * (r - b.clearance) ** 2 / math.sqrt(r)
        errors[n] = abs(-float(f([r, 0.0])[0]) / size / J_elliptic(m) - 1)
    assert errors[16] < 1e-13 and errors[8] < 1e-7
    assert errors[12] < errors[8] / 30 or errors[8] < 1e-13


@pytest.mark.parametrize("bearing, x, what", STATES, ids=[s[2] for s in STATES])
def test_jacobian_by_ad_matches_central_differences(functions, bearing, x, what):
    """∂F̄/∂x by AD against central differences of F̄ (step h = 1e-5 |r − r0|: truncation (h/|r − r0|)² = 1e-10,
    no step across the edge; the tolerance 1e-6 of the largest entry, with a floor at the differences' round-off)."""
    f = functions[id(bearing)]
    J = np.asarray(f(x, XD)[1])
    h = 1e-5 * abs(math.hypot(*x) - bearing.clearance)
    fd = np.column_stack([(np.asarray(f(np.add(x, e), XD)[0]) - np.asarray(f(np.subtract(x, e), XD)[0])).ravel() / (2 * h)
                          for e in (np.array([h, 0.0]), np.array([0.0, h]))])
    assert np.all(np.isfinite(J))
    floor = 1e-16 * (np.abs(np.asarray(f(x, XD)[0])).max() + 1.0) / h
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-6 * np.abs(fd).max() + 10 * floor)


@pytest.mark.parametrize("bearing", [WITH_CLEARANCE, NO_CLEARANCE], ids=["clearance", "no clearance"])
def test_centre_gives_zero_force_and_jacobian_not_nan(functions, bearing):
    """At r = 0 no ball is loaded with a clearance; without one F̄ ∝ √r (v, w) and its Jacobian ∝ √r tend to 0,
    the value taken at the centre: finite there (AD through √ at 0 would give NaN), only −c ẋ left."""
    F, J = (np.asarray(a) for a in functions[id(bearing)]((0.0, 0.0), XD))
    np.testing.assert_array_equal(F.ravel(), -bearing.damping * np.asarray(XD))
    np.testing.assert_array_equal(J, np.zeros((2, 2)))
    if bearing is NO_CLEARANCE:  # the limit: F̄(λx) = λ^{3/2} F̄(x), so ∂F̄/∂x(λx) = √λ ∂F̄/∂x(x) → 0
        near, far = (np.asarray(functions[id(bearing)](x, XD)[1]) for x in ((-1e-12, 3e-12), (-1e-6, 3e-6)))
        np.testing.assert_allclose(near, 1e-3 * far, rtol=1e-12)
