"""The constant-speed step in pieces that are compiled once per structure: :class:`Pieces`.

The step of :mod:`~rotorgen.runtime.transient.newton` written as one SX expression holds every operation of the
linear part (four sparse products and the band substitutions, O(n b) of them) and of the forces twice over, with the
model's numbers as constants: its C grows with the model and changes with every number.  Here it is four functions:

- ``linear``: the predictor and the linear solve q_lin = q_p − J_lin⁻¹ R_lin(q_p) (n-dimensional);
- ``predict``: the predictor of the nonlinear coordinates y from the last step's linearisation and the first
  condensed Newton iteration with its check (m-dimensional);
- ``iterate``: one further iteration and its check (m-dimensional), called while needed (short-circuiting
  ``if_else``);
- ``finish``: the new state q = q_lin − (1 + α) P c, its velocity and acceleration, A and diag (n-dimensional).

Each takes the model's numbers as its last input (``D_linear`` … ``D_finish``): the SX pieces by
:func:`~rotorgen.runtime.transient.lifting.lift` (every constant moved to that input), the looped ones (large
models) by construction (M, C, G, K as sparse inputs, the scheme's numbers).  Looped, the linear part and the new
state are MX: sparse products, vector operations and the band substitutions as loops over chunks of rows
(:func:`~rotorgen.runtime.transient.banded.band_solve_looped`), so that the code's size does not grow with n.
docs/transient.md, "Compiled once per structure".
"""

import casadi as ca
import numpy as np

from rotorgen.runtime.transient.banded import band_solve_looped
from rotorgen.runtime.transient.lifting import lift
from rotorgen.runtime.transient.newton import SX_OPTIONS, Layout, NewtonStep, scheme_maps, scheme_numbers

#: The data inputs of every step function, after (X, A, t, p, L, tol): the pieces' numbers and the step h (s).
DATA = ("D_linear", "D_predict", "D_iterate", "D_finish", "h")


