"""Harmonic balance condensed onto the nonlinear coordinates, and its Floquet multipliers (runtime/numerics/hb_condensed.py).

References, each independent of the code under test:
- the first-order harmonic-balance closed form of NLvib's Duffing oscillator x'' + 0.05x' + x + 0.1x³ = 0.18 cos Ωt
  (helpers of test_harmonic_balance.py: Nayfeh & Mook 1979, ch. 4; Krack & Gross 2019, ch. 2);
- the harmonic balance on all coordinates (runtime/numerics/harmonic_balance.py: CasADi AD through the whole AFT chain, no
  condensation), which must give the same solutions, Jacobian and folds;
- monodromy matrices from the variational equations integrated by scipy's DOP853 at rtol 1e-12, and, for a linear
  system, the matrix exponential e^{AT};
- Liouville's formula det Φ(T) = exp(∮ tr A dt), for the Duffing oscillator exp(−0.05·2π/Ω) (issue 5).
"""

import casadi as ca
import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp
from scipy.optimize import linear_sum_assignment
from test_harmonic_balance import (DELTA, F, GAMMA, closed_form_amplitudes, closed_form_coefficients, closed_form_folds,
                                   fold_solutions,
                                   monodromy, steady_state)

from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.numerics.harmonic_balance import HarmonicBalance
from rotorgen.runtime.numerics.hb_condensed import CondensedHarmonicBalance, compile_forces


def duffing(H, **kw):
    q, t, w = ca.SX.sym("q"), ca.SX.sym("t"), ca.SX.sym("omega")
    f_nl = ca.Function("duffing_cubic", [q], [GAMMA * q**3], ["q"], ["f"])
    f_ex = ca.Function("duffing_forcing", [t, w], [F * ca.cos(w * t)], ["t", "omega"], ["f"])
    return CondensedHarmonicBalance([[1.0]], [[DELTA]], [[1.0]], H, f_nl=f_nl, f_ex=f_ex, **kw)


def chain(N=4):
    """N unit masses, wall spring at mass 1, C = 0.05 K, cubic spring and force on mass N (as the AUTO benchmark)."""
    K = np.zeros((N, N))
    K[0, 0] = 1.0
    for i in range(N - 1):
        K[i:i + 2, i:i + 2] += [[1.0, -1.0], [-1.0, 1.0]]
    w2 = np.linalg.eigvalsh(K)[0]
    return np.eye(N), 0.05 * K / w2, K / w2


def chain_functions(N, gamma=0.1, force=0.3):
    q, t, w = ca.SX.sym("q"), ca.SX.sym("t"), ca.SX.sym("omega")
    f_nl = ca.Function("cubic", [q], [gamma * q**3], ["q"], ["f"])
    e = np.zeros(N)
    e[-1] = force
    f_ex = ca.Function("forcing", [t, w], [ca.DM(e) * ca.cos(w * t)], ["t", "omega"], ["f"])
    return f_nl, f_ex


def matched(a, b):
    """Largest |a_i − b_π(i)| over the best one-to-one matching (multipliers come in no fixed order)."""
    D = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    r, c = linear_sum_assignment(D)
    return float(D[r, c].max())


# -- solutions ---------------------------------------------------------------------------------


@pytest.mark.parametrize("Omega", [0.8, 1.15, 1.6])
def test_first_harmonic_matches_closed_form(Omega):
    hb = duffing(1)
    for a in closed_form_amplitudes(Omega):  # every branch at this Ω, from the closed-form start
        s = hb.solve(Omega, np.r_[0.0, closed_form_coefficients(Omega, a)])
        assert abs(s.amplitude[1, 0] - a) <= 1e-12 * a


@pytest.mark.parametrize("Omega", [0.9, 1.13, 1.4])
def test_chain_solution_equals_harmonic_balance_on_all_coordinates(Omega):
    M, C, K = chain(4)
    f_nl, f_ex = chain_functions(4)
    full = HarmonicBalance(M, C, K, 7, f_nl=f_nl, f_ex=f_ex, nl_dofs=[3]).solve(Omega)
    cond = CondensedHarmonicBalance(M, C, K, 7, f_nl=f_nl, f_ex=f_ex, nl_dofs=[3])
    s = cond.solve(Omega, full)
    scale = np.abs(full.coefficients).max()
    assert np.abs(s.coefficients - full.coefficients).max() <= 1e-11 * scale
    assert cond.N == 15 and full.coefficients.size == 60


