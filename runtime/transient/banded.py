"""Linear solves of the step without pivoting: the band LU of J_lin (NumPy, once per speed), its forward and back
substitution written out as CasADi expressions, and the small dense LU of the condensed Newton's I + W D.

A shaft's matrices couple neighbouring nodes only, so J_lin is a band matrix; writing the substitutions out
keeps the compiled step free of calls into a linear-algebra library (docs/transient.md, "Condensed Newton").
"""

import casadi as ca
import numpy as np

from rotorgen.runtime.errors import IntegrationError


def band_order(system):
    """The order of the coordinates in which J_lin is banded: node by node, each support's (v, w) after its node's
    four coordinates; None where that is q's own (a rotor without supports).

    The supports' coordinates follow the shaft's in q (docs/architecture.md, "Degrees of freedom"): a linear bearing
    on a pedestal couples coordinates 4 n_nodes apart, which would widen J_lin's band to the whole matrix.  Taken in
    this order the band is at most the shaft's plus two (the substitutions' cost per step grows with n b; the
    turbocharger's figures are in docs/architecture.md, "Degrees of freedom").

    Parameters
    ----------
    system : System

    Returns
    -------
    ndarray of int, shape (n,), or None
        ``order[k]`` the coordinate of q that is the k-th of the banded order; None where it does not narrow the band
        (no supports, or only nonlinear bearings on them, whose coupling is not in J_lin).
    """
    order = system.rotor.node_order()
    return order if order is not None and bandwidth(system, order) < bandwidth(system) else None


def bandwidth(system, order=None):
    """Largest |i − j| over the nonzeros of M, C, G, K, K_Omega_dot: the half-bandwidth of J_lin.

    Parameters
    ----------
    system : System
        the system whose matrices are read.
    order : ndarray of int, optional
        the coordinates' order (:func:`band_order`); default q's own.

    Returns
    -------
    int
        the half-bandwidth (0 for diagonal matrices).
    """
    pattern = sum(np.abs(A) for A in (system.M, system.C, system.G, system.K, system.K_Omega_dot)) != 0
    if order is not None:
        pattern = pattern[np.ix_(order, order)]
    i, j = np.nonzero(pattern)
    return int(np.abs(i - j).max()) if len(i) else 0


