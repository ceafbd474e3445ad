"""Floquet multipliers of a condensed harmonic-balance orbit from the monodromy of its variational equation, by
Lawson's integrating-factor Runge–Kutta of order 4.

With x = (δq, δq̇) the variational equation along the orbit is x' = (A₀ + B(t)) x, A₀ the constant linear part and
B(t) = U Ĵ(t) W of rank ≤ m (the nonlinear coordinates').  One period is integrated through e^{A₀h/2} exactly and the
low-rank part by the classical RK4 (Lawson 1967, SIAM J. Numer. Anal. 4: 372–380; Hochbruck & Ostermann 2010, Acta
Numerica 19, §2.3), in the modal coordinates of A₀, all steps' maps at once; Liouville's formula is the accuracy
diagnostic.  The derivation: docs/harmonic_balance.md.
"""

from dataclasses import dataclass

import numpy as np

from rotorgen.runtime.compile import BufferedCall
from rotorgen.runtime.errors import ConvergenceError, ModelError

#: With the default Lawson steps, LawsonMonodromy.monodromy doubles them while Liouville's check |ln |det Φ| − ∮ tr A dt| is above
#: LIOUVILLE_TOL·max(1, |∮ tr A dt|), at most MAX_STEP_DOUBLINGS times.  Relative, since ln det Φ sums the logarithms
#: of every multiplier, heavily damped ones included: the 40-state chain of the AUTO benchmark has ∮ tr A dt from
#: −1000 to −3000 and errors up to 2e-5 at its 152 steps (1.2e-8 relative, multipliers to 5e-6: never doubled); the
#: turbocharger's whirl cycle needs two doublings.
LIOUVILLE_TOL = 1e-6
MAX_STEP_DOUBLINGS = 3
#: With a ``multiplier_tol``, LawsonMonodromy.monodromy compares the multipliers of modulus at least this at s steps
#: and at s/2 (the even stage times of s, no force evaluated again) instead of Liouville's check: the strongly
#: damped ones, which Liouville's sum is dominated by and stability does not depend on, are left out.
MULTIPLIER_FLOOR = 0.1

#: The force Jacobians at the Lawson stage times are evaluated at most this many times per call, so that Ctrl-C and
#: SIGTERM take effect between calls: a signal waits for the running call, and one call at the 10,529 stage times of
#: the turbocharger's whirl cycle (averaged ball contacts) took 7 s; 1024 take under 1 s.  The last call is padded.
STAGE_CHUNK = 1024


def _multipliers_agree(fine, coarse, tol):
    """Whether every eigenvalue of modulus ≥ MULTIPLIER_FLOOR of ``fine`` is within ``tol`` of one of ``coarse``'s."""
    a, b = np.linalg.eigvals(fine), np.linalg.eigvals(coarse)
    a = a[np.abs(a) >= MULTIPLIER_FLOOR]
    return bool(a.size == 0 or np.max(np.min(np.abs(a[:, None] - b[None, :]), axis=1)) <= tol)


def _interleave(even, odd):
    """The rows even[0], odd[0], even[1], …, even[-1] (one more even row than odd)."""
    out = np.empty((len(even) + len(odd),) + even.shape[1:], dtype=np.result_type(even, odd))
    out[0::2], out[1::2] = even, odd
    return out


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


def _rows(d, X, pairs):
    """D X in the real modal coordinates T ξ (``pairs`` given) or in ξ (None): D = diag d in ξ, T D T⁻¹ the 2×2
    blocks [[Re d_p, Im d_p], [−Im d_p, Re d_p]] on each pair.  d (..., N), X (..., N, k), broadcast."""
    if pairs is None:
        return d[..., :, None] * X
    out = d.real[..., :, None] * X
    im = d[..., pairs].imag[..., None]
    out[..., pairs, :] += im * X[..., pairs + 1, :]
    out[..., pairs + 1, :] -= im * X[..., pairs, :]
    return out


