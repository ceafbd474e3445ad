"""One implicit step of the rotor as CasADi SX expressions: the condensed Newton iteration on the nonlinear
forces' coordinates y = S q, its predictor from the last step's linearisation and its convergence check.

The derivation (the affine maps of the schemes, R(q) = R_lin(q) + (1 + α) Sᵀ f(y), the m-dimensional
Newton by the Sherman–Morrison–Woodbury identity, the ramp's full-space iteration) is in docs/transient.md.
"""

import casadi as ca
import numpy as np

from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient.banded import BandProduct, band_order, band_solve, bandwidth, small_lu, small_lu_solve
from rotorgen.runtime.transient.schemes import SDIRK_GAMMA

SX_OPTIONS = {"cse": True}  # common subexpressions (the balls' sin θ, cos θ) computed once per function


class Layout:
    """Named slices of a flat vector: ``layout.unpack(v)`` -> dict of SX (reshaped, column-major)."""

    def __init__(self, **shapes):
        self.shapes, self.offsets, k = shapes, {}, 0
        for name, shape in shapes.items():
            self.offsets[name] = k
            k += int(np.prod(shape))
        self.size = k

    def unpack(self, v):
        out = {}
        for name, shape in self.shapes.items():
            k = self.offsets[name]
            part = v[k : k + int(np.prod(shape))]
            out[name] = ca.reshape(part, *shape) if len(shape) == 2 else part
        return out

    def pack(self, **parts):
        return ca.vertcat(*[ca.vec(parts[name]) for name in self.shapes])


def scheme_numbers(scheme, h):
    """The numbers of ``scheme``'s maps at the step ``h``, each as the step's expressions use it (so that a step built
    from these numbers as symbols computes what one built from the floats computes, operation for operation).

    Parameters
    ----------
    scheme : Scheme
    h : float
        the step (s).

    Returns
    -------
    dict
        {name: float}: h, c_v, c_a and the products of h the scheme's maps take (see :func:`scheme_maps`); for HHT
        also alpha and 1 + alpha.
    """
    c_v, c_a = scheme.coefficients(h)
    k = dict(h=h, c_v=c_v, c_a=c_a)
    if scheme.name == "sdirk":
        k.update(gamma_h=SDIRK_GAMMA * h)
    elif scheme.name == "houbolt":
        k.update(h_squared=h**2, six_h=6 * h, two_h=2 * h)
    else:
        be, g = scheme.beta, scheme.gamma
        k.update(h_one_minus_gamma=h * (1 - g), h_gamma=h * g, h2_half_minus_beta=h**2 * (0.5 - be), half_h2=0.5 * h**2)
    if scheme.alpha != 0:
        k.update(alpha=scheme.alpha, one_plus_alpha=1 + scheme.alpha)
    return k


def scheme_maps(scheme, X, t, n, k):
    """The step's start from its state X (SX or MX): (q_n, v_n, a_n, q_pred, v_pred, a_pred, v₀, a₀, t_{n+1}).

    v = c_v q + v₀ and a = c_a q + a₀ are the scheme's maps of the new displacement q (docs/transient.md,
    "Schemes"); (q_pred, v_pred, a_pred) the predictor and the maps' values there; v_n, a_n None where the state
    holds none (Houbolt, an SDIRK stage).  ``k`` holds :func:`scheme_numbers` (floats or symbols).
    """
    c_v, c_a = k["c_v"], k["c_a"]
    if scheme.name == "sdirk":
        # One stage: X = (q̂, v̂, A_g), the stage's explicit part and a guess of its acceleration;
        # t is the stage's own time.  The predictor Q_p = q̂ + γh (v̂ + γh A_g) has the maps'
        # values V(Q_p) = v̂ + γh A_g, A(Q_p) = A_g exactly (no cancellation).
        hg = k["gamma_h"]
        q_hat, v_hat, a_guess = X[:n], X[n : 2 * n], X[2 * n :]
        v_pred, a_pred = v_hat + hg * a_guess, a_guess
        q_pred = q_hat + hg * v_pred
        return q_hat, None, None, q_pred, v_pred, a_pred, v_pred - c_v * q_pred, a_pred - c_a * q_pred, t
    if scheme.name == "houbolt":
        q0, q1, q2 = X[:n], X[n : 2 * n], X[2 * n :]
        a0, v0 = (-5 * q0 + 4 * q1 - q2) / k["h_squared"], (-18 * q0 + 9 * q1 - 2 * q2) / k["six_h"]
        # the maps at q_pred, simplified: v(q_pred), a(q_pred)
        v_pred, a_pred = (5 * q0 - 8 * q1 + 3 * q2) / k["two_h"], (q0 - 2 * q1 + q2) / k["h_squared"]
        return q0, None, None, 3 * q0 - 3 * q1 + q2, v_pred, a_pred, v0, a0, t + k["h"]
    h = k["h"]
    qn, vn, an = X[:n], X[n : 2 * n], X[2 * n :]
    a0 = -(qn + h * vn + k["h2_half_minus_beta"] * an) * c_a
    v0 = vn + k["h_one_minus_gamma"] * an + k["h_gamma"] * a0
    q_pred = qn + h * vn + k["half_h2"] * an
    # the maps at q_pred (c_v = γ h c_a, c_a = 1/(β h²))
    return qn, vn, an, q_pred, vn + h * an, an, v0, a0, t + h


