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
    """

    solution: HBSolution
    speed: float
    multipliers: np.ndarray
    trivial: complex
    trivial_error: float
    liouville_error: float
    stable: bool
    steps: int = 0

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
    """

    def __init__(self, hb: CondensedHarmonicBalance, phase_dof: int = 0):
        if hb._g is not None and not hb._g_constant:
            raise ModelError(f"condensed limit cycles: f_ex '{hb.f_ex.name()}' depends on t or omega; allowed is a "
                             "constant force (an autonomous system)")
        if not 0 <= int(phase_dof) < hb.m:
            raise ModelError(f"condensed limit cycles: phase_dof = {phase_dof}; allowed 0 … {hb.m - 1} (an index of "
                             "nl_dofs)")
        self.hb, self.phase = hb, 2 * hb.m + int(phase_dof)  # b₁ of that coordinate in Y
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
            return CondensedCycle(sol, float(speed), None, None, None, None, None)
        Mono, Xi, s, log_det, ref = hb.lawson.monodromy(u[:-1], u[-1], steps, speed)
        trivial, rest = split_trivial(np.linalg.eigvals(Xi))
        return CondensedCycle(sol, float(speed), rest, complex(trivial), float(abs(trivial - 1)),
                              abs(log_det - ref), bool(np.all(np.abs(rest) < 1)), s)

    def zero_problem(self, stability=True):
        """G(u, speed) = 0 as a ZeroProblem in λ = speed; its monodromy the nontrivial multipliers (real form).

        Parameters
        ----------
        stability : bool, default True
            "periodic" with that monodromy; else "algebraic".

        Returns
        -------
        ZeroProblem
        """
        def monodromy(u, speed, G_u):
            Xi = self.hb.lawson.monodromy(u[:-1], u[-1], None, speed)[1]
            return real_form(split_trivial(np.linalg.eigvals(Xi))[1], "the nontrivial Floquet multipliers")

        kind = "periodic" if stability else "algebraic"
        return ZeroProblem(self.evaluate, self.N, kind, monodromy if stability else None, "speed", self.hb.nonsmooth)

    def continue_branch(self, start: CondensedCycle, speed_end, h0: float = 0.01, h_max: float = 0.1,
                        stability: bool = True, **options) -> Branch:
        """Continue ``start`` in the speed until it passes ``speed_end``.

        Parameters
        ----------
        start : the CondensedCycle to start from
        speed_end : where to stop, in the unit of the speed parameter
        h0, h_max : first and largest step, arclength in (Y, ω, speed)
        stability : the nontrivial multipliers at every point (and the PD and NS tests)
        options : for :meth:`rotorgen.runtime.numerics.continuation.ZeroProblem.continue_branch`

        Returns
        -------
        Branch : rows u = (Y, ω), ``lam`` the speed, its spectrum the nontrivial multipliers; folds, PD and NS of the
        cycle
        """
        u0 = np.append(self.hb.unknowns(start.solution), start.solution.omega)
        lo, hi = sorted((start.speed, float(speed_end)))
        return self.zero_problem(stability).continue_branch(u0, start.speed, h0=h0, h_max=h_max,
                                                            direction=1 if speed_end > start.speed else -1,
                                                            lam_range=(lo, hi), **options)
