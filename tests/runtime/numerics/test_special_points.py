"""The special points' localisation (runtime/numerics/special_points.py): period doubling and Neimark–Sacker on the
crossing multiplier, against multipliers given in closed form and against an independent integrator (SciPy's
DOP853) for the damped Mathieu oscillator; the determinant test where no single multiplier crosses."""

import math

import casadi as ca
import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

from rotorgen.runtime.numerics import special_points
from rotorgen.runtime.numerics.continuation import ZeroProblem
from rotorgen.runtime.numerics.shooting import ForcedSystem, Shooting

PD_AT, NS_AT = 0.3137, 0.7071  # λ of the closed-form crossings below


def closed_form_multipliers(lam):
    """μ = −e^{2(λ − PD_AT)} (crosses −1 at PD_AT), e^{λ − NS_AT ± 1.1i} (crosses the unit circle at NS_AT), and six
    pairs 0.95 e^{±i(0.3 + 3kλ)} turning fast with λ: they make det(Φ + I) and the bialternate product vary along a
    step as the crossing factor does not."""
    mu = [-math.exp(2 * (lam - PD_AT))]
    mu += [math.exp(lam - NS_AT) * np.exp(1.1j), math.exp(lam - NS_AT) * np.exp(-1.1j)]
    for k in range(1, 7):
        mu += [0.95 * np.exp(1j * (0.3 + 3 * k * lam)), 0.95 * np.exp(-1j * (0.3 + 3 * k * lam))]
    return np.array(mu)


def real_matrix(mu):
    """A real matrix with eigenvalues ``mu`` (conjugate pairs as 2×2 rotation-scaling blocks), in a fixed basis."""
    blocks, i = [], 0
    while i < len(mu):
        if abs(mu[i].imag) > 0:
            a, b = mu[i].real, mu[i].imag
            blocks.append(np.array([[a, b], [-b, a]]))
            i += 2
        else:
            blocks.append(np.array([[mu[i].real]]))
            i += 1
    D = np.zeros((len(mu), len(mu)))
    k = 0
    for B in blocks:
        D[k:k + len(B), k:k + len(B)] = B
        k += len(B)
    S = np.eye(len(mu)) + 0.1 * np.random.default_rng(1).normal(size=D.shape)
    return S @ D @ np.linalg.inv(S)


def synthetic(calls):
    """G(u, λ) = u − λ (a straight branch) with the monodromy of :func:`closed_form_multipliers`; ``calls`` counts it."""
    def monodromy(u, lam, G_u):
        calls.append(lam)
        return real_matrix(closed_form_multipliers(lam))

    return ZeroProblem(lambda u, lam: (np.array([u[0] - lam]), np.eye(1), np.array([-1.0])), 1, kind="periodic",
                       monodromy=monodromy)


def test_pd_and_ns_located_on_the_crossing_multiplier_in_a_few_monodromies(monkeypatch):
    """Both crossings to 1e-10 (closed form) in at most 8 monodromies each over a step of 0.21, localised to 1e-13 of
    the arclength; the determinant tests on the same steps (the crossing multiplier switched off: 24 and 49 on this
    problem) at least three times as many for the same accuracy."""
    calls = []
    b = synthetic(calls).continue_branch([0.0], 0.0, lam_range=(0.0, 1.0), h0=0.3, h_max=0.3, detect=("PD", "NS"))
    found = {s.kind: s for s in b.special}
    assert sorted(found) == ["NS", "PD"]
    assert abs(found["PD"].lam - PD_AT) < 1e-10 and abs(found["NS"].lam - NS_AT) < 1e-10
    along = set(np.round(b.lam, 12))
    located = [lam for lam in calls if round(lam, 12) not in along]  # the localisation's monodromies
    assert len(located) <= 16
    calls.clear()
    monkeypatch.setattr(special_points, "crossing_multipliers", lambda *a: None)
    old = synthetic(calls).continue_branch([0.0], 0.0, lam_range=(0.0, 1.0), h0=0.3, h_max=0.3, detect=("PD", "NS"))
    by_det = {s.kind: s for s in old.special}
    assert abs(by_det["PD"].lam - PD_AT) < 1e-10 and abs(by_det["NS"].lam - NS_AT) < 1e-10
    assert len([lam for lam in calls if round(lam, 12) not in along]) >= 3 * len(located)


