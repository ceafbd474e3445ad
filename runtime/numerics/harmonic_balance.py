"""Harmonic balance with alternating frequency–time evaluation, Hill stability and ω-continuation.

The system is second order,

    M q̈ + (D + ω D_ω) q̇ + K q + f_nl(q, q̇, q̈, t, ω) = f_ex(t, ω),

with NumPy matrices ``M, D, D_ω, K`` of shape (n, n) and the nonlinear force a named
``casadi.Function`` on a few coordinates ``q[nl_dofs]``.  A periodic solution of base (fundamental)
frequency ω (rad/s) is the truncated Fourier series

    q(t) = a₀ + Σ_{k=1..H} a_k cos kωt + b_k sin kωt,

stored per coordinate as the real coefficient rows ``(a₀, a₁, b₁, …, a_H, b_H)``; the unknown
vector is harmonic-major, ``Q[j·n + i]`` is basis function j of coordinate i (the ordering of
NLvib; Krack & Gross 2019, ch. 2).  The Galerkin residual is

    R(Q, ω) = S(ω) Q + F̂_nl(Q, ω) − F̂_ex(ω),

``S(ω)`` block-diagonal over harmonics, ``[[K − k²ω²M, kωD], [−kωD, K − k²ω²M]]`` on (a_k, b_k)
(D standing for D + ω D_ω).
The forces come by **AFT** (Cameron & Griffin 1989; Krack & Gross 2019, ch. 3): the coefficients
are transformed to ``n_time`` equidistant samples of one period, f_nl is evaluated there and the
samples are transformed back.  For f_nl a polynomial of degree d in (q, q̇, q̈) the sampled force
has harmonics up to dH; the harmonic j aliases onto k ≤ H when j ≡ ±k (mod N_t), so the
projection onto the first H harmonics is exact once N_t ≥ (d + 1)H + 1, and every harmonic of the
force is resolved once N_t ≥ 2dH + 1.  The default is the second, more cautious rule with
d = ``degree`` (3: the Duffing cubic); forces that are not polynomials (Hertz contact, the seal's
(1 − e²)^−n) need a larger N_t, chosen by the caller and checked by doubling it.

R and its Jacobian come from CasADi's AD through the whole AFT chain.  That Jacobian has structure
AD does not exploit: ∂F̂/∂Q = E⁺ blockdiag(∂f/∂q(t_m)) E + ω E⁺ blockdiag(∂f/∂q̇(t_m)) E ∇ (+ the q̈
term), i.e. only the m×m sample Jacobians of f_nl and two products with the DFT matrices, which is
cheaper for many harmonics and few nonlinear coordinates (Krack & Gross 2019, ch. 3); it is the
place to gain when a rotor problem with H ≳ 30 makes the Jacobian the cost.

Stability is Hill's method (Lazarus & Thomas 2010; Krack & Gross 2019, ch. 3): the perturbation
y = e^{λt} p(t) of the periodic solution gives the quadratic eigenvalue problem
(Λ₀ + λΛ₁ + λ²Λ₂) P = 0, with Λ₀ = ∂R/∂Q; of its 2n(2H+1) eigenvalues the 2n Floquet exponents
are picked by the smallest |Im λ| (Lazarus & Thomas 2010) or by the eigenvectors whose spectrum is
centred on harmonic 0 (Guillot, Lazarus, Thomas, Vergez & Cochelin 2020), and the multipliers are exp(λT), T = 2π/ω.  The
accuracy diagnostic is Liouville's formula: Σ λ = (1/T) ∮ tr A(t) dt with the first-order system
matrix A(t), so tr A = −tr((M + ∂f/∂q̈)⁻¹ (D + ω D_ω + ∂f/∂q̇)); for the Duffing oscillator
x'' + δx' + x + γx³ this is −δ, i.e. det(monodromy) = exp(−δT).

Base frequencies below the excitation: ω is the base frequency of the Fourier series, not the
excitation frequency.  A forcing at ν times the base frequency is harmonic ν of the series, and
the caller's f_nl/f_ex receive (t, ω) and compute their own frequencies from ω (the rotor with
unbalance at Ω and ball passing at 3.1 Ω: ω = Ω/10, unbalance in harmonic 10, ball passing in
harmonic 31, so H ≥ 31 and more for their combinations).

Continuation: :func:`zero_problem` turns R(Q, ω) = 0 into the generic
:class:`rotorgen.runtime.numerics.continuation.ZeroProblem` (stability from Hill's multipliers) and
:func:`continue_omega` follows it with :func:`rotorgen.runtime.numerics.continuation.continue_branch`.
"""

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.linalg

