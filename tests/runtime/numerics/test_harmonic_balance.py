"""Harmonic balance, Hill's method and ω-continuation on the forced Duffing oscillator.

    x'' + δ x' + x + γ x³ = F cos Ωt,   δ = 0.05, γ = 0.1, F = 0.18,

the first example of NLvib (Krack & Gross, "Harmonic Balance for Nonlinear Vibration Problems",
Springer 2019, ch. 4, example "01_Duffing").  The references are independent of the code under
test: the first-order harmonic-balance closed form (Nayfeh & Mook, Nonlinear Oscillations 1979,
ch. 4; Krack & Gross 2019, ch. 2), derived in the helpers below; a time integration by scipy's DOP853 at rtol 1e-12 run to
steady state; and the monodromy matrix from the variational equations integrated alongside.
"""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.numerics.fourier import default_n_time, harmonic_amplitudes
from rotorgen.runtime.numerics.harmonic_balance import HarmonicBalance

DELTA, GAMMA, F = 0.05, 0.1, 0.18


def duffing(H, n_time=None):
    q, t, w = ca.SX.sym("q"), ca.SX.sym("t"), ca.SX.sym("omega")
    f_nl = ca.Function("duffing_cubic", [q], [GAMMA * q**3], ["q"], ["f"])
    f_ex = ca.Function("duffing_forcing", [t, w], [F * ca.cos(w * t)], ["t", "omega"], ["f"])
    return HarmonicBalance([[1.0]], [[DELTA]], [[1.0]], H, f_nl=f_nl, f_ex=f_ex, n_time=n_time)


# -- first-order closed form -------------------------------------------------------------------
# x = a₁ cos Ωt + b₁ sin Ωt, a² = a₁² + b₁², cos³ = ¾ cos + ¼ cos 3 (the 3rd harmonic dropped):
#   cos: κ a₁ + δΩ b₁ = F,  sin: κ b₁ − δΩ a₁ = 0,  κ = 1 − Ω² + ¾γa²   ⇒   (κ² + (δΩ)²) a² = F².


def closed_form_amplitudes(Omega):
    """The real positive a of (κ² + (δΩ)²)a² = F², as a cubic in x = a², ascending."""
    s = 1 - Omega**2
    x = np.roots([9 / 16 * GAMMA**2, 1.5 * GAMMA * s, s**2 + (DELTA * Omega) ** 2, -(F**2)])
    x = np.sort(x[np.abs(x.imag) < 1e-12 * np.abs(x)].real)
    return np.sqrt(x[x > 0])


def closed_form_coefficients(Omega, a):
    kappa = 1 - Omega**2 + 0.75 * GAMMA * a**2
    return np.linalg.solve([[kappa, DELTA * Omega], [-DELTA * Omega, kappa]], [F, 0.0])


def closed_form_folds():
    """(Ω, a) where dΩ/da = 0 on G(Ω, x) = (κ² + δ²Ω²) x − F² = 0, x = a².

    ∂G/∂x = κ² + δ²Ω² + 1.5γxκ = 0 with G = 0 gives −1.5γx²κ = F², so κ = −c/x², c = F²/(1.5γ),
    Ω² = 1 + ¾γx + c/x², and ∂G/∂x = 0 becomes, times x⁴,
    ¾γδ² x⁵ + δ² x⁴ − 1.5γc x³ + δ²c x² + c² = 0.
    """
    c = F**2 / (1.5 * GAMMA)
    x = np.roots([0.75 * GAMMA * DELTA**2, DELTA**2, -1.5 * GAMMA * c, DELTA**2 * c, 0.0, c**2])
    x = x[(np.abs(x.imag) < 1e-10) & (x.real > 0)].real
    Omega = np.sqrt(1 + 0.75 * GAMMA * x + c / x**2)
    return sorted(zip(Omega, np.sqrt(x)))


