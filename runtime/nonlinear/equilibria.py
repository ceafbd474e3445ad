"""Equilibria of the autonomous rotor against speed, their linear stability, and the Hopf points of seal whirl.

The autonomous rotor is the rotor without unbalance at constant speed; each force kind gives its autonomous form
(:meth:`~rotorgen.runtime.forces.base.Force.averaged_force`: the ball bearings averaged over a ball pass, or at
their linear stiffness).  Equilibria by Newton with AD Jacobians, continued in speed; stability from the
eigenvalues of the linearisation (all by AD); Hopf points located by Brent's method on the critical real part.
The equations, the bearing models and the whirl test are in docs/equilibria.md.
"""

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np
import scipy.linalg
import scipy.optimize

from rotorgen.runtime.errors import EquilibriumError, ModelError
from rotorgen.runtime.forces import registry
from rotorgen.runtime.linear.whirl import orbits, whirl_direction
from rotorgen.runtime.model.rotor import DOFS_PER_NODE

BEARING_MODELS = ("averaged", "linear")
#: Points of the Gauss–Jacobi rule on the loaded arc of the averaged ball bearing (its force over a ball pass is
#: an integral over the circle, exactly: forces/ball_bearing.py's averaged_hertz_force): 16 points are within
#: 3e-14 relative of the integral at any displacement (the 128-point periodic trapezoidal rule over a ball pass
#: that it replaces converged slowly, the Hopf speed of the bundled turbocharger 0.15 rpm off at 128 points).
DEFAULT_QUADRATURE = 16
#: |Re λ| below NOISE · |λ| is round-off of an undamped mode: "marginal", not a sign.
NOISE = 1e-9


@dataclass(frozen=True)
class NodeForce:
    """A force on (v, w) of one node, added to the autonomous rotor (e.g. a seal with given coefficients).

    ``node``; ``force(x, xd, xdd, Omega)`` returns the force on (v, w) (N) as a CasADi expression of
    x = (v, w) (m), ẋ (m/s), ẍ (m/s²) and the speed Ω (rad/s), each an SX; ``name`` for messages.
    """

    node: int
    force: Callable
    name: str = ""


@dataclass(frozen=True)
class Autonomous:
    """The autonomous rotor's equations (docs/equilibria.md), built once.

    Attributes
    ----------
    rotor : the model; n : number of coordinates
    residual : casadi.Function ``residual(q, qd, qdd, Omega) -> r`` (N)
    linearization : casadi.Function ``linearization(q, Omega) -> (K, C, M)``: ∂r/∂q, ∂r/∂q̇, ∂r/∂q̈ at
        q̇ = q̈ = 0, each (n, n), by AD
    bearings : "averaged" or "linear"; quadrature : Q of the averaged bearings (0 for "linear")
    seal_nodes : nodes of the seals (their eccentricity must stay below 1)
    note : what was done with the ball bearings, in words (carried into every result)
    """

    rotor: object
    n: int
    residual: ca.Function
    linearization: ca.Function
    bearings: str
    quadrature: int
    seal_nodes: tuple
    note: str
    force_scale: float