from rotorgen.runtime.errors import ConvergenceError, ModelError

#: The input names allowed for f_nl.
FORCE_INPUTS = ("q", "qd", "qdd", "t", "omega")
#: The input names allowed for f_ex.
EXCITATION_INPUTS = ("t", "omega")


# -- Fourier machinery --------------------------------------------------------------------------


def default_n_time(H, degree=3):
    """Number of time samples per period that resolves every harmonic of a degree-``degree`` force: 2·degree·H + 1."""
    return 2 * degree * H + 1


def fourier_matrices(H, n_time):
    """The real DFT pair and derivative of the basis (1, cos τ, sin τ, …, cos Hτ, sin Hτ), τ = ωt.

    Returns ``E`` (n_time, 2H+1): basis at τ_m = 2πm/n_time (inverse DFT, coefficients → samples);
    ``E_inv`` (2H+1, n_time): its left inverse (DFT, samples → coefficients), exact for
    trigonometric polynomials of degree < n_time − H; ``nabla`` (2H+1, 2H+1): d/dτ on the coefficients.
    """
    tau = 2 * np.pi * np.arange(n_time) / n_time
    k = np.arange(1, H + 1)
    E = np.empty((n_time, 2 * H + 1))
    E[:, 0] = 1.0
    E[:, 1::2] = np.cos(np.outer(tau, k))
    E[:, 2::2] = np.sin(np.outer(tau, k))
    E_inv = 2.0 / n_time * E.T
    E_inv[0] /= 2.0
    nabla = np.zeros((2 * H + 1, 2 * H + 1))
    for kk in k:  # (a cos + b sin)' = k b cos − k a sin
        nabla[2 * kk - 1, 2 * kk] = kk
        nabla[2 * kk, 2 * kk - 1] = -kk
    return E, E_inv, nabla


def checked_inputs(role, M, D, K, D_omega, H, n_time, degree):
    """(M, D, K, D_ω, H, n_time) of a harmonic-balance system as arrays and integers, or a ModelError naming the
    input (``role`` starts the message): square matrices of one size, H ≥ 0, n_time ≥ 2H + 1 (default
    :func:`default_n_time`)."""
    M, D, K = (np.atleast_2d(np.asarray(a, float)) for a in (M, D, K))
    n = M.shape[0]
    for name, a in (("M", M), ("D", D), ("K", K)):
        if a.shape != (n, n):
            raise ModelError(f"{role}: {name} has shape {a.shape}; allowed is ({n}, {n}) like M")
    D_omega = np.zeros((n, n)) if D_omega is None else np.atleast_2d(np.asarray(D_omega, float))
    if D_omega.shape != (n, n):
        raise ModelError(f"{role}: D_omega has shape {D_omega.shape}; allowed is ({n}, {n})")
    if int(H) != H or H < 0:
        raise ModelError(f"{role}: H = {H!r}; allowed is an integer ≥ 0")
    H = int(H)
    n_time = int(n_time) if n_time is not None else default_n_time(max(H, 1), degree)
    if n_time < 2 * H + 1:
        raise ModelError(f"{role}: n_time = {n_time} for H = {H}; allowed is n_time ≥ 2H + 1 = {2 * H + 1}")
    return M, D, K, D_omega, H, n_time


def damped_newton(residual_and_jacobian, residual, x, tol, max_iter, what, start_name):
    """Newton's method from ``x`` with step halving far from the solution: (x, iterations) of the first full step
    below ``tol``·(1 + ‖x‖); a step that does not lower ‖R‖ is halved (up to 10 times) while it is above
    √tol·(1 + ‖x‖).  ``residual_and_jacobian(x) -> (R, J)``, ``residual(x) -> R``; raises ConvergenceError naming
    ``what`` and the start ``start_name`` otherwise."""
    size = np.inf
    for it in range(1, max_iter + 1):
        R, J = residual_and_jacobian(x)
        dx = np.linalg.solve(J, -R)
        size = np.linalg.norm(dx)
        if size <= tol * (1 + np.linalg.norm(x)):
            return x + dx, it
        step, r = 1.0, np.linalg.norm(R)
        while size > np.sqrt(tol) * (1 + np.linalg.norm(x)) and step > 2**-10 and not np.linalg.norm(residual(x + step * dx)) < r:
            step /= 2
        x = x + step * dx
        if not np.all(np.isfinite(x)):
            break
    raise ConvergenceError(
        f"{what}: Newton did not converge in {max_iter} iterations (last step {size:.3e}, allowed "
        f"{tol:.1e}·(1 + ‖x‖)); give a closer {start_name}"
    )


