"""Harmonic balance condensed onto the nonlinear coordinates, and Floquet multipliers along its orbit.

The system is that of :mod:`rotorgen.runtime.numerics.harmonic_balance`,

    M q̈ + (D + ω D_ω) q̇ + K q + Sᵀ f_nl(S q, S q̇, S q̈, t, ω) = f_ex(t, ω),

linear in all but the m coordinates y = S q (``nl_dofs``): a shaft with a few bearing and seal nodes, a chain
with one nonlinear spring.  In complex form, harmonic k of q, c_k = a_k − i b_k (q = Re Σ c_k e^{ikωt}), obeys

    Z_k(ω) c_k = f̂_ex,k − Sᵀ f̂_nl,k,      Z_k(ω) = K − (kω)² M + ikω (D + ω D_ω),

so the linear coordinates follow from the nonlinear forces, and the harmonic balance reduces to the m(2H + 1)
coefficients Y of y (receptance condensation; Krack & Gross 2019, *Harmonic Balance for Nonlinear Vibration
Problems*, ch. 3):

    R(Y, ω) = Y + H(ω) F̂(Y, ω) − Y_ex(ω) = 0,    H_k = S Z_k⁻¹ Sᵀ,   Y_ex,k = S Z_k⁻¹ f̂_ex,k,

with F̂ the AFT of f_nl at the samples of y (as in the full method).  This is the full method's residual
S(ω)Q + F̂ − F̂_ex with the linear rows solved exactly: the same solutions, with m(2H + 1) unknowns instead of
n(2H + 1), and the linear part costs H + 1 complex n × n solves per ω.  Where Z_k is singular (a rotor whose only
supports are its nonlinear bearings: K has rigid-body modes, Z_0 = K) a stiffness K_s on the nonlinear
coordinates is moved from the force to the linear part, K' = K + Sᵀ K_s S, f' = f_nl − K_s y (an identity);
``stiffness_shift`` sets it.

**Floquet multipliers** come from the monodromy matrix of the variational equation along the orbit, not from
Hill's method (whose eigenproblem has the full 2n(2H + 1) size).  With x = (δq, δq̇) the variational equation
is x' = (A₀ + B(t)) x: A₀ the constant linear part, and B(t) = U Ĵ(t) W of rank ≤ m, U = [0; −M⁻¹Sᵀ],
W x = (S δq, S δq̇, S (A₀x)_q̇) and Ĵ = (I + J_q̈ S M⁻¹ Sᵀ)⁻¹ [J_q, J_q̇, J_q̈] with the force's Jacobians J
at the orbit (the q̈-dependence of a seal's inertia solved for).  One period is integrated by Lawson's
integrating-factor Runge–Kutta of order 4 (Lawson 1967, SIAM J. Numer. Anal. 4: 372–380; Hochbruck &
Ostermann 2010, Acta Numerica 19, §2.3): the linear part exactly through e^{A₀h/2}, the low-rank part by the
classical RK4, so the stiff, heavily damped high modes of A₀ set no step limit.  Each step's map is
Φ_j = e^{A₀h} + (low-rank terms), built for all steps at once; the monodromy is their product.  Its accuracy
diagnostic is Liouville's formula, det Φ = exp(∮ tr A dt), tr A = tr A₀ + tr(Ĵ W U), as for shooting.
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.numerics.harmonic_balance import EXCITATION_INPUTS, FORCE_INPUTS, ConvergenceError, HBSolution, checked_inputs, damped_newton, fourier_matrices, harmonic_amplitudes, input_names
from rotorgen.runtime.compile import BufferedCall
from rotorgen.runtime.numerics.continuation import split_trivial
from rotorgen.runtime.numerics.hb_structured import with_jacobians


#: With the default Lawson steps, _monodromy doubles them while Liouville's check |ln |det Φ| − ∮ tr A dt| is above
#: LIOUVILLE_TOL·max(1, |∮ tr A dt|), at most MAX_STEP_DOUBLINGS times.  Relative, since ln det Φ sums the logarithms
#: of every multiplier, heavily damped ones included: the 40-state chain of the AUTO benchmark has ∮ tr A dt from
#: −1000 to −3000 and errors up to 2e-5 at its 152 steps (1.2e-8 relative, multipliers to 5e-6: never doubled); the
#: turbocharger's whirl cycle needs two doublings.
LIOUVILLE_TOL = 1e-6
MAX_STEP_DOUBLINGS = 3

#: The force Jacobians at the Lawson stage times are evaluated at most this many times per call, so that Ctrl-C and
#: SIGTERM take effect between calls: a signal waits for the running call, and one call at the 10,529 stage times of
#: the turbocharger's whirl cycle (averaged ball contacts) took 7 s; 1024 take under 1 s.  The last call is padded.
STAGE_CHUNK = 1024


def _dense(f):
    """``f`` with every output stored dense (for :class:`rotorgen.runtime.compile.BufferedCall`)."""
    ins = [f.sx_in(i) if f.is_a("SXFunction") else f.mx_in(i) for i in range(f.n_in())]
    return ca.Function(f.name(), ins, [ca.densify(o) for o in f.call(ins)], f.name_in(), f.name_out())


def _conjugate_pairs(lam):
    """Index p of each complex pair (λ_p, λ_p+1 = conj λ_p, Im λ_p > 0), as LAPACK orders the eigenpairs of a real
    matrix (the eigenvectors conjugate too); None if ``lam`` is not laid out that way."""
    p = np.flatnonzero(lam.imag > 0)
    if np.any(p + 1 >= lam.size) or np.any(lam[np.minimum(p + 1, lam.size - 1)] != np.conj(lam[p])):
        return None
    if np.count_nonzero(lam.imag) != 2 * p.size:
        return None
    return p


def _to_real_rows(X, pairs):
    """T X for X whose rows of each pair are conjugate: rows (x_p, x̄_p) become (x_p + x̄_p, i(x_p − x̄_p)) =
    (2 Re x_p, −2 Im x_p); the other rows are real."""
    if pairs is None:
        return X
    out = X.real.copy()
    out[pairs] *= 2
    out[pairs + 1] = -2 * X[pairs].imag
    return out


def _to_real_columns(X, pairs):
    """X T⁻¹ for X whose columns of each pair are conjugate: columns (x_p, x̄_p) become ((x_p + x̄_p)/2,
    i(x̄_p − x_p)/2) = (Re x_p, Im x_p); the other columns are real."""
    if pairs is None:
        return X
    out = X.real.copy()
    out[..., pairs + 1] = X[..., pairs].imag
    return out


def _product(d, Ut, Vt, pairs, group=8):
    """Π_j (diag d + Ut Vt_j), j = 0 … s−1 (the Lawson steps' maps in the modal coordinates ξ; d (N,), Ut (N, r),
    Vt (s, r, N)), in the real modal coordinates T ξ when ``pairs`` is given (T Π T⁻¹, real: a quarter of the
    complex flops).

    The steps are taken ``group`` at a time: the product of k consecutive maps is D^k + Ũ P̃ with the same
    Ũ = [D^{k−1}Ut … Ut] for every group and P̃ = [P_0; …; P_{k−1}], P_i = V_i D^i + Σ_{l<i} (V_i D^{i−1−l} Ut) P_l
    (by induction on Π_{i+1} = (D + Ut V_i) Π_i), built for all groups at once; the groups' maps, formed densely in
    one product, are then multiplied pairwise (log₂(s/k) batched products): about the flops of the step-by-step
    product, in a few dozen NumPy calls instead of s."""
    s, r, N = Vt.shape
    X = np.eye(N) if pairs is not None else np.eye(N, dtype=complex)
    k = min(group, s)
    full = s // k * k
    for start, stop, size in ((0, full, k), (full, s, s - full)):
        if stop == start:
            continue
        V = Vt[start:stop].reshape(-1, size, r, N)  # (groups, size, r, N)
        groups = V.shape[0]
        powers = d[None, :] ** np.arange(size + 1)[:, None]  # D^p, p = 0 … size
        Ug = (powers[size - 1::-1, :, None] * Ut).transpose(1, 0, 2).reshape(N, size * r)  # [D^{size−1}Ut … Ut]
        Pt = np.empty((groups, size * r, N), complex)  # rows i·r … (i+1)·r − 1: P_i
        for i in range(size):
            Pi = Pt[:, i * r:(i + 1) * r]
            np.multiply(V[:, i], powers[i], out=Pi)
            if i:  # + Σ_l (V_i D^{i−1−l} Ut) P_l, l = 0 … i−1: [D^{i−1}Ut … Ut] is Ũ's last i·r columns
                Pi += (V[:, i].reshape(-1, N) @ Ug[:, (size - i) * r:]).reshape(groups, r, i * r) @ Pt[:, :i * r]
        dk = powers[size]
        if pairs is not None:
            Ug, Pt = _to_real_rows(Ug, pairs), _to_real_columns(Pt, pairs)
        maps = Ug @ Pt  # (groups, N, N): each group's map D^k + Ũ P̃, then their product by pairs
        diag = np.arange(N)
        maps[:, diag, diag] += dk.real if pairs is not None else dk
        if pairs is not None:  # T D^k T⁻¹: [[Re, Im], [−Im, Re]] on each pair
            maps[:, pairs, pairs + 1] += dk[pairs].imag
            maps[:, pairs + 1, pairs] -= dk[pairs].imag
        while len(maps) > 1:  # later maps on the left: M_{g−1} ⋯ M_1 M_0
            odd = maps[-1:] if len(maps) % 2 else maps[:0]
            maps = np.concatenate([maps[1:len(maps) - len(odd):2] @ maps[0:len(maps) - len(odd):2], odd])
        X = maps[0] @ X
    return X


@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers of a periodic solution from its monodromy matrix (module docstring).

    Attributes
    ----------
    monodromy : (2n, 2n) monodromy matrix Φ(T) of x = (δq, δq̇)
    multipliers : (2n,) its eigenvalues, by decreasing modulus
    stable : all |multipliers| < 1 (within 1e-9 of the unit circle counts as not stable)
    steps : Lawson RK4 steps over the period
    log_det : ln |det Φ|, summed over the steps' maps (det Φ itself underflows for heavily damped modes)
    liouville_reference : ∮ tr A(t) dt (Liouville: equal to ln det Φ for the exact Φ)
    liouville_error : |ln |det Φ| − ∮ tr A dt|, the accuracy diagnostic
    """

    monodromy: np.ndarray
    multipliers: np.ndarray
    stable: bool
    steps: int
    log_det: float
    liouville_reference: float
    liouville_error: float


