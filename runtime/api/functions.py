"""The rotor's CasADi layer as named functions, for a user's own continuation, optimisation or sensitivity study.

:func:`functions` gives the runtime's own functions (no second formulation): the residual of the equations of
motion and its Jacobians by AD (:class:`~rotorgen.runtime.system.system.System`), the nonlinear forces, each force
kind's function (:meth:`Force.function <rotorgen.runtime.forces.base.Force.function>`) and, by
:meth:`SystemFunctions.step`, one compiled step of an integrator with its Newton iterations inside
(:class:`~rotorgen.runtime.transient.stepper.Stepper`): n calls of it are the runtime's transient, bit for bit.
docs/casadi.md is the tutorial.
"""

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from rotorgen.runtime.compile import compiled
from rotorgen.runtime.errors import IntegrationError
from rotorgen.runtime.forces.base import INPUTS, symbols
from rotorgen.runtime.model.rotor import DOF_NAMES, SUPPORT_DOF_NAMES
from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient import integrate
from rotorgen.runtime.transient.schemes import Scheme
from rotorgen.runtime.transient.stepper import Stepper

#: The arguments of the residual and its Jacobians, in order.
ARGUMENTS = ("q", "qd", "qdd", "t", "p")


@dataclass(frozen=True)
class Parameter:
    """One entry of the parameter vector ``p`` of the residual.

    Attributes
    ----------
    name : str
        its name ("Omega_0").
    unit : str
        its UDUNITS unit ("rad/s").
    default : float
        the value of a run at rest.
    description : str
        what it is.
    """

    name: str
    unit: str
    default: float
    description: str


#: ``p`` as :class:`~rotorgen.runtime.system.system.System` defines it: the speed programme Ω(t) = Ω₀ + Ω̇ t,
#: φ(t) = Ω₀ t + ½ Ω̇ t².
PARAMETERS = (
    Parameter("Omega_0", "rad/s", 0.0, "rotor speed at t = 0 (the speed of a constant-speed run)"),
    Parameter("Omega_dot", "rad/s^2", 0.0, "angular acceleration of a run-up (> 0) or coast-down (< 0); 0: constant speed"),
)


@dataclass(frozen=True)
class SystemFunctions:
    """The rotor's equations as named ``casadi.Function`` s (SX, differentiable, code-generable).

    The residual is that of the equation of motion (docs/architecture.md)

        r(q, q̇, q̈, t, p) = M q̈ + (C + Ω G) q̇ + (K + Ω̇ K_Omega_dot) q − F_g − F_u(φ, Ω, Ω̇) − F_nl(q, q̇, q̈, t, p)

    with the linear bearings of constant coefficients in C and K, q of shape (n,) (m, rad; ``coordinates``
    names each) and p = (Ω₀ rad/s, Ω̇ rad/s²) (``parameters``).

    Attributes
    ----------
    system : System
        the runtime's system these functions are (:attr:`rotorgen.runtime.api.rotor.Rotor.runtime_system`).
    residual : casadi.Function
        ``residual(q, qd, qdd, t, p) -> r`` (n,), N (N·m on rotations).
    residual_jac_q, residual_jac_qd, residual_jac_qdd : casadi.Function
        ``residual_jac_q(q, qd, qdd, t, p) -> dr_dq`` (n, n), and ``dr_dqd``, ``dr_dqdd`` likewise: the tangent
        stiffness (N/m), damping (N·s/m) and mass (kg) matrices, by AD.
    nonlinear_forces : casadi.Function
        ``nonlinear_forces(q, qd, qdd, t, p) -> F`` (n,): F_nl, the sum of the nonlinear forces on the rotor (N).
    nonlinear : casadi.Function
        ``nonlinear(y, yd, ydd, t, p) -> (f, limits)``: the same on the nonlinear coordinates y = q[S] alone, with
        the runtime's sign f = −F_nl[S], and the forces' limit values (each must stay > 0).
    external : casadi.Function
        ``external(t, p) -> F`` (n,): gravity and the discs' unbalance, F_g + F_u (N).
    forces : dict of str to casadi.Function
        each nonlinear force's own function by its name ("seal_0", "ball_bearing_1", ...), inputs ``x, xd, xdd,
        phi, Omega`` (its node's (v, w) in m, their rates, the spin angle rad, the speed rad/s), outputs ``F``
        (2, the force on (v, w), N) and the kind's own (docs/forces.md).
    nonlinear_coordinates : tuple of int
        S, the indices of y in q: (v, w) of each nonlinear force's node, seals first, then bearings.
    coordinates : tuple of str
        the name of each entry of q: "v_0", "w_0", "theta_y_0", "theta_z_0", "v_1", ... (DOF and node).
    parameters : tuple of Parameter
        the entries of p.
    """

    system: System
    residual: ca.Function
    residual_jac_q: ca.Function
    residual_jac_qd: ca.Function
    residual_jac_qdd: ca.Function
    nonlinear_forces: ca.Function
    nonlinear: ca.Function
    external: ca.Function
    forces: dict
    nonlinear_coordinates: tuple
    coordinates: tuple
    parameters: tuple = PARAMETERS

    @property
    def n(self):
        """The number of coordinates."""
        return self.system.n

    def step(self, h, speed=0.0, scheme="newmark", alpha=0.0, rtol=1e-8, newton_iterations=None, first_check=1,
             compile=True):
        """One step of an implicit integrator at a constant speed, as the runtime's transient takes it.

        Parameters
        ----------
        h : float
            the time step (s), > 0.
        speed : float, optional
            the constant rotor speed Ω (rad/s); default 0.
        scheme : {"newmark", "hht", "sdirk"}, optional
            the integrator (docs/transient.md); default "newmark".  Houbolt's state is a history of three
            displacements, started by two Newmark steps: take it through :func:`rotorgen.runtime.transient.integrate.run`.
        alpha : float, optional
            HHT-α's α (−1/3 <= α <= 0); 0 for the other schemes.
        rtol : float, optional
            the Newton tolerance relative to the force scale, in (0, 1); default 1e-8 (the runtime's).
        newton_iterations : int, optional
            the most Newton iterations of a step (None: the runtime's, 4, and 6 for an SDIRK stage).
        first_check : int, optional
            the iterations taken before the residual is first compared with the tolerance; default 1 (the runtime
            chooses 1 or 2 for each block of 500 steps from the last, which changes the iterations taken, not what
            a converged step is).
        compile : bool, optional
            compile the step to C (cached; CasADi's virtual machine where no compiler is found).

        Returns
        -------
        IntegratorStep

        Raises
        ------
        IntegrationError
            for a scheme, α, step, speed, tolerance or iteration count outside what is allowed.
        """
        return integrator_step(self.system, h, speed, scheme, alpha, rtol, newton_iterations, first_check, compile)


