"""Shooting, Floquet multipliers and periodic-branch continuation on the Duffing and Mathieu oscillators."""

import dataclasses
import re

import casadi as ca
import numpy as np
import pytest
import scipy.optimize
from scipy.special import mathieu_a, mathieu_b

from rotorgen.runtime.numerics.continuation import EvaluationFailure
from rotorgen.runtime.numerics.shooting import ForcedSystem, Shooting, ShootingConvergenceError, ShootingError

DELTA, GAMMA, FORCE = 0.05, 0.1, 0.18  # NLvib's first example (Krack & Gross 2019, ch. 4; examples/01_Duffing)


def duffing(n_steps=50, **kw):
    """x'' + δx' + x + γx³ = F cos Ωt as ż = f(z, t, p), z = (x, x'), p = (Ω, F)."""
    z, t, p = ca.SX.sym("z", 2), ca.SX.sym("t"), ca.SX.sym("p", 2)
    zdot = ca.vertcat(z[1], -DELTA * z[1] - z[0] - GAMMA * z[0] ** 3 + p[1] * ca.cos(p[0] * t))
    f = ca.Function("duffing", [z, t, p], [zdot], ["z", "t", "p"], ["zdot"])
    return Shooting(ForcedSystem(f, (0.7, FORCE), 0, parameter_names=("Omega", "F")), n_steps=n_steps, **kw)


def mathieu_duffing(delta, eps=0.2, gamma=0.5, n_steps=50):
    """x'' + δx' + (1 + ε cos Ωt) x + γx³ = 0, p = (Ω, δ, ε, γ); x = 0 is always a solution."""
    z, t, p = ca.SX.sym("z", 2), ca.SX.sym("t"), ca.SX.sym("p", 4)
    zdot = ca.vertcat(z[1], -p[1] * z[1] - (1 + p[2] * ca.cos(p[0] * t)) * z[0] - p[3] * z[0] ** 3)
    f = ca.Function("mathieu_duffing", [z, t, p], [zdot], ["z", "t", "p"], ["zdot"])
    return Shooting(ForcedSystem(f, (2.4, delta, eps, gamma), 0, parameter_names=("Omega", "delta", "epsilon", "gamma")),
                    n_steps=n_steps)


def hb1_folds():
    """Folds of the first-order harmonic balance x = a cos(Ωt − φ): H(y, Ω) = ((1 − Ω² + ¾γy)² + δ²Ω²) y − F² = 0
    with y = a² (Krack & Gross 2019, ch. 4), and ∂H/∂y = 0."""
    def eqs(v):
        y, W = v
        k = 1 - W**2 + 0.75 * GAMMA * y
        return [(k**2 + (DELTA * W) ** 2) * y - FORCE**2, k**2 + 1.5 * GAMMA * k * y + (DELTA * W) ** 2]

    return sorted(scipy.optimize.fsolve(eqs, g, xtol=1e-12)[1] for g in ([1.0, 1.1], [8.0, 1.28]))


@pytest.fixture(scope="module")
def duffing_branch():
    sh = duffing()
    return sh, sh.continue_branch([0.3, 0.0], "Omega", lam_range=(0.7, 2.0), h0=0.02, h_max=0.3)


def test_duffing_two_folds_consistent_from_both_directions_and_step_sizes(duffing_branch):
    sh, b = duffing_branch
    assert b.status == "completed" and b.lam[-1] >= 2.0
    folds = sorted(f.lam for f in b.points_of("fold"))
    assert len(folds) == 2 and 1.1 < folds[0] < folds[1] < 1.3
    back = sh.continue_branch([0.05, 0.0], "Omega", p=(2.0, FORCE), lam_range=(0.7, 2.0), h0=0.05, h_max=0.1, direction=-1)
    assert np.allclose(sorted(f.lam for f in back.points_of("fold")), folds, rtol=0, atol=1e-10)
    # a finer integrator (100 steps per period instead of 50) moves the folds by less than 1e-8
    fine = duffing(n_steps=100)
    for f in b.points_of("fold"):
        i, h = f.after, b.step[f.after + 1]  # restart from the point before the fold with the step that passed it
        near = fine.continue_branch(b.u[i], "Omega", p=(b.lam[i], FORCE), h0=h, h_max=h, max_points=3,
                                 direction=int(np.sign(b.tangent[i, -1])))
        assert [abs(g.lam - f.lam) < 1e-8 for g in near.points_of("fold")] == [True]
    # first-order harmonic balance has its folds close to, not at, the exact ones: 1e-4 < |difference| < 1e-2
    diff = np.abs(np.array(hb1_folds()) - np.array(folds))
    assert np.all((diff > 1e-4) & (diff < 1e-2)), diff


