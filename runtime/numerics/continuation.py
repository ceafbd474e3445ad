"""Pseudo-arclength continuation of G(u, λ) = 0, with fold, branch-point, period-doubling, Neimark–Sacker and Hopf
detection.

Keller's predictor along the tangent, a Newton or Broyden corrector on the bordered system, step control, and test
functions localised by the Illinois secant on the arclength (:mod:`rotorgen.runtime.numerics.special_points`; the
method, its references and its choices: docs/continuation.md).  Every continuation of the project reduces to a
:class:`ZeroProblem` and its :meth:`ZeroProblem.continue_branch`, and returns a :class:`Branch`.
"""

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Optional

import casadi as ca
import numpy as np
import scipy.linalg

from rotorgen.runtime.errors import ContinuationError, EvaluationFailure
from rotorgen.runtime.interrupts import raise_pending, reason
# SpecialPoint: the records of Branch.special, imported from here by the continuations' users
from rotorgen.runtime.numerics.special_points import DETECT, SpecialPoint, branch_point, detect  # noqa: F401


@dataclass
class ZeroProblem:
    """The zero problem G(u, λ) = 0 that :meth:`continue_branch` follows.

    Attributes
    ----------
    evaluate : ``evaluate(u, lam) -> (G, G_u, G_lam)``, shapes (n,), (n, n), (n,)
    n : number of unknowns u
    kind : "algebraic", "equilibrium" (G is the vector field, stability from the eigenvalues of G_u) or
        "periodic" (stability from the monodromy matrix)
    monodromy : for "periodic": ``monodromy(u, lam, G_u) -> Phi`` (n_z, n_z)
    parameter : name of λ, for messages and results
    nonsmooth : what the model does with non-smooth terms ("smooth", "exact", "smoothed, width ...", "guarded"),
        filled by the caller and copied into every Branch
    residual : optional ``residual(u, lam) -> G`` (n,), the residual alone; given where it is much cheaper than
        ``evaluate``, it lets the corrector run Broyden iterations (docs/continuation.md)

    ``evaluate`` and ``residual`` raise :class:`EvaluationFailure` where G cannot be evaluated (an inner solver
    failed); the continuation then halves the step as after any failed corrector.
    """

    evaluate: Callable
    n: int
    kind: str = "algebraic"
    monodromy: Optional[Callable] = None
    parameter: str = "lambda"
    nonsmooth: str = "smooth"
    residual: Optional[Callable] = None

    def __post_init__(self):
        if self.kind not in ("algebraic", "equilibrium", "periodic"):
            raise ContinuationError(f"ZeroProblem.kind = {self.kind!r}; allowed: 'algebraic', 'equilibrium', 'periodic'")
        if self.kind == "periodic" and self.monodromy is None:
            raise ContinuationError("ZeroProblem.kind = 'periodic' needs a monodromy(u, lam, G_u) callable")

    @classmethod
    def from_casadi(cls, G, p, index, **kw):
        """A zero problem from a named casadi.Function ``G(u, p) -> r`` with λ = p[index]; Jacobians by CasADi's AD.

        Parameters
        ----------
        G : casadi.Function
        p, index : array_like, int
            ``p`` holds the values of the other parameters; λ is p[index].
        **kw
            the other fields of the ZeroProblem (kind, parameter, nonsmooth, ...).

        Returns
        -------
        ZeroProblem

        Raises
        ------
        ContinuationError
            where ``G`` has not two inputs and one output, or ``index`` is outside ``p``.
        """
        if G.n_in() != 2 or G.n_out() != 1:
            raise ContinuationError(f"G must be a casadi.Function G(u, p) -> r; got {G.n_in()} inputs, {G.n_out()} outputs")
        p = np.array(p, dtype=float).ravel()
        if not 0 <= index < p.size:
            raise ContinuationError(f"parameter index {index} is outside p of size {p.size}")
        u, pm = G.mx_in(0), G.mx_in(1)
        r = G(u, pm)
        J = ca.Function(f"{G.name()}_jac", [u, pm], [r, ca.jacobian(r, u), ca.jacobian(r, pm)], ["u", "p"], ["G", "G_u", "G_p"])

        def evaluate(uu, lam):
            pp = p.copy()
            pp[index] = lam
            r_, ru, rp = J(uu, pp)
            return np.array(r_).ravel(), np.array(ru), np.array(rp)[:, index]

        return cls(evaluate=evaluate, n=G.size1_in(0), **kw)

    def continue_branch(self, u0, lam0: float, *, lam_range=(-np.inf, np.inf), h0: float = 0.01, h_min: float = 1e-8,
                        h_max: float = 0.1, direction: int = 1, tangent=None, max_points: int = 500, tol: float = 1e-10,
                        max_iter: int = 8, easy_iterations: int = 3, grow: float = 1.5, max_turn_deg: float = 30.0,
                        detect=DETECT, locate_tol: float = 1e-13, unit_tol: float = 1e-6,
                        progress: Callable = None, on_point: Callable = None) -> "Branch":
        """Follow the branch through (u0, lam0) by pseudo-arclength continuation.

        Parameters
        ----------
        u0, lam0 : the start, (n,) and λ; ``u0`` is corrected at fixed λ = lam0 first (ContinuationError if that
            fails), unless ``tangent`` is given
        lam_range : (lo, hi); the continuation stops when λ leaves it
        h0, h_min, h_max : first, smallest and largest step (arclength in (u, λ)); below ``h_min`` it gives up
        direction : sign of the first tangent's λ component (without ``tangent``)
        tangent : (n + 1,) first direction; (u0, lam0) is then taken as a point on the branch (a branch point, for
            switching)
        max_points : stop after this many points
        tol, max_iter, easy_iterations : the corrector's tolerance, iterations, and the iterations (twice as many
            for Broyden's) below which the step grows by ``grow``
        max_turn_deg : largest angle between consecutive tangents; a larger one halves the step
        detect : the test functions to watch, from :data:`DETECT`
        locate_tol, unit_tol : the localisation's arclength tolerance (relative), and the tolerance that tells a
            genuine NS or Hopf point from a neutral saddle
        progress : ``progress(i, lam, h)``, called after each accepted point
        on_point : ``on_point(branch)``, called after each accepted point (before ``progress``) with the Branch so
            far, status "running": a caller keeps a long branch's work with it (writes it to a file) as it grows

        Returns
        -------
        Branch : its status "completed", "gave up" (the message says where and why) or "interrupted": a
        KeyboardInterrupt (Ctrl-C, or SIGTERM as :class:`rotorgen.runtime.interrupts.Terminated`; in ``progress`` or
        in the computation) returns the points accepted so far and the special points between them
        """
        c = _Continuer(self, tol, max_iter, easy_iterations, h_min, max_turn_deg, unit_tol)
        first = c.first_point(u0, lam0, tangent, direction)
        return c.run(first, lam_range, min(max(h0, h_min), h_max), h_max, grow, max_points, detect, locate_tol,
                     progress, on_point)


