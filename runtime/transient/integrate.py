"""The run loop of the transient: :func:`run` integrates the rotor from a state over a time span in blocks of
compiled implicit steps (:class:`~rotorgen.runtime.transient.stepper.Stepper`), keeps what the user asked for
(:mod:`~rotorgen.runtime.transient.history`) and stops at the first event
(:mod:`~rotorgen.runtime.transient.events`); :class:`Transient` is what it returns.

The schemes, the condensed Newton and its predictor, the adaptive iteration count and the speed ramps are
derived in docs/transient.md.
"""

import time
from dataclasses import dataclass

import numpy as np

from rotorgen.runtime.errors import IntegrationError
from rotorgen.runtime.interrupts import reason
from rotorgen.runtime.transient.contacts import ContactLog
from rotorgen.runtime.transient.events import _event_message, _first_bad
from rotorgen.runtime.transient.history import BLOCK_SIZE, History, check_memory
from rotorgen.runtime.transient.schemes import Scheme
from rotorgen.runtime.transient.stepper import Stepper

#: A run whose steps still to take would last longer than this (s, at the last block's pace) starts the optimised build
#: of its block in the background (runtime/compile.py, Upgradable): it takes a few seconds of another core and saves
#: about a tenth of each step, the same results.
OPTIMISE_AFTER = 10.0


def run(system, scheme=Scheme(), h=1e-4, t_end=1.0, speed=0.0, q0=None, v0=None, output_every=1,
        newton_iterations=None, block_size=BLOCK_SIZE, rtol=1e-8, progress=None, compile=True, acceleration=0.0,
        first_check=None) -> "Transient":
    """Integrate from t = 0 to ``t_end`` at ``speed`` (rad/s) with step ``h`` (s).

    ``acceleration`` Ω̇ (rad/s²) makes it a run-up (> 0) or coast-down (< 0): Ω(t) = speed + Ω̇ t, with
    the Ω̇ terms of the derivation (the discs' unbalance and K_Omega_dot).

    Starts from ``q0`` (default: rest, zero) with velocity ``v0`` (default zero).  Each step (for SDIRK:
    each of its stages) takes ``first_check`` Newton iterations and then more, one at a time, while its
    residual is above the tolerance, up to ``newton_iterations`` (None: :func:`default_newton_iterations`, 12
    and 18 for an SDIRK stage).  ``first_check`` None chooses 1 or 2 for each block from the last
    (:func:`next_first_check`, starting at 1).  A block with a step still above the tolerance is redone with
    three times as many iterations (CasADi's virtual machine; counted in ``retries``).  The run stops at the
    first step whose residual still exceeds ``rtol`` times the force scale (plus the round-off floor), whose
    state is not finite, where a seal's eccentricity reaches 1 or where a ball's deflection passes its bearing's
    ``max_deflection``, and keeps everything computed before.
    Ctrl-C stops it the same way.  ``progress(t, t_end)`` is called after each block.

    Only every ``output_every``-th step is kept (the others pass through one block's buffer); a run whose
    kept history would not fit in memory is refused before it starts
    (:func:`~rotorgen.runtime.transient.history.history_bytes`).

    Parameters
    ----------
    system : System
        The rotor's CasADi system; it caches the compiled steppers (``system.steppers``).
    scheme : Scheme
        The integrator (Newmark, HHT-α, Houbolt or SDIRK4).
    h, t_end : float
        Step and end time (s), both positive.
    speed, acceleration : float
        Ω at t = 0 (rad/s) and Ω̇ (rad/s²).
    q0, v0 : array (n,), optional
        Initial displacement (m, rad) and velocity; zero if not given.
    output_every : int
        Keep every N-th step (N >= 1).
    newton_iterations, first_check : int, optional
        Most Newton iterations of a step, and those taken before the first convergence check.
    block_size : int
        Steps of one compiled call.
    rtol : float
        Newton tolerance relative to the force scale, in (0, 1).
    progress : callable, optional
        Called as ``progress(t, t_end)`` after each block.
    compile : bool
        Generate and compile C code for the blocks (False: CasADi's virtual machine).

    Returns
    -------
    Transient
        The history kept, with the status ("completed", "stopped" or "interrupted") and what stopped it.
    """
    start = time.perf_counter()
    _check_settings(h, t_end, rtol, output_every)
    n = system.n
    # Houbolt's start takes two steps however short the run.
    n_steps = max(int(round(t_end / h)), 2 if scheme.name == "houbolt" else 0)
    check_memory(n, n_steps, output_every, block_size, h)
    p = np.array([float(speed), float(acceleration)])
    if newton_iterations is None:
        newton_iterations = default_newton_iterations(scheme)
    auto = first_check is None
    check = 1 if auto else first_check
    march = _March(system, scheme, h, p, newton_iterations, block_size, compile)
    stepper = march.stepper(min(check, newton_iterations))
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    v0 = np.zeros(n) if v0 is None else np.asarray(v0, float)
    a0 = initial_acceleration(system, q0, v0, p)
    tolerance = step_tolerance(system, stepper, scheme, speed, acceleration, t_end, rtol)
    march.begin(stepper, q0, v0, a0, np.array(tolerance), History(scheme, h, n, n_steps, output_every))
    march.blocks(n_steps, check, auto, progress)
    t, q, qd, qdd, its = march.history.upto(march.k)
    return Transient(system, scheme, h, p, t, q, qd, qdd, march.status, march.message, march.worst, march.k,
                     time.perf_counter() - start, its, march.retries, tolerance, 
                     tuple(sorted(march.contacts.events, key=lambda e: e.time)))


