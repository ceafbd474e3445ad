"""Limit cycles of autonomous systems: period and phase unknown, the trivial multiplier as accuracy diagnostic.

References, independent of the code under test:
- the Hopf normal form ẋ = μx − y − x(x² + y²), ẏ = x + μy − y(x² + y²): in polar form ṙ = r(μ − r²), θ̇ = 1,
  so for μ > 0 the circle r = √μ of period 2π, stable, with nontrivial multiplier exp(−2μ·2π) (the radial
  linearisation d/dr[r(μ − r²)] = −2μ at r = √μ; Strogatz, *Nonlinear Dynamics and Chaos*, 1994, §8.2);
- the van der Pol oscillator ẍ − μ(1 − x²)ẋ + x = 0 at μ = 1: its period measured here by SciPy's DOP853 at
  rtol 1e-12 as the time between upward zero crossings of x after the transient has died out (a second method);
  Liouville's formula det Φ = exp(∮ div f dt), div f = μ(1 − x²).
"""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.numerics.limit_cycles import LimitCycles, from_hopf


def hopf_normal_form():
    z, p = ca.SX.sym("z", 2), ca.SX.sym("p", 1)
    x, y, mu = z[0], z[1], p[0]
    r2 = x**2 + y**2
    f = ca.Function("hopf", [z, p], [ca.vertcat(mu * x - y - x * r2, x + mu * y - y * r2)], ["z", "p"], ["zdot"])
    return LimitCycles(f, [0.5], ("mu",), n_steps=60)


def van_der_pol(mu=1.0):
    z, p = ca.SX.sym("z", 2), ca.SX.sym("p", 1)
    f = ca.Function("vdp", [z, p], [ca.vertcat(z[1], p[0] * (1 - z[0] ** 2) * z[1] - z[0])], ["z", "p"], ["zdot"])
    return LimitCycles(f, [mu], ("mu",), n_steps=120)


def test_hopf_normal_form_circle_period_and_multiplier():
    lc = hopf_normal_form()
    cycle = lc.solve([0.9, 0.1], 6.0)  # off the circle, wrong period
    r = np.hypot(cycle.orbit.z[:, 0], cycle.orbit.z[:, 1])
    assert r == pytest.approx(np.sqrt(0.5), abs=1e-9)
    assert cycle.period == pytest.approx(2 * np.pi, rel=1e-10)
    assert cycle.trivial_error < 1e-9
    assert cycle.multipliers[0].real == pytest.approx(np.exp(-2 * 0.5 * 2 * np.pi), rel=1e-7)
    assert cycle.stable


def test_van_der_pol_period_against_a_time_integration():
    def rhs(t, y):
        return [y[1], (1 - y[0] ** 2) * y[1] - y[0]]

    def up(t, y):
        return y[0]

    def top(t, y):  # ẋ = y = 0 going down: the largest x of the cycle
        return y[1]

    up.direction, top.direction = 1, -1
    sol = solve_ivp(rhs, (0, 80), [2.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-12, events=(up, top))
    crossings = sol.t_events[0]
    T_ref = crossings[-1] - crossings[-2]
    assert crossings[-2] - crossings[-3] == pytest.approx(T_ref, rel=1e-10)  # settled
    x_max = sol.y_events[1][-1][0]
    cycle = van_der_pol().solve([2.0, 0.0], 6.5)  # the phase condition puts z0 on y = 0: at the largest x
    assert cycle.period == pytest.approx(T_ref, rel=1e-9)
    assert cycle.z0 == pytest.approx([x_max, 0.0], abs=1e-9)
    assert cycle.trivial_error < 1e-8 and cycle.orbit.diagnostic < 1e-8 and cycle.stable


def test_continuation_in_mu_follows_the_circle_with_its_multiplier():
    lc = hopf_normal_form()
    start = lc.solve([0.7, 0.0], 2 * np.pi)
    branch = lc.continue_branch(start, "mu", (0.5, 1.5), h0=0.05, h_max=0.2)
    assert branch.status == "completed" and len(branch.lam) >= 5
    for i in range(len(branch.lam)):
        c = lc.cycle_on(branch, i)
        mu = branch.lam[i]
        assert np.hypot(c.orbit.z[:, 0], c.orbit.z[:, 1]) == pytest.approx(np.sqrt(mu), abs=1e-8)
        assert c.period == pytest.approx(2 * np.pi, rel=1e-9)
        assert abs(c.multipliers[0]) == pytest.approx(np.exp(-4 * np.pi * mu), rel=1e-6)
    assert branch.stable.all() and not branch.special  # no fold, PD or NS: the trivial multiplier is taken out


def test_start_from_the_hopf_eigenvector():
    """Just past the Hopf point μ = 0 (μ = 0.01, r = 0.1) the guess ε Re v with ε = 0.1, T = 2π/ω converges."""
    lc = hopf_normal_form()
    A = np.array([[0.01, -1.0], [1.0, 0.01]])
    z0, T = from_hopf(A, [0.0, 0.0], 0.1)
    assert T == pytest.approx(2 * np.pi)
    cycle = lc.solve(z0, T, p=[0.01])
    assert np.hypot(*cycle.orbit.z[0]) == pytest.approx(0.1, abs=1e-9)


def test_bad_inputs_name_the_field():
    lc = hopf_normal_form()
    with pytest.raises(ModelError, match="z0 is an equilibrium"):
        lc.solve([0.0, 0.0], 6.0)
    with pytest.raises(ModelError, match="period = -1"):
        lc.solve([1.0, 0.0], -1.0)
    with pytest.raises(ModelError, match="parameter 'nu': allowed are 'mu'"):
        lc.continue_branch(lc.solve([0.7, 0.0], 6.3), "nu", (0.5, 1.0))
    with pytest.raises(ModelError, match="z0 has 3 entries"):
        lc.solve([1.0, 0.0, 0.0], 6.0)
