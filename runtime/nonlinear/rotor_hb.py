"""Harmonic balance of the forced rotor, its Hill stability, speed continuation, and folds confirmed by shooting.

The rotor's residual r(q, q̇, q̈, t, p) = M q̈ + (C + Ω G) q̇ + K q + Sᵀ f_nl(S q, S q̇, S q̈, t, Ω) − F(t, Ω)
(:mod:`rotorgen.runtime.system.system`, p = (Ω, Ω̇ = 0)) is periodic with the common period of
:func:`rotorgen.runtime.nonlinear.rotor_periodic.common_period`: L revolutions, base frequency ω = Ω/L.  It is handed to
:class:`rotorgen.runtime.numerics.harmonic_balance.HarmonicBalance` unchanged: M, D = C, D_ω = L G (so D + ω D_ω = C + Ω G),
K, the seal and ball-bearing forces f_nl on the nonlinear coordinates S (the seal's inertia −m_g(e) ÿ through the
q̈ input), and the external force F (gravity in harmonic 0, unbalance in harmonic L, ball passing in harmonic
νL).  Fourier coefficients of every coordinate are unknowns (n(2H + 1) of them); the forces are evaluated by AFT
at ``n_time`` samples of the period, and R and its Jacobian come from CasADi's AD through the whole chain.

Non-smooth terms.  The Hertz contact C_b max(δ, 0)^{3/2} is evaluated as written, without smoothing, at the
AFT samples; the truncation to H harmonics and the finite sampling of a contact that opens and closes are the
approximations, so a result is only as good as the check of ``n_time`` by doubling and of H against shooting.
Truncation is known to produce false folds near contact (Krack & Gross 2019, ch. 4): every fold that the
harmonic-balance continuation reports is therefore re-examined by shooting (:func:`confirm_folds`), which
integrates the same equations in time with no truncation, and the branch carries the verdicts.

Stability: Hill's method on the harmonic-balance Jacobian (:meth:`HarmonicBalance.hill_stability`), with
Liouville's diagnostic; the shooting orbit's Floquet multipliers are the independent check (the tests).

``condensed=True`` reduces the unknowns to the m nonlinear coordinates (the bearings' and seal's nodes) by the
linear part's receptances (:mod:`rotorgen.runtime.numerics.hb_condensed`): m(2H + 1) unknowns instead of n(2H + 1), the
same solutions.  The shaft on ball bearings alone is free (K has rigid-body modes), so the mean diagonal of K at
the nonlinear coordinates is moved from the forces into the linear part (``stiffness_shift``, an identity).
Stability is then the monodromy of the variational equation along the orbit (Lawson's RK4, the steps set by the
contact stiffness), not Hill's method.
"""

from dataclasses import dataclass, field, replace
from typing import Optional

import casadi as ca
import numpy as np

from rotorgen.runtime.numerics.continuation import Branch, continue_branch
from rotorgen.runtime.errors import ModelError, ShootingConvergenceError, ShootingError
from rotorgen.runtime.numerics.harmonic_balance import HarmonicBalance, HBSolution, HillResult
from rotorgen.runtime.numerics.hb_condensed import CondensedHarmonicBalance, FloquetResult
from rotorgen.runtime.interrupts import interruption, reason
from rotorgen.runtime.nonlinear.rotor_periodic import BranchMeasure, CommonPeriod, RotorForced, common_period, continue_speed, settled_transient
from rotorgen.runtime.numerics.shooting import PeriodicOrbit
from rotorgen.runtime.system.system import System

#: AFT samples per cycle of the fastest excitation (the Hertz contact opens and closes within a ball pass).
SAMPLES_PER_CYCLE = 16


@dataclass(frozen=True)
class RotorHB:
    """The rotor's harmonic-balance problem.

    Attributes
    ----------
    system : the rotor's System;  common : its CommonPeriod (ω = Ω/L)
    hb : the HarmonicBalance (unknowns harmonic-major, n(2H+1)) or the CondensedHarmonicBalance (m(2H+1))
    """

    system: System
    common: CommonPeriod
    hb: object

    @property
    def condensed(self):
        return isinstance(self.hb, CondensedHarmonicBalance)

    @property
    def rotor(self):
        return self.system.rotor

    @property
    def H(self):
        return self.hb.H

    def omega(self, speed):
        """Base frequency ω = Ω/L (rad/s) at speed Ω (rad/s)."""
        return self.common.omega(speed)

    def speed_of(self, solution: HBSolution):
        """Speed Ω (rad/s) of a solution."""
        return self.common.speed(solution.omega)

    def dof(self, node, name="v"):
        return self.rotor.dof(node, name)