def default_newton_iterations(scheme):
    """The most Newton iterations of a step by default: 12, and 18 for an SDIRK stage (see :func:`run`).

    The iterations after the first are calls of one compiled function, each taken only while needed, so a
    higher limit costs no code and no time where the steps converge sooner (the turbocharger's block compiles in
    the same time with 12 as with 4); a step short of the tolerance at the limit sends its whole block to the
    virtual machine with three times as many.  With the limit 4 (and 6), which a step of the turbocharger at
    8,000 rpm and h = 0.1 ms exceeds about once a block (5 iterations), 2 s took 1.36 s instead of 0.15 s:
    25 of its 40 blocks redone (the trajectories identical).  Most steps take 1–3.

    Parameters
    ----------
    scheme : Scheme

    Returns
    -------
    int
    """
    return 18 if scheme.name == "sdirk" else 12


def _check_settings(h, t_end, rtol, output_every):
    """Refuse a step, end time, tolerance or output interval that cannot run, naming it."""
    if not (h > 0 and t_end > 0):
        raise IntegrationError(f"h = {h}, t_end = {t_end}: both must be positive")
    if not (0 < rtol < 1):
        raise IntegrationError(f"rtol = {rtol}: the Newton tolerance relative to the force scale must be in (0, 1)")
    if not (isinstance(output_every, (int, np.integer)) and output_every >= 1):
        raise IntegrationError(f"output_every = {output_every!r}: allowed is an integer >= 1 (keep every N-th step)")


def step_tolerance(system, stepper, scheme, speed, acceleration, t_end, rtol):
    """(force tolerance N, floor N/m) on a step's final residual: rtol of the applied forces, plus the
    round-off floor of the residual's largest terms (about ‖J_lin‖ ‖q‖, which dominates at small steps).

    Parameters
    ----------
    system : System
    stepper : Stepper
        the run's (its J_lin).
    scheme : Scheme
    speed, acceleration : float
        Ω at t = 0 (rad/s) and Ω̇ (rad/s²).
    t_end : float
        the run's end (s): a ramp's fastest speed is at its end.
    rtol : float
        the Newton tolerance relative to the force scale.

    Returns
    -------
    (float, float)
        the input ``tol`` of the stepper's functions: a step is converged when its residual is at most
        tol[0] + tol[1] ‖q_n‖∞.
    """
    unbalance = np.abs(system.assembly.F_unbalance).max() * max(speed**2, (speed + acceleration * t_end) ** 2)
    force_tol = rtol * max(1.0, float(np.abs(system.F_gravity).max()), float(unbalance))
    top = max(abs(speed), abs(speed + acceleration * t_end))
    floor = 64 * np.finfo(float).eps * np.abs(stepper.jacobian_linear(scheme, top)).sum(axis=1).max()
    return force_tol, floor


