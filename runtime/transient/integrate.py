"""Implicit time integration of the rotor: Houbolt, Newmark (average acceleration), HHT-α, SDIRK4.

Every scheme writes the step's unknown displacement q_{n+1} with affine maps
``v_{n+1} = c_v q_{n+1} + v₀``, ``a_{n+1} = c_a q_{n+1} + a₀`` from the history, and solves

    R(q) = (1 + α) r(q, v, a, t_{n+1}) − α M a − α g_n = 0,      g = r − M q̈,

(α = 0: Newmark, Houbolt; HHT-α, Hilber, Hughes & Taylor 1977, with α ∈ [−1/3, 0],
β = (1 − α)²/4, γ = (1 − 2α)/2).  R is affine in q except for the nonlinear forces f, which act on
the m coordinates y = S q:  R(q) = R_lin(q) + (1 + α) Sᵀ f(y), with the constant Jacobian
J_lin = c_a M + (1 + α)(K + Ω̇ K_Omega_dot + c_v (C + Ω G)) of R_lin.

**Condensed Newton.**  J_lin is factorised once per speed (banded LU: a shaft's matrices couple
neighbouring nodes only).  Each step solves the linear part once, q_lin = q_p − J_lin⁻¹ R_lin(q_p)
from any q_p, and then R(q) = 0 is the m-dimensional problem

    g(y) = y − S q_lin + (1 + α) W f(y) = 0,    W = S P,   P = J_lin⁻¹ Sᵀ,

solved by Newton with f's exact Jacobian D (CasADi's AD); q = q_lin − (1 + α) P c with c the
linearised force of the last iteration, f(y_{k−1}) + D (y_k − y_{k−1}).  These are exactly the
iterates of Newton's method on R(q) in all n coordinates with the Jacobian J_lin + (1 + α) Sᵀ D S
(the Sherman–Morrison–Woodbury identity), at the cost of one n-dimensional solve per step.  The
residual of the iterate is R(q_k) = (1 + α) Sᵀ (f(y_k) − c) up to the round-off of the linear solve
(which the tolerance's floor term allows for), so its norm is known without evaluating R in full.

**Predictor.**  Newton starts from the solution of the step with f replaced by its linearisation
at the previous step (its value there and the Jacobian of its last Newton iteration, in y, ẏ and
ÿ, carried from step to step in the "linearisation" A).  That start is far better than the
constant-acceleration guess q_n + h v_n + h²/2 a_n; on the turbocharger most steps then meet the
tolerance after 1 (15,000 rpm, h = 6.25 µs) or 2 (1000 rpm, h = 0.1 ms) iterations.

**Adaptive iteration count, inside the compiled code.**  After ``first_check`` iterations (1 or 2,
chosen by :func:`run` for each block from what the last block's steps needed) the step compares the
residual with the tolerance, and after each further iteration again, taking another only while it is
above (a CasADi ``if_else`` with short-circuit: the branch not taken is not evaluated), up to
``newton_iterations``.  Each step reports its final residual, the smallest limit value (the seals'
1 − e), ‖q_n‖∞, the iterations it took and those it needed; a block of steps is one call of a compiled
chain of the step, which gets the speed-dependent data (the factorisation, P and, at constant speed,
the seals' factors K0, D0, m_g of Eq. 12, computed once) as an input shared by all steps, and writes
its states straight into the run's trajectory array.

**Speed ramps.**  Under Ω̇ ≠ 0 the seals' factors follow Ω(t) inside the force, and the
factorisation is that of the block's middle speed, so the linear part is solved inexactly: each
iteration then re-evaluates R_lin at the new iterate and re-solves (the full-space Newton iteration
with an approximate J_lin), and the residual is R(q) evaluated in full.

**SDIRK4** (``Scheme("sdirk")``): the 5-stage singly diagonally implicit Runge–Kutta method of
Hairer & Wanner, *Solving Ordinary Differential Equations II* (2nd ed., Springer 1996), §IV.6,
Eq. (6.16): order 4, L-stable, stiffly accurate, diagonal γ = 1/4 (Butcher matrix ``SDIRK_A``,
nodes ``SDIRK_C``), applied to the second-order system in the form (q, v)' = (v, a) with
r(q, v, a, t) = 0.  Stage i solves r(Q_i, V_i, A_i, t_n + c_i h) = 0 for

    Q_i = q̂_i + γ h V_i,   V_i = v̂_i + γ h A_i,   q̂_i = q_n + h Σ_{j<i} a_ij V_j,   v̂_i = v_n + h Σ_{j<i} a_ij A_j,

which is a Newmark-like step with the affine maps V_i = c_v Q_i + v₀, A_i = c_a Q_i + a₀,
c_v = 1/(γh), c_a = 1/(γh)²: the same condensed Newton, predictor and adaptive iteration count, with
one J_lin = c_a M + K + c_v (C + Ω G) for all five stages (factorised once per speed).  The
linearisation A is carried from stage to stage; each stage starts from the last one's
acceleration.  The step ends at the last stage (c_5 = 1, b = the last row of the Butcher matrix):
q_{n+1}, v_{n+1}, a_{n+1} = Q_5, V_5, A_5.  Its diag holds the largest stage residual, the
iterations of all five stages and the most any one needed; ``newton_iterations`` is per stage (run's
default 6).
On the turbocharger, whose Hertz contacts are only C¹ (the observed order there is 1.5–2.5, not 4),
SDIRK4 meets Newmark's accuracy of the disc vibration with a tenth of the steps (h = 1 ms against
0.1 ms at 1000 rpm), at 5–7 Newmark steps' operations a step: 1.9–2.5 times faster with its stages'
Newton tolerance at rtol = 1e-5 (benchmarks/RESULTS_transient.md; at these steps, whose error is ~1e-3
of the swing, run's default 1e-8 moves the trajectory by only ~1e-6 of it and costs 10–25 %).  Radau
IIA of order 5 needs as few steps there, but its cheap simplified Newton (one Jacobian a step, the
stages decoupled by diagonalising the Butcher matrix, Hairer & Wanner II §IV.8) does not converge on
the Hertz contacts at those steps, and the exact Newton on the coupled stages (3m coordinates) costs
more a step than SDIRK4's five m-dimensional ones.

Houbolt (1950): a_{n+1} = (2q_{n+1} − 5q_n + 4q_{n−1} − q_{n−2})/h²,
v_{n+1} = (11q_{n+1} − 18q_n + 9q_{n−1} − 2q_{n−2})/(6h); its first two steps, which lack the
history, are taken by Newmark's average-acceleration rule (second order, like Houbolt), from
the initial state with a₀ from the equation of motion; their rows of the history hold that rule's
velocity and acceleration, the later rows Houbolt's.
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from rotorgen.runtime.compile import BufferedCall
from rotorgen.runtime.errors import IntegrationError
from rotorgen.runtime.interrupts import reason
from rotorgen.runtime.system.system import System

SCHEMES = ("newmark", "hht", "houbolt", "sdirk")
# SDIRK4 of Hairer & Wanner, *Solving ODEs II*, §IV.6, Eq. (6.16): 5 stages, order 4, L-stable,
# stiffly accurate (its last stage is the step's end), every diagonal entry γ = 1/4.
SDIRK_GAMMA = 0.25
SDIRK_A = np.array([[1 / 4, 0, 0, 0, 0],
                    [1 / 2, 1 / 4, 0, 0, 0],
                    [17 / 50, -1 / 25, 1 / 4, 0, 0],
                    [371 / 1360, -137 / 2720, 15 / 544, 1 / 4, 0],
                    [25 / 24, -49 / 48, 125 / 16, -85 / 12, 1 / 4]])
SDIRK_C = SDIRK_A.sum(axis=1)  # the stages' times, in steps: 1/4, 3/4, 11/20, 1/2, 1
# Inner chain length of a block: a block of N steps is N / BASE calls of a chain of BASE steps,
# so that the generated code stays small while every step shares the block's inputs.
BASE = 25
_SX = {"cse": True}  # common subexpressions (the balls' sin θ, cos θ) computed once per function


@dataclass(frozen=True)
class Scheme:
    """A time-integration scheme: ``name`` (one of ``SCHEMES``) and, for HHT, ``alpha`` (−1/3 <= α <= 0)."""

    name: str = "newmark"
    alpha: float = 0.0

    def __post_init__(self):
        if self.name not in SCHEMES:
            raise ValueError(f"scheme {self.name!r}: allowed are {', '.join(SCHEMES)}")
        if self.name == "hht" and not -1 / 3 <= self.alpha <= 0:
            raise ValueError(f"scheme hht: alpha = {self.alpha}; allowed is -1/3 <= alpha <= 0")
        if self.name != "hht" and self.alpha != 0:
            raise ValueError(f"scheme {self.name}: alpha is only for 'hht'")

    @property
    def beta(self):
        return (1 - self.alpha) ** 2 / 4

    @property
    def gamma(self):
        return (1 - 2 * self.alpha) / 2

    def coefficients(self, h):
        """(c_v, c_a): ∂v_{n+1}/∂q_{n+1} and ∂a_{n+1}/∂q_{n+1} for the step h (for SDIRK, of a stage:
        V_i = (Q_i − q̂_i)/(γ h), A_i = (V_i − v̂_i)/(γ h))."""
        if self.name == "houbolt":
            return 11 / (6 * h), 2 / h**2
        if self.name == "sdirk":
            return 1 / (SDIRK_GAMMA * h), 1 / (SDIRK_GAMMA * h) ** 2
        return self.gamma / (self.beta * h), 1 / (self.beta * h**2)


def bandwidth(system):
    """Largest |i − j| over the nonzeros of M, C, G, K, K_Omega_dot: the half-bandwidth of J_lin."""
    pattern = sum(np.abs(A) for A in (system.M, system.C, system.G, system.K, system.K_Omega_dot)) != 0
    i, j = np.nonzero(pattern)
    return int(np.abs(i - j).max()) if len(i) else 0


def band_lu(J, b):
    """LU factors of the band matrix J (half-bandwidth b) without pivoting, as (L_band, U_band).

    ``L_band[i, k]`` = L[i, i − b + k] (unit lower factor, zero where i − b + k < 0), shape (n, b);
    ``U_band[i, k]`` = U[i, i + k] (zero past the end), shape (n, b + 1), with the inverse of the
    pivot U[i, i] in column 0.  Without pivoting the factors keep J's band.  That is stable for the
    schemes' J_lin, whose symmetric part c_a M + (1 + α)(K + c_v C) dominates its skew part
    (1 + α) c_v Ω G (Golub & Van Loan, *Matrix Computations*, §4.4); the backward error is checked.
    """
    n = len(J)
    A = np.array(J, float)
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero pivot shows as a non-finite error below
        for k in range(n - 1):
            end = min(n, k + b + 1)
            A[k + 1 : end, k] /= A[k, k]
            A[k + 1 : end, k + 1 : end] -= np.outer(A[k + 1 : end, k], A[k, k + 1 : end])
        L, U = np.tril(A, -1) + np.eye(n), np.triu(A)
        error = np.abs(L @ U - J).max() / np.abs(J).max()
    if not np.isfinite(error) or error > 1e-10:
        raise IntegrationError(f"the step's linear Jacobian J_lin has no stable LU factorisation without pivoting "
                               f"(backward error {error:.1e}, allowed 1e-10); reduce the step h")
    Lb, Ub = np.zeros((n, b)), np.zeros((n, b + 1))
    for i in range(n):
        for k in range(b):
            if i - b + k >= 0:
                Lb[i, k] = A[i, i - b + k]
        for k in range(b + 1):
            if i + k < n:
                Ub[i, k] = A[i, i + k]
        Ub[i, 0] = 1 / A[i, i]
    return Lb, Ub


def _band_solve(Lb, Ub, r, b):
    """x with L U x = r from :func:`band_lu`'s factors (SX element accessors Lb(i, k), Ub(i, k))."""
    n = r.numel()
    z = []
    for i in range(n):
        s = r[i]
        for j in range(max(0, i - b), i):
            s = s - Lb(i, j - i + b) * z[j]
        z.append(s)
    x = [None] * n
    for i in reversed(range(n)):
        s = z[i]
        for j in range(i + 1, min(n, i + b + 1)):
            s = s - Ub(i, j - i) * x[j]
        x[i] = s * Ub(i, 0)
    return ca.vertcat(*x)


