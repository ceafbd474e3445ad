"""Harmonic balance of a second-order system, its alternating frequency–time evaluation, Hill stability and
continuation in ω.

    M q̈ + (D + ω D_ω) q̇ + K q + f_nl(q, q̇, q̈, t, ω) = f_ex(t, ω)

is balanced on H harmonics of ω (the series of :mod:`rotorgen.runtime.numerics.fourier`), the forces by AFT (Cameron &
Griffin 1989) and R(Q, ω) with its Jacobian by CasADi's AD or in the structured form of
:mod:`rotorgen.runtime.numerics.hb_structured`; stability by Hill's method (Lazarus & Thomas 2010), with Liouville's
formula as its accuracy diagnostic.  The method, the sampling rule and the base frequency below the excitation:
docs/harmonic_balance.md.
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

from rotorgen.runtime.errors import ContinuationError, ConvergenceError, ModelError
from rotorgen.runtime.numerics.continuation import Branch, ZeroProblem
from rotorgen.runtime.numerics.fourier import (EXCITATION_INPUTS, FORCE_INPUTS, HBSolution, checked_inputs,
                                               damped_newton, fourier_matrices, harmonic_amplitudes, input_names)
from rotorgen.runtime.numerics.hb_structured import Structured
from rotorgen.runtime.numerics.spectra import real_form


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



# -- continuation in ω, shared with the condensed form --------------------------------------


class OmegaContinuation:
    """The continuation in ω of a harmonic balance (:class:`HarmonicBalance`, and the condensed one of
    :mod:`rotorgen.runtime.numerics.hb_condensed`): its ``continue_branch``, from its ``solve``, ``unknowns`` and
    ``zero_problem``."""

    def continue_branch(self, omega_range, start=None, h0: float = 0.02, h_max: float = 0.1, stability: bool = True,
                        sorting: str = "imag", **options) -> Branch:
        """Continue the periodic solutions in ω from the Newton solution at ``omega_range[0]`` until ω passes
        ``omega_range[1]``.

        Parameters
        ----------
        omega_range : (ω_a, ω_b), rad/s: from ω_a towards ω_b
        start : the start of Newton at ω_a: an unknown vector, an HBSolution, or None (the linear response)
        h0, h_max : first and largest step, arclength in (unknowns, ω)
        stability : add the stability at every point (Hill's method, or the condensed form's monodromy), and with it
            the period-doubling and Neimark–Sacker tests; folds are found either way, from the tangent
        sorting : Hill's selection of the exponents ("imag" or "symmetric"; :meth:`HarmonicBalance.hill_stability`)
        options : for :meth:`rotorgen.runtime.numerics.continuation.ZeroProblem.continue_branch`

        Returns
        -------
        Branch : ``u`` the unknowns (Q, or the condensed Y), ``lam`` ω (rad/s), its spectrum the multipliers; the
        coefficients of every coordinate are ``coefficients_along(branch.u, branch.lam)``, a point's solution
        ``solution(u, lam)``.  Raises ConvergenceError where the continuation gave up.
        """
        omega_start, omega_end = (float(w) for w in omega_range)
        first = self.solve(omega_start, start)
        direction = 1 if omega_end > omega_start else -1
        branch = self.zero_problem(stability, sorting).continue_branch(
            self.unknowns(first), first.omega, h0=h0, h_max=h_max, direction=direction,
            lam_range=(min(omega_start, omega_end), max(omega_start, omega_end)), **options,
        )
        if branch.status == "gave up":
            raise ConvergenceError(f"harmonic-balance continuation, H = {self.H}: {branch.message}")
        return branch


# -- the harmonic-balance system ----------------------------------------------------------------


class HarmonicBalance(OmegaContinuation):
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
        """Q of an HBSolution (of any H and the same n) padded with zeros or truncated to this H.

        Parameters
        ----------
        solution : HBSolution

        Returns
        -------
        ndarray of shape (N,)
        """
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
        """The HBSolution of coefficient vector ``Q`` at base frequency ``omega``.

        Parameters
        ----------
        Q, omega : ndarray of shape (N,), float
            the coefficients; ω (rad/s).
        iterations : int, default 0
            the Newton iterations recorded.

        Returns
        -------
        HBSolution
        """
        C = np.asarray(Q, float).reshape(2 * self.H + 1, self.n)
        amp = harmonic_amplitudes(C)
        res = float(np.linalg.norm(np.asarray(self.residual(Q, omega)).ravel()))
        return HBSolution(float(omega), self.H, self.n_time, C, amp, res, iterations, self.nonsmooth)

    def coefficients_along(self, Q, omegas):
        """The coefficients at p points of a branch: Q itself.

        Parameters
        ----------
        Q, omegas : ndarray of shape (p, N), (p,)
            the unknowns and ω (rad/s) of the points.

        Returns
        -------
        ndarray of shape (p, 2H+1, n)
        """
        return np.asarray(Q, float).reshape(len(np.atleast_1d(omegas)), 2 * self.H + 1, self.n)

    def solve(self, omega, Q0=None, tol=1e-12, max_iter=40):
        """Newton on R(Q, ω) = 0 at fixed ``omega`` from ``Q0``.

        Far from the solution a step that does not lower ‖R‖ is halved (up to 10 times); converged when a
        full Newton step is below ``tol``·(1 + ‖Q‖).

        Parameters
        ----------
        omega : float
            ω (rad/s).
        Q0 : ndarray of shape (N,), HBSolution or None
            a vector, an HBSolution, or None (default): the linear response.
        tol, max_iter : float, int
            default 1e-12, 40.

        Returns
        -------
        HBSolution

        Raises
        ------
        ConvergenceError, ModelError
            where Newton does not converge; where ``Q0`` has another size.
        """
        Q = self._as_Q(Q0, omega)

        def residual_and_jacobian(Q):
            return np.asarray(self.residual(Q, omega)).ravel(), np.asarray(self.jacobian(Q, omega)[0])

        Q, it = damped_newton(residual_and_jacobian, lambda Q: np.asarray(self.residual(Q, omega)).ravel(), Q, tol,
                              max_iter, f"harmonic balance at ω = {omega:.8g} rad/s, H = {self.H}", "Q0")
        return self.solution(Q, omega, it)

    def unknowns(self, solution):
        """The unknown vector of an HBSolution (:meth:`guess`), the u of a continuation.

        Parameters
        ----------
        solution : HBSolution

        Returns
        -------
        ndarray of shape (N,)
        """
        return self.guess(solution)

    def zero_problem(self, stability=True, sorting="imag"):
        """This system's :func:`zero_problem`."""
        return zero_problem(self, stability, sorting)

    # -- stability --------------------------------------------------------------------------
    def hill_stability(self, solution, sorting="imag"):
        """Floquet exponents and multipliers of ``solution`` by Hill's method (module docstring), as a HillResult.

        Parameters
        ----------
        solution : HBSolution
        sorting : str, default "imag"
            "imag": the 2n eigenvalues of least |Im λ| (Lazarus & Thomas 2010); "symmetric": the 2n whose
            eigenvectors' spectrum is centred on harmonic 0 (Guillot, Lazarus, Thomas, Vergez & Cochelin 2020).

        Returns
        -------
        HillResult

        Raises
        ------
        ModelError
            where ``sorting`` is neither.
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


# -- the zero problem in ω --------------------------------------------------------------------


def zero_problem(hb, stability=True, sorting="imag"):
    """R(Q, ω) = 0 as a :class:`rotorgen.runtime.numerics.continuation.ZeroProblem` in λ = ω (rad/s).

    With ``stability`` the problem is "periodic": its monodromy is a real matrix with Hill's multipliers as
    eigenvalues (:meth:`HarmonicBalance.hill_stability`), so the continuation's stability, period-doubling
    and Neimark–Sacker tests run on Hill's spectrum.

    Parameters
    ----------
    hb : HarmonicBalance
    stability : bool, default True
    sorting : str, default "imag"
        of :meth:`HarmonicBalance.hill_stability`.

    Returns
    -------
    ZeroProblem
        its monodromy raises ConvergenceError where Hill's selection cut through a pair.
    """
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
