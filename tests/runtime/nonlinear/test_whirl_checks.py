"""Shooting's verdict on the special points of a whirl branch (runtime/nonlinear/whirl_checks.py), and the reuse of
the start cycle's multipliers along the branch (runtime/numerics/hb_limit_cycles.py).

The system, with a closed form: an isotropic Jeffcott-like rotor z = x + iy, M = I, K = k I, a cross-coupled
stiffness κ (a seal's; κ the continuation parameter, "speed") and a damping g(r²) that falls and rises with the
orbit's radius,

    z̈ + k z + g(|z|²) ż − iκ z = 0,     g(s) = c₀ − a s + b s².

Circular forward whirl z = r e^{iωt} solves it exactly where ω² = k and g(r²) = κ/√k (so every harmonic but the
first is zero, and the harmonic balance is exact).  The cycles fold where g′(s) = 0: s* = a/(2b),
κ_fold = √k (c₀ − a²/(4b)); the branch turns there from the outer cycle (g′ > 0: a radial perturbation is damped)
to the inner one (g′ < 0: it grows), so its multiplier crosses +1 at the fold (a subcritical Hopf point at κ = c₀√k
is the inner branch's other end; e.g. Strogatz, *Nonlinear Dynamics and Chaos*, 1994, §8.2 for the normal form).
"""

import warnings

import casadi as ca
import numpy as np
import pytest

from rotorgen.runtime.nonlinear.whirl_checks import check_site, confirm_special, sites
from rotorgen.runtime.numerics.hb_condensed import CondensedHarmonicBalance
from rotorgen.runtime.numerics.hb_limit_cycles import CondensedLimitCycles
from rotorgen.runtime.numerics.limit_cycles import LimitCycles

K_STIFF, C0, A, B = 1.0, 0.3, 0.4, 0.5
S_FOLD = A / (2 * B)
KAPPA_FOLD = np.sqrt(K_STIFF) * (C0 - A**2 / (4 * B))  # 0.22
KAPPA_START = 0.28


def force(q, qd, kappa, c0=C0):
    """The forces but the linear damping c₀ q̇ (the harmonic balance's D: its receptances stay regular at ω = √k)."""
    r2 = q[0] ** 2 + q[1] ** 2
    return (c0 - C0 - A * r2 + B * r2**2) * qd + ca.vertcat(kappa * q[1], -kappa * q[0])


def harmonic_balance(H=3):
    q, qd, w = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("omega")
    f_nl = ca.Function("falling_damping", [q, qd, w], [force(q, qd, w)], ["q", "qd", "omega"], ["f"])
    return CondensedLimitCycles(CondensedHarmonicBalance(np.eye(2), C0 * np.eye(2), K_STIFF * np.eye(2), H,
                                                         f_nl=f_nl, D_omega=np.zeros((2, 2))),
                                multiplier_tol=1e-6)


def shooting(c0=C0, n_steps=60):
    z, p = ca.SX.sym("z", 4), ca.SX.sym("p", 1)
    zdot = ca.vertcat(z[2:], -K_STIFF * z[:2] - C0 * z[2:] - force(z[:2], z[2:], p[0], c0))
    return LimitCycles(ca.Function("falling_damping_rotor", [z, p], [zdot], ["z", "p"], ["zdot"]), [0.05],
                       ("speed",), n_steps=n_steps)


@pytest.fixture(scope="module")
def branch():
    """From the outer (stable) cycle at κ = 0.28 down through the fold and back up the inner branch."""
    lc = harmonic_balance()
    kappa = KAPPA_START
    r = np.sqrt(S_FOLD + np.sqrt((kappa / np.sqrt(K_STIFF) - (C0 - A**2 / (4 * B))) / B))
    start = lc.solve(kappa, lc.guess(np.sqrt(K_STIFF), 0.9 * r, shape=np.array([1.0, -1j])))
    br = lc.continue_branch(start, 0.2, h0=0.02, h_max=0.05, max_points=40, locate_tol=1e-8)
    return lc, start, br


