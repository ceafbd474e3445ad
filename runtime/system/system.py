"""The CasADi system of a rotor: its residual and Jacobians, built once per model.

    r(q, q̇, q̈, t, p) = M q̈ + (C + C_b + Ω G) q̇ + (K + K_b + Ω̇ K_Omega_dot) q − F_g − F_u(φ, Ω, Ω̇) − F_nl

with the speed programme Ω(t) = Ω₀ + Ω̇ t and spin angle φ(t) = Ω₀ t + ½ Ω̇ t² (``p = (Ω₀, Ω̇)``,
rad/s and rad/s²; Ω̇ = 0 is a constant speed).  ``F_u`` is the discs' unbalance force from the
generated disc code (paper Eq. 4 at constant speed, with its Ω̇ terms in a run-up); ``F_nl`` the
seals (Eq. 11, its inertia −m_g(e) ẍ kept in the residual as a state-dependent mass) and the
Hertzian ball bearings (Eqs. 14–17); linear bearings are in ``C_b, K_b``.

The nonlinear forces act on few coordinates, the ``y = S q`` (v and w of each nonlinear
element's node): the integrators use that to solve each step by Newton on the linear part's
fixed factorisation plus an m×m system (see :mod:`rotorgen.runtime.transient.integrate`).
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from rotorgen.generated import rigid_disc

from rotorgen.runtime.system.assembly import Assembly, assemble
from rotorgen.runtime.errors import EquilibriumError, ModelError
from rotorgen.runtime.model.rotor import DOF_NAMES, DOFS_PER_NODE, BallBearing, LinearBearing, Rotor


@dataclass(frozen=True)
class NonlinearElement:
    """A nonlinear force on (v, w) of one node.

    ``kind`` "seal" or "ball_bearing"; ``node``; ``dofs`` the two global indices (v, w);
    ``function`` the named casadi.Function; ``limit`` the name of its output that must stay
    positive (the seal's ``gap`` = 1 − e, a ball bearing's ``margin`` = 1 − max δ_j / max_deflection),
    or None; for a seal, ``given`` the same force with its speed's factors as an input
    (:func:`rotorgen.runtime.forces.seal.given_force_function`); ``model`` the Seal or BallBearing.
    """

    kind: str
    node: int
    dofs: tuple
    function: ca.Function
    limit: object = None
    given: ca.Function = None
    model: object = None


def _nonlinear_elements(rotor):
    out = []
    for k, s in enumerate(rotor.seals):
        from rotorgen.runtime.forces import seal

        out.append(NonlinearElement("seal", s.node, (4 * s.node, 4 * s.node + 1), seal.force_function(s, f"{k}"), "gap",
                                    seal.given_force_function(s, f"{k}"), s))
    for k, b in enumerate(rotor.bearings):
        if isinstance(b, BallBearing):
            from rotorgen.runtime.forces import ball_bearing

            out.append(NonlinearElement("ball_bearing", b.node, (4 * b.node, 4 * b.node + 1), ball_bearing.force_function(b, f"{k}"),
                                        "margin" if b.max_deflection else None, model=b))
    return out


class System:
    """The rotor's equations as CasADi functions (see the module docstring).

    Attributes
    ----------
    rotor, assembly : the model and its linear matrices
    n : number of coordinates
    M, C, G, K, K_Omega_dot : NumPy (n, n); C and K include the linear bearings
    elements : list of NonlinearElement
    S : indices of the nonlinear coordinates y = q[S], shape (m,)
    residual : casadi.Function ``residual(q, qd, qdd, t, p) -> r``
    nonlinear : casadi.Function ``nonlinear(y, yd, ydd, t, p) -> (f, limits)``: −F_nl on y and the
        elements' limit values (all must stay > 0)
    nonlinear_given : the same with a sixth input ``speed_factors`` (``n_speed_factors``,): the seals'
        factors at the speed (:meth:`speed_factors`), for constant-speed runs that compute them once
    """

    def __init__(self, rotor: Rotor, assembly: Assembly = None):
        self.rotor = rotor
        self.assembly = assembly or assemble(rotor)
        a = self.assembly
        self.n = n = rotor.n_dofs
        tabulated = [b for b in rotor.bearings if isinstance(b, LinearBearing) and b.speeds is not None]
        if tabulated:
            raise ModelError(
                f"bearing at node {tabulated[0].node}: speed-tabulated linear bearings are not supported in the "
                "transient yet; give constant coefficients"
            )
        Kb, Cb = np.zeros((n, n)), np.zeros((n, n))
        for b in rotor.bearings:
            if isinstance(b, LinearBearing):
                i = DOFS_PER_NODE * b.node
                Kb[i : i + 2, i : i + 2] += np.asarray(b.K, float)
                Cb[i : i + 2, i : i + 2] += np.asarray(b.C, float)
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
        """Ω(t) = Ω₀ + Ω̇ t (rad/s)."""
        return p[0] + p[1] * t

    @staticmethod
    def angle(t, p):
        """φ(t) = Ω₀ t + ½ Ω̇ t² (rad)."""
        return p[0] * t + 0.5 * p[1] * t**2

    def _unbalance(self, t, p):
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
        self.n_speed_factors = 3 * sum(e.kind == "seal" for e in self.elements)
        factors = ca.SX.sym("speed_factors", self.n_speed_factors)
        names = ["y", "yd", "ydd", "t", "p"]
        for given in (False, True):
            f_nl = ca.SX.zeros(m)
            limits, j = [], 0
            for k, e in enumerate(self.elements):
                sl = slice(2 * k, 2 * k + 2)
                if e.kind == "seal" and given:
                    out = e.given(x=y[sl], xd=yd[sl], xdd=ydd[sl], Omega=Omega, speed_factors=factors[j : j + 3])
                    j += 3
                elif e.kind == "seal":
                    out = e.function(x=y[sl], xd=yd[sl], xdd=ydd[sl], Omega=Omega)
                else:
                    out = e.function(x=y[sl], xd=yd[sl], phi=phi)
                f_nl[sl] = -out["F"]
                if e.limit:
                    limits.append(out[e.limit])
            limits = ca.vertcat(*limits) if limits else ca.SX.zeros(0)
            if given:
                self.nonlinear_given = ca.Function("nonlinear_given", [y, yd, ydd, t, p, factors], [f_nl, limits],
                                                   names + ["speed_factors"], ["f", "limits"])
            else:
                self.nonlinear = ca.Function("nonlinear", [y, yd, ydd, t, p], [f_nl, limits], names, ["f", "limits"])
        self.external = ca.Function("external", [t, p], [ca.DM(self.F_gravity) + self._unbalance(t, p)], ["t", "p"], ["F"])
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
        """``function(*args)`` on NumPy inputs, as NumPy outputs, through a cached BufferedCall: none of
        CasADi's DM conversions (a few hundred µs a call), for the functions a run calls at its start."""
        entry = self._buffered.get(id(function))
        if entry is None or entry[0] is not function:
            from rotorgen.runtime.compile import buffered

            entry = self._buffered[id(function)] = (function, buffered(function))
        return entry[1](*args)

    def speed_factors(self, speed):
        """The seals' factors (K0, D0, m_g) at ``speed`` (rad/s), one after the other: NumPy (n_speed_factors,)."""
        from rotorgen.runtime.forces import seal

        return np.array([float(x) for e in self.elements if e.kind == "seal"
                         for x in seal.speed_coefficients(e.model, float(speed))])

    def effective_mass(self, q, qd, t, p):
        """∂r/∂q̈ = M + Sᵀ ∂f/∂ÿ S (NumPy (n, n), kg): the seals' inertia added to M (r is affine in q̈).

        Only the m × m Jacobian of the nonlinear forces is differentiated (built once), not r.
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
        """q with K q + F_nl(q) = F_g: the rotor under gravity alone at ``speed`` (rad/s), q̇ = q̈ = 0.

        The unbalance is left out and the balls stand at φ = 0; the seal's coefficients are those of
        ``speed`` (the paper's closure has none at rest: its axial velocity is ω R_g, ModelError).
        Newton with the AD Jacobian from ``guess`` (default :func:`linear_guess`: the linear model's
        deflection, ball bearings at their linear stiffness and in contact), each step shortened so that
        it stays inside the clearances (:meth:`_StaticProblem.longest_step`) and then halved until the
        residual decreases.  Should that not converge in half of ``max_iter``, the same Newton follows
        the homotopy from the linear model to this one, r_s(q) = (1 − s) A (q − q_lin) + s r(q) with A
        the linear model's stiffness and q_lin its solution, in steps of s from 0 to 1 (halved where one
        fails).  Converged when ‖r‖∞ <= ``tol`` × the force scale (the largest gravity load, at least
        1 N) plus the round-off of K q; ``max_iter`` Newton iterations in all.

        Raises EquilibriumError naming the speed, the residual, the tolerance and the coordinate (node,
        and what is there) where the residual is largest.
        """
        problem = _StaticProblem(self, float(speed), tol)
        q_lin, A = _linear_model(self)
        start = q_lin if guess is None else np.asarray(guess, float)
        # The direct Newton gets half the iterations (from a good start it needs fewer than ten), the
        # homotopy the rest.
        q, _ = problem.newton(problem.residual, _inside_seals(self, start), max(1, max_iter // 2))
        if q is not None:
            return q
        budget = max_iter - max(1, max_iter // 2)
        s, ds, q = 0.0, 0.25, q_lin
        while s < 1 and budget > 0:
            target = min(1.0, s + ds)

            def blended(x, s=target):
                r, J = problem.residual(x)
                return (1 - s) * A @ (x - q_lin) + s * r, (1 - s) * A + s * J

            found, budget = problem.newton(blended, q, budget, final=target == 1)
            if found is not None:
                s, q, ds = target, found, min(2 * ds, 0.5)
            elif ds > 1 / 64:
                ds /= 2
            else:
                break
        if s == 1:
            return q
        raise problem.failure(max_iter)


def _linear_bearings(system):
    """(K_b, preload): the ball bearings' linear stiffness k I (``linear_stiffness``, or C_b √r0 where none is
    given) on their (v, w) as an (n, n) matrix, and (index of v, k, clearance r0) of each ball bearing."""
    n = system.n
    Kb, preload = np.zeros((n, n)), []
    for b in system.rotor.bearings:
        if isinstance(b, BallBearing):
            k = b.linear_stiffness if b.linear_stiffness is not None else b.contact_stiffness * np.sqrt(max(b.clearance, 1e-6))
            i = DOFS_PER_NODE * b.node
            Kb[i : i + 2, i : i + 2] += k * np.eye(2)
            preload.append((i, k, b.clearance))
    return Kb, preload


def linear_guess(system):
    """A start for Newton: the linear model's deflection under gravity (ball bearings at their linear
    stiffness, or at C_b √r0 if none is given), with each ball bearing's journal moved on by its clearance
    r0 in the direction it deflects (so that its balls are in contact, where the Hertz force has a
    stiffness), scaled back inside the seals' clearances."""
    return _linear_model(system)[0]