def test_duffing_fold_multiplier_and_liouville(duffing_branch):
    sh, b = duffing_branch
    for f in b.points_of("fold"):
        assert np.min(np.abs(f.spectrum - 1.0)) < 1e-6  # Φ − I singular at a fold of a forced system
        # an independent integrator (CVODES, BDF, 1e-12) confirms: the orbit and its multiplier 1
        ref = duffing(integrator="cvodes").orbit(f.u, (f.lam, FORCE))
        assert ref.residual < 1e-8 and np.min(np.abs(ref.multipliers - 1.0)) < 1e-6
    for i in range(0, len(b.lam), 10):
        o = sh.orbit_on(b, i)
        # Liouville: det Φ = exp(∮ tr A dt) = exp(−δ T), T = 2π/Ω, since tr ∂f/∂z = −δ
        assert abs(np.log(np.prod(o.multipliers).real) + DELTA * 2 * np.pi / b.lam[i]) < 1e-10
        assert o.diagnostic < 1e-10 and o.residual < 1e-9
        assert np.max(np.abs(o.z[-1] - o.z[0])) < 1e-9 and o.method == "shooting" and o.nonsmooth == "smooth"


def test_duffing_middle_branch_unstable_outer_stable(duffing_branch):
    _, b = duffing_branch
    i_fold = sorted(f.after for f in b.points_of("fold"))
    assert np.all(b.stable[: i_fold[0] + 1]) and np.all(b.stable[i_fold[1] + 1:])
    middle = slice(i_fold[0] + 1, i_fold[1] + 1)
    assert not np.any(b.stable[middle])
    mu = b.spectrum[middle]
    assert np.all(np.abs(mu.imag[:, 0]) == 0) and np.all(mu.real[:, 0] > 1) and np.all(np.abs(mu[:, 1]) < 1)


def test_multiple_shooting_gives_the_same_orbit():
    sh1, sh3 = duffing(), duffing(n_segments=3)
    o1, o3 = sh1.solve([2.0, 0.0], (1.2, FORCE)), sh3.solve([2.0, 0.0], (1.2, FORCE))
    assert np.allclose(o1.z0, o3.z0, atol=1e-10) and np.allclose(o1.multipliers, o3.multipliers, atol=1e-10)


def test_multiple_shooting_jacobian_equals_central_differences():
    """r_u (the segments' Φ_k on the diagonal, −I beside) and r_p of three segments against central differences of
    the residual (step 1e-6: truncation ~1e-12, round-off ~1e-10), away from any orbit."""
    sh = duffing(n_steps=30, n_segments=3)
    u, p = np.array([0.3, 0.1, -0.2, 0.4, 0.5, -0.1]), np.array([1.2, FORCE])
    _, r_u, r_p, _ = (np.array(a) for a in sh.jacobian(u, p))

    def r(u, p):
        return np.array(sh.residual(u, p)).ravel()

    e = 1e-6
    fd_u = np.column_stack([(r(u + e * d, p) - r(u - e * d, p)) / (2 * e) for d in np.eye(6)])
    fd_p = np.column_stack([(r(u, p + e * d) - r(u, p - e * d)) / (2 * e) for d in np.eye(2)])
    np.testing.assert_allclose(r_u, fd_u, rtol=0, atol=1e-8)
    np.testing.assert_allclose(r_p, fd_p, rtol=0, atol=1e-8)


def test_mathieu_transition_curves_from_floquet_multipliers():
    """Undamped x'' + (1 + ε cos Ωt) x = 0 is Mathieu's y'' + (a − 2q cos 2τ) y = 0 with τ = Ωt/2, a = 4/Ω²,
    q = −2ε/Ω²; the first tongue's edges (multiplier −1) are a = a₁(q), b₁(q) (scipy's characteristic values; a₁(−q)
    = b₁(q)).  The period doublings of x = 0 must lie on them; to first order they are Ω = 2 ± ε/2."""
    eps = 0.2
    b = mathieu_duffing(0.0, eps).continue_branch([0.0, 0.0], "Omega", lam_range=(1.6, 2.4), h0=0.05, h_max=0.1,
                                               direction=-1, detect=("PD",))
    pd = sorted(s.lam for s in b.points_of("PD"))
    exact = sorted(scipy.optimize.brentq(lambda W: 4 / W**2 - fn(1, 2 * eps / W**2), 1.5, 2.5) for fn in (mathieu_a, mathieu_b))
    assert len(pd) == 2 and np.allclose(pd, exact, rtol=0, atol=1e-9)
    assert np.allclose(pd, [2 - eps / 2, 2 + eps / 2], atol=eps**2 / 8)  # first order, error O(ε²)


