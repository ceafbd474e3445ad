"""The special points of a continuation: the test functions at a branch point, their localisation between two
points, and the :class:`SpecialPoint` record (docs/continuation.md).

The tests are those of AUTO and MatCont (Doedel et al., AUTO-07p manual, 2007; Kuznetsov, *Elements of Applied
Bifurcation Theory*, 3rd ed. 2004, §10.2): fold t_λ, branch point det [G_u G_λ; tᵀ], period doubling det(Φ + I),
Neimark–Sacker the bialternate product Π_{i<j}(μ_i μ_j − 1), Hopf Π_{i<j}(λ_i + λ_j).  A sign change between two
points is localised by the Illinois secant on the arclength, on the test's product itself (docs/continuation.md).
"""

import math
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from rotorgen.runtime.errors import EvaluationFailure
from rotorgen.runtime.interrupts import raise_pending
from rotorgen.runtime.numerics.spectra import bialternate_product, scaled_det, undo_root

#: The bifurcations a continuation detects by default (their test functions: docs/continuation.md).
DETECT = ("fold", "BP", "PD", "NS", "Hopf")
#: The most secant iterations of a localisation.
MAX_LOCATE = 60


@dataclass
class SpecialPoint:
    """A localised bifurcation or fold on a branch.

    ``kind`` "fold", "BP", "PD", "NS" or "Hopf"; ``u``, ``lam`` its location; ``after`` the index of the branch
    point it follows; ``test_value`` the test function there (should be ~0); ``spectrum`` the multipliers or
    eigenvalues there; ``vector`` the critical eigenvector (Floquet eigenvector of −1 at PD, the null vector of G_u at
    a fold), or None; ``tangent`` the branch tangent (u, λ) there.
    """

    kind: str
    u: np.ndarray
    lam: float
    after: int
    test_value: float
    spectrum: Optional[np.ndarray] = None
    vector: Optional[np.ndarray] = None
    tangent: Optional[np.ndarray] = None


@dataclass
class BranchPoint:
    """A corrected point x = (u, λ) with its Jacobian J = [G_u G_λ], unit tangent t, spectrum, stability, test
    values and (periodic) monodromy Φ."""

    x: np.ndarray
    J: np.ndarray
    t: np.ndarray
    spectrum: np.ndarray = None
    stable: bool = False
    tests: dict = field(default_factory=dict)
    Phi: np.ndarray = None


def branch_point(problem, x, J, t):
    """Stability and test functions at a corrected point of ``problem`` (a ZeroProblem).

    Parameters
    ----------
    problem : ZeroProblem
    x : ndarray of shape (n + 1,)
        (u, λ).
    J : ndarray of shape (n, n + 1)
        [G_u G_λ] there.
    t : ndarray of shape (n + 1,)
        the unit tangent.

    Returns
    -------
    BranchPoint
    """
    p = BranchPoint(x=x, J=J, t=t)
    p.tests["fold"] = t[-1]
    p.tests["BP"] = scaled_det(np.vstack([J, t]))
    if problem.kind == "periodic":
        Phi = np.asarray(problem.monodromy(x[:-1], x[-1], J[:, :-1]))
        mu = np.linalg.eigvals(Phi)
        p.Phi = Phi
        p.spectrum = mu[np.argsort(-np.abs(mu))]
        p.stable = bool(np.max(np.abs(mu)) < 1.0)
        p.tests["PD"] = scaled_det(Phi + np.eye(len(Phi)))
        p.tests["NS"] = bialternate_product(mu, lambda a, b: a * b - 1.0)
    elif problem.kind == "equilibrium":
        ev = np.linalg.eigvals(J[:, :-1])
        p.spectrum = ev[np.argsort(-ev.real)]
        p.stable = bool(np.max(ev.real) < 0.0)
        p.tests["Hopf"] = bialternate_product(ev, lambda a, b: a + b)
    return p