def rotor_like():
    """Two coordinates pairs (v, w) of two nodes with a gyroscopic-like skew D_ω, a nonlinear force on node 2 that
    depends on q, q̇, q̈, t and ω, and an excitation ∝ ω² (unbalance-like): every path of the Jacobian."""
    rng = np.random.default_rng(7)
    n = 4
    A = rng.normal(size=(n, n))
    K = A @ A.T + n * np.eye(n)
    M = np.eye(n) + 0.1 * np.diag(rng.random(n))
    D = 0.02 * K
    G = np.zeros((n, n))
    G[0, 1], G[1, 0], G[2, 3], G[3, 2] = 0.3, -0.3, 0.2, -0.2
    q, qd, qdd, t, w = (ca.SX.sym(s, 2) if s.startswith("q") else ca.SX.sym(s) for s in ("q", "qd", "qdd", "t", "omega"))
    r2 = q[0] ** 2 + q[1] ** 2
    f = ca.vertcat(0.5 * r2 * q[0] + 0.05 * qd[0] * r2 + 0.1 * qdd[0] * (1 + r2) + 0.01 * ca.sin(w * t) * q[1],
                   0.5 * r2 * q[1] + 0.05 * qd[1] * r2 + 0.1 * qdd[1] * (1 + r2) - 0.02 * w * q[0])
    f_nl = ca.Function("seal_like", [q, qd, qdd, t, w], [f], ["q", "qd", "qdd", "t", "omega"], ["f"])
    u = ca.vertcat(ca.cos(w * t), ca.sin(w * t), 0, 0) * 0.05 * w**2
    f_ex = ca.Function("unbalance_like", [t, w], [u], ["t", "omega"], ["f"])
    return dict(M=M, D=D, K=K, D_omega=G, f_nl=f_nl, f_ex=f_ex, nl_dofs=[2, 3])


def test_branch_coefficients_equal_the_pointwise_ones_and_the_full_methods():
    """coefficients_along (a branch's post-processing, all points at once) on the modal path (the chain) equals
    full_coefficients point by point (a loop of single-point receptances).  On the direct-solve path (gyroscopic
    D_ω), where coefficients_along is full_coefficients point by point, the independent reference is the second
    method: the full harmonic balance of every coordinate at the same ω, which the condensed one reproduces to
    1e-11 of the largest coefficient (its Newton tolerance; test_jacobian_against_finite_differences_... below)."""
    M, C, K = chain(4)
    f_nl, f_ex = chain_functions(4)
    hb, omegas = CondensedHarmonicBalance(M, C, K, 5, f_nl=f_nl, f_ex=f_ex, nl_dofs=[3]), [0.9, 1.1, 1.3]
    Y = np.array([hb.unknowns(hb.solve(w)) for w in omegas])
    along = hb.coefficients_along(Y, omegas)
    one = np.array([hb.full_coefficients(y, w) for y, w in zip(Y, omegas)])
    assert along.shape == (len(omegas), hb.nh, hb.n)
    assert np.abs(along - one).max() <= 1e-13 * np.abs(one).max()
    kw = rotor_like()
    hb, omegas = CondensedHarmonicBalance(H=4, n_time=33, **kw), [1.2, 1.3]
    full = HarmonicBalance(H=4, n_time=33, **kw)
    Y = np.array([hb.unknowns(hb.solve(w)) for w in omegas])
    along = hb.coefficients_along(Y, omegas)
    reference = np.array([full.solve(w).coefficients for w in omegas])
    assert along.shape == reference.shape == (len(omegas), hb.nh, hb.n)
    assert np.abs(along - reference).max() <= 1e-11 * np.abs(reference).max()


def test_jacobian_against_finite_differences_and_full_method_with_gyroscopic_damping():
    kw = rotor_like()
    cond = CondensedHarmonicBalance(H=4, n_time=33, **{k: kw[k] for k in kw})
    full = HarmonicBalance(H=4, n_time=33, **{k: kw[k] for k in kw})
    omega = 1.3
    s_full = full.solve(omega)
    s = cond.solve(omega, s_full)
    assert np.abs(s.coefficients - s_full.coefficients).max() <= 1e-11 * np.abs(s_full.coefficients).max()
    Y = cond.unknowns(s) + 0.01 * np.sin(np.arange(cond.N))  # off the solution, so that F̂ and R are not small
    R, J, Jw = cond.evaluate(Y, omega)
    eps = 1e-6
    fd = np.column_stack([(cond.residual(Y + eps * e, omega) - cond.residual(Y - eps * e, omega)) / (2 * eps)
                          for e in np.eye(cond.N)])
    assert np.abs(J - fd).max() <= 1e-8 * np.abs(J).max()
    fd_w = (cond.residual(Y, omega + eps) - cond.residual(Y, omega - eps)) / (2 * eps)
    assert np.abs(Jw - fd_w).max() <= 1e-7 * (1 + np.abs(Jw).max())