def _columns(X, d, pairs):
    """X D in the real modal coordinates T ξ (``pairs`` given) or in ξ (None), D as in :func:`_rows`.
    X (..., k, N), d (..., N), broadcast."""
    if pairs is None:
        return X * d[..., None, :]
    out = X * d.real[..., None, :]
    im = d[..., pairs].imag[..., None, :]
    out[..., :, pairs] -= im * X[..., :, pairs + 1]
    out[..., :, pairs + 1] += im * X[..., :, pairs]
    return out


def _product(d, Ut, Vt, pairs, group=8):
    """Π_j (D + Ut Vt_j), j = 0 … s−1 (the Lawson steps' maps; D = diag d in the modal coordinates ξ, d (N,), Ut
    (N, r), Vt (s, r, N)), in the real modal coordinates T ξ when ``pairs`` is given (Ut, Vt real there, D the 2×2
    blocks of :func:`_rows`: a quarter of the complex flops), else in ξ.

    The steps are taken ``group`` at a time: the product of k consecutive maps is D^k + Ũ P̃ with the same
    Ũ = [D^{k−1}Ut … Ut] for every group and P̃ = [P_0; …; P_{k−1}], P_i = V_i D^i + Σ_{l<i} (V_i D^{i−1−l} Ut) P_l
    (by induction on Π_{i+1} = (D + Ut V_i) Π_i), built for all groups at once; the groups' maps, formed densely in
    one product, are then multiplied pairwise (log₂(s/k) batched products): about the flops of the step-by-step
    product, in a few dozen NumPy calls instead of s."""
    s, r, N = Vt.shape
    dtype = float if pairs is not None else complex
    X = np.eye(N, dtype=dtype)
    k = min(group, s)
    full = s // k * k
    for start, stop, size in ((0, full, k), (full, s, s - full)):
        if stop == start:
            continue
        V = Vt[start:stop].reshape(-1, size, r, N)  # (groups, size, r, N)
        groups = V.shape[0]
        powers = d[None, :] ** np.arange(size + 1)[:, None]  # D^p, p = 0 … size
        Ug = _rows(powers[size - 1::-1], Ut, pairs).transpose(1, 0, 2).reshape(N, size * r)  # [D^{size−1}Ut … Ut]
        Pt = np.empty((groups, size * r, N), dtype)  # rows i·r … (i+1)·r − 1: P_i
        for i in range(size):
            Pi = Pt[:, i * r:(i + 1) * r]
            Pi[...] = _columns(V[:, i], powers[i], pairs)
            if i:  # + Σ_l (V_i D^{i−1−l} Ut) P_l, l = 0 … i−1: [D^{i−1}Ut … Ut] is Ũ's last i·r columns
                Pi += (V[:, i].reshape(-1, N) @ Ug[:, (size - i) * r:]).reshape(groups, r, i * r) @ Pt[:, :i * r]
        dk = powers[size]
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


