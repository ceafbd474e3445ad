"""Limit cycles of the autonomous form of a condensed harmonic balance: the base frequency ω an unknown, a phase
condition, Floquet stability from the monodromy along the orbit with the trivial multiplier left out."""

from dataclasses import dataclass

import numpy as np

from rotorgen.runtime.errors import ConvergenceError, ModelError
from rotorgen.runtime.numerics.continuation import Branch, ZeroProblem
from rotorgen.runtime.numerics.fourier import HBSolution, damped_newton
from rotorgen.runtime.numerics.hb_condensed import CondensedHarmonicBalance
from rotorgen.runtime.numerics.spectra import real_form, split_trivial


@dataclass(frozen=True)
class CondensedCycle:
    """A limit cycle by the condensed harmonic balance.

    Attributes
    ----------
    solution : the HBSolution (all n coordinates; its ``omega`` the cycle's angular frequency, rad/s)
    speed : the parameter value (the factor of D_ω and f_nl's ``omega`` input)
    multipliers : the 2n − 1 nontrivial Floquet multipliers by decreasing modulus (None, and the next four, when
        stability was not asked for)
    trivial : the multiplier taken as the trivial one (nearest to 1); ``trivial_error`` = |trivial − 1|, the
        accuracy diagnostic of an autonomous orbit, with ``liouville_error`` (FloquetResult's)
    stable : all nontrivial |μ| < 1
    steps : the Lawson steps the monodromy took
    u : the unknowns (Y, ω) it was computed at (None: those of ``solution``)
    """

    solution: HBSolution
    speed: float
    multipliers: np.ndarray
    trivial: complex
    trivial_error: float
    liouville_error: float
    stable: bool
    steps: int = 0
    u: np.ndarray = None

    @property
    def period(self):
        return 2 * np.pi / self.solution.omega


