"""The special points' localisation (runtime/numerics/special_points.py): period doubling and Neimark–Sacker against
multipliers given in closed form, and the period doublings of the damped Mathieu oscillator against an independent
integrator (SciPy's DOP853)."""

import math

import casadi as ca
import numpy as np
import scipy.integrate
import scipy.optimize

from rotorgen.runtime.numerics.continuation import ZeroProblem
from rotorgen.runtime.numerics.shooting import ForcedSystem, Shooting

PD_AT, NS_AT = 0.35, 0.7071  # λ of the closed-form crossings below


def closed_form_multipliers(lam):
    """The roots of z² − T z + D, T = −1.5 − 1.2λ, D = 0.92: a complex pair that meets on the real axis at
    |T| = 2√D (λ = 0.3486) and splits, one root then crossing −1 where 1 + T + D = 0, λ = PD_AT = 0.35 (in the same
    step, as on the turbocharger's whirl branch); e^{λ − NS_AT ± 1.1i} crossing the unit circle at NS_AT; and six
    pairs 0.95 e^{±i(0.3 + 3kλ)} turning fast with λ, which make det(Φ + I) and the bialternate product vary along a
    step."""
    T, D = -1.5 - 1.2 * lam, 0.92
    root = np.sqrt(complex(T * T - 4 * D))
    mu = [(T + root) / 2, (T - root) / 2]
    mu = [complex(z.real, 0.0) for z in mu] if T * T >= 4 * D else mu
    mu += [math.exp(lam - NS_AT) * np.exp(1.1j), math.exp(lam - NS_AT) * np.exp(-1.1j)]
    for k in range(1, 7):
        mu += [0.95 * np.exp(1j * (0.3 + 3 * k * lam)), 0.95 * np.exp(-1j * (0.3 + 3 * k * lam))]
    return np.array(mu)


def real_matrix(mu):
    """A real matrix with eigenvalues ``mu`` (conjugate pairs as 2×2 rotation-scaling blocks), in a fixed basis."""
    blocks, i = [], 0
    while i < len(mu):
        if mu[i].imag != 0:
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


def test_pd_and_ns_located_against_closed_form_multipliers():
    """Both crossings to 1e-10 of λ at the continuation's default 1e-13 of the arclength, over steps of 0.21 on which
    the pair of the PD meets on the real axis before one root crosses −1 (as on the turbocharger's whirl branch),
    and to 1e-4 at the whirl command's 1e-4."""
    for locate_tol, tol in ((1e-13, 1e-10), (1e-4, 1e-4)):
        b = synthetic([]).continue_branch([0.0], 0.0, lam_range=(0.0, 1.0), h0=0.3, h_max=0.3, detect=("PD", "NS"),
                                          locate_tol=locate_tol)
        found = {s.kind: s for s in b.special}
        assert sorted(found) == ["NS", "PD"]
        assert abs(found["PD"].lam - PD_AT) < tol and abs(found["NS"].lam - NS_AT) < tol
        assert np.min(np.abs(found["PD"].spectrum + 1)) < 10 * tol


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
    """The two edges of the first tongue of the damped linear Mathieu oscillator by shooting at 50 collocation steps,
    located to 1e-13 of the arclength, against DOP853's: within 1e-7 (the collocation's error)."""
    b = damped_mathieu().continue_branch([0.0, 0.0], "Omega", lam_range=(1.6, 2.4), h0=0.05, h_max=0.1, direction=-1,
                                         detect=("PD",))
    pds = sorted(s.lam for s in b.points_of("PD"))
    assert len(pds) == 2
    exact = [pd_by_dop853((1.7, 2.0)), pd_by_dop853((2.0, 2.3))]
    np.testing.assert_allclose(pds, exact, rtol=0, atol=1e-7)
    for s in b.points_of("PD"):
        assert np.min(np.abs(s.spectrum + 1)) < 1e-9