def test_free_rotor_needs_a_stiffness_shift_and_then_equals_the_full_method():
    """Two masses joined by a spring, held only by a nonlinear spring k y + γ y³ on mass 1: K has a rigid-body mode,
    so Z_0 = K is singular; moving a stiffness K_s to the linear part is an identity (the same solution)."""
    M, K = np.eye(2), np.array([[1.0, -1.0], [-1.0, 1.0]])
    D = 0.02 * np.eye(2)
    q, t, w = ca.SX.sym("q"), ca.SX.sym("t"), ca.SX.sym("omega")
    f_nl = ca.Function("support", [q], [2.0 * q + 0.3 * q**3], ["q"], ["f"])
    f_ex = ca.Function("forcing", [t, w], [ca.vertcat(0, 0.2 * ca.cos(w * t))], ["t", "omega"], ["f"])
    with pytest.raises(ModelError, match="stiffness_shift"):
        CondensedHarmonicBalance(M, D, K, 5, f_nl=f_nl, f_ex=f_ex, nl_dofs=[0]).solve(0.7)
    full = HarmonicBalance(M, D, K, 5, f_nl=f_nl, f_ex=f_ex, nl_dofs=[0]).solve(0.7)
    s = CondensedHarmonicBalance(M, D, K, 5, f_nl=f_nl, f_ex=f_ex, nl_dofs=[0], stiffness_shift=2.0).solve(0.7, full)
    assert np.abs(s.coefficients - full.coefficients).max() <= 1e-11 * np.abs(full.coefficients).max()


# -- Floquet multipliers -----------------------------------------------------------------------


@pytest.mark.parametrize("Omega, which", [(1.15, 0), (1.15, -1), (1.6, 0)])
def test_duffing_multipliers_against_variational_equations_and_liouville(Omega, which):
    """H = 13 (the orbit's truncation error below 1e-10); the default steps to the documented ~1e-6, eight times
    as many (error ∝ steps⁻⁴) to 1e-9."""
    hb = duffing(13)
    a = closed_form_amplitudes(Omega)[which]
    s = hb.solve(Omega, np.r_[0.0, closed_form_coefficients(Omega, a), np.zeros(24)])
    z0 = np.r_[s.q(0.0)[0], s.q(0.0, 1)[0]]
    ref = np.linalg.eigvals(monodromy(Omega, z0))
    default = hb.floquet(s)
    assert matched(default.multipliers, ref) <= 1e-6
    fr = hb.floquet(s, 8 * default.steps)
    assert matched(fr.multipliers, ref) <= 1e-9
    # Liouville for x'' + δx' + …: det Φ = exp(−δT), whatever the orbit
    assert abs(fr.log_det - (-DELTA * 2 * np.pi / Omega)) <= 1e-8
    assert abs(fr.liouville_reference - (-DELTA * 2 * np.pi / Omega)) <= 1e-12
    assert fr.liouville_error <= 1e-8
    assert fr.stable == bool(np.all(np.abs(ref) < 1))


def test_compiled_forces_give_the_virtual_machines_numbers():
    """compile_forces (f_nl and its Jacobians in C, the same IEEE operations: rotorgen.runtime.compile's flags keep
    them) leaves the solution and the multipliers as the virtual machine computes them, to round-off, and both
    within 1e-6 of the variational equations' multipliers."""
    Omega = 1.15
    a = closed_form_amplitudes(Omega)[0]
    start = np.r_[0.0, closed_form_coefficients(Omega, a), np.zeros(24)]
    vm, c = duffing(13), duffing(13)
    compile_forces(c)
    s_vm, s_c = vm.solve(Omega, start), c.solve(Omega, start)
    np.testing.assert_allclose(c.unknowns(s_c), vm.unknowns(s_vm), rtol=0, atol=1e-14)
    f_vm, f_c = vm.floquet(s_vm), c.floquet(s_c)
    assert f_c.steps == f_vm.steps and matched(f_c.multipliers, f_vm.multipliers) <= 1e-13
    z0 = np.r_[s_c.q(0.0)[0], s_c.q(0.0, 1)[0]]
    assert matched(f_c.multipliers, np.linalg.eigvals(monodromy(Omega, z0))) <= 1e-6


