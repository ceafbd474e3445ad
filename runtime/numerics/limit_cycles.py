"""Periodic orbits of autonomous systems (limit cycles): unknown period, phase condition, Floquet stability.

An autonomous system ż = f(z, p) has no forcing to fix the period T or the phase of its periodic orbits.  Both
become unknowns of the shooting problem of :mod:`rotorgen.runtime.numerics.shooting`: the system is written as the
"forced" system f(z, t, (p, ω)) with a period T = 2π/ω that f ignores, and ω is solved for together with the
start z₀ under the Poincaré phase condition

    f(z_ref, p)ᵀ (z₀ − z_ref) = 0,

z₀ on the hyperplane through a reference point z_ref orthogonal to the flow there (the start guess; Seydel,
*Practical Bifurcation and Stability Analysis*, 3rd ed. 2010, §7.1).  Newton runs on (z₀, ω) with the shooting
residual's exact sensitivities.

Floquet multipliers come from the monodromy matrix.  One of them is exactly 1 (the flow direction: a shifted
orbit is the same orbit); how far the computed one is from 1 is the accuracy diagnostic of an autonomous orbit
(``trivial_error``), beside Liouville's.  Stability is decided by the other n − 1 (``multipliers``, the trivial
one left out): stable when all are inside the unit circle.

Continuation in a parameter μ = p[k] follows (z₀, ω) with the same fixed phase condition
(:meth:`LimitCycles.continue_branch`), the trivial multiplier taken out of the spectrum that
the fold, period-doubling and Neimark–Sacker tests see.  Hopf points start branches: :func:`from_hopf` builds the
first guess z_eq + ε Re(v), T = 2π/ω_H from the critical eigenpair of a linearisation.
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from rotorgen.runtime.numerics.continuation import Branch, ZeroProblem
from rotorgen.runtime.errors import ModelError, ShootingConvergenceError
from rotorgen.runtime.numerics.shooting import ForcedSystem, PeriodicOrbit, Shooting
from rotorgen.runtime.numerics.spectra import real_form, split_trivial


@dataclass(frozen=True)
class LimitCycle:
    """A periodic orbit of an autonomous system.

    Attributes
    ----------
    orbit : the PeriodicOrbit (z over one period, the full monodromy and all n multipliers, Liouville)
    period : T (s);  p : the system's parameters (without ω)
    multipliers : the n − 1 nontrivial Floquet multipliers, by decreasing modulus
    trivial : the multiplier taken as the trivial one (nearest to 1); ``trivial_error`` = |trivial − 1|
    stable : all nontrivial |μ| < 1
    iterations : Newton iterations
    """

    orbit: PeriodicOrbit
    period: float
    p: np.ndarray
    multipliers: np.ndarray
    trivial: complex
    trivial_error: float
    stable: bool
    iterations: int

    @property
    def z0(self):
        return self.orbit.z0

    @property
    def amplitude(self):
        """Half the peak-to-peak of each state over the orbit, (n,)."""
        return np.ptp(self.orbit.z, axis=0) / 2


class LimitCycles:
    """Limit cycles of ż = f(z, p) by shooting with the period unknown.

    ``f`` a named casadi.Function ``f(z, p) -> zdot`` (inputs named "z", "p"); ``p`` the default parameters;
    ``parameter_names`` their names; ``n_steps`` Gauss–Legendre collocation steps per period of ``degree`` stages
    (fixed step: the residual stays smooth in (z₀, T, p)); ``nonsmooth`` what f does with non-smooth terms.
    """

    def __init__(self, f: ca.Function, p, parameter_names=(), n_steps: int = 100, degree: int = 4, nonsmooth: str = "smooth"):
        if not isinstance(f, ca.Function) or f.name_in() != ["z", "p"] or f.n_out() != 1:
            raise ModelError("LimitCycles: f must be a casadi.Function f(z, p) -> zdot with inputs named 'z', 'p'")
        p = np.atleast_1d(np.asarray(p, float))
        if p.size != f.numel_in(1):
            raise ModelError(f"LimitCycles: p has {p.size} entries; f takes p of size {f.numel_in(1)}")
        names = tuple(parameter_names) or tuple(f"p{i}" for i in range(p.size))
        if len(names) != p.size or "omega" in names:
            raise ModelError(f"LimitCycles: parameter_names {names!r}: one per parameter, and not 'omega' (the period's)")
        self.f, self.p, self.names, self.n = f, p, names, f.numel_in(0)
        z, t, P = ca.SX.sym("z", self.n), ca.SX.sym("t"), ca.SX.sym("p", p.size + 1)
        F = ca.Function("autonomous_as_forced", [z, t, P], [f(z, P[: p.size])], ["z", "t", "p"], ["zdot"])
        self.forced = ForcedSystem(F, tuple(p) + (1.0,), omega_index=p.size, parameter_names=names + ("omega",),
                                   nonsmooth=nonsmooth)
        self.shooting = Shooting(self.forced, n_steps=n_steps, degree=degree)

    def _p(self, p):
        p = self.p if p is None else np.atleast_1d(np.asarray(p, float))
        if p.size != self.p.size:
            raise ModelError(f"p has {p.size} entries; the system has {self.p.size}")
        return p

    def _index(self, parameter):
        if isinstance(parameter, str):
            if parameter not in self.names:
                raise ModelError(f"parameter {parameter!r}: allowed are {', '.join(map(repr, self.names))}")
            return self.names.index(parameter)
        if not 0 <= int(parameter) < self.p.size:
            raise ModelError(f"parameter index {parameter}; allowed 0 .. {self.p.size - 1}")
        return int(parameter)

    def _residual(self, z0, omega, p, z_ref, f_ref):
        """(G, G_x) of x = (z₀, ω): the shooting residual and the phase condition, and their Jacobian."""
        problem = self.shooting.zero_problem("omega", np.append(p, omega))
        r, r_u, r_w = problem.evaluate(z0, omega)
        G = np.append(r, f_ref @ (z0 - z_ref))
        J = np.block([[r_u, r_w[:, None]], [f_ref[None, :], np.zeros((1, 1))]])
        return G, J

    def cycle(self, z0, omega, p=None, iterations: int = 0) -> LimitCycle:
        """The LimitCycle through ``z0`` with angular frequency ``omega`` (2π/T) at ``p`` (no solve).

        Parameters
        ----------
        z0 : array_like of shape (n,)
        omega : float
            2π/T (rad/s).
        p : array_like, optional
            the parameters; default the system's.
        iterations : int, default 0
            the Newton iterations recorded.

        Returns
        -------
        LimitCycle
        """
        p = self._p(p)
        orbit = self.shooting.orbit(np.asarray(z0, float), np.append(p, omega))
        trivial, rest = split_trivial(orbit.multipliers)
        return LimitCycle(orbit, 2 * np.pi / omega, p, rest, complex(trivial), float(abs(trivial - 1)),
                          bool(np.all(np.abs(rest) < 1)), iterations)

    def solve(self, z0, period, p=None, tol: float = 1e-10, max_iter: int = 30) -> LimitCycle:
        """Newton on (z₀, ω) from the guess ``z0`` and ``period`` T, phase condition through ``z0``.

        Parameters
        ----------
        z0 : array_like of shape (n,)
        period : float
            T (s), > 0.
        p : array_like, optional
            the parameters; default the system's.
        tol, max_iter : float, int
            converged when a step is at most tol·(1 + ‖z‖ + ω); default 1e-10, 30.

        Returns
        -------
        LimitCycle

        Raises
        ------
        ModelError
            where ``z0`` has the wrong size or is an equilibrium, or ``period`` is not > 0.
        ShootingConvergenceError
            where Newton does not converge.
        """
        p = self._p(p)
        z = np.asarray(z0, float).ravel().copy()
        if z.size != self.n:
            raise ModelError(f"z0 has {z.size} entries; the system has {self.n} states")
        if not period > 0:
            raise ModelError(f"period = {period!r} s; allowed: > 0")
        z_ref = z.copy()
        f_ref = np.asarray(self.f(z_ref, p)).ravel()
        if not np.linalg.norm(f_ref) > 0:
            raise ModelError("z0 is an equilibrium (f(z0) = 0): the phase condition needs a point where the flow moves")
        f_ref = f_ref / np.linalg.norm(f_ref)
        omega = 2 * np.pi / period
        for it in range(1, max_iter + 1):
            G, J = self._residual(z, omega, p, z_ref, f_ref)
            dx = np.linalg.solve(J, -G)
            z, omega = z + dx[:-1], omega + dx[-1]
            if not (np.all(np.isfinite(z)) and omega > 0):
                break
            if np.linalg.norm(dx) <= tol * (1 + np.linalg.norm(z) + omega):
                return self.cycle(z, omega, p, it)
        raise ShootingConvergenceError(
            f"limit cycle at p = {p.tolist()}: Newton on (z0, omega) did not converge in {max_iter} iterations "
            f"(last step {np.linalg.norm(dx):.3e}, omega {omega:.6g} rad/s); give a closer z0 and period")

    def zero_problem(self, start: LimitCycle, parameter) -> ZeroProblem:
        """(z₀, ω) as a ZeroProblem in λ = p[parameter], the phase condition through ``start``'s z₀.

        Parameters
        ----------
        start : LimitCycle
        parameter : str or int
            the parameter's name or index.

        Returns
        -------
        ZeroProblem
        """
        k = self._index(parameter)
        z_ref = start.z0.copy()
        f_ref = np.asarray(self.f(z_ref, start.p)).ravel()
        f_ref = f_ref / np.linalg.norm(f_ref)
        n, base = self.n, start.p.copy()

        def at(lam):
            p = base.copy()
            p[k] = lam
            return p

        def evaluate(x, lam):
            z, omega = x[:n], x[n]
            G, J = self._residual(z, omega, at(lam), z_ref, f_ref)
            pw = np.append(at(lam), omega)
            _, _, r_lam = self.shooting.zero_problem(self.names[k], pw).evaluate(z, lam)
            return G, J, np.append(r_lam, 0.0)

        def monodromy(x, lam, G_x):
            Phi = G_x[:n, :n] + np.eye(n)
            _, rest = split_trivial(np.linalg.eigvals(Phi))
            return real_form(rest, "the nontrivial Floquet multipliers")

        return ZeroProblem(evaluate, n + 1, "periodic", monodromy, self.names[k], self.forced.nonsmooth)

    def continue_branch(self, start: LimitCycle, parameter, lam_range, h0=0.02, h_max=0.1, max_points=200,
                        **options) -> Branch:
        """Continue ``start`` in p[parameter] over ``lam_range`` = (a, b) from its value towards b.

        Parameters
        ----------
        start : the LimitCycle to start from (its z₀ fixes the phase condition)
        parameter : name or index of the parameter λ
        lam_range : (a, b), the continuation runs from start's λ towards b and stops outside [a, b]
        h0, h_max, max_points, options : for :meth:`rotorgen.runtime.numerics.continuation.ZeroProblem.continue_branch`

        Returns
        -------
        Branch : its ``u`` rows (z₀, ω); its spectrum the nontrivial multipliers (real form), so stability, folds,
        period doubling and Neimark–Sacker points are those of the orbit, not of the phase shift
        """
        k = self._index(parameter)
        a, b = (float(x) for x in lam_range)
        lam0 = float(start.p[k])
        problem = self.zero_problem(start, k)
        x0 = np.append(start.z0, 2 * np.pi / start.period)
        return problem.continue_branch(x0, lam0, lam_range=(min(a, b), max(a, b)), h0=h0, h_max=h_max,
                                       direction=1 if b > lam0 else -1, max_points=max_points, **options)

    def cycle_on(self, branch: Branch, i: int) -> LimitCycle:
        """The LimitCycle at point ``i`` of a branch from :meth:`continue_branch`.

        Parameters
        ----------
        branch : Branch
        i : int

        Returns
        -------
        LimitCycle
        """
        x, lam = branch.u[i], branch.lam[i]
        p = self.p.copy()
        p[self.names.index(branch.parameter)] = lam
        return self.cycle(x[: self.n], x[self.n], p)


def from_hopf(A, z_eq, amplitude: float):
    """First guess of the limit cycle born at a Hopf point: (z₀, T) with z₀ = z_eq + ε Re v, T = 2π/ω.

    Parameters
    ----------
    A : array_like of shape (n, n)
        the Jacobian of f at the equilibrium ``z_eq`` at (or just past) the Hopf point; v its eigenvector of the
        eigenvalue with the largest real part among those with Im λ > 0, scaled so max |v| = 1.
    z_eq : array_like of shape (n,)
    amplitude : float
        ε, in the unit of the states.

    Returns
    -------
    (ndarray of shape (n,), float)
        z₀ and T (s).

    Raises
    ------
    ModelError
        where ``A`` has no complex eigenvalue pair.
    """
    lam, vec = np.linalg.eig(np.asarray(A, float))
    upper = np.flatnonzero(lam.imag > 1e-12 * np.abs(lam))
    if not upper.size:
        raise ModelError("from_hopf: the Jacobian has no complex eigenvalue pair; not a Hopf point")
    k = upper[np.argmax(lam.real[upper])]
    v = vec[:, k] / vec[np.argmax(np.abs(vec[:, k])), k]
    return np.asarray(z_eq, float) + amplitude * v.real, 2 * np.pi / lam[k].imag