class CondensedHarmonicBalance:
    """The harmonic balance of one second-order system reduced to its nonlinear coordinates (module docstring).

    Parameters (those of :class:`rotorgen.runtime.numerics.harmonic_balance.HarmonicBalance`, f_nl required)
    ----------
    M, D, K : (n, n) mass, damping and stiffness matrices; D_omega : (n, n) damping ∝ ω, default 0
    H : number of harmonics of the base frequency ω (rad/s)
    f_nl : casadi.Function of inputs named from ``q, qd, qdd, t, omega`` on the m coordinates ``nl_dofs``,
        output 0 the force (m,) on the left-hand side
    f_ex : casadi.Function of inputs named from ``t, omega``, output 0 the excitation (n,); or None
    nl_dofs : indices (m,) of the nonlinear coordinates
    n_time : AFT samples per period; default ``default_n_time(H, degree)``
    nonsmooth : the note carried into results: what was done with non-smooth forces
    stiffness_shift : K_s, scalar or (m, m), N/m, moved from the force to the linear part (module docstring)
    floquet_steps : Lawson RK4 steps per period for the monodromy; default (None) at least max(8(2H + 1), 64), which
        gives the multipliers of the 40-state Duffing chain of benchmarks/continuation_vs_auto.py (H = 9) to 4e-6
        (error ∝ steps⁻⁴; Liouville's check tells; the steps cost little beside the rest of a point), and at least
        4 T ω_nl, ω_nl = max over the orbit of √ρ(S M⁻¹Sᵀ J_q) + ρ(S M⁻¹Sᵀ J_q̇), the fastest rate the nonlinear
        forces add (a stiff Hertz contact); then doubled while Liouville's check is above LIOUVILLE_TOL (relative)

    Attributes
    ----------
    n, m, H, n_time : coordinates, nonlinear coordinates, harmonics, samples
    N : unknowns m(2H + 1), harmonic-major: ``Y[j·m + a]`` is basis function j of nonlinear coordinate a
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
        self._cache, self._maps, self._state, self._g_value = {}, {}, {}, None
        self._stage_calls = {}  # samples per call -> the mapped force Jacobians (``_stage_jacobians``)
        self._modes = self._modal()

    # -- the linear part, per ω ----------------------------------------------------------------
    def _modal(self):
        """The state-space modes (λ, V) of the linear part, where it does not depend on ω (D_ω = 0) and they are
        well conditioned: Z(iν)⁻¹ = [I 0] V (iν − Λ)⁻¹ V⁻¹ [0; M⁻¹], exact with all 2n modes.  None otherwise
        (then the receptances come from direct solves, whose errors say what is singular)."""
        if np.any(self.D_omega):
            return None
        try:
            md = self._state_modes(0.0)  # the decomposition the monodromy uses too
        except ModelError:
            return None
        lam = md["lam"]
        if md["cond"] > 1e8 or np.min(np.abs(lam)) < 1e-12 * np.max(np.abs(lam)):
            return None  # (nearly) defective, or a rigid-body mode
        n, S = self.n, self.nl_dofs
        return dict(lam=lam, top=md["V"][:n], left=md["V"][:n][S], right=md["right"], right_S=md["right"][:, S])

    def _excitation(self, omega):
        """f̂_ex and its total ω-derivative (at fixed τ) as complex harmonics (H+1, n); not to be modified (cached)."""
        if self._g is None:
            zero = np.zeros((self.H + 1, self.n), complex)
            return zero, zero
        if self._g_value is not None:
            return self._g_value
        t = self.tau / omega
        g, gt, gw = self._g(t.reshape(1, -1), omega)
        out = self._complex((g @ self.E_inv.T).T), self._complex(((gw - gt * t / omega) @ self.E_inv.T).T)
        if self._g_fixed:
            self._g_value = out
        return out

    def _linear(self, omega, speed=None):
        """Receptances H_k (H+1, m, m) and the linear response Y_ex,k (H+1, m), with their ω-derivatives, at
        ``omega`` (cached for two values).  ``speed``: the factor of D_ω when it is not ω (a limit cycle's speed
        parameter); then the ω-derivatives are at fixed speed and sHc, sYex are the speed-derivatives."""
        key = (float(omega), None if speed is None else float(speed))
        if key in self._cache:
            return self._cache[key]
        F_ex, dF_ex = self._excitation(omega)
        k = np.arange(self.H + 1)
        if self._modes is not None:  # modal expansion: O((H + 1)·2n·m²)
            md = self._modes
            d = 1.0 / (1j * k[:, None] * omega - md["lam"])  # (H+1, 2n)
            dd = -1j * k[:, None] * d**2
            ex = F_ex @ md["right"].T  # (H+1, 2n): V⁻¹[0; M⁻¹] f̂_ex,k
            dex = dF_ex @ md["right"].T
            L, Rs = md["left"], md["right_S"]
            data = dict(Hc=np.einsum("ar,kr,rb->kab", L, d, Rs), Yex=(d * ex) @ L.T,
                        dHc=np.einsum("ar,kr,rb->kab", L, dd, Rs), dYex=(dd * ex + d * dex) @ L.T)
            if speed is not None:  # D_ω = 0: the linear part does not depend on the speed
                data.update(sHc=np.zeros_like(data["Hc"]), sYex=np.zeros_like(data["Yex"]))
        else:
            data = self._direct(omega, F_ex, dF_ex, speed)
        if len(self._cache) > 1:
            self._cache.clear()
        self._cache[key] = data
        return data

    def _Z(self, omega, speed=None):
        k = np.arange(self.H + 1)[:, None, None]
        speed = omega if speed is None else speed
        return self.K - (k * omega) ** 2 * self.M + 1j * k * omega * (self.D + speed * self.D_omega)

    def _solve_Z(self, omega, rhs, speed=None):
        """Z_k⁻¹ rhs_k for every harmonic, with a clear error where Z_k is singular."""
        Z = self._Z(omega, speed)
        try:
            X = np.linalg.solve(Z, rhs)
        except np.linalg.LinAlgError:
            X = None
        if X is None or not np.all(np.isfinite(X)) or np.max(np.abs(X)) * np.max(np.abs(Z)) > 1e13 * np.max(np.abs(rhs)):
            raise ModelError(
                f"condensed harmonic balance at ω = {omega:.8g} rad/s: the linear part Z_k = K − (kω)²M + ikωD is "
                "singular (the linear system has an undamped mode there, or K a rigid-body mode); set stiffness_shift "
                "(N/m) to a stiffness of the order of the nonlinear forces' (module docstring)"
            )
        return X

    def _direct(self, omega, F_ex, dF_ex, speed=None):
        """The receptances by H + 1 complex n × n solves (D_ω ≠ 0, or ill-conditioned modes); with ``speed``, the
        ω-derivatives at fixed speed and the speed-derivatives too."""
        n, m, S = self.n, self.m, self.nl_dofs
        k = np.arange(self.H + 1)[:, None, None]
        s = omega if speed is None else speed
        dZ_w = -2 * k**2 * omega * self.M + 1j * k * (self.D + s * self.D_omega)  # ∂Z/∂ω at fixed speed
        dZ_s = 1j * k * omega * self.D_omega  # ∂Z/∂speed
        rhs = np.zeros((self.H + 1, n, m + 1), complex)
        rhs[:, S, np.arange(m)] = 1.0
        rhs[:, :, m] = F_ex
        X = self._solve_Z(omega, rhs, speed)  # Z⁻¹[Sᵀ, f̂_ex]
        if speed is None:  # the speed is ω: one total derivative
            drhs = -(dZ_w + dZ_s) @ X
            drhs[:, :, m] += dF_ex
            dX = self._solve_Z(omega, drhs)
            return dict(Hc=X[:, S, :m], Yex=X[:, S, m], dHc=dX[:, S, :m], dYex=dX[:, S, m])
        drhs = np.concatenate([-dZ_w @ X, -dZ_s @ X], axis=2)
        drhs[:, :, m] += dF_ex
        dX = self._solve_Z(omega, drhs, speed)
        return dict(Hc=X[:, S, :m], Yex=X[:, S, m], dHc=dX[:, S, :m], dYex=dX[:, S, m],
                    sHc=dX[:, S, m + 1:2 * m + 1], sYex=dX[:, S, 2 * m + 1])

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
        return self._R(Y, self._linear(omega), self._forces(Y, omega, False)[0]).ravel()

    def evaluate(self, Y, omega):
        """(R (N,), ∂R/∂Y (N, N), ∂R/∂ω (N,)) at (Y, ω)."""
        return self._evaluate(Y, float(omega))[:3]

    def _evaluate(self, Y, omega, speed=None):
        """R, ∂R/∂Y, ∂R/∂ω and, with a ``speed`` apart from ω (:meth:`_linear`), ∂R/∂speed (else None)."""
        L = self._linear(omega, speed)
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
        """The coefficients (2H+1, n) of every coordinate: q_k = Z_k⁻¹(f̂_ex,k − Sᵀ F̂'_k) (F̂' if known);
        ``speed`` as in :meth:`_linear`."""
        omega = float(omega)
        if F is None:
            F = self._forces(Y, omega, False, speed)[0]
        rhs = self._excitation(omega)[0].copy()
        rhs[:, self.nl_dofs] -= self._complex(F)
        if self._modes is not None:
            md = self._modes
            d = 1.0 / (1j * np.arange(self.H + 1)[:, None] * omega - md["lam"])
            return self._real((d * (rhs @ md["right"].T)) @ md["top"].T)
        return self._real(self._solve_Z(omega, rhs[:, :, None], speed)[:, :, 0])

    def coefficients_along(self, Y, omegas):
        """The coefficients (p, 2H+1, n) of every coordinate at p points (Y (p, N), ``omegas`` (p,)) of a branch,
        as :meth:`full_coefficients` gives them one by one, with the linear part by the modal receptances of all
        points at once."""
        omegas = np.asarray(omegas, float).ravel()
        p, S = omegas.size, self.nl_dofs
        Y = np.asarray(Y, float).reshape(p, self.nh, self.m)
        if self._modes is None or p == 0:
            return np.array([self.full_coefficients(y, w) for y, w in zip(Y, omegas)]).reshape(p, self.nh, self.n)
        rhs = np.empty((p, self.nh, self.n))
        for j in range(p):  # one buffered call each of the forces and the excitation (a map over all, slower)
            rhs[j] = self._real(self._excitation(omegas[j])[0])
            rhs[j][:, S] -= self._forces(Y[j], omegas[j], False)[0]
        c = self._complex(rhs.transpose(1, 0, 2))  # (H+1, p, n)
        md = self._modes
        d = 1.0 / (1j * np.arange(self.H + 1)[:, None, None] * omegas[None, :, None] - md["lam"])  # (H+1, p, 2n)
        return self._real((d * (c @ md["right"].T)) @ md["top"].T).transpose(1, 0, 2)

    def solution(self, Y, omega, iterations=0, speed=None):
        """The HBSolution (all n coordinates) of the unknowns ``Y`` (N,) at base frequency ``omega`` (rad/s);
        its residual_norm is ‖R(Y, ω)‖₂ of the condensed residual (m, rad); ``speed`` as in :meth:`_linear`."""
        omega = float(omega)
        F = self._forces(Y, omega, False, speed)[0]
        R = self._R(Y, self._linear(omega, speed), F)
        C = self.full_coefficients(Y, omega, F, speed)
        amp = harmonic_amplitudes(C)
        return HBSolution(omega, self.H, self.n_time, C, amp, float(np.linalg.norm(R)), iterations, self.nonsmooth)

    def solve(self, omega, Y0=None, tol=1e-12, max_iter=40):
        """Newton on R(Y, ω) = 0 at fixed ``omega`` (rad/s) from ``Y0`` (vector, HBSolution, or None: the linear
        response); converged when a full step is below ``tol``·(1 + ‖Y‖); a step that does not lower ‖R‖ is halved
        (up to 10 times).  Returns an HBSolution of all coordinates; raises ConvergenceError."""
        if Y0 is None:
            Y = self._real(self._linear(float(omega))["Yex"]).ravel()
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
        """Floquet multipliers of ``solution`` (an HBSolution of this system) from the monodromy of the variational
        equation, by Lawson's RK4 with ``steps`` steps per period (default ``floquet_steps``); a FloquetResult."""
        Mono, Xi, s, log_det, ref = self._monodromy(self.unknowns(solution), solution.omega, steps)
        mult = np.linalg.eigvals(Xi)
        mult = mult[np.argsort(-np.abs(mult), kind="stable")]
        return FloquetResult(Mono, mult, bool(np.all(np.abs(mult) < 1 - 1e-9)), s, log_det, ref, abs(log_det - ref))

    def _rate(self, Jq, Jqd, G):
        """ω_nl = √ρ(G (J_q − K_s)) + ρ(G J_q̇), 1/s, at the samples where they are largest: the fastest rate the
        forces add."""
        def rho(A):  # the spectral radius at the sample of largest Frobenius norm (not at every sample: cost)
            GA = G @ A
            k = int(np.argmax(np.sum(GA * GA, axis=(1, 2))))
            return float(np.max(np.abs(np.linalg.eigvals(GA[k]))))

        return np.sqrt(rho(Jq)) + rho(Jqd)

    def _state_modes(self, speed):
        """The eigen-decomposition A₀ = V Λ V⁻¹ of the linear part with D + speed·D_ω and the variational equation's
        low-rank factors in modal coordinates (U = V⁻¹[0; −M⁻¹Sᵀ], W = W_x V), cached where A₀ does not depend on
        the speed (the forced system's speed is ω)."""
        omega = speed
        key = None if not np.any(self.D_omega) else float(omega)
        if key in self._state:
            return self._state[key]
        n = self.n
        Minv = np.linalg.inv(self.M)
        A0 = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ self.K, -Minv @ (self.D + omega * self.D_omega)]])
        lam, V = np.linalg.eig(A0)
        cond = np.linalg.cond(V)
        if not np.isfinite(cond) or cond > 1e10:
            raise ModelError(
                f"condensed harmonic balance at ω = {omega:.8g} rad/s: the linear part's state matrix is (nearly) "
                f"defective (condition of its eigenvectors {cond:.1e}, allowed 1e10), as with a rigid-body mode; set "
                "stiffness_shift (N/m), or take the stability from shooting or HarmonicBalance.hill_stability"
            )
        if len(self._state) > 1:
            self._state.clear()
        Vinv, S = np.linalg.inv(V), self.nl_dofs
        right = Vinv[:, n:] @ Minv  # V⁻¹ [0; M⁻¹], (2n, n): the modal form of a force
        U = -right[:, S]  # V⁻¹ [0; −M⁻¹Sᵀ], (2n, m)
        Wx = np.vstack([np.eye(2 * n)[S], np.eye(2 * n)[n + S], A0[n + S]])  # (3m, 2n): δy, δẏ, S·(A₀x)_q̇
        W = Wx @ V
        pairs = _conjugate_pairs(lam)
        if pairs is None:  # not LAPACK's layout of a real matrix's eigenpairs: stay complex
            Q, Qinv = V, Vinv
        else:  # the real modal basis Q = V T⁻¹ (Re v, Im v of each pair), Q⁻¹ = T V⁻¹
            Q, Qinv = _to_real_columns(V, pairs), _to_real_rows(Vinv, pairs)
        self._state[key] = out = dict(trace=float(np.trace(A0)), G=Minv[np.ix_(S, S)], lam=lam, V=V, Vinv=Vinv,
                                      cond=cond, right=right, U=U, W=W, WU=W @ U, pairs=pairs, Q=Q, Qinv=Qinv)
        return out

    def _monodromy(self, Y, omega, steps=None, speed=None):
        """(Φ, Ξ, steps, ln |det Φ|, ∮ tr A dt): the monodromy by Lawson's RK4 (module docstring), computed in the
        modal coordinates ξ = V⁻¹x of A₀, where e^{A₀h} is the diagonal e^{Λh} and a step costs O(m n²):
        ξ_{j+1} = e^{Λh} ξ_j + Ũ V_j ξ_j (the product by :func:`_product`); Ξ is the monodromy in the real modal
        coordinates Tξ (Re, Im of each conjugate pair), Φ = Q Ξ Q⁻¹ with Q = V T⁻¹.

        With the default steps (``steps`` and ``floquet_steps`` None) the steps are doubled, up to
        ``MAX_STEP_DOUBLINGS`` times, while Liouville's check |ln |det Φ| − ∮ tr A dt| exceeds
        ``LIOUVILLE_TOL``·max(1, |∮ tr A dt|): the rate rule of the class docstring can be short where the forces
        vary fast (the turbocharger's whirl cycle: 6e-3 at its steps, 9e-6 at four times as many)."""
        omega = float(omega)
        T = 2 * np.pi / omega
        speed = omega if speed is None else float(speed)
        md = self._state_modes(speed)
        s = int(steps or self.floquet_steps or max(8 * self.nh, 64))
        Jq, Jqd, Jqdd = self._stage_jacobians(Y, omega, s, speed)
        if steps or self.floquet_steps:
            return self._lawson(omega, speed, md, s, Jq, Jqd, Jqdd)
        need = int(np.ceil(4 * T * self._rate(Jq, Jqd, md["G"])))  # enough steps for the contact's rate too
        if need > s:
            s = need
            Jq, Jqd, Jqdd = self._stage_jacobians(Y, omega, s, speed)
        out = self._lawson(omega, speed, md, s, Jq, Jqd, Jqdd)
        for _ in range(MAX_STEP_DOUBLINGS):
            if abs(out[3] - out[4]) <= LIOUVILLE_TOL * max(1.0, abs(out[4])):
                break
            s *= 2
            out = self._lawson(omega, speed, md, s, *self._stage_jacobians(Y, omega, s, speed))
        return out

    def _lawson(self, omega, speed, md, s, Jq, Jqd, Jqdd):
        """_monodromy's result for ``s`` steps from the stage Jacobians (2s+1, m, m) at the RK4 stage times."""
        m = self.m
        G, lam, U, W, WU = (md[k] for k in ("G", "lam", "U", "W", "WU"))
        h = 2 * np.pi / omega / s
        Jhat = np.linalg.solve(np.eye(m) + Jqdd @ G, np.concatenate([Jq, Jqd, Jqdd], axis=2))  # (2s+1, m, 3m)
        trace = md["trace"] + np.trace(Jhat @ WU, axis1=1, axis2=2).real
        e1 = np.exp(lam * (h / 2))
        e2 = e1 * e1
        U1, U2 = e1[:, None] * U, e2[:, None] * U
        WE1, WE2, WU1 = W * e1, W * e2, W @ U1
        J0, Jh, J1 = Jhat[0:-1:2], Jhat[1::2], Jhat[2::2]  # the stage Jacobians of the s steps

        def times(J, X):  # J (s, m, 3m) @ X (3m, N) as one product
            return (J.reshape(-1, 3 * m) @ X).reshape(s, m, -1)

        JhWE1 = times(Jh, WE1)
        C1 = times(J0, W)                                                   # k1 = U C1 ξ
        C2 = JhWE1 + np.einsum("sab,sbn->san", times(Jh, h / 2 * WU1), C1)  # e^{Λh/2} k2 = U C2 ξ
        C3 = JhWE1 + np.einsum("sab,sbn->san", times(Jh, h / 2 * WU), C2)   # e^{Λh/2} k3 = U C3 ξ
        C4 = times(J1, WE2) + np.einsum("sab,sbn->san", times(J1, h * WU1), C3)  # e^{Λh} k4 = U C4 ξ
        Ut = h / 6 * np.hstack([U2, 2 * U1, U])       # (2n, 3m)
        Vt = np.concatenate([C1, C2 + C3, C4], axis=1)  # (s, 3m, 2n): step j maps ξ to e2 ξ + Ut Vt_j ξ
        Xi = _product(e2, Ut, Vt, md["pairs"])  # the monodromy in the real modal coordinates T ξ (or in ξ)
        Mono = (md["Q"] @ Xi @ md["Qinv"]).real
        if not np.all(np.isfinite(Mono)):
            raise ConvergenceError(f"condensed harmonic balance at ω = {omega:.8g} rad/s (speed {speed:.8g}): the "
                                   f"monodromy matrix is not finite with {s} Lawson steps; take more floquet_steps")
        # ln det of each step's map by the determinant lemma: det(e^{Λh} + Ut Vt_j) = e^{tr Λh} det(I + Vt_j e^{−Λh} Ut)
        small = np.eye(3 * m) + Vt @ (Ut / e2[:, None])
        log_det = float(np.sum(lam.real) * h * s + np.sum(np.log(np.abs(np.linalg.det(small)))))
        ref = float(h / 2 * (np.sum(trace) - (trace[0] + trace[-1]) / 2))  # ∮ tr A dt, trapezoid on the stage grid
        return Mono, Xi, s, log_det, ref

    def _stage_jacobians(self, Y, omega, s, speed=None):
        """J_q − K_s, J_q̇, J_q̈ (2s+1, m, m) of the orbit at t = jh/2, j = 0 … 2s (the RK4 stage times of s steps),
        from the exact Fourier series, :data:`STAGE_CHUNK` times per call."""
        m, H = self.m, self.H
        if s not in self._maps:  # kωt_j = kjπ/s: the basis at the stage times does not depend on ω
            if len(self._maps) > 4:
                self._maps.clear()
            phase = np.outer(np.arange(2 * s + 1) * np.pi / s, np.arange(1, H + 1))
            self._maps[s] = (np.cos(phase), np.sin(phase))
        C, Sn = self._maps[s]
        tj = np.arange(2 * s + 1) * (np.pi / omega / s)
        Ym = np.asarray(Y, float).reshape(self.nh, m)
        kw = np.arange(1, H + 1) * omega
        a, b = Ym[1::2], Ym[2::2]
        y = Ym[0] + C @ a + Sn @ b
        yd = Sn @ (-kw[:, None] * a) + C @ (kw[:, None] * b)
        ydd = -(C @ (kw[:, None] ** 2 * a) + Sn @ (kw[:, None] ** 2 * b))
        n_t = len(tj)
        size = min(n_t, STAGE_CHUNK)
        if size not in self._stage_calls:
            if len(self._stage_calls) > 4:
                self._stage_calls.clear()
            self._stage_calls[size] = BufferedCall(self._f_one.map(size))
        f, parts = self._stage_calls[size], []
        for start in range(0, n_t, size):
            j = np.minimum(np.arange(start, start + size), n_t - 1)  # the last call padded with the last time
            out = f(y[j].T, yd[j].T, ydd[j].T, tj[j].reshape(1, -1), omega if speed is None else speed)
            parts.append([o.reshape(m, size, m)[:, : n_t - start] for o in out[1:4]])
        Jq, Jqd, Jqdd = (np.concatenate([p[i] for p in parts], axis=1).transpose(1, 0, 2) for i in range(3))
        return Jq - self.K_s, Jqd, Jqdd

    # -- continuation ---------------------------------------------------------------------------
    def zero_problem(self, stability=True, sorting=None):
        """R(Y, ω) = 0 as a :class:`rotorgen.runtime.numerics.continuation.ZeroProblem` in λ = ω (rad/s); with
        ``stability`` "periodic", its monodromy that of :meth:`floquet` (``sorting`` is Hill's and unused here).

        No residual-only function is given, so the corrector is Newton's method with the exact Jacobian rather than
        Broyden's: here the Jacobian costs about what the residual does (the condensed unknowns are few and the
        force Jacobians come with the forces), and Newton's fewer iterations make a point cheaper (measured on the
        40-state chain of benchmarks/continuation_vs_auto.py: 2.2–3.6 against 2.7–4.1 ms a point).
        """
        from rotorgen.runtime.numerics.continuation import ZeroProblem

        def monodromy(Y, omega, J_Y):
            return self._monodromy(Y, omega)[0]

        kind = "periodic" if stability else "algebraic"
        return ZeroProblem(self.evaluate, self.N, kind, monodromy if stability else None, "omega", self.nonsmooth)


