"""The autonomous rotor's limit cycles (the seal whirl born at a Hopf point of the equilibrium): by the condensed
harmonic balance, the fast way, and by shooting on its first-order form, the check.

The rotor without unbalance (:func:`rotorgen.runtime.nonlinear.equilibria.autonomous`: gravity, seals, ball bearings
averaged over a ball pass or linearised) has no forcing to fix the period; both methods solve for it with a phase
condition (:mod:`rotorgen.runtime.numerics.hb_limit_cycles`, :mod:`rotorgen.runtime.numerics.limit_cycles`).
"""

from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np

from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.nonlinear import equilibria
from rotorgen.runtime.nonlinear.rotor_periodic import RotorForced
from rotorgen.runtime.numerics.hb_condensed import CondensedHarmonicBalance, compile_forces
from rotorgen.runtime.numerics.hb_limit_cycles import CondensedLimitCycles
from rotorgen.runtime.numerics.limit_cycles import LimitCycles
from rotorgen.runtime.system.static import linear_guess
from rotorgen.runtime.system.system import System


@dataclass(frozen=True)
class RotorCycles:
    """The autonomous rotor as condensed limit cycles in the speed: ``cycles`` (CondensedLimitCycles, parameter Ω in
    rad/s), ``auto`` (its :class:`rotorgen.runtime.nonlinear.equilibria.Autonomous`: equilibria, linearisation, Hopf points),
    ``system`` and the nonlinear coordinates ``S``."""

    cycles: object
    auto: object
    system: System

    #: Samples per period of :meth:`over_period` by default (:func:`rotorgen.runtime.nonlinear.measure.measure`).
    period_samples = 256

    @property
    def S(self):
        return np.asarray(self.system.S)

    @property
    def rotor(self):
        return self.system.rotor

    def over_period(self, u, speed, k, n_samples):
        """Coordinate ``k`` of the cycle of unknowns ``u`` at ``speed`` over one period.

        Parameters
        ----------
        u : ndarray
            the unknowns (Y, ω) (a row of a branch of :meth:`CondensedLimitCycles.continue_branch`).
        speed : float
            Ω (rad/s).
        k : int
            the coordinate.
        n_samples : int
            the series is evaluated at ``n_samples`` equidistant times of one period (the end left out).

        Returns
        -------
        ndarray of shape (n_samples,)
        """
        s = self.cycles.hb.solution(u[:-1], u[-1], speed=speed)
        return s.q(np.linspace(0, s.period, n_samples, endpoint=False))[k]


