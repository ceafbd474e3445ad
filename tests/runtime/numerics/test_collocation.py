"""Gauss–Legendre collocation segments (runtime/numerics/collocation.py): the tableau, the flow and its sensitivities
against closed forms and against CasADi's own collocation integrator, and the size of the generated code."""

import casadi as ca
import numpy as np
import pytest

from rotorgen.runtime.numerics.collocation import CollocationSegment, GaussLegendre

R3, R15 = np.sqrt(3.0), np.sqrt(15.0)


def test_gauss_tableaus_are_the_published_ones():
    """s = 2 and 3: the Gauss methods of order 4 and 6 (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.7,
    Table 7.3, Kuntzmann and Butcher); s = 4: order 8, i.e. B(8): Σ b_j c_j^(k−1) = 1/k for k ≤ 8, and the
    collocation conditions C(4): Σ_j a_ij c_j^(k−1) = c_i^k / k (ibid., Theorem 7.7); the update weights
    dᵀ = bᵀA⁻¹ give 1 − Σd = R(∞) = (−1)^s, the stability function's limit (Hairer & Wanner, *Solving ODEs II*, §IV.8)."""
    t2, t3 = GaussLegendre.of_degree(2), GaussLegendre.of_degree(3)
    np.testing.assert_allclose(t2.c, [0.5 - R3 / 6, 0.5 + R3 / 6], rtol=0, atol=1e-15)
    np.testing.assert_allclose(t2.A, [[0.25, 0.25 - R3 / 6], [0.25 + R3 / 6, 0.25]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(t2.b, [0.5, 0.5], rtol=0, atol=1e-15)
    np.testing.assert_allclose(t3.c, [0.5 - R15 / 10, 0.5, 0.5 + R15 / 10], rtol=0, atol=1e-15)
    np.testing.assert_allclose(t3.A, [[5 / 36, 2 / 9 - R15 / 15, 5 / 36 - R15 / 30],
                                      [5 / 36 + R15 / 24, 2 / 9, 5 / 36 - R15 / 24],
                                      [5 / 36 + R15 / 30, 2 / 9 + R15 / 15, 5 / 36]], rtol=0, atol=1e-14)
    np.testing.assert_allclose(t3.b, [5 / 18, 4 / 9, 5 / 18], rtol=0, atol=1e-15)
    t4 = GaussLegendre.of_degree(4)
    for k in range(1, 9):
        assert t4.b @ t4.c ** (k - 1) == pytest.approx(1 / k, rel=1e-13)
    for k in range(1, 5):
        np.testing.assert_allclose(t4.A @ t4.c ** (k - 1), t4.c**k / k, rtol=0, atol=1e-14)  # entries below 1
    for s, t in ((2, t2), (3, t3), (4, t4)):
        assert 1 - np.sum(t.d) == pytest.approx((-1) ** s, abs=1e-13)


def test_extrapolation_reproduces_polynomials_of_the_method_degree():
    """The next step's starting values: the collocation polynomial through (0, z₀), (c_j, X_j) at 1 + c_i, exact for
    a polynomial of degree s (Lagrange interpolation on s + 1 nodes)."""
    t = GaussLegendre.of_degree(4)
    p = np.polynomial.Polynomial([0.3, -1.2, 0.7, 2.0, -0.4])
    values = p(np.concatenate([[0.0], t.c]))
    np.testing.assert_allclose(values @ t.extrapolation, p(1 + t.c), rtol=1e-12)


def _linear(L, b):
    z, tau, P = ca.SX.sym("z", L.shape[0]), ca.SX.sym("tau"), ca.SX.sym("P", 2)
    f = ca.mtimes(ca.DM(L), z) + ca.DM(b) * P[0]
    return ca.Function("linear", [z, tau, P], [f, ca.trace(ca.jacobian(f, z))])


def test_linear_flow_is_the_diagonal_pade_approximant_to_the_power_of_the_steps():
    """ż = L z + b p: a Gauss step of s = 4 stages maps z − z* by R(hL), R the (4, 4) Padé approximant of eᶻ,
    R(z) = P(z)/P(−z), P(z) = 1 + z/2 + 3z²/28 + z³/84 + z⁴/1680 (Hairer & Wanner, *Solving ODEs II*, §IV.5,
    Theorem 5.2 and §IV.3, Table 3.1), and keeps the equilibrium z* = −L⁻¹b p; so over S steps zf − z* = R^S (z0 − z*),
    Φ = R^S, Ψ = (R^S − I) L⁻¹ b, and the trace quadrature is S h tr L."""
    L = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [-2.0, 1.0, -0.1, 0.05], [1.0, -1.5, 0.05, -0.08]])
    b = np.array([0.0, 0.0, 0.0, 1.0])
    steps, h = 7, 0.31
    seg = CollocationSegment(_linear(L, b), 1, steps, h, 4)
    Z = h * L
    P = lambda x: np.eye(4) + x / 2 + 3 * x @ x / 28 + x @ x @ x / 84 + x @ x @ x @ x / 1680  # noqa: E731
    RS = np.linalg.matrix_power(np.linalg.solve(P(-Z), P(Z)), steps)
    z0, p = np.array([0.3, -0.2, 0.1, 0.4]), 0.7
    zs = -np.linalg.solve(L, b) * p
    zf, Phi, Psi, qf, stage = (np.array(a) for a in seg.sensitivity(z0, [p, 0.0]))
    np.testing.assert_allclose(zf.ravel(), zs + RS @ (z0 - zs), rtol=0, atol=1e-13)
    np.testing.assert_allclose(Phi, RS, rtol=0, atol=1e-13)
    np.testing.assert_allclose(Psi.ravel(), (RS - np.eye(4)) @ np.linalg.solve(L, b), rtol=0, atol=1e-13)
    assert qf.item() == pytest.approx(steps * h * np.trace(L), rel=1e-13)
    assert stage.shape == (1, steps) and np.max(stage) < 1e-14
    np.testing.assert_array_equal(np.array(seg.flow(z0, [p, 0.0])[0]), zf)  # the flow alone: the same steps