def _nonsmooth_note(rotor, n_time):
    if all(f.smooth for f in rotor.forces):
        return "smooth (no ball bearings)"
    return (f"Hertz contact max(δ, 0)^1.5 evaluated as written (no smoothing) at {n_time} AFT samples per period; "
            "truncation can make false folds near contact: folds are confirmed by shooting")


def harmonic_balance(rotor, H: int, n_time: Optional[int] = None, samples_per_cycle: int = SAMPLES_PER_CYCLE,
                     condensed: bool = False, stiffness_shift=None, floquet_steps: Optional[int] = None) -> RotorHB:
    """The rotor (a Rotor, System or RotorForced) as a harmonic-balance problem of ``H`` harmonics of ω = Ω/L.

    ``n_time`` AFT samples per period; default the larger of 4H + 1 (exact for a cubic) and ``samples_per_cycle``
    per cycle of the fastest excitation, rounded up to a power of two.  ``condensed``: unknowns on the nonlinear
    coordinates only (module docstring), with ``stiffness_shift`` (N/m; default the mean diagonal of K there) and
    ``floquet_steps`` (default from the contact stiffness) of :class:`CondensedHarmonicBalance`.
    """
    if isinstance(rotor, RotorForced):
        rotor = rotor.system
    system = rotor if isinstance(rotor, System) else System(rotor)
    common = common_period(system.rotor)
    if int(H) != H or H < 1:
        raise ModelError(f"H = {H!r}; allowed: an integer >= 1 (harmonics of the base frequency Ω/L)")
    fastest = max(c for _, c in common.cycles)
    if fastest > H:
        raise ModelError(f"H = {H}: the fastest excitation is harmonic {fastest} of the common period "
                         f"({common.note}); allowed: H >= {fastest}")
    if n_time is None:
        n_time = 1 << int(np.ceil(np.log2(max(4 * H + 1, samples_per_cycle * fastest))))
    L = float(common.revolutions)
    t, w = ca.SX.sym("t"), ca.SX.sym("omega")
    sp = ca.vertcat(L * w, 0.0)
    m = system.m
    f_nl = None
    if m:
        y, yd, ydd = ca.SX.sym("q", m), ca.SX.sym("qd", m), ca.SX.sym("qdd", m)
        f_nl = ca.Function("rotor_nonlinear", [y, yd, ydd, t, w], [system.nonlinear(y, yd, ydd, t, sp)[0]],
                           ["q", "qd", "qdd", "t", "omega"], ["f"])
    f_ex = ca.Function("rotor_external", [t, w], [system.external(t, sp)], ["t", "omega"], ["F"])
    note = _nonsmooth_note(system.rotor, n_time)
    if condensed:
        if not m:
            raise ModelError("condensed = True: the rotor has no nonlinear element (no ball bearing or seal) to "
                             "condense onto; allowed: condensed = False")
        shift = float(np.mean(np.diag(system.K)[system.S])) if stiffness_shift is None else stiffness_shift
        hb = CondensedHarmonicBalance(system.M, system.C, system.K, H, f_nl=f_nl, f_ex=f_ex, nl_dofs=system.S,
                                      D_omega=L * system.G, n_time=n_time, nonsmooth=note, stiffness_shift=shift,
                                      floquet_steps=floquet_steps)
    else:
        hb = HarmonicBalance(system.M, system.C, system.K, H, f_nl=f_nl, f_ex=f_ex, nl_dofs=system.S if m else None,
                             D_omega=L * system.G, n_time=n_time, nonsmooth=note, jacobian="structured")
    return RotorHB(system, common, hb)


# -- between time and frequency domain ------------------------------------------------------------------------------


def coefficients_of_samples(q, H):
    """Fourier coefficients (2H+1, n), rows (a₀, a₁, b₁, …), of ``q`` (N_t, n) sampled at t_m = mT/N_t, m < N_t."""
    q = np.asarray(q, float)
    N_t = q.shape[0]
    if N_t < 2 * H + 1:
        raise ModelError(f"{N_t} samples per period cannot give H = {H} harmonics; allowed: at least 2H + 1 = {2 * H + 1}")
    c = np.fft.rfft(q, axis=0) / N_t
    C = np.zeros((2 * H + 1, q.shape[1]))
    C[0] = c[0].real
    k = min(H, c.shape[0] - 1)
    C[1 : 2 * k : 2] = 2 * c[1 : k + 1].real
    C[2 : 2 * k + 1 : 2] = -2 * c[1 : k + 1].imag
    return C


