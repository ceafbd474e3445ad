"""The harmonic-balance residual, Jacobian and Hill matrices in structured form, evaluated numerically.

The AD route of :class:`rotorgen.runtime.numerics.harmonic_balance.HarmonicBalance` differentiates the whole AFT chain as
one symbolic graph, whose size grows as n_time·(2H + 1)·n: for a rotor with a contact that needs 512 samples and
30 harmonics it takes minutes to build.  The derivative has a structure that graph does not use (Krack & Gross
2019, ch. 3): with the samples q(t_m) = E Q, q̇ = ω E∇ Q, q̈ = ω² E∇² Q of each nonlinear coordinate,

    ∂F̂_a/∂Q_b = E⁺ [diag ∂f_a/∂q_b(t_m) E + ω diag ∂f_a/∂q̇_b(t_m) E∇ + ω² diag ∂f_a/∂q̈_b(t_m) E∇²],

so only f_nl and its m × m sample Jacobians are needed, from one small CasADi function of (q, q̇, q̈, t, ω)
mapped over the samples, and the rest is dense NumPy products.  The linear part is
kron(I, K) + ω kron(∇, D + ωD_ω) + ω² kron(∇², M) in the harmonic-major ordering Q[j·n + i].

The functions here have the call signatures of the AD ones (``residual(Q, ω)``, ``jacobian(Q, ω)``,
``hill(Q, ω)``, ``trace_A(Q, ω)``) and return NumPy arrays; tests/runtime/numerics/test_harmonic_balance.py checks them
against the AD route.
"""

import casadi as ca
import numpy as np

_ALL = ("q", "qd", "qdd", "t", "omega")


def with_jacobians(function, n_in, names, sym):
    """``function`` as a function of all five inputs (q, qd, qdd, t, omega), with the Jacobian of its output to each.

    Its missing inputs are ignored; one casadi.Function, to be mapped over the time samples.

    Parameters
    ----------
    function : casadi.Function
    n_in : int
        the size of q.
    names : sequence of str
        the inputs ``function`` takes.
    sym : type
        casadi.SX or casadi.MX.

    Returns
    -------
    casadi.Function
        outputs: the output as a column, then its Jacobians in q, qd, qdd, t, omega.
    """
    args = {"q": sym.sym("q", n_in), "qd": sym.sym("qd", n_in), "qdd": sym.sym("qdd", n_in), "t": sym.sym("t"),
            "omega": sym.sym("omega")}
    out = function(**{k: args[k] for k in names})[function.name_out(0)]
    out = ca.reshape(out, -1, 1)
    jac = [ca.jacobian(out, args[k]) for k in _ALL]
    return ca.Function(f"{function.name()}_with_jacobians", [args[k] for k in _ALL], [out] + jac)


