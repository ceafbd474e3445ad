"""Two-parameter continuation of a fold: the minimally extended system (Kuznetsov, *Elements of Applied Bifurcation
Theory*, §10.2.1), followed by :meth:`rotorgen.runtime.numerics.continuation.ZeroProblem.continue_branch`."""

import casadi as ca
import numpy as np

from rotorgen.runtime.numerics.continuation import SpecialPoint, ZeroProblem


def fold_problem(G, p, lam_index: int, mu_index: int, fold: SpecialPoint, names=("lambda", "mu"),
                 nonsmooth="smooth"):
    """The minimally extended system of a fold, for continuation in a second parameter μ = p[mu_index].

    Unknowns U = (u, v, λ), n + n + 1; equations G(u, p) = 0, G_u v = 0, cᵀv − 1 = 0 with c the null vector at the
    detected fold (Kuznetsov, *Elements of Applied Bifurcation Theory*, §10.2.1).  Jacobians (second derivatives of
    G included) by CasADi's AD.

    Parameters
    ----------
    G : casadi.Function
        the named ``casadi.Function`` ``G(u, p) -> r``.
    p : array_like
        the parameter values.
    lam_index, mu_index : int
        the indices of λ and μ in ``p``.
    fold : SpecialPoint
        the detected fold (its u, λ and null vector).
    names : tuple of str, optional
        names of λ and μ; default ("lambda", "mu").
    nonsmooth : str, optional
        copied into the ZeroProblem; default "smooth".

    Returns
    -------
    (ZeroProblem, ndarray of shape (2n + 1,), float)
        (ZeroProblem, U0, mu0) for :meth:`ZeroProblem.continue_branch`; along the result, λ is ``branch.u[:, -1]``.
    """
    p = np.array(p, dtype=float).ravel()
    n = G.size1_in(0)
    u, v, lam, mu = ca.MX.sym("u", n), ca.MX.sym("v", n), ca.MX.sym("lam"), ca.MX.sym("mu")
    c = np.asarray(fold.vector, float)
    c = c / np.linalg.norm(c)
    pp = ca.vertcat(*[lam if i == lam_index else mu if i == mu_index else p[i] for i in range(p.size)])
    r = G(u, pp)
    H = ca.vertcat(r, ca.jtimes(r, u, v), ca.dot(ca.DM(c), v) - 1)
    U = ca.vertcat(u, v, lam)
    F = ca.Function("fold_system", [U, mu], [H, ca.jacobian(H, U), ca.jacobian(H, mu)], ["U", "mu"], ["H", "H_U", "H_mu"])

    def evaluate(UU, m):
        h, hU, hm = F(UU, m)
        return np.array(h).ravel(), np.array(hU), np.array(hm).ravel()

    U0 = np.concatenate([fold.u, c, [fold.lam]])
    problem = ZeroProblem(evaluate=evaluate, n=2 * n + 1, parameter=names[1], nonsmooth=nonsmooth)
    return problem, U0, float(p[mu_index])
