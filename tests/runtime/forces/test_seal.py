"""The Muszynska seal (paper Eqs. 11–13, Appendix): coefficients, force, Jacobians, closure, threshold.

Every expected number is computed here from the paper's printed formulas written out again in plain
``math`` (not by calling the module), from a closed form derived in the test, or by a second method
(root finding with SciPy, finite differences, SymPy); each test says which.
"""

import cmath
import math
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from scipy.optimize import brentq

from rotorgen.runtime.model import toml_io as model_io
from rotorgen.runtime.forces import seal
from rotorgen.runtime.forces.base import INPUTS, symbols
from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.forces.seal import Seal

# The turbocharger's seal (NOTES.md baseline; n, b, τ0, ξ, n0, m0, ν from the paper's §2.2).
R_G, L_G, C_G, DP, NU = 0.05, 0.04, 0.5e-3, 0.6e6, 1.5e-5
N, B_EXP, TAU0, XI, N0, M0 = 2.5, 0.5, 0.49, 0.1, 0.079, -0.25
RHO_AIR = 1.2
SEAL = Seal(node=2, radius=R_G, length=L_G, clearance=C_G, pressure_drop=DP, viscosity=NU)
OMEGA = 1000 * 2 * math.pi / 60  # 1000 rpm in rad/s


def printed_coefficients(Omega, e, v_a=None, E_with_B=False):
    """(K_g, D_g, τ_g, m_g) from the printed Eqs. 12–13, the Appendix and the text after Eq. 11.

    v_a = ω R_g unless given (Childs' closure gives it from Δp); E_g with 2σ as printed, or with Bσ.
    """
    if v_a is None:
        v_a = Omega * R_G  # "axial speed of fluid v_a = ω R_g"
    R_v = R_G * Omega * C_G / NU
    R_a = 2 * v_a * C_G / NU
    lam = N0 * R_a**M0 * (1 + (R_v / R_a) ** 2) ** ((1 + M0) / 2)
    sigma = lam * L_G / C_G
    B = 2 - ((R_v / R_a) ** 2 - M0) / ((R_v / R_a) ** 2 + 1)
    E_g = (1 + XI) / (2 * (1 + XI + (B * sigma if E_with_B else 2 * sigma)))
    mu0 = (2 * sigma**2 / (1 + XI + 2 * sigma)) * E_g * (1 - M0)
    mu1 = (2 * sigma**2 / (1 + XI + 2 * sigma)) * (E_g / sigma + B / 2 * (1 / 6 + E_g))
    mu2 = (sigma / (1 + XI + 2 * sigma)) * (1 / 6 + E_g)
    mu3 = math.pi * R_G * DP / lam
    T_g = L_G / v_a
    K0, D0 = mu3 * mu0, mu1 * mu3 * T_g  # Eq. 12
    m_g = mu2 * mu3 * T_g**2  # printed "T_f" read as T_g (NOTES.md)
    return K0 * (1 - e**2) ** (-N), D0 * (1 - e**2) ** (-N), TAU0 * (1 - e) ** B_EXP, m_g


def printed_force(K_g, D_g, tau_g, m_g, Omega, x, xd, xdd):
    """Eq. 11 multiplied out as printed, on (w, v); returned as (F_v, F_w) = (F_sy, F_sz)."""
    v, w = x
    vd, wd = xd
    vdd, wdd = xdd
    Kmat = [[K_g - m_g * tau_g**2 * Omega**2, tau_g * Omega * D_g], [-tau_g * Omega * D_g, K_g - m_g * tau_g**2 * Omega**2]]
    Cmat = [[D_g, 2 * tau_g * Omega * m_g], [-2 * tau_g * Omega * m_g, D_g]]
    q, qd, qdd = (w, v), (wd, vd), (wdd, vdd)
    F = [-sum(Kmat[i][j] * q[j] + Cmat[i][j] * qd[j] for j in range(2)) - m_g * qdd[i] for i in range(2)]
    F_sz, F_sy = F
    return F_sy, F_sz


def childs_axial_velocity_by_brent(Omega):
    """Second method: the root of Δp = (1 + ξ + 2σ(v_a)) ρ v_a²/2 (Childs 1993, ch. 4) by Brent's method."""

    def residual(v_a):
        R_a = 2 * v_a * C_G / NU
        R_v = R_G * Omega * C_G / NU
        lam = N0 * R_a**M0 * (1 + (R_v / R_a) ** 2) ** ((1 + M0) / 2)
        return (1 + XI + 2 * lam * L_G / C_G) * RHO_AIR * v_a**2 / 2 - DP

    return brentq(residual, 1e-3, 1e4, xtol=1e-14, rtol=1e-15)