class CondensedLimitCycles:
    """Limit cycles of the autonomous form of a :class:`CondensedHarmonicBalance`'s system,

        M q̈ + (D + p D_ω) q̇ + K q + Sᵀ f_nl(S q, S q̇, S q̈, p) = f_0,

    with the base frequency ω of the harmonic balance an unknown and p (``speed``: a rotor's spin speed, the factor
    of its gyroscopic D_ω, f_nl's ``omega`` input) the parameter.  f_ex must be constant (gravity, a preload).
    The phase is fixed by the condition that the sine coefficient b₁ of nonlinear coordinate ``phase_dof`` vanish
    (the orbit's time origin where that coordinate's fundamental peaks; Krack & Gross 2019, §3.4): unknowns
    u = (Y, ω), N + 1 of them.  Stability from the monodromy along the orbit (Lawson's RK4, as the forced class),
    the trivial multiplier (the phase shift) left out of the stability and bifurcation tests and reported as the
    accuracy diagnostic, as :mod:`rotorgen.runtime.numerics.limit_cycles` does for shooting.

    ``multiplier_tol`` (None: Liouville's check) is the stopping rule of the Lawson steps' doublings: the multipliers
    of modulus ≥ 0.1 at s steps within it of those at s/2 (:meth:`LawsonMonodromy.monodromy`).
    """

    def __init__(self, hb: CondensedHarmonicBalance, phase_dof: int = 0, multiplier_tol: float = None):
        if hb._g is not None and not hb._g_constant:
            raise ModelError(f"condensed limit cycles: f_ex '{hb.f_ex.name()}' depends on t or omega; allowed is a "
                             "constant force (an autonomous system)")
        if not 0 <= int(phase_dof) < hb.m:
            raise ModelError(f"condensed limit cycles: phase_dof = {phase_dof}; allowed 0 … {hb.m - 1} (an index of "
                             "nl_dofs)")
        if multiplier_tol is not None and not multiplier_tol > 0:
            raise ModelError(f"condensed limit cycles: multiplier_tol = {multiplier_tol!r}; allowed: > 0, or None")
        self.hb, self.phase = hb, 2 * hb.m + int(phase_dof)  # b₁ of that coordinate in Y
        self.multiplier_tol = multiplier_tol
        self.N = hb.N + 1

    def evaluate(self, u, speed):
        """(G (N+1,), ∂G/∂u (N+1, N+1), ∂G/∂speed (N+1,)) at u = (Y, ω).

        Parameters
        ----------
        u : array_like of shape (N+1,)
            (Y, ω), ω in rad/s.
        speed : float
            the parameter (a rotor's spin speed, rad/s).

        Returns
        -------
        tuple of ndarray

        Raises
        ------
        ConvergenceError
            where ω is not > 0.
        """
        hb, speed = self.hb, float(speed)
        u = np.asarray(u, float).ravel()
        Y, omega = u[:-1], float(u[-1])
        if not omega > 0:
            raise ConvergenceError(f"condensed limit cycle at speed {speed:.8g}: ω = {omega:.6g} rad/s; the cycle's "
                                   "frequency must stay > 0 (a guess too far from a cycle?)")
        R, J, Jw, Js = hb._evaluate(Y, omega, speed)
        G = np.append(R, Y[self.phase])
        Gu = np.zeros((self.N, self.N))
        Gu[:-1, :-1], Gu[:-1, -1], Gu[-1, self.phase] = J, Jw, 1.0
        return G, Gu, np.append(Js, 0.0)

    def guess(self, omega, amplitude, q0=None, shape=None):
        """u = (Y, ω) of a first guess: y = y₀ + ``amplitude``·Re(s e^{iωt}) on the nonlinear coordinates.

        Parameters
        ----------
        omega : float
            ω (rad/s).
        amplitude : float
            in the unit of the coordinates (m, rad).
        q0 : array_like of shape (n,), optional
            y₀ are its nonlinear coordinates (the equilibrium; default 0).
        shape : array_like of shape (n,), complex, optional
            the critical mode's displacements at a Hopf point, e.g. the q part of its eigenvector; default 1 on each.
            s, its nonlinear coordinates, is scaled to |s| ≤ 1 and turned so that the phase coordinate's s is real (the
            phase condition).

        Returns
        -------
        ndarray of shape (N+1,)

        Raises
        ------
        ModelError
            where the shape is zero on the nonlinear coordinates.
        """
        hb = self.hb
        S, k = hb.nl_dofs, self.phase - 2 * hb.m
        s = np.ones(hb.m, complex) if shape is None else np.asarray(shape, complex).ravel()[S]
        if not np.any(s):
            raise ModelError("condensed limit cycles: the shape is zero on the nonlinear coordinates")
        s = s / np.max(np.abs(s))
        if abs(s[k]) > 0:
            s = s * np.conj(s[k]) / abs(s[k])
        Y = np.zeros((hb.nh, hb.m))
        if q0 is not None:
            Y[0] = np.asarray(q0, float).ravel()[S]
        Y[1], Y[2] = amplitude * s.real, -amplitude * s.imag  # Re(s e^{iωt}) = Re s cos ωt − Im s sin ωt
        return np.append(Y.ravel(), float(omega))

    def solve(self, speed, u0, tol=1e-12, max_iter=40, stability=True) -> CondensedCycle:
        """Newton on G(u, speed) = 0 from ``u0`` = (Y, ω); a CondensedCycle, with its multipliers if ``stability``.

        Parameters
        ----------
        speed : float
            the parameter (rad/s).
        u0 : array_like of shape (N+1,)
            (Y, ω).
        tol, max_iter : float, int
            as in :func:`damped_newton`; default 1e-12, 40.
        stability : bool, default True

        Returns
        -------
        CondensedCycle

        Raises
        ------
        ModelError
            where ``u0`` has not N + 1 entries.
        ConvergenceError
            where Newton does not converge, or converges to the equilibrium (every harmonic zero).
        """
        u = np.asarray(u0, float).ravel()
        if u.size != self.N:
            raise ModelError(f"condensed limit cycles: u0 has {u.size} entries; allowed is N + 1 = {self.N} "
                             "(the unknowns Y and ω)")
        u, _ = damped_newton(lambda u: self.evaluate(u, speed)[:2], lambda u: self.evaluate(u, speed)[0], u, tol,
                             max_iter, f"condensed limit cycle at speed {float(speed):.8g}, H = {self.hb.H}", "u0")
        if np.max(np.abs(u[self.hb.m:-1])) <= 1e-9 * max(1.0, np.max(np.abs(u[:self.hb.m]))):
            raise ConvergenceError(f"condensed limit cycle at speed {float(speed):.8g}: Newton converged to the "
                                   "equilibrium (every harmonic zero, which solves the autonomous balance for any ω), "
                                   "not to a cycle; start from a larger amplitude, or from a settled transient")
        return self.cycle(u, speed, stability=stability)

    def cycle(self, u, speed, steps=None, stability=True) -> CondensedCycle:
        """The CondensedCycle of the unknowns ``u`` at ``speed`` (no solve).

        Parameters
        ----------
        u : array_like of shape (N+1,)
            (Y, ω).
        speed : float
            the parameter (rad/s).
        steps : int, optional
            Lawson steps; default the class's rule.
        stability : bool, default True

        Returns
        -------
        CondensedCycle
        """
        u = np.asarray(u, float).ravel()
        hb = self.hb
        sol = hb.solution(u[:-1], u[-1], speed=speed)
        if not stability:
            return CondensedCycle(sol, float(speed), None, None, None, None, None, u=u)
        Mono, Xi, s, log_det, ref = hb.lawson.monodromy(u[:-1], u[-1], steps, speed,
                                                        multiplier_tol=self.multiplier_tol)
        trivial, rest = split_trivial(np.linalg.eigvals(Xi))
        return CondensedCycle(sol, float(speed), rest, complex(trivial), float(abs(trivial - 1)),
                              abs(log_det - ref), bool(np.all(np.abs(rest) < 1)), s, u)

    def zero_problem(self, stability=True, start: CondensedCycle = None, chain_steps: bool = False):
        """G(u, speed) = 0 as a ZeroProblem in λ = speed; its monodromy the nontrivial multipliers (real form).

        With ``chain_steps`` each monodromy starts its Lawson steps at the count the previous one ended with
        (:meth:`LawsonMonodromy.monodromy`'s ``start_steps``): the doublings are not redone at every point, but the
        count never falls along the branch.  On the turbocharger's whirl branch (40 points from 5,815 rpm,
        benchmarks/RESULTS_floquet.md) with the exact averaged ball contacts: 17 % less CPU time, the largest
        multiplier moduli within 1.3e-7 (with the 128-point averaged contacts, whose force Jacobians dominated, it
        cost more).

        Parameters
        ----------
        stability : bool, default True
            "periodic" with that monodromy; else "algebraic".
        start : CondensedCycle, optional
            the branch's first point: at its unknowns its multipliers are taken as they are (not computed again)
            (and, with ``chain_steps``, its Lawson steps start the next point's).
        chain_steps : bool, default False

        Returns
        -------
        ZeroProblem
        """
        last = {"steps": None if start is None or not chain_steps else start.steps}
        known = {}
        if start is not None and start.multipliers is not None:
            known[self._key(self._unknowns(start), start.speed)] = start.multipliers

        def monodromy(u, speed, G_u):
            rest = known.get(self._key(u, speed))
            if rest is None:
                _, Xi, steps, _, _ = self.hb.lawson.monodromy(u[:-1], u[-1], None, speed, last["steps"],
                                                              self.multiplier_tol)
                last["steps"] = steps if chain_steps else None
                rest = split_trivial(np.linalg.eigvals(Xi))[1]
            return real_form(rest, "the nontrivial Floquet multipliers")

        kind = "periodic" if stability else "algebraic"
        return ZeroProblem(self.evaluate, self.N, kind, monodromy if stability else None, "speed", self.hb.nonsmooth)

    def _unknowns(self, cycle: CondensedCycle):
        """(Y, ω) of ``cycle``: those it was computed at, else its solution's."""
        return cycle.u if cycle.u is not None else np.append(self.hb.unknowns(cycle.solution), cycle.solution.omega)

    @staticmethod
    def _key(u, speed):
        """The exact bytes of (u, speed): the start's multipliers are reused at that point only."""
        return np.asarray(u, float).tobytes() + np.float64(speed).tobytes()

    def continue_branch(self, start: CondensedCycle, speed_end, h0: float = 0.01, h_max: float = 0.1,
                        stability: bool = True, chain_steps: bool = False, **options) -> Branch:
        """Continue ``start`` in the speed until it passes ``speed_end``.

        ``start`` is taken as a point of the branch as it is (it was solved; not corrected again), with its
        multipliers where it has them: its monodromy is not computed twice.

        Parameters
        ----------
        start : the CondensedCycle to start from
        speed_end : where to stop, in the unit of the speed parameter
        h0, h_max : first and largest step, arclength in (Y, ω, speed)
        stability : the nontrivial multipliers at every point (and the PD and NS tests)
        chain_steps : each point's Lawson steps start at the count the previous point ended with (:meth:`zero_problem`)
        options : for :meth:`rotorgen.runtime.numerics.continuation.ZeroProblem.continue_branch`

        Returns
        -------
        Branch : rows u = (Y, ω), ``lam`` the speed, its spectrum the nontrivial multipliers; folds, PD and NS of the
        cycle
        """
        u0 = self._unknowns(start)
        lo, hi = sorted((start.speed, float(speed_end)))
        direction = 1 if speed_end > start.speed else -1
        _, G_u, G_s = self.evaluate(u0, start.speed)
        tangent = np.linalg.svd(np.column_stack([G_u, G_s]))[2][-1]  # the null vector of [G_u G_s], as first_point's
        tangent = tangent if tangent[-1] * direction > 0 else -tangent
        problem = self.zero_problem(stability, start, chain_steps)
        return problem.continue_branch(u0, start.speed, h0=h0, h_max=h_max, direction=direction, tangent=tangent,
                                       lam_range=(lo, hi), **options)
