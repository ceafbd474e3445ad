"""Pseudo-arclength continuation on algebraic problems whose folds are known in closed form."""

import dataclasses

import casadi as ca
import numpy as np
import pytest

from rotorgen.runtime.numerics.continuation import ContinuationError, ZeroProblem
from rotorgen.runtime.numerics.fold_continuation import fold_problem


def cubic(mu=0.0):
    """G(u, p) = u − u³ − λ + μu² with p = (λ, μ): for μ = 0 the folds of λ = u − u³ are at u = ±1/√3,
    λ = ±2/(3√3) (dλ/du = 1 − 3u² = 0)."""
    u, p = ca.SX.sym("u", 1), ca.SX.sym("p", 2)
    return ca.Function("cubic", [u, p], [u - u**3 - p[0] + p[1] * u**2], ["u", "p"], ["r"])


def test_folds_of_the_cubic_located_to_1e10():
    b = ZeroProblem.from_casadi(cubic(), [0.0, 0.0], 0).continue_branch([1.5], -2.0, lam_range=(-2.5, 2.5), h0=0.05, h_max=0.2)
    assert b.status == "completed"
    folds = b.points_of("fold")
    assert len(folds) == 2
    for f in folds:  # closed form: u = ±1/√3, λ = ±2/(3√3)
        s = np.sign(f.lam)
        assert abs(f.lam - s * 2 / (3 * np.sqrt(3))) < 1e-10
        assert abs(f.u[0] - s / np.sqrt(3)) < 1e-10
    # the branch really turned: λ rises to the first fold, falls to the second, rises again
    assert np.ptp(b.u[:, 0]) > 2.5 and b.lam[-1] > 2.0


def test_circle_passes_both_folds_and_recovers_from_failed_correctors():
    """u² + λ² = 1: folds at (0, ±1).  A first step of 1.9 cannot converge, so the corrector must recover by halving."""
    u, p = ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    G = ca.Function("circle", [u, p], [u**2 + p[0] ** 2 - 1], ["u", "p"], ["r"])
    b = ZeroProblem.from_casadi(G, [0.0], 0).continue_branch([0.9], 0.0, h0=1.9, h_max=1.9, max_points=20)
    assert b.rejected >= 1
    folds = b.points_of("fold")
    assert len(folds) >= 2
    for f in folds[:2]:
        assert abs(abs(f.lam) - 1) < 1e-10 and abs(f.u[0]) < 1e-5  # u ~ sqrt(λ-error)
    assert np.allclose(b.u[:, 0] ** 2 + b.lam**2, 1, atol=1e-10)


def test_gives_up_where_the_branch_ends_and_says_why():
    """G = u − λ + 10⁻³⁰⁰√(1 − λ): the branch u = λ ends at λ = 1, where √ has no real value."""
    u, p = ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    G = ca.Function("ending", [u, p], [u - p[0] + 1e-300 * ca.sqrt(1 - p[0])], ["u", "p"], ["r"])
    b = ZeroProblem.from_casadi(G, [0.0], 0).continue_branch([0.0], 0.0, h0=0.1, h_max=0.1, h_min=1e-6)
    assert b.status == "gave up"
    assert 0.999 < b.lam[-1] <= 1.0
    assert "h_min" in b.message and "non-finite" in b.message and "lambda = 0.99" in b.message


def test_start_point_that_does_not_converge_raises():
    u, p = ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    G = ca.Function("none", [u, p], [u**2 + 1 + p[0] ** 2], ["u", "p"], ["r"])  # no real solution
    with pytest.raises(ContinuationError, match="start point at lambda = 0 did not converge"):
        ZeroProblem.from_casadi(G, [0.0], 0).continue_branch([0.3], 0.0)


def test_interruption_returns_the_points_computed():
    def stop(i, lam, h):
        if i == 5:
            raise KeyboardInterrupt

    b = ZeroProblem.from_casadi(cubic(), [0.0, 0.0], 0).continue_branch([1.5], -2.0, h0=0.05, progress=stop)
    assert b.status == "interrupted" and len(b.lam) == 6


@pytest.mark.parametrize("signal", ["Ctrl-C", "SIGTERM"])
def test_interruption_keeps_exactly_the_first_points_of_the_uninterrupted_branch(signal):
    """Stopped after point 7 (Ctrl-C, or SIGTERM as interrupts.Terminated), the branch is the uninterrupted one's first
    8 points (and their fold, between points passed), marked and named where it stopped; its steps one per point."""
    from rotorgen.runtime.interrupts import Terminated

    problem = ZeroProblem.from_casadi(cubic(), [0.0, 0.0], 0)
    options = dict(lam_range=(-2.5, 2.5), h0=0.05, h_max=0.2)
    full = problem.continue_branch([1.5], -2.0, **options)
    k = 1 + max(f.after for f in full.points_of("fold")[:1]) + 1  # the first fold lies between points k − 2 and k − 1

    def stop(i, lam, h):
        if i == k - 1:
            raise Terminated if signal == "SIGTERM" else KeyboardInterrupt

    b = problem.continue_branch([1.5], -2.0, progress=stop, **options)
    assert b.interrupted and not full.interrupted and b.interrupted_by == signal
    np.testing.assert_array_equal(b.u, full.u[:k])
    np.testing.assert_array_equal(b.lam, full.lam[:k])
    assert len(b.step) == len(b.stable) == k
    assert [f.lam for f in b.special] == [full.special[0].lam]
    assert f"interrupted ({signal}) after {k} points at lambda = {full.lam[k - 1]:.12g}" == b.message