def genuine(kind, p, unit_tol):
    """Whether the NS or Hopf point ``p`` is genuine, not a neutral saddle (which zeroes the same test); True for
    the other kinds.

    Parameters
    ----------
    kind : str
    p : BranchPoint
    unit_tol : float
        a multiplier within √unit_tol of the unit circle (an eigenvalue of the imaginary axis) and more than
        unit_tol off the real axis makes the point genuine.

    Returns
    -------
    bool
    """
    s = p.spectrum
    if kind == "NS":
        return bool(np.any((np.abs(s.imag) > unit_tol) & (np.abs(np.abs(s) - 1) < math.sqrt(unit_tol))))
    if kind == "Hopf":
        return bool(np.any((np.abs(s.imag) > unit_tol) & (np.abs(s.real) < math.sqrt(unit_tol) * (1 + np.abs(s)))))
    return True


def locate(kind, a, b, h, s_tol, at):
    """The zero of test ``kind`` between points ``a`` and ``b`` (a step h apart along a.t) by the Illinois secant on
    the arclength s ∈ (0, h), on the product behind the test (:func:`~rotorgen.runtime.numerics.spectra.undo_root`).

    Parameters
    ----------
    kind : str
        as :data:`DETECT`.
    a, b : BranchPoint
    h : float
        the step between them (arclength).
    s_tol : float
        the secant stops when an iterate moves by less than this (arclength).
    at : callable
        ``at(s) -> BranchPoint``, the corrected point at arclength s from ``a`` (raises EvaluationFailure where
        its corrector fails).

    Returns
    -------
    BranchPoint
        the last iterate.
    """
    k, scale = (0 if a.spectrum is None else len(a.spectrum)), max(abs(a.tests[kind]), abs(b.tests[kind]))
    N = {"BP": len(a.t), "PD": k, "NS": k * (k - 1) // 2, "Hopf": k * (k - 1) // 2}.get(kind, 1)
    s0, f0, s1, f1 = 0.0, undo_root(a.tests[kind], N, scale), h, undo_root(b.tests[kind], N, scale)
    best, s_prev = b, h
    for _ in range(MAX_LOCATE):
        s = s1 - f1 * (s1 - s0) / (f1 - f0)
        if not (min(s0, s1) < s < max(s0, s1)):
            s = 0.5 * (s0 + s1)
        best = at(s)
        f = undo_root(best.tests[kind], N, scale)
        if f == 0.0 or abs(s - s_prev) < s_tol:
            break
        if np.sign(f) != np.sign(f1):
            s0, f0 = s1, f1
        else:
            f0 *= 0.5  # Illinois: halve the retained end's value
        s1, f1, s_prev = s, f, s
    return best


def special_point(kind, p, after):
    """The SpecialPoint of kind ``kind`` at the located point ``p`` (its critical vector for a fold and a PD).

    Parameters
    ----------
    kind : str
    p : BranchPoint
    after : int
        the index of the branch point before it.

    Returns
    -------
    SpecialPoint
    """
    vec = None
    if kind == "fold":
        vec = np.linalg.svd(p.J[:, :-1])[2][-1]
    elif kind == "PD":
        w, V = np.linalg.eig(p.Phi)
        k = np.argmin(np.abs(w + 1))
        vec = np.real(V[:, k])
        vec = vec / np.linalg.norm(vec)
    return SpecialPoint(kind, p.x[:-1].copy(), float(p.x[-1]), after, float(p.tests[kind]), p.spectrum, vec, p.t.copy())


def detect(kinds, a, b, h, locate_tol, after, at: Callable, unit_tol):
    """The special points between points ``a`` and ``b`` (a step h apart): each test of ``kinds`` that changes sign,
    localised (or ``b`` where the localisation fails), neutral saddles discarded.

    Parameters
    ----------
    kinds : sequence of str
        from :data:`DETECT`.
    a, b : BranchPoint
    h : float
        the step between them (arclength).
    locate_tol : float
        the localisation's tolerance, relative to 1 + h.
    after : int
        the index of ``a`` on the branch.
    at : callable
        as :func:`locate`.
    unit_tol : float
        as :func:`genuine`.

    Returns
    -------
    list of SpecialPoint
    """
    found = []
    for kind in kinds:
        if kind in a.tests and kind in b.tests and np.sign(a.tests[kind]) * np.sign(b.tests[kind]) < 0:
            try:
                p = locate(kind, a, b, h, locate_tol * (1 + h), at)
            except EvaluationFailure:
                raise_pending()
                p = b
            if genuine(kind, p, unit_tol):
                found.append(special_point(kind, p, after))
    return found