def input_names(function, allowed, role):
    """The input names of the casadi.Function ``function`` after checking each is in ``allowed``; else
    :class:`ModelError` naming it as ``role``."""
    names = function.name_in()
    bad = [s for s in names if s not in allowed]
    if bad:
        raise ModelError(
            f"{role} '{function.name()}': input name(s) {bad} are not allowed; name its inputs from {list(allowed)}"
        )
    return names


# -- results ------------------------------------------------------------------------------------


def harmonic_amplitudes(C):
    """|a₀| and √(a_k² + b_k²) (…, H+1, n) of coefficient rows C (…, 2H+1, n) (HBSolution's layout)."""
    C = np.asarray(C)
    return np.concatenate([np.abs(C[..., :1, :]), np.hypot(C[..., 1::2, :], C[..., 2::2, :])], axis=-2)


@dataclass(frozen=True)
class HBSolution:
    """A periodic solution by harmonic balance.

    Attributes
    ----------
    omega : base (fundamental) frequency ω of the series, rad/s; the period is T = 2π/ω
    H : number of harmonics; n_time : time samples per period of the AFT
    coefficients : (2H+1, n), rows (a₀, a₁, b₁, …, a_H, b_H) of each coordinate, in its unit (m, rad)
    amplitude : (H+1, n), |a₀| and √(a_k² + b_k²) of harmonic k of each coordinate
    residual_norm : ‖R(Q, ω)‖₂ at the solution, in the unit of the forces (N)
    iterations : Newton iterations taken
    nonsmooth : what the method did with non-smooth forces ("smooth" when there are none)
    """

    omega: float
    H: int
    n_time: int
    coefficients: np.ndarray
    amplitude: np.ndarray
    residual_norm: float
    iterations: int
    nonsmooth: str = "smooth"

    @property
    def Q(self):
        """The unknown vector, harmonic-major, shape (n(2H+1),)."""
        return self.coefficients.ravel()

    @property
    def period(self):
        """T = 2π/ω, s."""
        return 2 * np.pi / self.omega

    def q(self, t, derivative=0):
        """The time-domain reconstruction: q(t) or its ``derivative``-th time derivative, shape (n, len(t))."""
        t = np.atleast_1d(np.asarray(t, float))
        k = np.arange(1, self.H + 1)
        c, s = self.coefficients[1::2], self.coefficients[2::2]
        phase = np.outer(k, self.omega * t) + derivative * np.pi / 2  # d/dt cos x = cos(x + π/2)
        scale = (k * self.omega)[:, None] ** derivative
        out = (c.T @ (scale * np.cos(phase))) + (s.T @ (scale * np.sin(phase)))
        if derivative == 0:
            out = out + self.coefficients[0][:, None]
        return out


@dataclass(frozen=True)
class HillResult:
    """Floquet exponents of a harmonic-balance solution by Hill's method.

    Attributes
    ----------
    exponents : (2n,) complex Floquet exponents λ, 1/s (selected from the Hill spectrum)
    multipliers : (2n,) complex Floquet multipliers exp(λT)
    stable : all |multipliers| < 1 (within 1e-9 of the unit circle counts as not stable)
    sorting : "imag" (smallest |Im λ|) or "symmetric" (eigenvector centred on harmonic 0)
    exponent_sum : Σ λ, real part, 1/s
    liouville_reference : (1/T) ∮ tr A(t) dt, 1/s (Liouville: equal to Σ λ for the exact exponents)
    liouville_error : |Σ λ − (1/T)∮ tr A dt|, the accuracy diagnostic, 1/s
    """

    exponents: np.ndarray
    multipliers: np.ndarray
    stable: bool
    sorting: str
    exponent_sum: float
    liouville_reference: float
    liouville_error: float