def branches_interrupted_at(call, interrupt):
    """(interrupted, full) branches of the cubic: the first with ``interrupt()`` called at the ``call``-th evaluation of
    G, the second uninterrupted."""
    problem = ZeroProblem.from_casadi(cubic(), [0.0, 0.0], 0)
    options = dict(lam_range=(-2.5, 2.5), h0=0.05, h_max=0.2)
    full = problem.continue_branch([1.5], -2.0, **options)  # first: before any signal is remembered
    count = [0]

    def evaluate(u, lam):
        count[0] += 1
        if count[0] == call:
            interrupt()
        return problem.evaluate(u, lam)

    return dataclasses.replace(problem, evaluate=evaluate).continue_branch([1.5], -2.0, **options), full


@pytest.mark.parametrize("calls", [40, 70, 90])
def test_interruption_inside_a_corrector_keeps_the_points_accepted_before(calls):
    """Ctrl-C during an evaluation of G (call 40: a corrector's; 70: one of the first fold's location, before its
    point is accepted; 90: after it): the branch is a prefix of the uninterrupted one, with one step per point and
    only the special points between its points."""
    def ctrl_c():
        raise KeyboardInterrupt

    b, full = branches_interrupted_at(calls, ctrl_c)
    k = len(b.lam)
    assert b.interrupted and not full.interrupted and b.interrupted_by == "Ctrl-C" and 1 < k < len(full.lam)
    np.testing.assert_array_equal(b.u, full.u[:k])
    assert len(b.step) == k and all(s.after + 1 < k for s in b.special)
    assert [s.lam for s in b.special] == [s.lam for s in full.special if s.after + 1 < k]


@pytest.mark.parametrize("signum, by", [("SIGTERM", "SIGTERM"), ("SIGINT", "Ctrl-C")])
def test_a_signal_an_inner_solver_took_for_its_own_failure_still_interrupts(signum, by):
    """CasADi checks for signals in its long calls and turns the KeyboardInterrupt raised there into a RuntimeError
    of its own (here: an EvaluationFailure, as shooting makes of it). Under the command line's handlers
    (interrupts.terminate_as_interrupt) the signal is remembered, so the branch stops there, interrupted, instead
    of halving its step and going on: a prefix of the uninterrupted branch, named by the signal."""
    import os
    import signal

    from rotorgen.runtime.errors import EvaluationFailure
    from rotorgen.runtime.interrupts import terminate_as_interrupt

    def signal_taken_for_a_failure():
        try:
            os.kill(os.getpid(), getattr(signal, signum))  # the handler raises as os.kill returns
        except KeyboardInterrupt as exc:
            raise EvaluationFailure(f"inner solver: {type(exc).__name__}") from None

    with terminate_as_interrupt():
        b, full = branches_interrupted_at(40, signal_taken_for_a_failure)
    k = len(b.lam)
    assert b.interrupted and not full.interrupted and b.interrupted_by == by and 1 < k < len(full.lam)
    np.testing.assert_array_equal(b.u, full.u[:k])


def test_fold_continued_in_a_second_parameter():
    """The folds of u − u³ + μu² = λ: 1 − 3u² + 2μu = 0, i.e. u = (μ ± √(μ² + 3))/3, λ = u − u³ + μu²."""
    G = cubic()
    b = ZeroProblem.from_casadi(G, [0.0, 0.0], 0).continue_branch([1.5], -2.0, lam_range=(-2.5, 2.5), h0=0.05, h_max=0.2)
    fold = b.points_of("fold")[0]
    problem, U0, mu0 = fold_problem(G, [0.0, 0.0], 0, 1, fold)
    curve = problem.continue_branch(U0, mu0, lam_range=(-1.0, 1.0), h0=0.05, h_max=0.1, detect=())
    assert curve.status == "completed" and len(curve.lam) > 10
    mu, u, lam = curve.lam, curve.u[:, 0], curve.u[:, -1]
    u_exact = (mu + np.sign(fold.u[0]) * np.sqrt(mu**2 + 3)) / 3
    assert np.max(np.abs(u - u_exact)) < 1e-10
    assert np.max(np.abs(lam - (u_exact - u_exact**3 + mu * u_exact**2))) < 1e-10


def test_broyden_corrector_finds_the_same_folds_with_fewer_jacobians():
    """Given a residual-only callable, the corrector is Broyden's method from the previous point's Jacobian: the folds
    of λ = u − u³ are still the closed form's (u = ±1/√3, λ = ±2/(3√3)), with the Jacobian evaluated about once per
    point instead of at every Newton iteration."""
    G = cubic()
    base = ZeroProblem.from_casadi(G, [0.0, 0.0], 0)
    counts = {"jacobian": 0, "residual": 0}

    def evaluate(u, lam):
        counts["jacobian"] += 1
        return base.evaluate(u, lam)

    def residual(u, lam):
        counts["residual"] += 1
        return np.array(G(u, [lam, 0.0])).ravel()

    kw = dict(lam_range=(-2.5, 2.5), h0=0.05, h_max=0.2)
    newton = dataclasses.replace(base, evaluate=evaluate).continue_branch([1.5], -2.0, **kw)
    jacobians_newton = counts["jacobian"]
    counts.update(jacobian=0, residual=0)
    broyden = dataclasses.replace(base, evaluate=evaluate, residual=residual).continue_branch([1.5], -2.0, **kw)
    assert broyden.status == "completed" and counts["residual"] > 0
    folds = broyden.points_of("fold")
    assert len(folds) == 2
    for f in folds:
        s = np.sign(f.lam)
        assert abs(f.lam - s * 2 / (3 * np.sqrt(3))) < 1e-10 and abs(f.u[0] - s / np.sqrt(3)) < 1e-10
    assert counts["jacobian"] / len(broyden.lam) < 0.7 * jacobians_newton / len(newton.lam)