def guess_from_orbit(rhb: RotorHB, orbit: PeriodicOrbit, n_samples: int = 512):
    """The harmonic-balance unknowns Q (n(2H+1),) of a shooting orbit, by the DFT of the orbit resampled in time."""
    n = rhb.system.n
    t = np.arange(n_samples) * orbit.period / n_samples
    q = np.column_stack([np.interp(t, orbit.t, orbit.z[:, i]) for i in range(n)])
    return coefficients_of_samples(q, rhb.H).ravel()


def guess_from_transient(rhb: RotorHB, speed, periods: int = 20):
    """Q from the last common period of a transient from the cage-averaged equilibrium (the default start)."""
    per = max(16 * max(c for _, c in rhb.common.cycles), 4 * rhb.H + 4)
    _, tr = settled_transient(rhb.system, rhb.common, speed, periods, steps_per_period=per)
    return coefficients_of_samples(tr.q[-per - 1 : -1], rhb.H).ravel()


# -- solutions ------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HBOrbit:
    """A harmonic-balance periodic orbit of the rotor with its stability.

    ``solution`` the HBSolution (base frequency ω = Ω/L), ``speed`` Ω (rad/s), ``hill`` the HillResult (or None),
    ``floquet`` the FloquetResult of the condensed form's monodromy (or None), ``stable`` from whichever multipliers
    were computed, ``nonsmooth`` what was done with the contact.
    """

    solution: HBSolution
    speed: float
    hill: Optional[HillResult]
    stable: Optional[bool]
    nonsmooth: str
    floquet: Optional[FloquetResult] = None

    def q(self, t, derivative=0):
        return self.solution.q(t, derivative)


def hb_orbit(rhb: RotorHB, speed, start=None, stability: bool = True, tol: float = 1e-10, max_iter: int = 40) -> HBOrbit:
    """The harmonic-balance orbit at ``speed`` Ω (rad/s) from ``start`` (a PeriodicOrbit, an HBSolution, a Q vector,
    or None: the last period of a transient), by Newton; with Hill's stability when ``stability``."""
    if not speed > 0:
        raise ModelError(f"speed = {speed!r} rad/s; allowed: > 0")
    if start is None:
        Q0 = guess_from_transient(rhb, speed)
    elif isinstance(start, PeriodicOrbit):
        Q0 = guess_from_orbit(rhb, start)
    else:
        Q0 = start
    sol = rhb.hb.solve(rhb.omega(speed), Q0, tol=tol, max_iter=max_iter)
    if not stability:
        return HBOrbit(sol, float(speed), None, None, rhb.hb.nonsmooth)
    if rhb.condensed:
        floquet = rhb.hb.floquet(sol)
        return HBOrbit(sol, float(speed), None, floquet.stable, rhb.hb.nonsmooth, floquet)
    hill = rhb.hb.hill_stability(sol)
    return HBOrbit(sol, float(speed), hill, hill.stable, rhb.hb.nonsmooth)


# -- continuation in speed and fold confirmation ---------------------------------------------------------------------


@dataclass(frozen=True)
class FoldCheck:
    """The verdict of shooting on one harmonic-balance fold.

    ``hb_speed`` where harmonic balance put the fold (rad/s); ``shooting_speed`` where shooting's continuation over
    the window found one (None: none found); ``confirmed`` when one was found within ``tolerance`` (relative) of
    ``hb_speed``; ``message`` in words.
    """

    hb_speed: float
    shooting_speed: Optional[float]
    confirmed: bool
    tolerance: float
    message: str