@dataclass(frozen=True)
class HBBranch:
    """A branch of periodic solutions continued in ω.

    Attributes
    ----------
    omega : (p,) base frequencies, rad/s, in arclength order
    coefficients : (p, 2H+1, n) Fourier coefficients (rows as in HBSolution)
    amplitude : (p, H+1, n) harmonic amplitudes
    stable : (p,) bool from Hill's method, or None when stability was not asked for
    multipliers : (p, 2n) Hill's Floquet multipliers by decreasing modulus, or None
    folds : list of HBSolution, the folds (saddle-node points) located by the continuation
    special : the continuation's other special points (SpecialPoint: "BP", "PD", "NS")
    status, message : how and why the continuation stopped
    H, n_time, nonsmooth : as in HBSolution
    """

    omega: np.ndarray
    coefficients: np.ndarray
    amplitude: np.ndarray
    stable: object
    multipliers: object
    folds: list = field(default_factory=list)
    special: list = field(default_factory=list)
    status: str = "completed"
    message: str = ""
    H: int = 0
    n_time: int = 0
    nonsmooth: str = "smooth"


# -- the harmonic-balance system ----------------------------------------------------------------


class HarmonicBalance:
    """The harmonic-balance equations of one second-order system for H harmonics (module docstring).

    Parameters
    ----------
    M, D, K : (n, n) mass, damping and stiffness matrices (kg, N s/m, N/m or their rotational units)
    H : number of harmonics of the base frequency ω
    f_nl : casadi.Function of inputs named from ``q, qd, qdd, t, omega`` (q, q̇, q̈ of the nonlinear
        coordinates, shape (m,); time t, s; base frequency ω, rad/s), output 0 the force f_nl (m,) on the
        left-hand side; or None for a linear system
    f_ex : casadi.Function of inputs named from ``t, omega``, output 0 the excitation (n,); or None
    nl_dofs : indices (m,) of the coordinates f_nl acts on; default all n
    D_omega : (n, n) damping proportional to ω (the rotor's ν G when the speed is Ω = ν ω); default 0
    n_time : AFT samples per period; default ``default_n_time(H, degree)``; at least 2H + 1
    degree : polynomial degree of f_nl for the default n_time
    nonsmooth : the note carried into results: what was done with non-smooth forces
    jacobian : "ad" (CasADi's AD through the AFT chain, as casadi.Functions) or "structured" (the structured
        derivative of :mod:`rotorgen.runtime.numerics.hb_structured`, NumPy; much faster to build for large n_time·H)

    Attributes
    ----------
    n, m, H, n_time, N : coordinates, nonlinear coordinates, harmonics, samples, unknowns n(2H+1)
    residual : ``hb_residual(Q, omega) -> R``, both (N,), the G(u, λ) of a continuation (a casadi.Function, or NumPy for "structured")
    jacobian : casadi.Function ``hb_jacobian(Q, omega) -> (dR_dQ (N, N), dR_domega (N,))`` by AD
    hill : casadi.Function ``hb_hill(Q, omega) -> (Lambda0, Lambda1, Lambda2)``, the Hill matrices
    trace_A : casadi.Function ``hb_trace_A(Q, omega) -> tr_A``, tr A(t) of the linearisation at the samples (1, n_time)
    """

    def __init__(self, M, D, K, H, f_nl=None, f_ex=None, nl_dofs=None, D_omega=None, n_time=None, degree=3, nonsmooth="smooth",
                 jacobian="ad"):
        self.M, self.D, self.K, self.D_omega, self.H, self.n_time = checked_inputs("harmonic balance", M, D, K, D_omega,
                                                                                  H, n_time, degree)
        self.n = n = self.M.shape[0]
        H = self.H
        self.nl_dofs = np.arange(n) if nl_dofs is None else np.asarray(nl_dofs, int).ravel()
        self.m = len(self.nl_dofs) if f_nl is not None else 0
        if f_nl is not None:
            input_names(f_nl, FORCE_INPUTS, "f_nl")
            if f_nl.size1_out(0) * f_nl.size2_out(0) != self.m:
                raise ModelError(
                    f"f_nl '{f_nl.name()}': output has {f_nl.numel_out(0)} entries; allowed is one per nl_dof ({self.m})"
                )
        if f_ex is not None:
            input_names(f_ex, EXCITATION_INPUTS, "f_ex")
        self.f_nl, self.f_ex = f_nl, f_ex
        self.nonsmooth = nonsmooth
        self.N = n * (2 * H + 1)
        self.E, self.E_inv, self.nabla = fourier_matrices(H, self.n_time)
        if jacobian == "ad":
            self._build()
        elif jacobian == "structured":
            from rotorgen.runtime.numerics.hb_structured import Structured

            st = Structured(self)
            self.residual, self.jacobian, self.hill, self.trace_A = st.residual, st.jacobian, st.hill, st.trace_A
        else:
            raise ModelError(f"harmonic balance: jacobian = {jacobian!r}; allowed are 'ad' and 'structured'")

    # -- construction -----------------------------------------------------------------------
    def _forces(self, Qm, Qdm, Qddm, omega):
        """F̂_nl − F̂_ex as an (n, 2H+1) coefficient matrix, and the sample Jacobians of f_nl (AFT)."""
        n, nt = self.n, self.n_time
        sym = type(Qm)
        E_T, E_inv_T = ca.DM(self.E.T), ca.DM(self.E_inv.T)
        t = ca.DM(2 * np.pi * np.arange(nt) / nt).T / omega
        F = sym.zeros(n, 2 * self.H + 1)
        sample_jac = {key: sym.zeros(self.m, self.m * nt) for key in ("qd", "qdd")}
        if self.f_nl is not None:
            S, names = self.nl_dofs.tolist(), self.f_nl.name_in()
            samples = {
                "q": ca.mtimes(Qm[S, :], E_T),
                "qd": ca.mtimes(Qdm[S, :], E_T),
                "qdd": ca.mtimes(Qddm[S, :], E_T),
                "t": t,
                "omega": omega,
            }
            args = [samples[name] for name in names]
            f_t = self.f_nl.map(nt)(*args)
            f_t = f_t[0] if isinstance(f_t, (list, tuple)) else f_t
            F[S, :] = F[S, :] + ca.mtimes(f_t, E_inv_T)
            # ∂f/∂q̇ and ∂f/∂q̈ at each sample (m×m blocks side by side), for Liouville's trace
            for key in sample_jac:
                if key in names:
                    jac = self.f_nl.factory(f"{self.f_nl.name()}_d{key}", names, [f"jac:{self.f_nl.name_out(0)}:{key}"])
                    sample_jac[key] = jac.map(nt)(*args)
        if self.f_ex is not None:
            args = {"t": t, "omega": omega}
            fe = self.f_ex.map(nt)(**{s: args[s] for s in self.f_ex.name_in()})[self.f_ex.name_out(0)]
            F = F - ca.mtimes(fe, E_inv_T)
        return F, sample_jac["qd"], sample_jac["qdd"]

    def _residual(self, Q, Qd, Qdd, omega):
        """R with the velocity and acceleration coefficients given separately (for Hill's Λ₁, Λ₂)."""
        n, nh = self.n, 2 * self.H + 1
        Qm, Qdm, Qddm = (ca.reshape(x, n, nh) for x in (Q, Qd, Qdd))
        F, dF_dqd, dF_dqdd = self._forces(Qm, Qdm, Qddm, omega)
        D = ca.DM(self.D) + omega * ca.DM(self.D_omega)
        R = ca.mtimes(ca.DM(self.M), Qddm) + ca.mtimes(D, Qdm) + ca.mtimes(ca.DM(self.K), Qm) + F
        return ca.vec(R), dF_dqd, dF_dqdd

    def _build(self):
        N, n = self.N, self.n
        sym = ca.SX if self.f_nl is None or self.f_nl.is_a("SXFunction") else ca.MX
        Q, Qd, Qdd, omega = sym.sym("Q", N), sym.sym("Qd", N), sym.sym("Qdd", N), sym.sym("omega")
        Nab = ca.DM(np.kron(self.nabla, np.eye(n)))
        vel, acc = omega * ca.mtimes(Nab, Q), omega**2 * ca.mtimes(Nab, ca.mtimes(Nab, Q))
        R_sep, dF_dqd, dF_dqdd = self._residual(Q, Qd, Qdd, omega)
        R = ca.substitute([R_sep], [Qd, Qdd], [vel, acc])[0]
        self.residual = ca.Function("hb_residual", [Q, omega], [R], ["Q", "omega"], ["R"])
        self.jacobian = ca.Function(
            "hb_jacobian", [Q, omega], [ca.jacobian(R, Q), ca.jacobian(R, omega)], ["Q", "omega"], ["dR_dQ", "dR_domega"]
        )
        # Hill: y = e^{λt} p(t): ẏ ↦ ω∇P + λP, ÿ ↦ ω²∇²P + 2λω∇P + λ²P.
        J_Qd = ca.substitute([ca.jacobian(R_sep, Qd)], [Qd, Qdd], [vel, acc])[0]
        J_Qdd = ca.substitute([ca.jacobian(R_sep, Qdd)], [Qd, Qdd], [vel, acc])[0]
        L1 = J_Qd + 2 * omega * ca.mtimes(J_Qdd, Nab)
        self.hill = ca.Function(
            "hb_hill", [Q, omega], [ca.jacobian(R, Q), L1, J_Qdd], ["Q", "omega"], ["Lambda0", "Lambda1", "Lambda2"]
        )
        # tr A(t_m) = −tr((M + ∂f/∂q̈)⁻¹ (D + ωD_ω + ∂f/∂q̇)) per sample, with the samples' Jacobians.
        dF_dqd, dF_dqdd = (ca.substitute([x], [Qd, Qdd], [vel, acc])[0] for x in (dF_dqd, dF_dqdd))
        S, m = self.nl_dofs.tolist(), self.m
        traces = []
        for k in range(self.n_time):
            Mt, Dt = ca.DM(self.M), ca.DM(self.D) + omega * ca.DM(self.D_omega)
            if m:
                Mt, Dt = sym(Mt), sym(Dt)
                Mt[S, S] = Mt[S, S] + dF_dqdd[:, k * m : (k + 1) * m]
                Dt[S, S] = Dt[S, S] + dF_dqd[:, k * m : (k + 1) * m]
            traces.append(-ca.trace(ca.solve(Mt, Dt)))
        self.trace_A = ca.Function("hb_trace_A", [Q, omega], [ca.horzcat(*traces)], ["Q", "omega"], ["tr_A"])

    # -- solutions --------------------------------------------------------------------------
    def guess(self, solution):
        """Q of an HBSolution (of any H and the same n) padded with zeros or truncated to this H, shape (N,)."""
        C = np.zeros((2 * self.H + 1, self.n))
        rows = min(C.shape[0], solution.coefficients.shape[0])
        C[:rows] = solution.coefficients[:rows]
        return C.ravel()

    def _as_Q(self, Q0, omega):
        if Q0 is None:  # the linear response: R is affine in Q when f_nl = 0
            Z = np.zeros(self.N)
            return Z - np.linalg.solve(np.asarray(self.jacobian(Z, omega)[0]), np.asarray(self.residual(Z, omega)).ravel())
        if isinstance(Q0, HBSolution):
            return self.guess(Q0)
        Q0 = np.asarray(Q0, float).ravel()
        if Q0.size != self.N:
            raise ModelError(f"harmonic balance: initial Q has {Q0.size} entries; allowed is n(2H+1) = {self.N}")
        return Q0

    def solution(self, Q, omega, iterations=0):
        """The HBSolution of coefficient vector ``Q`` (N,) at base frequency ``omega`` (rad/s)."""
        C = np.asarray(Q, float).reshape(2 * self.H + 1, self.n)
        amp = harmonic_amplitudes(C)
        res = float(np.linalg.norm(np.asarray(self.residual(Q, omega)).ravel()))
        return HBSolution(float(omega), self.H, self.n_time, C, amp, res, iterations, self.nonsmooth)

    def coefficients_along(self, Q, omegas):
        """The coefficients (p, 2H+1, n) at p points (Q (p, N), ``omegas`` (p,)) of a branch: Q itself."""
        return np.asarray(Q, float).reshape(len(np.atleast_1d(omegas)), 2 * self.H + 1, self.n)

    def solve(self, omega, Q0=None, tol=1e-12, max_iter=40):
        """Newton on R(Q, ω) = 0 at fixed ``omega`` (rad/s) from ``Q0`` (vector, HBSolution, or None: the linear response).

        Far from the solution a step that does not lower ‖R‖ is halved (up to 10 times); converged when a
        full Newton step is below ``tol``·(1 + ‖Q‖); raises ConvergenceError otherwise.
        """
        Q = self._as_Q(Q0, omega)

        def residual_and_jacobian(Q):
            return np.asarray(self.residual(Q, omega)).ravel(), np.asarray(self.jacobian(Q, omega)[0])

        Q, it = damped_newton(residual_and_jacobian, lambda Q: np.asarray(self.residual(Q, omega)).ravel(), Q, tol,
                              max_iter, f"harmonic balance at ω = {omega:.8g} rad/s, H = {self.H}", "Q0")
        return self.solution(Q, omega, it)

    def unknowns(self, solution):
        """The unknown vector of an HBSolution (:meth:`guess`), the u of a continuation."""
        return self.guess(solution)

    def zero_problem(self, stability=True, sorting="imag"):
        """This system's :func:`zero_problem`."""
        return zero_problem(self, stability, sorting)

    # -- stability --------------------------------------------------------------------------
    def hill_stability(self, solution, sorting="imag"):
        """Floquet exponents and multipliers of ``solution`` by Hill's method (module docstring), as a HillResult.

        ``sorting`` "imag": the 2n eigenvalues of least |Im λ| (Lazarus & Thomas 2010); "symmetric": the 2n
        whose eigenvectors' spectrum is centred on harmonic 0 (Guillot, Lazarus, Thomas, Vergez & Cochelin 2020).
        """
        if sorting not in ("imag", "symmetric"):
            raise ModelError(f"hill_stability: sorting = {sorting!r}; allowed are 'imag' and 'symmetric'")
        Q, omega, N, n = solution.Q, solution.omega, self.N, self.n
        L0, L1, L2 = (np.asarray(x) for x in self.hill(Q, omega))
        # Companion linearisation of (Λ₀ + λΛ₁ + λ²Λ₂)P = 0, z = (P, λP): with Λ₂ (the mass's blocks) invertible
        # the standard problem of [[0, I], [−Λ₂⁻¹Λ₀, −Λ₂⁻¹Λ₁]] (a third of the QZ's cost), else A z = λ B z.
        vectors = sorting == "symmetric"
        try:
            lu = scipy.linalg.lu_factor(L2, check_finite=True)
            singular = np.linalg.cond(L2) > 1e12
        except (ValueError, np.linalg.LinAlgError):
            singular = True
        if not singular:
            A = np.block([[np.zeros((N, N)), np.eye(N)], [-scipy.linalg.lu_solve(lu, L0), -scipy.linalg.lu_solve(lu, L1)]])
            out = scipy.linalg.eig(A, right=vectors, overwrite_a=True)
        else:
            A = np.block([[np.zeros((N, N)), np.eye(N)], [-L0, -L1]])
            B = np.block([[np.eye(N), np.zeros((N, N))], [np.zeros((N, N)), L2]])
            out = scipy.linalg.eig(A, B, right=vectors)
        lam, vec = out if vectors else (out, None)
        finite = np.isfinite(lam)
        lam = lam[finite]
        vec = vec[:N, finite] if vectors else None
        if sorting == "imag":
            order = np.argsort(np.abs(lam.imag), kind="stable")
        else:
            P = vec.reshape(2 * self.H + 1, n, -1)
            k = np.arange(1, self.H + 1)
            plus = np.abs(P[1::2] - 1j * P[2::2]) ** 2  # |c_{+k}|² ∝ |a_k − i b_k|²
            minus = np.abs(P[1::2] + 1j * P[2::2]) ** 2
            power = np.abs(P[0]) ** 2 + np.sum(plus + minus, axis=0) / 4
            centre = np.sum(k[:, None, None] * (plus - minus), axis=(0, 1)) / 4 / np.sum(power, axis=0)
            order = np.argsort(np.abs(centre), kind="stable")
        chosen = _one_per_class(lam[order], omega, 2 * n)
        mult = np.exp(chosen * solution.period)
        trace = float(np.mean(np.asarray(self.trace_A(Q, omega))))
        total = float(np.sum(chosen).real)
        stable = bool(np.all(np.abs(mult) < 1 - 1e-9))
        return HillResult(chosen, mult, stable, sorting, total, trace, abs(total - trace))