# --- coefficients -------------------------------------------------------------------------------


@pytest.mark.parametrize("e", [0.0, 0.3])
def test_paper_closure_coefficients_match_the_printed_formulas(e):
    expected = printed_coefficients(OMEGA, e)
    got = seal.coefficients(SEAL, OMEGA, e)
    for g, x in zip(got, expected):
        assert g == pytest.approx(x, rel=1e-13)


def test_paper_closure_closed_forms():
    """v_a = ω R_g makes R_a = 2 R_v, so R_v/R_a = 1/2 and B = 2 − (1/4 − m0)/(5/4) = 1.6 for m0 = −1/4,
    at every speed; τ_g(0.3) = 0.49 √0.7; K_g(0.3)/K_g(0) = D_g(0.3)/D_g(0) = 0.91^(−2.5)."""
    lam, sigma, B = seal.friction(SEAL, OMEGA, seal.axial_velocity(SEAL, OMEGA))
    assert B == pytest.approx(1.6, rel=1e-15)
    assert sigma == pytest.approx(lam * L_G / C_G, rel=1e-15)
    K0, D0, tau0, m0 = seal.coefficients(SEAL, OMEGA, 0.0)
    K3, D3, tau3, m3 = seal.coefficients(SEAL, OMEGA, 0.3)
    assert tau0 == TAU0 and tau3 == pytest.approx(0.49 * math.sqrt(0.7), rel=1e-15)
    assert K3 / K0 == pytest.approx(0.91**-2.5, rel=1e-14) and D3 / D0 == pytest.approx(0.91**-2.5, rel=1e-14)
    assert m3 == m0  # m_g does not depend on e in the paper


def test_coefficients_evaluate_on_numpy_and_casadi():
    Omegas, es = np.array([OMEGA, 3 * OMEGA]), np.array([0.0, 0.3])
    vectorised = seal.coefficients(SEAL, Omegas, es)
    Om, e = ca.SX.sym("Omega"), ca.SX.sym("e")
    f = ca.Function("coefficients", [Om, e], list(seal.coefficients(SEAL, Om, e)), ["Omega", "e"], ["K", "D", "tau", "m"])
    for i in range(2):
        expected = printed_coefficients(Omegas[i], es[i])
        symbolic = f(Omegas[i], es[i])
        for k in range(4):
            assert vectorised[k][i] == pytest.approx(expected[k], rel=1e-13)
            assert float(symbolic[k]) == pytest.approx(expected[k], rel=1e-13)


def test_paper_closure_rejects_rest():
    with pytest.raises(ModelError, match=r"Omega = 0.0 rad/s; allowed: > 0"):
        seal.coefficients(SEAL, 0.0, 0.0)


def test_childs_closure():
    """Childs: v_a from Δp = (1 + ξ + 2σ) ρ v_a²/2 (checked against Brent's method), E_g with Bσ."""
    childs = replace(SEAL, closure="childs", fluid_density=RHO_AIR)
    for Omega in (0.0, OMEGA, 20 * OMEGA):
        v_a = seal.axial_velocity(childs, Omega)
        assert v_a == pytest.approx(childs_axial_velocity_by_brent(Omega), rel=1e-12)
        for e in (0.0, 0.3):
            expected = printed_coefficients(Omega, e, v_a=childs_axial_velocity_by_brent(Omega), E_with_B=True)
            for g, x in zip(seal.coefficients(childs, Omega, e), expected):
                assert g == pytest.approx(x, rel=1e-11)
    # the unrolled iteration is the same symbolically
    Om = ca.SX.sym("Omega")
    f = ca.Function("v_a", [Om], [seal.axial_velocity(childs, Om)], ["Omega"], ["v_a"])
    assert float(f(OMEGA)) == pytest.approx(childs_axial_velocity_by_brent(OMEGA), rel=1e-12)
    # a denser fluid flows slower: v_a ∝ ρ^(−1/2) up to the friction's change
    water = replace(childs, fluid_density=1000.0)
    assert seal.axial_velocity(water, OMEGA) < seal.axial_velocity(childs, OMEGA) / 20


