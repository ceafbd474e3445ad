"""The compiled step and block functions of a run: one step as a CasADi function (the Newton iterations beyond
the first check taken only while needed, by short-circuiting ``if_else``), a block of steps as one chain of
them, compiled to C, and the calls that give them their speed-dependent data.

Why a block is a chain written out inline and how the step reports its convergence: docs/transient.md.
"""

import casadi as ca
import numpy as np

from rotorgen.runtime.compile import BufferedCall, Upgradable
from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient.banded import band_lu, band_order, bandwidth
from rotorgen.runtime.transient.lifting import lift
from rotorgen.runtime.transient.newton import SX_OPTIONS, NewtonStep
from rotorgen.runtime.transient.pieces import DATA, Pieces
from rotorgen.runtime.transient.schemes import SDIRK_A, SDIRK_C, Scheme

# Inner chain length of a block: a block of N steps is N / BASE calls of a chain of BASE steps,
# so that the generated code stays small while every step shares the block's inputs.
BASE = 25
# A step whose linear part has more operations than this (its sparse products and band substitutions, about
# nnz(M, C, G, K) + n (2b + 1)) is built looped (Pieces): its code then no longer grows with the model.  The
# turbocharger refined to 16 elements (2016) is looped: a first run of 3.0 s instead of 5.1 s, 8.1 µs a step
# instead of 6.4 (benchmarks/RESULTS_transient.md, "First-transient latency"); 8 elements (1056) written out.
LOOP_ABOVE = 1500
CHUNK = 32  # rows of each call of the looped band substitutions