class Structured:
    """Residual, Jacobian, Hill matrices and tr A of a HarmonicBalance, numerically in structured form."""

    def __init__(self, hb):
        self.hb = hb
        m, nt = hb.m, hb.n_time
        nh = 2 * hb.H + 1
        self.nh = nh
        self.tau = 2 * np.pi * np.arange(nt) / nt
        self.E, self.Ei, self.nab = hb.E, hb.E_inv, hb.nabla
        self.E1, self.E2 = hb.E @ hb.nabla, hb.E @ hb.nabla @ hb.nabla
        self.S = np.asarray(hb.nl_dofs, int) if m else np.zeros(0, int)
        sym_of = lambda f: ca.SX if f.is_a("SXFunction") else ca.MX  # noqa: E731
        self.f = None
        if hb.f_nl is not None:
            self.f = with_jacobians(hb.f_nl, m, hb.f_nl.name_in(), sym_of(hb.f_nl)).map(nt)
        self.g = None
        if hb.f_ex is not None:
            g = hb.f_ex
            sym = sym_of(g)
            t, w = sym.sym("t"), sym.sym("omega")
            args = {"t": t, "omega": w}
            out = ca.reshape(g(**{k: args[k] for k in g.name_in()})[g.name_out(0)], -1, 1)
            self.g = ca.Function("excitation_with_derivatives", [t, w],
                                 [out, ca.jacobian(out, t), ca.jacobian(out, w)]).map(nt)

    # -- pieces -------------------------------------------------------------------------------
    def _samples(self, Q, omega):
        hb = self.hb
        Qm = np.asarray(Q, float).reshape(self.nh, hb.n).T  # (n, 2H+1)
        QS = Qm[self.S]
        return Qm, QS @ self.E.T, omega * QS @ self.E1.T, omega**2 * QS @ self.E2.T, self.tau / omega

    def _nonlinear(self, Q, omega):
        """f (m, nt) and its Jacobians at the samples: dq, dqd, dqdd (m, m, nt), dt, domega (m, nt)."""
        Qm, y, yd, ydd, t = self._samples(Q, omega)
        out = self.f(y, yd, ydd, t.reshape(1, -1), omega)
        m, nt = self.hb.m, self.hb.n_time
        f = np.asarray(out[0])
        blocks = [np.asarray(o).reshape(m, nt, m).transpose(0, 2, 1) for o in out[1:4]]  # (m, m, nt)
        dt, dw = (np.asarray(o).reshape(m, nt) for o in out[4:6])
        return Qm, (y, yd, ydd, t), f, blocks, dt, dw

    def _linear(self, omega):
        hb = self.hb
        I = np.eye(self.nh)
        D = hb.D + omega * hb.D_omega
        return np.kron(I, hb.K) + omega * np.kron(self.nab, D) + omega**2 * np.kron(self.nab @ self.nab, hb.M)

    def _place(self, J, blocks, basis):
        """Add E⁺ diag(block_ab) basis_k … into J (harmonic-major) for every pair (a, b) of nonlinear coordinates."""
        n, nh = self.hb.n, self.nh
        Jv = J.reshape(nh, n, nh, n)
        for a, sa in enumerate(self.S):
            for b, sb in enumerate(self.S):
                acc = 0
                for blk, (scale, B) in zip(blocks, basis):
                    col = blk[a, b]
                    if scale and np.any(col):
                        acc = acc + scale * (self.Ei @ (col[:, None] * B))
                if not np.isscalar(acc):
                    Jv[:, sa, :, sb] += acc
        return J

    # -- the AD functions' counterparts ---------------------------------------------------------
    def residual(self, Q, omega):
        hb = self.hb
        omega = float(omega)
        Q = np.asarray(Q, float).ravel()
        R = self._linear(omega) @ Q
        Rm = R.reshape(self.nh, hb.n).T
        if self.f is not None:
            _, y, yd, ydd, t = self._samples(Q, omega)
            f = np.asarray(self.f(y, yd, ydd, t.reshape(1, -1), omega)[0])
            Rm[self.S] += f @ self.Ei.T
        if self.g is not None:
            Rm -= np.asarray(self.g((self.tau / omega).reshape(1, -1), omega)[0]) @ self.Ei.T
        return Rm.T.ravel()

    def jacobian(self, Q, omega):
        hb = self.hb
        omega = float(omega)
        Q = np.asarray(Q, float).ravel()
        J = self._linear(omega)
        D2 = hb.D + 2 * omega * hb.D_omega
        dw = (np.kron(self.nab, D2) + 2 * omega * np.kron(self.nab @ self.nab, hb.M)) @ Q
        dwm = dw.reshape(self.nh, hb.n).T
        if self.f is not None:
            Qm, (y, yd, ydd, t), f, (Jq, Jqd, Jqdd), dt, dom = self._nonlinear(Q, omega)
            self._place(J, (Jq, Jqd, Jqdd), ((1.0, self.E), (omega, self.E1), (omega**2, self.E2)))
            # total ω-derivative of the samples' force: q̇ ∝ ω, q̈ ∝ ω², t = τ/ω
            total = (np.einsum("abm,bm->am", Jqd, yd / omega) + np.einsum("abm,bm->am", Jqdd, 2 * ydd / omega)
                     - dt * t / omega + dom)
            dwm[self.S] += total @ self.Ei.T
        if self.g is not None:
            t = self.tau / omega
            _, gt, gw = (np.asarray(x) for x in self.g(t.reshape(1, -1), omega))
            dwm -= (-gt * t / omega + gw) @ self.Ei.T
        return J, dwm.T.ravel()

    def hill(self, Q, omega):
        hb = self.hb
        omega = float(omega)
        n, nh = hb.n, self.nh
        L0, _ = self.jacobian(Q, omega)
        I = np.eye(nh)
        J_Qd = np.kron(I, hb.D + omega * hb.D_omega)
        J_Qdd = np.kron(I, hb.M)
        if self.f is not None:
            _, _, _, (_, Jqd, Jqdd), _, _ = self._nonlinear(Q, omega)
            self._place(J_Qd, (Jqd,), ((1.0, self.E),))
            self._place(J_Qdd, (Jqdd,), ((1.0, self.E),))
        Nab = np.kron(self.nab, np.eye(n))
        return L0, J_Qd + 2 * omega * J_Qdd @ Nab, J_Qdd

    def trace_A(self, Q, omega):
        hb = self.hb
        omega = float(omega)
        S = self.S
        traces = np.empty(hb.n_time)
        Jqd = Jqdd = None
        if self.f is not None:
            _, _, _, (_, Jqd, Jqdd), _, _ = self._nonlinear(Q, omega)
        D0 = hb.D + omega * hb.D_omega
        for k in range(hb.n_time):
            Mt, Dt = hb.M.copy(), D0.copy()
            if Jqd is not None:
                Mt[np.ix_(S, S)] += Jqdd[:, :, k]
                Dt[np.ix_(S, S)] += Jqd[:, :, k]
            traces[k] = -np.trace(np.linalg.solve(Mt, Dt))
        return traces.reshape(1, -1)