def _lu(A):
    """LU of the small SX matrix A without pivoting (it is I + W D, close to the identity): packed,
    unit L below the diagonal, U above it, the pivots' inverses on it."""
    m = A.shape[0]
    a = [[A[i, j] for j in range(m)] for i in range(m)]
    for k in range(m):
        a[k][k] = 1 / a[k][k]
        for i in range(k + 1, m):
            a[i][k] = a[i][k] * a[k][k]
            for j in range(k + 1, m):
                a[i][j] = a[i][j] - a[i][k] * a[k][j]
    return ca.vertcat(*[ca.horzcat(*row) for row in a])


def _lu_solve(lu, r):
    """x with L U x = r from :func:`_lu`'s packed factors: the band solve with the full band."""
    b = r.numel() - 1
    return _band_solve(lambda i, k: lu[i, i - b + k], lambda i, k: lu[i, i + k], r, b)


class _Layout:
    """Named slices of a flat vector: ``layout.unpack(v)`` -> dict of SX (reshaped, column-major)."""

    def __init__(self, **shapes):
        self.shapes, self.offsets, k = shapes, {}, 0
        for name, shape in shapes.items():
            self.offsets[name] = k
            k += int(np.prod(shape))
        self.size = k

    def unpack(self, v):
        out = {}
        for name, shape in self.shapes.items():
            k = self.offsets[name]
            part = v[k : k + int(np.prod(shape))]
            out[name] = ca.reshape(part, *shape) if len(shape) == 2 else part
        return out

    def pack(self, **parts):
        return ca.vertcat(*[ca.vec(parts[name]) for name in self.shapes])