def _one_per_class(candidates, omega, count, tol=1e-6):
    """The first ``count`` of ``candidates`` (in order of preference) that are distinct modulo iω, closed under
    conjugation.

    λ and λ + ikω (k ≠ 0) give the same multiplier exp(λT); a truncated Hill spectrum holds both copies of an
    exponent on the edge of the strip |Im λ| ≤ ω/2, i.e. of a negative real multiplier: a ± iω/2 are one class.
    Sorting by |Im λ| alone then takes the pair and drops the class next to it, which Liouville's sum shows.
    Such an edge exponent is snapped onto the edge (Im λ = ±ω/2 exactly), so its multiplier comes out real.
    Candidates are taken with their conjugates (the spectrum of a real problem is conjugate-closed); a pair that
    would overflow ``count`` is passed over for the next single (real or edge) class.
    """
    def same_class(a, b):
        d = a - b
        k = round(d.imag / omega)
        return k != 0 and abs(d - 1j * k * omega) <= tol * (abs(a) + omega)

    def on_edge(lam):
        k = round(-2 * lam.imag / omega)
        return k != 0 and abs(2 * lam.imag + k * omega) <= tol * (abs(lam) + omega), k

    chosen = []
    for lam in candidates:
        if len(chosen) >= count:
            break
        if any(same_class(lam, c) or abs(lam - c) <= tol * (abs(lam) + omega) for c in chosen):
            continue
        edge, k = on_edge(lam)
        if edge:
            chosen.append(complex(lam.real, -k * omega / 2))
        elif abs(lam.imag) <= tol * (abs(lam) + omega):
            chosen.append(complex(lam.real, 0.0))
        elif len(chosen) + 2 <= count:
            chosen += [lam, np.conj(lam)]
    if len(chosen) < count:  # the classes ran out (an ill-resolved spectrum): the next candidates, made real
        rest = [c for c in candidates if all(abs(c - x) > tol * (abs(c) + omega) for x in chosen)]
        chosen += [complex(c.real, 0.0) for c in rest[: count - len(chosen)]]
    return np.array(chosen)