@dataclass
class RotorHBBranch:
    """A harmonic-balance branch of the rotor continued in speed.

    ``speed`` (p,) Ω (rad/s); ``solutions`` the HBSolutions; ``stable`` (p,) from Hill; ``max_multiplier`` (p,)
    largest |μ| (both None when continued without stability); ``folds`` the fold HBSolutions; ``fold_checks`` a FoldCheck per fold (empty if not confirmed);
    ``special`` the other special points; ``status``, ``message``; ``nonsmooth`` the note.  An interruption
    (Ctrl-C or SIGTERM: ``interrupted``, ``interrupted_by``) keeps the points finished before it; its folds are then
    not confirmed (``fold_checks`` empty), and ``message`` says where it stopped.
    """

    speed: np.ndarray
    solutions: list
    stable: np.ndarray
    max_multiplier: np.ndarray
    folds: list
    fold_checks: list = field(default_factory=list)
    special: list = field(default_factory=list)
    status: str = "completed"
    message: str = ""
    nonsmooth: str = ""
    branch: Optional[Branch] = None
    interrupted_by: str = ""

    def amplitude(self, rhb: RotorHB, node, dof="v", n_samples: int = 256):
        """Peak-to-peak of coordinate ``dof`` of ``node`` along the branch (m), from the series."""
        k = rhb.dof(node, dof)
        out = []
        for s in self.solutions:
            x = s.q(np.linspace(0, s.period, n_samples, endpoint=False))[k]
            out.append(float(np.ptp(x)))
        return np.array(out)

    @property
    def interrupted(self):
        """Whether Ctrl-C or SIGTERM stopped the continuation or the shooting that confirms its folds."""
        return self.status == "interrupted"


def continue_speed_hb(rhb: RotorHB, speed_range, start=None, h0: float = 0.02, h_max: float = 0.05, max_points: int = 200,
                      confirm: Optional[RotorForced] = None, window: float = 0.01, stability: bool = True,
                      progress=None) -> RotorHBBranch:
    """Continue the harmonic-balance orbit in speed over ``speed_range`` (rad/s), stability at every point (Hill's,
    or the condensed form's monodromy).

    Unknowns and ω are scaled (the start's largest coefficient, ω at the start), so ``h0``/``h_max`` are about
    relative changes.  ``stability`` False skips Hill's method (folds are still found, from the tangent; period
    doubling and Neimark–Sacker points need it).  ``confirm`` a RotorForced (shooting problem of the same rotor): every fold is re-examined
    by :func:`confirm_folds`, ``window`` (relative speed) beyond it.  ``start`` as in :func:`hb_orbit`.
    ``progress(i, speed, h)`` after each point.  Ctrl-C or SIGTERM returns the points finished, status
    "interrupted", its folds unconfirmed (:class:`RotorHBBranch`).
    """
    lo, hi = (float(s) for s in speed_range)
    if not (lo > 0 and hi > 0 and lo != hi):
        raise ModelError(f"speed_range = {speed_range!r} rad/s; allowed: two different speeds > 0")
    first = hb_orbit(rhb, lo, start, stability=False).solution
    u0 = rhb.hb.unknowns(first)
    su = max(float(np.max(np.abs(u0))), 1e-300)
    sl = first.omega
    base = rhb.hb.zero_problem(stability=stability)

    def evaluate(us, ls):
        r, ru, rl = base.evaluate(us * su, ls * sl)
        return r, ru * su, rl * sl

    def monodromy(us, ls, Gu):
        return base.monodromy(us * su, ls * sl, Gu)

    problem = type(base)(evaluate, base.n, base.kind, monodromy if stability else None, "speed/speed_start", base.nonsmooth)
    L = float(rhb.common.revolutions)
    report = None if progress is None else (lambda i, lam, h: progress(i, lam * sl * L, h))
    br = continue_branch(problem, u0 / su, 1.0, lam_range=(min(lo, hi) / L / sl, max(lo, hi) / L / sl), h0=h0,
                         h_max=h_max, direction=1 if hi > lo else -1, max_points=max_points, progress=report)
    sols = [rhb.hb.solution(u * su, lam * sl) for u, lam in zip(br.u, br.lam)]
    folds = [rhb.hb.solution(f.u * su, f.lam * sl) for f in br.points_of("fold")]
    scale = np.append(np.full(br.u.shape[1], su), sl * L)
    physical = replace(br, u=br.u * su, lam=br.lam * sl * L, parameter="speed",
                       tangent=np.array([t * scale / np.linalg.norm(t * scale) for t in br.tangent]),
                       special=[replace(x, u=x.u * su, lam=x.lam * sl * L, tangent=None) for x in br.special])
    spectrum = np.asarray(br.spectrum)
    branch = RotorHBBranch(speed=np.asarray(br.lam) * sl * L, solutions=sols,
                           stable=np.asarray(br.stable) if stability else None,
                           max_multiplier=np.abs(spectrum[:, 0]) if spectrum.size else None, folds=folds,
                           special=[replace(s, u=s.u * su, lam=s.lam * sl * L) for s in br.special if s.kind != "fold"],
                           status=br.status, message=br.message, branch=physical,
                           nonsmooth=rhb.hb.nonsmooth, interrupted_by=br.interrupted_by)
    unconfirmed = f"{len(folds)} fold(s) not confirmed by shooting"
    if confirm is not None and folds and br.interrupted:
        branch.message = f"{br.message}; {unconfirmed}"
    elif confirm is not None and folds:
        try:
            branch.fold_checks = confirm_folds(rhb, confirm, branch, [p.after for p in br.points_of("fold")], window)
        except KeyboardInterrupt as exc:
            branch.status, branch.interrupted_by = "interrupted", reason(exc)
            branch.message = f"{br.message}; interrupted ({reason(exc)}) while shooting confirmed the folds: {unconfirmed}"
    return branch