def autonomous(system, bearings="averaged", quadrature=DEFAULT_QUADRATURE, extra_forces=()) -> Autonomous:
    """The autonomous rotor of ``system``: no unbalance, Ω̇ = 0, the ball bearings averaged or linear.

    Parameters
    ----------
    system : System
        the rotor's :class:`~rotorgen.runtime.system.system.System`.
    bearings : str, optional
        ball bearings ``"averaged"`` over a ball-pass period (default) or ``"linear"``.
    quadrature : int, optional
        points of the Gauss–Jacobi rule on the loaded arc of the averaged ball bearings
        (:func:`~rotorgen.runtime.forces.ball_bearing.averaged_hertz_force`); default ``DEFAULT_QUADRATURE``.
    extra_forces : tuple of NodeForce, optional
        forces added at nodes; default none.

    Returns
    -------
    Autonomous
        its residual and linearisation as casadi.Functions.

    Raises
    ------
    ModelError
        where ``bearings`` is not one of the models, or ``quadrature`` is not an integer >= 1.
    """
    if bearings not in BEARING_MODELS:
        raise ModelError(f"bearings = {bearings!r}; allowed: one of {', '.join(map(repr, BEARING_MODELS))}")
    if bearings == "averaged" and not (isinstance(quadrature, int) and quadrature >= 1):
        raise ModelError(f"quadrature = {quadrature!r}; allowed: an integer >= 1 (points of the Gauss–Jacobi rule on "
                         "the ball bearings' loaded arc)")
    n = system.n
    q, qd, qdd, Omega = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n), ca.SX.sym("Omega")
    r = (ca.mtimes(ca.DM(system.M), qdd) + ca.mtimes(ca.DM(system.C) + Omega * ca.DM(system.G), qd)
         + ca.mtimes(ca.DM(system.K), q) - ca.DM(system.F_gravity))
    for e in system.elements:
        i = list(e.dofs)
        x = [z[i[:2]] - z[i[2:]] if len(i) == 4 else z[i] for z in (q, qd, qdd)]  # relative to the support, if on one
        F = e.model.averaged_force(e.function, *x, Omega, bearings, quadrature)
        r[i] = r[i] - (F if len(i) == 2 else ca.vertcat(F, -F))  # and its reaction on the support
    for f in extra_forces:
        i = [DOFS_PER_NODE * f.node, DOFS_PER_NODE * f.node + 1]
        r[i] = r[i] - f.force(q[i], qd[i], qdd[i], Omega)
    residual = ca.Function("autonomous_residual", [q, qd, qdd, Omega], [r], ["q", "qd", "qdd", "Omega"], ["r"])
    zero = ca.DM.zeros(n)
    rz = residual(q, zero, zero, Omega)
    jac = [ca.substitute(ca.jacobian(r, v), ca.vertcat(qd, qdd), ca.vertcat(zero, zero)) for v in (q, qd, qdd)]
    linearization = ca.Function("autonomous_linearization", [q, Omega], [ca.jacobian(rz, q), jac[1], jac[2]],
                                ["q", "Omega"], ["dr_dq", "dr_dqd", "dr_dqdd"])
    forces = [e.model for e in system.elements]
    notes = (kind.averaged_note([f for f in forces if type(f) is kind], bearings, quadrature) for kind in registry.registered())
    note = "; ".join(text for text in notes if text)
    if extra_forces:
        note += "; extra forces at nodes " + ", ".join(f"{f.node}" + (f" ({f.name})" if f.name else "") for f in extra_forces)
    scale = max(1.0, float(np.abs(system.F_gravity).max()))
    return Autonomous(system.rotor, n, residual, linearization, bearings, quadrature if bearings == "averaged" else 0,
                      tuple(s.node for s in system.rotor.seals), note, scale)


@dataclass(frozen=True)
class HopfPoint:
    """A complex pair crossing the imaginary axis.

    ``speed`` Ω_H (rad/s); ``frequency`` ω = Im λ there (rad/s) and ``frequency_hz``; ``whirl`` of the
    critical mode ("forward", "backward" or "mixed"); ``unstable_above``: the pair has Re λ > 0 above
    Ω_H; ``node_whirl`` per node "forward" or "backward" (the sense of its elliptical orbit in the
    critical mode, "still" where it does not move); ``q`` the equilibrium at Ω_H, shape (n,);
    ``real_part`` Re λ at the located speed (1/s, the root's residual).
    """

    speed: float
    frequency: float
    frequency_hz: float
    whirl: str
    unstable_above: bool
    node_whirl: tuple
    q: np.ndarray
    real_part: float


@dataclass(frozen=True)
class Equilibria:
    """Equilibria of the autonomous rotor and their linear stability, against speed.

    Attributes
    ----------
    speeds : Ω (rad/s), shape (n_s,)
    q : equilibrium coordinates (m, rad), shape (n_s, n); NaN where Newton failed
    residual : ‖r(q*, 0, 0)‖∞ (N), shape (n_s,)
    converged : shape (n_s,) bool; messages : per speed, "" or why Newton failed
    eigenvalues : λ of the linearisation (1/s), shape (n_s, 2n), sorted by Im λ
    spectral_abscissa : max Re λ (1/s), shape (n_s,)
    stability : per speed "stable" (every Re λ < −NOISE |λ|), "unstable" (some Re λ > NOISE |λ|),
        "marginal" (the rest: undamped modes within round-off) or "failed"
    hopf : tuple of HopfPoint, by speed
    bearings, quadrature, note : what the ball bearings were replaced by (:class:`Autonomous`)
    rotor : the model
    """

    speeds: np.ndarray
    q: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    messages: tuple
    eigenvalues: np.ndarray
    spectral_abscissa: np.ndarray
    stability: tuple
    hopf: tuple
    bearings: str
    quadrature: int
    note: str
    rotor: object