# -- limit cycles: the autonomous system, ω unknown ---------------------------------------------


@dataclass(frozen=True)
class CondensedCycle:
    """A limit cycle by the condensed harmonic balance.

    Attributes
    ----------
    solution : the HBSolution (all n coordinates; its ``omega`` the cycle's angular frequency, rad/s)
    speed : the parameter value (the factor of D_ω and f_nl's ``omega`` input)
    multipliers : the 2n − 1 nontrivial Floquet multipliers by decreasing modulus (None, and the next four, when
        stability was not asked for)
    trivial : the multiplier taken as the trivial one (nearest to 1); ``trivial_error`` = |trivial − 1|, the
        accuracy diagnostic of an autonomous orbit, with ``liouville_error`` (FloquetResult's)
    stable : all nontrivial |μ| < 1
    steps : the Lawson steps the monodromy took
    """

    solution: HBSolution
    speed: float
    multipliers: np.ndarray
    trivial: complex
    trivial_error: float
    liouville_error: float
    stable: bool
    steps: int = 0

    @property
    def period(self):
        return 2 * np.pi / self.solution.omega


class CondensedLimitCycles:
    """Limit cycles of the autonomous form of a :class:`CondensedHarmonicBalance`'s system,

        M q̈ + (D + p D_ω) q̇ + K q + Sᵀ f_nl(S q, S q̇, S q̈, p) = f_0,

    with the base frequency ω of the harmonic balance an unknown and p (``speed``: a rotor's spin speed, the factor
    of its gyroscopic D_ω, f_nl's ``omega`` input) the parameter.  f_ex must be constant (gravity, a preload).
    The phase is fixed by the condition that the sine coefficient b₁ of nonlinear coordinate ``phase_dof`` vanish
    (the orbit's time origin where that coordinate's fundamental peaks; Krack & Gross 2019, §3.4): unknowns
    u = (Y, ω), N + 1 of them.  Stability from the monodromy along the orbit (Lawson's RK4, as the forced class),
    the trivial multiplier (the phase shift) left out of the stability and bifurcation tests and reported as the
    accuracy diagnostic, as :mod:`rotorgen.runtime.numerics.limit_cycles` does for shooting.
    """

    def __init__(self, hb: CondensedHarmonicBalance, phase_dof: int = 0):
        if hb._g is not None and not hb._g_constant:
            raise ModelError(f"condensed limit cycles: f_ex '{hb.f_ex.name()}' depends on t or omega; allowed is a "
                             "constant force (an autonomous system)")
        if not 0 <= int(phase_dof) < hb.m:
            raise ModelError(f"condensed limit cycles: phase_dof = {phase_dof}; allowed 0 … {hb.m - 1} (an index of "
                             "nl_dofs)")
        self.hb, self.phase = hb, 2 * hb.m + int(phase_dof)  # b₁ of that coordinate in Y
        self.N = hb.N + 1

    def evaluate(self, u, speed):
        """(G (N+1,), ∂G/∂u (N+1, N+1), ∂G/∂speed (N+1,)) at u = (Y, ω)."""
        hb, speed = self.hb, float(speed)
        u = np.asarray(u, float).ravel()
        Y, omega = u[:-1], float(u[-1])
        if not omega > 0:
            raise ConvergenceError(f"condensed limit cycle at speed {speed:.8g}: ω = {omega:.6g} rad/s; the cycle's "
                                   "frequency must stay > 0 (a guess too far from a cycle?)")
        R, J, Jw, Js = hb._evaluate(Y, omega, speed)
        G = np.append(R, Y[self.phase])
        Gu = np.zeros((self.N, self.N))
        Gu[:-1, :-1], Gu[:-1, -1], Gu[-1, self.phase] = J, Jw, 1.0
        return G, Gu, np.append(Js, 0.0)

    def guess(self, omega, amplitude, q0=None, shape=None):
        """u = (Y, ω) of a first guess: y = y₀ + ``amplitude``·Re(s e^{iωt}) on the nonlinear coordinates, with s
        the nonlinear coordinates of ``shape`` ((n,) complex: the critical mode's displacements at a Hopf point,
        e.g. the q part of its eigenvector; default 1 on each) scaled to |s| ≤ 1 and turned so that the phase
        coordinate's s is real (the phase condition), and y₀ those of ``q0`` (n,) (the equilibrium; default 0)."""
        hb = self.hb
        S, k = hb.nl_dofs, self.phase - 2 * hb.m
        s = np.ones(hb.m, complex) if shape is None else np.asarray(shape, complex).ravel()[S]
        if not np.any(s):
            raise ModelError("condensed limit cycles: the shape is zero on the nonlinear coordinates")
        s = s / np.max(np.abs(s))
        if abs(s[k]) > 0:
            s = s * np.conj(s[k]) / abs(s[k])
        Y = np.zeros((hb.nh, hb.m))
        if q0 is not None:
            Y[0] = np.asarray(q0, float).ravel()[S]
        Y[1], Y[2] = amplitude * s.real, -amplitude * s.imag  # Re(s e^{iωt}) = Re s cos ωt − Im s sin ωt
        return np.append(Y.ravel(), float(omega))

    def solve(self, speed, u0, tol=1e-12, max_iter=40, stability=True) -> CondensedCycle:
        """Newton on G(u, speed) = 0 from ``u0`` = (Y, ω); a CondensedCycle, with its multipliers if ``stability``."""
        u = np.asarray(u0, float).ravel()
        if u.size != self.N:
            raise ModelError(f"condensed limit cycles: u0 has {u.size} entries; allowed is N + 1 = {self.N} "
                             "(the unknowns Y and ω)")
        u, _ = damped_newton(lambda u: self.evaluate(u, speed)[:2], lambda u: self.evaluate(u, speed)[0], u, tol,
                             max_iter, f"condensed limit cycle at speed {float(speed):.8g}, H = {self.hb.H}", "u0")
        if np.max(np.abs(u[self.hb.m:-1])) <= 1e-9 * max(1.0, np.max(np.abs(u[:self.hb.m]))):
            raise ConvergenceError(f"condensed limit cycle at speed {float(speed):.8g}: Newton converged to the "
                                   "equilibrium (every harmonic zero, which solves the autonomous balance for any ω), "
                                   "not to a cycle; start from a larger amplitude, or from a settled transient")
        return self.cycle(u, speed, stability=stability)

    def cycle(self, u, speed, steps=None, stability=True) -> CondensedCycle:
        """The CondensedCycle of the unknowns ``u`` at ``speed`` (no solve); ``steps`` Lawson steps (default: the
        class's rule)."""
        u = np.asarray(u, float).ravel()
        hb = self.hb
        sol = hb.solution(u[:-1], u[-1], speed=speed)
        if not stability:
            return CondensedCycle(sol, float(speed), None, None, None, None, None)
        Mono, Xi, s, log_det, ref = hb._monodromy(u[:-1], u[-1], steps, speed)
        trivial, rest = split_trivial(np.linalg.eigvals(Xi))
        return CondensedCycle(sol, float(speed), rest, complex(trivial), float(abs(trivial - 1)),
                              abs(log_det - ref), bool(np.all(np.abs(rest) < 1)), s)

    def zero_problem(self, stability=True):
        """G(u, speed) = 0 as a ZeroProblem in λ = speed; its monodromy the nontrivial multipliers (real form)."""
        from rotorgen.runtime.numerics.continuation import ZeroProblem, real_form

        def monodromy(u, speed, G_u):
            Xi = self.hb._monodromy(u[:-1], u[-1], None, speed)[1]
            return real_form(split_trivial(np.linalg.eigvals(Xi))[1], "the nontrivial Floquet multipliers")

        kind = "periodic" if stability else "algebraic"
        return ZeroProblem(self.evaluate, self.N, kind, monodromy if stability else None, "speed", self.hb.nonsmooth)

    def continuation(self, start: CondensedCycle, speed_end, ds=0.01, ds_max=0.1, stability=True, **options):
        """Continue ``start`` in the speed until it passes ``speed_end``: a Branch (rows u = (Y, ω)), its spectrum the
        nontrivial multipliers, folds, PD and NS of the cycle."""
        from rotorgen.runtime.numerics.continuation import continue_branch

        u0 = np.append(self.hb.unknowns(start.solution), start.solution.omega)
        lo, hi = sorted((start.speed, float(speed_end)))
        return continue_branch(self.zero_problem(stability), u0, start.speed, h0=ds, h_max=ds_max,
                               direction=1 if speed_end > start.speed else -1, lam_range=(lo, hi), **options)

