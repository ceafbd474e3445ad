"""Fixed-step Gauss–Legendre collocation of ż = F(z, τ, P) over a segment, as CasADi functions built of one step.

A step of length h from (τ_k, z_k) solves for the stage states X = (X_1 … X_s), n × s,

    G(X) = X − z_k 1ᵀ − h F(X) Aᵀ = 0,    F(X)_{:, j} = F(X_j, τ_k + c_j h, P),

by Newton's method (CasADi's ``fast_newton``, sparse QR of ∂G/∂X), and then z_{k+1} = (1 − Σd) z_k + X d with
dᵀ = bᵀA⁻¹, the form of the update that needs no evaluation of F (Hairer & Wanner, *Solving ODEs II*, §IV.8);
(A, b, c) is the s-stage Gauss method of order 2s (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.7), the same
discretisation as CasADi's ``collocation`` integrator with ``collocation_scheme = "legendre"``.  A step starts its
Newton iteration from the previous step's collocation polynomial extrapolated to its nodes (Hairer & Wanner II,
§IV.8, starting values), the first step from X = z_0 1ᵀ.  ∂G/∂X = I − h (A ⊗ I) blockdiag(∂F/∂z(X_j)) is assembled
from one stage's ∂F/∂z (given to the solver as its Jacobian), so that the only code that grows with the system is
one stage's F and its derivatives.

The sensitivities are those of the implicit function theorem, step by step: with Φ = ∂z_k/∂z_0 and Ψ = ∂z_k/∂p
carried along, ∂X/∂(z_0, p) = (∂G/∂X)⁻¹ [1 ⊗ Φ, 1 ⊗ Ψ − ∂G/∂p] (one factorisation, n + n_p right-hand sides), and
Φ, Ψ are updated by the same linear form as z.  The steps are ``Function.mapaccum`` of one step, whose C calls the
one step's code in unrolled groups of ten (its size grows as log N with the steps N): the C of CasADi's own
integrator with its AD sensitivities writes the forward derivatives of every stage out for all n + n_p directions
(56,000 lines for 40 states, five minutes of compiling on a busy 2-core machine), this one is a few thousand lines
(seconds; benchmarks/RESULTS_continuation.md).

Each step also returns max |G(X)| at the X it used, relative to 1 + max |X|: compiled code cannot report a failed
Newton iteration (CasADi's generated ``fast_newton`` returns its last iterate), so its callers check that number
(:data:`STAGE_TOL`).
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

# fast_newton stops at max |G| < 1e-12 σ or a step below 1e-12 σ (σ = 1 + max |z|; CasADi's absolute defaults, made
# relative) within its 1000 iterations.  A solve it ended there without converging (divergence, a cycle, NaN) leaves
# a stage residual of the order of the state, or NaN; a converged one, the round-off of h·F, below 1e-9 even for stiff
# models.  STAGE_TOL tells the two apart with a wide margin either side; the accuracy is the solver's stop's.
STAGE_TOL = 1e-6


@dataclass(frozen=True)
class GaussLegendre:
    """The Butcher tableau of the s-stage Gauss–Legendre collocation method (order 2s).

    Attributes
    ----------
    c : (s,) nodes in (0, 1), the roots of the shifted Legendre polynomial of degree s
    A : (s, s) a_ij = ∫₀^{c_i} ℓ_j(θ) dθ, ℓ_j the Lagrange polynomials on c (the collocation conditions)
    b : (s,) weights b_j = ∫₀¹ ℓ_j(θ) dθ
    d : (s,) dᵀ = bᵀA⁻¹, the update z₁ = (1 − Σd) z₀ + Σ d_j X_j
    extrapolation : (s + 1, s) E: the collocation polynomial through (0, z₀), (c_j, X_j) at 1 + c_i is
        [z₀, X] E[:, i], the next step's starting values
    """

    c: np.ndarray
    A: np.ndarray
    b: np.ndarray
    d: np.ndarray
    extrapolation: np.ndarray

    @classmethod
    def of_degree(cls, s: int) -> "GaussLegendre":
        """The tableau with s stages (s ≥ 1).

        Parameters
        ----------
        s : int
            the number of stages (CasADi's ``interpolation_order``).

        Returns
        -------
        GaussLegendre
        """
        c = np.polynomial.legendre.leggauss(s)[0] / 2 + 0.5  # Gauss points on (-1, 1) mapped to (0, 1)
        A, b = np.empty((s, s)), np.empty(s)
        for j in range(s):
            ell = _lagrange(c, j)
            integral = ell.integ()
            b[j] = integral(1.0) - integral(0.0)
            A[:, j] = integral(c) - integral(0.0)
        d = np.linalg.solve(A.T, b)
        nodes = np.concatenate([[0.0], c])
        E = np.array([[_lagrange(nodes, r)(1.0 + ci) for ci in c] for r in range(s + 1)])
        return cls(c, A, b, d, E)


def _lagrange(nodes, j):
    """The Lagrange polynomial that is 1 at nodes[j] and 0 at the other nodes (numpy Polynomial)."""
    others = np.delete(nodes, j)
    return np.polynomial.Polynomial.fromroots(others) / np.prod(nodes[j] - others)


class CollocationSegment:
    """z(τ₀) ↦ z(τ₀ + S h) of ż = F(z, τ, P) by S Gauss–Legendre steps of length h (module docstring).

    Parameters
    ----------
    dae : casadi.Function
        ``dae(z, tau, P) -> (zdot, trace)``, SX-evaluable: the right-hand side F (n,) at the time τ from the segment's
        start and an integrand whose quadrature over the segment is returned (Liouville's tr ∂F/∂z); P holds the
        n_p parameters p that are differentiated first, then any others (the segment's start, for ``dae`` to use).
    n_p : int
        how many leading entries of P are the parameters p of the sensitivities Ψ = ∂z/∂p.
    steps, h : int, float
        the number of steps S and their length in τ.
    degree : int
        the stages s of the Gauss method.

    Attributes
    ----------
    flow : ``segment(z0, P) -> (zf, qf, stage_residual)``, zf (n,), qf the quadrature, stage_residual (1, S) each
        step's max |G| / (1 + max |X|)
    sensitivity : ``segment_sensitivity(z0, P) -> (zf, Phi, Psi, qf, stage_residual)`` with Φ = ∂zf/∂z0 (n, n) and
        Ψ = ∂zf/∂p (n, n_p)
    trajectory : ``trajectory(z0, P) -> (z, stage_residual)``, z (n, S) the state at the end of every step
    tableau : the GaussLegendre tableau;  dae, steps, h : as given
    """

    def __init__(self, dae: ca.Function, n_p: int, steps: int, h: float, degree: int):
        self.tableau = tab = GaussLegendre.of_degree(degree)
        self.dae, self.steps, self.h = dae, int(steps), float(h)
        n, s, n_P = dae.numel_in(0), degree, dae.numel_in(2)
        z, tau, P = ca.SX.sym("z", n), ca.SX.sym("tau"), ca.SX.sym("P", n_P)
        f, q = dae(z, tau, P)
        # one stage's F, ∂F/∂z, ∂F/∂p and quadrature integrand: the only code that grows with the system
        stage = ca.Function("collocation_stage", [z, tau, P], [f, ca.jacobian(f, z), ca.jacobian(f, P[:n_p]), q],
                            ["z", "tau", "P"], ["F", "F_z", "F_p", "q"]).map(s)
        self._n, self._n_p, self._n_P = n, n_p, n_P
        self._stage = stage
        self._AI = ca.sparsify(ca.DM(np.kron(tab.A, np.eye(n))))  # A ⊗ I, stage-major
        self.solver = self._newton()
        self.flow, self.trajectory = self._segment(False)
        self.sensitivity = self._segment(True)

    def _stages(self, x, data):
        """(G, ∂G/∂X, ∂G/∂p, q_step) at the stage vector x (n·s, stage-major) and data = (z, P, τ_k), in MX."""
        n, s, h, tab = self._n, len(self.tableau.c), self.h, self.tableau
        z, P, tau = data[:n], data[n:n + self._n_P], data[n + self._n_P]
        X = ca.reshape(x, n, s)
        F, F_z, F_p, q = self._stage(X, tau + ca.DM(tab.c).T * h, ca.repmat(P, 1, s))
        G = x - ca.repmat(z, s, 1) - h * ca.mtimes(self._AI, ca.vec(F))
        blocks = ca.diagcat(*[F_z[:, j * n:(j + 1) * n] for j in range(s)])
        G_X = ca.DM.eye(n * s) - h * ca.mtimes(self._AI, blocks)
        G_p = -h * ca.mtimes(self._AI, ca.vertcat(*[F_p[:, j * self._n_p:(j + 1) * self._n_p] for j in range(s)]))
        return G, G_X, G_p, h * ca.mtimes(q, ca.DM(tab.b))

    def _newton(self):
        """fast_newton on the scaled stage increments y = vec(X − z 1ᵀ) / σ, σ = 1 + max |z|, and G / σ: the same
        iterates as on X and G (Newton is affine invariant) with its absolute stops (1e-12 on |G| and on the step)
        made relative to the state, which round-off allows for states of any size."""
        n, s = self._n, len(self.tableau.c)
        y, data = ca.MX.sym("y", n * s), ca.MX.sym("data", n + self._n_P + 1)
        z, sigma = data[:n], 1 + ca.mmax(ca.fabs(data[:n]))
        G, G_X, _, _ = self._stages(ca.repmat(z, s, 1) + sigma * y, data)
        residual = ca.Function("collocation_stages", [y, data], [G / sigma], ["y", "data"], ["G"])
        jacobian = ca.Function("collocation_stages_jac", [y, data], [G_X, G / sigma], ["y", "data"], ["jac_G_y", "G"])
        return ca.rootfinder("collocation_newton", "fast_newton", residual,
                             {"error_on_fail": True, "jacobian_function": jacobian})

    def _segment(self, sensitivities):
        """The segment's function: ``mapaccum`` of one step (module docstring)."""
        n, n_p, n_P, tab = self._n, self._n_p, self._n_P, self.tableau
        s = len(tab.c)
        d, E = ca.DM(tab.d), ca.DM(tab.extrapolation)
        one_minus = float(1.0 - np.sum(tab.d))
        z, guess, q = ca.MX.sym("z", n), ca.MX.sym("guess", n, s), ca.MX.sym("q")
        Phi, Psi = ca.MX.sym("Phi", n, n), ca.MX.sym("Psi", n, n_p)
        P, tau = ca.MX.sym("P", n_P), ca.MX.sym("tau")
        data, sigma = ca.vertcat(z, P, tau), 1 + ca.mmax(ca.fabs(z))
        start = ca.repmat(z, s, 1)
        x = start + sigma * self.solver((ca.vec(guess) - start) / sigma, data)
        G, G_X, G_p, q_step = self._stages(x, data)
        X = ca.reshape(x, n, s)
        check = ca.mmax(ca.fabs(G)) / (1 + ca.mmax(ca.fabs(x)))
        accumulated, out = [z, guess], [one_minus * z + ca.mtimes(X, d), ca.mtimes(ca.horzcat(z, X), E)]
        if sensitivities:
            S = ca.solve(G_X, ca.horzcat(ca.repmat(Phi, s, 1), ca.repmat(Psi, s, 1) - G_p), "qr")  # ∂X/∂(z0, p)
            update = one_minus * ca.horzcat(Phi, Psi) + sum(float(tab.d[j]) * S[j * n:(j + 1) * n, :] for j in range(s))
            accumulated += [Phi, Psi]
            out += [update[:, :n], update[:, n:]]
        name = "collocation_step" + ("_sensitivity" if sensitivities else "")
        step = ca.Function(name, accumulated + [q, P, tau], out + [q + q_step, check])
        loop = step.mapaccum(name + "s", self.steps, len(accumulated) + 1)
        z0, P0 = ca.MX.sym("z0", n), ca.MX.sym("P", n_P)
        times = ca.DM(np.arange(self.steps) * self.h).T
        start = [z0, ca.repmat(z0, 1, s)] + ([ca.DM.eye(n), ca.DM.zeros(n, n_p)] if sensitivities else [])
        res = loop(*start, 0, ca.repmat(P0, 1, self.steps), times)
        last = [r[:, -(r.size2() // self.steps):] for r in res[:-1]]
        if sensitivities:
            return ca.Function("segment_sensitivity", [z0, P0], [last[0], last[2], last[3], last[4], res[-1]],
                               ["z0", "P"], ["zf", "Phi", "Psi", "qf", "stage_residual"])
        return (ca.Function("segment", [z0, P0], [last[0], last[2], res[-1]], ["z0", "P"], ["zf", "qf", "stage_residual"]),
                ca.Function("trajectory", [z0, P0], [res[0], res[-1]], ["z0", "P"], ["z", "stage_residual"]))