def test_default_steps_double_while_liouvilles_check_fails(monkeypatch):
    """With the default steps the monodromy doubles them while |ln det Φ − ∮ tr A dt| > LIOUVILLE_TOL·max(1, |∮|),
    at most MAX_STEP_DOUBLINGS times: none on the Duffing orbit at the module's tolerance, all at an unreachable one;
    explicit steps are taken as given."""
    import rotorgen.runtime.numerics.lawson_monodromy as hc

    hb = duffing(9)
    a = closed_form_amplitudes(1.15)[-1]
    s = hb.solve(1.15, np.r_[0.0, closed_form_coefficients(1.15, a), np.zeros(16)])
    base = hb.floquet(s)
    assert base.liouville_error <= hc.LIOUVILLE_TOL * max(1.0, abs(base.liouville_reference))
    monkeypatch.setattr(hc, "LIOUVILLE_TOL", 1e-300)
    doubled = hb.floquet(s)
    assert doubled.steps == base.steps * 2 ** hc.MAX_STEP_DOUBLINGS
    assert doubled.liouville_error < base.liouville_error  # ∝ steps⁻⁴
    assert hb.floquet(s, base.steps).steps == base.steps


def test_stage_jacobians_in_chunks_give_the_monodromy_of_one_call(monkeypatch):
    """The force Jacobians along the orbit evaluated 7 stage times per call (the last call padded: 2·152 + 1 = 305 =
    43·7 + 4), as they are STAGE_CHUNK at a time so that Ctrl-C takes effect between calls: the same monodromy as
    in one call, and the multipliers of the variational equations (DOP853)."""
    import rotorgen.runtime.numerics.lawson_monodromy as hc

    Omega = 1.15
    a = closed_form_amplitudes(Omega)[-1]
    one = duffing(9)
    s = one.solve(Omega, np.r_[0.0, closed_form_coefficients(Omega, a), np.zeros(16)])
    whole = one.floquet(s, 152)
    monkeypatch.setattr(hc, "STAGE_CHUNK", 7)
    hb = duffing(9)
    chunked = hb.floquet(s, 152)
    assert set(hb.lawson._stage_calls) == {7}  # seven at a time, not all at once
    np.testing.assert_allclose(chunked.monodromy, whole.monodromy, rtol=1e-13, atol=1e-13)
    assert chunked.liouville_error == pytest.approx(whole.liouville_error, rel=1e-9, abs=1e-15)
    ref = np.linalg.eigvals(monodromy(Omega, np.r_[s.q(0.0)[0], s.q(0.0, 1)[0]]))
    assert matched(chunked.multipliers, ref) <= 1e-6


def test_doubled_steps_evaluate_only_the_new_stage_times():
    """The stage times of s steps are the even ones of 2s steps: the Jacobians of 2s steps built from those of s
    and the 2s new (odd) times equal the ones evaluated at all 4s + 1 times, exactly (the same Fourier series at the
    same times), and only the new times are evaluated."""
    Omega = 1.15
    hb = duffing(9)
    s = hb.solve(Omega, np.r_[0.0, closed_form_coefficients(Omega, closed_form_amplitudes(Omega)[-1]), np.zeros(16)])
    Y, lawson = hb.unknowns(s), hb.lawson
    whole = lawson.stage_jacobians(Y, Omega, 152)
    lawson._stage_calls.clear()
    refined = lawson.stage_jacobians(Y, Omega, 152, coarse=lawson.stage_jacobians(Y, Omega, 76))
    assert set(lawson._stage_calls) == {153, 152}  # 2·76 + 1 times for the coarse steps, then the 152 new ones
    for a, b in zip(refined, whole):
        assert a.shape == b.shape == (305, 1, 1)
        np.testing.assert_array_equal(a, b)


def test_lawson_steps_converge_at_fourth_order():
    hb = duffing(9)
    Omega = 1.15
    a = closed_form_amplitudes(Omega)[-1]
    s = hb.solve(Omega, np.r_[0.0, closed_form_coefficients(Omega, a), np.zeros(16)])
    ref = np.linalg.eigvals(monodromy(Omega, np.r_[s.q(0.0)[0], s.q(0.0, 1)[0]]))
    err = [matched(hb.floquet(s, steps).multipliers, ref) for steps in (16, 32, 64)]
    orders = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all(orders > 3.5), (err, orders)


