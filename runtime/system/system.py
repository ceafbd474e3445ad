"""The CasADi system of a rotor: its residual and Jacobians, built once per model.

    r(q, q̇, q̈, t, p) = M q̈ + (C + C_b + Ω G) q̇ + (K + K_b + Ω̇ K_Omega_dot) q − F_g − F_u(φ, Ω, Ω̇) − F_nl

with the speed programme Ω(t) = Ω₀ + Ω̇ t and spin angle φ(t) = Ω₀ t + ½ Ω̇ t² (``p = (Ω₀, Ω̇)``,
rad/s and rad/s²; Ω̇ = 0 is a constant speed).  ``F_u`` is the discs' unbalance force from the
generated disc code (paper Eq. 4 at constant speed, with its Ω̇ terms in a run-up); ``F_nl`` the
forces that act through the nonlinear coordinates (seals, Eq. 11, their inertia −m_g(e) ẍ kept in the
residual as a state-dependent mass; Hertzian ball bearings, Eqs. 14–17; speed-tabulated linear bearings;
any registered kind): each force's own CasADi function (:class:`~rotorgen.runtime.forces.base.Force`).
Linear bearings of constant coefficients are in ``C_b, K_b`` (between their node and the support under it, if any;
the supports' own mass, stiffness and damping are in M, K, C: :mod:`~rotorgen.runtime.system.assembly`).

The nonlinear forces act on few coordinates, the ``y = S q`` (v and w of each nonlinear
element's node, and of the support under it for a bearing on a pedestal): the integrators use that to solve each step by Newton on the linear part's
fixed factorisation plus an m×m system (see :mod:`rotorgen.runtime.transient.integrate`).
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from rotorgen.generated import rigid_disc

from rotorgen.runtime.compile import buffered
from rotorgen.runtime.model.rotor import DOFS_PER_NODE, Rotor, add_between
from rotorgen.runtime.system import static
from rotorgen.runtime.system.assembly import Assembly, assemble


@dataclass(frozen=True)
class NonlinearElement:
    """A force that acts through the nonlinear coordinates: on (v, w) of one node, or between it and its support.

    ``node``; ``dofs`` the global indices it acts between: (v, w) of the node, then (v, w) of the support under it
    (the force F(x_node − x_support) on the node, −F on the support); ``function`` the force's named casadi.Function
    (:meth:`Force.function <rotorgen.runtime.forces.base.Force.function>`); ``limit`` the name of its output
    that must stay positive (the seal's ``gap`` = 1 − e, a ball bearing's ``margin`` = 1 − max δ_j /
    max_deflection), or None; ``model`` the force (a Seal, BallBearing, ... instance).
    """

    node: int
    dofs: tuple
    function: ca.Function
    limit: object = None
    model: object = None

    def relative(self, q):
        """x = (v, w) the force sees in q (n,) or y: q[dofs[:2]] − q[dofs[2:]] on a support, else q[dofs]."""
        q = np.asarray(q)
        return q[list(self.dofs[:2])] - q[list(self.dofs[2:])] if len(self.dofs) == 4 else q[list(self.dofs)]


def _nonlinear_elements(rotor):
    """The NonlinearElement of every force that acts through y: the seals first, then the bearings (the order of y).

    Each takes the coordinates it acts between (:meth:`Rotor.force_dofs`): (v, w) of its node, then those of the
    support under it, if any (four entries of y)."""
    return [NonlinearElement(f.node, rotor.force_dofs(f), f.function(f"{k}"), f.limit, f)
            for forces in (rotor.seals, rotor.bearings) for k, f in enumerate(forces) if f.nonlinear]


def _relative(z):
    """The force's x of its slice of y: (v, w) of its node, less the support's where the slice has four entries."""
    return z if z.shape[0] == 2 else z[0:2] - z[2:4]


class System:
    """The rotor's equations as CasADi functions (see the module docstring).

    Attributes
    ----------
    rotor, assembly : the model and its linear matrices
    n : number of coordinates
    M, C, G, K, K_Omega_dot : NumPy (n, n); C and K include the linear bearings of constant coefficients
    elements : list of NonlinearElement
    S : indices of the nonlinear coordinates y = q[S], shape (m,)
    residual : casadi.Function ``residual(q, qd, qdd, t, p) -> r``
    nonlinear : casadi.Function ``nonlinear(y, yd, ydd, t, p) -> (f, limits)``: −F_nl on y and the
        elements' limit values (all must stay > 0)
    nonlinear_given : the same with a sixth input ``speed_factors`` (``n_speed_factors``,): the forces'
        factors at the speed (:meth:`speed_factors`, the seals' K0, D0, m_g), for constant-speed runs that
        compute them once
    """

    def __init__(self, rotor: Rotor, assembly: Assembly = None):
        self.rotor = rotor
        self.assembly = assembly or assemble(rotor)
        a = self.assembly
        self.n = n = rotor.n_dofs
        Kb, Cb = np.zeros((n, n)), np.zeros((n, n))
        for f in rotor.forces:
            if not f.nonlinear:  # a linear force of constant coefficients
                K, C = f.linear_coefficients(0.0)
                add_between(Kb, rotor.force_dofs(f), K)
                add_between(Cb, rotor.force_dofs(f), C)
        self.M = np.asarray(a.M, float)
        self.C = np.asarray(a.C, float) + Cb
        self.G = np.asarray(a.G, float)
        self.K = np.asarray(a.K, float) + Kb
        self.K_Omega_dot = np.asarray(a.K_Omega_dot, float)
        self.F_gravity = np.asarray(a.F_gravity, float).ravel()
        self.elements = _nonlinear_elements(rotor)
        self.S = np.array([d for e in self.elements for d in e.dofs], int)
        self.m = len(self.S)
        self._jacobians = None
        self._mass_jacobian = None
        self._static_force = None  # static_force(y, p) -> (f, df_dy): see static_equilibrium
        # Steppers (compiled time steps) of this system, by (scheme, h, iterations, block size, ramp, ...):
        # a cache owned by the system, which its caller owns.
        self.steppers = {}
        self._buffered = {}  # id(function) -> (function, BufferedCall): see evaluate()
        self._build()

    # -- speed programme -------------------------------------------------------------------
    @staticmethod
    def speed(t, p):
        """Ω(t) = Ω₀ + Ω̇ t (rad/s).

        Parameters
        ----------
        t : float or casadi.SX
            time (s).
        p : sequence of 2
            (Ω₀ (rad/s), Ω̇ (rad/s²)).

        Returns
        -------
        float or casadi.SX
        """
        return p[0] + p[1] * t

    @staticmethod
    def angle(t, p):
        """φ(t) = Ω₀ t + ½ Ω̇ t² (rad).

        Parameters
        ----------
        t : float or casadi.SX
            time (s).
        p : sequence of 2
            (Ω₀ (rad/s), Ω̇ (rad/s²)).

        Returns
        -------
        float or casadi.SX
        """
        return p[0] * t + 0.5 * p[1] * t**2

    def unbalance(self, t, p):
        """F_u(φ, Ω, Ω̇) from the generated disc code, as an SX vector of length n."""
        F = ca.SX.zeros(self.n)
        discs = {d.node: d for d in self.rotor.discs}
        phi, Omega, Omega_dot = self.angle(t, p), self.speed(t, p), p[1]
        for u in self.rotor.unbalances:
            d = discs[u.node]
            f = rigid_disc.F(d.mass, d.J_d, d.J_p, u.me / d.mass, u.phase, 0.0, 0.0, phi, Omega, Omega_dot)
            i = DOFS_PER_NODE * u.node
            F[i : i + DOFS_PER_NODE] += f
        return F

    def _build(self):
        n, m = self.n, self.m
        q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
        t, p = ca.SX.sym("t"), ca.SX.sym("p", 2)
        y, yd, ydd = ca.SX.sym("y", m), ca.SX.sym("yd", m), ca.SX.sym("ydd", m)
        Omega, phi = self.speed(t, p), self.angle(t, p)
        self.n_speed_factors = sum(e.model.n_speed_factors for e in self.elements)
        factors = ca.SX.sym("speed_factors", self.n_speed_factors)
        names = ["y", "yd", "ydd", "t", "p"]
        for given in (False, True):
            f_nl = ca.SX.zeros(m)
            limits, j, start = [], 0, 0
            for e in self.elements:
                sl, count = slice(start, start + len(e.dofs)), e.model.n_speed_factors
                start += len(e.dofs)
                # given: the factors computed once for the run; else each force computes its own from Omega
                own = factors[j : j + count] if given and count else None
                j += count
                out = e.model.call(e.function, *(_relative(z[sl]) for z in (y, yd, ydd)), phi, Omega, own)
                # on a support: F on the node, its reaction −F on the support
                f_nl[sl] = -out["F"] if len(e.dofs) == 2 else ca.vertcat(-out["F"], out["F"])
                if e.limit:
                    limits.append(out[e.limit])
            limits = ca.vertcat(*limits) if limits else ca.SX.zeros(0)
            if given:
                self.nonlinear_given = ca.Function("nonlinear_given", [y, yd, ydd, t, p, factors], [f_nl, limits],
                                                   names + ["speed_factors"], ["f", "limits"])
            else:
                self.nonlinear = ca.Function("nonlinear", [y, yd, ydd, t, p], [f_nl, limits], names, ["f", "limits"])
        self.external = ca.Function("external", [t, p], [ca.DM(self.F_gravity) + self.unbalance(t, p)], ["t", "p"], ["F"])
        lin = (
            ca.mtimes(ca.DM(self.M), qdd)
            + ca.mtimes(ca.DM(self.C) + Omega * ca.DM(self.G), qd)
            + ca.mtimes(ca.DM(self.K) + p[1] * ca.DM(self.K_Omega_dot), q)
        )
        S = self.S.tolist()
        fnl_full = ca.SX.zeros(n)
        if m:
            fy = self.nonlinear(q[S], qd[S], qdd[S], t, p)[0]
            for k, i in enumerate(S):
                fnl_full[i] += fy[k]
        r = lin - self.external(t, p) + fnl_full
        self.residual = ca.Function("residual", [q, qd, qdd, t, p], [r], ["q", "qd", "qdd", "t", "p"], ["r"])

    def evaluate(self, function, *args):
        """``function(*args)`` on NumPy inputs, as NumPy outputs, through a cached BufferedCall.

        None of CasADi's DM conversions (a few hundred µs a call), for the functions a run calls at its start.

        Parameters
        ----------
        function : casadi.Function
        *args : ndarray
            its inputs.

        Returns
        -------
        list of ndarray
            its outputs, in their shapes.
        """
        entry = self._buffered.get(id(function))
        if entry is None or entry[0] is not function:
            entry = self._buffered[id(function)] = (function, buffered(function))
        return entry[1](*args)

    def speed_factors(self, speed):
        """The forces' speed factors (the seals' K0, D0, m_g) at ``speed``, one after the other.

        Parameters
        ----------
        speed : float
            rotor speed (rad/s).

        Returns
        -------
        ndarray of shape (n_speed_factors,)
        """
        return np.array([float(x) for e in self.elements for x in e.model.speed_factors(float(speed))])

    def effective_mass(self, q, qd, t, p):
        """∂r/∂q̈ = M + Sᵀ ∂f/∂ÿ S: the seals' inertia added to M (r is affine in q̈).

        Only the m × m Jacobian of the nonlinear forces is differentiated (built once), not r.

        Parameters
        ----------
        q, qd : array_like of shape (n,)
            coordinates (m, rad) and their rates (m/s, rad/s).
        t : float
            time (s).
        p : array_like of shape (2,)
            (Ω₀ (rad/s), Ω̇ (rad/s²)).

        Returns
        -------
        ndarray of shape (n, n)
            (kg).
        """
        if self._mass_jacobian is None:
            m = self.m
            y, yd, ydd = ca.SX.sym("y", m), ca.SX.sym("yd", m), ca.SX.sym("ydd", m)
            t_, p_ = ca.SX.sym("t"), ca.SX.sym("p", 2)
            f = self.nonlinear(y, yd, ydd, t_, p_)[0]
            jac = ca.substitute(ca.jacobian(f, ydd), ydd, ca.SX.zeros(m))
            self._mass_jacobian = ca.Function("nonlinear_jac_ydd", [y, yd, t_, p_], [jac],
                                              ["y", "yd", "t", "p"], ["df_dydd"])
        M = self.M.copy()
        if self.m:
            S = self.S
            q, qd = np.asarray(q, float), np.asarray(qd, float)
            select = np.eye(self.n)[S]  # (m, n): y = select q; two elements may share a node
            M += select.T @ self.evaluate(self._mass_jacobian, q[S], qd[S], t, p)[0] @ select
        return M

    def residual_jacobians(self):
        """casadi.Functions ``residual_jac_q``, ``residual_jac_qd``, ``residual_jac_qdd`` (AD), built once."""
        if self._jacobians is None:
            self._jacobians = self._build_jacobians()
        return self._jacobians

    def _build_jacobians(self):
        q, qd, qdd = (self.residual.sx_in(i) for i in range(3))
        t, p = self.residual.sx_in(3), self.residual.sx_in(4)
        r = self.residual(q, qd, qdd, t, p)
        args, names = [q, qd, qdd, t, p], ["q", "qd", "qdd", "t", "p"]
        return {
            f"residual_jac_{w}": ca.Function(f"residual_jac_{w}", args, [ca.jacobian(r, v)], names, [f"dr_d{w}"])
            for w, v in (("q", q), ("qd", qd), ("qdd", qdd))
        }

    def static_equilibrium(self, speed=0.0, tol=1e-10, max_iter=50, guess=None):
        """q with K q + F_nl(q) = F_g at ``speed``: :func:`rotorgen.runtime.system.static.static_equilibrium`.

        Parameters
        ----------
        speed : float, optional
            rotor speed (rad/s); default 0.
        tol, max_iter, guess : optional
            as there (defaults 1e-10, 50, None).

        Returns
        -------
        ndarray of shape (n,)
            q (m, rad).
        """
        return static.static_equilibrium(self, speed, tol, max_iter, guess)
