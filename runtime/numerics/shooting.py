"""Periodic solutions of forced systems by shooting, with the monodromy matrix from CasADi's sensitivities.

ż = f(z, t, p) with forcing of angular frequency ω = p[omega_index] has the period T = n_periods · 2π/ω; time is
scaled to τ = t/T so that ω is an ordinary parameter.  Single or multiple shooting solves r_k = φ_k(u_k) − u_{k+1} = 0;
the monodromy Φ = Φ_{N−1}⋯Φ_0 comes from the segments' Jacobians by AD through the integrator (fixed-step
Gauss–Legendre collocation by default, or CVODES), and every orbit reports Liouville's check.  The choice of
integrator, the cost and the compiled residual: docs/periodic_orbits.md.

A failure of the integrator's inner Newton solver raises :class:`ShootingConvergenceError` naming the parameters, the
Newton iteration, the segment and CasADi's message; inside a continuation it counts as a failed corrector.
"""

import time
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from rotorgen.runtime.compile import compiled
from rotorgen.runtime.numerics.collocation import STAGE_TOL, CollocationSegment
from rotorgen.runtime.numerics.continuation import Branch, SpecialPoint, ZeroProblem
from rotorgen.runtime.errors import ShootingConvergenceError, ShootingError
from rotorgen.runtime.interrupts import raise_pending


@dataclass(frozen=True)
class ForcedSystem:
    """ż = f(z, t, p) forced with period T = n_periods · 2π / p[omega_index].

    Attributes
    ----------
    f : named ``casadi.Function`` ``f(z, t, p) -> zdot``, z (n,), t scalar (s), p (n_p,)
    p : (n_p,) default parameter values
    omega_index : index in p of the forcing angular frequency ω (rad/s)
    n_periods : number of forcing periods in the period sought (common period of commensurate excitations)
    parameter_names : names of the entries of p (default p0, p1, ...)
    nonsmooth : what f does with non-smooth terms ("smooth", "exact", "smoothed, width 1e-6 m", "guarded"),
        copied into every result
    """

    f: ca.Function
    p: tuple
    omega_index: int = 0
    n_periods: int = 1
    parameter_names: tuple = ()
    nonsmooth: str = "smooth"

    def __post_init__(self):
        f = self.f
        if not isinstance(f, ca.Function) or f.n_in() != 3 or f.n_out() != 1:
            raise ShootingError("ForcedSystem.f must be a casadi.Function f(z, t, p) -> zdot (3 inputs, 1 output)")
        if f.name_in() != ["z", "t", "p"]:
            raise ShootingError(f"ForcedSystem.f inputs are named {f.name_in()}; expected ['z', 't', 'p']")
        p = np.array(self.p, dtype=float).ravel()
        object.__setattr__(self, "p", tuple(p))
        if p.size != f.numel_in(2):
            raise ShootingError(f"ForcedSystem.p has {p.size} entries; f takes p of size {f.numel_in(2)}")
        if f.numel_out(0) != f.numel_in(0) or f.numel_in(1) != 1:
            raise ShootingError(f"f must map z ({f.numel_in(0)}) and scalar t to zdot of the size of z; got {f.numel_out(0)}")
        if not 0 <= self.omega_index < p.size:
            raise ShootingError(f"ForcedSystem.omega_index = {self.omega_index}; allowed 0 .. {p.size - 1}")
        if int(self.n_periods) != self.n_periods or self.n_periods < 1:
            raise ShootingError(f"ForcedSystem.n_periods = {self.n_periods}; allowed: an integer >= 1")
        names = tuple(self.parameter_names) or tuple(f"p{i}" for i in range(p.size))
        if len(names) != p.size:
            raise ShootingError(f"ForcedSystem.parameter_names has {len(names)} names for {p.size} parameters")
        object.__setattr__(self, "parameter_names", names)

    @property
    def n(self):
        """Number of states."""
        return self.f.numel_in(0)

    def index(self, parameter):
        """Index of a parameter given by name or index.

        Parameters
        ----------
        parameter : str or int

        Returns
        -------
        int

        Raises
        ------
        ShootingError
            where the name is unknown or the index outside p.
        """
        if isinstance(parameter, str):
            if parameter not in self.parameter_names:
                raise ShootingError(f"parameter {parameter!r} unknown; allowed: {list(self.parameter_names)}")
            return self.parameter_names.index(parameter)
        if not 0 <= int(parameter) < len(self.p):
            raise ShootingError(f"parameter index {parameter}; allowed 0 .. {len(self.p) - 1}")
        return int(parameter)

    def period(self, p=None):
        """The period T (s) at parameters p.

        Parameters
        ----------
        p : array_like, optional
            default the system's.

        Returns
        -------
        float
        """
        p = self.p if p is None else p
        return self.n_periods * 2 * np.pi / p[self.omega_index]