@pytest.mark.parametrize("steps, group", [(21, 1), (21, 4), (21, 8), (21, 30), (16, 8)])
def test_grouped_product_of_the_step_maps_equals_the_step_by_step_product(steps, group):
    """_product's grouping (D^k + Ũ P̃ for k steps at a time) and its real modal form (all in real arithmetic, D's
    2×2 blocks) are algebra, not approximations: equal to the plain product Π_j (D + Ut V_j), step by step in complex arithmetic, at round-off
    (a random real matrix's eigenpairs, including real eigenvalues, and a remainder group when k ∤ s)."""
    from rotorgen.runtime.numerics.lawson_monodromy import _conjugate_pairs, _product, _to_real_columns, _to_real_rows

    rng = np.random.default_rng(3)
    N, r = 12, 3
    lam, V = np.linalg.eig(rng.normal(size=(N, N)) - 2 * np.eye(N))
    Vinv = np.linalg.inv(V)
    pairs = _conjugate_pairs(lam)
    assert pairs is not None and 0 < 2 * pairs.size < N  # complex pairs and real eigenvalues both present
    d = np.exp(0.1 * lam)
    Ut, Vt = Vinv @ rng.normal(size=(N, r)) * 0.1, rng.normal(size=(steps, r, N)) @ V
    X = np.eye(N, dtype=complex)
    for Vj in Vt:
        X = d[:, None] * X + Ut @ (Vj @ X)
    expected = V @ X @ Vinv
    # in the real modal coordinates T ξ: T Ut and Vt T⁻¹ real (their rows, columns of a pair conjugate)
    real_maps = _product(d, _to_real_rows(Ut, pairs), _to_real_columns(Vt, pairs), pairs, group)
    real = _to_real_columns(V, pairs) @ real_maps @ _to_real_rows(Vinv, pairs)
    complex_ = V @ _product(d, Ut, Vt, None, group) @ Vinv
    scale = np.abs(expected).max()
    assert np.isrealobj(real_maps)
    assert np.abs(real - expected).max() <= 1e-12 * scale
    assert np.abs(complex_ - expected).max() <= 1e-12 * scale


def test_seal_like_acceleration_dependence_against_matrix_exponential():
    """f = μ q̈ + c q̇ + k q on one coordinate of a gyroscopic 4-DOF system is linear: the monodromy is e^{AT} of the
    system with M + μ, D + c, K + k at that coordinate, which checks the q̈ elimination (I + J_q̈ S M⁻¹ Sᵀ)⁻¹."""
    kw = rotor_like()
    mu, c, k = 0.3, 0.05, 0.7
    q, qd, qdd = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("qdd", 2)
    f_nl = ca.Function("linear_seal", [q, qd, qdd], [mu * qdd + c * qd + k * q], ["q", "qd", "qdd"], ["f"])
    kw.update(f_nl=f_nl)
    hb = CondensedHarmonicBalance(H=3, n_time=21, **kw)
    omega = 1.1
    s = hb.solve(omega)
    S = [2, 3]
    M, D, K = kw["M"].copy(), kw["D"] + omega * kw["D_omega"], kw["K"].copy()
    M[S, S] += mu
    D[S, S] += c
    K[S, S] += k
    n = 4
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    expected = scipy.linalg.expm(A * 2 * np.pi / omega)
    fr = hb.floquet(s, 512)  # Lawson's RK4 is not exact for a B that does not commute with A₀: error ~ h⁴
    assert np.abs(fr.monodromy - expected).max() <= 1e-9 * np.abs(expected).max()
    assert abs(fr.log_det - np.trace(A) * 2 * np.pi / omega) <= 1e-9


# -- continuation ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def chain_branch():
    M, C, K = chain(4)
    f_nl, f_ex = chain_functions(4)
    hb = CondensedHarmonicBalance(M, C, K, 7, f_nl=f_nl, f_ex=f_ex, nl_dofs=[3])
    return hb, hb.continue_branch((0.7, 1.6), h0=0.01, h_max=0.05, stability=True)


def test_chain_folds_equal_the_full_methods_and_multiplier_one_there(chain_branch):
    hb, br = chain_branch
    M, C, K = chain(4)
    f_nl, f_ex = chain_functions(4)
    full_hb = HarmonicBalance(M, C, K, 7, f_nl=f_nl, f_ex=f_ex, nl_dofs=[3])
    full = full_hb.continue_branch((0.7, 1.6), h0=0.01, h_max=0.05, stability=False)
    folds = fold_solutions(hb, br)
    assert br.status == "completed" and len(folds) == 2
    assert np.allclose(sorted(f.omega for f in folds), sorted(f.omega for f in fold_solutions(full_hb, full)), rtol=0,
                       atol=1e-8)
    for f in folds:  # a real multiplier through +1 at a fold
        mu = hb.floquet(f).multipliers
        assert np.min(np.abs(mu - 1)) <= 1e-5