def autonomous_hb(rotor, H: int, bearings: str = "averaged", stiffness_shift=None, n_time: Optional[int] = None,
                  multiplier_tol: Optional[float] = None, jacobian_samples: Optional[int] = None,
                  **autonomous_options) -> RotorCycles:
    """The rotor without unbalance as a condensed harmonic balance of its limit cycles, ω unknown.

    The rotor is that of :func:`rotorgen.runtime.nonlinear.equilibria.autonomous` (gravity, seals, ball bearings
    averaged or linear); its limit cycles are the seal-whirl cycles born at a Hopf point of the equilibrium.
    M, C, K, D_ω = G (the speed Ω the parameter), gravity as the constant force, and f_nl the rest of the autonomous
    residual on the nonlinear coordinates S (the seals' forces with their inertia, the averaged Hertz contacts).

    Parameters
    ----------
    rotor : Rotor, System or RotorForced
        the rotor.
    H : int
        number of harmonics.
    bearings : str, optional
        ``"averaged"`` over a ball pass (default) or ``"linear"``.
    stiffness_shift : float, optional
        as in :func:`rotorgen.runtime.nonlinear.rotor_hb.harmonic_balance` (N/m); default the mean diagonal of K at S.
    n_time : int, optional
        AFT samples per period.
    multiplier_tol : float, optional
        the Lawson steps' stopping rule of :class:`CondensedLimitCycles` (None: Liouville's check).
    jacobian_samples : int, optional
        the force Jacobians of the monodromy interpolated from this many equidistant times of the period
        (:class:`~rotorgen.runtime.numerics.lawson_monodromy.LawsonMonodromy`'s ``jacobian_samples``; None: evaluated
        at every stage time).
    **autonomous_options
        go to :func:`~rotorgen.runtime.nonlinear.equilibria.autonomous`.

    Returns
    -------
    RotorCycles

    Raises
    ------
    ModelError
        where ``H`` is not an integer >= 1, or the rotor has no nonlinear element (seal or ball bearing).
    """
    system = rotor.system if isinstance(rotor, RotorForced) else rotor if isinstance(rotor, System) else System(rotor)
    if int(H) != H or H < 1:
        raise ModelError(f"H = {H!r}; allowed: an integer >= 1")
    S = [int(i) for i in system.S]
    if not S:
        raise ModelError("autonomous_hb: the rotor has no nonlinear element (seal or ball bearing); its equilibrium "
                         "and eigenvalues say everything (runtime/nonlinear/equilibria.py)")
    auto = equilibria.autonomous(system, bearings, **autonomous_options)
    n, m = system.n, len(S)
    y, yd, ydd, Om = ca.SX.sym("q", m), ca.SX.sym("qd", m), ca.SX.sym("qdd", m), ca.SX.sym("omega")
    q, qd, qdd = (ca.SX.zeros(n) for _ in range(3))
    for k, i in enumerate(S):
        q[i], qd[i], qdd[i] = y[k], yd[k], ydd[k]
    linear = (ca.mtimes(ca.DM(system.M), qdd) + ca.mtimes(ca.DM(system.C) + Om * ca.DM(system.G), qd)
              + ca.mtimes(ca.DM(system.K), q) - ca.DM(system.F_gravity))
    f_nl = ca.Function("autonomous_nonlinear", [y, yd, ydd, Om], [(auto.residual(q, qd, qdd, Om) - linear)[S]],
                       ["q", "qd", "qdd", "omega"], ["f"])
    t, w = ca.SX.sym("t"), ca.SX.sym("omega")
    gravity = ca.Function("gravity", [t, w], [ca.DM(system.F_gravity)], ["t", "omega"], ["f"])
    shift = float(np.mean(np.diag(system.K)[S])) if stiffness_shift is None else stiffness_shift
    hb = CondensedHarmonicBalance(system.M, system.C, system.K, H, f_nl=f_nl, f_ex=gravity, nl_dofs=S,
                                  D_omega=system.G, n_time=n_time, nonsmooth=auto.note, stiffness_shift=shift)
    hb.lawson.jacobian_samples = jacobian_samples
    compile_forces(hb)  # the Lawson stage times evaluate them thousands of times a monodromy
    return RotorCycles(CondensedLimitCycles(hb, multiplier_tol=multiplier_tol), auto, system)


def whirl_cycle(rc: RotorCycles, speed, amplitude: float, tol: float = 1e-10, max_iter: int = 60,
                stability: bool = True):
    """The limit cycle at ``speed`` past a Hopf point, by Newton.

    Newton starts from the equilibrium plus ``amplitude`` times the critical mode (the eigenpair with the largest
    growth rate).

    Parameters
    ----------
    rc : RotorCycles
        the problem.
    speed : float
        Ω (rad/s).
    amplitude : float
        of the critical mode in the start (m).
    tol : float, optional
        Newton's tolerance; default 1e-10.
    max_iter : int, optional
        most Newton iterations; default 60.
    stability : bool, optional
        with the multipliers (default True): seconds on the turbocharger, whose averaged contacts make the Lawson
        steps many.

    Returns
    -------
    CondensedCycle

    Raises
    ------
    ConvergenceError
        e.g. Newton back on the equilibrium: a larger amplitude.
    EquilibriumError
        where the equilibrium is not found.
    """
    qe, _ = equilibria.solve(rc.auto, speed, linear_guess(rc.system))
    lam, vec = equilibria.linearize(rc.auto, qe, speed)
    j = int(np.argmax(np.where(lam.imag > 0, lam.real, -np.inf)))
    lc = rc.cycles
    return lc.solve(speed, lc.guess(lam[j].imag, amplitude, q0=qe, shape=vec[: rc.system.n, j]), tol, max_iter,
                    stability)


