"""Modal analysis at a constant speed: complex modes of the state-space form.

With z = (q, q̇), ``M q̈ + (C + Ω G) q̇ + K q = 0`` becomes ż = A z,

    A = [[0, I], [−M⁻¹ K, −M⁻¹ (C + Ω G)]],

whose eigenvalues λ = −ζ ω_n ± i ω_d come in conjugate pairs; each mode is reported once, by its
eigenvalue with positive imaginary part (time dependence e^{λt}).  Per mode: damped natural
frequency ω_d = Im λ, undamped ω_n = |λ|, damping ratio ζ = −Re λ / |λ|, logarithmic decrement
δ = −2π Re λ / Im λ, and the whirl at each node.

Whirl: at a node with complex amplitudes (V, W) of v and w, the orbit w + i v (w along the real
axis, v along the imaginary: the spin's sense w -> v is positive) is F e^{iωt} + B e^{−iωt} with
F = (W + iV)/2 and B = (W̄ + iV̄)/2: a forward circle of radius |F| and a backward one of |B|.
The orbit is an ellipse of semi-axes |F| + |B| and ||F| − |B||; it whirls forward when |F| > |B|.
"""

from dataclasses import dataclass

import functools
import logging
import warnings

import numpy as np
import scipy.linalg
import scipy.sparse.linalg

from rotorgen.runtime.system.assembly import Assembly
from rotorgen.runtime.model.rotor import DOFS_PER_NODE

log = logging.getLogger("rotorgen")


@dataclass(frozen=True)
class Orbit:
    """Per-node ellipses of a complex displacement field, each array of shape (..., n_nodes).

    ``forward``, ``backward``: radii |F|, |B| of the forward and backward circular components (m or
    normalised); ``major``, ``minor``: semi-axes (minor signed: > 0 forward, < 0 backward);
    ``angle``: inclination of the major axis from w towards v (rad).
    """

    forward: np.ndarray
    backward: np.ndarray
    major: np.ndarray
    minor: np.ndarray
    angle: np.ndarray


def orbits(V, W):
    """Ellipses of the orbits with complex amplitudes V (of v) and W (of w), arrays (..., n_nodes)."""
    F = (W + 1j * V) / 2
    B = (np.conj(W) + 1j * np.conj(V)) / 2
    rf, rb = np.abs(F), np.abs(B)
    # The major axis lies where the two circles' phasors align: angle (arg F + arg B) / 2.
    angle = (np.angle(F) + np.angle(B)) / 2
    return Orbit(rf, rb, rf + rb, rf - rb, angle)


@dataclass(frozen=True)
class Modes:
    """Complex modes at one speed, by increasing undamped natural frequency |λ|.

    Attributes
    ----------
    speed : Ω (rad/s)
    eigenvalues : λ, shape (n_modes,), Im λ > 0 (rad/s)
    shapes : displacement parts of the eigenvectors, shape (n_modes, n_dofs), normalised to a
        largest entry of 1 (real and positive)
    frequency_hz : damped natural frequencies Im λ / 2π (Hz)
    natural_frequency : undamped ω_n = |λ| (rad/s)
    damping_ratio : ζ = −Re λ / |λ|
    log_decrement : δ = −2π Re λ / Im λ
    orbit : per-mode, per-node whirl ellipses of the mode shapes (:class:`Orbit`, arrays (n_modes, n_nodes))
    whirl : "forward", "backward" or "mixed" per mode (by the nodes that move)
    assembly : the assembled rotor the modes belong to
    """

    speed: float
    eigenvalues: np.ndarray
    shapes: np.ndarray
    frequency_hz: np.ndarray
    natural_frequency: np.ndarray
    damping_ratio: np.ndarray
    log_decrement: np.ndarray
    orbit: Orbit
    whirl: tuple
    assembly: Assembly = None


def whirl_direction(orbit, tol=1e-6):
    """'forward', 'backward' or 'mixed' per mode from the node orbits (nodes below tol of the largest are ignored)."""
    major, minor = np.asarray(orbit.major), np.asarray(orbit.minor)
    if major.shape[0] == 0:
        return ()
    moving = major > tol * major.max(axis=1, keepdims=True)
    ratio = minor / np.where(moving, major, 1.0)
    sign = np.sign(ratio) * (np.abs(ratio) > tol)
    forward = np.all((sign > 0) | ~moving, axis=1)
    backward = np.all((sign < 0) | ~moving, axis=1)
    return tuple(np.where(forward, "forward", np.where(backward, "backward", "mixed")).tolist())


# Above this many states (2 n_dofs) and with n_modes given, the modes come from shift-invert Arnoldi
# instead of the dense eig.  Measured on the benchmark's turbocharger (see benchmarks/RESULTS_campbell.md):
# the dense eig of the 2n-square A costs ~(2n)³ and overtakes ARPACK's per-speed cost near 2n ≈ 100.
ARNOLDI_MIN_STATES = 100
# ... and when its Krylov space (2 n_modes + 4 Ritz values) is at most this share of the states: on the
# 40-element rotor of tests/runtime/linear/test_campbell.py (328 states) 20 modes took 11 ms, 24 modes 400 ms
# (ARPACK's restarts), the dense eig 35 ms.
ARNOLDI_MAX_SHARE = 1 / 8
ARNOLDI_TOL = 1e-13  # ARPACK's relative residual of each Ritz pair
RESIDUAL_TOL = 1e-10  # accepted relative residual of each mode in the second-order form (see _residuals)
REFINE_STEPS = 5  # inverse-iteration steps a reduced model's mode may take to reach its residual (Sweep)