def _linear_model(system):
    """(:func:`linear_guess`, the linear model's stiffness K + K_b as a scipy.sparse matrix)."""
    Kb, preload = _linear_bearings(system)
    K = scipy.sparse.csc_matrix(system.K + Kb)
    guess = _solve(K, system.F_gravity)
    # The bearing force −k (x − r0 d), d the direction of the first solution's deflection: one more linear solve.
    F = system.F_gravity.copy()
    for i, k, r0 in preload:
        x = guess[i : i + 2]
        if np.hypot(*x) > 0:
            F[i : i + 2] += k * r0 * x / np.hypot(*x)
    return _inside_seals(system, _solve(K, F)), K


def _inside_seals(system, q):
    """q scaled back so that every seal is at most half-way to its clearance (where its force is defined)."""
    worst = max([np.hypot(*q[DOFS_PER_NODE * s.node : DOFS_PER_NODE * s.node + 2]) / s.clearance
                 for s in system.rotor.seals], default=0.0)
    return q * (0.5 / worst) if worst > 0.5 else q


def _solve(A, b):
    """x with A x = b, A a scipy.sparse matrix (a shaft's matrices are banded): by sparse LU, or by least
    squares where A is singular (a rotor on no bearing)."""
    try:
        return scipy.sparse.linalg.splu(scipy.sparse.csc_matrix(A)).solve(b)
    except RuntimeError:  # SuperLU: the matrix is exactly singular
        return np.linalg.lstsq(A.toarray(), b, rcond=None)[0]


