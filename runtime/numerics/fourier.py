"""The Fourier machinery every harmonic balance shares: the real DFT pair and derivative of the series, its
coefficient layout and the solution type, the checks of a system's inputs, and the damped Newton method.

A periodic solution of base frequency ω (rad/s) is q(t) = a₀ + Σ_{k=1..H} a_k cos kωt + b_k sin kωt, stored per
coordinate as the rows (a₀, a₁, b₁, …, a_H, b_H); the unknowns are harmonic-major, ``Q[j·n + i]`` is basis function j
of coordinate i (the ordering of NLvib; Krack & Gross 2019, ch. 2).  The number of time samples of the alternating
frequency–time evaluation is discussed in docs/harmonic_balance.md.
"""

from dataclasses import dataclass

import numpy as np

from rotorgen.runtime.errors import ConvergenceError, ModelError

#: The input names allowed for f_nl.
FORCE_INPUTS = ("q", "qd", "qdd", "t", "omega")
#: The input names allowed for f_ex.
EXCITATION_INPUTS = ("t", "omega")


# -- Fourier machinery --------------------------------------------------------------------------


def default_n_time(H, degree=3):
    """Number of time samples per period that resolves every harmonic of a degree-``degree`` force: 2·degree·H + 1.

    Parameters
    ----------
    H : int
        number of harmonics.
    degree : int, optional
        the force's polynomial degree; default 3.

    Returns
    -------
    int
    """
    return 2 * degree * H + 1


def fourier_matrices(H, n_time):
    """The real DFT pair and derivative of the basis (1, cos τ, sin τ, …, cos Hτ, sin Hτ), τ = ωt.

    Parameters
    ----------
    H : int
        number of harmonics.
    n_time : int
        time samples per period.

    Returns
    -------
    E : ndarray of shape (n_time, 2H+1)
        basis at τ_m = 2πm/n_time (inverse DFT, coefficients → samples).
    E_inv : ndarray of shape (2H+1, n_time)
        its left inverse (DFT, samples → coefficients), exact for trigonometric polynomials of degree < n_time − H.
    nabla : ndarray of shape (2H+1, 2H+1)
        d/dτ on the coefficients.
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
    """(M, D, K, D_ω, H, n_time) of a harmonic-balance system as arrays and integers.

    Parameters
    ----------
    role : str
        starts the error message.
    M, D, K : array_like of shape (n, n)
        square matrices of one size.
    D_omega : array_like of shape (n, n) or None
        None: zeros.
    H : int
        H ≥ 0.
    n_time : int or None
        n_time ≥ 2H + 1; None: :func:`default_n_time`.
    degree : int
        the degree passed to :func:`default_n_time`.

    Returns
    -------
    tuple
        (M, D, K, D_ω) as float ndarrays of shape (n, n), H and n_time as int.

    Raises
    ------
    ModelError
        naming the input where one is not as above.
    """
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
    """Newton's method from ``x`` with step halving far from the solution.

    Returns (x, iterations) of the first full step below ``tol``·(1 + ‖x‖); a step that does not lower ‖R‖ is
    halved (up to 10 times) while it is above √tol·(1 + ‖x‖).

    Parameters
    ----------
    residual_and_jacobian : callable
        ``residual_and_jacobian(x) -> (R, J)``.
    residual : callable
        ``residual(x) -> R``.
    x : ndarray
        the start.
    tol : float
        the relative tolerance on the step.
    max_iter : int
        the most iterations.
    what, start_name : str
        what is solved and the name of its start, for the message.

    Returns
    -------
    (ndarray, int)
        (x, iterations).

    Raises
    ------
    ConvergenceError
        naming ``what`` and the start ``start_name`` otherwise.
    """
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
    """The input names of the casadi.Function ``function`` after checking each is in ``allowed``.

    Parameters
    ----------
    function : casadi.Function
    allowed : collection of str
        the allowed input names.
    role : str
        the name of ``function`` in the message.

    Returns
    -------
    list of str

    Raises
    ------
    ModelError
        naming it as ``role`` where an input name is not in ``allowed``.
    """
    names = function.name_in()
    bad = [s for s in names if s not in allowed]
    if bad:
        raise ModelError(
            f"{role} '{function.name()}': input name(s) {bad} are not allowed; name its inputs from {list(allowed)}"
        )
    return names


# -- results ------------------------------------------------------------------------------------


def harmonic_amplitudes(C):
    """|a₀| and √(a_k² + b_k²) of coefficient rows C (HBSolution's layout).

    Parameters
    ----------
    C : array_like of shape (…, 2H+1, n)
        coefficient rows (a₀, a₁, b₁, …).

    Returns
    -------
    ndarray of shape (…, H+1, n)
        in the unit of ``C``.
    """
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
        """The time-domain reconstruction: q(t) or its ``derivative``-th time derivative.

        Parameters
        ----------
        t : float or array_like
            times (s).
        derivative : int, optional
            order of the time derivative; default 0.

        Returns
        -------
        ndarray of shape (n, len(t))
            in the coordinates' units (m, rad) per s^derivative.
        """
        t = np.atleast_1d(np.asarray(t, float))
        k = np.arange(1, self.H + 1)
        c, s = self.coefficients[1::2], self.coefficients[2::2]
        phase = np.outer(k, self.omega * t) + derivative * np.pi / 2  # d/dt cos x = cos(x + π/2)
        scale = (k * self.omega)[:, None] ** derivative
        out = (c.T @ (scale * np.cos(phase))) + (s.T @ (scale * np.sin(phase)))
        if derivative == 0:
            out = out + self.coefficients[0][:, None]
        return out