class _March:
    """A run between its blocks: the last state ``X`` and linearisation ``A``, the steps taken ``k``, the
    status and its message, the worst final residual and the blocks redone (``retries``).  The states of a
    block are written in place by the compiled code into ``buffer`` (one row a step); ``history`` keeps
    every output_every-th of them."""

    def __init__(self, system, scheme, h, p, newton_iterations, block_size, compile):
        self.system, self.scheme, self.h, self.p = system, scheme, h, p
        self.newton_iterations, self.block_size, self.compile = newton_iterations, block_size, compile
        self.buffer = np.empty((block_size, 3 * system.n))
        self.status, self.message, self.worst, self.retries, self.k = "completed", "", 0.0, 0, 0
        self.tol = self.history = self.X = self.A = None  # set by begin()
        self.contacts = ContactLog(system, p, h)

    def stepper(self, first_check, newton_iterations=None, compile=None):
        """The system's Stepper for this run's settings (by default) and ``first_check``."""
        iterations = self.newton_iterations if newton_iterations is None else newton_iterations
        compile = self.compile if compile is None else compile
        return _stepper(self.system, self.scheme, self.h, self.p, iterations, self.block_size, compile, first_check)

    def _stop(self, X, diag, t, X_prev):
        self.status, self.message = "stopped", _event_message(self.system, X, diag, t, self.tol, X_prev, self.p, h=self.h)

    def begin(self, stepper, q0, v0, a0, tol, history):
        """The first state (q₀, v₀, a₀) and its linearisation A; for Houbolt also its two starting steps."""
        self.tol, self.history = tol, history
        self.X = np.concatenate([q0, v0, a0])
        self.contacts.begin(q0, v0)
        history.add(0, self.X[None])
        if self.scheme.name == "houbolt":
            self._houbolt_start(stepper, q0, v0, a0)
        else:
            t_row = np.arange(self.block_size).reshape(1, -1) * self.h
            self.A = stepper.initial_linearization(self.scheme, q0, v0, a0, 0.0, t_row)

    def _houbolt_start(self, stepper, q0, v0, a0):
        """Houbolt's start: two Newmark (average-acceleration) steps give the history q₁, q₂; their rows
        keep Newmark's own velocity and acceleration.  Leaves X = (q₂, q₁, q₀) and its A."""
        n, h, buffer, X = self.system.n, self.h, self.buffer, self.X
        newmark = Scheme("newmark")
        A = stepper.initial_linearization(newmark, q0, v0, a0, 0.0, np.zeros((1, 1)))
        displacements = [q0]
        for j in range(2):
            Xs, diag, A = stepper.advance(stepper.starter, X, A, np.array([[j * h]]), self.tol, newmark, out=buffer[:1])
            if _first_bad(Xs, diag, self.tol) is not None:
                self._stop(Xs[:, 0], diag[:, 0], (j + 1) * h, X)
                break
            self.worst = max(self.worst, float(diag[0, 0]))
            self.history.add(j + 1, buffer[:1], diag[3])
            self.contacts.add(j, X, buffer[:1])
            X, self.k = buffer[0].copy(), j + 1
            displacements.append(X[:n])
        self.X, self.A = X, A
        if self.status == "completed":
            self.A = stepper.initial_linearization(self.scheme, X[:n], X[n : 2 * n], X[2 * n :], 2 * h, np.array([[2 * h]]))
            self.X = np.concatenate(displacements[::-1])  # (q₂, q₁, q₀)

    def blocks(self, n_steps, check, auto, progress):
        """Blocks of steps up to ``n_steps``, the first event or Ctrl-C; ``check`` the first block's
        first_check, and each next one's from the last (:func:`next_first_check`) if ``auto``."""
        h, tol, buffer, size = self.h, self.tol, self.buffer, self.block_size
        try:
            while self.k < n_steps and self.status == "completed":
                stepper, k = self.stepper(min(check, self.newton_iterations)), self.k
                started = time.perf_counter()
                t_row = ((k + np.arange(size)) * h).reshape(1, -1)
                Xs, diag, A_next = stepper.advance(stepper.block, self.X, self.A, t_row, tol, out=buffer)
                take = min(size, n_steps - k)
                bad = _first_bad(Xs[:, :take], diag[:, :take], tol)
                if bad is not None and diag[1, bad] > 0 and np.all(np.isfinite(Xs[:, bad])):
                    # Newton fell short of the tolerance even after newton_iterations: redo this block
                    # with three times as many (CasADi's virtual machine; the fast stepper resumes after it).
                    robust = self.stepper(stepper.first_check, 3 * stepper.newton.iterations, False)
                    Xs, diag, A_next = robust.advance(robust.block, self.X, self.A, t_row, tol, out=buffer)
                    self.retries += 1
                    bad = _first_bad(Xs[:, :take], diag[:, :take], tol)
                upto = take if bad is None else bad
                self.worst = max(self.worst, float(diag[0, :upto].max())) if upto else self.worst
                self.history.add_states(k + 1, buffer[:upto], self.X, diag[3, :upto])
                self.contacts.add(k, self.X, buffer[:upto])
                if bad is not None:
                    self._stop(Xs[:, bad], diag[:, bad], (k + bad + 1) * h, Xs[:, bad - 1] if bad else self.X)
                    self.k += bad
                    break
                self.X, self.A = buffer[take - 1].copy(), A_next
                self.k += take
                if auto:
                    check = next_first_check(diag[4, :take])
                if (n_steps - self.k) * (time.perf_counter() - started) / take > OPTIMISE_AFTER:
                    stepper.optimise()  # the rest of the run is long enough to gain from the optimised build
                if progress:
                    progress(self.k * h, n_steps * h)
        except KeyboardInterrupt as exc:
            self.status = "interrupted"
            self.message = f"interrupted ({reason(exc)}) at t = {self.k * h:.6g} s; the history up to then is kept"