def test_chain_branch_unstable_between_folds_and_against_time_integration(chain_branch):
    """Stable, then unstable from the first fold to the second, then stable (a saddle-node pair), and a stable
    orbit of the branch is periodic under an independent integration."""
    hb, br = chain_branch
    lo, hi = sorted(f.lam for f in br.points_of("fold"))
    changes = np.flatnonzero(np.diff(br.stable.astype(int)))
    assert len(changes) == 2 and br.stable[0] and br.stable[-1]
    unstable = br.lam[changes[0] + 1 : changes[1] + 1]
    assert np.all((unstable >= lo - 1e-9) & (unstable <= hi + 1e-9))
    M, C, K = chain(4)
    i = int(np.flatnonzero(br.stable & (np.abs(br.lam - 1.0) < 0.05))[0])
    s = hb.solution(hb.coefficients_along(br.u, br.lam)[i][:, 3], br.lam[i])

    def rhs(t, z):
        x, v = z[:4], z[4:]
        f = np.zeros(4)
        f[3] = 0.3 * np.cos(br.lam[i] * t) - 0.1 * x[3] ** 3
        return np.r_[v, f - C @ v - K @ x]

    T = 2 * np.pi / br.lam[i]
    z0 = np.r_[s.q(0.0)[:, 0], s.q(0.0, 1)[:, 0]]
    z = solve_ivp(rhs, (0, T), z0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    assert np.abs(z - z0).max() <= 1e-7 * np.abs(z0).max()


def test_duffing_folds_at_the_closed_form_for_H1():
    hb = duffing(1)
    br = hb.continue_branch((0.5, 2.0), h0=0.02, h_max=0.1, stability=True)
    expected = [w for w, _ in closed_form_folds()]
    assert np.allclose(sorted(f.omega for f in fold_solutions(hb, br)), sorted(expected), rtol=0, atol=1e-9)


def test_steady_state_orbit_is_the_stable_solution():
    """At Ω = 1.6 the attractor from rest (DOP853 to steady state) is the branch's stable lower solution."""
    Omega = 1.6
    z, _ = steady_state(Omega, [0.0, 0.0])
    hb = duffing(9)
    s = hb.solve(Omega, np.r_[0.0, z[0], z[1] / Omega, np.zeros(16)])
    assert np.abs(np.r_[s.q(0.0)[0], s.q(0.0, 1)[0]] - z).max() <= 1e-9
    assert hb.floquet(s).stable


# -- bad input ---------------------------------------------------------------------------------


def test_bad_inputs_name_the_field():
    M, C, K = chain(3)
    f_nl, f_ex = chain_functions(3)
    with pytest.raises(ModelError, match="nl_dofs = \\[5\\]"):
        CondensedHarmonicBalance(M, C, K, 3, f_nl=f_nl, f_ex=f_ex, nl_dofs=[5])
    with pytest.raises(ModelError, match="f_nl is None"):
        CondensedHarmonicBalance(M, C, K, 3, f_nl=None, f_ex=f_ex, nl_dofs=[2])
    with pytest.raises(ModelError, match="stiffness_shift has shape"):
        CondensedHarmonicBalance(M, C, K, 3, f_nl=f_nl, f_ex=f_ex, nl_dofs=[2], stiffness_shift=np.ones(2))
    with pytest.raises(ModelError, match="D has shape"):
        CondensedHarmonicBalance(M, C[:2], K, 3, f_nl=f_nl, f_ex=f_ex, nl_dofs=[2])
    with pytest.raises(ModelError, match="floquet_steps = 1"):
        CondensedHarmonicBalance(M, C, K, 3, f_nl=f_nl, f_ex=f_ex, nl_dofs=[2], floquet_steps=1)
    with pytest.raises(ModelError, match="initial Y has 2 entries"):
        CondensedHarmonicBalance(M, C, K, 3, f_nl=f_nl, f_ex=f_ex, nl_dofs=[2]).solve(1.0, np.zeros(2))


# -- limit cycles (autonomous, ω unknown) -------------------------------------------------------


def van_der_pol(H):
    """ẍ − μ(1 − x²)ẋ + x = 0 in the condensed form: D + μ D_ω with D = 0, D_ω = −1, f_nl = μ x² ẋ (μ the speed)."""
    from rotorgen.runtime.numerics.hb_limit_cycles import CondensedLimitCycles

    q, qd, w = ca.SX.sym("q"), ca.SX.sym("qd"), ca.SX.sym("omega")
    f_nl = ca.Function("van_der_pol", [q, qd, w], [w * q**2 * qd], ["q", "qd", "omega"], ["f"])
    return CondensedLimitCycles(CondensedHarmonicBalance([[1.0]], [[0.0]], [[1.0]], H, f_nl=f_nl, D_omega=[[-1.0]]))


def van_der_pol_reference(mu):
    """Period, max x and the nontrivial multiplier exp(∮ μ(1 − x²) dt) (Liouville, the trivial one being 1) of the
    van der Pol cycle by DOP853 at rtol = atol = 1e-13, the period between upward zero crossings after 200 s."""
    def rhs(t, z):
        return [z[1], mu * (1 - z[0] ** 2) * z[1] - z[0]]

    def up(t, z):
        return z[0]

    up.direction = 1
    sol = solve_ivp(rhs, (0, 200), [2.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-13, events=up, dense_output=True)
    a, b = sol.t_events[0][-2:]
    t = np.linspace(a, b, 40001)
    x = sol.sol(t)[0]
    return b - a, x.max(), float(np.exp(scipy.integrate.simpson(mu * (1 - x**2), x=t)))


def test_van_der_pol_cycle_against_time_integration_and_liouville():
    """μ = 1: the period 6.6632868593 (DOP853 here; the published value is 6.663286859323), the amplitude and the
    nontrivial multiplier; the trivial multiplier within 1e-6 of 1."""
    lc = van_der_pol(25)
    c = lc.solve(1.0, lc.guess(1.0, 2.0))
    T, A, mu2 = van_der_pol_reference(1.0)
    assert abs(c.period - T) <= 1e-10 * T
    x = c.solution.q(np.linspace(0, c.period, 20001))[0]
    assert abs(x.max() - A) <= 1e-7 * A
    assert c.multipliers.shape == (1,) and abs(c.multipliers[0] - mu2) <= 1e-6
    assert c.trivial_error <= 1e-6 and c.liouville_error <= 1e-5 and c.stable
    assert abs(c.solution.coefficients[2, 0]) <= 1e-12  # the phase condition: b₁ = 0


def test_van_der_pol_branch_in_the_parameter():
    """Continued in μ from 0.5 to 1.5: the period at the branch's points against DOP853; stable throughout."""
    lc = van_der_pol(25)
    start = lc.solve(0.5, lc.guess(1.0, 2.0))
    br = lc.continue_branch(start, 1.5, h0=0.05, h_max=0.2)
    assert br.status == "completed" and br.lam[-1] >= 1.5 and np.all(br.stable)
    for i in (len(br.lam) // 2, len(br.lam) - 1):
        T = van_der_pol_reference(br.lam[i])[0]
        assert abs(2 * np.pi / br.u[i, -1] - T) <= 1e-9 * T


def test_whirl_cycle_of_a_gyroscopic_rotor_against_shooting():
    """A Jeffcott-like rotor (x, y), anisotropic, with a gyroscopic D_ω, a cross-coupled force that grows with the
    speed (a seal's) and a nonlinear damping c₃ r² q̇: past its Hopf point a whirl cycle (an ellipse with
    harmonics), which the condensed harmonic balance must give as runtime/numerics/limit_cycles.py's shooting does
    (period, start point, multipliers)."""
    from rotorgen.runtime.numerics.hb_limit_cycles import CondensedLimitCycles
    from rotorgen.runtime.numerics.limit_cycles import LimitCycles

    M, K, D, g = np.eye(2), np.diag([1.0, 1.2]), 0.04 * np.eye(2), 0.1
    Dw = np.array([[0.0, g], [-g, 0.0]])
    kc, c3 = 0.08, 0.2  # cross-coupling kc·p (p the speed), nonlinear damping c₃ r² q̇

    def force(q, qd, p):
        return ca.vertcat(kc * p * q[1], -kc * p * q[0]) + c3 * (q[0] ** 2 + q[1] ** 2) * qd

    q, qd, w = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("omega")
    f_nl = ca.Function("seal_like", [q, qd, w], [force(q, qd, w)], ["q", "qd", "omega"], ["f"])
    lc = CondensedLimitCycles(CondensedHarmonicBalance(M, D, K, 9, f_nl=f_nl, D_omega=Dw))
    p = 1.5
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-(K + kc * p * np.array([[0, 1], [-1, 0]])), -(D + p * Dw)]])
    ev, vec = np.linalg.eig(A)
    j = np.argmax(np.where(ev.imag > 0, ev.real, -np.inf))  # the unstable pair, Im λ > 0
    assert ev[j].real > 0 and ev[j].imag > 0  # the equilibrium is unstable at p: past the Hopf point
    c = lc.solve(p, lc.guess(ev[j].imag, 0.5, shape=vec[:2, j]))
    assert np.abs(c.solution.coefficients[1:3]).max() > 0.1  # a cycle, not the equilibrium (Y = 0 solves too)
    z, P = ca.SX.sym("z", 4), ca.SX.sym("p", 1)
    zdot = ca.vertcat(z[2:], -ca.mtimes(ca.DM(K), z[:2]) - ca.mtimes(ca.DM(D), z[2:])
                      - P[0] * ca.mtimes(ca.DM(Dw), z[2:]) - force(z[:2], z[2:], P[0]))
    sh = LimitCycles(ca.Function("rotor", [z, P], [zdot], ["z", "p"], ["zdot"]), [p], ("speed",), n_steps=200)
    z0 = np.r_[c.solution.q(0.0)[:, 0], c.solution.q(0.0, 1)[:, 0]]
    ref = sh.solve(z0, c.period, [p])
    assert abs(c.period - ref.period) <= 1e-8 * ref.period
    assert np.abs(z0 - ref.z0).max() <= 1e-7 * np.abs(ref.z0).max()
    assert matched(c.multipliers, ref.multipliers) <= 1e-5
    assert c.trivial_error <= 1e-5 and ref.trivial_error <= 1e-5