class Pieces:
    """The four functions of a constant-speed step of ``newton``'s system and ``scheme`` (module docstring).

    ``looped``: the linear part and the new state as MX loops (else written out in SX).  ``data``: the values of
    the data inputs (ndarrays, :data:`DATA`'s order); ``I_layout``: the m-dimensional iterate.
    """

    def __init__(self, newton: NewtonStep, scheme, looped):
        self.nw, self.scheme, self.looped = newton, scheme, looped
        m = newton.m
        self.I_layout = Layout(y=(m,), f=(m,), c=(m,), Fyd=(m, m), Fydd=(m, m), lu=(m, m), lowest=(1,),
                               residual=(1,), k=(1,), needed=(1,), scale=(1,), more=(1,))
        self.linear, d_linear = self._linear()
        self.finish, d_finish = self._finish()
        self.predict, d_predict, self.iterate, d_iterate = self._newton() if m else (None, np.zeros(0), None, np.zeros(0))
        self.data = [d_linear, d_predict, d_iterate, d_finish, np.array([newton.h])]

    # -- the linear part ---------------------------------------------------------------------------------
    def _unbalance(self):
        """The inputs and output of the discs' unbalance force F_u(t, p) (:meth:`System.unbalance`)."""
        t, p = ca.SX.sym("t"), ca.SX.sym("p", 2)
        return [t, p], [self.nw.system.unbalance(t, p)]

    def _linear(self):
        """``linear(X, A, t, p, L, D_linear) -> (base = (q_lin, q_p, v_p, a_p), yv = (q_lin, v₀, a₀)[S], ‖q_n‖∞,
        the residual of q_lin for a linear rotor)``."""
        nw, scheme = self.nw, self.scheme
        n, m, S = nw.n, nw.m, nw.system.S.tolist()
        if self.looped:
            return self._linear_looped()
        X, A, t, p = ca.SX.sym("X", 3 * n), ca.SX.sym("A", nw.A_layout.size), ca.SX.sym("t"), ca.SX.sym("p", 2)
        L = ca.SX.sym("L", nw.L_layout.size)
        ctx = nw.context(scheme, X, A, t, p, L)
        q_pred = ctx["q_pred"]
        q_lin = q_pred - ctx["solve"](ctx["R_lin"](q_pred, ctx["v_pred"], ctx["a_pred"]))
        outputs = [ca.vertcat(q_lin, q_pred, ctx["v_pred"], ctx["a_pred"]), ca.vertcat(q_lin[S], ctx["yd0"], ctx["ydd0"]),
                   ca.norm_inf(ctx["qn"]), ca.norm_inf(ctx["R_lin"](q_lin)) if not m else ca.SX(1, 1)]
        f = ca.Function(f"linear_{scheme.name}", [X, A, t, p, L], [ca.densify(x) for x in outputs],
                        ["X", "A", "t", "p", "L"], ["base", "yv", "scale", "res"], SX_OPTIONS)
        return lift(f, DATA[0])

    def _linear_looped(self):
        """The linear part as MX loops (module docstring): R_lin is affine in q with the Jacobian J_lin, so
        q_lin = q_p − J⁻¹ R_lin(q_p) = −J⁻¹ R_lin(0), and
        R_lin(0) = M a₀ + (1 + α)(D v₀ − F(t₁)) − α g_n,  g_n = D v_n + K q_n − F(t_n) + Sᵀ f_n (HHT),
        D = C + Ω G (speed data in L), every product in the band order (BandProduct)."""
        nw, scheme, s = self.nw, self.scheme, self.nw.system
        n, m, S = nw.n, nw.m, s.S.tolist()
        X, A, t, p = ca.MX.sym("X", 3 * n), ca.MX.sym("A", nw.A_layout.size), ca.MX.sym("t"), ca.MX.sym("p", 2)
        L = ca.MX.sym("L", nw.L_layout.size)
        numbers = scheme_numbers(scheme, nw.h)
        unbalance, u_values = lift(ca.Function("unbalance", *self._unbalance()))
        P = nw.products
        layout = Layout(k=(len(numbers),), M=(P["M"].size * P["M"].count,), K=(P["K"].size * P["K"].count,),
                        F_g=(n,), unbalance=(len(u_values),))
        D = ca.MX.sym(DATA[0], layout.size)
        parts, d = layout.unpack(D), nw.L_layout.unpack(L)
        k = {name: parts["k"][j] for j, name in enumerate(numbers)}
        qn, vn, an, q_pred, v_pred, a_pred, v0, a0, t1 = scheme_maps(scheme, X, t, n, k)
        order = None if nw.order is None else nw.order.tolist()
        banded = (lambda v: v) if order is None else (lambda v: v[order])  # noqa: E731
        external = lambda time: banded(parts["F_g"] + unbalance(time, p, parts["unbalance"]))  # noqa: E731
        M_a0 = P["M"](parts["M"], banded(a0))
        r = M_a0 + P["D"](d["damping"], banded(v0)) - external(t1)
        if scheme.alpha != 0:
            select = ca.DM(ca.sparsify(ca.DM(np.eye(n)[:, S])))  # Sᵀ: f on y to q's coordinates
            g_n = (P["D"](d["damping"], banded(vn)) + P["K"](parts["K"], banded(qn)) - external(t)
                   + banded(ca.mtimes(select, nw.A_layout.unpack(A)["f"])))
            r = k["one_plus_alpha"] * r - k["alpha"] * M_a0 - k["alpha"] * g_n
        x = band_solve_looped(d["Lb"], d["Ub"], r, nw.b, nw.chunk)
        q_lin_banded = -x
        q_lin = q_lin_banded if order is None else q_lin_banded[np.argsort(nw.order).tolist()]
        res = ca.MX(1, 1)
        if not m:  # the residual of q_lin: R_lin(q_lin) = R_lin(0) + J_lin q_lin, J_lin = c_a M + (1 + α)(c_v D + K)
            opa = k["one_plus_alpha"] if scheme.alpha != 0 else 1
            J_q = (k["c_a"] * P["M"](parts["M"], q_lin_banded)
                   + opa * (k["c_v"] * P["D"](d["damping"], q_lin_banded) + P["K"](parts["K"], q_lin_banded)))
            res = ca.norm_inf(r + J_q)
        outputs = [ca.vertcat(q_lin, q_pred, v_pred, a_pred), ca.vertcat(q_lin[S], v0[S], a0[S]), ca.norm_inf(qn), res]
        f = ca.Function(f"linear_{scheme.name}", [X, A, t, p, L, D], [ca.densify(x) for x in outputs],
                        ["X", "A", "t", "p", "L", DATA[0]], ["base", "yv", "scale", "res"])
        values = np.concatenate([list(numbers.values()), P["M"].values(nw.banded(s.M)), P["K"].values(nw.banded(s.K)),
                                 s.F_gravity, u_values])
        return f, values

    def _finish(self):
        """``finish(X, base, I, L, D_finish) -> (X_next, A_next, diag)``."""
        nw, scheme = self.nw, self.scheme
        n, S = nw.n, nw.system.S.tolist()
        kind = ca.MX if self.looped else ca.SX
        X, base, L = kind.sym("X", 3 * n), kind.sym("base", 4 * n), kind.sym("L", nw.L_layout.size)
        I_sym = kind.sym("I", self.I_layout.size)
        numbers = scheme_numbers(scheme, nw.h)
        D = kind.sym(DATA[3], len(numbers)) if self.looped else None  # written out: lift makes the numbers data
        k = {name: D[j] for j, name in enumerate(numbers)} if self.looped else numbers
        opa = k["one_plus_alpha"] if scheme.alpha != 0 else 1
        q_lin, q_pred, v_pred, a_pred = (base[j * n : (j + 1) * n] for j in range(4))
        P = nw.L_layout.unpack(L)["P"]
        ctx = dict(S=S, q_pred=q_pred, v_pred=v_pred, a_pred=a_pred, c_v=k["c_v"], c_a=k["c_a"], scheme=scheme, P=P,
                   opa=opa)
        if self.looped and nw.m:
            # P c as a sum of P's columns times c (contiguous vector loops; CasADi's dense product runs along P's
            # rows, a stride of n apart)
            ctx["times_P"] = lambda c: sum((P[:, j] * c[j] for j in range(1, nw.m)), P[:, 0] * c[0])
        I = {**self.I_layout.unpack(I_sym), "q_lin": q_lin}
        outputs = [ca.densify(x) for x in nw.finish(ctx, X, I)]
        names, outs = ["X", "base", "I", "L"], ["X_next", "A_next", "diag"]
        if not self.looped:
            return lift(ca.Function(f"finish_{scheme.name}", [X, base, I_sym, L], outputs, names, outs, SX_OPTIONS),
                        DATA[3])
        return ca.Function(f"finish_{scheme.name}", [X, base, I_sym, L, D], outputs, names + [DATA[3]], outs), \
            np.array(list(numbers.values()))

    def _newton(self):
        """(predict, its data, iterate, its data): ``predict(A, yv, scale, t, p, L, tol, D_predict) -> I`` (the
        predictor and the first iteration) and
        ``iterate(I, yv, t, p, L, tol, D_iterate) -> I``, both SX of the m nonlinear coordinates."""
        nw, scheme, m = self.nw, self.scheme, self.nw.m
        A, yv, scale = ca.SX.sym("A", nw.A_layout.size), ca.SX.sym("yv", 3 * m), ca.SX.sym("scale")
        t, p, L, tol = ca.SX.sym("t"), ca.SX.sym("p", 2), ca.SX.sym("L", nw.L_layout.size), ca.SX.sym("tol", 3)
        k = scheme_numbers(scheme, nw.h)
        d = nw.L_layout.unpack(L)
        ctx = dict(alpha=scheme.alpha, c_v=k["c_v"], c_a=k["c_a"], S=list(range(m)), yd0=yv[m : 2 * m],
                   ydd0=yv[2 * m :], t1=t if scheme.name == "sdirk" else t + k["h"], p=p, factors=d["factors"],
                   W=d["P"][nw.system.S.tolist(), :], opa=1 + scheme.alpha)
        ctx["P"] = ctx["W"]
        pack = lambda I: ca.densify(self.I_layout.pack(**I))  # noqa: E731
        # the predictor and the first iteration in one function: the forces' terms that depend on the time alone (the
        # balls' sin θ, cos θ) are then computed once for both
        I1 = nw.iterate(ctx, nw.predict(ctx, A, yv[:m], scale), tol)
        predict = ca.Function(f"predict_{scheme.name}", [A, yv, scale, t, p, L, tol], [pack(I1)],
                              ["A", "yv", "scale", "t", "p", "L", "tol"], ["I"], SX_OPTIONS)
        I_sym = ca.SX.sym("I", self.I_layout.size)
        I1 = nw.iterate(ctx, {**self.I_layout.unpack(I_sym), "q_lin": yv[:m]}, tol)
        iterate = ca.Function(f"newton_{scheme.name}", [I_sym, yv, t, p, L, tol], [pack(I1)],
                              ["I", "yv", "t", "p", "L", "tol"], ["I_next"], SX_OPTIONS)
        return (*lift(predict, DATA[1]), *lift(iterate, DATA[2]))

    # -- the step ------------------------------------------------------------------------------------
    def expand(self):
        """The step as a function of MX inputs ``(X, A, t, p, L, tol, *data) -> (X_next, A_next, diag)``: the pieces'
        calls, the iterations after the first each taken only while needed."""
        nw, m = self.nw, self.nw.m
        more = None
        if m:
            flag = self.I_layout.offsets["more"]
            Ix = [ca.MX.sym("I", self.I_layout.size), ca.MX.sym("yv", 3 * m), ca.MX.sym("t"), ca.MX.sym("p", 2),
                  ca.MX.sym("L", nw.L_layout.size), ca.MX.sym("tol", 3), ca.MX.sym(DATA[2], len(self.data[2]))]
            names = ["I", "yv", "t", "p", "L", "tol", DATA[2]]
            keep = ca.Function("converged", Ix, [Ix[0]], names, ["I_next"])
            for _ in range(nw.iterations - 1):
                I_next = self.iterate(*Ix)
                if more is not None:
                    I_next = more(I_next[flag], I_next, *Ix[1:])
                body = ca.Function("newton_again", Ix, [I_next], names, ["I_next"])
                more = ca.Function.if_else(f"newton_more_{self.scheme.name}", body, keep)

        def expand(X, A, t, p, L, tol, D_linear, D_predict, D_iterate, D_finish, h):
            base, yv, scale, res = self.linear(X, A, t, p, L, D_linear)
            if not m:  # a linear rotor: the linear solve is the step
                none = ca.MX(0, 1)
                I = ca.vertcat(none, none, none, ca.MX(0, 1), ca.MX(0, 1), ca.MX(0, 1), ca.MX(np.inf), res, 1, 1,
                               scale, 0)
            else:
                I = self.predict(A, yv, scale, t, p, L, tol, D_predict)
                if more is not None:
                    I = more(I[flag], I, yv, t, p, L, tol, D_iterate)
            return self.finish(X, base, I, L, D_finish)

        return expand