class Stepper:
    """The compiled step and block functions of one system, scheme, step size and kind of speed programme.

    Inputs of every function (all numbers, so that one compiled function serves every speed):

    - ``X``: the state, (q, v, a) for Newmark, HHT and SDIRK and (q_n, q_{n−1}, q_{n−2}) for Houbolt, (3n,);
    - ``A``: the linearisation of the nonlinear forces at the last step (``A_layout``): f there, the
      point (y, ẏ, ÿ), ∂f/∂ẏ, ∂f/∂ÿ and the LU of I + (1 + α) W D of its last Newton iteration;
    - ``t``: the step's start time (a row of times for a block); ``p`` = (Ω₀, Ω̇) the speed programme;
    - ``L``: the speed-dependent data (:meth:`linear_data`): J_lin's band LU, P = J_lin⁻¹ Sᵀ and, at
      constant speed, the seals' speed factors (K0, D0, m_g) (:meth:`System.speed_factors`);
    - ``tol`` = (force tolerance N, floor N/m): a step is converged when its residual is at most
      tol[0] + tol[1] ‖q_n‖∞.

    ``step(X, A, t, p, L, tol) -> (X_next, A_next, diag)``, diag = (final residual N, smallest limit,
    ‖q_n‖∞, Newton iterations taken, iterations after which the residual first met the tolerance or
    0); ``block`` the same over ``block_size`` steps, returning every state (3n × N), every diag
    (5 × N) and the last A; ``linearize(y, yd, ydd, t, p, L) -> A`` starts a run.
    ``newton_iterations`` is the most iterations a step takes; ``first_check`` the number every step
    takes before its residual is first compared with the tolerance.
    """

    def __init__(self, system: System, scheme: Scheme, h, p, newton_iterations=4, block_size=500, compile=True,
                 first_check=1):
        self.system, self.scheme, self.h, self.p = system, scheme, float(h), np.asarray(p, float)
        # The speed programme p = (Ω₀, Ω̇) and J_lin's factors are inputs of the compiled code, not
        # constants in it: one compiled function serves every speed of a sweep.  Under a ramp the
        # factors are those of each block's middle speed (see the module docstring).
        self.ramp = self.p[1] != 0.0
        # With no nonlinear element and a constant speed the linear solve is exact: one iteration.
        self.newton_iterations = newton_iterations if (system.m or self.ramp) else 1
        self.first_check = max(1, min(first_check, self.newton_iterations))
        self.n, self.m = system.n, system.m
        self.b = min(bandwidth(system), self.n - 1)
        n, m, b = self.n, self.m, self.b
        # At constant speed the seals' speed factors (K0, D0, m_g) are speed data too, computed once.
        self.n_factors = 0 if self.ramp else system.n_speed_factors
        self.L_layout = _Layout(Lb=(n * b,), Ub=(n * (b + 1),), P=(n, m), factors=(self.n_factors,))
        self.A_layout = _Layout(f=(m,), y=(m,), yd=(m,), ydd=(m,), Fyd=(m, m), Fydd=(m, m), lu=(m, m))
        # One Newton iterate and what its check needs: q_lin, y, f(y), the linearised force c that
        # produced y, the last iteration's ∂f/∂ẏ, ∂f/∂ÿ and LU, the smallest limit, the residual,
        # the iterations so far and the flag "not converged yet"; under a ramp also the iterate q
        # itself (q_lin is then the next iteration's, re-solved from q).
        self.I_layout = _Layout(q_lin=(n,), q=(n if self.ramp else 0,), y=(m,), f=(m,), c=(m,), Fyd=(m, m), Fydd=(m, m),
                                lu=(m, m), lowest=(1,), residual=(1,), k=(1,), needed=(1,), scale=(1,), more=(1,))
        self._nonlinear_functions()
        self._data = {}
        self._calls = []  # (function, BufferedCall) of the functions advance() has called
        self.stages = {}  # scheme name -> its SX functions "start" and "newton" (for counting operations)
        self.block_size = block_size
        step_scheme = scheme if scheme.name != "houbolt" else Scheme("houbolt")
        self.step, expand = self._step(step_scheme)
        # (an SDIRK step is five stages: chains of BASE / 5 steps keep the same code size)
        block = _chain(self.step, expand, block_size, BASE // len(SDIRK_A) if scheme.name == "sdirk" else BASE)
        self.linearize = self._linearize(step_scheme)
        if compile:
            from rotorgen.runtime.compile import compiled

            block = compiled(block)
        self.block = block
        if scheme.name == "houbolt":
            starter = self._step(Scheme("newmark"))[0]
            self.starter = compiled(starter) if compile else starter
            self.starter_linearize = self._linearize(Scheme("newmark"))

    # -- the pieces ---------------------------------------------------------------------------
    def _nonlinear_functions(self):
        """f(y, ẏ, ÿ, t, p, c) with its limits, and its partial Jacobians in y, ẏ, ÿ (AD); c the seals'
        speed factors from L (empty under a ramp, where they follow Ω(t) and are computed in f)."""
        s, m = self.system, self.m
        y, yd, ydd, t, p = ca.SX.sym("y", m), ca.SX.sym("yd", m), ca.SX.sym("ydd", m), ca.SX.sym("t"), ca.SX.sym("p", 2)
        c = ca.SX.sym("c", self.n_factors)
        f, limits = s.nonlinear_given(y, yd, ydd, t, p, c) if self.n_factors else s.nonlinear(y, yd, ydd, t, p)
        lowest = ca.mmin(limits) if limits.numel() else ca.SX(np.inf)
        names = ["y", "yd", "ydd", "t", "p", "c"]
        self._force = ca.Function("force", [y, yd, ydd, t, p, c], [f, lowest], names, ["f", "lowest"], _SX)
        self._partials = ca.Function("force_jacobian", [y, yd, ydd, t, p, c],
                                     [ca.jacobian(f, y), ca.jacobian(f, yd), ca.jacobian(f, ydd)], names,
                                     ["Fy", "Fyd", "Fydd"], _SX)

    def jacobian_linear(self, scheme, speed):
        """J_lin (NumPy (n, n)) of ``scheme`` at the speed ``speed`` (rad/s), with this stepper's Ω̇."""
        s = self.system
        c_v, c_a = scheme.coefficients(self.h)
        return c_a * s.M + (1 + scheme.alpha) * (s.K + self.p[1] * s.K_Omega_dot + c_v * (s.C + speed * s.G))

    def linear_data(self, scheme, speed):
        """The input L at ``speed``: J_lin's band LU and P = J_lin⁻¹ Sᵀ (cached for a few speeds)."""
        key = (scheme.name, scheme.alpha, float(speed), float(self.p[1]))
        if key not in self._data:
            if len(self._data) > 4:
                self._data.clear()
            J = self.jacobian_linear(scheme, speed)
            Lb, Ub = band_lu(J, self.b)
            P = np.linalg.solve(J, np.eye(self.n)[:, self.system.S]) if self.m else np.zeros((self.n, 0))
            factors = self.system.speed_factors(speed) if self.n_factors else np.zeros(0)
            self._data[key] = np.concatenate([Lb.ravel(), Ub.ravel(), P.ravel(order="F"), factors])
        return self._data[key]

    def _context(self, scheme, X, A, t, p, L):
        """The step's SX quantities from its inputs: maps, predictor, linear data, residual parts."""
        s, n, h, b = self.system, self.n, self.h, self.b
        S = s.S.tolist()
        alpha = scheme.alpha
        c_v, c_a = scheme.coefficients(h)
        t1 = t + h
        if scheme.name == "sdirk":
            # One stage: X = (q̂, v̂, A_g), the stage's explicit part and a guess of its acceleration;
            # t is the stage's own time.  The predictor Q_p = q̂ + γh (v̂ + γh A_g) has the maps'
            # values V(Q_p) = v̂ + γh A_g, A(Q_p) = A_g exactly (no cancellation).
            hg = SDIRK_GAMMA * h
            q_hat, v_hat, a_guess = X[:n], X[n : 2 * n], X[2 * n :]
            v_pred, a_pred = v_hat + hg * a_guess, a_guess
            q_pred = q_hat + hg * v_pred
            qn, vn, an, t1 = q_hat, None, None, t
            v0, a0 = v_pred - c_v * q_pred, a_pred - c_a * q_pred
        elif scheme.name == "houbolt":
            q0, q1, q2 = X[:n], X[n : 2 * n], X[2 * n :]
            a0, v0 = (-5 * q0 + 4 * q1 - q2) / h**2, (-18 * q0 + 9 * q1 - 2 * q2) / (6 * h)
            qn, vn, an, q_pred = q0, None, None, 3 * q0 - 3 * q1 + q2
            # the maps at q_pred, simplified: v(q_pred), a(q_pred)
            v_pred, a_pred = (5 * q0 - 8 * q1 + 3 * q2) / (2 * h), (q0 - 2 * q1 + q2) / h**2
        else:
            be, g = scheme.beta, scheme.gamma
            qn, vn, an = X[:n], X[n : 2 * n], X[2 * n :]
            a0 = -(qn + h * vn + h**2 * (0.5 - be) * an) * c_a
            v0 = vn + h * (1 - g) * an + h * g * a0
            q_pred = qn + h * vn + 0.5 * h**2 * an
            v_pred, a_pred = vn + h * an, an  # the maps at q_pred (c_v = γ h c_a, c_a = 1/(β h²))
        d = self.L_layout.unpack(L)
        Lb, Ub = d["Lb"], d["Ub"]
        M, C, G, K = (ca.sparsify(ca.DM(x)) for x in (s.M, s.C, s.G, s.K))
        K_dot = ca.sparsify(ca.DM(s.K_Omega_dot))

        def r_lin(q, v, a, time):
            """The residual r without the nonlinear forces."""
            r = ca.mtimes(M, a) + ca.mtimes(C, v) + s.speed(time, p) * ca.mtimes(G, v) + ca.mtimes(K, q) - s.external(time, p)
            return r + p[1] * ca.mtimes(K_dot, q) if self.ramp else r

        g_n = 0
        if alpha != 0:  # HHT: g_n = r(q_n, v_n, a_n, t_n) − M a_n, its nonlinear part from A (f at step n)
            f_n = self.A_layout.unpack(A)["f"]
            g_n = r_lin(qn, vn, an, t) - ca.mtimes(M, an)
            if self.m:
                g_n = g_n + ca.mtimes(ca.DM(np.eye(n)[:, S]), f_n)

        def R_lin(q, v=None, a=None):
            v, a = (c_v * q + v0, c_a * q + a0) if v is None else (v, a)
            return (1 + alpha) * r_lin(q, v, a, t1) - alpha * ca.mtimes(M, a) - alpha * g_n

        return dict(
            scheme=scheme, S=S, alpha=alpha, c_v=c_v, c_a=c_a, a0=a0, v0=v0, qn=qn, q_pred=q_pred, v_pred=v_pred,
            a_pred=a_pred, t1=t1, p=p,
            P=d["P"], W=d["P"][S, :], R_lin=R_lin, yd0=v0[S], ydd0=a0[S], factors=d["factors"],
            solve=lambda r: _band_solve(lambda i, k: Lb[i * b + k], lambda i, k: Ub[i * (b + 1) + k], r, b),
        )

    def _q(self, ctx, q_lin, c, rows=None):
        """q = q_lin − (1 + α) P c (only the ``rows`` if given)."""
        P = ctx["P"] if rows is None else ctx["P"][rows, :]
        q_lin = q_lin if rows is None else q_lin[rows]
        return q_lin - (1 + ctx["alpha"]) * ca.mtimes(P, c)

    def _iterate(self, ctx, I, tol):
        """One Newton iteration from the iterate I (dict), and its check against the tolerance."""
        alpha, c_v, c_a, S = ctx["alpha"], ctx["c_v"], ctx["c_a"], ctx["S"]
        y, f, q_lin = I["y"], I["f"], I["q_lin"]
        Fy, Fyd, Fydd = self._partials(y, c_v * y + ctx["yd0"], c_a * y + ctx["ydd0"], ctx["t1"], ctx["p"], ctx["factors"])
        D = Fy + c_v * Fyd + c_a * Fydd
        lu = _lu(ca.SX.eye(self.m) + (1 + alpha) * ca.mtimes(ctx["W"], D))
        g = y - q_lin[S] + (1 + alpha) * ca.mtimes(ctx["W"], f)
        c = f - ca.mtimes(D, _lu_solve(lu, g))
        rest = dict(Fyd=Fyd, Fydd=Fydd, lu=lu, k=I["k"] + 1, needed=I["needed"], scale=I["scale"])
        return self._checked(ctx, q_lin, c, rest, tol)

    def _checked(self, ctx, q_lin, c, rest, tol):
        """The iterate q = q_lin − (1 + α) P c: f at its y, its residual, and whether to go on."""
        alpha, c_v, c_a, S = ctx["alpha"], ctx["c_v"], ctx["c_a"], ctx["S"]
        if self.ramp:
            # The factorisation is not that of this step's speed: evaluate R in full, re-solve.
            q = self._q(ctx, q_lin, c)
            y = q[S]
        else:
            y = self._q(ctx, q_lin, c, S)
        f, lowest = self._force(y, c_v * y + ctx["yd0"], c_a * y + ctx["ydd0"], ctx["t1"], ctx["p"], ctx["factors"])
        if self.ramp:
            r = ctx["R_lin"](q)
            residual = ca.norm_inf(r + (1 + alpha) * ca.mtimes(ca.DM(np.eye(self.n)[:, S]), f))
            q_lin = q - ctx["solve"](r)
        else:
            q = ca.SX(0, 1)
            residual = (1 + alpha) * ca.norm_inf(f - c)
        converged = residual <= tol[0] + tol[1] * rest["scale"]
        more = ca.logic_and(ca.logic_not(converged), rest["k"] < self.newton_iterations)
        # the first iteration count at which the residual met the tolerance (0: not yet)
        rest = {**rest, "needed": ca.if_else(rest["needed"] > 0, rest["needed"], ca.if_else(converged, rest["k"], 0))}
        return dict(q_lin=q_lin, q=q, y=y, f=f, c=c, lowest=lowest, residual=residual, more=more, **rest)

    def _start(self, scheme, X, A, t, p, L, tol):
        """The linear solve, the predictor and the first ``first_check`` iterations."""
        ctx = self._context(scheme, X, A, t, p, L)
        alpha, c_v, c_a, S = ctx["alpha"], ctx["c_v"], ctx["c_a"], ctx["S"]
        q_pred = ctx["q_pred"]
        q_lin = q_pred - ctx["solve"](ctx["R_lin"](q_pred, ctx["v_pred"], ctx["a_pred"]))
        scale = ca.norm_inf(ctx["qn"])  # ‖q_n‖∞, for the tolerance's round-off floor
        if not self.m:  # a linear rotor: the linear solve is the step (iterated under a ramp)
            rest = dict(Fyd=ca.SX(0, 0), Fydd=ca.SX(0, 0), lu=ca.SX(0, 0), k=ca.SX(1), scale=scale)
            if self.ramp:
                return self._checked(ctx, q_lin, ca.SX(0, 1), {**rest, "needed": ca.SX(0)}, tol)
            none = ca.SX(0, 1)
            return dict(q_lin=q_lin, q=none, y=none, f=none, c=none, lowest=ca.SX(np.inf),
                        residual=ca.norm_inf(ctx["R_lin"](q_lin)), more=ca.SX(0), needed=ca.SX(1), **rest)
        # Predictor: the step with f replaced by its linearisation at the last step,
        #   f ≈ f_A + D_A (y − y_A) + ∂f/∂ẏ (ẏ(y_A) − ẏ_A) + ∂f/∂ÿ (ÿ(y_A) − ÿ_A),
        # ẏ(y), ÿ(y) this step's maps; D_A is the last iteration's, whose LU A carries.
        a = self.A_layout.unpack(A)
        y_A = a["y"]
        f_A = (a["f"] + ca.mtimes(a["Fyd"], c_v * y_A + ctx["yd0"] - a["yd"])
               + ca.mtimes(a["Fydd"], c_a * y_A + ctx["ydd0"] - a["ydd"]))
        y = y_A + _lu_solve(a["lu"], q_lin[S] - y_A - (1 + alpha) * ca.mtimes(ctx["W"], f_A))
        f, lowest = self._force(y, c_v * y + ctx["yd0"], c_a * y + ctx["ydd0"], ctx["t1"], p, ctx["factors"])
        I = dict(q_lin=q_lin, y=y, f=f, k=ca.SX(0), needed=ca.SX(0), scale=scale)
        for _ in range(self.first_check):
            I = self._iterate(ctx, I, tol)
        return I

    def _finish(self, ctx, X, I):
        """The new state, A and diag from the final iterate I (dict)."""
        n, S = self.n, ctx["S"]
        q = I["q"] if self.ramp else self._q(ctx, I["q_lin"], I["c"]) if self.m else I["q_lin"]
        # v, a by the maps written from the predictor, v = v(q_p) + c_v (q − q_p) (exact, and without
        # the cancellation of c_v q + v₀ at small steps).
        dq = q - ctx["q_pred"]
        v, a = ctx["v_pred"] + ctx["c_v"] * dq, ctx["a_pred"] + ctx["c_a"] * dq
        Xn = ca.vertcat(q, X[:n], X[n : 2 * n]) if ctx["scheme"].name == "houbolt" else ca.vertcat(q, v, a)
        A_next = self.A_layout.pack(f=I["f"], y=q[S], yd=v[S], ydd=a[S], Fyd=I["Fyd"], Fydd=I["Fydd"], lu=I["lu"])
        diag = ca.vertcat(I["residual"], I["lowest"], I["scale"], I["k"], I["needed"])
        return [Xn, A_next, diag]

    def _step(self, scheme):
        """The MX step: start (with the state it gives if converged), then, only while not
        converged, further iterations, each followed by the state they give."""
        n = self.n
        X, A, t, p = ca.SX.sym("X", 3 * n), ca.SX.sym("A", self.A_layout.size), ca.SX.sym("t"), ca.SX.sym("p", 2)
        L, tol = ca.SX.sym("L", self.L_layout.size), ca.SX.sym("tol", 2)
        args, names = [X, A, t, p, L, tol], ["X", "A", "t", "p", "L", "tol"]
        outs = ["X_next", "A_next", "diag"]
        pack = lambda I: ca.densify(self.I_layout.pack(**I))  # noqa: E731
        ctx = self._context(scheme, X, A, t, p, L)
        I0 = self._start(scheme, *args)
        start = ca.Function(f"start_{scheme.name}", args, [pack(I0), *self._finish(ctx, X, I0)], names, ["I", *outs], _SX)
        I_sym = ca.SX.sym("I", self.I_layout.size)
        I1 = self._iterate(ctx, self.I_layout.unpack(I_sym), tol)
        iterate = ca.Function(f"newton_{scheme.name}", [I_sym, *args], [pack(I1), *self._finish(ctx, X, I1)],
                              ["I", *names], ["I_next", *outs], _SX)
        self.stages[scheme.name] = dict(start=start, newton=iterate)
        # Iterations first_check + 1 .. newton_iterations, each taken only if the last one was not
        # enough (if_else short-circuits: a converged step passes one test and a copy of its state).
        flag = self.I_layout.offsets["more"]
        Ix = [ca.MX.sym("I", self.I_layout.size), *(ca.MX.sym(nm, a.sparsity()) for nm, a in zip(names, args))]
        Ox = [ca.MX.sym(nm, sx.sparsity()) for nm, sx in zip(outs, self._finish(ctx, X, I0))]
        tentative = ["X_tentative", "A_tentative", "diag_tentative"]
        keep = ca.Function("converged", [Ix[0], *Ox, *Ix[1:]], Ox, ["I", *tentative, *names], outs)
        more = None
        for _ in range(self.newton_iterations - self.first_check):
            I_next, *state = iterate(*Ix)
            if more is not None:
                state = more(I_next[flag], I_next, *state, *Ix[1:])
            body = ca.Function("newton_again", [Ix[0], *Ox, *Ix[1:]], state, ["I", *tentative, *names], outs)
            more = ca.Function.if_else(f"newton_more_{scheme.name}", body, keep)

        def expand(X, A, t, p, L, tol):
            """The step as MX expressions of MX inputs: (X_next, A_next, diag)."""
            I, *state = start(X, A, t, p, L, tol)
            return more(I[flag], I, *state, X, A, t, p, L, tol) if more is not None else state

        if scheme.name == "sdirk":
            expand = self._sdirk_step(expand)
        Mx = [ca.MX.sym(nm, a.sparsity()) for nm, a in zip(names, args)]
        step = ca.Function(f"step_{scheme.name}", Mx, [ca.densify(x) for x in expand(*Mx)], names, outs)
        return step, expand

    def _sdirk_step(self, stage):
        """The SDIRK step (MX) from its ``stage`` (the expand function of one stage, X = (q̂, v̂, A_g)):
        the stages in turn, each from the explicit part of the ones before and with the last one's
        acceleration as its guess, the linearisation A carried from stage to stage.  The step's end
        is the last stage (stiffly accurate).  Its diag: the largest residual, the smallest limit,
        the largest ‖q̂_i‖∞ (each stage's tolerance floor is taken at its own q̂_i), the iterations of
        all stages and the most any stage needed."""
        n, h = self.n, self.h

        def expand(X, A, t, p, L, tol):
            q, v, a = X[:n], X[n : 2 * n], X[2 * n :]
            V, Acc, diags = [], [], []
            for i, row in enumerate(SDIRK_A):
                q_hat = q + h * sum((row[j] * V[j] for j in range(i)), ca.MX.zeros(n))
                v_hat = v + h * sum((row[j] * Acc[j] for j in range(i)), ca.MX.zeros(n))
                X_i, A, diag = stage(ca.vertcat(q_hat, v_hat, Acc[-1] if i else a), A, t + SDIRK_C[i] * h, p, L, tol)
                V.append(X_i[n : 2 * n])
                Acc.append(X_i[2 * n :])
                diags.append(diag)
            d = ca.horzcat(*diags)
            diag = ca.vertcat(ca.mmax(d[0, :]), ca.mmin(d[1, :]), ca.mmax(d[2, :]), ca.sum2(d[3, :]), ca.mmax(d[4, :]))
            return X_i, A, diag

        return expand

    def _linearize(self, scheme):
        """A at a state: f(y, ẏ, ÿ, t), its partial Jacobians and the LU of I + (1 + α) W D."""
        m = self.m
        y, yd, ydd, t, p = ca.SX.sym("y", m), ca.SX.sym("yd", m), ca.SX.sym("ydd", m), ca.SX.sym("t"), ca.SX.sym("p", 2)
        L = ca.SX.sym("L", self.L_layout.size)
        c_v, c_a = scheme.coefficients(self.h)
        d = self.L_layout.unpack(L)
        f, _ = self._force(y, yd, ydd, t, p, d["factors"])
        Fy, Fyd, Fydd = self._partials(y, yd, ydd, t, p, d["factors"])
        W = d["P"][self.system.S.tolist(), :]
        lu = _lu(ca.SX.eye(m) + (1 + scheme.alpha) * ca.mtimes(W, Fy + c_v * Fyd + c_a * Fydd))
        A = self.A_layout.pack(f=f, y=y, yd=yd, ydd=ydd, Fyd=Fyd, Fydd=Fydd, lu=lu)
        return ca.Function("linearize", [y, yd, ydd, t, p, L], [A], ["y", "yd", "ydd", "t", "p", "L"], ["A"])

    # -- calling ------------------------------------------------------------------------------
    def speed_of(self, t_row):
        """The speed at which a call over the times t_row takes J_lin: its middle (rad/s)."""
        return self.p[0] + self.p[1] * (float(np.mean(t_row)) + self.h / 2)

    def initial_linearization(self, scheme, q, v, a, t, t_row):
        """A at the state (q, v, a) at time t, for a call over t_row."""
        S = self.system.S
        fn = self.starter_linearize if scheme.name == "newmark" and self.scheme.name == "houbolt" else self.linearize
        L = self.linear_data(scheme, self.speed_of(t_row))
        return self.system.evaluate(fn, q[S], v[S], a[S], t, self.p, L)[0].ravel()

    def advance(self, function, X, A, t_row, tol, scheme=None, out=None):
        """One call of ``function`` (a block or the starter) from state X and linearisation A at the
        times t_row (a row): (every state (3n, N), every diag (5, N), the last A).  ``out``, a
        C-contiguous (N, 3n) array, receives the states (returned as its transpose)."""
        scheme = scheme or self.scheme
        L = self.linear_data(scheme, self.speed_of(t_row))
        call = next((c for f, c in self._calls if f is function), None)
        if call is None:
            call = BufferedCall(function)
            self._calls.append((function, call))
        Xs, A_next, diag = call(X, A, t_row, self.p, L, tol, out=out)
        return Xs, diag, A_next.ravel()


def _chain(step, expand, size, base=BASE):
    """The block: ``size`` steps in a row, as calls of a chain of ``base`` steps (and single steps
    for the remainder).  The chain writes the steps out inline (``expand``: the step as MX
    expressions), so that the inputs shared by all steps (p, L, tol) are passed by reference, not
    copied per step as by ``mapaccum`` or a call of the step function; the code stays small."""
    if size <= base:
        return _link([(expand, 1)] * size, step, "block")
    inner = _link([(expand, 1)] * base, step, f"chain{base}")
    full, rest = divmod(size, base)
    return _link([(inner, base)] * full + [(expand, 1)] * rest, step, "block")


def _link(pieces, step, name):
    """The MX function calling each (function, width) of ``pieces`` in turn, each from the last's
    final state and A, over consecutive slices of the time row."""
    X0, A0 = ca.MX.sym("X", step.sparsity_in(0)), ca.MX.sym("A", step.sparsity_in(1))
    width = sum(w for _, w in pieces)
    t = ca.MX.sym("t", 1, width)
    shared = [ca.MX.sym(nm, step.sparsity_in(i)) for i, nm in ((3, "p"), (4, "L"), (5, "tol"))]
    X, A, states, diags, k = X0, A0, [], [], 0
    for function, w in pieces:
        Xs, A, diag = function(X, A, t[:, k : k + w], *shared)
        X, k = Xs[:, -1], k + w
        states.append(Xs)
        diags.append(diag)
    outputs = [ca.densify(ca.horzcat(*states)), ca.densify(A), ca.densify(ca.horzcat(*diags))]
    return ca.Function(name, [X0, A0, t, *shared], outputs, ["X", "A", "t", "p", "L", "tol"], ["X_steps", "A_next", "diag"])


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

    @property
    def speed(self):
        """Ω at the output times (rad/s)."""
        return self.p[0] + self.p[1] * self.t

    def dof(self, node, name):
        """History of coordinate ``name`` ("v", "w", "theta_y", "theta_z") at ``node``."""
        return self.q[:, self.system.rotor.dof(node, name)]


def initial_acceleration(system, q0, v0, p):
    """a₀ from the equation of motion at t = 0: r(q₀, v₀, a₀, 0) = 0 (r is affine in q̈, with the
    mass matrix M + Sᵀ ∂f/∂ÿ S)."""
    zero = np.zeros(system.n)
    r0 = system.evaluate(system.residual, q0, v0, zero, 0.0, p)[0].ravel()
    return np.linalg.solve(system.effective_mass(q0, v0, 0.0, p), -r0)


def _stepper(system, scheme, h, p, newton_iterations, block_size, compile, first_check=1):
    """The system's Stepper for these settings, built once (``system.steppers``, the caller's cache)."""
    key = (scheme, float(h), newton_iterations, first_check, block_size, p[1] != 0.0, compile)
    stepper = system.steppers.get(key)
    if stepper is None:
        stepper = system.steppers[key] = Stepper(system, scheme, h, p, newton_iterations, block_size, compile, first_check)
    stepper.p = p  # the speed programme is an input of the compiled code
    return stepper


def next_first_check(needed):
    """The ``first_check`` for the next block, from the iterations the last block's steps needed
    (``needed``): 2 where most steps needed two or more, else 1.  A step that needs fewer than
    first_check still takes first_check; one that needs more pays, beyond the iteration, for leaving
    the compiled start (its sin θ, cos θ and new state computed again): each costs about as much."""
    return 2 if np.mean(np.asarray(needed) >= 2) > 0.5 else 1


#: Share of the available memory a run's history may take: writing the results and drawing them copy parts of it.
MEMORY_SHARE = 0.5
ITERATION_TYPE = np.int32  # Newton iterations of a step, kept for every step


class _History:
    """What a run keeps, filled block by block: (q, q̇, q̈) at every ``every``-th step (the steps between
    pass through one block's buffer only) and the Newton iterations of every step.

    Each row holds the velocity and acceleration of the scheme that computed it: the state itself for
    Newmark, HHT and SDIRK, Houbolt's formulas from its state's displacement history for Houbolt, and
    Newmark's for Houbolt's two starting steps."""

    def __init__(self, scheme, h, n, n_steps, every):
        self.houbolt, self.h, self.n, self.every = scheme.name == "houbolt", h, n, every
        self.rows = np.empty((n_steps // every + 1, 3 * n))
        self.iterations = np.zeros(n_steps, ITERATION_TYPE)

    def _kept(self, first, count):
        """Indices (into a run of ``count`` steps from step ``first``) of the steps kept, and the first one's row."""
        j = -first % self.every
        return np.arange(j, count, self.every), (first + j) // self.every

    def add(self, first, rows, iterations=()):
        """``rows`` (q, q̇, q̈) of the steps ``first``, ``first`` + 1, ..., and their Newton iterations."""
        idx, row = self._kept(first, len(rows))
        self.rows[row : row + len(idx)] = rows[idx]
        self.iterations[first - 1 : first - 1 + len(iterations)] = iterations

    def add_states(self, first, states, before, iterations):
        """The states X of the steps ``first``, ...: (q, q̇, q̈), but for Houbolt (q_j, q_{j−1}, q_{j−2}), which
        gives them by Houbolt's formulas with q_{j−3} from the state before (``before`` for the first step)."""
        if not self.houbolt:
            return self.add(first, states, iterations)
        n, h = self.n, self.h
        idx, row = self._kept(first, len(states))
        if len(idx):
            X = states[idx]
            q, q1, q2 = X[:, :n], X[:, n : 2 * n], X[:, 2 * n :]
            q3 = states[idx - 1, 2 * n :]
            if idx[0] == 0:
                q3[0] = before[2 * n :]
            self.rows[row : row + len(idx), :n] = q
            self.rows[row : row + len(idx), n : 2 * n] = (11 * q - 18 * q1 + 9 * q2 - 2 * q3) / (6 * h)
            self.rows[row : row + len(idx), 2 * n :] = (2 * q - 5 * q1 + 4 * q2 - q3) / h**2
        self.iterations[first - 1 : first - 1 + len(iterations)] = iterations

    def upto(self, k):
        """(t, q, q̇, q̈, iterations) of the steps 0..k kept."""
        rows, n = self.rows[: k // self.every + 1], self.n
        t = np.arange(0, k + 1, self.every) * self.h
        return t, rows[:, :n], rows[:, n : 2 * n], rows[:, 2 * n :], self.iterations[:k]


#: Steps of one compiled block of a run (one CasADi call): the default of :func:`run`.
BLOCK_SIZE = 500


def history_bytes(n, n_steps, every, block_size):
    """Bytes a run of ``n_steps`` on ``n`` coordinates keeps: (q, q̇, q̈) at every ``every``-th step, one block's
    buffer of ``block_size`` states (3 n each) and the Newton iterations of every step."""
    return 8 * 3 * n * (n_steps // every + 1 + block_size) + np.dtype(ITERATION_TYPE).itemsize * n_steps


def available_memory():
    """Bytes of memory available to the process: /proc/meminfo's MemAvailable, else the free physical pages
    (os.sysconf), else None (unknown)."""
    import os

    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _size(nbytes):
    """``nbytes`` in words: "4.2 TB"."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if nbytes < 1000 or unit == "PB":
            return f"{nbytes:.3g} {unit}"
        nbytes /= 1000


def check_memory(n, n_steps, every, block_size, h):
    """Refuse a run whose history (:func:`history_bytes`) would take more than MEMORY_SHARE of the available
    memory, saying how much it needs, how much there is, and the output_every or t_end that would fit."""
    need, available = history_bytes(n, n_steps, every, block_size), available_memory()
    if available is None or need <= MEMORY_SHARE * available:
        return
    budget, row, step = MEMORY_SHARE * available, 8 * 3 * n, np.dtype(ITERATION_TYPE).itemsize
    rows = n_steps // every + 1
    # The most rows that fit beside the iterations and the block: output_every = ceil(n_steps / (rows − 1)).
    most = int((budget - step * n_steps) // row) - block_size
    hint = f"use output_every (--output-every) {-(-n_steps // (most - 1))} or more, or " if most >= 2 else "use "
    longest = max(0.0, (budget - row * (1 + block_size)) / (row / every + step)) * h
    raise IntegrationError(
        f"the history would need {_size(need)} ({rows:,} rows × {3 * n} columns × 8 bytes, with one block of "
        f"{block_size} rows and the Newton iterations of {n_steps:,} steps); available ~{_size(available)}, of which "
        f"a run may take {MEMORY_SHARE:.0%}; {hint}a shorter t_end (--t-end; at most {longest:.3g} s at this "
        f"output_every and step)"
    )


def run(system, scheme=Scheme(), h=1e-4, t_end=1.0, speed=0.0, q0=None, v0=None, output_every=1,
        newton_iterations=None, block_size=BLOCK_SIZE, rtol=1e-8, progress=None, compile=True, acceleration=0.0,
        first_check=None) -> Transient:
    """Integrate from t = 0 to ``t_end`` at ``speed`` (rad/s) with step ``h`` (s).

    ``acceleration`` Ω̇ (rad/s²) makes it a run-up (> 0) or coast-down (< 0): Ω(t) = speed + Ω̇ t, with
    the Ω̇ terms of the derivation (the discs' unbalance and K_Omega_dot).

    Starts from ``q0`` (default: rest, zero) with velocity ``v0`` (default zero).  Each step (for SDIRK:
    each of its stages) takes ``first_check`` Newton iterations and then more, one at a time, while its
    residual is above the tolerance, up to ``newton_iterations`` (None: 4, and 6 for an SDIRK stage, which
    starts up to half a step from the last linearisation; on the turbocharger at h = 1 ms a stage or two a
    second needs a fifth).  ``first_check`` None chooses 1 or 2 for each block from the last
    (:func:`next_first_check`, starting at 1).  A block with a step still above the tolerance is redone with
    three times as many iterations (CasADi's virtual machine; counted in ``retries``).  The run stops at the
    first step whose residual still exceeds ``rtol`` times the force scale (plus the round-off floor), whose
    state is not finite, where a seal's eccentricity reaches 1 or where a ball's deflection passes its bearing's
    ``max_deflection``, and keeps everything computed before.
    Ctrl-C stops it the same way.  ``progress(t, t_end)`` is called after each block.

    Only every ``output_every``-th step is kept (the others pass through one block's buffer); a run whose
    kept history would not fit in memory is refused before it starts (:func:`history_bytes`).
    """
    import time

    start = time.perf_counter()
    if not (h > 0 and t_end > 0):
        raise ValueError(f"h = {h}, t_end = {t_end}: both must be positive")
    if not (0 < rtol < 1):
        raise ValueError(f"rtol = {rtol}: the Newton tolerance relative to the force scale must be in (0, 1)")
    if not (isinstance(output_every, (int, np.integer)) and output_every >= 1):
        raise ValueError(f"output_every = {output_every!r}: allowed is an integer >= 1 (keep every N-th step)")
    n = system.n
    # Houbolt's start takes two steps however short the run.
    n_steps = max(int(round(t_end / h)), 2 if scheme.name == "houbolt" else 0)
    check_memory(n, n_steps, output_every, block_size, h)
    p = np.array([float(speed), float(acceleration)])
    if newton_iterations is None:
        newton_iterations = 6 if scheme.name == "sdirk" else 4
    auto = first_check is None
    check = 1 if auto else first_check
    stepper = _stepper(system, scheme, h, p, newton_iterations, block_size, compile, min(check, newton_iterations))
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    v0 = np.zeros(n) if v0 is None else np.asarray(v0, float)
    a0 = initial_acceleration(system, q0, v0, p)
    unbalance = np.abs(system.assembly.F_unbalance).max() * max(speed**2, (speed + acceleration * t_end) ** 2)
    # Tolerance on the final residual: rtol of the applied forces, plus the round-off floor of the
    # residual's largest terms (about ‖J_lin‖ ‖q‖, which dominates at small steps).
    force_tol = rtol * max(1.0, float(np.abs(system.F_gravity).max()), float(unbalance))
    top = max(abs(speed), abs(speed + acceleration * t_end))
    floor = 64 * np.finfo(float).eps * np.abs(stepper.jacobian_linear(scheme, top)).sum(axis=1).max()
    tol = np.array([force_tol, floor])

    # The states of a block, written in place by the compiled code (one row a step); the history keeps
    # every output_every-th of them.
    buffer = np.empty((block_size, 3 * n))
    history = _History(scheme, h, n, n_steps, output_every)
    X = np.concatenate([q0, v0, a0])
    history.add(0, X[None])
    status, message, worst, retries, k = "completed", "", 0.0, 0, 0
    if scheme.name == "houbolt":
        # Houbolt's start: two Newmark (average-acceleration) steps give the history q₁, q₂; their rows
        # keep Newmark's own velocity and acceleration.
        newmark = Scheme("newmark")
        A = stepper.initial_linearization(newmark, q0, v0, a0, 0.0, np.zeros((1, 1)))
        displacements = [q0]
        for j in range(2):
            Xs, diag, A = stepper.advance(stepper.starter, X, A, np.array([[j * h]]), tol, newmark, out=buffer[:1])
            if _first_bad(Xs, diag, tol) is not None:
                status, message = "stopped", _event_message(system, Xs[:, 0], diag[:, 0], (j + 1) * h, tol, X, p)
                break
            worst = max(worst, float(diag[0, 0]))
            history.add(j + 1, buffer[:1], diag[3])
            X, k = buffer[0].copy(), j + 1
            displacements.append(X[:n])
        if status == "completed":
            A = stepper.initial_linearization(scheme, X[:n], X[n : 2 * n], X[2 * n :], 2 * h, np.array([[2 * h]]))
            X = np.concatenate(displacements[::-1])  # (q₂, q₁, q₀)
    else:
        A = stepper.initial_linearization(scheme, q0, v0, a0, 0.0, np.arange(block_size).reshape(1, -1) * h)
    try:
        while k < n_steps and status == "completed":
            stepper = _stepper(system, scheme, h, p, newton_iterations, block_size, compile, min(check, newton_iterations))
            t_row = ((k + np.arange(block_size)) * h).reshape(1, -1)
            Xs, diag, A_next = stepper.advance(stepper.block, X, A, t_row, tol, out=buffer)
            take = min(block_size, n_steps - k)
            bad = _first_bad(Xs[:, :take], diag[:, :take], tol)
            if bad is not None and diag[1, bad] > 0 and np.all(np.isfinite(Xs[:, bad])):
                # Newton fell short of the tolerance even after newton_iterations: redo this block
                # with three times as many (CasADi's virtual machine; the fast stepper resumes after it).
                robust = _stepper(system, scheme, h, p, 3 * stepper.newton_iterations, block_size, False, stepper.first_check)
                Xs, diag, A_next = robust.advance(robust.block, X, A, t_row, tol, out=buffer)
                retries += 1
                bad = _first_bad(Xs[:, :take], diag[:, :take], tol)
            upto = take if bad is None else bad
            worst = max(worst, float(diag[0, :upto].max())) if upto else worst
            history.add_states(k + 1, buffer[:upto], X, diag[3, :upto])
            if bad is not None:
                status = "stopped"
                message = _event_message(system, Xs[:, bad], diag[:, bad], (k + bad + 1) * h, tol,
                                         Xs[:, bad - 1] if bad else X, p)
                k += bad
                break
            X, A = buffer[take - 1].copy(), A_next
            k += take
            if auto:
                check = next_first_check(diag[4, :take])
            if progress:
                progress(k * h, n_steps * h)
    except KeyboardInterrupt as exc:
        status, message = "interrupted", f"interrupted ({reason(exc)}) at t = {k * h:.6g} s; the history up to then is kept"
    t, q, qd, qdd, its = history.upto(k)
    return Transient(system, scheme, h, p, t, q, qd, qdd, status, message, worst, k, time.perf_counter() - start,
                     its, retries, (force_tol, floor))


def _tolerance(diag, tol):
    force_tol, floor = tol
    return force_tol + floor * diag[2]


def _first_bad(Xs, diag, tol):
    bad = ~np.all(np.isfinite(Xs), axis=0) | ~np.isfinite(diag[0]) | (diag[0] > _tolerance(diag, tol)) | (diag[1] <= 0)
    idx = np.nonzero(bad)[0]
    return int(idx[0]) if len(idx) else None


def _seal_states(system, q):
    """(node, e, v, w, clearance) of every seal at the displacement q."""
    out = []
    for seal in system.rotor.seals:
        v, w = q[4 * seal.node], q[4 * seal.node + 1]
        out.append((seal.node, float(np.hypot(v, w) / seal.clearance), float(v), float(w), seal.clearance))
    return out


def _bearing_states(system, q, t, p):
    """(bearing, node, largest ball deflection δ (m), that ball (1..N_b), v, w) of every ball bearing with a
    max_deflection, at the displacement q and time t (speed programme p), by Eqs. 16–17."""
    from rotorgen.runtime.forces.ball_bearing import ball_angles, deflection

    out = []
    for e in system.elements:
        if e.kind == "ball_bearing" and e.model.max_deflection:
            b = e.model
            v, w = float(q[e.dofs[0]]), float(q[e.dofs[1]])
            delta = deflection(b, v, w, np.array(ball_angles(b, System.angle(t, p))))
            j = int(np.argmax(delta))
            out.append((b, e.node, float(delta[j]), j + 1, v, w))
    return out


def _event_message(system, X, diag, t, tol, X_prev, p=(0.0, 0.0), near=0.9):
    """What stopped the run at time t, with the node and the values (X_prev: the last good state;
    p the speed programme, for the ball angles)."""
    n = system.n
    if not np.all(np.isfinite(X[:n])):
        for node, e, v, w, c in _seal_states(system, X_prev[:n]):
            if e >= near:
                return (f"t = {t:.6g} s: the rotor reached the seal clearance at node {node}: the step from "
                        f"eccentricity e = {e:.4f} (v = {v:.4e} m, w = {w:.4e} m, clearance {c:.4e} m) crossed e = 1, "
                        "where the seal force (1 − e²)^(−n) is undefined")
        i = int(np.nonzero(~np.isfinite(X[:n]))[0][0])
        return f"t = {t:.6g} s: the displacement became non-finite at node {i // 4} ({['v', 'w', 'theta_y', 'theta_z'][i % 4]})"
    newton = diag[1] > 0
    for b, node, d, j, v, w in _bearing_states(system, X[:n], t, p):
        if d >= b.max_deflection:
            name = f" '{b.name}'" if b.name else ""
            return (f"t = {t:.6g} s: the rotor reached the limit of ball bearing{name} at node {node}: ball {j} is "
                    f"deflected by δ = {d * 1e6:.4g} µm, more than its max_deflection {b.max_deflection * 1e6:.4g} µm "
                    f"(v = {v:.4e} m, w = {w:.4e} m, clearance {b.clearance:.4e} m)")
    before = {node: e for node, e, *_ in _seal_states(system, X_prev[:n])}
    for node, e, v, w, c in _seal_states(system, X[:n]):
        if e >= 1 or (newton and e >= near):
            why = "" if e >= 1 else (f"; Newton did not converge there (final residual {diag[0]:.3e} N), the seal force "
                                     "growing as (1 − e²)^(−n)")
            return (f"t = {t:.6g} s: the rotor reached the seal clearance at node {node}: eccentricity e = {before[node]:.4f} "
                    f"at the step's start, {e:.4f} at its end (v = {v:.4e} m, w = {w:.4e} m, clearance {c:.4e} m){why}")
    if not newton:
        return (f"t = {t:.6g} s: a limit was reached within the step (a seal's gap 1 − e or a ball bearing's "
                f"1 − δ/max_deflection; smallest {diag[1]:.3e})")
    return (f"t = {t:.6g} s: Newton did not converge: final residual {diag[0]:.3e} N above the tolerance "
            f"{_tolerance(diag, tol):.3e} N after {int(diag[3])} iterations; reduce the step h or raise newton_iterations")