class NewtonStep:
    """The expressions of one step of one system at step size ``h``, from which :class:`Stepper` builds its
    functions (see its docstring for the inputs X, A, t, p, L, tol).

    ``ramp``: whether Ω̇ ≠ 0 (the factorisation is then inexact and each iteration re-solves in full);
    ``iterations``: the most Newton iterations a step takes (1 for a linear rotor at constant speed,
    whose linear solve is exact; the first is always taken, and the input ``tol[2]`` says how many more before
    the residual is first compared with the tolerance: ``first_check``).  ``chunk``: the rows of each call of a
    looped band solve (:func:`~rotorgen.runtime.transient.banded.band_solve_looped`; J_lin's factors in L then
    padded to a whole number of chunks, U's rows in reverse), or None where it is written out.  The layouts name
    the parts of L (``L_layout``: J_lin's band LU, P, the seals' speed factors), A (``A_layout``: the
    linearisation) and of an iterate (``I_layout``).
    """

    def __init__(self, system: System, h, ramp, iterations, chunk=None):
        self.system, self.h, self.ramp = system, float(h), ramp
        # With no nonlinear element and a constant speed the linear solve is exact: one iteration.
        self.iterations = iterations if (system.m or self.ramp) else 1
        self.n, self.m = system.n, system.m
        self.order = band_order(system)  # J_lin's LU is of J_lin[order][:, order] (None: as it is)
        self.b = min(bandwidth(system, self.order), self.n - 1)
        n, m, b = self.n, self.m, self.b
        # At constant speed the seals' speed factors (K0, D0, m_g) are speed data too, computed once.
        self.n_factors = 0 if self.ramp else system.n_speed_factors
        self.chunk = chunk
        self.rows = n if chunk is None else -(-n // chunk) * chunk  # J_lin's factors' rows in L
        # Looped, the products with M, K and the damping C + Ω G run in the band order, in chunks (BandProduct);
        # the damping at the speed is speed data (one product a step instead of two)
        self.products = {} if chunk is None else {
            name: BandProduct(self.banded(pattern), chunk)
            for name, pattern in (("M", system.M != 0), ("K", system.K != 0), ("D", (system.C != 0) | (system.G != 0)))}
        self.L_layout = Layout(Lb=(self.rows * b,), Ub=(self.rows * (b + 1),), P=(n, m), factors=(self.n_factors,),
                               damping=(self.products["D"].size * self.products["D"].count if chunk else 0,))
        self.A_layout = Layout(f=(m,), y=(m,), yd=(m,), ydd=(m,), Fyd=(m, m), Fydd=(m, m), lu=(m, m))
        # One Newton iterate and what its check needs: q_lin, y, f(y), the linearised force c that
        # produced y, the last iteration's ∂f/∂ẏ, ∂f/∂ÿ and LU, the smallest limit, the residual,
        # the iterations so far and the flag "not converged yet"; under a ramp also the iterate q
        # itself (q_lin is then the next iteration's, re-solved from q).
        self.I_layout = Layout(q_lin=(n,), q=(n if self.ramp else 0,), y=(m,), f=(m,), c=(m,), Fyd=(m, m), Fydd=(m, m),
                               lu=(m, m), lowest=(1,), residual=(1,), k=(1,), needed=(1,), scale=(1,), more=(1,))
        self._nonlinear_functions()

    def _nonlinear_functions(self):
        """f(y, ẏ, ÿ, t, p, c) with its limits, and its partial Jacobians in y, ẏ, ÿ (AD); c the seals'
        speed factors from L (empty under a ramp, where they follow Ω(t) and are computed in f)."""
        s, m = self.system, self.m
        y, yd, ydd, t, p = ca.SX.sym("y", m), ca.SX.sym("yd", m), ca.SX.sym("ydd", m), ca.SX.sym("t"), ca.SX.sym("p", 2)
        c = ca.SX.sym("c", self.n_factors)
        f, limits = s.nonlinear_given(y, yd, ydd, t, p, c) if self.n_factors else s.nonlinear(y, yd, ydd, t, p)
        lowest = ca.mmin(limits) if limits.numel() else ca.SX(np.inf)
        names = ["y", "yd", "ydd", "t", "p", "c"]
        self.force = ca.Function("force", [y, yd, ydd, t, p, c], [f, lowest], names, ["f", "lowest"], SX_OPTIONS)
        self.partials = ca.Function("force_jacobian", [y, yd, ydd, t, p, c],
                                    [ca.jacobian(f, y), ca.jacobian(f, yd), ca.jacobian(f, ydd)], names,
                                    ["Fy", "Fyd", "Fydd"], SX_OPTIONS)

    def context(self, scheme, X, A, t, p, L):
        """The step's SX quantities from its inputs: maps, predictor, linear data, residual parts.

        Parameters
        ----------
        scheme : Scheme
            the step's scheme.
        X, A, t, p, L : casadi.SX
            the step's inputs (see :class:`Stepper`).

        Returns
        -------
        dict
            the quantities by name (``R_lin``, ``solve``, ``q_pred``, ``c_v``, ``c_a``, ...).
        """
        s, n, b = self.system, self.n, self.b
        S = s.S.tolist()
        alpha = scheme.alpha
        k = scheme_numbers(scheme, self.h)
        c_v, c_a = k["c_v"], k["c_a"]
        qn, vn, an, q_pred, v_pred, a_pred, v0, a0, t1 = scheme_maps(scheme, X, t, n, k)
        d = self.L_layout.unpack(L)
        Lb, Ub = d["Lb"], d["Ub"]
        M, C, G, K = (ca.sparsify(ca.DM(x)) for x in (s.M, s.C, s.G, s.K))
        K_dot = ca.sparsify(ca.DM(s.K_Omega_dot))

        def r_lin(q, v, a, time):
            """The residual r without the nonlinear forces."""
            r = ca.mtimes(M, a) + ca.mtimes(C, v) + s.speed(time, p) * ca.mtimes(G, v) + ca.mtimes(K, q) - s.external(time, p)
            return r + p[1] * ca.mtimes(K_dot, q) if self.ramp else r

        g_n = 0
        if alpha != 0:  # HHT: g_n = r(q_n, v_n, a_n, t_n) − M a_n, its nonlinear part from A (f at step n)
            f_n = self.A_layout.unpack(A)["f"]
            g_n = r_lin(qn, vn, an, t) - ca.mtimes(M, an)
            if self.m:
                g_n = g_n + ca.mtimes(ca.DM(np.eye(n)[:, S]), f_n)

        def R_lin(q, v=None, a=None):
            v, a = (c_v * q + v0, c_a * q + a0) if v is None else (v, a)
            return (1 + alpha) * r_lin(q, v, a, t1) - alpha * ca.mtimes(M, a) - alpha * g_n

        return dict(
            scheme=scheme, S=S, alpha=alpha, opa=1 + alpha, c_v=c_v, c_a=c_a, a0=a0, v0=v0, qn=qn, q_pred=q_pred,
            v_pred=v_pred, a_pred=a_pred, t1=t1, p=p,
            P=d["P"], W=d["P"][S, :], R_lin=R_lin, yd0=v0[S], ydd0=a0[S], factors=d["factors"],
            solve=lambda r: self._ordered(r, lambda x: band_solve(lambda i, j: Lb[i * b + j],
                                                                  lambda i, j: Ub[i * (b + 1) + j], x, b)),
        )

    def banded(self, A):
        """A (n × n) in the band order (:attr:`order`)."""
        return A if self.order is None else A[np.ix_(self.order, self.order)]

    def _ordered(self, r, solve):
        """``solve`` of the banded order (:func:`~rotorgen.runtime.transient.banded.band_order`) applied to r in q's."""
        if self.order is None:
            return solve(r)
        return solve(r[self.order.tolist()])[np.argsort(self.order).tolist()]

    def _q(self, ctx, q_lin, c, rows=None):
        """q = q_lin − (1 + α) P c (only the ``rows`` if given); P c by ``ctx["times_P"]`` where it has one."""
        if rows is None and "times_P" in ctx:
            return q_lin - ctx["opa"] * ctx["times_P"](c)
        P = ctx["P"] if rows is None else ctx["P"][rows, :]
        q_lin = q_lin if rows is None else q_lin[rows]
        return q_lin - ctx["opa"] * ca.mtimes(P, c)

    def iterate(self, ctx, I, tol):
        """One Newton iteration from the iterate I (dict), and its check against the tolerance.

        Parameters
        ----------
        ctx : dict
            :meth:`context`'s quantities.
        I : dict
            the iterate (``I_layout``'s parts).
        tol : casadi.SX
            (force tolerance N, floor N/m).

        Returns
        -------
        dict
            the next iterate.
        """
        alpha, c_v, c_a, S = ctx["alpha"], ctx["c_v"], ctx["c_a"], ctx["S"]
        y, f, q_lin = I["y"], I["f"], I["q_lin"]
        Fy, Fyd, Fydd = self.partials(y, c_v * y + ctx["yd0"], c_a * y + ctx["ydd0"], ctx["t1"], ctx["p"], ctx["factors"])
        D = Fy + c_v * Fyd + c_a * Fydd
        lu = small_lu(ca.SX.eye(self.m) + (1 + alpha) * ca.mtimes(ctx["W"], D))
        g = y - q_lin[S] + (1 + alpha) * ca.mtimes(ctx["W"], f)
        c = f - ca.mtimes(D, small_lu_solve(lu, g))
        rest = dict(Fyd=Fyd, Fydd=Fydd, lu=lu, k=I["k"] + 1, needed=I["needed"], scale=I["scale"])
        return self._checked(ctx, q_lin, c, rest, tol)

    def _checked(self, ctx, q_lin, c, rest, tol):
        """The iterate q = q_lin − (1 + α) P c: f at its y, its residual, and whether to go on."""
        alpha, c_v, c_a, S = ctx["alpha"], ctx["c_v"], ctx["c_a"], ctx["S"]
        if self.ramp:
            # The factorisation is not that of this step's speed: evaluate R in full, re-solve.
            q = self._q(ctx, q_lin, c)
            y = q[S]
        else:
            y = self._q(ctx, q_lin, c, S)
        f, lowest = self.force(y, c_v * y + ctx["yd0"], c_a * y + ctx["ydd0"], ctx["t1"], ctx["p"], ctx["factors"])
        if self.ramp:
            r = ctx["R_lin"](q)
            residual = ca.norm_inf(r + (1 + alpha) * ca.mtimes(ca.DM(np.eye(self.n)[:, S]), f))
            q_lin = q - ctx["solve"](r)
        else:
            q = ca.SX(0, 1)
            residual = (1 + alpha) * ca.norm_inf(f - c)
        converged = residual <= tol[0] + tol[1] * rest["scale"]
        # on while short of the tolerance, and in any case to tol[2] (first_check) iterations; before those the
        # residual is not compared ("needed" is the first count from first_check on that met the tolerance, 0: none)
        checked = rest["k"] >= tol[2]
        more = ca.logic_or(ca.logic_not(checked), ca.logic_and(ca.logic_not(converged), rest["k"] < self.iterations))
        met = ca.if_else(ca.logic_and(converged, checked), rest["k"], 0)
        rest = {**rest, "needed": ca.if_else(rest["needed"] > 0, rest["needed"], met)}
        return dict(q_lin=q_lin, q=q, y=y, f=f, c=c, lowest=lowest, residual=residual, more=more, **rest)

    def start(self, scheme, X, A, t, p, L, tol):
        """The linear solve, the predictor and the first iteration (the step under a speed ramp, in all n coordinates;
        at constant speed :class:`~rotorgen.runtime.transient.pieces.Pieces`).

        Parameters
        ----------
        scheme : Scheme
            the step's scheme.
        X, A, t, p, L, tol : casadi.SX
            the step's inputs (see :class:`Stepper`).

        Returns
        -------
        dict
            the iterate after them.
        """
        ctx = self.context(scheme, X, A, t, p, L)
        q_pred = ctx["q_pred"]
        q_lin = q_pred - ctx["solve"](ctx["R_lin"](q_pred, ctx["v_pred"], ctx["a_pred"]))
        scale = ca.norm_inf(ctx["qn"])  # ‖q_n‖∞, for the tolerance's round-off floor
        if not self.m:  # a linear rotor under a ramp: the linear solve, iterated
            rest = dict(Fyd=ca.SX(0, 0), Fydd=ca.SX(0, 0), lu=ca.SX(0, 0), k=ca.SX(1), scale=scale, needed=ca.SX(0))
            return self._checked(ctx, q_lin, ca.SX(0, 1), rest, tol)
        return self.iterate(ctx, self.predict(ctx, A, q_lin, scale), tol)

    def predict(self, ctx, A, q_lin, scale):
        """The predictor: the step with f replaced by its linearisation at the last step,
        f ≈ f_A + D_A (y − y_A) + ∂f/∂ẏ (ẏ(y_A) − ẏ_A) + ∂f/∂ÿ (ÿ(y_A) − ÿ_A), with ẏ(y), ÿ(y) this step's maps and
        D_A the last iteration's, whose LU A carries; the iterate before the first iteration (dict).

        Parameters
        ----------
        ctx : dict
            :meth:`context`'s quantities (or their m-dimensional part, ``S`` the identity).
        A : casadi.SX
            the last step's linearisation.
        q_lin, scale : casadi.SX
            the linear part's solution (in q's, or its y = q_lin[S]) and ‖q_n‖∞.

        Returns
        -------
        dict
        """
        alpha, c_v, c_a, S = ctx["alpha"], ctx["c_v"], ctx["c_a"], ctx["S"]
        a = self.A_layout.unpack(A)
        y_A = a["y"]
        f_A = (a["f"] + ca.mtimes(a["Fyd"], c_v * y_A + ctx["yd0"] - a["yd"])
               + ca.mtimes(a["Fydd"], c_a * y_A + ctx["ydd0"] - a["ydd"]))
        y = y_A + small_lu_solve(a["lu"], q_lin[S] - y_A - (1 + alpha) * ca.mtimes(ctx["W"], f_A))
        f, lowest = self.force(y, c_v * y + ctx["yd0"], c_a * y + ctx["ydd0"], ctx["t1"], ctx["p"], ctx["factors"])
        return dict(q_lin=q_lin, y=y, f=f, k=ca.SX(0), needed=ca.SX(0), scale=scale)

    def finish(self, ctx, X, I):
        """The new state, A and diag from the final iterate I (dict).

        Parameters
        ----------
        ctx : dict
            :meth:`context`'s quantities.
        X : casadi.SX
            the step's state.
        I : dict
            the final iterate.

        Returns
        -------
        list of casadi.SX
            [X_next, A_next, diag] (see :class:`Stepper`).
        """
        n, S = self.n, ctx["S"]
        q = I["q"] if self.ramp else self._q(ctx, I["q_lin"], I["c"]) if self.m else I["q_lin"]
        # v, a by the maps written from the predictor, v = v(q_p) + c_v (q − q_p) (exact, and without
        # the cancellation of c_v q + v₀ at small steps).
        dq = q - ctx["q_pred"]
        v, a = ctx["v_pred"] + ctx["c_v"] * dq, ctx["a_pred"] + ctx["c_a"] * dq
        Xn = ca.vertcat(q, X[:n], X[n : 2 * n]) if ctx["scheme"].name == "houbolt" else ca.vertcat(q, v, a)
        A_next = self.A_layout.pack(f=I["f"], y=q[S], yd=v[S], ydd=a[S], Fyd=I["Fyd"], Fydd=I["Fydd"], lu=I["lu"])
        diag = ca.vertcat(I["residual"], I["lowest"], I["scale"], I["k"], I["needed"])
        return [Xn, A_next, diag]

    def linearization(self, scheme):
        """A at a state: f(y, ẏ, ÿ, t), its partial Jacobians and the LU of I + (1 + α) W D.

        Parameters
        ----------
        scheme : Scheme
            the scheme whose coefficients and α enter the LU.

        Returns
        -------
        casadi.Function
            ``linearize(y, yd, ydd, t, p, L) -> A``.
        """
        m = self.m
        y, yd, ydd, t, p = ca.SX.sym("y", m), ca.SX.sym("yd", m), ca.SX.sym("ydd", m), ca.SX.sym("t"), ca.SX.sym("p", 2)
        L = ca.SX.sym("L", self.L_layout.size)
        c_v, c_a = scheme.coefficients(self.h)
        d = self.L_layout.unpack(L)
        f, _ = self.force(y, yd, ydd, t, p, d["factors"])
        Fy, Fyd, Fydd = self.partials(y, yd, ydd, t, p, d["factors"])
        W = d["P"][self.system.S.tolist(), :]
        lu = small_lu(ca.SX.eye(m) + (1 + scheme.alpha) * ca.mtimes(W, Fy + c_v * Fyd + c_a * Fydd))
        A = self.A_layout.pack(f=f, y=y, yd=yd, ydd=ydd, Fyd=Fyd, Fydd=Fydd, lu=lu)
        return ca.Function("linearize", [y, yd, ydd, t, p, L], [A], ["y", "yd", "ydd", "t", "p", "L"], ["A"])
