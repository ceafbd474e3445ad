"""Periodic orbits of the forced rotor by shooting, their Floquet stability, and their continuation in speed.

The rotor's residual r(q, q̇, q̈, t, p) = 0 (:mod:`rotorgen.runtime.system.system`, p = (Ω, Ω̇ = 0)) becomes the
first-order system ż = f(z, t, p), z = (q, q̇), q̈ from the Sherman–Morrison–Woodbury solve of the mass with the
seal's added mass.  It is forced over the common period of the unbalance and the ball passes, L revolutions
(:func:`common_period`), so the ForcedSystem's frequency is ω = Ω/L; :meth:`RotorForced.continue_branch` returns its
branch in Ω (rad/s).  The Hertz contact is integrated exactly as written by fixed-step collocation (the steps
checked by doubling); stable when all |μ| < 1.  The reasoning: docs/periodic_orbits.md.
"""

import math
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Optional

import casadi as ca
import numpy as np

from rotorgen.runtime.nonlinear import equilibria
from rotorgen.runtime.transient import integrate
from rotorgen.runtime.numerics.continuation import Branch, SpecialPoint, ZeroProblem
from rotorgen.runtime.errors import ModelError, ShootingError
from rotorgen.runtime.forces.base import contact_laws
from rotorgen.runtime.model.rotor import Rotor
from rotorgen.runtime.numerics.shooting import ForcedSystem, PeriodicOrbit, Shooting
from rotorgen.runtime.system.static import linear_guess
from rotorgen.runtime.system.system import System

#: Largest denominator tried for a ball-pass ratio, and the relative tolerance of the fraction.
MAX_DENOMINATOR = 100
RATIO_TOL = 1e-9
#: Default collocation steps per cycle of the fastest excitation (the ball pass, or the revolution).
STEPS_PER_CYCLE = 32
#: The one model parameter that may ride along in p: a factor on every unbalance (1 = the model's).
PARAMETERS = ("unbalance_scale",)


def _nonsmooth_note(rotor, n_steps):
    if all(f.smooth for f in rotor.forces):
        return "smooth (no ball bearings)" if not rotor.seals else "smooth for e < 1 (seals; no ball bearings)"
    return f"exact: {contact_laws(rotor.forces)} integrated as written (no smoothing) by Gauss-Legendre collocation, {n_steps} steps a period"


@dataclass(frozen=True)
class CommonPeriod:
    """The common period of the rotor's excitations, in shaft revolutions.

    Attributes
    ----------
    revolutions : L (Fraction), the period in revolutions: T = 2π L / Ω
    excitations : tuple of (name, ratio) with ratio (Fraction) the excitation's cycles per revolution
        ("unbalance" 1, "ball_pass <bearing>" N_b r_i/(r_i + R))
    note : how the ratios were made rational, in words
    """

    revolutions: Fraction
    excitations: tuple
    note: str

    def period(self, speed):
        """T (s) at the speed Ω.

        Parameters
        ----------
        speed : float
            Ω (rad/s).

        Returns
        -------
        float
        """
        return 2 * math.pi * float(self.revolutions) / speed

    def omega(self, speed):
        """ω = Ω / L (rad/s), the angular frequency of the common period."""
        return speed / float(self.revolutions)

    def speed(self, omega):
        """Ω = L ω (rad/s)."""
        return float(self.revolutions) * omega

    @property
    def cycles(self):
        """Cycles of each excitation in one period, (name, integer) pairs."""
        return tuple((name, int(ratio * self.revolutions)) for name, ratio in self.excitations)