def solve(auto: Autonomous, speed, q0, rtol=1e-10, max_iter=60):
    """q with r(q, 0, 0; ``speed``) = 0 by Newton from ``q0``, and ‖r‖∞ (N).

    Converged when ‖r‖∞ <= ``rtol`` × the force scale (the largest gravity load, at least 1 N).
    Each step is halved until ‖r‖∞ decreases and stays finite (a seal's force is undefined at e >= 1).

    Parameters
    ----------
    auto : Autonomous
        the autonomous rotor.
    speed : float
        rotor speed Ω (rad/s).
    q0 : array_like of shape (n,)
        the start (m, rad).
    rtol : float, optional
        tolerance relative to the force scale; default 1e-10.
    max_iter : int, optional
        most Newton steps; default 60.

    Returns
    -------
    (ndarray of shape (n,), float)
        the equilibrium q (m, rad) and ‖r‖∞ (N).

    Raises
    ------
    EquilibriumError
        where Newton does not converge.
    """
    zero = np.zeros(auto.n)
    tol = rtol * auto.force_scale

    def res(q):
        return np.asarray(auto.residual(q, zero, zero, speed)).ravel()

    q = np.asarray(q0, float).copy()
    r = res(q)
    norm = np.abs(r).max()
    for _ in range(max_iter):
        if norm <= tol:
            return q, float(norm)
        K = np.asarray(auto.linearization(q, speed)[0])
        try:
            dq = np.linalg.solve(K, -r)
        except np.linalg.LinAlgError:
            dq = np.linalg.lstsq(K, -r, rcond=None)[0]
        step = 1.0
        for _ in range(40):
            trial = q + step * dq
            rt = res(trial)
            nt = np.abs(rt).max()
            if np.isfinite(nt) and nt < norm:
                break
            step /= 2
        else:
            break
        q, r, norm = trial, rt, nt
    if norm <= tol:
        return q, float(norm)
    raise EquilibriumError(f"equilibrium at {speed:.6g} rad/s: Newton did not converge (residual {norm:.3e} N, "
                           f"tolerance {tol:.3e} N)")


def linearize(auto: Autonomous, q, speed):
    """(eigenvalues, eigenvectors) of the state matrix at the equilibrium q, sorted by Im λ.

    Parameters
    ----------
    auto : Autonomous
        the autonomous rotor.
    q : array_like of shape (n,)
        the equilibrium (m, rad).
    speed : float
        rotor speed Ω (rad/s).

    Returns
    -------
    (ndarray of shape (2n,), ndarray of shape (2n, 2n))
        λ (1/s) and the eigenvectors, as columns.
    """
    K, C, M = (np.asarray(x) for x in auto.linearization(q, speed))
    n = auto.n
    MK, MC = np.linalg.solve(M, K), np.linalg.solve(M, C)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-MK, -MC]])
    lam, vec = scipy.linalg.eig(A)
    order = np.lexsort((lam.real, lam.imag))
    return lam[order], vec[:, order]


def _stability(lam):
    scale = NOISE * np.maximum(np.abs(lam), 1.0)
    if np.any(lam.real > scale):
        return "unstable"
    if np.all(lam.real < -scale):
        return "stable"
    return "marginal"


def equilibria(auto: Autonomous, speeds, q0, progress=None, rtol=1e-10) -> Equilibria:
    """Equilibria, eigenvalues and Hopf points of ``auto`` over ``speeds``.

    Newton from ``q0`` at the first speed, continued from speed to speed.  A speed where Newton fails is recorded
    (NaN, ``converged`` False, its message) and the continuation goes on from the last equilibrium found.

    Parameters
    ----------
    auto : Autonomous
        the autonomous rotor.
    speeds : array_like of shape (n_s,)
        rotor speeds Ω (rad/s), increasing (at least two).
    q0 : array_like of shape (n,)
        the start at the first speed (m, rad).
    progress : callable, optional
        ``progress(k, n_speeds)`` after each speed.
    rtol : float, optional
        Newton's tolerance, as for :func:`solve`; default 1e-10.

    Returns
    -------
    Equilibria

    Raises
    ------
    ValueError
        where ``speeds`` are not at least two increasing speeds.
    """
    speeds = np.asarray(speeds, float)
    if speeds.ndim != 1 or len(speeds) < 2 or np.any(np.diff(speeds) <= 0):
        raise ValueError(f"speeds: need at least two increasing speeds (rad/s), got {speeds}")
    n, ns = auto.n, len(speeds)
    Q = np.full((ns, n), np.nan)
    lam = np.full((ns, 2 * n), np.nan + 0j)
    res = np.full(ns, np.nan)
    ok = np.zeros(ns, bool)
    messages = [""] * ns
    previous = []  # (speed, q) of the last two equilibria found, for the secant predictor
    for k, speed in enumerate(speeds):
        guess = np.asarray(q0, float) if not previous else previous[-1][1]
        if len(previous) == 2:
            (s0, x0), (s1, x1) = previous
            guess = x1 + (speed - s1) / (s1 - s0) * (x1 - x0)
        try:
            try:
                q, res[k] = solve(auto, speed, guess, rtol)
            except EquilibriumError:
                if len(previous) < 2:
                    raise
                q, res[k] = solve(auto, speed, previous[-1][1], rtol)  # without the predictor
        except EquilibriumError as exc:
            messages[k] = str(exc)
        else:
            Q[k], ok[k] = q, True
            lam[k] = linearize(auto, q, speed)[0]
            previous = (previous + [(speed, q)])[-2:]
        if progress:
            progress(k + 1, ns)
    stability = tuple(_stability(lam[k]) if ok[k] else "failed" for k in range(ns))
    abscissa = np.where(ok, np.max(np.where(ok[:, None], lam.real, -np.inf), axis=1), np.nan)
    hopf = tuple(_hopf_points(auto, speeds, Q, lam, ok, rtol))
    return Equilibria(speeds, Q, res, ok, tuple(messages), lam, abscissa, stability, hopf, auto.bearings,
                      auto.quadrature, auto.note, auto.rotor)