def functions(rotor):
    """The CasADi functions of a rotor (see :class:`SystemFunctions`).

    Parameters
    ----------
    rotor : rotorgen.runtime.api.rotor.Rotor
        the API's rotor; its CasADi system (``rotor.runtime_system``) is built once and shared.

    Returns
    -------
    SystemFunctions
    """
    s = rotor.runtime_system
    jacobians = s.residual_jacobians()
    return SystemFunctions(
        system=s, residual=s.residual, **jacobians, nonlinear_forces=_nonlinear_forces(s), nonlinear=s.nonlinear,
        external=s.external, forces={e.function.name(): _force(e) for e in s.elements},
        nonlinear_coordinates=tuple(int(i) for i in s.S),
        coordinates=tuple(f"{dof}_{node}" for node in range(s.rotor.n_nodes) for dof in DOF_NAMES)
        + tuple(f"support_{dof}_{k}" for k in range(len(s.rotor.supports)) for dof in SUPPORT_DOF_NAMES),
    )


def _nonlinear_forces(system):
    """F_nl(q, q̇, q̈, t, p) on the global coordinates: −Sᵀ f of the system's ``nonlinear``."""
    q, qd, qdd, t, p = (system.residual.sx_in(i) for i in range(5))
    S = system.S.tolist()
    F = ca.SX.zeros(system.n)
    if S:
        F = -ca.mtimes(ca.DM(np.eye(system.n)[:, S]), system.nonlinear(q[S], qd[S], qdd[S], t, p)[0])
    return ca.Function("nonlinear_forces", [q, qd, qdd, t, p], [F], list(ARGUMENTS), ["F"])


def _force(element):
    """An element's force function with its speed factors computed from Ω inside (inputs :data:`INPUTS` only)."""
    x, xd, xdd, phi, Omega = symbols()
    out = element.model.call(element.function, x, xd, xdd, phi, Omega)
    names = element.function.name_out()
    return ca.Function(element.function.name(), [x, xd, xdd, phi, Omega], [out[k] for k in names], list(INPUTS), names)