def common_period(rotor: Rotor, max_denominator: int = MAX_DENOMINATOR, tol: float = RATIO_TOL) -> CommonPeriod:
    """The common period of the unbalance (if any) and the ball passes of the ball bearings (docs/periodic_orbits.md).

    Parameters
    ----------
    rotor : Rotor
    max_denominator : int, default MAX_DENOMINATOR
    tol : float, default RATIO_TOL
        a ball-pass ratio must be within ``tol`` (relative) of a fraction with denominator ≤ ``max_denominator``.

    Returns
    -------
    CommonPeriod

    Raises
    ------
    ModelError
        for a rotor with neither (it is autonomous: see :mod:`rotorgen.runtime.nonlinear.equilibria`) and for
        a ball-pass ratio that is not within ``tol`` (relative) of a fraction with denominator ≤ ``max_denominator``.
    """
    excitations, notes = [], []
    if rotor.unbalances:
        excitations.append(("unbalance", Fraction(1)))
    for f in rotor.forces:
        excitation = f.excitation()
        if excitation is None:
            continue
        name, nu, what = excitation
        ratio = Fraction(nu).limit_denominator(max_denominator)
        if abs(nu - float(ratio)) > tol * nu:
            raise ModelError(
                f"{f.table} at node {f.node}: {what} = {nu:.15g} is not within {tol:g} "
                f"(relative) of a fraction with denominator <= {max_denominator} (nearest {ratio}); the response is "
                "quasi-periodic and has no common period: raise max_denominator or tol, or adjust the radii")
        excitations.append((name, ratio))
        notes.append(f"{nu:.15g} -> {ratio} (error {abs(nu - float(ratio)):.1e})")
    if not excitations:
        raise ModelError("common_period: the rotor has no unbalance and no ball bearing, so nothing forces it: "
                         "its steady states are equilibria (rotorgen.runtime.nonlinear.equilibria)")
    Q = math.lcm(*(r.denominator for _, r in excitations))
    g = math.gcd(*(int(r * Q) for _, r in excitations))
    L = Fraction(Q, g)
    note = (f"common period {L} revolution(s); ball-pass ratios by Fraction.limit_denominator({max_denominator}), "
            f"relative tolerance {tol:g}: " + ("; ".join(notes) if notes else "none"))
    return CommonPeriod(L, tuple(excitations), note)


@dataclass(frozen=True)
class RotorForced:
    """The rotor as a :class:`~rotorgen.runtime.numerics.shooting.ForcedSystem` and its shooting problem.

    Attributes
    ----------
    system : the rotor's System (n coordinates)
    common : CommonPeriod
    forced : ForcedSystem ż = f(z, t, p), z = (q, q̇) (2n,), p = (ω, [unbalance_scale]), ω = Ω/L (rad/s)
    shooting : the Shooting built on it (integrator settings in ``shooting.description``)
    parameter : None or "unbalance_scale", the model parameter in p[1]
    n_steps : collocation steps per period
    """

    system: System
    common: CommonPeriod
    forced: ForcedSystem
    shooting: Shooting
    parameter: Optional[str]
    n_steps: int

    @property
    def rotor(self):
        return self.system.rotor

    def p(self, speed, value=None):
        """The ForcedSystem's p = (ω (rad/s), [value]) at the speed Ω.

        Parameters
        ----------
        speed : float
            Ω (rad/s).
        value : float, optional
            the model parameter; default the model's, 1.

        Returns
        -------
        ndarray of shape (1,) or (2,)
        """
        p = [self.common.omega(speed)]
        if self.parameter:
            p.append(1.0 if value is None else float(value))
        return np.array(p)

    #: Samples per period of :meth:`over_period` by default (:func:`rotorgen.runtime.nonlinear.measure.measure`).
    period_samples = 101

    def speed_of(self, orbit: PeriodicOrbit):
        """Ω (rad/s) of an orbit of this problem.

        Parameters
        ----------
        orbit : PeriodicOrbit

        Returns
        -------
        float
        """
        return self.common.speed(orbit.p[0])

    def over_period(self, u, speed, k, n_samples):
        """Coordinate ``k`` of the state z = (q, q̇) over one period of the orbit of shooting unknowns ``u``.

        Parameters
        ----------
        u : ndarray
            the shooting unknowns.
        speed : float
            Ω (rad/s).
        k, n_samples : int
            the coordinate of z; the number of times over one period (ends included).

        Returns
        -------
        ndarray of shape (n_samples,)
        """
        return self.shooting.orbit(u, self.p(speed), n_samples).z[:, k]

    def continue_branch(self, speed_range, start=None, z0=None, value=None, h0: float = 0.02, h_max: float = 0.05,
                        max_points: int = 200, progress=None, on_point=None) -> Branch:
        """Continue the periodic orbit in speed over ``speed_range`` = (Ω_a, Ω_b) (rad/s), from Ω_a towards Ω_b.

        Pseudo-arclength continuation of the shooting residual, Floquet multipliers at every point, folds, period
        doublings and Neimark–Sacker points detected and located.

        Parameters
        ----------
        speed_range : (Ω_a, Ω_b), rad/s, two different speeds > 0
        start : a PeriodicOrbit at Ω_a; default :func:`periodic_orbit` from ``z0`` (and the model parameter ``value``)
        h0, h_max : arclengths in unknowns scaled by the start orbit and a speed scaled by Ω_a: h ≈ the relative
            change of speed per step away from folds
        max_points : stop after this many points
        progress : ``progress(i, speed, h)`` after each point
        on_point : ``on_point(branch)`` after each point, the Branch so far (in speed, status "running")

        Returns
        -------
        Branch : ``lam`` the speed Ω (rad/s), ``parameter`` "speed", ``u`` the shooting unknowns
        """
        lo, hi = (float(s) for s in speed_range)
        if not (lo > 0 and hi > 0 and lo != hi):
            raise ModelError(f"speed_range = {speed_range!r} rad/s; allowed: two different speeds > 0")
        start = start or periodic_orbit(self, lo, z0=z0, value=value)
        su, sl = _scales(self, start), start.p[0]
        # the continuation's messages then speak of speed/speed_start, the scaled parameter it follows
        problem = _scaled(self.shooting.zero_problem("omega", start.p), su, sl, "speed/speed_start")
        u0 = self.shooting.segment_starts(start.z0, start.p) / su
        L = float(self.common.revolutions)
        report = None if progress is None else (lambda i, lam, h: progress(i, lam * sl * L, h))
        grown = None if on_point is None else (lambda br: on_point(_unscale(br, su, sl, L, "speed")))
        branch = problem.continue_branch(u0, 1.0, lam_range=(min(lo, hi) / L / sl, max(lo, hi) / L / sl), h0=h0,
                                         h_max=h_max, direction=1 if hi > lo else -1, max_points=max_points,
                                         progress=report, on_point=grown)
        return _unscale(branch, su, sl, L, "speed")


