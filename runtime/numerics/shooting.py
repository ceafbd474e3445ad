"""Periodic solutions of forced systems by shooting, with the monodromy matrix from the integrator's sensitivities.

ż = f(z, t, p) with forcing of angular frequency ω = p[omega_index] has the period T = n_periods · 2π/ω; time is
scaled to τ = t/T so that ω is an ordinary parameter.  Single or multiple shooting solves r_k = φ_k(u_k) − u_{k+1} = 0;
the monodromy Φ = Φ_{N−1}⋯Φ_0 comes from the segments' sensitivities (fixed-step Gauss–Legendre collocation by
default, :mod:`rotorgen.runtime.numerics.collocation`, step by step; or CVODES, by CasADi's AD), and every orbit
reports Liouville's check.  The choice of integrator, the cost and the compiled residual: docs/periodic_orbits.md.

A failure of the integrator's inner Newton solver raises :class:`ShootingConvergenceError` naming the parameters, the
Newton iteration, the segment (and for collocation the step, its times and its stage residual); inside a
continuation it counts as a failed corrector.
"""

import time
from dataclasses import replace

import numpy as np

from rotorgen.runtime.numerics.collocation import STAGE_TOL, CollocationSegment
from rotorgen.runtime.numerics.forced_system import ForcedSystem, PeriodicOrbit
from rotorgen.runtime.numerics.continuation import Branch, SpecialPoint, ZeroProblem
from rotorgen.runtime.numerics.shooting_functions import compiled_pair, cvodes, shooting_functions
from rotorgen.runtime.errors import ShootingConvergenceError, ShootingError
from rotorgen.runtime.interrupts import raise_pending


def _stage_failure(shooting, p, where, stage, steps, segments):
    """The ShootingConvergenceError of the first step whose stage residual is above STAGE_TOL (or NaN), of
    ``segments`` segments of ``steps`` steps over the period."""
    k = int(np.argmax(~(stage <= STAGE_TOL)))
    segment, step = divmod(k, steps)
    t = (k + np.array([0, 1])) / (segments * steps) * shooting.system.period(p)
    return ShootingConvergenceError(
        f"the collocation step's Newton iteration did not converge at {shooting._values(p)}, {where}, in segment "
        f"{segment} of {segments} (numbered from 0), step {step} of {steps}, t from {t[0]:.6g} to {t[1]:.6g} s: "
        f"max |G| / (1 + max |X|) = {stage[k]:.3g} (allowed {STAGE_TOL:g}); integrator {shooting.description}")