@dataclass(frozen=True)
class Transient:
    """A time history of the rotor.

    Attributes
    ----------
    system : the System it ran on (its ``rotor`` is the model)
    scheme : Scheme; h : step (s); p : speed programme (Ω₀ rad/s, Ω̇ rad/s²)
    t : output times (s), shape (n_out,)
    q, qd, qdd : coordinates, velocities, accelerations at t, shape (n_out, n) (m, rad; /s; /s²), those of
        the scheme that computed each step (Houbolt's first two: Newmark's)
    status : "completed", "stopped" (an event: see ``message``) or "interrupted"
    message : what stopped the run, with time, node and values ("" when completed)
    worst_residual : largest final Newton residual of any step (N)
    steps : number of steps taken; wall_time : seconds
    iterations : Newton iterations of each step taken, shape (steps,), int32
    retries : blocks redone with three times ``newton_iterations`` because a step fell short
    tolerance : (N, N/m): a step's final residual must be at most tolerance[0] + tolerance[1] ‖q_n‖∞
    contacts : tuple of :class:`~rotorgen.runtime.transient.contacts.ContactEvent`: each start and end of a contact
        that the run recorded without stopping (a rub on its stator), in the order of time
    """

    system: object
    scheme: Scheme
    h: float
    p: np.ndarray
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    status: str
    message: str
    worst_residual: float
    steps: int
    wall_time: float
    iterations: np.ndarray = None
    retries: int = 0
    tolerance: tuple = (0.0, 0.0)
    contacts: tuple = ()

    @property
    def speed(self):
        """Ω at the output times (rad/s)."""
        return self.p[0] + self.p[1] * self.t

    def dof(self, node, name):
        """History of coordinate ``name`` at ``node``.

        Parameters
        ----------
        node : int
            the node.
        name : str
            the coordinate: "v", "w", "theta_y" or "theta_z".

        Returns
        -------
        ndarray of shape (n_out,)
            its values at the output times (m or rad).
        """
        return self.q[:, self.system.rotor.dof(node, name)]

    def support(self, index, name):
        """The history of coordinate ``name`` ("v" or "w") of support ``index`` (a pedestal: its number in the model's
        supports, from 0), at the output times (m), shape (n_out,)."""
        return self.q[:, self.system.rotor.support_dof(index, name)]


def initial_acceleration(system, q0, v0, p):
    """a₀ from the equation of motion at t = 0: r(q₀, v₀, a₀, 0) = 0 (r is affine in q̈, with the
    mass matrix M + Sᵀ ∂f/∂ÿ S).

    Parameters
    ----------
    system : System
    q0, v0 : (n,) arrays
        Displacement (m, rad) and velocity at t = 0.
    p : (2,) array
        The speed programme (Ω₀ rad/s, Ω̇ rad/s²).

    Returns
    -------
    (n,) array
        q̈ at t = 0.
    """
    zero = np.zeros(system.n)
    r0 = system.evaluate(system.residual, q0, v0, zero, 0.0, p)[0].ravel()
    return np.linalg.solve(system.effective_mass(q0, v0, 0.0, p), -r0)


def _stepper(system, scheme, h, p, newton_iterations, block_size, compile, first_check=1):
    """The system's Stepper for these settings, built once (``system.steppers``, the caller's cache)."""
    key = (scheme, float(h), newton_iterations, block_size, p[1] != 0.0, compile)
    stepper = system.steppers.get(key)
    if stepper is None:
        stepper = system.steppers[key] = Stepper(system, scheme, h, p, newton_iterations, block_size, compile)
    stepper.p = p  # the speed programme and first_check are inputs of the compiled code
    stepper.first_check = max(1, min(first_check, stepper.newton.iterations))
    return stepper


def next_first_check(needed):
    """The ``first_check`` for the next block, from the iterations the last block's steps needed
    (``needed``): 2 where most steps needed two or more, else 1.  A step that needs fewer than
    first_check still takes first_check; one that needs more pays, beyond the iteration, for leaving
    the compiled start (its sin θ, cos θ and new state computed again): each costs about as much.

    Parameters
    ----------
    needed : (N,) int array
        The iterations after which each step's residual first met the tolerance (diag row 4).

    Returns
    -------
    int
        1 or 2.
    """
    return 2 if np.mean(np.asarray(needed) >= 2) > 0.5 else 1