def _rhs(system: System, parameter, revolutions):
    """f(z, t, p) of the rotor (module docstring) as a named casadi.Function, Ω = L ω."""
    n, S, m = system.n, system.S.tolist(), system.m
    z, t = ca.SX.sym("z", 2 * n), ca.SX.sym("t")
    P = ca.SX.sym("p", 2 if parameter else 1)
    q, qd = z[:n], z[n:]
    sp = ca.vertcat(float(revolutions) * P[0], 0.0)  # the System's p = (Ω, Ω̇ = 0)
    r0 = system.residual(q, qd, ca.SX.zeros(n), t, sp)
    if parameter == "unbalance_scale":
        unbalance = system.external(t, sp) - ca.DM(system.F_gravity)
        r0 = r0 + (1 - P[1]) * unbalance
    M_inv = np.linalg.inv(system.M)
    u = -ca.mtimes(ca.DM(M_inv), r0)
    if m:
        y, yd, ydd = q[S], qd[S], ca.SX.sym("ydd", m)
        D = ca.jacobian(system.nonlinear(y, yd, ydd, t, sp)[0], ydd)  # the seals' m_g(e) blocks
        if D.nnz():
            W = ca.DM(M_inv[np.ix_(S, S)])
            u = u - ca.mtimes(ca.DM(M_inv[:, S]), ca.solve(ca.SX.eye(m) + ca.mtimes(D, W), ca.mtimes(D, u[S])))
    return ca.Function("rotor_first_order", [z, t, P], [ca.vertcat(qd, u)], ["z", "t", "p"], ["zdot"])