@dataclass
class Branch:
    """A continued branch, the one result of every continuation.

    Attributes
    ----------
    u : (N, n) the points' unknowns;  lam : (N,) the parameter λ (named ``parameter``)
    tangent : (N, n + 1) unit tangents (u, λ);  step : (N,) the step that reached each point (0 for the first)
    spectrum : (N, m) complex Floquet multipliers ("periodic") or eigenvalues ("equilibrium"), sorted by
        decreasing modulus / real part; empty for "algebraic"
    stable : (N,) bool (all |μ| < 1, or all Re λ < 0), all False for "algebraic"
    special : list of SpecialPoint in the order met
    status : "completed" (left the λ range or reached max_points), "interrupted" (Ctrl-C or SIGTERM: the points
        finished before it) or "gave up" ("running": the branch so far that ``on_point`` is handed)
    message : why it stopped (for an interruption: by what, after how many points, at which λ)
    rejected : number of rejected steps (corrector failures recovered by halving)
    kind, parameter, nonsmooth : copied from the ZeroProblem ("algebraic" where stability was not asked for)
    interrupted_by : what interrupted it, "Ctrl-C" or "SIGTERM" ("" when it was not)
    checks : the verdicts of a second method on its special points, where one was asked for (the shooting's on
        each harmonic-balance fold of the rotor: rotorgen.runtime.nonlinear.rotor_hb.FoldCheck, in the order of
        ``points_of("fold")``); empty otherwise
    """

    u: np.ndarray
    lam: np.ndarray
    tangent: np.ndarray
    step: np.ndarray
    spectrum: np.ndarray
    stable: np.ndarray
    special: list
    status: str
    message: str
    rejected: int
    kind: str
    parameter: str
    nonsmooth: str = "smooth"
    interrupted_by: str = ""
    checks: list = field(default_factory=list)

    def points_of(self, kind):
        """The special points of one kind ("fold", "PD", ...)."""
        return [s for s in self.special if s.kind == kind]

    @property
    def interrupted(self):
        """Whether Ctrl-C or SIGTERM stopped the continuation (the branch holds the points finished before)."""
        return self.status == "interrupted"