def test_branch_folds_at_the_closed_form(branch):
    """The harmonic balance finds the fold at κ_fold = √k (c₀ − a²/(4b)) and the start on the outer cycle: the radius
    from g(r²) = κ/√k (its larger root), ω = √k."""
    lc, start, br = branch
    r = np.sqrt(S_FOLD + np.sqrt((KAPPA_START / np.sqrt(K_STIFF) - (C0 - A**2 / (4 * B))) / B))
    assert start.solution.amplitude[1, 0] == pytest.approx(r, rel=1e-9)
    assert start.solution.omega == pytest.approx(np.sqrt(K_STIFF), rel=1e-9)
    folds = br.points_of("fold")
    assert len(folds) == 1 and folds[0].lam == pytest.approx(KAPPA_FOLD, rel=1e-6)
    assert br.stable[0] and not br.stable[-1]  # outer stable, inner unstable: the stability changes at the fold


def test_start_multipliers_reused_equal_those_computed_afresh(branch):
    """The branch's first point takes the start cycle's multipliers (its monodromy is not computed twice); they are
    those of a fresh computation at the same unknowns (the same Lawson steps, the same numbers)."""
    lc, start, br = branch
    fresh = lc.cycle(start.u, start.speed)
    assert np.array_equal(br.u[0], start.u) and br.lam[0] == start.speed
    first = np.sort_complex(br.spectrum[0])
    assert np.allclose(first, np.sort_complex(fresh.multipliers), rtol=0, atol=1e-12)
    assert np.allclose(first, np.sort_complex(start.multipliers), rtol=0, atol=1e-12)


def test_shooting_confirms_the_fold_at_the_closed_form(branch):
    """Shooting (60 Gauss–Legendre steps) put the fold where harmonic balance and the closed form do, its multiplier
    at 1; the stability change is the fold's (no separate site)."""
    lc, start, br = branch
    assert [s[0] for s in sites(br)] == ["fold"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a confirmed point warns of nothing
        (check,) = confirm_special(lc.hb, shooting(), br, tolerance=1e-4, multiplier_tol=1e-3)
    assert check.kind == "fold" and check.confirmed and check.status == "confirmed"
    assert check.shooting_speed == pytest.approx(KAPPA_FOLD, rel=1e-4)
    assert abs(check.shooting_multiplier - 1) <= 1e-3


def test_a_disagreement_is_flagged_and_warned(branch):
    """Shooting on a system whose damping c₀ is 10 % larger folds at another κ (closed form: κ_fold + 0.03, where shooting
    puts it): the verdict says "disagrees", not confirmed, with a warning that names both speeds."""
    lc, start, br = branch
    with pytest.warns(UserWarning, match="fold not confirmed"):
        (check,) = confirm_special(lc.hb, shooting(c0=1.1 * C0), br, tolerance=1e-3)
    assert not check.confirmed and check.status == "disagrees"
    assert check.shooting_speed == pytest.approx(np.sqrt(K_STIFF) * (1.1 * C0 - A**2 / (4 * B)), rel=1e-4)


def test_budget_skips_and_says_so(branch):
    """With no time left the site is not examined, and the verdict says so (skipped, not confirmed)."""
    lc, start, br = branch
    with pytest.warns(UserWarning, match="time budget"):
        (check,) = confirm_special(lc.hb, shooting(), br, budget_s=-1.0)
    assert check.status == "skipped" and not check.confirmed and check.shooting_speed is None
    # a shooting under way stops at its next Newton iteration once the deadline has passed
    late = check_site(lc.hb, shooting(), br, sites(br)[0], 1e-3, 1e-3, deadline=0.0)
    assert late.status == "skipped" and "stopped by its time budget (after 0 Newton iteration(s))" in late.message