# -- continuation in ω --------------------------------------------------------------------------


def zero_problem(hb, stability=True, sorting="imag"):
    """R(Q, ω) = 0 as a :class:`rotorgen.runtime.numerics.continuation.ZeroProblem` in λ = ω (rad/s).

    With ``stability`` the problem is "periodic": its monodromy is a real matrix with Hill's multipliers as
    eigenvalues (:meth:`HarmonicBalance.hill_stability`), so the continuation's stability, period-doubling
    and Neimark–Sacker tests run on Hill's spectrum.
    """
    from rotorgen.runtime.numerics.continuation import ZeroProblem, real_form
    from rotorgen.runtime.errors import ContinuationError

    def evaluate(Q, omega):
        R = np.asarray(hb.residual(Q, omega)).ravel()
        J_Q, J_w = hb.jacobian(Q, omega)
        return R, np.asarray(J_Q), np.asarray(J_w).ravel()

    def monodromy(Q, omega, J_Q):
        mu = hb.hill_stability(hb.solution(Q, omega), sorting).multipliers
        try:
            return real_form(mu, "Hill's selected Floquet multipliers")
        except ContinuationError as e:
            raise ConvergenceError(f"{e}: the selection cut through a pair; try sorting='symmetric' or more harmonics") from e

    kind = "periodic" if stability else "algebraic"
    return ZeroProblem(evaluate, hb.N, kind, monodromy if stability else None, "omega", hb.nonsmooth)