def band_lu(J, b):
    """LU factors of the band matrix J (half-bandwidth b) without pivoting, as (L_band, U_band).

    ``L_band[i, k]`` = L[i, i − b + k] (unit lower factor, zero where i − b + k < 0), shape (n, b);
    ``U_band[i, k]`` = U[i, i + k] (zero past the end), shape (n, b + 1), with the inverse of the
    pivot U[i, i] in column 0.  Without pivoting the factors keep J's band.  That is stable for the
    schemes' J_lin, whose symmetric part c_a M + (1 + α)(K + c_v C) dominates its skew part
    (1 + α) c_v Ω G (Golub & Van Loan, *Matrix Computations*, §4.4); the backward error is checked.

    Parameters
    ----------
    J : (n, n) array
        The band matrix.
    b : int
        Its half-bandwidth (:func:`bandwidth`).

    Returns
    -------
    (L_band (n, b), U_band (n, b + 1))

    Raises
    ------
    IntegrationError
        Where the backward error |L U − J| / |J| exceeds 1e-10 (or a pivot is zero).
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


def band_solve(Lb, Ub, r, b):
    """x with L U x = r from :func:`band_lu`'s factors, written out as expressions.

    Parameters
    ----------
    Lb, Ub : callable
        Element accessors ``Lb(i, k)``, ``Ub(i, k)`` of the band factors (SX, DM or floats).
    r : casadi SX, MX or DM (n, 1)
        The right-hand side.
    b : int
        The half-bandwidth.

    Returns
    -------
    casadi vector (n, 1)
    """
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


def small_lu(A):
    """LU of the small SX matrix A without pivoting (it is I + W D, close to the identity).

    Parameters
    ----------
    A : casadi.SX of shape (m, m)
        the matrix.

    Returns
    -------
    casadi.SX of shape (m, m)
        packed: unit L below the diagonal, U above it, the pivots' inverses on it.
    """
    m = A.shape[0]
    a = [[A[i, j] for j in range(m)] for i in range(m)]
    for k in range(m):
        a[k][k] = 1 / a[k][k]
        for i in range(k + 1, m):
            a[i][k] = a[i][k] * a[k][k]
            for j in range(k + 1, m):
                a[i][j] = a[i][j] - a[i][k] * a[k][j]
    return ca.vertcat(*[ca.horzcat(*row) for row in a])


def small_lu_solve(lu, r):
    """x with L U x = r from :func:`small_lu`'s packed factors: the band solve with the full band.

    Parameters
    ----------
    lu : casadi.SX of shape (m, m)
        :func:`small_lu`'s packed factors.
    r : casadi.SX of shape (m, 1)
        the right-hand side.

    Returns
    -------
    casadi.SX of shape (m, 1)
        x.
    """
    b = r.numel() - 1
    return band_solve(lambda i, k: lu[i, i - b + k], lambda i, k: lu[i, i + k], r, b)



def band_solve_looped(Lb, Ub_reversed, r, b, chunk):
    """x with L U x = r as two loops over chunks of ``chunk`` rows (MX): the generated code holds one chunk's
    substitution and a loop, whatever the size of J_lin (docs/transient.md, "Compiled once per structure").

    The same operations in the same order as :func:`band_solve` (the terms outside the band are zero products).

    Parameters
    ----------
    Lb : casadi.MX of shape (rows b, 1)
        :func:`band_lu`'s ``L_band`` row by row, padded with zero rows to ``rows``, a whole number of chunks.
    Ub_reversed : casadi.MX of shape (rows (b + 1), 1)
        its ``U_band``, the rows in reverse order (the last first), then the zero rows of padding.
    r : casadi.MX of shape (n, 1)
        the right-hand side.
    b, chunk : int
        the half-bandwidth and the rows of a chunk.

    Returns
    -------
    casadi.MX of shape (n, 1)
    """
    n, rows = r.numel(), Ub_reversed.numel() // (b + 1)
    count, pad = rows // chunk, rows - n
    forward, backward = _chunk_functions(b, chunk)
    zero = ca.MX.zeros(b)
    z = forward.mapaccum("band_forward", count)(zero, ca.reshape(Lb, chunk * b, count),
                                                ca.reshape(ca.vertcat(r, ca.MX.zeros(pad)), chunk, count))[1]
    z_reversed = ca.vertcat(ca.vec(z)[n - 1 :: -1], ca.MX.zeros(pad))
    x = backward.mapaccum("band_backward", count)(zero, ca.reshape(Ub_reversed, chunk * (b + 1), count),
                                                  ca.reshape(z_reversed, chunk, count))[1]
    return ca.vec(x)[n - 1 :: -1]


def _chunk_functions(b, chunk):
    """The SX substitutions of one chunk: (window, factors' rows, right-hand side) -> (window after, solution rows),
    the window the last b values solved (zeros before the first)."""
    window, rhs = ca.SX.sym("window", b), ca.SX.sym("r", chunk)
    L, U = ca.SX.sym("L", chunk * b), ca.SX.sym("U", chunk * (b + 1))
    u = [window[k] for k in range(b)]
    for i in range(chunk):
        s = rhs[i]
        for k in range(b):
            s = s - L[i * b + k] * u[i + k]
        u.append(s)
    forward = ca.Function("band_forward_chunk", [window, L, rhs], [ca.vertcat(*u[chunk:]), ca.vertcat(*u[b:])])
    u = [window[k] for k in range(b)]
    for i in range(chunk):  # rows in reverse: x_i = U_ii⁻¹ (z_i − Σ_k U_{i,i+k} x_{i+k}), x_{i+k} the k-th last solved
        s = rhs[i]
        for k in range(1, b + 1):
            s = s - U[i * (b + 1) + k] * u[b + i - k]
        u.append(s * U[i * (b + 1)])
    backward = ca.Function("band_backward_chunk", [window, U, rhs], [ca.vertcat(*u[chunk:]), ca.vertcat(*u[b:])])
    return forward, backward


class BandProduct:
    """y = A x for every matrix A of one pattern, as a map of one chunk's products over chunks of ``chunk`` rows (MX):
    the code holds one chunk's products (the pattern's entries of its rows, the union over the chunks) and a loop.

    ``values(A)`` lays A's entries out for :meth:`__call__` (size × count, chunk by chunk; zeros where a chunk's row
    has no such entry).  The products of a row are summed in the order of its column offsets.

    Parameters
    ----------
    pattern : ndarray of bool, shape (n, n)
        where the matrices may have nonzeros (in the order in which they multiply).
    chunk : int
        rows of a chunk.
    """

    def __init__(self, pattern, chunk):
        n = len(pattern)
        self.n, self.chunk = n, chunk
        self.count = -(-n // chunk)
        i, j = np.nonzero(pattern)
        self.width = w = int(np.abs(i - j).max()) if len(i) else 0
        offsets = [sorted(set((j - i)[i % chunk == r].tolist())) for r in range(chunk)]
        self.entries = [(r, o) for r in range(chunk) for o in offsets[r]]
        self.size = len(self.entries)
        values, window = ca.SX.sym("A", self.size), ca.SX.sym("x", chunk + 2 * w)
        y = [ca.SX(0)] * chunk
        for e, (r, o) in enumerate(self.entries):
            y[r] = y[r] + values[e] * window[r + o + w]
        self.function = ca.Function("band_product_chunk", [values, window], [ca.vertcat(*y)]).map(self.count)
        # the chunks' windows of x padded with w zeros before and after: x_pad[k chunk : k chunk + chunk + 2w]
        self.windows = [k * chunk + m for k in range(self.count) for m in range(chunk + 2 * w)]

    def values(self, A):
        """A's entries in the layout of :meth:`__call__`'s first argument, flat (column-major (size, count)).

        Parameters
        ----------
        A : ndarray of shape (n, n)

        Returns
        -------
        ndarray of shape (size count,)
        """
        n, out = self.n, np.zeros((self.count, self.size))
        rows = np.array([r for r, _ in self.entries])
        cols = np.array([o for _, o in self.entries])
        for k in range(self.count):
            i, j = k * self.chunk + rows, k * self.chunk + rows + cols
            inside = (i < n) & (j >= 0) & (j < n)
            out[k, inside] = A[i[inside], j[inside]]
        return out.ravel()

    def __call__(self, values, x):
        """A x (MX, shape (n, 1)) from ``values`` (MX, :meth:`values`' layout) and x (MX, (n, 1))."""
        w, pad = self.width, self.count * self.chunk - self.n
        x_pad = ca.vertcat(ca.MX.zeros(w), x, ca.MX.zeros(pad + w))
        windows = ca.reshape(x_pad[self.windows], self.chunk + 2 * w, self.count)
        y = self.function(ca.reshape(values, self.size, self.count), windows)
        return ca.vec(y)[: self.n]
