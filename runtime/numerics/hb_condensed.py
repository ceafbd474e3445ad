"""Harmonic balance condensed onto the nonlinear coordinates by the receptances of the linear part.

The system of :mod:`rotorgen.runtime.numerics.harmonic_balance`, linear in all but the m coordinates y = S q
(``nl_dofs``), reduces to the m(2H + 1) coefficients Y of y (receptance condensation; Krack & Gross 2019, *Harmonic
Balance for Nonlinear Vibration Problems*, ch. 3):

    R(Y, ω) = Y + H(ω) F̂(Y, ω) − Y_ex(ω) = 0,    H_k = S Z_k⁻¹ Sᵀ,   Z_k(ω) = K − (kω)² M + ikω (D + ω D_ω),

the full method's residual with the linear rows solved exactly: the same solutions, and the linear part costs H + 1
complex n × n solves per ω (or a modal expansion).  Floquet multipliers come from the monodromy along the orbit
(:mod:`rotorgen.runtime.numerics.lawson_monodromy`), not from Hill's method.  The derivation, and the stiffness
shift that makes a rotor free on its nonlinear bearings solvable: docs/harmonic_balance.md.
"""

import casadi as ca
import numpy as np

from rotorgen.runtime.compile import BufferedCall, compiled
from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.numerics.continuation import ZeroProblem
from rotorgen.runtime.numerics.fourier import (EXCITATION_INPUTS, FORCE_INPUTS, HBSolution, checked_inputs,
                                               damped_newton, fourier_matrices, harmonic_amplitudes, input_names)
from rotorgen.runtime.numerics.harmonic_balance import OmegaContinuation
from rotorgen.runtime.numerics.hb_structured import with_jacobians
from rotorgen.runtime.numerics.lawson_monodromy import FloquetResult, LawsonMonodromy
from rotorgen.runtime.numerics.receptances import Receptances


def _dense(f):
    """``f`` with every output stored dense (for :class:`rotorgen.runtime.compile.BufferedCall`)."""
    ins = [f.sx_in(i) if f.is_a("SXFunction") else f.mx_in(i) for i in range(f.n_in())]
    return ca.Function(f.name(), ins, [ca.densify(o) for o in f.call(ins)], f.name_in(), f.name_out())