@dataclass
class PeriodicOrbit:
    """A periodic solution and its Floquet stability.

    Attributes
    ----------
    z0 : (n,) state at t = 0;  period : T (s);  p : (n_p,) parameters;  parameter_names : their names
    multipliers : (n,) complex Floquet multipliers, eigenvalues of the monodromy matrix, by decreasing modulus
    monodromy : (n, n) Φ = ∂z(T)/∂z(0)
    stable : all |μ| < 1
    diagnostic : |log det Φ − ∮ tr ∂f/∂z dt| (Liouville's formula), diagnostic_kind "Liouville"
    residual : max |z(T) − z(0)|
    t : (n_samples,) times over one period (s);  z : (n_samples, n) the orbit sampled there
    method : "shooting";  integrator : the integrator and its settings;  nonsmooth : as in the ForcedSystem
    """

    z0: np.ndarray
    period: float
    p: np.ndarray
    parameter_names: tuple
    multipliers: np.ndarray
    monodromy: np.ndarray
    stable: bool
    diagnostic: float
    diagnostic_kind: str
    residual: float
    t: np.ndarray
    z: np.ndarray
    method: str
    integrator: str
    nonsmooth: str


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
        against ``collocation.STAGE_TOL`` where they are used; with ``compile``, their compiled C (``casadi.external``)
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
        n, N, n_p = system.n, self.n_segments, len(system.p)
        self.n_unknowns = n * N
        z, tau, P = ca.SX.sym("z", n), ca.SX.sym("tau"), ca.SX.sym("p", n_p + 1)  # P = (p, tau_0 of the segment)
        T = system.n_periods * 2 * ca.pi / P[system.omega_index]
        t = T * (P[n_p] + tau)
        zdot = system.f(z, t, P[:n_p])
        self._dae = {"x": z, "p": P, "t": tau, "ode": T * zdot, "quad": T * ca.trace(ca.jacobian(zdot, z))}
        self._steps = steps = max(1, int(np.ceil(n_steps * system.n_periods / N)))
        self.description = (f"collocation (Gauss-Legendre, degree {degree}, {steps} steps per segment, {N} segment(s))"
                            if integrator == "collocation" else f"cvodes (abstol = reltol = {tol:g}, {N} segment(s))")
        u, pm = ca.MX.sym("u", n * N), ca.MX.sym("p", n_p)
        if integrator == "collocation":
            dae = ca.Function("shooting_dae", [z, tau, P], [self._dae["ode"], self._dae["quad"]])
            self._collocation = CollocationSegment(dae, n_p, steps, 1.0 / (N * steps), int(degree))
            self._samplers = {}  # trajectories of one period, by their number of steps (orbit's samples)
            checked = self._collocation_functions(u, pm)
        else:
            self._collocation, self._segment = None, self._integrator("segment", 1.0 / N, steps)
            checked = self._integrator_functions(u, pm)
        (r, r_u, r_p, quad, stage), (r_only, stage_only) = checked
        self.residual = ca.Function("shooting_residual", [u, pm], [r_only], ["u", "p"], ["r"])
        self.jacobian = ca.Function("shooting_jacobian", [u, pm], [r, r_u, r_p, quad],
                                    ["u", "p"], ["r", "r_u", "r_p", "trace_integral"])
        # the functions evaluated carry each collocation step's stage residual, which _call checks (collocation.py)
        residual = ca.Function("shooting_residual_checked", [u, pm], [r_only, stage_only], ["u", "p"],
                               ["r", "stage_residual"])
        jacobian = ca.Function("shooting_jacobian_checked", [u, pm], [r, r_u, r_p, quad, stage], ["u", "p"],
                               ["r", "r_u", "r_p", "trace_integral", "stage_residual"])
        start = time.perf_counter()
        self.evaluate_residual, self.evaluate_jacobian = ((compiled(residual), compiled(jacobian)) if compile
                                                          else (residual, jacobian))
        self.compile_seconds = time.perf_counter() - start if compile else 0.0

    def _collocation_functions(self, u, pm):
        """(r, r_u, r_p, trace integral, stage residuals) and (r, stage residuals) of the Gauss–Legendre segments: each
        segment's Φ_k and Ψ_k from its step-by-step sensitivities, r_u = diag(Φ_k) − (I on the next segment's block)."""
        n, N = self.system.n, self.n_segments
        full, alone = [], []
        for k in range(N):
            full.append(self._collocation.sensitivity(u[k * n:(k + 1) * n], ca.vertcat(pm, k / N)))
            alone.append(self._collocation.flow(u[k * n:(k + 1) * n], ca.vertcat(pm, k / N)))
        zf, Phi, Psi, qf, stage = zip(*full)
        shift = ca.sparsify(ca.DM(np.kron(np.roll(np.eye(N), 1, axis=1), np.eye(n))))  # u ↦ u_{k+1} on row block k
        u_next = ca.mtimes(shift, u)
        return ((ca.vertcat(*zf) - u_next, ca.diagcat(*Phi) - shift, ca.vertcat(*Psi), sum(qf), ca.horzcat(*stage)),
                (ca.vertcat(*[a[0] for a in alone]) - u_next, ca.horzcat(*[a[2] for a in alone])))

    def _integrator_functions(self, u, pm):
        """The same outputs through CasADi's integrator (CVODES) and its AD sensitivities, with no stage residuals."""
        n, N = self.system.n, self.n_segments
        r, quad = [], 0
        for k in range(N):
            out = self._segment(x0=u[k * n:(k + 1) * n], p=ca.vertcat(pm, k / N))
            r.append(out["xf"] - u[((k + 1) % N) * n:((k + 1) % N + 1) * n])
            quad += out["qf"]
        r = ca.vertcat(*r)
        J = ca.jacobian(r, ca.vertcat(u, pm))  # one joint Jacobian: about 3x cheaper than r_u and r_p apart
        none = ca.DM.zeros(1, 0)
        return (r, J[:, :n * N], J[:, n * N:], quad, none), (r, none)

    def _call(self, function, u, p, where):
        """function(u, p) as NumPy arrays, its last output (the stage residuals) checked and left out; a failure of
        the inner solver (CasADi's exception where interpreted, a stage residual above STAGE_TOL where compiled)
        becomes a ShootingConvergenceError."""
        try:
            out = function(u, p)
        except RuntimeError as e:
            raise_pending()  # CasADi's text for a signal it saw: the interruption, not a failed solve
            raise self._inner_failure(u, p, where, e) from None
        *out, stage = [np.array(a) for a in out]
        if stage.size and not np.max(stage) <= STAGE_TOL:  # NaN fails too
            raise self._stage_failure(p, where, stage.ravel())
        return out if len(out) > 1 else out[0]

    def _stage_failure(self, p, where, stage, steps=None, segments=None):
        """The ShootingConvergenceError of the first step whose stage residual is above STAGE_TOL (or NaN); ``steps``
        per segment and ``segments`` over the period default to the shooting's."""
        S, N = steps or self._steps, segments or self.n_segments
        k = int(np.argmax(~(stage <= STAGE_TOL)))
        segment, step = divmod(k, S)
        t = (k + np.array([0, 1])) / (N * S) * self.system.period(p)
        return ShootingConvergenceError(
            f"the collocation step's Newton iteration did not converge at {self._values(p)}, {where}, in segment "
            f"{segment} of {N} (numbered from 0), step {step} of {S}, t from {t[0]:.6g} to {t[1]:.6g} s: "
            f"max |G| / (1 + max |X|) = {stage[k]:.3g} (allowed {STAGE_TOL:g}); integrator {self.description}")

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
                return np.array(self._integrator("sample", None, steps, grid)(x0=z0, p=np.append(p, 0.0))["xf"]).T, grid, steps
            total = steps * (n_samples - 1)
            if total not in self._samplers:
                self._samplers[total] = CollocationSegment(self._collocation.dae, len(p), total, 1.0 / total,
                                                           s["degree"]).trajectory
            z, stage = (np.array(a) for a in self._samplers[total](z0, np.append(p, 0.0)))
        except RuntimeError as e:
            raise_pending()
            raise self._inner_failure(np.tile(z0, self.n_segments), p, where, e, segments=False) from None
        if not np.max(stage) <= STAGE_TOL:
            raise self._stage_failure(p, where, stage.ravel(), total, 1)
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

    def _integrator(self, name, tf, steps, grid=None):
        s = self._settings
        if s["integrator"] == "collocation":
            opts = {"number_of_finite_elements": steps, "interpolation_order": s["degree"],
                    "collocation_scheme": "legendre", "simplify": True, "rootfinder": "fast_newton"}
        else:
            opts = {"abstol": s["tol"], "reltol": s["tol"], "fsens_err_con": True, "max_num_steps": 10**6}
        return ca.integrator(name, s["integrator"], self._dae, 0.0, tf if grid is None else list(grid), opts)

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