def forced_system(rotor, parameter: Optional[str] = None, n_steps: Optional[int] = None, n_segments: int = 1,
                  steps_per_cycle: int = STEPS_PER_CYCLE, max_denominator: int = MAX_DENOMINATOR,
                  tol: float = RATIO_TOL, degree: int = 4) -> RotorForced:
    """The rotor as a ForcedSystem with the common period, and its Shooting.

    Parameters
    ----------
    rotor : Rotor or System
    parameter : str, optional
        None (default) or "unbalance_scale".
    n_steps : int, optional
        collocation steps per period; default ``steps_per_cycle`` per cycle of the fastest excitation,
        e.g. 32 × 31 ball passes for the paper's bearing with unbalance.
    n_segments : int, default 1
    steps_per_cycle : int, default STEPS_PER_CYCLE
    max_denominator, tol : int, float
        of :func:`common_period`.
    degree : int, default 4
        the collocation degree.

    Returns
    -------
    RotorForced

    Raises
    ------
    ModelError
        where ``parameter`` is not allowed, "unbalance_scale" has no unbalance to scale, or ``n_steps`` is not an
        integer >= 1; and as :func:`common_period`.
    """
    system = rotor if isinstance(rotor, System) else System(rotor)
    if parameter not in (None,) + PARAMETERS:
        raise ModelError(f"parameter = {parameter!r}; allowed: None or one of {', '.join(map(repr, PARAMETERS))}")
    if parameter == "unbalance_scale" and not system.rotor.unbalances:
        raise ModelError("parameter = 'unbalance_scale': the rotor has no unbalance to scale")
    common = common_period(system.rotor, max_denominator, tol)
    if n_steps is None:
        n_steps = steps_per_cycle * max(c for _, c in common.cycles)
    if int(n_steps) != n_steps or n_steps < 1:
        raise ModelError(f"n_steps = {n_steps!r}; allowed: an integer >= 1 (collocation steps per period)")
    f = _rhs(system, parameter, common.revolutions)
    names = ("omega",) + ((parameter,) if parameter else ())
    p0 = (1.0,) + ((1.0,) if parameter else ())
    forced = ForcedSystem(f, p0, 0, 1, names, _nonsmooth_note(system.rotor, int(n_steps)))
    shooting = Shooting(forced, n_segments=n_segments, n_steps=int(n_steps), degree=degree)
    return RotorForced(system, common, forced, shooting, parameter, int(n_steps))


def _as_forced(rotor, kw):
    return rotor if isinstance(rotor, RotorForced) else forced_system(rotor, **kw)


def transient_start(rf: RotorForced, speed, periods: int = 20, steps_per_period: Optional[int] = None, value=None,
                    compile=False):
    """z = (q, q̇) after ``periods`` common periods of a Newmark transient from the static equilibrium at ``speed``.

    Sampled on a step, from the cage-averaged equilibrium (:mod:`rotorgen.runtime.nonlinear.equilibria`): the start of
    shooting, and the independent reference of the tests.

    Parameters
    ----------
    rf : RotorForced
    speed : float
        Ω (rad/s).
    periods : int, default 20
    steps_per_period : int, optional
        the step is T / ``steps_per_period``; default 16 per cycle of the fastest excitation.
    value : float, optional
        the model parameter (it scales the unbalances); default the model's.
    compile : bool, default False
        whether the transient is compiled.

    Returns
    -------
    (ndarray of shape (2n,), Transient)
        (z, Transient).

    Raises
    ------
    ShootingError
        where the transient does not complete.
    """
    return settled_transient(rf.system, rf.common, speed, periods, steps_per_period, value, compile)


def settled_transient(system: System, common: CommonPeriod, speed, periods: int = 20,
                      steps_per_period: Optional[int] = None, value=None, compile=False):
    """:func:`transient_start` for a System and its CommonPeriod (no shooting problem needed).

    Parameters
    ----------
    system : System
    common : CommonPeriod
    speed, periods, steps_per_period, value, compile
        as for :func:`transient_start` (speed in rad/s).

    Returns
    -------
    (ndarray of shape (2n,), Transient)

    Raises
    ------
    ShootingError
        where the transient does not complete.
    """
    if value is not None and float(value) != 1.0:  # the transient runs the model with its unbalances scaled
        rotor = system.rotor
        system = System(replace(rotor, unbalances=tuple(replace(u, me=u.me * float(value)) for u in rotor.unbalances)))
    T = common.period(speed)
    steps_per_period = steps_per_period or 16 * max(c for _, c in common.cycles)
    h = T / steps_per_period
    auto = equilibria.autonomous(system, "averaged", quadrature=16)  # the cage-averaged equilibrium: a start
    q0 = equilibria.solve(auto, speed, linear_guess(system))[0]
    tr = integrate.run(system, integrate.Scheme("newmark"), h=h, t_end=periods * steps_per_period * h, speed=speed,
                       q0=q0, compile=compile)
    if tr.status != "completed":
        raise ShootingError(f"transient start at {speed:.6g} rad/s: {tr.status}: {tr.message}")
    return np.concatenate([tr.q[-1], tr.qd[-1]]), tr