def steady_state(Omega, z0, periods=600):
    """The Poincaré point (x, ẋ)(0 mod T) of the attracting orbit, by DOP853 at rtol 1e-12 until it stops changing."""
    T = 2 * np.pi / Omega

    def rhs(t, z):
        return [z[1], F * np.cos(Omega * t) - DELTA * z[1] - z[0] - GAMMA * z[0] ** 3]

    z = np.asarray(z0, float)
    for _ in range(periods):
        z_next = solve_ivp(rhs, (0, T), z, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
        change, z = np.linalg.norm(z_next - z), z_next
        if change < 1e-13:
            return z, rhs
    raise AssertionError(f"no steady state at Ω = {Omega} after {periods} periods (change {change:.2e})")


def monodromy(Omega, z0):
    """Monodromy matrix of the orbit through z0 from the variational equations, DOP853 at rtol 1e-12."""

    def rhs(t, y):
        x, v, Phi = y[0], y[1], y[2:].reshape(2, 2)
        A = np.array([[0.0, 1.0], [-1 - 3 * GAMMA * x**2, -DELTA]])
        return np.r_[v, F * np.cos(Omega * t) - DELTA * v - x - GAMMA * x**3, (A @ Phi).ravel()]

    y = solve_ivp(rhs, (0, 2 * np.pi / Omega), np.r_[z0, 1, 0, 0, 1], method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    return y[2:].reshape(2, 2)


def fold_solutions(hb, branch):
    """The HBSolutions at the folds of a branch of ``hb.continue_branch``."""
    return [hb.solution(f.u, f.lam) for f in branch.points_of("fold")]


def amplitudes(hb, branch):
    """The harmonic amplitudes (p, H+1, n) along a branch of ``hb.continue_branch``."""
    return harmonic_amplitudes(hb.coefficients_along(branch.u, branch.lam))


@pytest.fixture(scope="module")
def branch_H1():
    hb = duffing(1)
    return hb, hb.continue_branch((0.5, 2.0), h0=0.02, h_max=0.1)


@pytest.fixture(scope="module")
def branch_H7():
    hb = duffing(7)
    return hb, hb.continue_branch((0.5, 2.0), h0=0.02, h_max=0.1)


# -- H = 1 against the closed form ---------------------------------------------------------------


@pytest.mark.parametrize("Omega", [0.8, 1.0, 1.15, 1.2, 1.25, 1.5])
def test_first_harmonic_matches_closed_form_on_every_branch(Omega):
    hb = duffing(1)
    roots = closed_form_amplitudes(Omega)
    assert len(roots) == (3 if 1.12 < Omega < 1.26 else 1)
    for a in roots:
        a1, b1 = closed_form_coefficients(Omega, a)
        sol = hb.solve(Omega, 0.97 * np.array([0.0, a1, b1]))  # a perturbed start: Newton does the work
        assert sol.amplitude[1, 0] == pytest.approx(a, abs=1e-10)
        assert sol.coefficients[1:, 0] == pytest.approx([a1, b1], abs=1e-10)
        assert abs(sol.coefficients[0, 0]) < 1e-12  # no mean: the cubic is odd
        assert sol.residual_norm < 1e-13


def test_continued_H1_branch_satisfies_closed_form(branch_H1):
    hb, branch = branch_H1
    W, a = branch.lam, amplitudes(hb, branch)[:, 1, 0]
    relation = ((1 - W**2 + 0.75 * GAMMA * a**2) ** 2 + (DELTA * W) ** 2) * a**2
    assert np.max(np.abs(relation - F**2)) / F**2 < 1e-10
    assert W[0] == 0.5 and W[-1] >= 2.0


def test_H1_folds_at_closed_form(branch_H1):
    expected = closed_form_folds()
    folds = fold_solutions(*branch_H1)
    assert len(expected) == 2 and len(folds) == 2
    found = sorted((f.omega, f.amplitude[1, 0]) for f in folds)
    for (W, a), (W_ref, a_ref) in zip(found, expected):
        assert W == pytest.approx(W_ref, abs=1e-8)
        assert a == pytest.approx(a_ref, abs=1e-8)


# -- convergence in H and the time-integration reference ---------------------------------------


def test_amplitude_converges_in_H_to_time_integration():
    Omega = 1.2  # resonant (upper) branch, between the folds
    start = closed_form_coefficients(Omega, closed_form_amplitudes(Omega)[-1])
    sol, amp = None, {}
    for H in (1, 3, 5, 7, 15):
        sol = duffing(H).solve(Omega, sol if sol else np.r_[0.0, start])
        amp[H] = sol.amplitude[1, 0]
    changes = np.abs(np.diff([amp[H] for H in (1, 3, 5, 7)]))
    assert np.all(changes[1:] / changes[:-1] < 2e-3)  # geometric decay: each two harmonics gain ≳ 3 digits

    # DOP853 from the H = 1 closed form's state, run until the Poincaré point stops changing.
    z, rhs = steady_state(Omega, [start[0], Omega * start[1]])
    assert z == pytest.approx([sol.q(0.0)[0, 0], sol.q(0.0, derivative=1)[0, 0]], abs=1e-8)
    T = 2 * np.pi / Omega
    t = np.arange(64) * T / 64
    x = solve_ivp(rhs, (0, T), z, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t).y[0]
    a1, b1 = 2 * np.mean(x * np.cos(Omega * t)), 2 * np.mean(x * np.sin(Omega * t))
    assert np.hypot(a1, b1) == pytest.approx(amp[15], abs=1e-8)
    assert np.max(np.abs(sol.q(t)[0] - x)) < 1e-8


# -- Hill's method ---------------------------------------------------------------------------------


def test_hill_stability_along_branch(branch_H7):
    hb, branch = branch_H7
    a, stable = amplitudes(hb, branch)[:, 1, 0], branch.stable
    mu = np.abs(branch.spectrum[:, 0])  # the largest |μ|
    # Hardening Duffing from Ω = 0.5: up the resonant branch past the upper fold, back along the
    # middle branch to the lower fold, then out along the lower branch.  In arclength order the
    # middle branch is what follows the largest amplitude with an amplitude between the folds'.
    a_lower, a_upper = sorted(f.amplitude[1, 0] for f in fold_solutions(hb, branch))
    after_peak = np.arange(len(a)) > np.argmax(a)
    middle = after_peak & (a < a_upper) & (a > a_lower)
    clear = np.abs(mu - 1) > 1e-6  # points right at a fold are neither
    assert np.count_nonzero(middle & clear) > 10 and np.count_nonzero(~middle & clear) > 10
    assert np.all(stable[~middle & clear])
    assert not np.any(stable[middle & clear])


def test_hill_multiplier_one_at_folds(branch_H7):
    hb = duffing(7)
    folds = fold_solutions(*branch_H7)
    assert len(folds) == 2
    for fold in folds:
        hill = hb.hill_stability(fold)
        assert np.min(np.abs(hill.multipliers - 1)) < 1e-8


@pytest.mark.parametrize("Omega, which", [(1.2, 0), (1.2, 1), (1.2, 2), (0.8, 0), (1.6, 0)])
def test_hill_against_monodromy_and_liouville(Omega, which):
    """Multipliers from Hill (H = 15) against the variational equations; det = exp(−δT) by Liouville.

    For x'' + δx' + x + γx³ the first-order system matrix is A = [[0, 1], [−1 − 3γx², −δ]], tr A = −δ,
    so the two exponents sum to −δ and det(monodromy) = exp(−δ 2π/Ω) (the issue's check).
    """
    a = closed_form_amplitudes(Omega)[which]
    hb = duffing(15)
    sol = hb.solve(Omega, hb.guess(duffing(1).solve(Omega, np.r_[0.0, closed_form_coefficients(Omega, a)])))
    mu_ref = np.linalg.eigvals(monodromy(Omega, [sol.q(0.0)[0, 0], sol.q(0.0, derivative=1)[0, 0]]))
    for sorting in ("imag", "symmetric"):
        hill = hb.hill_stability(sol, sorting)
        assert np.sort_complex(hill.multipliers) == pytest.approx(np.sort_complex(mu_ref), abs=1e-8)
        assert hill.exponent_sum == pytest.approx(-DELTA, abs=1e-10)
        assert hill.liouville_reference == pytest.approx(-DELTA, abs=1e-12)
        assert hill.liouville_error < 1e-10
        assert np.prod(hill.multipliers).real == pytest.approx(np.exp(-DELTA * 2 * np.pi / Omega), abs=1e-10)
        assert hill.stable == (which != 1)  # the middle of three branches is the saddle


def test_velocity_and_acceleration_dependent_forces_in_hill_and_liouville():
    """f_nl with q̇ and q̈ inputs: Λ₁, Λ₂ and tr A pick up ∂f/∂q̇ and ∂f/∂q̈.

    (a) Part of the unit mass moved into f_nl as 0.4 q̈ leaves the Duffing orbit and its multipliers unchanged.
    (b) Nonlinear damping β x² ẋ (β = 0.02): tr A = −(δ + β x²), so by Liouville Σλ = −(δ + β⟨x²⟩) with
        ⟨x²⟩ = a₀² + ½ Σ (a_k² + b_k²) (Parseval), and det(monodromy) from the variational equations is exp(T Σλ).
    """
    Omega = 1.2
    plain = duffing(9)
    base = plain.solve(Omega, plain.guess(duffing(1).solve(Omega, np.r_[0.0, closed_form_coefficients(Omega, 2.5)])))
    q, qd, qdd, t, w = (ca.SX.sym(s) for s in ("q", "qd", "qdd", "t", "omega"))
    f_ex = ca.Function("duffing_forcing", [t, w], [F * ca.cos(w * t)], ["t", "omega"], ["f"])
    split = ca.Function("cubic_and_mass", [q, qdd], [GAMMA * q**3 + 0.4 * qdd], ["q", "qdd"], ["f"])
    hb = HarmonicBalance([[0.6]], [[DELTA]], [[1.0]], 9, f_nl=split, f_ex=f_ex)
    sol = hb.solve(Omega, base)
    assert sol.coefficients == pytest.approx(base.coefficients, abs=1e-13)
    hill, ref = hb.hill_stability(sol), plain.hill_stability(base)
    assert np.sort_complex(hill.multipliers) == pytest.approx(np.sort_complex(ref.multipliers), abs=1e-12)
    assert hill.liouville_reference == pytest.approx(-DELTA, abs=1e-13)

    beta = 0.02
    damped = ca.Function("cubic_and_damping", [q, qd], [GAMMA * q**3 + beta * q**2 * qd], ["q", "qd"], ["f"])
    hb = HarmonicBalance([[1.0]], [[DELTA]], [[1.0]], 15, f_nl=damped, f_ex=f_ex)
    Omega = 0.9  # a single branch, reached from the linear response
    sol = hb.solve(Omega)
    C = sol.coefficients[:, 0]
    mean_x2 = C[0] ** 2 + 0.5 * np.sum(C[1:] ** 2)
    hill = hb.hill_stability(sol)
    assert hill.liouville_reference == pytest.approx(-(DELTA + beta * mean_x2), abs=1e-13)
    assert hill.exponent_sum == pytest.approx(hill.liouville_reference, abs=1e-10)

    def rhs(t, y):
        x, v, Phi = y[0], y[1], y[2:].reshape(2, 2)
        A = np.array([[0.0, 1.0], [-1 - 3 * GAMMA * x**2 - 2 * beta * x * v, -DELTA - beta * x**2]])
        return np.r_[v, F * np.cos(Omega * t) - DELTA * v - x - GAMMA * x**3 - beta * x**2 * v, (A @ Phi).ravel()]

    z0 = [sol.q(0.0)[0, 0], sol.q(0.0, derivative=1)[0, 0]]
    y = solve_ivp(rhs, (0, sol.period), np.r_[z0, 1, 0, 0, 1], method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    assert y[:2] == pytest.approx(z0, abs=1e-8)  # the HB orbit is periodic under the time integrator
    mu_ref = np.linalg.eigvals(y[2:].reshape(2, 2))
    assert np.sort_complex(hill.multipliers) == pytest.approx(np.sort_complex(mu_ref), abs=1e-8)
    assert np.linalg.det(y[2:].reshape(2, 2)) == pytest.approx(np.exp(sol.period * hill.liouville_reference), rel=1e-9)


# -- aliasing -------------------------------------------------------------------------------------


def test_too_few_time_samples_alias_the_cubic():
    """x³ of H harmonics has harmonics to 3H; harmonic j lands on k ≤ H when j ≡ ±k (mod N_t).

    For H = 1, N_t = 4 folds 3 onto 1 (wrong fundamental); N_t ≥ 4H + 1 = 5 is exact, and the default
    2·3·H + 1 = 7 resolves every harmonic of the force.
    """
    Omega = 1.2
    a = closed_form_amplitudes(Omega)[-1]
    start = np.r_[0.0, closed_form_coefficients(Omega, a)]
    assert default_n_time(1) == 7 and duffing(1).n_time == 7
    aliased = duffing(1, n_time=4).solve(Omega, start).amplitude[1, 0]
    assert abs(aliased - a) > 0.1
    for n_time in (5, None, 64):
        assert duffing(1, n_time).solve(Omega, start).amplitude[1, 0] == pytest.approx(a, abs=1e-12)
    # H = 5: the default (31) and the exact bound (21) agree with a generous 201 samples.
    ref = duffing(5, 201).solve(Omega, np.r_[start, np.zeros(8)])
    for n_time in (21, None):
        assert duffing(5, n_time).solve(Omega, ref).amplitude[:, 0] == pytest.approx(ref.amplitude[:, 0], abs=1e-13)
    assert np.max(np.abs(duffing(5, 16).solve(Omega, ref).amplitude[:, 0] - ref.amplitude[:, 0])) > 1e-11


# -- base frequency below the excitation, the linear case, bad input -------------------------------


def test_base_frequency_below_excitation_reproduces_the_orbit():
    """With ω = Ω/3 the forcing is harmonic 3 of the series; the orbit lives on harmonics 3, 9 and the rest vanish."""
    Omega = 1.2
    direct = duffing(3).solve(Omega, np.r_[0.0, closed_form_coefficients(Omega, closed_form_amplitudes(Omega)[-1]), [0] * 4])
    q, t, w = ca.SX.sym("q"), ca.SX.sym("t"), ca.SX.sym("omega")
    f_nl = ca.Function("duffing_cubic", [q], [GAMMA * q**3], ["q"], ["f"])
    f_ex = ca.Function("forcing_at_3_omega", [t, w], [F * ca.cos(3 * w * t)], ["t", "omega"], ["f"])
    hb = HarmonicBalance([[1.0]], [[DELTA]], [[1.0]], 9, f_nl=f_nl, f_ex=f_ex)
    guess = np.zeros((19, 1))
    guess[[5, 6, 17, 18]] = direct.coefficients[[1, 2, 5, 6]]
    sub = hb.solve(Omega / 3, guess)
    assert sub.amplitude[[3, 9], 0] == pytest.approx(direct.amplitude[[1, 3], 0], abs=1e-12)
    assert np.max(np.delete(sub.amplitude[:, 0], [3, 9])) < 1e-12
    assert sub.period == pytest.approx(3 * 2 * np.pi / Omega)


def test_linear_two_dof_against_complex_frequency_response():
    """No f_nl: harmonic 1 is Re/Im of (K − Ω²M + iΩD)⁻¹ F̂ (the steady-state frequency response)."""
    M, D, K = np.diag([1.0, 2.0]), np.array([[0.3, -0.1], [-0.1, 0.2]]), np.array([[3.0, -1.0], [-1.0, 2.0]])
    t, w = ca.SX.sym("t"), ca.SX.sym("omega")
    f_ex = ca.Function("f_ex", [t, w], [ca.vertcat(ca.cos(w * t), 0.5 * ca.sin(w * t))], ["t", "omega"], ["f"])
    Omega = 1.3
    sol = HarmonicBalance(M, D, K, 2, f_ex=f_ex).solve(Omega)
    X = np.linalg.solve(K - Omega**2 * M + 1j * Omega * D, np.array([1.0, -0.5j]))  # f = Re(F̂ e^{iΩt})
    assert sol.coefficients[1] == pytest.approx(X.real, abs=1e-13)
    assert sol.coefficients[2] == pytest.approx(-X.imag, abs=1e-13)
    assert np.max(np.abs(sol.coefficients[[0, 3, 4]])) < 1e-14


def test_bad_inputs_name_the_field():
    q = ca.SX.sym("x")
    with pytest.raises(ModelError, match="n_time = 2"):
        HarmonicBalance([[1.0]], [[0.0]], [[1.0]], 1, n_time=2)
    with pytest.raises(ModelError, match="input name"):
        HarmonicBalance([[1.0]], [[0.0]], [[1.0]], 1, f_nl=ca.Function("bad", [q], [q**3], ["x"], ["f"]))
    with pytest.raises(ModelError, match="D has shape"):
        HarmonicBalance([[1.0]], np.eye(2), [[1.0]], 1)


# -- structured Jacobian --------------------------------------------------------------------------


def test_structured_form_equals_ad_through_the_aft_chain():
    """The structured R, ∂R/∂Q, ∂R/∂ω, Hill's Λ₀, Λ₁, Λ₂ and tr A (rotorgen.runtime.numerics.hb_structured) against
    CasADi's AD of the whole AFT graph (a second method), at a random point of a two-coordinate system whose force
    depends on q, q̇, q̈, t and ω explicitly and which has ω-proportional damping and a forcing in two harmonics."""
    M = np.array([[1.0, 0.1], [0.1, 0.8]])
    D = np.array([[0.05, 0.0], [0.0, 0.03]])
    K = np.array([[2.0, -1.0], [-1.0, 1.5]])
    D_omega = np.array([[0.0, 0.2], [-0.2, 0.0]])
    y, yd, ydd = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("qdd", 2)
    t, w = ca.SX.sym("t"), ca.SX.sym("omega")
    f = ca.vertcat(0.1 * y[0] ** 3 + 0.02 * y[0] ** 2 * yd[1] + 0.3 * ydd[0] * y[1] ** 2 + 0.01 * ca.sin(w * t) * y[1],
                   0.2 * y[1] * y[0] ** 2 + 0.05 * w * yd[0])
    f_nl = ca.Function("f", [y, yd, ydd, t, w], [f], ["q", "qd", "qdd", "t", "omega"], ["f"])
    f_ex = ca.Function("e", [t, w], [ca.vertcat(0.18 * ca.cos(w * t), 0.1 * w * ca.sin(2 * w * t) + 0.01)],
                       ["t", "omega"], ["F"])
    ad = HarmonicBalance(M, D, K, 5, f_nl=f_nl, f_ex=f_ex, D_omega=D_omega, jacobian="ad")
    st = HarmonicBalance(M, D, K, 5, f_nl=f_nl, f_ex=f_ex, D_omega=D_omega, jacobian="structured")
    Q, omega = np.random.default_rng(1).normal(size=ad.N) * 0.3, 1.3
    assert st.residual(Q, omega) == pytest.approx(np.asarray(ad.residual(Q, omega)).ravel(), abs=1e-13)
    for a, s in zip(ad.jacobian(Q, omega), st.jacobian(Q, omega)):
        assert s == pytest.approx(np.asarray(a).reshape(s.shape), abs=1e-13)
    for a, s in zip(ad.hill(Q, omega), st.hill(Q, omega)):
        assert s == pytest.approx(np.asarray(a), abs=1e-13)
    assert st.trace_A(Q, omega) == pytest.approx(np.asarray(ad.trace_A(Q, omega)), abs=1e-14)
    with pytest.raises(ModelError, match="jacobian = 'fd'; allowed are 'ad' and 'structured'"):
        HarmonicBalance(M, D, K, 5, f_nl=f_nl, jacobian="fd")