def _orbit_start(solution: HBSolution):
    """z₀ = (q(0), q̇(0)) of a harmonic-balance solution, the start of shooting."""
    return np.concatenate([solution.q(0.0)[:, 0], solution.q(0.0, 1)[:, 0]])


def confirm_folds(rhb: RotorHB, rf: RotorForced, branch: "RotorHBBranch", fold_after, window: float = 0.01,
                  tolerance: float = 0.01, max_points: int = 200) -> list:
    """Re-examine the harmonic-balance folds of ``branch`` by shooting; one FoldCheck per fold.

    ``fold_after[i]`` is the index of the branch point before fold i.  Folds closer together than ``window``
    (relative speed) are examined by one shooting continuation.  Shooting starts from the harmonic-balance point
    at least ``window``/2 before the first fold of a group (at a fold the fixed-speed problem is singular) and is
    continued in speed through the group to ``window`` beyond its last fold; each harmonic-balance fold is
    confirmed when shooting found a fold within ``tolerance`` (relative) of it.  Ctrl-C or SIGTERM during the
    shooting raises KeyboardInterrupt (:class:`rotorgen.runtime.interrupts.Terminated`): a window not crossed has
    no verdict.
    """
    folds = sorted(zip(fold_after, branch.folds), key=lambda x: x[0])
    groups = []
    for after, f in folds:
        s = rhb.speed_of(f)
        if groups and abs(s - rhb.speed_of(groups[-1][-1][1])) <= window * s:
            groups[-1].append((after, f))
        else:
            groups.append([(after, f)])
    checks = []
    for group in groups:
        first_after = group[0][0]
        s_f = rhb.speed_of(group[0][1])
        i = first_after
        while i > 0 and abs(branch.speed[i] - s_f) < 0.5 * window * s_f:
            i -= 1
        s_b = float(branch.speed[i])
        group_speeds = [rhb.speed_of(f) for _, f in group]
        up = s_f >= s_b
        far = max(group_speeds) * (1 + window) if up else min(group_speeds) * (1 - window)
        try:
            start = rf.shooting.solve(_orbit_start(branch.solutions[i]), rf.p(s_b))
            br = continue_speed(rf, (s_b, far), start=start, max_points=max_points)
        except (ShootingError, ShootingConvergenceError, RuntimeError) as e:
            checks += [FoldCheck(s, None, False, tolerance, f"shooting from {s_b:.6g} rad/s failed: {e}") for s in group_speeds]
            continue
        if br.interrupted:  # no verdict on a window shooting did not cross: the interruption goes on to the caller
            raise interruption(br.interrupted_by)
        found = [p.lam for p in br.points_of("fold")]
        for s in group_speeds:
            if not found:
                checks.append(FoldCheck(s, None, False, tolerance,
                                        f"no fold found by shooting between {s_b:.6g} and {far:.6g} rad/s "
                                        f"({br.status}: {br.message}): likely a truncation artefact of harmonic balance"))
                continue
            best = min(found, key=lambda x: abs(x - s))
            ok = abs(best - s) <= tolerance * s
            words = "confirmed" if ok else "not confirmed"
            checks.append(FoldCheck(s, float(best), bool(ok), tolerance,
                                    f"{words}: harmonic balance {s:.6g} rad/s, shooting {best:.6g} rad/s "
                                    f"({abs(best - s) / s:.2e} relative, allowed {tolerance:.0e})"))
    return checks


# -- measures ----------------------------------------------------------------------------------------------------------


def measure(rhb: RotorHB, branch: RotorHBBranch, node: int, dof: str = "v", n_samples: int = 256) -> BranchMeasure:
    """Peak-to-peak of ``dof`` of ``node`` along the branch and at its special points (folds included), from the
    Fourier series, as a BranchMeasure (the one of :func:`rotorgen.runtime.nonlinear.rotor_periodic.measure`)."""
    k = _dof_of(rhb.rotor, node, dof)
    values = np.array([_ptp(s, k, n_samples) for s in branch.solutions])
    special = np.array([_ptp(rhb.hb.solution(x.u, rhb.omega(x.lam)), k, n_samples) for x in branch.branch.special])
    return BranchMeasure(values, special, f"peak-to-peak {dof}, node {node}", node, dof, "peak_to_peak")