def _upper(lam, noise=NOISE):
    """Indices of the eigenvalues with Im λ > 0 (one of each complex pair)."""
    return np.nonzero(lam.imag > noise * np.maximum(np.abs(lam), 1.0))[0]


def _branches(lam, ok):
    """The complex pairs (Im λ > 0) followed over the grid, each a list of (grid index, λ): from one
    converged speed to the next by the nearest eigenvalues, assigned jointly (Hungarian algorithm)."""
    good = np.nonzero(ok)[0]
    branches, active = [], {}
    for a, b in zip(good[:-1], good[1:]):
        ia, ib = _upper(lam[a]), _upper(lam[b])
        la, lb = lam[a, ia], lam[b, ib]
        rows, cols = scipy.optimize.linear_sum_assignment(np.abs(la[:, None] - lb[None, :])) if len(la) and len(lb) else ((), ())
        following = {}
        for i, j in zip(rows, cols):
            if i not in active:
                active[i] = len(branches)
                branches.append([(a, la[i])])
            branches[active[i]].append((b, lb[j]))
            following[j] = active[i]
        active = following
    return branches


def _hopf_points(auto, speeds, Q, lam, ok, rtol):
    """Sign changes of Re λ along each pair's branch, |Re λ| below NOISE |λ| counting as no sign (a grid
    speed on the crossing itself, or an undamped mode's round-off), each located by :func:`_locate`."""
    out = []
    for branch in _branches(lam, ok):
        signed = [(k, value) for k, value in branch if abs(value.real) > NOISE * abs(value)]
        for (k0, l0), (k1, l1) in zip(signed[:-1], signed[1:]):
            if np.sign(l0.real) != np.sign(l1.real):
                out.append(_locate(auto, speeds[k0], speeds[k1], Q[k0], Q[k1], l0, l1, rtol))
    return sorted(out, key=lambda h: h.speed)


def _locate(auto, s_a, s_b, q_a, q_b, lam_a, lam_b, rtol):
    """Brent's method on Re λ(Ω) of the pair that goes from lam_a at s_a to lam_b at s_b."""
    cache = {}

    def state(speed):
        if speed not in cache:
            u = (speed - s_a) / (s_b - s_a)
            q, _ = solve(auto, speed, (1 - u) * q_a + u * q_b, rtol)
            values, vectors = linearize(auto, q, speed)
            target = (1 - u) * lam_a + u * lam_b
            k = int(np.argmin(np.abs(values - target)))
            cache[speed] = (q, values[k], vectors[:, k])
        return cache[speed]

    speed = scipy.optimize.brentq(lambda s: state(s)[1].real, s_a, s_b, xtol=1e-14 * s_b, rtol=4 * np.finfo(float).eps)
    q, value, vector = state(speed)
    nodes = auto.rotor.nodal(vector[None, : auto.n])
    orbit = orbits(nodes[..., 0], nodes[..., 1])
    whirl = whirl_direction(orbit)[0]
    major, minor = orbit.major[0], orbit.minor[0]
    node_whirl = tuple("still" if a <= 1e-6 * major.max() else ("forward" if b > 0 else "backward") for a, b in zip(major, minor))
    return HopfPoint(float(speed), float(abs(value.imag)), float(abs(value.imag) / (2 * np.pi)), whirl,
                     bool(lam_b.real > 0), node_whirl, q, float(value.real))