def rotor_first_order(auto, M):
    """f(z, p) of the autonomous rotor (:func:`rotorgen.runtime.nonlinear.equilibria.autonomous`), z = (q, q̇), p = (Ω,).

    Its residual r(q, q̇, q̈, Ω) is affine in q̈ with the mass M + D(q), D nonzero on the seals' coordinates only
    (the added mass m_g(e)); q̈ = u − M⁻¹ Sᵀ (I + D_S W)⁻¹ D_S u[S], u = −M⁻¹ r(q, q̇, 0, Ω), W = S M⁻¹ Sᵀ (the
    Sherman–Morrison–Woodbury identity, M⁻¹ a constant), so no symbolic solve of the full mass.

    Parameters
    ----------
    auto : Autonomous
        the autonomous rotor.
    M : array_like of shape (n, n)
        the mass matrix.

    Returns
    -------
    casadi.Function
        ``autonomous_rotor(z, p) -> zdot``.
    """
    n = auto.n
    q, qd, qdd, Om = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n), ca.SX.sym("Omega")
    r = auto.residual(q, qd, qdd, Om)
    M = np.asarray(M, float)
    D = ca.jacobian(r, qdd) - ca.DM(M)
    S = sorted({i for i in range(n) for j in range(n) if not (D[i, j].is_constant() and float(D[i, j]) == 0.0)})
    M_inv = np.linalg.inv(M)
    r0 = ca.substitute(r, qdd, ca.DM.zeros(n))
    u = -ca.mtimes(ca.DM(M_inv), r0)
    if S:
        D_S = D[S, S]
        W = ca.DM(M_inv[np.ix_(S, S)])
        u = u - ca.mtimes(ca.DM(M_inv[:, S]), ca.solve(ca.SX.eye(len(S)) + ca.mtimes(D_S, W), ca.mtimes(D_S, u[S])))
    z, p = ca.SX.sym("z", 2 * n), ca.SX.sym("p", 1)
    out = ca.substitute(ca.vertcat(qd, u), ca.vertcat(q, qd, Om), ca.vertcat(z[:n], z[n:], p[0]))
    return ca.Function("autonomous_rotor", [z, p], [out], ["z", "p"], ["zdot"])


def rotor_limit_cycles(system, bearings: str = "averaged", n_steps: int = 200, degree: int = 4, **kw) -> LimitCycles:
    """Limit cycles of the autonomous rotor of ``system``, in the speed p = (Ω,) rad/s.

    Cost, measured on the bundled turbocharger (40 states, 100 steps): about 16 s per Newton iteration on a loaded
    2-core machine, and from the Hopf guess of :func:`from_hopf` at 1.01 Ω_H (ε = 1e-6 m) Newton did not converge
    in 40 iterations.  The condensed harmonic balance (:func:`whirl_cycle`) finds the
    seal-whirl cycle in about a second; started from it at 5,800 rpm, this shooting converges (200 steps, 160 s)
    to the same period within 4e-8.

    Parameters
    ----------
    system : System
        the rotor's system (no unbalance is used).
    bearings : str, optional
        ball bearings "averaged" (default) or "linear", as :func:`rotorgen.runtime.nonlinear.equilibria.autonomous`.
    n_steps : int, optional
        collocation steps per period; default 200.
    degree : int, optional
        collocation degree; default 4.
    **kw
        go to :func:`~rotorgen.runtime.nonlinear.equilibria.autonomous`.

    Returns
    -------
    LimitCycles
    """
    auto = equilibria.autonomous(system, bearings, **kw)
    return LimitCycles(rotor_first_order(auto, system.M), [0.0], ("speed",), n_steps=n_steps, degree=degree,
                       nonsmooth=auto.note)