class StateSpace:
    """The state matrix A(Ω) of an assembly, and its lowest modes at a speed.

    The dense path (small systems, all modes, singular K, a failed Arnoldi run) is ``eig`` of
    A = [[0, I], [−M⁻¹ K, −M⁻¹ D]], D = C + C_b + Ω G, with M⁻¹ applied once to the
    speed-independent parts.  Above :data:`ARNOLDI_MIN_STATES` states the ``n_modes`` lowest come
    from ARPACK (shift-invert Arnoldi at σ = 0) on A⁻¹ = [[−K⁻¹ D, −K⁻¹ M], [I, 0]], applied with one
    LU factorisation of K (per speed only for speed-tabulated bearings), so nothing dense-n³ per speed.
    The second half of the state is scaled by s ≈ |λ| of the highest mode wanted, (x, λx/s), which
    balances the eigenvectors' two halves: unscaled, ARPACK's eigenvalues of the higher modes lose
    two to three digits to the non-normality of A⁻¹.  s is the previous solve's (a Campbell sweep's
    previous speed), so results depend on the call history, but only to the solver's tolerance:
    every Arnoldi mode is checked by its residual in the second-order form (:func:`_residuals`),
    and one above :data:`RESIDUAL_TOL` is refined by inverse iteration (:meth:`mode_near`).

    Q(σ) = σ² M + σ D + K is factorised in LAPACK's band storage (``zgbsv``) where the matrices are
    banded (``banded``: bandwidth below a quarter of n_dofs), else dense; the products with M, C,
    G, K of many vectors at once (residuals, :meth:`refine`) use their sparse or dense forms.
    ``conservative``: no damping, K symmetric and the bearings' stiffness independent of speed (a
    conservative gyroscopic system, whose eigenvalues are imaginary); :attr:`isotropic`: the model
    is invariant under a quarter turn about its axis.  A :class:`Sweep` uses both.
    """

    def __init__(self, assembly: Assembly):
        self.assembly = assembly
        M = np.asarray(assembly.M, float)
        self.n = n = M.shape[0]
        self.constant_bearings = not any(f.speed_dependent for f in assembly.rotor.forces)
        self.M, self.G = M, np.asarray(assembly.G, float)
        # (K, C) with the bearings where they do not depend on speed; else without them, and the
        # bearings' 2×2 blocks are added per speed (see _bearing_blocks)
        self._KC = (np.asarray(assembly.K, float), np.asarray(assembly.C, float))
        if self.constant_bearings:
            self._KC = tuple(X + Xb for X, Xb in zip(self._KC, assembly.bearing_matrices(0.0)))
        self._K_lu = {}  # speed-independent K's LU (key None), or the last speed's
        self._scale = None  # s of the last Arnoldi solve: |λ| of its highest mode
        self._warned = set()
        self._band = l, u = _bandwidth(M, assembly) if n > 0 else (0, 0)
        self.banded = n > 0 and l + u + 1 <= n // 4
        # First DOF (v) of each node that carries a bearing; v, w are the bearing's two DOFs.
        self._bearing_dofs = np.array(sorted({DOFS_PER_NODE * f.node for f in assembly.rotor.forces if f.in_linear_analyses}), int)
        self._blocks = {}  # speed -> the bearings' (K_b, C_b) 2×2 blocks, speed-tabulated bearings only
        # No damping anywhere, K symmetric, G skew, bearings at constant stiffness: a conservative
        # gyroscopic system, whose modes a Sweep finds by a Hermitian eigenproblem (_gyroscopic_modes).
        K, C = self._KC
        self.conservative = (self.constant_bearings and not np.any(C) and np.array_equal(K, K.T)
                             and np.array_equal(self.G, -self.G.T) and np.array_equal(M, M.T))
        parts = (M, self._KC[1], self.G, self._KC[0])  # M, C, G, K
        if self.banded:
            # Q's band in LAPACK's storage for ?gbsv (2l + u + 1 rows, the first l for the LU's fill),
            # transposed here so that each Q(σ)'s .T is already the Fortran-ordered array LAPACK takes;
            # the four matrices' bands as the rows of one (4, n (2l + u + 1)) array (see _solve).
            bands = np.stack([_band_storage(X, l, u) for X in parts])
            self._ab_shape = bands.shape[1:]
            self._ab = bands.reshape(4, -1).astype(complex)
            self._stacked = scipy.sparse.csr_matrix(np.vstack(parts))
        else:
            self._stacked = np.vstack(parts)
            self._dense = np.stack(parts).reshape(4, -1).astype(complex)  # Q(σ) = (σ², σ, σΩ, 1) @ this

    @functools.cached_property
    def isotropic(self):
        """Whether M, C, G, K commute with the quarter turn about the axis, (v, w, θ_y, θ_z) ↦ (−w, v, −θ_z, θ_y)
        at every node (an axisymmetric rotor on isotropic bearings of constant coefficients; checked
        exactly on the matrices, so that the convention is the matrices' own)."""
        if not self.constant_bearings or self.n % DOFS_PER_NODE:
            return False
        p = (np.arange(self.n) // 2) * 2 + 1 - np.arange(self.n) % 2  # v ↔ w, θ_y ↔ θ_z
        s = np.where(np.arange(self.n) % 2 == 0, -1.0, 1.0)  # J x = s · x[p]
        return all(np.array_equal(s[:, None] * X[p], X[:, p] * s[p]) for X in (self.M, *self._KC, self.G))

    @functools.cached_property
    def _quarter_turn_basis(self):
        """P (n_dofs, n_dofs / 2): orthonormal basis of the quarter turn's eigenspace for +i (see :func:`_isotropic_modes`)."""
        P = np.zeros((self.n, self.n // 2), complex)
        pairs = np.arange(self.n // 2)
        P[2 * pairs, pairs] = 1 / np.sqrt(2)
        P[2 * pairs + 1, pairs] = -1j / np.sqrt(2)
        return P

    @functools.cached_property
    def _mass_solve(self):
        """X ↦ M⁻¹ X by one LU factorisation of M (for the dense state matrix only)."""
        lu = scipy.linalg.lu_factor(self.M)
        return lambda X: scipy.linalg.lu_solve(lu, X)

    @functools.cached_property
    def _Mi_parts(self):
        """(M⁻¹ K, M⁻¹ C, M⁻¹ G), the bearings included where they do not depend on speed."""
        K, C = self._KC
        return tuple(self._mass_solve(X) for X in (K, C, self.G))

    def A(self, speed):
        """The state matrix [[0, I], [−M⁻¹ K, −M⁻¹ D]] at ``speed`` (rad/s), shape (2 n_dofs, 2 n_dofs)."""
        n = self.n
        MiK, MiC, MiG = self._Mi_parts
        if not self.constant_bearings:
            Kb, Cb = self.assembly.bearing_matrices(speed)
            MiK, MiC = MiK + self._mass_solve(Kb), MiC + self._mass_solve(Cb)
        return np.block([[np.zeros((n, n)), np.eye(n)], [-MiK, -(MiC + speed * MiG)]])

    def KD(self, speed):
        """(K + K_b, D = C + C_b + Ω G) at ``speed`` (rad/s), each (n_dofs, n_dofs)."""
        K, C = self._KC
        if not self.constant_bearings:
            Kb, Cb = self.assembly.bearing_matrices(speed)
            K, C = K + Kb, C + Cb
        return K, C + speed * self.G

    def modes(self, speed=0.0, n_modes=None):
        arnoldi = n_modes is not None and 2 * self.n >= ARNOLDI_MIN_STATES and 2 * n_modes + 4 <= ARNOLDI_MAX_SHARE * 2 * self.n
        if arnoldi and speed != 0.0:
            # At rest an isotropic rotor's modes are double (v and w planes): a Krylov space from one
            # start vector holds one vector of each such eigenspace, so Ω = 0 goes to the dense eig.
            found = self._arnoldi(speed, n_modes)
            if found is not None:
                return found
        lam, vec = scipy.linalg.eig(self.A(speed), check_finite=False)
        return _modes_from(speed, lam, vec, self.n, n_modes, self.assembly)

    def _once(self, level, key, message, *args):
        if key not in self._warned:
            self._warned.add(key)
            log.log(level, message, *args)

    def _factor_K(self, speed, K):
        key = None if self.constant_bearings else speed
        if key not in self._K_lu:
            with warnings.catch_warnings():  # a singular K is expected (a free rotor), and handled here
                warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
                lu = scipy.linalg.lu_factor(K, check_finite=False)
            rcond, info = scipy.linalg.lapack.dgecon(lu[0], np.linalg.norm(K, 1), norm="1")
            self._K_lu = {key: lu if info == 0 and rcond > 1e-12 else None}
        return self._K_lu[key]

    def _arnoldi(self, speed, n_modes):
        """The n_modes lowest modes by ARPACK on A⁻¹ (scaled), or None where the dense eig must do."""
        n = self.n
        K, D = self.KD(speed)
        lu = self._factor_K(speed, K)
        if lu is None:
            self._once(logging.INFO, "singular", "modal: K is singular (a free rotor?): dense eig instead of Arnoldi")
            return None
        # The start vector: the deflection u under a uniform acceleration, (u, 0); its Rayleigh quotient
        # estimates the lowest frequency, the scale s of a first solve.  (The previous speed's
        # eigenvectors as a start were measured not to save iterations: ARPACK's first Arnoldi
        # factorisation already takes ncv ≈ 2k matrix-vector products, and convergence needs few more.)
        u = scipy.linalg.lu_solve(lu, self.M @ np.ones(n), check_finite=False)
        s = self._scale or float(np.sqrt(abs(u @ K @ u) / abs(u @ self.M @ u)))
        found = self._arpack(n_modes, lu, D, s, np.concatenate([u, np.zeros(n)]))
        if found is None:
            return None
        lam, Z, wanted = found
        lam, X = lam[wanted], Z[:n, wanted]
        # Residual check; a mode above RESIDUAL_TOL (the highest ones, whose Ritz values ARPACK
        # resolves least) gets inverse-iteration steps from its Ritz pair, as in mode_near.
        for i in np.nonzero(~(_residuals(lam, X, self.M, D, K) <= RESIDUAL_TOL))[0]:
            refined = self._inverse_iteration(lam[i], X[:, i], speed)
            if refined is None or abs(refined[0] - lam[i]) > 1e-6 * abs(lam[i]):  # not, or to another mode
                self._once(logging.INFO, "refine", "modal: an Arnoldi mode did not refine at %g rad/s: dense eig instead", speed)
                return None
            lam[i], X[:, i] = refined
        self._scale = float(np.abs(lam[-1]))
        return _modes_from(speed, lam, X, n, n_modes, self.assembly)

    def _arpack(self, n_modes, lu, D, s, v0):
        """(λ, eigenvectors of the scaled state (x, λx/s), indices of the n_modes lowest modes), or None."""
        n = self.n
        DM = np.hstack([D, s * self.M])
        getrs = scipy.linalg.lapack.dgetrs  # lu_solve's LAPACK call, without its checks (~60 % of a product)

        def apply(z):
            y = np.empty(2 * n)
            y[:n] = -getrs(*lu, DM @ z)[0]
            y[n:] = z[:n] / s
            return y

        op = scipy.sparse.linalg.LinearOperator((2 * n, 2 * n), matvec=apply, dtype=float)
        k = 2 * n_modes + 4  # each mode is a conjugate pair; and a margin
        while k < 2 * n - 1:
            try:
                mu, Z = scipy.sparse.linalg.eigs(op, k=k, which="LM", v0=v0, tol=ARNOLDI_TOL)
            except scipy.sparse.linalg.ArpackError as exc:  # ArpackNoConvergence included
                self._once(logging.WARNING, "arpack", "modal: ARPACK failed (%s): dense eig instead of Arnoldi", exc)
                return None
            lam = 1 / mu
            wanted = np.nonzero(lam.imag > 1e-8 * np.abs(lam))[0]
            wanted = wanted[np.argsort(np.abs(lam[wanted]), kind="stable")][:n_modes]
            # The eigenvalues not returned lie at |λ| >= the largest returned: the wanted ones are
            # surely all here when that exceeds the n_modes-th (else overdamped ones crowded them out).
            if len(wanted) == n_modes and np.abs(lam).max() > np.abs(lam[wanted[-1]]) * (1 + 1e-9):
                return lam, Z, wanted
            k *= 2
        return None

    def mode_near(self, speed, eigenvalue, shape, max_iterations=12):
        """The mode at ``speed`` (rad/s) reached from ``eigenvalue`` and ``shape`` (n_dofs,) by inverse iteration.

        Nonlinear inverse iteration on Q(λ) x = (λ² M + λ D + K) x = 0 (Ruhe 1973, SIAM J. Numer. Anal.
        10, 674): w = Q(σ)⁻¹ Q'(σ) x, σ ← σ − xᴴx / xᴴw, x ← w/|w|, quadratic convergence to the
        eigenvalue near σ; one (banded where the matrices are) factorisation of the n-square Q(σ)
        per step.  Returns :class:`Modes` with that one mode, or None when it does not converge (or
        converges to an overdamped, real eigenvalue).
        """
        found = self.eigenpair_near(speed, eigenvalue, shape, max_iterations)
        return None if found is None else _modes_from(speed, found[0][None], found[1][:, None], self.n, 1, self.assembly)

    def eigenpair_near(self, speed, eigenvalue, shape, max_iterations=12):
        """(λ, unit eigenvector (n_dofs,)) of :meth:`mode_near`, without the :class:`Modes` around them, or None."""
        found = self._inverse_iteration(eigenvalue, shape, speed, max_iterations)
        return found if found is not None and found[0].imag > 1e-8 * abs(found[0]) else None

    def _inverse_iteration(self, eigenvalue, shape, speed, max_iterations=12):
        """(λ, x) converged from (``eigenvalue``, ``shape``) as described in :meth:`mode_near`, or None."""
        sigma = complex(eigenvalue)
        x = np.asarray(shape, complex)
        x = x / np.linalg.norm(x)
        speeds = np.array([float(speed)])
        previous = np.inf
        for _ in range(max_iterations):
            MX, DX, _ = self._apply(x[:, None], speeds)
            w = self._solve(np.array([sigma]), speeds, 2 * sigma * MX + DX)[:, 0]
            step = 1 / (x.conj() @ w)
            if not np.isfinite(step):
                return None
            sigma -= step
            x = w / np.linalg.norm(w)
            # Converged: the step is at round-off, or has stopped shrinking (quadratically) close to it.
            # On the larger models the solves' round-off leaves steps of a few 1e-13 relative that
            # go on fluctuating (40 elements: 2e-13 to 4e-13 at 120 rad/s).
            size = abs(step)
            if size <= 1e-13 * abs(sigma) or (size <= 1e-10 * abs(sigma) and size > previous / 2):
                return sigma, x
            previous = size
        return None

    def refine(self, speeds, eigenvalues, vectors, max_steps=REFINE_STEPS, tol=RESIDUAL_TOL, target=None):
        """Modes of the full model from approximations, by the inverse iteration of :meth:`mode_near`.

        ``speeds`` (rad/s), ``eigenvalues``: shape (N,); ``vectors``: approximate eigenvectors, shape
        (n_dofs, N).  Each pair takes steps until its relative residual (:func:`_residuals`) is at most
        ``target`` (default ``tol``), at most ``max_steps``, or until, at most ``tol``, it no longer
        falls tenfold in a step (the round-off floor of the lowest modes); one already there takes
        none.  Returns (λ (N,), unit eigenvectors (n_dofs, N), residuals (N,)): a pair whose
        residual is still above ``tol`` (or NaN: Q(σ) singular) did not converge.
        """
        speeds = np.asarray(speeds, float)
        lam = np.array(eigenvalues, complex)
        X = np.array(vectors, complex)
        X /= np.linalg.norm(X, axis=0)
        MX, DX, KX = self._apply(X, speeds)
        res = _residual_of(lam, MX, DX, KX)
        target = tol if target is None else target
        todo = np.nonzero(~(res <= target))[0]
        for _ in range(max_steps):
            if not len(todo):
                break
            before = res[todo]
            W = self._solve(lam[todo], speeds[todo], 2 * lam[todo] * MX[:, todo] + DX[:, todo])
            with np.errstate(invalid="ignore", divide="ignore"):
                lam[todo] -= 1 / np.einsum("ij,ij->j", X[:, todo].conj(), W)
                X[:, todo] = W / np.linalg.norm(W, axis=0)
            MX[:, todo], DX[:, todo], KX[:, todo] = self._apply(X[:, todo], speeds[todo])
            res[todo] = after = _residual_of(lam[todo], MX[:, todo], DX[:, todo], KX[:, todo])
            todo = todo[~((after <= target) | ((after <= tol) & (after > before / 10)))]
        return lam, X, res

    def _apply(self, X, speeds):
        """(M X, D X, K X) for the columns of X (n_dofs, N), column i at ``speeds[i]`` (rad/s)."""
        n = self.n
        Y = self._stacked @ X
        MX, CX, GX, KX = Y[:n], Y[n : 2 * n], Y[2 * n : 3 * n], Y[3 * n :]
        if not self.constant_bearings and len(self._bearing_dofs):
            kb, cb = self._bearing_blocks(speeds)
            rows = self._bearing_dofs[:, None] + np.arange(2)
            Xb = X[rows]  # (n_bearings, 2, N)
            KX[rows] += np.einsum("pbij,bjp->bip", kb, Xb)
            CX[rows] += np.einsum("pbij,bjp->bip", cb, Xb)
        return MX, CX + speeds * GX, KX

    def _bearing_blocks(self, speeds):
        """The bearings' (K_b, C_b) 2×2 blocks at ``speeds``, each (N, n_bearing_nodes, 2, 2)."""
        rows = self._bearing_dofs[:, None] + np.arange(2)
        unique, inverse = np.unique(speeds, return_inverse=True)
        if len(self._blocks) > 4096:
            self._blocks.clear()
        for s in unique:
            if s not in self._blocks:
                Kb, Cb = self.assembly.bearing_matrices(s)
                self._blocks[s] = (Kb[rows[:, :, None], rows[:, None, :]], Cb[rows[:, :, None], rows[:, None, :]])
        kb = np.stack([self._blocks[s][0] for s in unique])[inverse]
        cb = np.stack([self._blocks[s][1] for s in unique])[inverse]
        return kb, cb

    def _solve(self, sigmas, speeds, rhs):
        """Q(σᵢ) wᵢ = rhsᵢ at ``speeds[i]`` for the columns of rhs (n_dofs, N); NaN where Q(σᵢ) is singular."""
        out = np.empty(rhs.shape, complex)
        rows = self._bearing_dofs[:, None] + np.arange(2)
        blocks = self._bearing_blocks(speeds) if not self.constant_bearings and len(rows) else None
        if self.banded:
            l, u = self._band
            # Each Q(σ)'s band as one linear combination of M's, C's, G's and K's: (σ², σ, σΩ, 1) @ (4, n (2l+u+1)).
            coefficients = np.stack([sigmas * sigmas, sigmas, sigmas * speeds, np.ones(len(sigmas))], axis=1)
            if blocks is not None:
                i = np.repeat(rows, 2, axis=1).ravel()  # the 2×2 blocks' entries (r, c), in row-major order
                j = np.tile(rows, 2).ravel()
                added = (sigmas[:, None, None, None] * blocks[1] + blocks[0]).reshape(len(sigmas), -1)
            zgbsv = scipy.linalg.lapack.zgbsv
            b = np.ascontiguousarray(rhs.T)
            for start in range(0, len(sigmas), 16):  # in chunks: the combinations stay in cache
                part = slice(start, start + 16)
                ab = (coefficients[part] @ self._ab).reshape(-1, *self._ab_shape)
                if blocks is not None:
                    ab[:, j, l + u + i - j] += added[part]
                for k in range(ab.shape[0]):
                    _, _, x, info = zgbsv(l, u, ab[k].T, b[start + k], overwrite_ab=True)
                    out[:, start + k] = x if info == 0 else np.nan
            return out
        n = self.n
        coefficients = np.stack([sigmas * sigmas, sigmas, sigmas * speeds, np.ones(len(sigmas))], axis=1)
        chunk = max(1, 2_000_000 // max(1, n * n))  # Q stacks of at most ~32 MB
        for start in range(0, len(sigmas), chunk):
            part = slice(start, start + chunk)
            Q = (coefficients[part] @ self._dense).reshape(-1, n, n)
            if blocks is not None:
                Q[:, rows[:, :, None], rows[:, None, :]] += sigmas[part, None, None, None] * blocks[1][part] + blocks[0][part]
            b = rhs[:, part].T[:, :, None]
            try:
                out[:, part] = np.linalg.solve(Q, b)[:, :, 0].T
            except np.linalg.LinAlgError:  # one of them is singular: each on its own
                for k in range(Q.shape[0]):
                    try:
                        out[:, start + k] = np.linalg.solve(Q[k], b[k, :, 0])
                    except np.linalg.LinAlgError:
                        out[:, start + k] = np.nan
        return out


def _band_storage(X, l, u):
    """X (n, n) with lower and upper bandwidths l, u in LAPACK's ?gbsv storage, transposed: (n, 2l + u + 1)."""
    n = X.shape[0]
    ab = np.zeros((2 * l + u + 1, n))
    for d in range(-l, u + 1):  # diagonal d: X[i, i + d], row l + u - d of the storage
        ab[l + u - d, max(d, 0) : n + min(d, 0)] = np.diagonal(X, d)
    return np.ascontiguousarray(ab.T)


def _bandwidth(M, assembly):
    """(lower, upper) bandwidth of the pattern of M, C, G, K and the bearings' 2×2 blocks."""
    pattern = (np.abs(M) + np.abs(np.asarray(assembly.C, float)) + np.abs(np.asarray(assembly.G, float))
               + np.abs(np.asarray(assembly.K, float))) > 0
    for f in assembly.rotor.forces:
        if f.in_linear_analyses:
            i = DOFS_PER_NODE * f.node
            pattern[i : i + 2, i : i + 2] = True
    i, j = np.nonzero(pattern)
    return int(max((i - j).max(), 0)), int(max((j - i).max(), 0))


def _residuals(lam, X, M, D, K):
    """Relative residuals |Q(λ) x| / (|λ|² |M x| + |λ| |D x| + |K x|) of eigenpairs (λ, columns of X).

    Relative to the size of each term on this vector, not to the matrix norms, which the highest
    modes dominate: a relative error ε in λ gives a residual of about 2ε here.
    """
    return _residual_of(lam, M @ X, D @ X, K @ X)


def _residual_of(lam, MX, DX, KX):
    """:func:`_residuals` from the products M X, D X, K X."""
    R = lam**2 * MX + lam * DX + KX
    norm = lambda Y: np.linalg.norm(Y, axis=0)  # noqa: E731
    return norm(R) / (np.abs(lam) ** 2 * norm(MX) + np.abs(lam) * norm(DX) + norm(KX))


# A reduced model over a sweep (see Sweep): its basis, and when it is used.
BASIS_EXTRA = 8  # basis vectors beyond the number of candidates (see sweep_basis; measured in RESULTS_campbell.md)
MAX_FRACTION = 0.75  # a basis this large a fraction of the model saves too little: the full model instead
DENSE_REFINE_MAX = 60  # n_dofs up to which a non-banded model's refinement (dense Q(σ) solves) is cheap enough
REFINED_MAC = 0.9  # a refined mode must keep this correlation with its reduced model's shape (not another mode)
# The reduced model's modes are refined towards this residual, below RESIDUAL_TOL (and accepted at
# RESIDUAL_TOL where round-off stops them short of it): at 1e-10 the 40-element benchmark's highest
# branch kept frequency errors of up to 3e-10 (its error/residual ratio is 1 to 3).
SWEEP_RESIDUAL_TARGET = 1e-11


def sweep_basis(space, speeds, n_candidates):
    """A real orthonormal basis (n_dofs, m) for the ``n_candidates`` lowest modes over ``speeds``, or None.

    Its first ``n_candidates`` columns span the lowest undamped modes at the first speed (K and M
    symmetrised, the bearings at that speed): at rest these are the rotor's modes, exactly so
    without damping.  The other :data:`BASIS_EXTRA` are what the full model's ``n_candidates``
    lowest modes at the top speed (and, for speed-tabulated bearings, at the middle one) add to
    them: the leading left singular vectors of their real and imaginary parts, with the first
    columns projected out.  At speed the gyroscopic moments turn the modes at rest into
    combinations of themselves and of higher modes, which the top speed's modes hold.
    None where m would be :data:`MAX_FRACTION` of the model or more: the full model is then as cheap.
    """
    n = space.n
    m = n_candidates + BASIS_EXTRA
    if m >= MAX_FRACTION * n:
        return None
    K, _ = space.KD(speeds[0])
    _, phi = scipy.linalg.eigh((K + K.T) / 2, space.M, subset_by_index=[0, n_candidates - 1], check_finite=False)
    rest, _ = np.linalg.qr(phi)
    top = float(np.max(speeds))  # (a Campbell sweep appends its speed near rest to the grid)
    snapshots = [top] if space.constant_bearings else [top, float(np.median(speeds))]
    X = np.hstack([space.modes(speed, n_candidates).shapes.T for speed in snapshots])
    X = X / np.linalg.norm(X, axis=0)
    S = np.hstack([X.real, X.imag])
    S -= rest @ (rest.T @ S)
    U, sv, _ = np.linalg.svd(S, full_matrices=False)
    keep = min(BASIS_EXTRA, int(np.sum(sv > 1e-10 * max(sv[0], 1e-300))))
    return np.hstack([rest, U[:, :keep]])


class Sweep:
    """The ``n_candidates`` lowest modes at each of ``speeds``, for tracking them (a Campbell diagram).

    Three ways, by the model's size:

    - reduced (the model is banded, or has at most :data:`DENSE_REFINE_MAX` DOFs, and
      :func:`sweep_basis` gives a basis V smaller than it): the Galerkin projection of
      Q(λ) = λ² M + λ (C + Ω G) + K onto V, VᵀQ(λ)V y = 0, solved at all speeds by one batched
      eigen-solve of its 2m-square linearisation.  Its modes x = V y are approximations (``exact[k]``
      False): :meth:`refine` makes them modes of the full model (:meth:`StateSpace.refine`),
      each certified by its residual, and :meth:`solve_full` replaces a speed's candidates by the
      full model's (``exact[k]`` True) where a caller cannot use the reduced ones.
    - full (no smaller basis, 2 n_dofs below :data:`ARNOLDI_MIN_STATES`): the same batched
      eigen-solve of the full model (V = I): every speed exact.
    - per speed (a large model that is not banded, e.g. with modal damping): :meth:`StateSpace.modes`
      at each speed, every speed exact.

    The batched eigen-solve: for the full model of an isotropic rotor (:attr:`StateSpace.isotropic`),
    that of its half in complex coordinates (:func:`_isotropic_modes`); for a conservative model
    (:attr:`StateSpace.conservative`) the Hermitian one of :func:`_gyroscopic_modes`, whose
    structure the projection keeps (VᵀKV, VᵀMV positive definite, VᵀGV skew); else the general ``eig``.

    Candidates are sorted by |λ| and limited to complex modes, as :func:`modes` does; their shapes
    are unit vectors (:meth:`shapes`: reduced coordinates y where not exact, else full vectors).

    Attributes
    ----------
    speeds : Ω (rad/s), shape (n_speeds,)
    V : the reduced model's orthonormal basis (n_dofs, m), or None
    y : the reduced model's unit shapes, coordinates in V (in the full model where V is None), shape
        (n_speeds, n_candidates, m), NaN-padded
    count : candidates at each speed (fewer where modes are overdamped)
    exact : per speed, whether its candidates are the full model's
    """

    def __init__(self, space: StateSpace, speeds, n_candidates):
        self.space = space
        self.speeds = speeds = np.asarray(speeds, float)
        self.n_candidates = n_candidates
        n, n_s = space.n, len(speeds)
        self._lam = np.full((n_s, n_candidates), np.nan, complex)
        self.count = np.zeros(n_s, int)
        self._x = np.full((n_s, n_candidates, n), np.nan, complex)  # full unit shapes where known
        self._ok = np.zeros((n_s, n_candidates), bool)  # a mode of the full model (exact or refined)
        self._done = np.zeros((n_s, n_candidates), bool)  # refined (or exact)
        self.V = sweep_basis(space, speeds, n_candidates) if space.banded or n <= DENSE_REFINE_MAX else None
        if self.V is None and 2 * n >= ARNOLDI_MIN_STATES:
            self.exact = np.zeros(n_s, bool)
            for k in range(n_s):
                self.solve_full(k)
            return
        V = np.eye(n) if self.V is None else self.V
        self._lam[:], self.y, self.count[:] = self._reduced_modes(V)
        self.exact = np.full(n_s, self.V is None)
        if self.V is None:  # the full model's own modes
            self._x[:] = self.y
            self._ok[:] = self._done[:] = ~np.isnan(self._lam)

    def _reduced_modes(self, V):
        """(λ (n_s, n_candidates), unit y (n_s, n_candidates, m), counts) of VᵀQ(λ)V y = 0 at all speeds."""
        space, speeds, m = self.space, self.speeds, V.shape[1]
        Mr, Cr, Gr, Kr = (V.T @ X @ V for X in (space.M, space._KC[1], space.G, space._KC[0]))
        if not space.constant_bearings and len(space._bearing_dofs):
            kb, cb = space._bearing_blocks(speeds)
            Vb = V[space._bearing_dofs[:, None] + np.arange(2)]  # (n_bearings, 2, m)
            Kr = Kr + np.einsum("bim,sbij,bjn->smn", Vb, kb, Vb)
            Cr = Cr + np.einsum("bim,sbij,bjn->smn", Vb, cb, Vb)
        found = _isotropic_modes(space, speeds) if self.V is None and space.isotropic else None
        if found is None and space.conservative:
            found = _gyroscopic_modes(Mr, Gr, Kr, speeds)
        if found is None:
            A = np.zeros((len(speeds), 2 * m, 2 * m))
            A[:, :m, m:] = np.eye(m)
            A[:, m:, :m] = -np.linalg.solve(Mr, Kr)
            A[:, m:, m:] = -np.linalg.solve(Mr, Cr) - speeds[:, None, None] * np.linalg.solve(Mr, Gr)
            try:
                lam, Z = np.linalg.eig(A)
            except np.linalg.LinAlgError:  # one speed did not converge: each on its own, with scipy's driver
                pairs = [scipy.linalg.eig(a, check_finite=False) for a in A]
                lam, Z = np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs])
            found = lam, Z[:, :m]
        lam, Z = found  # Z: the eigenvectors' displacement parts, (n_s, m, number of eigenvalues)
        keep = lam.imag > 1e-8 * np.abs(lam)  # complex modes, as in _modes_from
        c = min(self.n_candidates, lam.shape[1])
        order = np.argsort(np.where(keep, np.abs(lam), np.inf), axis=1, kind="stable")[:, :c]
        count = np.minimum(keep.sum(axis=1), c)
        out_lam = np.full((len(speeds), self.n_candidates), np.nan, complex)
        out_y = np.full((len(speeds), self.n_candidates, m), np.nan, complex)
        out_lam[:, :c] = np.take_along_axis(lam, order, axis=1)
        Y = np.take_along_axis(Z, order[:, None, :], axis=2).transpose(0, 2, 1)
        out_y[:, :c] = Y / np.linalg.norm(Y, axis=2, keepdims=True)
        pad = np.arange(self.n_candidates) >= count[:, None]
        out_lam[pad], out_y[pad] = np.nan, np.nan
        return out_lam, out_y, count

    def eigenvalues(self, k):
        """Candidate eigenvalues at speed ``k`` (refined ones where refined), shape (count[k],)."""
        return self._lam[k, : self.count[k]]

    def shapes(self, k):
        """Candidate unit shapes at speed ``k``: full vectors (count, n_dofs) if exact, else reduced coordinates (count, m)."""
        return self._x[k, : self.count[k]] if self.exact[k] else self.y[k, : self.count[k]]

    def modes_of(self, ks, cs):
        """(λ, full unit shapes, ok) of candidates ``cs`` at speeds ``ks`` (broadcast), refined or exact."""
        return self._lam[ks, cs], self._x[ks, cs], self._ok[ks, cs]

    def refine(self, ks, cs):
        """Make candidates ``cs`` at speeds ``ks`` (index arrays) modes of the full model, where not yet done.

        Refined towards :data:`SWEEP_RESIDUAL_TARGET`; ok when the residual reaches :data:`RESIDUAL_TOL`
        and the shape keeps a correlation (MAC) of :data:`REFINED_MAC` with the reduced one (it refined
        that mode, not a neighbour).
        """
        ks, cs = np.broadcast_arrays(np.asarray(ks, int), np.asarray(cs, int))
        todo = ~self._done[ks, cs]
        ks, cs = ks[todo], cs[todo]
        if not len(ks):
            return
        X0 = self.V @ self.y[ks, cs].T
        lam, X, res = self.space.refine(self.speeds[ks], self._lam[ks, cs], X0, target=SWEEP_RESIDUAL_TARGET)
        mac = np.abs(np.einsum("ij,ij->j", X0.conj(), X)) ** 2  # both unit
        self._lam[ks, cs], self._x[ks, cs] = lam, X.T
        self._ok[ks, cs] = (res <= RESIDUAL_TOL) & (mac >= REFINED_MAC)
        self._done[ks, cs] = True

    def solve_full(self, k):
        """Replace the candidates at speed ``k`` by the full model's (:meth:`StateSpace.modes`)."""
        found = self.space.modes(self.speeds[k], self.n_candidates)
        c = len(found.eigenvalues)
        self._lam[k], self._x[k] = np.nan, np.nan
        self._lam[k, :c] = found.eigenvalues
        self._x[k, :c] = found.shapes / np.linalg.norm(found.shapes, axis=1, keepdims=True)
        self._ok[k], self._done[k] = np.arange(self.n_candidates) < c, True
        self.count[k], self.exact[k] = c, True


def _gyroscopic_modes(M, G, K, speeds):
    """Eigenpairs of λ² M + λ Ω G + K, M and K Hermitian positive definite, G skew-Hermitian, at each of ``speeds``.

    A conservative gyroscopic system: its eigenvalues are imaginary.  With z = (x, λx) the problem is
    λ B z + E z = 0, B = [[Ω G, M], [−M, 0]] skew-Hermitian, E = diag(K, M) positive definite
    (Tisseur & Meerbergen 2001, "The quadratic eigenvalue problem", SIAM Review 43, 235, on gyroscopic
    systems and their linearisations); with E = L Lᴴ (Cholesky),
    S = L⁻¹ B L⁻ᴴ is skew-Hermitian, so i S is Hermitian, and its eigenvalues h give λ = −i/h
    with z = L⁻ᴴ w from its eigenvectors w.  One batched Hermitian ``eigh`` instead of the general
    ``eig`` of the state matrix: about half the time.  Returns (λ, the displacement parts x of the
    eigenvectors): for real M, G, K the m eigenvalues with Im λ > 0 ((n_s, m), (n_s, m, m): column
    j of x[s] for λ[s, j]; the other m are their conjugates), for complex ones all 2m ((n_s, 2m),
    (n_s, m, 2m)); or None where K is not positive definite to working precision (a free rotor:
    its rigid-body modes).
    """
    m = M.shape[0]
    k = np.linalg.eigvalsh(K)
    if not k[0] > 1e-13 * k[-1]:  # not positive definite to working precision (rigid-body modes)
        return None
    LK = scipy.linalg.cholesky(K, lower=True)
    LM = scipy.linalg.cholesky(M, lower=True)
    solve = lambda B: scipy.linalg.solve_triangular(LK, B, lower=True)  # noqa: E731
    Gs = solve(solve(G).conj().T).conj().T  # L_K⁻¹ G L_K⁻ᴴ
    X = solve(LM)  # L_K⁻¹ M L_M⁻ᴴ = L_K⁻¹ L_M
    H = np.zeros((len(speeds), 2 * m, 2 * m), complex)  # i S
    H[:, :m, :m] = (1j * speeds)[:, None, None] * ((Gs - Gs.conj().T) / 2)
    H[:, :m, m:] = 1j * X
    H[:, m:, :m] = -1j * X.conj().T
    h, W = np.linalg.eigh(H)  # ascending: for real M, G, K the first m are negative, the modes with Im λ > 0
    keep = m if np.isrealobj(M) and np.isrealobj(G) and np.isrealobj(K) else 2 * m
    return -1j / h[:, :keep], np.linalg.inv(LK.conj().T) @ W[:, :m, :keep]  # x, the displacement part of z = L⁻ᴴ w


def _isotropic_modes(space, speeds):
    """All modes (Im λ > 0) of an isotropic model (:attr:`StateSpace.isotropic`) from its half in complex coordinates.

    M, C, G, K commute with the quarter turn J about the axis, so they keep the eigenspace of J for
    +i, spanned by the columns of P (per node (e_v − i e_w)/√2 and (e_θy − i e_θz)/√2): restricted to it,
    the problem has half the DOFs, Pᴴ Q(λ) P, and complex matrices.  Its eigenvalues are those of
    the modes whirling backward (x = P y, circular orbits) and the conjugates of those whirling
    forward (x = conj(P y)): one half-size eigen-solve gives them all.  (The textbooks write an
    axisymmetric rotor in complex coordinates w + i v for the same reason: Lalanne & Ferraris 1998,
    *Rotordynamics Prediction in Engineering*; Genta 2005, *Dynamics of Rotating Systems*.)
    Returns (λ (n_s, n_dofs), displacement parts x (n_s, n_dofs, n_dofs)) as :func:`_gyroscopic_modes`,
    or None where the eigen-solve fails.
    """
    P = space._quarter_turn_basis
    n = P.shape[1]
    Mc, Cc, Gc, Kc = (P.conj().T @ X @ P for X in (space.M, space._KC[1], space.G, space._KC[0]))
    found = _gyroscopic_modes(Mc, Gc, Kc, speeds) if space.conservative else None
    if found is None:
        A = np.zeros((len(speeds), 2 * n, 2 * n), complex)
        A[:, :n, n:] = np.eye(n)
        A[:, n:, :n] = -np.linalg.solve(Mc, Kc)
        A[:, n:, n:] = -np.linalg.solve(Mc, Cc) - speeds[:, None, None] * np.linalg.solve(Mc, Gc)
        try:
            lam, Z = np.linalg.eig(A)
        except np.linalg.LinAlgError:  # one speed did not converge: the real form instead (Sweep)
            return None
        found = lam, Z[:, :n]
    lam, y = found
    x = P @ y
    conjugate = lam.imag < 0  # the conjugates of forward modes
    return np.where(conjugate, lam.conj(), lam), np.where(conjugate[:, None, :], x.conj(), x)


def modes(assembly: Assembly, speed=0.0, n_modes=None) -> Modes:
    """Complex modes of the rotor at constant ``speed`` (rad/s); the ``n_modes`` lowest (all by default).

    Overdamped (real) eigenvalues are not modes and are left out.
    """
    return StateSpace(assembly).modes(speed, n_modes)


def _modes_from(speed, lam, vec, n, n_modes, assembly):
    keep = lam.imag > 1e-8 * np.abs(lam)  # complex modes; overdamped (real) eigenvalues are left out
    lam, vec = lam[keep], vec[:n, keep].T
    order = np.argsort(np.abs(lam), kind="stable")  # by undamped natural frequency ω_n = |λ|
    lam, vec = lam[order], vec[order]
    if n_modes is not None:
        lam, vec = lam[:n_modes], vec[:n_modes]
    big = np.argmax(np.abs(vec), axis=1)
    vec = vec / vec[np.arange(len(vec)), big][:, None]
    nodes = vec.reshape(len(vec), -1, DOFS_PER_NODE)
    orbit = orbits(nodes[..., 0], nodes[..., 1])
    wn = np.abs(lam)
    return Modes(
        speed=float(speed),
        eigenvalues=lam,
        shapes=vec,
        frequency_hz=lam.imag / (2 * np.pi),
        natural_frequency=wn,
        damping_ratio=-lam.real / wn,
        log_decrement=-2 * np.pi * lam.real / lam.imag,
        orbit=orbit,
        whirl=whirl_direction(orbit),
        assembly=assembly,
    )