class _Continuer:
    def __init__(self, problem, tol, max_iter, easy_iterations, h_min, max_turn_deg, unit_tol):
        self.pb, self.tol, self.max_iter, self.h_min = problem, tol, max_iter, h_min
        self.easy_iterations = easy_iterations
        self.cos_turn, self.max_turn_deg = math.cos(math.radians(max_turn_deg)), max_turn_deg
        self.unit_tol = unit_tol
        self.n = problem.n

    def jac(self, x):
        G, Gu, Gl = self.pb.evaluate(x[:-1], x[-1])
        return np.asarray(G, float).ravel(), np.column_stack([Gu, Gl])

    def converged(self, x, size):
        return size <= self.tol * (1 + np.max(np.abs(x)))

    def accept(self, x):
        """(G, J) at a converged x, or None when its residual is not small (a converged step that is no solution)."""
        G, J = self.jac(x)
        if np.all(np.isfinite(G)) and np.max(np.abs(G), initial=0.0) <= 1e3 * self.tol * (1 + np.max(np.abs(x))):
            return G, J
        return None

    def correct(self, x_pred, t, J0=None):
        """The point on the branch nearest x_pred along t: Broyden iterations from J0 (n, n+1) where the problem has a
        residual, else (or when Broyden stalls) Newton.  Returns (x, J, easy) or raises _Fail(reason); ``easy``
        says the corrector converged fast enough to grow the step."""
        if J0 is not None and self.pb.residual is not None:
            try:
                x, J, it = self.broyden(x_pred, t, J0)
                return x, J, it <= 2 * self.easy_iterations
            except _Fail:
                pass
        x, J, it = self.newton(x_pred, t)
        return x, J, it <= self.easy_iterations

    def broyden(self, x_pred, t, J0):
        """Broyden's method on F(x) = [G(x); tᵀ(x − x̃)] = 0 from x̃, preconditioned by B₀ = [J0; tᵀ] factorised once:
        Broyden's good update of B₀, applied through the stored steps (Kelley, *Iterative Methods for Linear and
        Nonlinear Equations*, 1995, §7.3, algorithm brsol), with residual evaluations only.  Returns (x, J,
        iterations)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)  # a singular matrix is refused just below
            lu = scipy.linalg.lu_factor(np.vstack([J0, t]), check_finite=False)
        if not np.all(np.isfinite(lu[0])) or np.min(np.abs(np.diag(lu[0]))) == 0.0:
            raise _Fail("singular bordered Jacobian for Broyden's method")

        def minus_b0_inv_F(x):
            G = np.asarray(self.pb.residual(x[:-1], x[-1]), float).ravel()
            if not np.all(np.isfinite(G)):
                raise _Fail(f"non-finite residual at λ = {x[-1]:.12g}")
            return scipy.linalg.lu_solve(lu, -np.concatenate([G, [t @ (x - x_pred)]]), check_finite=False)

        x, last = x_pred.copy(), np.inf
        steps = [minus_b0_inv_F(x)]
        for it in range(1, 2 * self.max_iter + 1):
            x = x + steps[-1]
            size = np.max(np.abs(steps[-1]))
            if self.converged(x, size):
                done = self.accept(x)
                if done is None:
                    raise _Fail(f"Broyden converged to a residual above tolerance at λ = {x[-1]:.12g}")
                return x, done[1], it
            if size > 0.5 * last:
                raise _Fail(f"Broyden contracting too slowly (|dx| {last:.2e} -> {size:.2e}) at λ = {x[-1]:.12g}")
            last = size
            z = minus_b0_inv_F(x)
            for s_j, s_next in zip(steps[:-1], steps[1:]):
                z = z + s_next * (s_j @ z) / (s_j @ s_j)
            s_n = steps[-1]
            denominator = 1.0 - (s_n @ z) / (s_n @ s_n)
            if abs(denominator) < 1e-12:
                raise _Fail(f"Broyden update breaks down at λ = {x[-1]:.12g}")
            steps.append(z / denominator)
        raise _Fail(f"no Broyden convergence in {2 * self.max_iter} iterations at λ = {x[-1]:.12g}")

    def newton(self, x_pred, t):
        """Newton on [G(x); tᵀ(x − x̃)] = 0. Returns (x, J, iterations) or raises _Fail(reason)."""
        x = x_pred.copy()
        last = np.inf
        for it in range(1, self.max_iter + 1):
            G, J = self.jac(x)
            if not (np.all(np.isfinite(G)) and np.all(np.isfinite(J))):
                raise _Fail(f"non-finite residual or Jacobian at λ = {x[-1]:.12g}")
            A = np.vstack([J, t])
            try:
                dx = np.linalg.solve(A, -np.concatenate([G, [t @ (x - x_pred)]]))
            except np.linalg.LinAlgError:
                raise _Fail(f"singular bordered Jacobian at λ = {x[-1]:.12g}") from None
            x = x + dx
            size = np.max(np.abs(dx))
            if self.converged(x, size):
                # The last iterate's residual already small: the step's end has a smaller one still (Newton), and
                # its J is that of a point within tol, as AUTO-07p keeps its last factorisation; else evaluate
                # at x (a converged step that is no solution is refused there).
                if np.max(np.abs(G), initial=0.0) <= 1e3 * self.tol * (1 + np.max(np.abs(x))):
                    return x, J, it
                done = self.accept(x)
                if done is not None:
                    return x, done[1], it
            if it > 2 and size > last:
                raise _Fail(f"Newton diverging (|dx| {last:.2e} -> {size:.2e}) at λ = {x[-1]:.12g}")
            last = size
        raise _Fail(f"no convergence in {self.max_iter} Newton iterations (last |dx| = {last:.2e}) at λ = {x[-1]:.12g}")

    def tangent(self, J, t_prev):
        t = np.linalg.solve(np.vstack([J, t_prev]), np.eye(J.shape[1])[-1])
        return t / np.linalg.norm(t)

    def point(self, x, J, t):
        """The BranchPoint at a corrected x: stability and test functions (special_points.branch_point)."""
        return branch_point(self.pb, x, J, t)

    def at(self, a, s):
        """The corrected point at arclength s from point ``a`` along its tangent (a localisation's iterate); a
        corrector failure as EvaluationFailure."""
        try:
            x, J, _ = self.correct(a.x + s * a.t, a.t, a.J)
        except _Fail as f:
            raise EvaluationFailure(str(f)) from None
        return self.point(x, J, self.tangent(J, a.t))

    # -- the run: start, steps, detection, the Branch ------------------------------------------------------------
    def first_point(self, u0, lam0, tangent, direction):
        """The first BranchPoint: (u0, lam0) corrected at fixed λ with the tangent of sign(t_λ) = ``direction``, or taken
        as it is with the given ``tangent``."""
        pb = self.pb
        x = np.concatenate([np.asarray(u0, float).ravel(), [float(lam0)]])
        if x.size != pb.n + 1:
            raise ContinuationError(f"u0 has {x.size - 1} entries; the problem has n = {pb.n}")
        if tangent is None:
            e = np.zeros_like(x)
            e[-1] = 1.0
            try:
                x, J, _ = self.correct(x, e)
            except (_Fail, EvaluationFailure) as f:
                raise ContinuationError(f"start point at {pb.parameter} = {lam0:.12g} did not converge: {f}") from None
            t = np.linalg.svd(J)[2][-1]
            if t[-1] * direction < 0 or (t[-1] == 0 and direction < 0):
                t = -t
        else:
            t = np.asarray(tangent, float).ravel()
            t = t / np.linalg.norm(t)
            J = self.jac(x)[1]
        return self.point(x, J, t)

    def step(self, a, h):
        """(x, J, t, easy) of the point a step h from ``a``, or _Fail where the tangent turns too far."""
        xn, Jn, easy = self.correct(a.x + h * a.t, a.t, a.J)
        tn = self.tangent(Jn, a.t)
        if tn @ a.t < self.cos_turn:
            raise _Fail(f"tangent turned by {math.degrees(math.acos(np.clip(tn @ a.t, -1, 1))):.1f}° > "
                        f"{self.max_turn_deg}° at λ = {xn[-1]:.12g}")
        return xn, Jn, tn, easy

    def run(self, first, lam_range, h, h_max, grow, max_points, kinds, locate_tol, progress, on_point):
        """The continuation loop from the BranchPoint ``first`` (ZeroProblem.continue_branch)."""
        pts, steps, special, rejected = [first], [0.0], [], 0
        lo, hi = lam_range
        name = self.pb.parameter
        status, message, interrupted_by = "completed", f"reached max_points = {max_points}", ""
        try:
            while len(pts) < max_points:
                a = pts[-1]
                try:
                    xn, Jn, tn, easy = self.step(a, h)
                except (_Fail, EvaluationFailure, np.linalg.LinAlgError) as f:
                    raise_pending()  # an interruption an inner solver took for its own failure
                    rejected += 1
                    h *= 0.5
                    if h < self.h_min:
                        status = "gave up"
                        message = (f"gave up at {name} = {a.x[-1]:.12g} (point {len(pts) - 1}, |u| = "
                                   f"{np.linalg.norm(a.x[:-1]):.6g}): step halved to {h:.3g} < h_min = "
                                   f"{self.h_min:.3g}; last corrector failure: {f}")
                        break
                    continue
                b = self.point(xn, Jn, tn)
                special += detect(kinds, a, b, h, locate_tol, len(pts) - 1, lambda s, a=a: self.at(a, s), self.unit_tol)
                steps.append(h)  # before the point: an interruption between the two leaves a step to cut, not one missing
                pts.append(b)
                if on_point is not None:
                    on_point(self.branch(pts, steps, special, "running", f"{len(pts)} points so far", rejected, ""))
                if progress is not None:
                    progress(len(pts) - 1, float(xn[-1]), h)
                if not lo <= xn[-1] <= hi:
                    message = f"left {name} range [{lo:.6g}, {hi:.6g}] at {xn[-1]:.12g}"
                    break
                if easy:
                    h = min(h * grow, h_max)
        except KeyboardInterrupt as exc:
            status, interrupted_by = "interrupted", reason(exc)
            message = f"interrupted ({interrupted_by}) after {len(pts)} points at {name} = {pts[-1].x[-1]:.12g}"
            # An interruption between a point's bookkeeping steps: keep only what belongs to the accepted points.
            steps, special = steps[: len(pts)], [s for s in special if s.after + 1 < len(pts)]
        return self.branch(pts, steps, special, status, message, rejected, interrupted_by)

    def branch(self, pts, steps, special, status, message, rejected, interrupted_by):
        """The Branch of the accepted points."""
        pb = self.pb
        m = 0 if pts[0].spectrum is None else pts[0].spectrum.size
        return Branch(
            u=np.array([p.x[:-1] for p in pts]), lam=np.array([p.x[-1] for p in pts]),
            tangent=np.array([p.t for p in pts]), step=np.array(steps),
            spectrum=np.array([p.spectrum for p in pts]) if m else np.zeros((len(pts), 0), complex),
            stable=np.array([p.stable for p in pts]), special=special, status=status, message=message,
            rejected=rejected, kind=pb.kind, parameter=pb.parameter, nonsmooth=pb.nonsmooth,
            interrupted_by=interrupted_by,
        )


class _Fail(Exception):
    pass