def test_whirl_branch_shrinks_to_the_hopf_point_of_the_equilibrium():
    """The same rotor continued down in the speed: near a supercritical Hopf point the cycle's amplitude² is linear
    in p − p_H (normal form) and ω tends to the critical eigenvalue's; p_H, ω_H from the linearisation's
    eigenvalues (Brent on max Re λ), independent of the harmonic balance."""
    from scipy.optimize import brentq

    from rotorgen.runtime.numerics.hb_limit_cycles import CondensedLimitCycles

    M, K, D, g, kc, c3 = np.eye(2), np.diag([1.0, 1.2]), 0.04 * np.eye(2), 0.1, 0.08, 0.2
    Dw = np.array([[0.0, g], [-g, 0.0]])
    q, qd, w = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("omega")
    f = ca.vertcat(kc * w * q[1], -kc * w * q[0]) + c3 * (q[0] ** 2 + q[1] ** 2) * qd
    lc = CondensedLimitCycles(CondensedHarmonicBalance(M, D, K, 9, f_nl=ca.Function("seal_like", [q, qd, w], [f],
                                                                                   ["q", "qd", "omega"], ["f"]),
                                                       D_omega=Dw))

    def eig(p):
        A = np.block([[np.zeros((2, 2)), np.eye(2)], [-(K + kc * p * np.array([[0, 1], [-1, 0]])), -(D + p * Dw)]])
        ev, vec = np.linalg.eig(A)
        j = np.argmax(np.where(ev.imag > 0, ev.real, -np.inf))
        return ev[j], vec[:2, j]

    p_h = brentq(lambda p: eig(p)[0].real, 0.1, 1.5, xtol=1e-14)
    w_h = eig(p_h)[0].imag
    start = lc.solve(1.5, lc.guess(eig(1.5)[0].imag, 0.5, shape=eig(1.5)[1]))
    br = lc.continue_branch(start, p_h + 0.02, h0=0.02, h_max=0.05)
    assert br.status == "completed" and np.all(br.stable)
    amp2 = np.array([(lc.hb.solution(u[:-1], u[-1], speed=p).amplitude[1] ** 2).sum() for u, p in zip(br.u, br.lam)])
    near = br.lam < p_h + 0.06
    slope, icpt = np.polyfit(br.lam[near], amp2[near], 1)
    assert abs(-icpt / slope - p_h) <= 2e-3 * p_h  # amplitude² → 0 at the Hopf point
    assert abs(br.u[-1, -1] - w_h) <= 2e-3 * w_h