class Shooting:
    """Single (n_segments = 1) or multiple shooting for a ForcedSystem, built once.

    ``integrator`` "collocation" (default; ``n_steps`` Gauss–Legendre steps of ``degree`` stages per forcing period)
    or "cvodes" (adaptive, abstol = reltol = ``tol``); see docs/periodic_orbits.md for the choice.  ``compile``
    evaluates the residual and the Jacobian as compiled C (collocation only; CVODES is a library call already).
    The collocation steps and their sensitivities are :class:`rotorgen.runtime.numerics.collocation.CollocationSegment`:
    one step's code mapped over the steps, so that the C stays small whatever the size (a few seconds to compile).

    Attributes
    ----------
    system : the ForcedSystem;  n_segments : N;  n_unknowns : n·N, the size of u
    residual : ``casadi.Function`` ``residual(u, p) -> r`` (n·N), the shooting residual
    jacobian : ``casadi.Function`` ``jacobian(u, p) -> (r, r_u, r_p, trace_integral)``
    evaluate_residual, evaluate_jacobian : the functions evaluated: ``residual`` and ``jacobian`` with one more output,
        ``stage_residual`` (1, N·steps), each collocation step's max |G| / (1 + max |X|) (none for CVODES), checked
        against ``collocation.STAGE_TOL`` where they are used; with ``compile``, calls of one compiled library
    compile_seconds : wall time of generating, compiling and loading the C (a fraction of a second from the disk
        cache; 0 without ``compile``)
    """

    def __init__(self, system: ForcedSystem, n_segments: int = 1, integrator: str = "collocation", n_steps: int = 100,
                 degree: int = 4, tol: float = 1e-12, compile: bool = False):
        if int(n_segments) != n_segments or n_segments < 1:
            raise ShootingError(f"n_segments = {n_segments}; allowed: an integer >= 1")
        if integrator not in ("collocation", "cvodes"):
            raise ShootingError(f"integrator = {integrator!r}; allowed: 'collocation', 'cvodes'")
        if int(degree) != degree or not 1 <= degree <= 9:
            raise ShootingError(f"degree = {degree}; allowed: an integer 1 .. 9 (Gauss–Legendre stages)")
        if compile and integrator != "collocation":
            raise ShootingError(f"compile = True with integrator = {integrator!r}; allowed only with 'collocation'")
        self.system, self.n_segments = system, int(n_segments)
        self._settings = dict(integrator=integrator, n_steps=n_steps, degree=degree, tol=tol, compile=bool(compile))
        self.n_unknowns = system.n * self.n_segments
        f = shooting_functions(system, self.n_segments, integrator, n_steps, degree, tol)
        self.residual, self.jacobian, self.description = f.residual, f.jacobian, f.description
        self._dae, self._steps, self._collocation, self._segment = f.dae, f.steps, f.collocation, f.segment
        self._samplers = {}  # collocation trajectories of one period, by their number of steps (the orbit's samples)
        start = time.perf_counter()
        self.evaluate_residual, self.evaluate_jacobian = (compiled_pair(f.checked_residual, f.checked_jacobian)
                                                          if compile else (f.checked_residual, f.checked_jacobian))
        self.compile_seconds = time.perf_counter() - start if compile else 0.0

    def _call(self, function, u, p, where):
        """function(u, p) as NumPy arrays, its last output (the stage residuals) checked and left out; a failure of
        the inner solver (CasADi's exception, interpreted; a stage residual above STAGE_TOL or NaN, compiled or not)
        becomes a ShootingConvergenceError."""
        try:
            out = function(u, p)
        except RuntimeError as e:
            raise_pending()  # CasADi's text for a signal it saw: the interruption, not a failed solve
            raise self._inner_failure(u, p, where, e) from None
        *out, stage = [np.array(a) for a in out]
        if stage.size and not np.max(stage) <= STAGE_TOL:  # NaN fails too
            raise _stage_failure(self, p, where, stage.ravel(), self._steps, self.n_segments)
        return out if len(out) > 1 else out[0]

    def _samples(self, z0, p, n_samples):
        """(z (n_samples, n), τ grid (n_samples,), steps between samples): the orbit from z0 over one period by the
        shooting's integrator, with at least the shooting's steps (collocation: the step ends of one segment of
        (n_samples − 1)·steps steps; CVODES: its output grid)."""
        s = self._settings
        steps = max(1, int(np.ceil(s["n_steps"] * self.system.n_periods / (n_samples - 1))))
        grid = np.linspace(0.0, 1.0, n_samples)
        where = f"sampling the orbit at {n_samples} times ({steps} steps between samples)"
        try:
            if self._collocation is None:
                sampler = cvodes(self._dae, s["tol"], "sample", None, grid)
                return np.array(sampler(x0=z0, p=np.append(p, 0.0))["xf"]).T, grid, steps
            total = steps * (n_samples - 1)
            if total not in self._samplers:
                self._samplers[total] = CollocationSegment(self._collocation.dae, len(p), total, 1.0 / total,
                                                           s["degree"]).trajectory
            z, stage = (np.array(a) for a in self._samplers[total](z0, np.append(p, 0.0)))
        except RuntimeError as e:
            raise_pending()
            raise self._inner_failure(np.tile(z0, self.n_segments), p, where, e, segments=False) from None
        if not np.max(stage) <= STAGE_TOL:
            raise _stage_failure(self, p, where, stage.ravel(), total, 1)
        return np.column_stack([z0, z[:, steps - 1::steps]]).T, grid, steps

    def _values(self, p):
        return ", ".join(f"{name} = {v:.12g}" for name, v in zip(self.system.parameter_names, p))

    def _inner_failure(self, u, p, where, error, segments=True):
        n, N = self.system.n, self.n_segments
        segment = "in the sensitivities of one of the segments" if segments else "integrating the whole period from z(0)"
        for k in range(N if segments else 0):
            try:
                self._segment_end(u[k * n:(k + 1) * n], np.append(p, k / N))
            except RuntimeError:
                segment = f"in segment {k} of {N} (numbered from 0, τ from {k / N:.4g} to {(k + 1) / N:.4g})"
                break
        cause = [line.strip() for line in str(error).splitlines() if line.strip()][-1]
        return ShootingConvergenceError(f"the integrator's inner solver failed at {self._values(p)}, {where}, {segment}; "
                                        f"integrator {self.description}; CasADi says: {cause}")

    def _segment_end(self, z, P):
        """z at the end of a segment from z at its start, P = (p, τ₀); CasADi's exception where an inner solve fails."""
        if self._collocation is None:
            return np.array(self._segment(x0=z, p=P)["xf"]).ravel()
        return np.array(self._collocation.flow(z, P)[0]).ravel()

    def _p(self, p):
        p = np.array(self.system.p if p is None else p, dtype=float).ravel()
        if p.size != len(self.system.p):
            raise ShootingError(f"p has {p.size} entries; the system has {len(self.system.p)}")
        return p

    def segment_starts(self, z0, p=None):
        """u from z0 by integrating the segments once (the initial guess of multiple shooting)."""
        p = self._p(p)
        u = [np.asarray(z0, float).ravel()]
        for k in range(self.n_segments - 1):
            try:
                u.append(self._segment_end(u[-1], np.append(p, k / self.n_segments)))
            except RuntimeError as e:
                raise_pending()
                u_k = np.concatenate(u + [np.zeros((self.n_segments - k - 1) * self.system.n)])
                raise self._inner_failure(u_k, p, "integrating the initial guess to the segment starts", e) from None
        return np.concatenate(u)

    def monodromy_from(self, r_u):
        """Φ = Φ_{N−1}⋯Φ_0 and the segment matrices [Φ_k] from the residual's Jacobian r_u."""
        n, N = self.system.n, self.n_segments
        blocks = [np.array(r_u[k * n:(k + 1) * n, k * n:(k + 1) * n]) + (np.eye(n) if N == 1 else 0) for k in range(N)]
        Phi = np.eye(n)
        for B in blocks:
            Phi = B @ Phi
        return Phi, blocks

    def solve(self, z0, p=None, tol: float = 1e-10, max_iter: int = 30, n_samples: int = 101) -> PeriodicOrbit:
        """Newton on the shooting residual from the guess z0 (n,) or u (n·N,); returns the PeriodicOrbit.

        Parameters
        ----------
        z0 : array_like of shape (n,) or (n·N,)
        p : array_like, optional
            the parameters; default the system's.
        tol, max_iter, n_samples : float, int, int
            converged when max |du| <= tol·(1 + max |u|); default 1e-10, 30; samples of the orbit, default 101.

        Returns
        -------
        PeriodicOrbit

        Raises
        ------
        ShootingError, ShootingConvergenceError
            where ``z0`` has another size; where Newton does not converge.
        """
        p = self._p(p)
        u = np.asarray(z0, float).ravel()
        if u.size == self.system.n and self.n_segments > 1:
            u = self.segment_starts(u, p)
        if u.size != self.n_unknowns:
            raise ShootingError(f"z0 has {u.size} entries; allowed {self.system.n} (z0) or {self.n_unknowns} (u)")
        for it in range(1, max_iter + 1):
            r, r_u = self._call(self.evaluate_jacobian, u, p, f"shooting Newton iteration {it} of {max_iter}")[:2]
            du = np.linalg.solve(r_u, -r.ravel())
            u = u + du
            if np.max(np.abs(du)) <= tol * (1 + np.max(np.abs(u))):
                return self.orbit(u, p, n_samples)
        raise ShootingConvergenceError(f"shooting Newton did not converge in {max_iter} iterations at p = {p.tolist()}, "
                                       f"last |du| = {np.max(np.abs(du)):.3e} (tol {tol:g})")

    def orbit(self, u, p=None, n_samples: int = 101) -> PeriodicOrbit:
        """The PeriodicOrbit at shooting unknowns u and parameters p, with its multipliers and diagnostic.

        Parameters
        ----------
        u : array_like of shape (n·N,)
        p : array_like, optional
            default the system's.
        n_samples : int, default 101
            times of the orbit over one period.

        Returns
        -------
        PeriodicOrbit
        """
        p = self._p(p)
        u = np.asarray(u, float).ravel()
        r, r_u, _, quad = self._call(self.evaluate_jacobian, u, p, "evaluating the orbit")
        Phi, blocks = self.monodromy_from(r_u)
        logdet = sum(np.linalg.slogdet(B)[1] if np.linalg.det(B) > 0 else np.inf for B in blocks)
        mu = np.linalg.eigvals(Phi)
        mu = mu[np.argsort(-np.abs(mu))]
        T = self.system.period(p)
        zs, grid, steps = self._samples(u[:self.system.n], p, n_samples)
        return PeriodicOrbit(
            z0=u[:self.system.n].copy(), period=T, p=p, parameter_names=self.system.parameter_names, multipliers=mu,
            monodromy=Phi, stable=bool(np.abs(mu[0]) < 1), diagnostic=float(abs(logdet - quad.item())),
            diagnostic_kind="Liouville", residual=float(np.max(np.abs(r))), t=grid * T, z=zs, method="shooting",
            integrator=self.description, nonsmooth=self.system.nonsmooth)

    def zero_problem(self, parameter, p=None) -> ZeroProblem:
        """The shooting residual as a ZeroProblem G(u, λ) with λ = p[parameter] (name or index), for continuation."""
        p, k = self._p(p), self.system.index(parameter)

        def at(lam):
            pp = p.copy()
            pp[k] = lam
            return pp

        def evaluate(u, lam):
            r, r_u, r_p, _ = self._call(self.evaluate_jacobian, u, at(lam), "in a continuation corrector")
            return r.ravel(), r_u, r_p[:, k]

        def residual(u, lam):
            return self._call(self.evaluate_residual, u, at(lam), "in a continuation corrector").ravel()

        return ZeroProblem(evaluate=evaluate, n=self.n_unknowns, kind="periodic",
                           monodromy=lambda u, lam, r_u: self.monodromy_from(r_u)[0],
                           parameter=self.system.parameter_names[k], nonsmooth=self.system.nonsmooth,
                           residual=residual)

    def continue_branch(self, z0, parameter, p=None, **options) -> Branch:
        """Continue the periodic orbit through the guess ``z0`` (n,) at ``p`` in ``parameter`` (name or index).

        Parameters
        ----------
        z0 : (n,) guess of the orbit's start at p, solved by :meth:`solve` first
        parameter : the λ of the continuation, a name or an index of p
        p : the parameters, default the system's
        options : for :meth:`rotorgen.runtime.numerics.continuation.ZeroProblem.continue_branch` (lam_range, h0, …)

        Returns
        -------
        Branch : its ``u`` rows the shooting unknowns (n·N), its spectrum the Floquet multipliers
        """
        p, k = self._p(p), self.system.index(parameter)
        start = self.solve(z0, p)
        u0 = self.segment_starts(start.z0, p)
        return self.zero_problem(k, p).continue_branch(u0, p[k], **options)

    def orbit_on(self, branch: Branch, i: int, p=None, n_samples: int = 101) -> PeriodicOrbit:
        """The PeriodicOrbit at point i of a branch of :meth:`continue_branch`."""
        p = self._p(p)
        p[self.system.index(branch.parameter)] = branch.lam[i]
        return self.orbit(branch.u[i], p, n_samples)

    def period_doubled(self) -> "Shooting":
        """The same problem on twice the period (2 n_periods, 2 N segments)."""
        s = self._settings
        return Shooting(replace(self.system, n_periods=2 * self.system.n_periods), 2 * self.n_segments,
                        s["integrator"], s["n_steps"], s["degree"], s["tol"], s["compile"])

    def switch_period_doubling(self, pd: SpecialPoint, parameter, p=None, h: float = 1e-2, direction: int = 1, **kw):
        """Branch switching at a period doubling found in ``parameter``: continue the 2T orbit born there.

        The period-doubled problem has the T-orbit as a solution and a branch point at the PD; the new branch leaves
        it along the Floquet eigenvector v of the multiplier −1 (Kuznetsov §10.3.2), so the first predictor is
        (u*, λ*) + h (v, 0), with v carried to the 2N segment starts by the segment matrices (and v → −v after one
        period).

        Parameters
        ----------
        pd : SpecialPoint
        parameter : str or int
        p : array_like, optional
        h : float, default 1e-2
        direction : int, default 1
        **kw
            go to ZeroProblem.continue_branch.

        Returns
        -------
        (Shooting, Branch)
            the doubled Shooting and its branch.

        Raises
        ------
        ShootingError
            where ``pd`` is not a "PD" point with its eigenvector.
        """
        if pd.kind != "PD" or pd.vector is None:
            raise ShootingError(f"switch_period_doubling needs a 'PD' special point with its eigenvector; got {pd.kind!r}")
        p, k = self._p(p), self.system.index(parameter)
        p[k] = pd.lam
        n, N = self.system.n, self.n_segments
        r_u = self._call(self.evaluate_jacobian, pd.u, p, "at the period doubling")[1]
        _, blocks = self.monodromy_from(r_u)
        v = pd.vector[:n]
        vs, us = [], []
        for j in range(2 * N):
            vs.append(v)
            us.append(pd.u[(j % N) * n:(j % N + 1) * n])
            v = blocks[j % N] @ v
        u2, v2 = np.concatenate(us), np.concatenate(vs)
        doubled = self.period_doubled()
        tangent = np.append(direction * v2 / np.linalg.norm(v2), 0.0)
        branch = doubled.zero_problem(k, p).continue_branch(u2, pd.lam, tangent=tangent, h0=h, **kw)
        return doubled, branch