def continue_omega(hb, omega_start, omega_end, Q0=None, ds=0.02, ds_max=0.1, stability=True, sorting="imag", **options):
    """Continue the periodic solutions of ``hb`` in ω from ``omega_start`` (rad/s) until ω passes ``omega_end``.

    Pseudo-arclength continuation by :func:`rotorgen.runtime.numerics.continuation.continue_branch` (steps ``ds`` up to
    ``ds_max`` in (Q, ω); ``options`` go to it), from the Newton solution at ``omega_start`` from ``Q0``; its
    folds are the zeros of the tangent's ω component, localised on the branch.  ``stability`` adds Hill's
    method at every point.  Returns an HBBranch.

    ``hb`` is a :class:`HarmonicBalance` or a
    :class:`rotorgen.runtime.numerics.hb_condensed.CondensedHarmonicBalance` (unknowns on the nonlinear coordinates only,
    stability from the monodromy along the orbit); the branch holds every coordinate either way.
    """
    from rotorgen.runtime.numerics.continuation import continue_branch

    first = hb.solve(omega_start, Q0)
    direction = 1 if omega_end > omega_start else -1
    branch = continue_branch(
        hb.zero_problem(stability, sorting), hb.unknowns(first), first.omega, h0=ds, h_max=ds_max, direction=direction,
        lam_range=(min(omega_start, omega_end), max(omega_start, omega_end)), **options,
    )
    if branch.status == "gave up":
        raise ConvergenceError(f"harmonic-balance continuation, H = {hb.H}: {branch.message}")
    folds = [hb.solution(f.u, f.lam) for f in branch.points_of("fold")]
    C = hb.coefficients_along(branch.u, branch.lam)
    return HBBranch(
        omega=branch.lam,
        coefficients=C,
        amplitude=harmonic_amplitudes(C),
        stable=branch.stable if stability else None,
        multipliers=branch.spectrum if stability else None,
        folds=folds,
        special=[p for p in branch.special if p.kind != "fold"],
        status=branch.status,
        message=branch.message,
        H=hb.H,
        n_time=hb.n_time,
        nonsmooth=hb.nonsmooth,
    )