def test_fluid_density_in_the_model_file():
    toml = """
[materials.steel]
E = 2.1e11
rho = 7800
nu = 0.3

[[shaft]]
length = 0.6
outer_diameter = 0.024
elements = 2

[[seal]]
node = 1
radius = 0.05
length = 0.04
clearance = 5e-4
pressure_drop = 6e5
closure = "childs"
fluid_density = 850.0
"""
    rotor = model_io.loads(toml)
    assert rotor.seals[0].fluid_density == 850.0 and rotor.seals[0].closure == "childs"
    assert model_io.loads(model_io.to_toml(rotor)).seals == rotor.seals
    assert model_io.loads(toml.replace("fluid_density = 850.0\n", "")).seals[0].fluid_density == 1.2
    with pytest.raises(ModelError, match=r"'fluid_density' in \[\[seal\]\] #1 .* is -1.0; allowed: a number > 0"):
        model_io.loads(toml.replace("850.0", "-1.0"))


# --- the force of Eq. 11 --------------------------------------------------------------------------

X, XD, XDD = (1.2e-4, -0.7e-4), (0.03, 0.02), (-4.0, 6.0)  # (v, w), m, m/s, m/s²


def whole_force(s, name="pump"):
    """The seal's force as a function of (x, ẋ, ẍ, Ω) alone, its speed factors computed inside from Ω (as a
    run-up's residual has them), so that it can be differentiated in Ω too."""
    x, xd, xdd, phi, Omega = symbols()
    out = s.call(s.function(name), x, xd, xdd, phi, Omega)
    return ca.Function(f"whole_{name}", [x, xd, xdd, Omega], [out["F"], out["e"], out["gap"]],
                       ["x", "xd", "xdd", "Omega"], ["F", "e", "gap"])


@pytest.mark.parametrize("closure", ["paper", "childs"])
def test_force_is_eq11_as_printed(closure):
    s = replace(SEAL, closure=closure)
    f = s.function("pump")
    assert f.name() == "seal_pump"
    assert f.name_in() == [*INPUTS, "speed_factors"] and f.name_out() == ["F", "e", "gap"]
    out = whole_force(s)(x=X, xd=XD, xdd=XDD, Omega=OMEGA)
    e = math.hypot(*X) / C_G
    v_a = childs_axial_velocity_by_brent(OMEGA) if closure == "childs" else None
    coeffs = printed_coefficients(OMEGA, e, v_a=v_a, E_with_B=closure == "childs")
    expected = printed_force(*coeffs, OMEGA, X, XD, XDD)
    np.testing.assert_allclose(np.asarray(out["F"]).ravel(), expected, rtol=1e-11)
    assert float(out["e"]) == pytest.approx(e, rel=1e-15) and float(out["gap"]) == pytest.approx(1 - e, rel=1e-15)


@pytest.mark.parametrize("closure", ["paper", "childs"])
def test_force_with_the_speed_factors_given_is_eq11_as_printed(closure):
    """The transient's form: (K0, D0, m_g) computed once for the speed (speed_coefficients) and passed in;
    the same printed formulas as above, and the same force as with the factors computed inside to round-off."""
    s = replace(SEAL, closure=closure)
    given = s.function("pump")
    factors = seal.speed_coefficients(s, OMEGA)
    out = given(x=X, xd=XD, xdd=XDD, Omega=OMEGA, speed_factors=factors)
    e = math.hypot(*X) / C_G
    v_a = childs_axial_velocity_by_brent(OMEGA) if closure == "childs" else None
    expected = printed_force(*printed_coefficients(OMEGA, e, v_a=v_a, E_with_B=closure == "childs"), OMEGA, X, XD, XDD)
    np.testing.assert_allclose(np.asarray(out["F"]).ravel(), expected, rtol=1e-11)
    direct = whole_force(s)(x=X, xd=XD, xdd=XDD, Omega=OMEGA)["F"]
    np.testing.assert_allclose(np.asarray(out["F"]).ravel(), np.asarray(direct).ravel(), rtol=1e-14)


@pytest.mark.parametrize("a", [2.5, -2.5, 0.5, -0.5, 3.0, -2.0, 7.5, 0.0, 0.3, -1.7, 9.5])
def test_power_by_square_roots_equals_pow(a):
    """_power (√ and products where 2a is an integer, |a| <= 8) against NumPy's pow, and NaN below zero."""
    x = np.linspace(1e-3, 5.0, 400)
    np.testing.assert_allclose(seal._power(x, a), x**a, rtol=4e-15)
    with np.errstate(invalid="ignore"):
        assert np.isnan(seal._power(np.array([-0.2]), 2.5))[0] and np.isnan(seal._power(np.array([-0.2]), -0.5))[0]


