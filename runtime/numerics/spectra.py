"""Spectra of periodic orbits and the products behind the bifurcation test functions of a continuation.

The products of many factors (a determinant, the bialternate product ∏_{i<j}) are kept as their sign times their
geometric mean, so that they change sign where the product does, without its overflow or underflow (a determinant of
a few hundred rows overflows a double).  The monodromy of a problem whose multipliers come from elsewhere (Hill's
method, the nontrivial ones of a limit cycle) is handed to the continuation as :func:`real_form`.
"""

import numpy as np
import scipy.linalg

from rotorgen.runtime.errors import ContinuationError


def geometric_product(factors):
    """sign(∏ f) · |∏ f|^(1/N) of N real or conjugate-closed factors (a real product).

    The product's sign and zeros, without its overflow or underflow.

    Parameters
    ----------
    factors : array_like of shape (N,)
        real or conjugate-closed.

    Returns
    -------
    float
        1 for no factors, 0 where one is 0.
    """
    f = np.asarray(factors)
    if f.size == 0:
        return 1.0
    if np.any(f == 0):
        return 0.0
    sign = 1.0 if np.cos(np.sum(np.angle(f))) > 0 else -1.0  # the real product's phase is 0 or π
    return float(sign * np.exp(np.mean(np.log(np.abs(f)))))


def bialternate_product(values, combine):
    """∏_{i<j} combine(v_i, v_j) (real for conjugate-closed sets), as its sign times its geometric mean.

    Parameters
    ----------
    values : array_like of shape (N,)
        the v_i.
    combine : callable
        ``combine(v_i, v_j)`` on arrays, elementwise.

    Returns
    -------
    float
        1 for fewer than two values.
    """
    v = np.asarray(values)
    i, j = np.triu_indices(v.size, 1)
    return geometric_product(combine(v[i], v[j])) if v.size > 1 else 1.0


def scaled_det(A):
    """det A as its sign times |det A|^(1/n) (see :func:`geometric_product`).

    Parameters
    ----------
    A : array_like of shape (n, n)

    Returns
    -------
    float
    """
    sign, logabs = np.linalg.slogdet(A)
    return float(sign * np.exp(logabs / len(A))) if sign != 0 else 0.0


def undo_root(f, n_factors, scale):
    """sign(f) · (|f|/scale)^N of a test f = sign(∏)·|∏|^(1/N) of N factors: the product, relative to scale^N.

    The N-th root flattens a simple zero of the product into |s − s*|^(1/N) (for the 120 pairs of 16 multipliers,
    within 1e-13 of the zero the test is still 0.78 of its size), on which a secant is no faster than bisection:
    about 40 corrections of a continuation to localise a Neimark–Sacker point to 1e-13 of the arclength, against 12
    on the product, which is smooth through its zero.  Sign-preserving and monotone in |f| (the exponent is clipped
    to ±700, inside a double's range), so that the bracket of a zero is the same as of f.

    Parameters
    ----------
    f : float
        the test, as :func:`geometric_product` or :func:`scaled_det` return it.
    n_factors : int
        N; 1 returns f itself.
    scale : float
        > 0, e.g. the larger |f| at the ends of the bracket.

    Returns
    -------
    float
    """
    if n_factors == 1 or f == 0.0:
        return f
    return float(np.copysign(np.exp(np.clip(n_factors * np.log(abs(f) / scale), -700.0, 700.0)), f))


def split_trivial(mu):
    """(trivial, others) of the Floquet multipliers ``mu`` of an autonomous orbit.

    Parameters
    ----------
    mu : (n,) complex multipliers, closed under conjugation

    Returns
    -------
    trivial : the real multiplier nearest to 1 (the phase shift's; real, as the monodromy is: a complex one nearer
        to 1 would split its conjugate pair), or the nearest of all if none is real or that one is ten times nearer
        than any real one (a double multiplier at 1, as at a fold of the cycles, computed as a close pair 1 ± iε)
    others : (n − 1,) the rest, by decreasing modulus; where the trivial one is complex its conjugate is taken as its
        real part, so that the rest stays closed under conjugation
    """
    mu = np.asarray(mu, complex)
    real = np.abs(mu.imag) <= 1e-12 * np.maximum(1.0, np.abs(mu))
    distance = np.abs(mu - 1)
    k = int(np.argmin(distance))
    if np.any(real) and not distance[k] < 0.1 * np.min(distance[real]):
        k = int(np.argmin(np.where(real, distance, np.inf)))
    rest = np.delete(mu, k)
    if not real[k] and rest.size:
        j = int(np.argmin(np.abs(rest - np.conj(mu[k]))))
        rest[j] = rest[j].real
    return mu[k], rest[np.argsort(-np.abs(rest), kind="stable")]


def real_form(multipliers, what="Floquet multipliers"):
    """A real block-diagonal matrix whose eigenvalues are the conjugate-closed ``multipliers``.

    Parameters
    ----------
    multipliers : (n,) complex values closed under conjugation (within 1e-8 relative)
    what : their name, for the message of the ContinuationError raised when a value has no conjugate

    Returns
    -------
    (n, n) real matrix: 1×1 blocks for the real values, [[Re z, Im z], [−Im z, Re z]] for each pair z, z̄
    """
    mu = np.asarray(multipliers, complex).ravel()
    used = np.zeros(len(mu), bool)
    blocks = []
    for i, z in enumerate(mu):
        if used[i]:
            continue
        used[i] = True
        if abs(z.imag) <= 1e-12 * max(1.0, abs(z)):
            blocks.append(np.array([[z.real]]))
            continue
        free = np.flatnonzero(~used)
        j = free[np.argmin(np.abs(mu[free] - np.conj(z)))] if len(free) else None
        if j is None or abs(mu[j] - np.conj(z)) > 1e-8 * max(1.0, abs(z)):
            raise ContinuationError(f"{what} {np.round(mu, 6)} are not closed under conjugation "
                                    f"({complex(z):.6g} has no conjugate)")
        used[j] = True
        blocks.append(np.array([[z.real, z.imag], [-z.imag, z.real]]))
    return scipy.linalg.block_diag(*blocks)