class Stepper:
    """The compiled step and block functions of one system, scheme, step size and kind of speed programme.

    Inputs of every function (all numbers, so that one compiled function serves every speed):

    - ``X``: the state, (q, v, a) for Newmark, HHT and SDIRK and (q_n, q_{n−1}, q_{n−2}) for Houbolt, (3n,);
    - ``A``: the linearisation of the nonlinear forces at the last step (``newton.A_layout``): f there, the
      point (y, ẏ, ÿ), ∂f/∂ẏ, ∂f/∂ÿ and the LU of I + (1 + α) W D of its last Newton iteration;
    - ``t``: the step's start time (a row of times for a block); ``p`` = (Ω₀, Ω̇) the speed programme;
    - ``L``: the speed-dependent data (:meth:`linear_data`): J_lin's band LU, P = J_lin⁻¹ Sᵀ and, at
      constant speed, the seals' speed factors (K0, D0, m_g) (:meth:`System.speed_factors`);
    - ``tol`` = (force tolerance N, floor N/m, first_check): a step is converged when its residual is at most
      tol[0] + tol[1] ‖q_n‖∞, compared from its first_check-th Newton iteration on (:meth:`tolerance`);
    - the data inputs ``D_linear``, ``D_predict``, ``D_iterate``, ``D_finish`` and ``h`` (``data[scheme name]``):
      the model's numbers (:class:`~rotorgen.runtime.transient.pieces.Pieces`; empty under a ramp) and the step (s).

    ``step(X, A, t, p, L, tol, *data) -> (X_next, A_next, diag)``, diag = (final residual N, smallest limit,
    ‖q_n‖∞, Newton iterations taken, iterations after which the residual first met the tolerance or
    0); ``block`` the same over ``block_size`` steps, returning every state (3n × N), every diag
    (5 × N) and the last A; ``linearize(y, yd, ydd, t, p, L) -> A`` starts a run.
    ``newton_iterations`` is the most iterations a step takes; ``first_check`` the number every step
    takes before its residual is first compared with the tolerance; ``newton`` (:class:`NewtonStep`)
    builds the step's expressions and holds the layouts of A (``A_layout``) and L (``L_layout``) and
    the iterations as taken (``newton.iterations``: 1 for a linear rotor at constant speed).
    """

    def __init__(self, system: System, scheme: Scheme, h, p, newton_iterations=4, block_size=500, compile=True,
                 first_check=1, looped=None):
        self.system, self.scheme, self.h, self.p = system, scheme, float(h), np.asarray(p, float)
        # The speed programme p = (Ω₀, Ω̇), J_lin's factors and the model's numbers are inputs of the compiled
        # code, not constants in it: one compiled function serves every speed of a sweep and every model of the
        # same structure.  Under a ramp the factors are those of each block's middle speed (docs/transient.md,
        # "Speed ramps").
        self.ramp = self.p[1] != 0.0
        self.looped = (not self.ramp and linear_operations(system) > LOOP_ABOVE) if looped is None else looped
        self.newton = NewtonStep(system, h, self.ramp, newton_iterations, CHUNK if self.looped else None)
        self.first_check = max(1, min(first_check, self.newton.iterations))
        self._speed_data = {}
        self._calls = []  # (function, BufferedCall) of the functions advance() has called
        self.stages = {}  # scheme name -> its SX functions (for counting operations)
        self.data = {}  # scheme name -> the values of its step's data inputs (pieces.DATA)
        self.block_size = block_size
        step_scheme = scheme if scheme.name != "houbolt" else Scheme("houbolt")
        self.step, expand = self._step(step_scheme)
        # (an SDIRK step is five stages: chains of BASE / 5 steps keep the same code size)
        block = _chain(self.step, expand, block_size, BASE // len(SDIRK_A) if scheme.name == "sdirk" else BASE)
        self.linearize = self.newton.linearization(step_scheme)
        # compiled quickly now, optimised in the background where a run is long enough to gain (integrate.run)
        self._block = Upgradable(block) if compile else block
        if scheme.name == "houbolt":
            # two steps a run: CasADi's virtual machine (bit-identical to the compiled code) rather than a compile
            self.starter = self._step(Scheme("newmark"))[0]
            self.starter_linearize = self.newton.linearization(Scheme("newmark"))

    @property
    def block(self):
        """The block function: its best build there is (compiled: :class:`~rotorgen.runtime.compile.Upgradable`)."""
        return self._block.current() if isinstance(self._block, Upgradable) else self._block

    def optimise(self, wait=False):
        """Start the optimised build of the compiled block in the background (once), and wait for it if ``wait``.

        Parameters
        ----------
        wait : bool, optional
            return only once it is done (and in use).
        """
        if isinstance(self._block, Upgradable):
            self._block.wait() if wait else self._block.upgrade()

    def tolerance(self, tol):
        """The step's input ``tol``: (force tolerance N, floor N/m) and this stepper's ``first_check``.

        Parameters
        ----------
        tol : sequence of 2
            (N, N/m).

        Returns
        -------
        ndarray of shape (3,)
        """
        return np.array([float(tol[0]), float(tol[1]), float(self.first_check)])

    def jacobian_linear(self, scheme, speed):
        """J_lin of ``scheme`` at the speed ``speed``, with this stepper's Ω̇.

        Parameters
        ----------
        scheme : Scheme
            the scheme whose coefficients and α enter J_lin.
        speed : float
            rotor speed Ω (rad/s).

        Returns
        -------
        ndarray of shape (n, n)
        """
        s = self.system
        c_v, c_a = scheme.coefficients(self.h)
        return c_a * s.M + (1 + scheme.alpha) * (s.K + self.p[1] * s.K_Omega_dot + c_v * (s.C + speed * s.G))

    def linear_data(self, scheme, speed):
        """The input L at ``speed``: J_lin's band LU and P = J_lin⁻¹ Sᵀ (cached for a few speeds).

        Parameters
        ----------
        scheme : Scheme
            the scheme.
        speed : float
            rotor speed Ω (rad/s).

        Returns
        -------
        ndarray
            L, flat (``newton.L_layout``); at constant speed with the seals' speed factors.
        """
        key = (scheme.name, scheme.alpha, float(speed), float(self.p[1]))
        if key not in self._speed_data:
            if len(self._speed_data) > 4:
                self._speed_data.clear()
            J = self.jacobian_linear(scheme, speed)
            nw = self.newton
            Lb, Ub = band_lu(J if nw.order is None else J[np.ix_(nw.order, nw.order)], nw.b)
            if nw.chunk is not None:  # looped substitutions: U's rows in reverse, both padded with zero rows
                pad = ((0, nw.rows - nw.n), (0, 0))
                Lb, Ub = np.pad(Lb, pad), np.pad(Ub[::-1], pad)
            P = np.linalg.solve(J, np.eye(nw.n)[:, self.system.S]) if nw.m else np.zeros((nw.n, 0))
            factors = self.system.speed_factors(speed) if nw.n_factors else np.zeros(0)
            damping = np.zeros(0)
            if nw.products:  # looped: C + Ω G at the speed, in the band order, laid out for its product
                damping = nw.products["D"].values(nw.banded(self.system.C + speed * self.system.G))
            self._speed_data[key] = np.concatenate([Lb.ravel(), Ub.ravel(), P.ravel(order="F"), factors, damping])
        return self._speed_data[key]

    def _step(self, scheme):
        """(step, expand): the MX step function of ``scheme`` and the step as MX expressions of MX inputs; its data
        inputs' values in ``self.data[scheme.name]``."""
        nw = self.newton
        n = nw.n
        if self.ramp:
            stage, data = self._ramp_step(scheme)
        else:
            pieces = Pieces(nw, scheme, self.looped)
            stage, data = pieces.expand(), pieces.data
            self.stages[scheme.name] = dict(linear=pieces.linear, predict=pieces.predict, newton=pieces.iterate,
                                            finish=pieces.finish)
        self.data[scheme.name] = data
        expand = self._sdirk_step(stage) if scheme.name == "sdirk" else stage
        names = ["X", "A", "t", "p", "L", "tol", *DATA]
        sizes = [3 * n, nw.A_layout.size, 1, 2, nw.L_layout.size, 3, *(len(d) for d in data)]
        Mx = [ca.MX.sym(nm, size) for nm, size in zip(names, sizes)]
        step = ca.Function(f"step_{scheme.name}", Mx, [ca.densify(x) for x in expand(*Mx)], names,
                           ["X_next", "A_next", "diag"])
        return step, expand

    def _ramp_step(self, scheme):
        """(expand, data): the step under a speed ramp as MX expressions of MX inputs, and its data inputs' values:
        start (the linear solve, the predictor and the first iteration, with the state it gives), then, only while
        needed, further iterations, each followed by the state they give; every iteration re-solves in all n
        coordinates (module newton).  Both SX functions lifted (the model's numbers in ``D_linear`` and
        ``D_iterate``): a ramp of another model of the same structure is the same code."""
        nw = self.newton
        n = nw.n
        X, A, t, p = ca.SX.sym("X", 3 * n), ca.SX.sym("A", nw.A_layout.size), ca.SX.sym("t"), ca.SX.sym("p", 2)
        L, tol = ca.SX.sym("L", nw.L_layout.size), ca.SX.sym("tol", 3)
        args, names = [X, A, t, p, L, tol], ["X", "A", "t", "p", "L", "tol"]
        outs = ["X_next", "A_next", "diag"]
        pack = lambda I: ca.densify(nw.I_layout.pack(**I))  # noqa: E731
        ctx = nw.context(scheme, X, A, t, p, L)
        I0 = nw.start(scheme, *args)
        start, d_start = lift(ca.Function(f"start_{scheme.name}", args, [pack(I0), *nw.finish(ctx, X, I0)], names,
                                          ["I", *outs], SX_OPTIONS), DATA[0])
        I_sym = ca.SX.sym("I", nw.I_layout.size)
        I1 = nw.iterate(ctx, nw.I_layout.unpack(I_sym), tol)
        iterate, d_iterate = lift(ca.Function(f"newton_{scheme.name}", [I_sym, *args], [pack(I1), *nw.finish(ctx, X, I1)],
                                              ["I", *names], ["I_next", *outs], SX_OPTIONS), DATA[2])
        self.stages[scheme.name] = dict(start=start, newton=iterate)
        flag = nw.I_layout.offsets["more"]
        names = [*names, DATA[2]]
        Ix = [ca.MX.sym("I", nw.I_layout.size), *(ca.MX.sym(nm, a.sparsity()) for nm, a in zip(names, args)),
              ca.MX.sym(DATA[2], len(d_iterate))]
        Ox = [ca.MX.sym(nm, sx.sparsity()) for nm, sx in zip(outs, nw.finish(ctx, X, I0))]
        tentative = ["X_tentative", "A_tentative", "diag_tentative"]
        keep = ca.Function("converged", [Ix[0], *Ox, *Ix[1:]], Ox, ["I", *tentative, *names], outs)
        more = None
        for _ in range(nw.iterations - 1):
            I_next, *state = iterate(*Ix)
            if more is not None:
                state = more(I_next[flag], I_next, *state, *Ix[1:])
            body = ca.Function("newton_again", [Ix[0], *Ox, *Ix[1:]], state, ["I", *tentative, *names], outs)
            more = ca.Function.if_else(f"newton_more_{scheme.name}", body, keep)

        def expand(X, A, t, p, L, tol, *data):
            """The step as MX expressions of MX inputs: (X_next, A_next, diag)."""
            I, *state = start(X, A, t, p, L, tol, data[0])
            return more(I[flag], I, *state, X, A, t, p, L, tol, data[2]) if more is not None else state

        empty = np.zeros(0)
        return expand, [d_start, empty, d_iterate, empty, np.array([self.h])]

    def _sdirk_step(self, stage):
        """The SDIRK step (MX) from its ``stage`` (the expand function of one stage, X = (q̂, v̂, A_g)):
        the stages in turn, each from the explicit part of the ones before and with the last one's
        acceleration as its guess, the linearisation A carried from stage to stage.  The step's end
        is the last stage (stiffly accurate).  Its diag: the largest residual, the smallest limit,
        the largest ‖q̂_i‖∞ (each stage's tolerance floor is taken at its own q̂_i), the iterations of
        all stages and the most any stage needed."""
        n = self.newton.n

        def expand(X, A, t, p, L, tol, *data):
            h = data[-1]  # the step, an input (pieces.DATA): another h is the same code
            q, v, a = X[:n], X[n : 2 * n], X[2 * n :]
            V, Acc, diags = [], [], []
            for i, row in enumerate(SDIRK_A):
                q_hat = q + h * sum((row[j] * V[j] for j in range(i)), ca.MX.zeros(n))
                v_hat = v + h * sum((row[j] * Acc[j] for j in range(i)), ca.MX.zeros(n))
                X_i, A, diag = stage(ca.vertcat(q_hat, v_hat, Acc[-1] if i else a), A, t + SDIRK_C[i] * h, p, L, tol, *data)
                V.append(X_i[n : 2 * n])
                Acc.append(X_i[2 * n :])
                diags.append(diag)
            d = ca.horzcat(*diags)
            diag = ca.vertcat(ca.mmax(d[0, :]), ca.mmin(d[1, :]), ca.mmax(d[2, :]), ca.sum2(d[3, :]), ca.mmax(d[4, :]))
            return X_i, A, diag

        return expand

    # -- calling ------------------------------------------------------------------------------
    def speed_of(self, t_row):
        """The speed at which a call over the times t_row takes J_lin: its middle.

        Parameters
        ----------
        t_row : ndarray
            the call's step start times (s).

        Returns
        -------
        float
            Ω (rad/s).
        """
        return self.p[0] + self.p[1] * (float(np.mean(t_row)) + self.h / 2)

    def initial_linearization(self, scheme, q, v, a, t, t_row):
        """A at the state (q, v, a) at time t, for a call over t_row.

        Parameters
        ----------
        scheme : Scheme
            the scheme of the call.
        q, v, a : ndarray of shape (n,)
            the state (m, rad; /s; /s²).
        t : float
            its time (s).
        t_row : ndarray
            the call's step start times (s).

        Returns
        -------
        ndarray
            A, flat (``newton.A_layout``).
        """
        S = self.system.S
        fn = self.starter_linearize if scheme.name == "newmark" and self.scheme.name == "houbolt" else self.linearize
        L = self.linear_data(scheme, self.speed_of(t_row))
        return self.system.evaluate(fn, q[S], v[S], a[S], t, self.p, L)[0].ravel()

    def advance(self, function, X, A, t_row, tol, scheme=None, out=None):
        """One call of ``function`` (a block or the starter) from state X and linearisation A at the times t_row.

        Parameters
        ----------
        function : casadi.Function
            the block or the starter.
        X : ndarray of shape (3n,)
            the state.
        A : ndarray
            the linearisation.
        t_row : ndarray
            the steps' start times (s), a row.
        tol : tuple
            (force tolerance N, floor N/m).
        scheme : Scheme, optional
            the scheme of ``function``; default this stepper's.
        out : ndarray of shape (N, 3n), optional
            a C-contiguous array that receives the states (returned as its transpose).

        Returns
        -------
        tuple
            (every state (3n, N), every diag (5, N), the last A).
        """
        scheme = scheme or self.scheme
        L = self.linear_data(scheme, self.speed_of(t_row))
        call = next((c for f, c in self._calls if f is function), None)
        if call is None:
            call = BufferedCall(function)
            self._calls.append((function, call))
        Xs, A_next, diag = call(X, A, t_row, self.p, L, self.tolerance(tol), *self.data[scheme.name], out=out)
        return Xs, diag, A_next.ravel()


def _chain(step, expand, size, base=BASE):
    """The block: ``size`` steps in a row, as calls of a chain of ``base`` steps (and single steps
    for the remainder).  The chain writes the steps out inline (``expand``: the step as MX
    expressions), so that the inputs shared by all steps (p, L, tol) are passed by reference, not
    copied per step as by ``mapaccum`` or a call of the step function; the code stays small (the step's pieces are
    functions, called, not copied)."""
    if size <= base:
        return _link([(expand, 1)] * size, step, "block")
    inner = _link([(expand, 1)] * base, step, f"chain{base}")
    full, rest = divmod(size, base)
    return _link([(inner, base)] * full + [(expand, 1)] * rest, step, "block")


def _link(pieces, step, name):
    """The MX function calling each (function, width) of ``pieces`` in turn, each from the last's
    final state and A, over consecutive slices of the time row."""
    X0, A0 = ca.MX.sym("X", step.sparsity_in(0)), ca.MX.sym("A", step.sparsity_in(1))
    width = sum(w for _, w in pieces)
    t = ca.MX.sym("t", 1, width)
    shared = [ca.MX.sym(step.name_in(i), step.sparsity_in(i)) for i in range(3, step.n_in())]
    X, A, states, diags, k = X0, A0, [], [], 0
    for function, w in pieces:
        Xs, A, diag = function(X, A, t[:, k : k + w], *shared)
        X, k = Xs[:, -1], k + w
        states.append(Xs)
        diags.append(diag)
    outputs = [ca.densify(ca.horzcat(*states)), ca.densify(A), ca.densify(ca.horzcat(*diags))]
    return ca.Function(name, [X0, A0, t, *shared], outputs, ["X", "A", "t", *step.name_in()[3:]], ["X_steps", "A_next", "diag"])


def linear_operations(system):
    """About the operations of a step's linear part written out: the nonzeros of M, C, G and K and the band
    substitutions' n (2b + 1) (:data:`LOOP_ABOVE`).

    Parameters
    ----------
    system : System

    Returns
    -------
    int
    """
    b = bandwidth(system, band_order(system))
    return sum(int(np.count_nonzero(getattr(system, x))) for x in ("M", "C", "G", "K")) + system.n * (2 * b + 1)