class _StaticProblem:
    """r(q) = K q + Sᵀ f(S q) − F_g at rest (ẏ = ÿ = 0, t = 0) and a speed, with its Jacobian, and the damped
    Newton of :meth:`System.static_equilibrium`."""

    #: A step takes a seal at most this share of the way from its eccentricity to its clearance (e = 1).
    TO_WALL = 0.9

    def __init__(self, system, speed, tol):
        system.speed_factors(speed)  # a seal undefined at this speed says so (ModelError) before any evaluation
        self.system, self.speed, self.p = system, speed, np.array([speed, 0.0])
        scale = max(1.0, float(np.abs(system.F_gravity).max()))
        self.tol, self.loose = tol * scale, np.sqrt(tol) * scale
        # (m, n): y = select q (two elements may share a node); K and |K| sparse: a shaft's are banded
        self.select = scipy.sparse.csr_matrix(np.eye(system.n)[system.S])
        self.K, self.K_abs = scipy.sparse.csr_matrix(system.K), scipy.sparse.csr_matrix(np.abs(system.K))
        if system._static_force is None:
            m = system.m
            y, p, zero = ca.SX.sym("y", m), ca.SX.sym("p", 2), ca.SX.zeros(m)
            f = system.nonlinear(y, zero, zero, 0, p)[0]
            system._static_force = ca.Function("static_force", [y, p], [f, ca.jacobian(f, y)], ["y", "p"], ["f", "df_dy"])
        self.seals = [(DOFS_PER_NODE * s.node, s.clearance) for s in system.rotor.seals]
        self.balls = [(DOFS_PER_NODE * b.node, b.clearance) for b in system.rotor.bearings if isinstance(b, BallBearing)]
        self.iterations, self.last = 0, None

    def residual(self, q):
        """(r, ∂r/∂q) at q (NumPy (n,) and scipy.sparse (n, n); N, N/m)."""
        s = self.system
        r, J = self.K @ q - s.F_gravity, self.K
        if s.m:
            f, D = s.evaluate(s._static_force, q[s.S], self.p)
            r = r + self.select.T @ f.ravel()
            J = J + self.select.T @ scipy.sparse.csr_matrix(D) @ self.select
        return r, J

    def tolerance(self, q):
        """tol × the force scale plus the round-off of K q (64 ε Σ |K_ij q_j|, which grows with the mesh's stiffness)."""
        return self.tol + 64 * np.finfo(float).eps * float((self.K_abs @ np.abs(q)).max())

    def longest_step(self, q, dq):
        """The largest α <= 1 for q + α dq: no seal more than TO_WALL of the way from its eccentricity to
        its clearance (where its force is undefined), no ball bearing's journal moved by more than its
        radial clearance (within which its balls come into or out of contact)."""
        alpha = 1.0
        for i, c in self.seals:
            x, d = q[i : i + 2], dq[i : i + 2]
            reach = (np.hypot(*x) + self.TO_WALL * (c - np.hypot(*x)))  # the radius the step may reach
            a, b, e = d @ d, 2 * x @ d, x @ x - reach**2  # |x + α d|² = reach² (e < 0: one positive root)
            if a > 0:
                alpha = min(alpha, (-b + np.sqrt(b * b - 4 * a * e)) / (2 * a))
        for i, c in self.balls:
            moved = np.hypot(*dq[i : i + 2])
            if c > 0 and moved > c:
                alpha = min(alpha, c / moved)
        return alpha

    def newton(self, equations, q, budget, final=True):
        """Damped Newton on ``equations(q) -> (r, J)`` from q within ``budget`` iterations: (the root or None,
        the iterations left).  A root of the final equations must meet the tolerance, an intermediate one
        (a step of the homotopy) only √tol of the force scale."""
        r, J = equations(q)
        norm = np.abs(r).max()
        while budget > 0:
            if norm <= (self.tolerance(q) if final else self.loose):
                self.last = q
                return q, budget
            budget -= 1
            self.iterations += 1
            dq = _solve(J, -r)
            alpha = self.longest_step(q, dq)
            # halved until ‖r‖ decreases enough (Armijo on ½‖r‖₂², whose slope along dq is −‖r‖₂²)
            for _ in range(40):
                rt, Jt = equations(q + alpha * dq)
                if np.all(np.isfinite(rt)) and rt @ rt <= (1 - 1e-4 * alpha) * (r @ r):
                    break
                alpha /= 2
            else:
                break
            q, r, J, norm = q + alpha * dq, rt, Jt, np.abs(rt).max()
        self.last = q
        return (q, budget) if norm <= (self.tolerance(q) if final else self.loose) else (None, budget)

    def failure(self, max_iter):
        """EquilibriumError at the last iterate: the speed, the residual, the tolerance and where it is largest."""
        q = self.last
        r = self.residual(q)[0]
        norm = float(np.abs(r).max())
        i = int(np.argmax(np.abs(r)))
        node = i // DOFS_PER_NODE
        rotor = self.system.rotor
        there = [f"{kind} '{x.name}'" if x.name else kind
                 for kind, xs in (("seal", rotor.seals), ("bearing", rotor.bearings), ("disc", rotor.discs))
                 for x in xs if x.node == node]
        return EquilibriumError(
            f"static equilibrium under gravity at {self.speed:.6g} rad/s ({self.speed * 30 / np.pi:.6g} rpm): "
            f"Newton did not converge in {self.iterations} iterations (max_iter = {max_iter}): residual "
            f"{norm:.3e} N, tolerance {self.tolerance(q):.3e} N; largest at node {node} ({DOF_NAMES[i % DOFS_PER_NODE]}"
            f"{', ' + ', '.join(there) if there else ', the shaft'}: {r[i]:.3e} N)"
        )