def test_period_doubling_of_the_damped_parametric_oscillator_and_branch_switching():
    """Damped: x = 0 loses stability where (1 − ω²)² + δ²ω² = ε²/4, ω = Ω/2 (first-order harmonic balance of
    x = a cos ωt + b sin ωt; Nayfeh & Mook, *Nonlinear Oscillations*, §5.7), to O(ε²).  The 2T orbits born there have
    amplitude a² = (4/3γ)(ω² − 1 ± √(ε²/4 − δ²ω²)): from the upper edge the − sign (unstable, coexisting with the
    stable x = 0), from the lower edge the + sign (stable, inside the tongue where x = 0 is unstable)."""
    delta, eps, gamma = 0.02, 0.2, 0.5
    sh = mathieu_duffing(delta, eps, gamma)
    b = sh.continue_branch([0.0, 0.0], "Omega", lam_range=(1.6, 2.4), h0=0.05, h_max=0.1, direction=-1)
    pds = sorted(b.points_of("PD"), key=lambda s: s.lam)
    w2 = np.roots([1, 0, -2 + delta**2, 0, 1 - eps**2 / 4])
    first_order = np.sort(2 * np.abs(w2[w2.real > 0]))
    assert len(pds) == 2 and np.allclose([s.lam for s in pds], first_order, atol=eps**2 / 8)
    for s in pds:
        assert np.min(np.abs(s.spectrum + 1)) < 1e-9
    for s, sign, stable in ((pds[1], -1, False), (pds[0], +1, True)):
        sh2, b2 = sh.switch_period_doubling(s, "Omega", h=0.05, h_max=0.1, lam_range=(1.6, 2.3), max_points=8)
        assert b2.status == "completed" and np.all(b2.lam[1:] > s.lam)  # hardening: the 2T branch bends right
        o = sh2.orbit_on(b2, len(b2.lam) - 1)
        assert abs(o.period - 2 * 2 * np.pi / b2.lam[-1]) < 1e-12 and o.residual < 1e-9 and o.diagnostic < 1e-10
        half = len(o.t) // 2  # t = T: a genuine 2T orbit is not back at its start, but x(T) = −x(0)-like
        assert np.max(np.abs(o.z[half] - o.z[0])) > 0.1
        assert o.stable == stable and np.all(b2.stable[1:] == stable)
        w = b2.lam[-1] / 2
        a_hb = np.sqrt(4 / (3 * gamma) * (w**2 - 1 + sign * np.sqrt(eps**2 / 4 - (delta * w) ** 2)))
        assert abs(np.max(np.abs(o.z[:, 0])) - a_hb) < 0.05 * a_hb  # first-order HB, a few % off at a ~ 0.5


def test_bad_inputs_name_the_field():
    z, t, p = ca.SX.sym("z", 2), ca.SX.sym("t"), ca.SX.sym("p", 1)
    f = ca.Function("f", [z, t, p], [z], ["z", "t", "p"], ["zdot"])
    with pytest.raises(ShootingError, match="omega_index = 3"):
        ForcedSystem(f, (1.0,), 3)
    with pytest.raises(ShootingError, match="n_periods = 0"):
        ForcedSystem(f, (1.0,), 0, n_periods=0)
    with pytest.raises(ShootingError, match="inputs are named"):
        ForcedSystem(ca.Function("g", [z, t, p], [z]), (1.0,))
    with pytest.raises(ShootingError, match="'Om' unknown"):
        Shooting(ForcedSystem(f, (1.0,), parameter_names=("Omega",))).zero_problem("Om")
    with pytest.raises(ShootingError, match=r"degree = 0; allowed: an integer 1 \.\. 9"):
        Shooting(ForcedSystem(f, (1.0,)), degree=0)


def test_duffing_fold_continued_in_the_forcing(duffing_branch):
    """The upper fold continued in (Ω, F) by the minimally extended system: every point is a fold of the periodic
    problem at its own F (a multiplier 1, Φ − I singular), and the fold moves down in Ω as F falls (the backbone
    ω² = 1 + ¾γa² at smaller amplitude; Krack & Gross 2019, ch. 4)."""
    from rotorgen.runtime.numerics.fold_continuation import fold_problem

    sh, b = duffing_branch
    upper = max(b.points_of("fold"), key=lambda f: f.lam)
    problem, U0, F0 = fold_problem(sh.residual, (upper.lam, FORCE), 0, 1, upper, names=("Omega", "F"))
    curve = problem.continue_branch(U0, F0, h0=0.01, h_max=0.02, direction=-1, max_points=6, detect=())
    assert curve.status == "completed" and curve.lam[-1] < FORCE - 0.003
    assert np.all(np.diff(curve.u[:, -1]) < 0)
    for U, F in zip(curve.u, curve.lam):
        o = sh.orbit(U[:2], (U[-1], F))
        assert o.residual < 1e-10 and np.min(np.abs(o.multipliers - 1)) < 1e-8