def _dof_of(rotor, node, dof):
    if not 0 <= node < rotor.n_nodes:
        raise ModelError(f"node = {node!r}; allowed: 0 .. {rotor.n_nodes - 1}")
    return rotor.dof(node, dof)


def _ptp(solution: HBSolution, k: int, n_samples: int) -> float:
    """Peak-to-peak of coordinate ``k`` of a harmonic-balance solution over its period."""
    return float(np.ptp(solution.q(np.linspace(0, solution.period, n_samples, endpoint=False))[k]))


# -- the autonomous rotor's limit cycles (seal whirl) ----------------------------------------------------------------


@dataclass(frozen=True)
class RotorCycles:
    """The autonomous rotor as condensed limit cycles in the speed: ``cycles`` (CondensedLimitCycles, parameter Ω in
    rad/s), ``auto`` (its :class:`rotorgen.runtime.nonlinear.equilibria.Autonomous`: equilibria, linearisation, Hopf points),
    ``system`` and the nonlinear coordinates ``S``."""

    cycles: object
    auto: object
    system: System

    @property
    def S(self):
        return np.asarray(self.system.S)


def autonomous_hb(rotor, H: int, bearings: str = "averaged", stiffness_shift=None, n_time: Optional[int] = None,
                  **autonomous_options) -> RotorCycles:
    """The rotor without unbalance (:func:`rotorgen.runtime.nonlinear.equilibria.autonomous`: gravity, seals, ball bearings
    ``"averaged"`` over a ball pass or ``"linear"``) as a condensed harmonic balance of its limit cycles, ω unknown:
    the seal-whirl cycles born at a Hopf point of the equilibrium.  M, C, K, D_ω = G (the speed Ω the parameter),
    gravity as the constant force, and f_nl the rest of the autonomous residual on the nonlinear coordinates S
    (the seals' forces with their inertia, the averaged Hertz contacts); ``stiffness_shift`` as in
    :func:`harmonic_balance` (default the mean diagonal of K at S)."""
    from rotorgen.runtime.nonlinear import equilibria
    from rotorgen.runtime.numerics.hb_condensed import CondensedLimitCycles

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
    return RotorCycles(CondensedLimitCycles(hb), auto, system)


def whirl_cycle(rc: RotorCycles, speed, amplitude: float, tol: float = 1e-10, max_iter: int = 60,
                stability: bool = True):
    """The limit cycle at ``speed`` (rad/s) past a Hopf point, by Newton from the equilibrium plus ``amplitude`` (m)
    times the critical mode (the eigenpair with the largest growth rate); a CondensedCycle (with its multipliers if
    ``stability``: seconds on the turbocharger, whose averaged contacts make the Lawson steps many).  Raises
    ConvergenceError (e.g. Newton back on the equilibrium: a larger amplitude) or EquilibriumError."""
    from rotorgen.runtime.nonlinear import equilibria

    qe, _ = equilibria.solve(rc.auto, speed, equilibria.linear_guess(rc.system))
    lam, vec = equilibria.linearize(rc.auto, qe, speed)
    j = int(np.argmax(np.where(lam.imag > 0, lam.real, -np.inf)))
    lc = rc.cycles
    return lc.solve(speed, lc.guess(lam[j].imag, amplitude, q0=qe, shape=vec[: rc.system.n, j]), tol, max_iter,
                    stability)


def measure_cycles(rc: RotorCycles, branch: Branch, node: int, dof: str = "v", n_samples: int = 256) -> BranchMeasure:
    """Peak-to-peak of ``dof`` of ``node`` along a branch of :meth:`CondensedLimitCycles.continuation` (rows
    u = (Y, ω), parameter the speed) and at its special points, as a BranchMeasure."""
    k, hb = _dof_of(rc.system.rotor, node, dof), rc.cycles.hb

    def ptp(u, speed):
        return _ptp(hb.solution(u[:-1], u[-1], speed=speed), k, n_samples)

    return BranchMeasure(np.array([ptp(u, p) for u, p in zip(branch.u, branch.lam)]),
                         np.array([ptp(x.u, x.lam) for x in branch.special]), f"peak-to-peak {dof}, node {node}",
                         node, dof, "peak_to_peak")