def test_eq11_is_the_complex_muszynska_force():
    """Derivation: with z = w + i v, −[K z + D (ż − iτΩz) + m (d/dt − iτΩ)² z] has real part Eq. 11's
    first row (F_z, on w) and imaginary part its second (F_y, on v) — exactly, by SymPy."""
    K, D, tau, m, Om = sp.symbols("K D tau m Omega", positive=True)
    v, w, vd, wd, vdd, wdd = sp.symbols("v w vd wd vdd wdd", real=True)
    z, zd, zdd = w + sp.I * v, wd + sp.I * vd, wdd + sp.I * vdd
    Fc = -(K * z + D * (zd - sp.I * tau * Om * z) + m * (zdd - 2 * sp.I * tau * Om * zd - tau**2 * Om**2 * z))
    F_v, F_w = printed_force(K, D, tau, m, Om, (v, w), (vd, wd), (vdd, wdd))
    assert sp.expand(sp.re(Fc) - F_w) == 0 and sp.expand(sp.im(Fc) - F_v) == 0


@pytest.mark.parametrize("closure", ["paper", "childs"])
def test_ad_jacobians_match_central_differences(closure):
    f = whole_force(replace(SEAL, closure=closure))
    jac = f.jacobian()
    point = {"x": np.array(X), "xd": np.array(XD), "xdd": np.array(XDD), "Omega": np.array([OMEGA])}
    J = jac(**{k: v for k, v in point.items()})
    steps = {"x": 1e-9, "xd": 1e-6, "xdd": 1e-4, "Omega": 1e-3}
    for name, h in steps.items():
        fd = np.zeros((2, len(point[name])))
        for k in range(len(point[name])):
            plus = {n: p.copy() for n, p in point.items()}
            minus = {n: p.copy() for n, p in point.items()}
            plus[name][k] += h
            minus[name][k] -= h
            fd[:, k] = (np.asarray(f(**plus)["F"]).ravel() - np.asarray(f(**minus)["F"]).ravel()) / (2 * h)
        ad = np.asarray(J[f"jac_F_{name}"]).reshape(2, -1)
        np.testing.assert_allclose(ad, fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max())


def test_linearization_is_eq11_at_the_centre_and_the_ad_jacobian_there():
    """linearization() at the centre (AD of the force at x = 0, where e's guarded square root keeps it finite):
    (a) Eq. 11 at e = 0 from the printed coefficients, written in (v, w) by hand; (b) the closed form
    muszynska_matrices with the coefficients at e = 0; (c) minus the AD Jacobians of the whole force
    (speed factors computed inside) there."""
    K, C, M = SEAL.linearization([0.0, 0.0], OMEGA)
    K0, D0, tau, m = printed_coefficients(OMEGA, 0.0)
    k, kc, cc = K0 - m * tau**2 * OMEGA**2, tau * OMEGA * D0, 2 * tau * OMEGA * m
    # F_v = τΩD w − k v + ...: K[v, w] = −τΩD; F_w = −k w − τΩD v: K[w, v] = +τΩD.
    np.testing.assert_allclose(K, [[k, -kc], [kc, k]], rtol=1e-13)
    np.testing.assert_allclose(C, [[D0, -cc], [cc, D0]], rtol=1e-13)
    np.testing.assert_allclose(M, [[m, 0], [0, m]], rtol=1e-13)
    closed = seal.muszynska_matrices(*seal.coefficients(SEAL, OMEGA, 0.0), OMEGA)
    for mat, expected in zip((K, C, M), closed):
        np.testing.assert_allclose(mat, expected, rtol=1e-13, atol=1e-13 * np.abs(expected).max())
    f = whole_force(SEAL)
    J = f.jacobian()(x=[0, 0], xd=[0, 0], xdd=[0, 0], Omega=OMEGA)
    for mat, name in ((K, "x"), (C, "xd"), (M, "xdd")):
        ad = -np.asarray(J[f"jac_F_{name}"])
        assert np.all(np.isfinite(ad))
        np.testing.assert_allclose(ad, mat, rtol=1e-13, atol=1e-13 * np.abs(mat).max())