def _chain(masses=3):
    """A forced chain of masses with a cubic spring at its free end, ż = F(z, τ, P), P = (Ω, τ₀), time t = τ₀ + τ."""
    n = masses
    K = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    K[-1, -1] = 1.0
    z, tau, P = ca.SX.sym("z", 2 * n), ca.SX.sym("tau"), ca.SX.sym("P", 2)
    x, v = z[:n], z[n:]
    e = ca.DM(np.eye(n)[:, -1])
    acc = -ca.mtimes(ca.DM(K), x) - 0.05 * ca.mtimes(ca.DM(K), v) + e * (0.3 * ca.cos(P[0] * (P[1] + tau)) - 0.5 * x[-1] ** 3)
    f = ca.vertcat(v, acc)
    return {"x": z, "p": P, "t": tau, "ode": f, "quad": ca.trace(ca.jacobian(f, z))}


def test_segment_equals_casadis_collocation_integrator_and_its_sensitivities():
    """The same discretisation as CasADi's ``collocation`` integrator (Legendre, degree 4), an implementation of its
    own (Lagrange-polynomial form, warm start from the last step's stages, sensitivities by CasADi's AD through its
    rootfinder): the end state, Φ = ∂zf/∂z0, Ψ = ∂zf/∂Ω and the quadrature agree to the inner Newton tolerance
    (1e-12), on a nonlinear forced 6-state chain over a segment that starts at τ₀ = 0.4."""
    dae, steps, tf = _chain(), 12, 3.0
    ref = ca.integrator("reference", "collocation", dae, 0.0, tf,
                        {"number_of_finite_elements": steps, "interpolation_order": 4, "collocation_scheme": "legendre",
                         "rootfinder": "fast_newton"})
    x0, P = ca.MX.sym("x0", 6), ca.MX.sym("P", 2)
    out = ref(x0=x0, p=P)
    J = ca.Function("J", [x0, P], [out["xf"], ca.jacobian(out["xf"], x0), ca.jacobian(out["xf"], P)[:, 0], out["qf"]])
    function = ca.Function("dae", [dae["x"], dae["t"], dae["p"]], [dae["ode"], dae["quad"]])
    seg = CollocationSegment(function, 1, steps, tf / steps, 4)
    z0, Pv = np.array([0.4, -0.1, 0.8, 0.0, 0.3, -0.5]), [1.3, 0.4]
    mine = [np.array(a) for a in seg.sensitivity(z0, Pv)]
    for a, b, what in zip(mine[:4], [np.array(a) for a in J(z0, Pv)], ("zf", "Phi", "Psi", "quadrature")):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-11, err_msg=what)
    # the explicit step-by-step sensitivities against CasADi's AD of the flow (through its rootfinder)
    zf = seg.flow(x0, P)[0]
    ad = ca.Function("ad", [x0, P], [ca.jacobian(zf, x0), ca.jacobian(zf, P)])(z0, Pv)
    np.testing.assert_allclose(mine[1], np.array(ad[0]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(mine[2], np.array(ad[1])[:, :1], rtol=0, atol=1e-12)


def _code_lines(function):
    """Lines of C (no comments) that CasADi generates for ``function``."""
    gen = ca.CodeGenerator("probe.c", {"with_header": False})
    gen.add(function)
    return [line for line in gen.dump().splitlines() if line.strip() and not line.lstrip().startswith(("/*", "("))]


def _segment_function(dae, steps):
    function = ca.Function("dae", [dae["x"], dae["t"], dae["p"]], [dae["ode"], dae["quad"]])
    return CollocationSegment(function, 1, steps, 0.1, 4).sensitivity


def test_generated_code_is_one_steps_and_small_beside_casadis_integrator_with_ad():
    """Issue 17: the C of CasADi's integrator with its AD sensitivities writes the stages' forward derivatives out for
    all n + 1 directions (56,000 lines, minutes of compiling at 40 states); a segment here is one step's code, called
    by CasADi's mapaccum in groups of ten (so its code grows as log N in the steps, its constant data as N).  On a
    12-state chain with 20 steps: under a fifth of the lines of the integrator's; and a hundred times the steps add
    under half."""
    dae = _chain(6)
    ref = ca.integrator("reference", "collocation", dae, 0.0, 2.0,
                        {"number_of_finite_elements": 20, "interpolation_order": 4, "collocation_scheme": "legendre",
                         "rootfinder": "fast_newton", "simplify": True})
    x0, P = ca.MX.sym("x0", 12), ca.MX.sym("P", 2)
    out = ref(x0=x0, p=P)
    with_ad = ca.Function("with_ad", [x0, P], [out["xf"], ca.jacobian(out["xf"], ca.vertcat(x0, P)), out["qf"]])
    few, many = (len(_code_lines(_segment_function(dae, steps))) for steps in (20, 2000))
    assert 5 * few < len(_code_lines(with_ad))
    assert many < 1.5 * few