def periodic_orbit(rotor, speed, z0=None, value=None, transient_periods: int = 20, tol: float = 1e-10,
                   max_iter: int = 30, n_samples: int = 201, **kw) -> PeriodicOrbit:
    """The periodic orbit of the forced rotor at ``speed`` Ω over the common period, by shooting.

    By harmonic balance: :func:`rotorgen.runtime.nonlinear.rotor_hb.hb_orbit`.

    Parameters
    ----------
    rotor : Rotor, System or RotorForced
    speed : float
        Ω (rad/s), positive.
    z0 : ndarray of shape (2n,), optional
        the start; by default the end of a transient of ``transient_periods`` periods (:func:`transient_start`).
    value : float, optional
        the model parameter, if the problem has one.
    transient_periods : int, default 20
    tol, max_iter, n_samples : float, int, int
        Newton's tolerance and most iterations (default 1e-10, 30); samples of the orbit (default 201).
    **kw
        go to :func:`forced_system` for a Rotor or System.

    Returns
    -------
    PeriodicOrbit
        its p is (ω, ...), ω = Ω/L; its ``nonsmooth`` says what was done with the Hertz term.

    Raises
    ------
    ModelError
        where ``speed`` is not positive.
    """
    if not speed > 0:
        raise ModelError(f"speed = {speed!r} rad/s; allowed: > 0")
    rf = _as_forced(rotor, kw)
    if z0 is None:
        z0, _ = transient_start(rf, speed, transient_periods, value=value)
    return rf.shooting.solve(z0, rf.p(speed, value), tol=tol, max_iter=max_iter, n_samples=n_samples)


# -- continuation in speed ------------------------------------------------------------------------------------------


def _scales(rf, orbit):
    """Scale of each unknown for the continuation's arclength: the start orbit's largest |q| for the
    coordinates and Ω times it for the velocities (so that a step h is about a relative change of the orbit,
    measured against its largest displacement, or of the speed)."""
    n = rf.system.n
    q = max(np.max(np.abs(orbit.z[:, :n])), 1e-300)
    s = np.concatenate([np.full(n, q), np.full(n, q * rf.speed_of(orbit))])
    return np.tile(s, rf.shooting.n_segments)


def _scaled(problem: ZeroProblem, su, sl, name):
    """G_s(u_s, λ_s) = D⁻¹ G(D u_s, sl λ_s): the same branch in scaled unknowns; D⁻¹ G_u D keeps the spectrum of
    the monodromy (a similarity), so stability and the PD/NS tests are unchanged."""
    def evaluate(us, ls):
        r, ru, rl = problem.evaluate(us * su, ls * sl)
        return r / su, ru * su[None, :] / su[:, None], rl * sl / su

    def monodromy(us, ls, Gu):
        return problem.monodromy(us * su, ls * sl, Gu)

    def residual(us, ls):  # the residual alone, for the continuation's Broyden corrector
        return np.asarray(problem.residual(us * su, ls * sl)).ravel() / su

    return ZeroProblem(evaluate=evaluate, n=problem.n, kind=problem.kind, monodromy=monodromy, parameter=name,
                       nonsmooth=problem.nonsmooth, residual=residual if problem.residual is not None else None)


def _unscale(branch: Branch, su, sl, to_speed, parameter):
    """The branch in physical unknowns, λ = Ω (rad/s) or the model parameter."""
    scale = np.append(su, sl * to_speed)

    def tangent(t):
        t = np.asarray(t) * scale
        return t / np.linalg.norm(t)

    special = [SpecialPoint(s.kind, s.u * su, s.lam * sl * to_speed, s.after, s.test_value, s.spectrum,
                            None if s.vector is None else s.vector * su / np.linalg.norm(s.vector * su),
                            None if s.tangent is None else tangent(s.tangent)) for s in branch.special]
    return replace(branch, u=branch.u * su, lam=branch.lam * sl * to_speed,
                   tangent=np.array([tangent(t) for t in branch.tangent]), special=special, parameter=parameter)


def orbit_at(rf: RotorForced, branch: Branch, i: int, value=None, n_samples: int = 201) -> PeriodicOrbit:
    """The PeriodicOrbit at point ``i`` of a speed branch.

    Parameters
    ----------
    rf : RotorForced
    branch : Branch
    i : int or SpecialPoint
        an index, or a SpecialPoint.
    value : float, optional
        the model parameter.
    n_samples : int, default 201

    Returns
    -------
    PeriodicOrbit
    """
    if isinstance(i, SpecialPoint):
        u, speed = i.u, i.lam
    else:
        u, speed = branch.u[i], branch.lam[i]
    return rf.shooting.orbit(u, rf.p(speed, value), n_samples)