class CondensedHarmonicBalance(OmegaContinuation):
    """The harmonic balance of one second-order system reduced to its nonlinear coordinates (module docstring): its
    parameters are :class:`~rotorgen.runtime.numerics.harmonic_balance.HarmonicBalance`'s, ``f_nl`` required; its
    attributes n, m, H, n_time (coordinates, nonlinear coordinates, harmonics, samples) and N, the unknowns
    m(2H + 1), harmonic-major: ``Y[j·m + a]`` is basis function j of nonlinear coordinate a.

    Parameters
    ----------
    M, D, K, D_omega : ndarray of shape (n, n)
        mass, damping, stiffness, and damping ∝ ω (``D_omega``; default None: 0).
    H, n_time, degree : int
        harmonics of the base frequency ω (rad/s); AFT samples per period, default ``default_n_time(H, degree)``.
    f_nl, f_ex : casadi.Function
        the force on ``nl_dofs`` (inputs named from ``q, qd, qdd, t, omega``, output 0 (m,), on the left-hand side)
        and the excitation (inputs named from ``t, omega``, output 0 (n,); or None).
    nl_dofs, nonsmooth : sequence of int, str
        indices (m,) of the nonlinear coordinates; the note carried into results on the non-smooth forces.
    stiffness_shift : float or ndarray of shape (m, m)
        K_s (N/m), moved from the force to the linear part (docs/harmonic_balance.md).
    floquet_steps : int, optional
        Lawson RK4 steps per period for the monodromy; default ≥ max(8(2H + 1), 64) (benchmarks/continuation_vs_auto.py's
        multipliers to 4e-6; error ∝ steps⁻⁴) and ≥ 4 T max √ρ(S M⁻¹Sᵀ J_q) + ρ(S M⁻¹Sᵀ J_q̇) over the orbit (a stiff
        contact's rate), doubled while Liouville's check is above LIOUVILLE_TOL.
    """

    def __init__(self, M, D, K, H, f_nl, f_ex=None, nl_dofs=None, D_omega=None, n_time=None, degree=3,
                 nonsmooth="smooth", stiffness_shift=0.0, floquet_steps=None):
        self.M, self.D, K, self.D_omega, self.H, self.n_time = checked_inputs("condensed harmonic balance", M, D, K,
                                                                             D_omega, H, n_time, degree)
        self.n = n = self.M.shape[0]
        H = self.H
        self.nh = 2 * H + 1
        if f_nl is None:
            raise ModelError("condensed harmonic balance: f_nl is None; a linear system needs no condensation "
                             "(use HarmonicBalance)")
        self.nl_dofs = np.arange(n) if nl_dofs is None else np.asarray(nl_dofs, int).ravel()
        if len(self.nl_dofs) == 0 or self.nl_dofs.min() < 0 or self.nl_dofs.max() >= n or len(set(self.nl_dofs)) != len(self.nl_dofs):
            raise ModelError(f"condensed harmonic balance: nl_dofs = {self.nl_dofs.tolist()}; allowed are distinct "
                             f"indices 0 … {n - 1}")
        self.m = m = len(self.nl_dofs)
        input_names(f_nl, FORCE_INPUTS, "f_nl")
        if f_nl.numel_out(0) != m:
            raise ModelError(f"f_nl '{f_nl.name()}': output has {f_nl.numel_out(0)} entries; allowed is one per nl_dof ({m})")
        if f_ex is not None:
            input_names(f_ex, EXCITATION_INPUTS, "f_ex")
        shift = np.asarray(stiffness_shift, float)
        self.K_s = shift * np.eye(m) if shift.ndim == 0 else shift
        if self.K_s.shape != (m, m):
            raise ModelError(f"condensed harmonic balance: stiffness_shift has shape {self.K_s.shape}; allowed is a "
                             f"scalar or ({m}, {m})")
        self.K = K.copy()
        self.K[np.ix_(self.nl_dofs, self.nl_dofs)] += self.K_s
        self.f_nl, self.f_ex, self.nonsmooth = f_nl, f_ex, nonsmooth
        self.N = m * self.nh
        self.floquet_steps = int(floquet_steps) if floquet_steps is not None else None
        if self.floquet_steps is not None and self.floquet_steps < 2:
            raise ModelError(f"condensed harmonic balance: floquet_steps = {floquet_steps}; allowed is ≥ 2")
        self.E, self.E_inv, self.nabla = fourier_matrices(H, self.n_time)
        self.E1, self.E2 = self.E @ self.nabla, self.E @ self.nabla @ self.nabla
        self.tau = 2 * np.pi * np.arange(self.n_time) / self.n_time
        sym = ca.SX if f_nl.is_a("SXFunction") else ca.MX
        self._f_one = _dense(with_jacobians(f_nl, m, f_nl.name_in(), sym))  # f and its Jacobians in (q, qd, qdd, t, omega)
        self._f = BufferedCall(self._f_one.map(self.n_time))
        self._g, self._g_fixed, self._g_constant = None, False, True
        if f_ex is not None:
            gsym = ca.SX if f_ex.is_a("SXFunction") else ca.MX
            t, w = gsym.sym("t"), gsym.sym("omega")
            args = {"t": t, "omega": w}
            out = ca.reshape(f_ex(**{k: args[k] for k in f_ex.name_in()})[f_ex.name_out(0)], -1, 1)
            if out.numel() != n:
                raise ModelError(f"f_ex '{f_ex.name()}': output has {out.numel()} entries; allowed is n = {n}")
            g = ca.Function("excitation_with_derivatives", [t, w], [out, ca.jacobian(out, t), ca.jacobian(out, w)])
            self._g = BufferedCall(_dense(g).map(self.n_time))
            # At fixed τ = ωt an excitation of ωt alone (F cos ωt) has the same harmonics at every ω: computed once
            self._g_fixed = not ca.depends_on(ca.substitute(out, t, gsym.sym("tau") / w), w)
            self._g_constant = not (ca.depends_on(out, t) or ca.depends_on(out, w))  # gravity: autonomous
        self.lawson = LawsonMonodromy(self)  # the monodromy along the orbits, and its caches
        self.receptances = Receptances(self)  # the linear part per ω, and its caches

    def _complex(self, C):
        """Real coefficient rows (2H+1, k) → complex harmonics c_j = a_j − i b_j (H+1, k), c_0 = a_0."""
        out = np.empty((self.H + 1,) + C.shape[1:], complex)
        out[0] = C[0]
        out[1:] = C[1::2] - 1j * C[2::2]
        return out

    def _real(self, c):
        """The inverse of :meth:`_complex` (the imaginary part of c_0 dropped: zero for real data)."""
        out = np.empty((self.nh,) + c.shape[1:])
        out[0] = c[0].real
        out[1::2], out[2::2] = c[1:].real, -c[1:].imag
        return out

    def _apply(self, Hc, F):
        """The receptance operator on coefficient rows: Hc (H+1, m, m) complex, F (2H+1, m, …) real → real."""
        c = self._complex(F)
        return self._real(np.einsum("kab,kb...->ka...", Hc, c))

    # -- the nonlinear part ---------------------------------------------------------------------
    def _samples(self, Y, omega):
        Ym = np.asarray(Y, float).reshape(self.nh, self.m)
        return Ym, Ym.T @ self.E.T, omega * Ym.T @ self.E1.T, omega**2 * Ym.T @ self.E2.T, self.tau / omega

    def _forces(self, Y, omega, derivatives, speed=None):
        """F̂' (2H+1, m) and, with ``derivatives``, ∂F̂'/∂Y (2H+1, m, 2H+1, m), ∂F̂'/∂ω (2H+1, m) and ∂F̂'/∂speed
        (None when ``speed`` is None: f_nl's ``omega`` input is ω itself, its derivative part of ∂F̂'/∂ω)."""
        m, nt = self.m, self.n_time
        Ym, y, yd, ydd, t = self._samples(Y, omega)
        out = self._f(y, yd, ydd, t.reshape(1, -1), omega if speed is None else speed)
        f = out[0]
        F = (f @ self.E_inv.T).T - Ym @ self.K_s.T
        if not derivatives:
            return F, None, None, None
        Jq, Jqd, Jqdd = (o.reshape(m, nt, m).transpose(0, 2, 1) for o in out[1:4])  # (m, m, nt)
        dt, dw = (o.reshape(m, nt) for o in out[4:6])
        # ∂F̂_a/∂Y_b = E⁺ [diag J_q,ab E + ω diag J_q̇,ab E∇ + ω² diag J_q̈,ab E∇²] (hb_structured), one product
        X = Jq[..., None] * self.E + omega * Jqd[..., None] * self.E1 + omega**2 * Jqdd[..., None] * self.E2
        dF = (self.E_inv @ X).transpose(2, 0, 3, 1)  # (m, m, 2H+1, 2H+1) -> (j, a, k, b)
        dF -= np.einsum("jk,ab->jakb", np.eye(self.nh), self.K_s)
        total = (np.einsum("abt,bt->at", Jqd, yd / omega) + np.einsum("abt,bt->at", Jqdd, 2 * ydd / omega)
                 - dt * t / omega)  # d/dω at fixed τ: q̇ ∝ ω, q̈ ∝ ω², t = τ/ω
        if speed is None:
            return F, dF, ((total + dw) @ self.E_inv.T).T, None
        return F, dF, (total @ self.E_inv.T).T, (dw @ self.E_inv.T).T

    # -- residual and Jacobian ------------------------------------------------------------------
    def _R(self, Y, L, F):
        """R = Y + H F̂' − Y_ex as coefficient rows (2H+1, m), from the linear data L and the forces F̂'."""
        return np.asarray(Y, float).reshape(self.nh, self.m) + self._apply(L["Hc"], F) - self._real(L["Yex"])

    def residual(self, Y, omega):
        """R(Y, ω) (N,), in the unit of the nonlinear coordinates (m, rad)."""
        omega = float(omega)
        return self._R(Y, self.receptances.linear(omega), self._forces(Y, omega, False)[0]).ravel()

    def evaluate(self, Y, omega):
        """(R (N,), ∂R/∂Y (N, N), ∂R/∂ω (N,)) at (Y, ω)."""
        return self._evaluate(Y, float(omega))[:3]

    def _evaluate(self, Y, omega, speed=None):
        """R, ∂R/∂Y, ∂R/∂ω and, with a ``speed`` apart from ω (:meth:`rotorgen.runtime.numerics.receptances.Receptances.linear`), ∂R/∂speed (else None)."""
        L = self.receptances.linear(omega, speed)
        F, dF, dFw, dFs = self._forces(Y, omega, True, speed)
        R = self._R(Y, L, F)
        J = np.eye(self.N) + self._apply(L["Hc"], dF.reshape(self.nh, self.m, self.N)).reshape(self.N, self.N)
        Jw = self._apply(L["dHc"], F) + self._apply(L["Hc"], dFw) - self._real(L["dYex"])
        if speed is None:
            return R.ravel(), J, Jw.ravel(), None
        Js = self._apply(L["sHc"], F) + self._apply(L["Hc"], dFs) - self._real(L["sYex"])
        return R.ravel(), J, Jw.ravel(), Js.ravel()

    def jacobian(self, Y, omega):
        """(∂R/∂Y (N, N), ∂R/∂ω (N,)), the signature of HarmonicBalance.jacobian."""
        return self.evaluate(Y, omega)[1:]

    # -- solutions ------------------------------------------------------------------------------
    def unknowns(self, solution):
        """Y of an HBSolution of this system (any H: padded with zeros or truncated), shape (N,)."""
        C = np.zeros((self.nh, self.m))
        rows = min(self.nh, solution.coefficients.shape[0])
        C[:rows] = solution.coefficients[:rows][:, self.nl_dofs]
        return C.ravel()

    def full_coefficients(self, Y, omega, F=None, speed=None):
        """The coefficients of every coordinate: q_k = Z_k⁻¹(f̂_ex,k − Sᵀ F̂'_k).

        Parameters
        ----------
        Y, omega : ndarray of shape (N,), float
            the unknowns; ω (rad/s).
        F, speed : ndarray, float, optional
            F̂' if known; ``speed`` as in :meth:`rotorgen.runtime.numerics.receptances.Receptances.linear`.

        Returns
        -------
        ndarray of shape (2H+1, n)
        """
        omega = float(omega)
        if F is None:
            F = self._forces(Y, omega, False, speed)[0]
        rhs = self.receptances.excitation(omega)[0].copy()
        rhs[:, self.nl_dofs] -= self._complex(F)
        if self.receptances.modes is not None:
            md = self.receptances.modes
            d = 1.0 / (1j * np.arange(self.H + 1)[:, None] * omega - md["lam"])
            return self._real((d * (rhs @ md["right"].T)) @ md["top"].T)
        return self._real(self.receptances.solve_Z(omega, rhs[:, :, None], speed)[:, :, 0])

    def coefficients_along(self, Y, omegas):
        """The coefficients (p, 2H+1, n) of every coordinate at p points (Y (p, N), ``omegas`` (p,)) of a branch,
        as :meth:`full_coefficients` gives them one by one, with the linear part by the modal receptances of all
        points at once."""
        omegas = np.asarray(omegas, float).ravel()
        p, S = omegas.size, self.nl_dofs
        Y = np.asarray(Y, float).reshape(p, self.nh, self.m)
        if self.receptances.modes is None or p == 0:
            return np.array([self.full_coefficients(y, w) for y, w in zip(Y, omegas)]).reshape(p, self.nh, self.n)
        rhs = np.empty((p, self.nh, self.n))
        for j in range(p):  # one buffered call each of the forces and the excitation (a map over all, slower)
            rhs[j] = self._real(self.receptances.excitation(omegas[j])[0])
            rhs[j][:, S] -= self._forces(Y[j], omegas[j], False)[0]
        c = self._complex(rhs.transpose(1, 0, 2))  # (H+1, p, n)
        md = self.receptances.modes
        d = 1.0 / (1j * np.arange(self.H + 1)[:, None, None] * omegas[None, :, None] - md["lam"])  # (H+1, p, 2n)
        return self._real((d * (c @ md["right"].T)) @ md["top"].T).transpose(1, 0, 2)

    def solution(self, Y, omega, iterations=0, speed=None):
        """The HBSolution (all n coordinates) of the unknowns ``Y`` at base frequency ``omega``.

        Parameters
        ----------
        Y, omega, iterations : ndarray of shape (N,), float, int
            the unknowns; ω (rad/s); the Newton iterations recorded (default 0).
        speed : float, optional
            as in :meth:`rotorgen.runtime.numerics.receptances.Receptances.linear`.

        Returns
        -------
        HBSolution
            its residual_norm is ‖R(Y, ω)‖₂ of the condensed residual (m, rad).
        """
        omega = float(omega)
        F = self._forces(Y, omega, False, speed)[0]
        R = self._R(Y, self.receptances.linear(omega, speed), F)
        C = self.full_coefficients(Y, omega, F, speed)
        amp = harmonic_amplitudes(C)
        return HBSolution(omega, self.H, self.n_time, C, amp, float(np.linalg.norm(R)), iterations, self.nonsmooth)

    def solve(self, omega, Y0=None, tol=1e-12, max_iter=40):
        """Newton on R(Y, ω) = 0 at fixed ``omega`` from ``Y0``; an HBSolution of all coordinates.

        Parameters
        ----------
        omega : float
            ω (rad/s).
        Y0 : ndarray, HBSolution or None
            a vector (m(2H+1) or n(2H+1) entries), an HBSolution, or None (default): the linear response.
        tol, max_iter : float, int
            converged when a full step is below ``tol``·(1 + ‖Y‖); a step that does not lower ‖R‖ is
            halved (up to 10 times); default 1e-12, 40.

        Returns
        -------
        HBSolution

        Raises
        ------
        ConvergenceError, ModelError
            where Newton does not converge; where ``Y0`` has another size.
        """
        if Y0 is None:
            Y = self._real(self.receptances.linear(float(omega))["Yex"]).ravel()
        elif isinstance(Y0, HBSolution):
            Y = self.unknowns(Y0)
        else:
            Y = np.asarray(Y0, float).ravel()
            if Y.size == self.n * self.nh:  # the coefficients of every coordinate (a guess of the full method)
                Y = Y.reshape(self.nh, self.n)[:, self.nl_dofs].ravel()
            if Y.size != self.N:
                raise ModelError(f"condensed harmonic balance: initial Y has {Y.size} entries; allowed is m(2H+1) = "
                                 f"{self.N} (or n(2H+1) = {self.n * self.nh}, the coefficients of every coordinate)")
        Y, it = damped_newton(lambda Y: self.evaluate(Y, omega)[:2], lambda Y: self.residual(Y, omega), Y, tol, max_iter,
                              f"condensed harmonic balance at ω = {omega:.8g} rad/s, H = {self.H}", "Y0")
        return self.solution(Y, omega, it)

    # -- stability: the monodromy along the orbit ----------------------------------------------
    def floquet(self, solution, steps=None):
        """Floquet multipliers of ``solution`` (of this system) from the variational equation's monodromy (Lawson RK4).

        Parameters
        ----------
        solution : HBSolution
        steps : int, optional
            steps per period; default ``floquet_steps``.

        Returns
        -------
        FloquetResult
        """
        Mono, Xi, s, log_det, ref = self.lawson.monodromy(self.unknowns(solution), solution.omega, steps)
        mult = np.linalg.eigvals(Xi)
        mult = mult[np.argsort(-np.abs(mult), kind="stable")]
        return FloquetResult(Mono, mult, bool(np.all(np.abs(mult) < 1 - 1e-9)), s, log_det, ref, abs(log_det - ref))

    # -- continuation ---------------------------------------------------------------------------
    def zero_problem(self, stability=True, sorting=None):
        """R(Y, ω) = 0 as a :class:`rotorgen.runtime.numerics.continuation.ZeroProblem` in λ = ω (rad/s); with
        ``stability`` "periodic", its monodromy that of :meth:`floquet` (``sorting`` is Hill's and unused here).

        No residual-only function is given, so the corrector is Newton's method with the exact Jacobian rather than
        Broyden's: here the Jacobian costs about what the residual does (the condensed unknowns are few and the
        force Jacobians come with the forces), and Newton's fewer iterations make a point cheaper (measured on the
        40-state chain of benchmarks/continuation_vs_auto.py: 2.2–3.6 against 2.7–4.1 ms a point).
        """
        def monodromy(Y, omega, J_Y):
            return self.lawson.monodromy(Y, omega)[0]

        kind = "periodic" if stability else "algebraic"
        return ZeroProblem(self.evaluate, self.N, kind, monodromy if stability else None, "omega", self.nonsmooth)


def compile_forces(hb):
    """``hb``'s f_nl with its Jacobians compiled to C (:func:`rotorgen.runtime.compile.compiled`, cached on disk):
    the same numbers, about 9× faster than CasADi's virtual machine on the turbocharger's averaged contacts (1,342
    instructions, compiled in 0.4 s); the virtual machine where no compiler is found.

    Parameters
    ----------
    hb : CondensedHarmonicBalance
        changed in place.
    """
    hb._f_one = compiled(hb._f_one)
    hb._f = BufferedCall(hb._f_one.map(hb.n_time))
    hb.lawson.clear_calls()