def test_approaching_the_clearance():
    """Finite (no NaN) for e < 1 and equal to the printed Eq. 11 up to e = 1 − 1e−6, where
    (1 − e²)^(−2.5) ≈ 1.8e14 has made it huge; gap = 1 − e reaches 0 at e = 1 and is negative beyond."""
    f = whole_force(SEAL)
    direction = np.array([0.6, 0.8])
    for e in np.concatenate([np.linspace(0, 0.999, 50), 1 - np.logspace(-3, -9, 7)]):
        out = f(x=e * C_G * direction, xd=[0.01, -0.02], xdd=[0, 0], Omega=OMEGA)
        F = np.asarray(out["F"]).ravel()
        assert np.all(np.isfinite(F)) and float(out["gap"]) > 0
    e = 1 - 1e-6
    F = np.asarray(f(x=e * C_G * direction, xd=[0, 0], xdd=[0, 0], Omega=OMEGA)["F"]).ravel()
    expected = printed_force(*printed_coefficients(OMEGA, e), OMEGA, e * C_G * direction, (0, 0), (0, 0))
    np.testing.assert_allclose(F, expected, rtol=1e-7)
    # blow-up: K_g(1 − 1e−6)/K_g(0.5) = (0.75/(1 − e²))^2.5 ≈ 3.8e13 (and |x| doubles)
    F_half = np.asarray(f(x=0.5 * C_G * direction, xd=[0, 0], xdd=[0, 0], Omega=OMEGA)["F"]).ravel()
    assert np.hypot(*F) > 1e13 * np.hypot(*F_half)
    assert float(f(x=C_G * direction, xd=[0, 0], xdd=[0, 0], Omega=OMEGA)["gap"]) <= 0
    assert float(f(x=1.01 * C_G * direction, xd=[0, 0], xdd=[0, 0], Omega=OMEGA)["gap"]) < 0


# --- the Muszynska threshold ---------------------------------------------------------------------


def test_muszynska_threshold_of_a_jeffcott_rotor():
    """A Jeffcott rotor (M_s, K_s, no structural damping) with the linear Muszynska force of fixed
    K, D, τ, m.  In z = w + i v (the complex form, = Eq. 11 at e = 0, derived above):

        (M_s + m) z̈ + (D − 2iτΩm) ż + (K_s + K − iτΩD − mτ²Ω²) z = 0.

    At λ = iω the imaginary part D (ω − τΩ) = 0 gives ω = τΩ, the real part
    −(M_s + m) τ²Ω² + 2mτ²Ω² − mτ²Ω² + K_s + K = K_s + K − M_s τ²Ω² = 0 gives
    Ω_th = (1/τ) √((K_s + K)/M_s) (Muszynska 1986, J. Sound Vib. 110; Bently & Hatch 2002, *Fundamentals of Rotating Machinery Diagnostics*).
    The onset is found from the 4×4 (v, w) state matrix by Brent on the largest real part."""
    M_s, K_s = 10.0, 1.0e6  # kg, N/m
    K, D, tau, m = 9.0e5, 1.4e3, 0.49, 0.5  # N/m, N·s/m, 1, kg: held constant in speed

    def state_matrix(Omega):
        Kf, Cf, Mf = seal.muszynska_matrices(K, D, tau, m, Omega)
        Mt, Kt = M_s * np.eye(2) + Mf, K_s * np.eye(2) + Kf
        Minv = np.linalg.inv(Mt)
        return np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ Kt, -Minv @ Cf]])

    def growth(Omega):
        return np.linalg.eigvals(state_matrix(Omega)).real.max()

    speeds = np.linspace(1.0, 5000.0, 101)
    rates = [growth(s) for s in speeds]
    (i,) = [k for k in range(len(speeds) - 1) if rates[k] < 0 <= rates[k + 1]]  # one onset, found by scanning
    onset = brentq(growth, speeds[i], speeds[i + 1], xtol=1e-12, rtol=1e-14)
    closed_form = math.sqrt((K_s + K) / M_s) / tau
    assert onset == pytest.approx(closed_form, rel=1e-6)

    # The mode that goes unstable whirls forward (w → v) at ω = τΩ: for ω > 0, z ∝ e^{iωt} needs
    # w = Re(φ_w e^{iωt}), v = Re(φ_v e^{iωt}) with φ_v = −i φ_w.
    lam, vecs = np.linalg.eig(state_matrix(1.01 * closed_form))
    k = int(np.argmax(lam.real))
    lam, vec = lam[k], vecs[:, k]
    if lam.imag < 0:
        lam, vec = lam.conjugate(), vec.conjugate()
    assert lam.real > 0
    assert vec[0] / vec[1] == pytest.approx(-1j, abs=1e-9)
    lam_th = np.linalg.eigvals(state_matrix(onset))
    k = int(np.argmax(lam_th.real))
    assert abs(lam_th[k].imag) == pytest.approx(tau * onset, rel=1e-6)
    assert cmath.isclose(lam_th[k].real, 0.0, abs_tol=1e-6 * abs(lam_th[k]))