def test_no_single_crossing_multiplier_falls_back_to_the_determinant():
    """A conservative pair on the unit circle colliding at −1 (|μ| − 1 = 0 on one side) has no crossing multiplier;
    a real one crossing −1 has, and so has a complex one crossing the circle (NS)."""
    def point(mu):
        return special_points.BranchPoint(x=np.zeros(2), J=np.zeros((1, 2)), t=np.array([0.0, 1.0]),
                                          spectrum=np.asarray(mu, complex))

    collide = (point([np.exp(3.0j), np.exp(-3.0j), 0.5]), point([-1.05, -1 / 1.05, 0.5]))
    assert special_points.crossing_multipliers("PD", *collide, 1e-6) is None
    assert special_points.crossing_multipliers("PD", point([-0.97, 0.5]), point([-1.02, 0.5]), 1e-6) == (-0.97, -1.02)
    ns = special_points.crossing_multipliers("NS", point([0.99j, -0.99j, 0.2]), point([1.01j, -1.01j, 0.2]), 1e-6)
    assert ns == (0.99j, 1.01j)


DELTA, EPS = 0.05, 0.2


def damped_mathieu():
    """x'' + δx' + (1 + ε cos Ωt) x = 0 (linear: x = 0 is the orbit), p = (Ω,)."""
    z, t, p = ca.SX.sym("z", 2), ca.SX.sym("t"), ca.SX.sym("p", 1)
    zdot = ca.vertcat(z[1], -DELTA * z[1] - (1 + EPS * ca.cos(p[0] * t)) * z[0])
    f = ca.Function("damped_mathieu", [z, t, p], [zdot], ["z", "t", "p"], ["zdot"])
    return Shooting(ForcedSystem(f, (2.4,), 0, parameter_names=("Omega",)), n_steps=50)


def pd_by_dop853(bracket):
    """Ω where x = 0 has the multiplier −1: 1 + tr Φ + det Φ = 0 (the characteristic polynomial at −1), det Φ =
    e^{−δT} (Liouville), Φ by SciPy's DOP853 at rtol 1e-12 over T = 2π/Ω."""
    def f(W):
        T = 2 * math.pi / W
        rhs = lambda t, z: [z[1], -DELTA * z[1] - (1 + EPS * math.cos(W * t)) * z[0]]  # noqa: E731
        cols = [scipy.integrate.solve_ivp(rhs, (0, T), e, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
                for e in ([1.0, 0.0], [0.0, 1.0])]
        return 1 + cols[0][0] + cols[1][1] + math.exp(-DELTA * T)

    return scipy.optimize.brentq(f, *bracket, xtol=1e-13)


def test_damped_mathieu_period_doublings_against_an_independent_integrator():
    """The two edges of the first tongue of the damped linear Mathieu oscillator (its multipliers real there, so the
    crossing multiplier is used) by shooting at 50 collocation steps, located to 1e-13 of the arclength, against
    DOP853's: within 1e-7 (the collocation's error)."""
    b = damped_mathieu().continue_branch([0.0, 0.0], "Omega", lam_range=(1.6, 2.4), h0=0.05, h_max=0.1, direction=-1,
                                         detect=("PD",))
    pds = sorted(s.lam for s in b.points_of("PD"))
    assert len(pds) == 2
    exact = [pd_by_dop853((1.7, 2.0)), pd_by_dop853((2.0, 2.3))]
    np.testing.assert_allclose(pds, exact, rtol=0, atol=1e-7)
    for s in b.points_of("PD"):
        assert np.min(np.abs(s.spectrum + 1)) < 1e-9