def limited(n_steps=20, **kw):
    """x'' + δx' + x/√(1 − x²) = F cos Ωt: a spring that hardens without bound towards |x| = 1 and is undefined
    beyond, so that a collocation stage beyond |x| = 1 makes the step's Newton iteration fail (NaN); p = (Ω, F)."""
    z, t, p = ca.SX.sym("z", 2), ca.SX.sym("t"), ca.SX.sym("p", 2)
    zdot = ca.vertcat(z[1], -DELTA * z[1] - z[0] / ca.sqrt(1 - z[0] ** 2) + p[1] * ca.cos(p[0] * t))
    f = ca.Function("limited", [z, t, p], [zdot], ["z", "t", "p"], ["zdot"])
    return Shooting(ForcedSystem(f, (2.0, FORCE), 0, parameter_names=("Omega", "F")), n_steps=n_steps, **kw)


def test_inner_solver_failure_says_where_and_continuation_recovers_from_it(tmp_path, monkeypatch):
    """Segment starts at x = ±0.9, beyond which the first shooting correction puts a collocation stage past |x| = 1:
    a step's Newton iteration (CasADi's fast_newton) fails inside the shooting Newton.  The user gets a
    ShootingConvergenceError naming the parameters, the iteration, the segment, the step and its times and the stage
    residual, the same from the interpreted functions and from compiled C (which cannot raise: its stage residuals
    are checked), not CasADi's raw RuntimeError or a NaN orbit; inside a continuation the same failure is a
    rejected step that the step halving recovers."""
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    guess = [0.9, 0.0, -0.9, 0.0]
    messages = []
    for sh in (limited(n_segments=2), limited(n_segments=2, compile=True)):
        with pytest.raises(ShootingConvergenceError) as info:
            sh.solve(guess, (2.0, FORCE))
        assert isinstance(info.value, EvaluationFailure)  # what continue_branch counts as a failed corrector
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    message = messages[0]
    assert "Omega = 2, F = 0.18" in message
    assert re.search(r"shooting Newton iteration \d+ of 30", message)
    assert re.search(r"in segment [01] of 2 \(numbered from 0\), step \d+ of 10, t from [0-9.]+ to [0-9.]+ s", message)
    assert "max |G| / (1 + max |X|) = nan" in message

    failures = []
    problem = sh.zero_problem("Omega", (2.0, FORCE))

    def evaluate(u, lam):
        try:
            return problem.evaluate(u, lam)
        except ShootingConvergenceError as e:
            failures.append(e)
            raise

    start = sh.solve([0.0, 0.0], (2.0, FORCE))
    u0 = sh.segment_starts(start.z0, (2.0, FORCE))
    b = dataclasses.replace(problem, evaluate=evaluate, residual=None).continue_branch(u0, 2.0, h0=2e3, h_max=2e3,
                        max_points=3, detect=())
    assert failures and b.status == "completed" and b.rejected >= 1 and len(b.lam) == 3
    assert np.max(np.abs(np.array(sh.residual(b.u[-1], (b.lam[-1], FORCE))))) < 1e-8


def test_compiled_shooting_matches_the_interpreted_functions(tmp_path, monkeypatch):
    """compile=True evaluates generated, compiled C (STYLE: compare it with the symbolic function to many digits):
    the same residual and Jacobian to 1e-12, and the same folds on the continued branch."""
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    sh, shc = duffing(n_steps=10), duffing(n_steps=10, compile=True)
    assert shc.compile_seconds > 0 and sh.compile_seconds == 0
    u, p = [0.8, -0.3], (1.2, FORCE)
    for a, b in zip(sh.jacobian(u, p), shc.evaluate_jacobian(u, p)):
        assert np.allclose(np.array(a), np.array(b), rtol=0, atol=1e-12)
    r, stage = shc.evaluate_residual(u, p)  # the evaluated functions add each step's stage residual (converged here)
    assert np.allclose(np.array(sh.residual(u, p)), np.array(r), rtol=0, atol=1e-12) and np.max(np.array(stage)) < 1e-12
    kw = dict(lam_range=(0.7, 2.0), h0=0.02, h_max=0.3)
    folds = [sorted(f.lam for f in s.continue_branch([0.3, 0.0], "Omega", **kw).points_of("fold")) for s in (sh, shc)]
    assert len(folds[0]) == 2 and np.allclose(folds[0], folds[1], rtol=0, atol=1e-10)
    with pytest.raises(ShootingError, match="compile = True with integrator = 'cvodes'"):
        duffing(integrator="cvodes", compile=True)