class LawsonMonodromy:
    """The monodromy along the orbits of one :class:`rotorgen.runtime.numerics.hb_condensed.CondensedHarmonicBalance`
    ``hb`` (its matrices, nonlinear coordinates, force Jacobians and ``floquet_steps``), with the caches of its modal
    decomposition, its stage-time bases and its mapped force calls."""

    def __init__(self, hb):
        self.hb = hb
        #: None, or the samples per period n of the force Jacobians with the default steps: evaluated at n
        #: equidistant times and interpolated by their trigonometric polynomial to the stage times (:meth:`monodromy`)
        self.jacobian_samples = None
        self._maps, self._state = {}, {}
        self._stage_calls = {}  # samples per call -> the mapped force Jacobians (``stage_jacobians``)

    def clear_calls(self):
        """Forget the mapped force calls (after the harmonic balance's force function changed)."""
        self._stage_calls.clear()

    def _rate(self, Jq, Jqd, G):
        """ω_nl = √ρ(G (J_q − K_s)) + ρ(G J_q̇), 1/s, at the samples where they are largest: the fastest rate the
        forces add."""
        def rho(A):  # the spectral radius at the sample of largest Frobenius norm (not at every sample: cost)
            GA = G @ A
            k = int(np.argmax(np.sum(GA * GA, axis=(1, 2))))
            return float(np.max(np.abs(np.linalg.eigvals(GA[k]))))

        return np.sqrt(rho(Jq)) + rho(Jqd)

    def state_modes(self, speed):
        """The eigen-decomposition A₀ = V Λ V⁻¹ of the linear part with D + speed·D_ω, and the low-rank factors.

        The variational equation's low-rank factors in modal coordinates (U = V⁻¹[0; −M⁻¹Sᵀ], W = W_x V); cached
        where A₀ does not depend on the speed (the forced system's speed is ω).

        Parameters
        ----------
        speed : float
            the factor of D_ω (rad/s).

        Returns
        -------
        dict
            ``lam``, ``V``, ``Vinv``, ``cond``, ``right``, ``U``, ``W``, ``Ur``, ``Wr``, ``WU``, ``pairs``, ``Q``, ``Qinv``, ``trace``,
            ``G``.

        Raises
        ------
        ModelError
            where the state matrix is (nearly) defective (condition of its eigenvectors above 1e10).
        """
        omega = speed
        key = None if not np.any(self.hb.D_omega) else float(omega)
        if key in self._state:
            return self._state[key]
        n = self.hb.n
        Minv = np.linalg.inv(self.hb.M)
        A0 = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ self.hb.K, -Minv @ (self.hb.D + omega * self.hb.D_omega)]])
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
        Vinv, S = np.linalg.inv(V), self.hb.nl_dofs
        right = Vinv[:, n:] @ Minv  # V⁻¹ [0; M⁻¹], (2n, n): the modal form of a force
        U = -right[:, S]  # V⁻¹ [0; −M⁻¹Sᵀ], (2n, m)
        Wx = np.vstack([np.eye(2 * n)[S], np.eye(2 * n)[n + S], A0[n + S]])  # (3m, 2n): δy, δẏ, S·(A₀x)_q̇
        W = Wx @ V
        pairs = _conjugate_pairs(lam)
        if pairs is None:  # not LAPACK's layout of a real matrix's eigenpairs: stay complex
            Q, Qinv = V, Vinv
        else:  # the real modal basis Q = V T⁻¹ (Re v, Im v of each pair), Q⁻¹ = T V⁻¹
            Q, Qinv = _to_real_columns(V, pairs), _to_real_rows(Vinv, pairs)
        # U, W in the coordinates of the Lawson steps (T ξ: real; or ξ): T U, W T⁻¹
        Ur, Wr = (U, W) if pairs is None else (_to_real_rows(U, pairs), _to_real_columns(W, pairs))
        self._state[key] = out = dict(trace=float(np.trace(A0)), G=Minv[np.ix_(S, S)], lam=lam, V=V, Vinv=Vinv,
                                      cond=cond, right=right, U=U, W=W, WU=Wr @ Ur, pairs=pairs, Q=Q, Qinv=Qinv,
                                      Ur=Ur, Wr=Wr)
        return out

    def monodromy(self, Y, omega, steps=None, speed=None, start_steps=None, multiplier_tol=None):
        """(Φ, Ξ, steps, ln |det Φ|, ∮ tr A dt): the monodromy by Lawson's RK4 (module docstring).

        Computed in the modal coordinates ξ = V⁻¹x of A₀, where e^{A₀h} is the diagonal e^{Λh} and a step costs
        O(m n²): ξ_{j+1} = e^{Λh} ξ_j + Ũ V_j ξ_j (the product by :func:`_product`); Ξ is the monodromy in the real
        modal coordinates Tξ (Re, Im of each conjugate pair), Φ = Q Ξ Q⁻¹ with Q = V T⁻¹.

        With the default steps (``steps`` and ``floquet_steps`` None) the steps are doubled, up to
        ``MAX_STEP_DOUBLINGS`` times, while Liouville's check |ln |det Φ| − ∮ tr A dt| exceeds
        ``LIOUVILLE_TOL``·max(1, |∮ tr A dt|): the rate rule of the class docstring can be short where the forces
        vary fast (the turbocharger's whirl cycle: 6e-3 at its steps, 9e-6 at four times as many).

        Parameters
        ----------
        Y : array_like of shape (N,)
            the harmonic-balance unknowns of the orbit.
        omega : float
            its base frequency ω (rad/s).
        steps : int, optional
            steps per period.
        speed : float, optional
            the factor of D_ω; default ω.
        start_steps : int, optional
            with the default steps, the first count tried where it exceeds the rate rule's (the count a neighbouring
            orbit of a branch ended with: the doublings it needed are not redone, and the test functions of a
            localisation see one discretisation); the doublings on Liouville's check follow as without it.
        multiplier_tol : float, optional
            with the default steps, double while a multiplier of modulus ≥ ``MULTIPLIER_FLOOR`` at s steps is
            farther than this from every multiplier at s/2 steps (instead of Liouville's check, which the strongly
            damped modes dominate: the turbocharger's whirl cycle at 5,815 rpm has its largest |μ| 0.9961812 at
            2,632 steps and 0.996181 at 5,264, where Liouville's check asks for 5,264).

        With ``jacobian_samples`` n set, the force Jacobians of the default steps are those at n equidistant times,
        interpolated by their trigonometric polynomial: n evaluations instead of 2s + 1, exact for Jacobians that are
        trigonometric polynomials of degree < n/2 along the orbit, an approximation for contacts that open and
        close (the doublings then control the RK4 error only; the turbocharger's whirl cycle at 5,815 rpm:
        multipliers of modulus ≥ 0.1 within 7e-4, 3e-4, 4e-5 of the direct ones at n = 128, 256, 512).

        Returns
        -------
        tuple
            (Φ, Ξ, steps, ln |det Φ|, ∮ tr A dt).
        """
        omega = float(omega)
        T = 2 * np.pi / omega
        speed = omega if speed is None else float(speed)
        md = self.state_modes(speed)
        s = int(steps or self.hb.floquet_steps or max(8 * self.hb.nh, 64))
        if steps or self.hb.floquet_steps:
            return self._lawson(omega, speed, md, s, *self.stage_jacobians(Y, omega, s, speed))
        if self.jacobian_samples:
            return self._ladder(omega, speed, md, s, T, start_steps, multiplier_tol,
                                self._interpolated(Y, omega, speed, self.jacobian_samples))
        return self._ladder(omega, speed, md, s, T, start_steps, multiplier_tol,
                            lambda s, coarse=None: self.stage_jacobians(Y, omega, s, speed, coarse))

    def _ladder(self, omega, speed, md, s, T, start_steps, multiplier_tol, jacobians):
        """:meth:`monodromy` with the default steps, its stage Jacobians of s steps by ``jacobians(s, coarse)``."""
        Jq, Jqd, Jqdd = jacobians(s)
        need = max(int(np.ceil(4 * T * self._rate(Jq, Jqd, md["G"]))), int(start_steps or 0))  # the contact's rate too
        if need > s:
            s = need + (need % 2 if multiplier_tol is not None else 0)  # with s/2 steps on the even stage times
            Jq, Jqd, Jqdd = jacobians(s)
        if multiplier_tol is None:  # Liouville's check needs the steps' determinants only: one product, at the last s
            steps = self._steps(omega, md, s, Jq, Jqd, Jqdd)
            for _ in range(MAX_STEP_DOUBLINGS):
                if abs(steps[2] - steps[3]) <= LIOUVILLE_TOL * max(1.0, abs(steps[3])):
                    break
                s *= 2
                Jq, Jqd, Jqdd = jacobians(s, (Jq, Jqd, Jqdd))
                steps = self._steps(omega, md, s, Jq, Jqd, Jqdd)
            return self._monodromy_of(omega, speed, md, s, *steps)
        out = self._lawson(omega, speed, md, s, Jq, Jqd, Jqdd)
        coarse = self._lawson(omega, speed, md, s // 2, Jq[::2], Jqd[::2], Jqdd[::2])
        for _ in range(MAX_STEP_DOUBLINGS):
            if _multipliers_agree(out[1], coarse[1], multiplier_tol):
                break
            s *= 2
            Jq, Jqd, Jqdd = jacobians(s, (Jq, Jqd, Jqdd))
            coarse, out = out, self._lawson(omega, speed, md, s, Jq, Jqd, Jqdd)
        return out

    def _lawson(self, omega, speed, md, s, Jq, Jqd, Jqdd):
        """_monodromy's result for ``s`` steps from the stage Jacobians (2s+1, m, m) at the RK4 stage times."""
        return self._monodromy_of(omega, speed, md, s, *self._steps(omega, md, s, Jq, Jqd, Jqdd))

    def _steps(self, omega, md, s, Jq, Jqd, Jqdd):
        """(Ut, Vt, ln |det Φ|, ∮ tr A dt): the ``s`` Lawson steps' maps ξ ↦ e^{Λh} ξ + Ut Vt_j ξ (Ut (2n, 3m),
        Vt (s, 3m, 2n)) from the stage Jacobians (2s+1, m, m) at the RK4 stage times, and Liouville's two sides.

        In the real modal coordinates T ξ where the eigenpairs are LAPACK's conjugate pairs (``md["pairs"]``; U, W
        real there, e^{Λh} the 2×2 blocks of :func:`_rows`), else in ξ."""
        m = self.hb.m
        G, lam, U, W, WU, pairs = (md[k] for k in ("G", "lam", "Ur", "Wr", "WU", "pairs"))
        h = 2 * np.pi / omega / s
        Jhat = np.linalg.solve(np.eye(m) + Jqdd @ G, np.concatenate([Jq, Jqd, Jqdd], axis=2))  # (2s+1, m, 3m)
        trace = md["trace"] + np.trace(Jhat @ WU, axis1=1, axis2=2).real
        e1 = np.exp(lam * (h / 2))
        e2 = e1 * e1
        U1, U2 = _rows(e1, U, pairs), _rows(e2, U, pairs)
        WE1, WE2, WU1 = _columns(W, e1, pairs), _columns(W, e2, pairs), W @ U1
        J0, Jh, J1 = Jhat[0:-1:2], Jhat[1::2], Jhat[2::2]  # the stage Jacobians of the s steps

        def times(J, X):  # J (s, m, 3m) @ X (3m, N) as one product
            return (J.reshape(-1, 3 * m) @ X).reshape(s, m, -1)

        JhWE1 = times(Jh, WE1)
        C1 = times(J0, W)                                   # k1 = U C1 ξ
        C2 = JhWE1 + times(Jh, h / 2 * WU1) @ C1            # e^{Λh/2} k2 = U C2 ξ
        C3 = JhWE1 + times(Jh, h / 2 * WU) @ C2             # e^{Λh/2} k3 = U C3 ξ
        C4 = times(J1, WE2) + times(J1, h * WU1) @ C3       # e^{Λh} k4 = U C4 ξ
        Ut = h / 6 * np.hstack([U2, 2 * U1, U])       # (2n, 3m)
        Vt = np.concatenate([C1, C2 + C3, C4], axis=1)  # (s, 3m, 2n): step j maps ξ to e^{Λh} ξ + Ut Vt_j ξ
        # ln det of each step's map by the determinant lemma: det(e^{Λh} + Ut Vt_j) = e^{tr Λh} det(I + Vt_j e^{−Λh} Ut)
        small = np.eye(3 * m) + Vt @ _rows(1 / e2, Ut, pairs)
        log_det = float(np.sum(lam.real) * h * s + np.sum(np.log(np.abs(np.linalg.det(small)))))
        ref = float(h / 2 * (np.sum(trace) - (trace[0] + trace[-1]) / 2))  # ∮ tr A dt, trapezoid on the stage grid
        return Ut, Vt, log_det, ref

    def _monodromy_of(self, omega, speed, md, s, Ut, Vt, log_det, ref):
        """_monodromy's result from the steps' maps of :meth:`_steps`: their product."""
        e1 = np.exp(md["lam"] * (np.pi / omega / s))  # e^{Λh/2}, squared as in _steps
        Xi = _product(e1 * e1, Ut, Vt, md["pairs"])  # the monodromy in the real modal coordinates T ξ (or in ξ)
        Mono = (md["Q"] @ Xi @ md["Qinv"]).real
        if not np.all(np.isfinite(Mono)):
            raise ConvergenceError(f"condensed harmonic balance at ω = {omega:.8g} rad/s (speed {speed:.8g}): the "
                                   f"monodromy matrix is not finite with {s} Lawson steps; take more floquet_steps")
        return Mono, Xi, s, log_det, ref

    def _interpolated(self, Y, omega, speed, n):
        """``jacobians(s, coarse=None)``: the stage Jacobians of s steps by the trigonometric interpolation of those
        at n equidistant times of the period (n even; the stage times of n/2 steps), evaluated once."""
        n += n % 2
        c = [np.fft.rfft(J[:n], axis=0) / n for J in self.stage_jacobians(Y, omega, n // 2, speed)]
        weight = np.full(n // 2 + 1, 2.0)
        weight[[0, -1]] = 1.0  # the mean and the Nyquist term once

        def jacobians(s, coarse=None):
            E = np.exp(2j * np.pi * np.outer(np.arange(2 * s + 1) / (2 * s), np.arange(n // 2 + 1))) * weight
            return tuple(np.tensordot(E, ck, axes=(1, 0)).real for ck in c)

        return jacobians

    def stage_jacobians(self, Y, omega, s, speed=None, coarse=None):
        """J_q − K_s, J_q̇, J_q̈ of the orbit at t = jh/2, j = 0 … 2s (the RK4 stage times of s steps).

        From the exact Fourier series, :data:`STAGE_CHUNK` times per call.  The stage times of s/2 steps are the even
        ones of s steps: given their Jacobians (``coarse``), only the odd ones are evaluated (a doubling of the steps
        costs the new times only).

        Parameters
        ----------
        Y : array_like of shape (N,)
            the harmonic-balance unknowns of the orbit.
        omega : float
            its base frequency ω (rad/s).
        s : int
            the number of steps.
        speed : float, optional
            f_nl's ``omega`` input; default ω.
        coarse : tuple of ndarray of shape (s+1, m, m), optional
            this method's result for the same orbit and s/2 steps.

        Returns
        -------
        tuple of ndarray of shape (2s+1, m, m)
        """
        m, H = self.hb.m, self.hb.H
        if s not in self._maps:  # kωt_j = kjπ/s: the basis at the stage times does not depend on ω
            if len(self._maps) > 4:
                self._maps.clear()
            phase = np.outer(np.arange(2 * s + 1) * np.pi / s, np.arange(1, H + 1))
            self._maps[s] = (np.cos(phase), np.sin(phase))
        new = np.arange(2 * s + 1) if coarse is None else np.arange(1, 2 * s + 1, 2)  # the times to evaluate
        C, Sn = (B[new] for B in self._maps[s])
        tj = new * (np.pi / omega / s)
        Ym = np.asarray(Y, float).reshape(self.hb.nh, m)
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
            self._stage_calls[size] = BufferedCall(self.hb._f_one.map(size))
        f, parts = self._stage_calls[size], []
        for start in range(0, n_t, size):
            j = np.minimum(np.arange(start, start + size), n_t - 1)  # the last call padded with the last time
            out = f(y[j].T, yd[j].T, ydd[j].T, tj[j].reshape(1, -1), omega if speed is None else speed)
            parts.append([o.reshape(m, size, m)[:, : n_t - start] for o in out[1:4]])
        Jq, Jqd, Jqdd = (np.concatenate([p[i] for p in parts], axis=1).transpose(1, 0, 2) for i in range(3))
        if coarse is None:
            return Jq - self.hb.K_s, Jqd, Jqdd
        return tuple(_interleave(even, odd) for even, odd in zip(coarse, (Jq - self.hb.K_s, Jqd, Jqdd)))