@dataclass(frozen=True)
class IntegratorStep:
    """One implicit step of the rotor at a constant speed, the runtime's compiled step (docs/transient.md).

    The integrator's state is the pair (X, A): X = (q, q̇, q̈) (3n,) and A the linearisation of the nonlinear
    forces that the step's predictor starts from (the last Newton iteration's, carried from step to step).

    Attributes
    ----------
    scheme : Scheme
    h : float
        the step (s).
    speed : float
        Ω (rad/s).
    tol : tuple of float
        (N, N/m): a step is converged when its final residual is at most tol[0] + tol[1] ‖q_n‖∞.
    function : casadi.Function
        ``step(X, A, t) -> (X_next, A_next, diag)`` (MX: differentiable, code-generable), t the step's start
        time (s); diag (5,) = (final residual N, smallest limit value, ‖q_n‖∞, Newton iterations taken, the
        iterations after which the residual first met the tolerance, or 0 if it never did).
    compiled : casadi.Function
        the same compiled to C (or ``function`` where no compiler is found): the one :meth:`__call__` uses.
    linearize : casadi.Function
        ``linearize(X, t) -> A``: A at the state X and time t (how a run starts).
    system : System
    """

    scheme: Scheme
    h: float
    speed: float
    tol: tuple
    function: ca.Function
    compiled: ca.Function
    linearize: ca.Function
    system: System

    def start(self, q0=None, v0=None):
        """The state (X, A) at t = 0 from q₀, q̇₀, with q̈₀ from the equation of motion, as the runtime starts.

        Parameters
        ----------
        q0, v0 : array_like of shape (n,), optional
            displacement (m, rad) and velocity (m/s, rad/s); zero if not given.

        Returns
        -------
        X, A : ndarray
            (3n,) and the linearisation A.
        """
        n = self.system.n
        q0 = np.zeros(n) if q0 is None else _vector(q0, n, "q0")
        v0 = np.zeros(n) if v0 is None else _vector(v0, n, "v0")
        a0 = integrate.initial_acceleration(self.system, q0, v0, np.array([self.speed, 0.0]))
        X = np.concatenate([q0, v0, a0])
        return X, self.system.evaluate(self.linearize, X, 0.0)[0].ravel()

    def __call__(self, X, A, t):
        """One step from (X, A) at time t, by the compiled function.

        Parameters
        ----------
        X : ndarray of shape (3n,)
        A : ndarray
        t : float
            the step's start time (s).

        Returns
        -------
        X_next, A_next, diag : ndarray
            (3n,), A's shape and (5,) (see ``function``).
        """
        X_next, A_next, diag = self.system.evaluate(self.compiled, X, A, t)
        return X_next.ravel(), A_next.ravel(), diag.ravel()


def integrator_step(system, h, speed=0.0, scheme="newmark", alpha=0.0, rtol=1e-8, newton_iterations=None,
                    first_check=1, compile=True):
    """The :class:`IntegratorStep` of ``system``: see :meth:`SystemFunctions.step`, whose parameters it takes.

    Parameters
    ----------
    system : System
    h, speed, scheme, alpha, rtol, newton_iterations, first_check, compile
        as :meth:`SystemFunctions.step`.

    Returns
    -------
    IntegratorStep

    Raises
    ------
    IntegrationError
        as :meth:`SystemFunctions.step`.
    """
    chosen = Scheme(scheme, alpha)
    if chosen.name == "houbolt":
        raise IntegrationError("scheme 'houbolt': its state is the last three displacements and it starts with two "
                               "Newmark steps; allowed for one step: 'newmark', 'hht', 'sdirk'")
    if not (math.isfinite(h) and h > 0):
        raise IntegrationError(f"h = {h}: the time step must be a positive number of seconds")
    if not math.isfinite(speed):
        raise IntegrationError(f"speed = {speed}: the rotor speed must be a finite number of rad/s")
    if not (0 < rtol < 1):
        raise IntegrationError(f"rtol = {rtol}: the Newton tolerance relative to the force scale must be in (0, 1)")
    iterations = integrate.default_newton_iterations(chosen) if newton_iterations is None else newton_iterations
    for name, value in (("newton_iterations", iterations), ("first_check", first_check)):
        if not (isinstance(value, (int, np.integer)) and value >= 1):
            raise IntegrationError(f"{name} = {value!r}: allowed is an integer >= 1")
    p = np.array([float(speed), 0.0])
    # A stepper of one-step blocks, never compiled itself: only its step and linearisation are used.
    stepper = Stepper(system, chosen, h, p, iterations, block_size=1, compile=False, first_check=first_check)
    tol = integrate.step_tolerance(system, stepper, chosen, float(speed), 0.0, h, rtol)
    L = stepper.linear_data(chosen, float(speed))
    # the step's speed data and the model's numbers, as the runtime passes them at this speed
    bound = [ca.DM(p), ca.DM(L), ca.DM(stepper.tolerance(tol)), *(ca.DM(d) for d in stepper.data[chosen.name])]
    X, A, t = (ca.MX.sym(name, stepper.step.sparsity_in(i)) for i, name in enumerate(("X", "A", "t")))
    step = ca.Function("step", [X, A, t], stepper.step(X, A, t, *bound), ["X", "A", "t"], ["X_next", "A_next", "diag"])
    n, S = system.n, system.S.tolist()
    y, yd, ydd = (X[[k * n + i for i in S]] for k in range(3))
    A_start = ca.densify(stepper.linearize(y, yd, ydd, t, bound[0], bound[1]))
    linearize = ca.Function("linearize", [X, t], [A_start], ["X", "t"], ["A"])
    return IntegratorStep(chosen, float(h), float(speed), tuple(float(x) for x in tol), step,
                          compiled(step) if compile else step, linearize, system)


def _vector(x, n, name):
    """``x`` as a finite float vector of length n; IntegrationError naming it otherwise."""
    x = np.asarray(x, float).ravel()
    if x.shape != (n,) or not np.all(np.isfinite(x)):
        raise IntegrationError(f"{name}: need {n} finite numbers (one per coordinate), got shape {x.shape}"
                               + ("" if x.shape != (n,) else " with non-finite entries"))
    return x