def test_interpolated_jacobians_are_exact_for_a_polynomial_force_and_the_multiplier_rule_converges():
    """van der Pol, H = 25, μ = 1: its force Jacobians μx², 2μxẋ along the orbit are trigonometric polynomials of
    degree 2H = 50, so their interpolation from n = 128 > 2·50 equidistant samples is exact and the monodromy is
    the direct one to rounding; with the multiplier stopping rule (1e-8) the nontrivial multiplier is Liouville's
    exp(∮ μ(1 − x²) dt) of the DOP853 orbit (van_der_pol_reference) to 1e-6."""
    lc = van_der_pol(25)
    c = lc.solve(1.0, lc.guess(1.0, 2.0), stability=False)
    lw = lc.hb.lawson
    direct = lw.monodromy(c.u[:-1], c.u[-1], None, 1.0, multiplier_tol=1e-8)
    lw.jacobian_samples = 128
    try:
        interpolated = lw.monodromy(c.u[:-1], c.u[-1], None, 1.0, multiplier_tol=1e-8)
    finally:
        lw.jacobian_samples = None
    assert interpolated[2] == direct[2]  # the same steps
    assert np.max(np.abs(interpolated[1] - direct[1])) <= 1e-10 * np.max(np.abs(direct[1]))
    mu = np.sort(np.abs(np.linalg.eigvals(interpolated[1])))
    assert abs(mu[0] - van_der_pol_reference(1.0)[2]) <= 1e-6 and abs(mu[1] - 1) <= 1e-6
