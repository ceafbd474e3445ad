"""Transient of the paper's turbocharger, 1 s: rotorgen's compiled Newmark and SDIRK4 against scipy's Radau and a NumPy loop.

Cases: examples/turbocharger.toml (4 elements, both ball bearings, the seal, the unbalance) at
1000 and 15,000 rpm, and the same rotor refined to 16 elements (4 per 0.15 m bay, every node
index ×4) at 1000 rpm.  Each runs 1 s from the static equilibrium under gravity at that speed.

Programs compared (all in this process, all timed around the integration only):

``rotorgen``   ``integrate.run(System(rotor), Scheme("newmark"), h, 1.0, speed, q0)`` with its
               defaults (condensed Newton from the linearised predictor; one or two iterations
               before the first check, chosen per block; further ones while the residual is above
               the tolerance, rtol = 1e-8 of the force scale; at most 4), timed REPEATS times a
               round with the compile cache warm (the first, untimed run compiles; its time is
               reported).  At 1000 rpm also with rtol = LOOSE_RTOL.
``SDIRK``      the same with ``Scheme("sdirk")`` (Hairer & Wanner's 5-stage SDIRK of order 4,
               each stage the same condensed Newton), at its own step (below), with run's
               defaults (at most 6 iterations a stage) except the Newton tolerance: SDIRK_RTOL
               = 1e-5 of the force scale (run's default 1e-8 is for second-order steps; at
               SDIRK's steps, whose error is ~1e-3 of the swing, the stages' iterations beyond
               1e-5 move the trajectory by ~1e-6 of the swing over the window (printed) and
               cost 10–25 %, as Radau's own Newton stops at a tolerance tied to its rtol).
``Radau``      ``scipy.integrate.solve_ivp(method="Radau")`` on z = (q, q̇) with a plain NumPy
               right-hand side and a hand-derived NumPy Jacobian (:class:`NumpyModel`, checked
               against CasADi's residual and against finite differences at start-up).
``NumPy loop`` the same Newmark (average acceleration) step, the same predictor (the step
               with the forces linearised at the last step) and the same Newton iterations
               (exact Jacobian, dense ``np.linalg.solve`` in all n coordinates) with the same
               rule for how many (the same tolerance, the first check chosen per block by
               ``integrate.next_first_check``), one Python iteration per step: the identical
               trajectory to round-off (checked: the difference, and the iteration counts).

Accuracy of the disc-node vibration (pump node and turbine node, v and w): the largest absolute
error against a reference, relative to the reference's peak-to-peak, over the first WINDOW
(50 ms at 1000 rpm, 10 ms at 15,000 rpm).  Not
over the last 0.5 s of the second: this rotor (undamped shaft, Hertz contacts with clearance,
the seal the only damping) has sensitive dependence on the initial state; a perturbation grows
about tenfold every 30 ms at 1000 rpm (faster at 15,000 rpm), so that two trajectories of any two accurate methods
(and of the same method in two floating-point orders) part to about 1 % of the peak-to-peak by
0.2 s and stay that far apart.  The script prints that late difference as well, to show it.  The
reference is rotorgen's Newmark at h = 1e-6 over the window, cross-checked against Radau at rtol
1e-10 over its first CHECK_WINDOW; Radau's atol is rtol times each component's largest value in
the reference.  Equal accuracy: rotorgen's Newmark takes the largest step of H_CANDIDATES with window
error <= TARGET_ERROR, SDIRK the largest of SDIRK_H_CANDIDATES, Radau the loosest rtol of
RTOL_CANDIDATES whose error is at most that scheme's (one Radau setting for each; timed once if
the two are the same).  The NumPy loop is compared with Newmark only (the identical trajectory).

Floating-point floor of one step: the operations of the compiled step, counted from CasADi's
instruction list of its functions (the start with its first one or two Newton iterations and the
new state, plus one further iteration per extra iteration the steps took on average): the arithmetic
(+ − × ÷), the rest (comparisons, fmax, |·|) and the transcendental calls (pow, sqrt, sin, cos),
divided by an assumed FLOP_RATE of one core (each call counted as one operation: a floor).

Timing: ROUNDS rounds, each of REPEATS rotorgen Newmark runs, REPEATS SDIRK runs, one run of each
Radau setting and one NumPy loop, so that all see the same load on a shared machine; the medians
are compared, wall clock and the process's CPU time (time.process_time) beside it.

How to run (about 16 minutes on a loaded 2-core machine; prints two tables, writes nothing;
it compiles into a fresh temporary ROTORGEN_CACHE so that compile times are real):

    /tmp/venv/bin/python benchmarks/transient_speed.py

The numbers in benchmarks/RESULTS_transient.md come from one run of it.
"""

import dataclasses
import os
import tempfile
import time

# One BLAS thread, set before NumPy loads: rotorgen's compiled step is single-threaded, and on a
# shared 2-core machine threaded BLAS made Radau on 16 elements 5× slower (oversubscription).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import scipy.integrate  # noqa: E402

from rotorgen.runtime.transient import integrate
from rotorgen.runtime.transient.schemes import SDIRK_A  # noqa: E402
from rotorgen.runtime.transient.stepper import Stepper  # noqa: E402
from rotorgen.runtime.forces import seal as seal_model
from rotorgen.runtime.forces.ball_bearing import cage_ratio  # noqa: E402
from rotorgen.runtime.cli.common import bundled_example  # noqa: E402
from rotorgen.runtime.forces.ball_bearing import BallBearing  # noqa: E402
from rotorgen.runtime.model.rotor import DOFS_PER_NODE  # noqa: E402
from rotorgen.runtime.model.toml_io import load  # noqa: E402
from rotorgen.runtime.system.system import System  # noqa: E402

RPM = np.pi / 30  # rad/s per rpm
T_END = 1.0  # s simulated
TARGET_ERROR = 1e-3  # disc-node error relative to peak-to-peak
# Per speed (rpm): the accuracy window (s), the part of the run where the trajectory is predictable
# (module docstring), and rotorgen's candidate steps h (s), largest first.
WINDOW = {1000: 0.05, 15000: 0.01}
H_CANDIDATES = {1000: (2e-4, 1e-4, 5e-5, 2.5e-5), 15000: (2.5e-5, 1.25e-5, 6.25e-6)}
SDIRK_H_CANDIDATES = {1000: (2e-3, 1.25e-3, 1e-3, 8e-4, 5e-4), 15000: (1e-4, 8e-5, 6.25e-5, 5e-5, 4e-5)}
RTOL_CANDIDATES = (1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6)  # Radau, loosest first; atol = rtol × scale
REFERENCE_RTOL = 1e-10
REFERENCE_H = 1e-6  # s: the reference, rotorgen's Newmark over the window
CHECK_WINDOW = 0.005  # s: where the reference is checked against Radau at REFERENCE_RTOL
FLOP_RATE = (1e9, 4e9)  # flop/s of one core, scalar to vectorised (assumed range)
LOOSE_RTOL, LOOSE_RPM = 1e-6, (1000,)  # rotorgen also timed with this Newton tolerance at these speeds
SDIRK_RTOL = 1e-5  # SDIRK's Newton tolerance (of the force scale); its trajectory against run's default 1e-8 is printed
FIRST_CHECK = None  # integrate.run's default: each block's first check (1 or 2 iterations) chosen from the last
REPEATS = 5  # timed rotorgen runs per round
ROUNDS = 3  # rounds of rotorgen, Radau and the NumPy loop, interleaved (the machine is shared): medians reported


# -- the models ---------------------------------------------------------------------------------
def refined(rotor, factor):
    """The rotor with each element split into ``factor`` (one section; every node index × factor)."""
    (section,) = rotor.sections
    move = lambda items: tuple(dataclasses.replace(x, node=factor * x.node) for x in items)  # noqa: E731
    return dataclasses.replace(
        rotor,
        sections=(dataclasses.replace(section, n_elements=factor * section.n_elements),),
        discs=move(rotor.discs), bearings=move(rotor.bearings), seals=move(rotor.seals), unbalances=move(rotor.unbalances),
        node_labels={factor * k: v for k, v in rotor.node_labels.items()},
    )


def disc_dofs(rotor):
    """Global indices of v and w at the discs (pump, turbine), shape (4,)."""
    return np.array([DOFS_PER_NODE * d.node + k for d in rotor.discs for k in (0, 1)])


class NumpyModel:
    """The rotor's equations in plain NumPy at constant speed Ω, with hand-derived Jacobians.

        M_t q̈ + (C + Ω G) q̇ + K q = F_g + F_u(Ω t) + F_s(q, q̇) + F_b(q, Ω t)

    M_t = M + Sᵀ m_g S: the seal's inertia −m_g ẍ of Eq. 11 (m_g = μ2 μ3 T_g² does not depend on e,
    so the state-dependent mass is constant here).  F_s: Eq. 11 without that inertia,
    −(K(e) x + C(e) ẋ) with K_g = K0 (1 − e²)^(−n), D_g = D0 (1 − e²)^(−n), τ_g = τ0 (1 − e)^b
    (K0, D0, m_g from :func:`rotorgen.runtime.forces.seal.coefficients` at e = 0 and the speed).  F_b:
    Eqs. 14–17, F = −Σ C_b max(δ_j, 0)^(3/2) (sin θ_j, cos θ_j), δ_j = w cos θ_j + v sin θ_j − r0.
    """

    def __init__(self, system, speed):
        r = system.rotor
        self.n, self.Omega = system.n, float(speed)
        self.M_t = system.M.copy()
        self.C_w = system.C + self.Omega * system.G
        self.K = system.K.copy()
        self.F_g = system.F_gravity.copy()
        self.unbalance = [(DOFS_PER_NODE * u.node, u.me * self.Omega**2, u.phase) for u in r.unbalances]
        self.seals = []
        for s in r.seals:
            K0, D0, tau0, m_g = (float(x) for x in seal_model.coefficients(s, self.Omega, 0.0))
            i = DOFS_PER_NODE * s.node
            self.M_t[i, i] += m_g
            self.M_t[i + 1, i + 1] += m_g
            self.seals.append((i, K0, D0, tau0, m_g, s.n, s.b, s.clearance))
        self.balls = []
        for b in r.bearings:
            if isinstance(b, BallBearing):
                offsets = 2 * np.pi * np.arange(b.n_balls) / b.n_balls
                self.balls.append((DOFS_PER_NODE * b.node, cage_ratio(b), offsets, b.contact_stiffness, b.clearance, b.damping))
        self.M_t_inv = np.linalg.inv(self.M_t)

    def external(self, t):
        F = self.F_g.copy()
        phi = self.Omega * t
        for i, f, phase in self.unbalance:
            F[i] += f * np.sin(phi + phase)
            F[i + 1] += f * np.cos(phi + phase)
        return F

    def forces(self, q, qd, t, jacobian=False):
        """F_s + F_b (n,), and with ``jacobian`` also their ∂/∂q and ∂/∂q̇ (n, n)."""
        n, W = self.n, self.Omega
        F = np.zeros(n)
        Jq = np.zeros((n, n)) if jacobian else None
        Jv = np.zeros((n, n)) if jacobian else None
        for i, K0, D0, tau0, m_g, ns, b, c_g in self.seals:
            v, w, vd, wd = q[i], q[i + 1], qd[i], qd[i + 1]
            rad = np.hypot(v, w)
            e = rad / c_g
            g = (1 - e * e) ** (-ns)
            Kg, Dg, tau = K0 * g, D0 * g, tau0 * (1 - e) ** b
            k = Kg - m_g * tau**2 * W**2
            kc, cc = tau * W * Dg, 2 * tau * W * m_g
            F[i] -= k * v - kc * w + Dg * vd - cc * wd
            F[i + 1] -= kc * v + k * w + cc * vd + Dg * wd
            if jacobian:
                dg = 2 * ns * e * (1 - e * e) ** (-ns - 1)
                dtau = -b * tau0 * (1 - e) ** (b - 1)
                dk = K0 * dg - 2 * m_g * tau * dtau * W**2
                dkc = W * (dtau * Dg + tau * D0 * dg)
                dcc = 2 * W * m_g * dtau
                dDg = D0 * dg
                de = np.array([v, w]) / (rad * c_g) if rad > 0 else np.zeros(2)
                # d(force)/de, then the chain rule through e(v, w)
                fe_v = -(dk * v - dkc * w + dDg * vd - dcc * wd)
                fe_w = -(dkc * v + dk * w + dcc * vd + dDg * wd)
                Jq[i : i + 2, i : i + 2] += -np.array([[k, -kc], [kc, k]]) + np.outer([fe_v, fe_w], de)
                Jv[i : i + 2, i : i + 2] += -np.array([[Dg, -cc], [cc, Dg]])
        for i, c, offsets, Cb, r0, damping in self.balls:
            theta = c * W * t + offsets
            s, co = np.sin(theta), np.cos(theta)
            delta = q[i + 1] * co + q[i] * s - r0
            d = np.maximum(delta, 0.0)
            load = Cb * d**1.5
            F[i] -= load @ s + damping * qd[i]
            F[i + 1] -= load @ co + damping * qd[i + 1]
            if jacobian:
                kt = 1.5 * Cb * np.sqrt(d)
                Jq[i, i] -= kt @ (s * s)
                Jq[i, i + 1] -= kt @ (s * co)
                Jq[i + 1, i] -= kt @ (s * co)
                Jq[i + 1, i + 1] -= kt @ (co * co)
                Jv[i, i] -= damping
                Jv[i + 1, i + 1] -= damping
        return (F, Jq, Jv) if jacobian else F

    def residual(self, q, qd, qdd, t):
        """r = M_t q̈ + (C + ΩG) q̇ + K q − F_g − F_u − F_s − F_b, the CasADi System's residual."""
        return self.M_t @ qdd + self.C_w @ qd + self.K @ q - self.external(t) - self.forces(q, qd, t)

    # first-order form for Radau: z = (q, q̇)
    def rhs(self, t, z):
        n = self.n
        q, qd = z[:n], z[n:]
        rhs = self.external(t) + self.forces(q, qd, t) - self.C_w @ qd - self.K @ q
        return np.concatenate([qd, self.M_t_inv @ rhs])

    def jac(self, t, z):
        n = self.n
        q, qd = z[:n], z[n:]
        _, Jq, Jv = self.forces(q, qd, t, jacobian=True)
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        J[n:, :n] = self.M_t_inv @ (Jq - self.K)
        J[n:, n:] = self.M_t_inv @ (Jv - self.C_w)
        return J


def check_numpy_model(model, system, q0, speed):
    """The NumPy residual equals the CasADi System's; the analytic Jacobian equals finite differences."""
    rng = np.random.default_rng(1)
    n, p = system.n, [speed, 0.0]
    worst_r, worst_j = 0.0, 0.0
    for t in (0.0013, 0.0171, 0.0402):
        q = q0 + 2e-5 * rng.standard_normal(n)
        qd, qdd = 1e-2 * rng.standard_normal(n), rng.standard_normal(n)
        r_ca = np.asarray(system.residual(q, qd, qdd, t, p)).ravel()
        r_np = model.residual(q, qd, qdd, t)
        worst_r = max(worst_r, np.abs(r_np - r_ca).max() / np.abs(r_ca).max())
        z = np.concatenate([q, qd])
        J = model.jac(t, z)
        J_fd = np.zeros_like(J)
        for k in range(2 * n):
            dz = np.zeros(2 * n)
            dz[k] = 1e-7 * max(1e-6, abs(z[k])) if k < n else 1e-7 * max(1e-3, abs(z[k]))
            J_fd[:, k] = (model.rhs(t, z + dz) - model.rhs(t, z - dz)) / (2 * dz[k])
        worst_j = max(worst_j, np.abs(J - J_fd).max() / np.abs(J).max())
    if worst_r > 1e-10 or worst_j > 1e-6:
        raise RuntimeError(f"NumPy model check failed: residual {worst_r:.1e}, Jacobian vs finite differences {worst_j:.1e}")
    return worst_r, worst_j


# -- the three programs -------------------------------------------------------------------------
def clock():
    """(wall, CPU) seconds now: the machine is shared, so the CPU time of this process is reported too."""
    return np.array([time.perf_counter(), time.process_time()])


def run_rotorgen(system, h, speed, q0, t_end=T_END, scheme="newmark", **kw):
    """A run of the system's compiled steps, timed; the steps' optimised builds (-O3, which a run longer than
    integrate.OPTIMISE_AFTER takes up) waited for first, where a run before built them quickly."""
    for stepper in system.steppers.values():
        stepper.optimise(wait=True)
    t0 = clock()
    tr = integrate.run(system, integrate.Scheme(scheme), h=h, t_end=t_end, speed=speed, q0=q0, first_check=FIRST_CHECK, **kw)
    return tr, clock() - t0


def run_radau(model, q0, rtol, scale, t_end=T_END, t_eval=None):
    """solve_ivp's Radau from (q0, 0); ``scale`` (2n,): each component's size, atol = rtol × scale."""
    n = model.n
    atol = rtol * scale
    t0 = clock()
    sol = scipy.integrate.solve_ivp(model.rhs, (0.0, t_end), np.concatenate([q0, np.zeros(n)]), method="Radau",
                                    rtol=rtol, atol=atol, jac=model.jac, t_eval=t_eval)
    elapsed = clock() - t0
    if not sol.success:
        raise RuntimeError(f"Radau at rtol {rtol}: {sol.message}")
    return sol, elapsed


def run_numpy_newmark(model, h, q0, tol, first_check=None, most=4, block_size=500, t_end=T_END):
    """Newmark (β = 1/4, γ = 1/2) with Newton on q_{n+1}, one Python iteration per step: Stepper's
    algorithm in all n coordinates.  Predictor: the step with the forces F replaced by their linearisation
    at the last step (F there, ∂F/∂q and ∂F/∂q̇ of its last Newton iteration).  Then Newton iterations:
    ``first_check`` of them, and more, up to ``most``, while the residual is above ``tol`` (N, N/m; a step
    is converged when its residual is at most tol[0] + tol[1] ‖q_n‖∞), as integrate.run decides, and
    first_check None chosen for each ``block_size`` steps by integrate.next_first_check, as run does.
    Returns the displacements, the iterations of each step, the (wall, CPU) time and the largest residual / tolerance."""
    n, beta, gamma = model.n, 0.25, 0.5
    c_a, c_v = 1 / (beta * h**2), gamma / (beta * h)
    J_lin = c_a * model.M_t + c_v * model.C_w + model.K
    n_steps = int(round(t_end / h))
    q, v = q0.copy(), np.zeros(n)
    a = model.M_t_inv @ (model.external(0.0) + model.forces(q, v, 0.0) - model.C_w @ v - model.K @ q)
    F, Jq, Jv = model.forces(q, v, 0.0, jacobian=True)
    Q, iterations, needed = np.empty((n_steps + 1, n)), np.zeros(n_steps, int), np.zeros(n_steps, int)
    Q[0] = q
    worst, check = 0.0, first_check or 1
    t0 = clock()
    for k in range(n_steps):
        if first_check is None and k and k % block_size == 0:
            check = integrate.next_first_check(needed[k - block_size : k])
        t1 = (k + 1) * h
        q_p, v_p, a_p = q + h * v + 0.5 * h**2 * a, v + h * a, a  # the maps: v(x) = v_p + c_v (x − q_p), ...
        F_ext = model.external(t1)
        allowed = tol[0] + tol[1] * np.abs(q).max()

        def R_lin(x):
            d = x - q_p
            return model.M_t @ (a_p + c_a * d) + model.C_w @ (v_p + c_v * d) + model.K @ x - F_ext

        # predictor: R_lin(x) − [F + Jq (x − q) + Jv (v(x) − v)] = 0, affine in x
        x = q - np.linalg.solve(J_lin - Jq - c_v * Jv, R_lin(q) - F - Jv @ (v_p + c_v * (q - q_p) - v))
        F = model.forces(x, v_p + c_v * (x - q_p), t1)
        for j in range(most):
            _, Jq, Jv = model.forces(x, v_p + c_v * (x - q_p), t1, jacobian=True)
            x = x - np.linalg.solve(J_lin - Jq - c_v * Jv, R_lin(x) - F)
            F = model.forces(x, v_p + c_v * (x - q_p), t1)
            residual = np.abs(R_lin(x) - F).max()
            if residual <= allowed and not needed[k]:
                needed[k] = j + 1
            if j + 1 >= check and residual <= allowed:
                break
        iterations[k] = j + 1
        worst = max(worst, residual / allowed)
        d = x - q_p
        q, v, a = x, v_p + c_v * d, a_p + c_a * d
        Q[k + 1] = q
    return Q, iterations, clock() - t0, worst


# -- accuracy and cost --------------------------------------------------------------------------
def error(t, q, t_ref, q_ref, window):
    """Max |q − q_ref| over t in ``window`` (reference interpolated linearly on its fine grid),
    relative to the reference's peak-to-peak there; the worst of the disc coordinates."""
    sel = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
    rsel = (t_ref >= window[0] - 1e-12) & (t_ref <= window[1] + 1e-12)
    worst = 0.0
    for j in range(q.shape[1]):
        ref = np.interp(t[sel], t_ref, q_ref[:, j])
        worst = max(worst, np.abs(q[sel, j] - ref).max() / np.ptp(q_ref[rsel, j]))
    return worst


def step_operations(system, h, iterations, scheme="newmark"):
    """Operations of one compiled step (see the module docstring), from the instruction lists of the
    Stepper's SX functions, at the steps' mean number of Newton iterations, with the first check after
    two iterations where most steps took two or more (as run chooses): dict of counts.  An SDIRK step
    is five stages, each such a step at the mean iterations of a stage, plus the stages' explicit parts
    q̂_i, v̂_i (2 × 10 n multiply-adds, counted as arithmetic)."""
    import casadi as ca

    kinds = {"arithmetic": ("ADD", "SUB", "MUL", "DIV", "NEG", "TWICE", "SQ", "INV", "FMA"),
             "transcendental": ("CONSTPOW", "POW", "SQRT", "SIN", "COS", "EXP", "LOG")}
    code = {getattr(ca, k): k[3:] for k in dir(ca) if k.startswith("OP_")}

    def count(f):
        out = dict(arithmetic=0, transcendental=0, other=0)
        for k in range(f.n_instructions()):
            op = code.get(f.instruction_id(k), "")
            if op in ("INPUT", "OUTPUT", "CONST", "PARAMETER"):
                continue
            out[next((kind for kind, ops in kinds.items() if op in ops), "other")] += 1
        return out

    stages_per_step = len(SDIRK_A) if scheme == "sdirk" else 1
    per_stage = np.asarray(iterations) / stages_per_step
    mean = float(np.mean(per_stage))
    first = 2 if np.mean(per_stage >= 2) > 0.5 else 1
    stepper = Stepper(system, integrate.Scheme(scheme), h, [100.0, 0.0], block_size=1, compile=False,
                                first_check=first)
    # the constant-speed step's pieces (runtime/transient/pieces.py): the linear part, the predictor with the first
    # iteration and the new state once a step, each further iteration once more
    stages = stepper.stages[scheme]
    once = [count(stages[name]) for name in ("linear", "predict", "finish")]
    newton = count(stages["newton"])
    out = {k: stages_per_step * (sum(c[k] for c in once) + max(0.0, mean - 1) * newton[k]) for k in newton}
    if scheme == "sdirk":
        out["arithmetic"] += 2 * 10 * 2 * system.n
    return out


def profile_blocks(system, h, speed, q0, configs):
    """µs per step of Stepper's compiled block alone for (newton_iterations, first_check, block_size),
    and the fixed cost of a run() call with the cache warm: a one-block run less its block's time."""
    p = np.array([speed, 0.0])
    tr = integrate.run(system, integrate.Scheme("newmark"), h=h, t_end=0.01, speed=speed, q0=q0)
    X0 = np.concatenate([tr.q[-1], tr.qd[-1], tr.qdd[-1]])
    out = {}
    for k, first, b in configs:
        stepper = Stepper(system, integrate.Scheme("newmark"), h, p, newton_iterations=k, block_size=b,
                                    first_check=first)
        stepper.optimise(wait=True)
        A0 = stepper.initial_linearization(stepper.scheme, tr.q[-1], tr.qd[-1], tr.qdd[-1], tr.t[-1], np.zeros((1, 1)))
        row = (np.arange(b) * h + tr.t[-1]).reshape(1, -1)
        reps, best = max(1, 10000 // b), np.inf
        for _ in range(5):
            X, A = X0, A0
            t0 = time.perf_counter()
            for r in range(reps):
                Xs, _, A = stepper.advance(stepper.block, X, A, row + r * b * h, tr.tolerance)
                X = Xs[:, -1]
            best = min(best, (time.perf_counter() - t0) / (reps * b) * 1e6)
        out[(k, first, b)] = best
    # Fixed cost: a one-block run less its block, measured in pairs (the median of the differences).
    stepper = Stepper(system, integrate.Scheme("newmark"), h, p, block_size=500)
    A0 = stepper.initial_linearization(stepper.scheme, q0, np.zeros(system.n), tr.qdd[0], 0.0, np.zeros((1, 1)))
    X0, row = np.concatenate([q0, np.zeros(system.n), tr.qdd[0]]), (np.arange(500) * h).reshape(1, -1)
    differences = []
    for _ in range(20):
        t0 = time.perf_counter()
        integrate.run(system, integrate.Scheme("newmark"), h=h, t_end=500 * h, speed=speed, q0=q0)
        t1 = time.perf_counter()
        stepper.advance(stepper.block, X0, A0, row, tr.tolerance)
        differences.append((t1 - t0) - (time.perf_counter() - t1))
    out["run_fixed_ms"] = float(np.median(differences)) * 1e3
    return out


# -- one case -----------------------------------------------------------------------------------
def case(name, rotor, rpm, profile=False):
    speed = rpm * RPM
    system = System(rotor)
    dofs = disc_dofs(rotor)
    q0 = system.static_equilibrium(speed)
    model = NumpyModel(system, speed)
    check_r, check_j = check_numpy_model(model, system, q0, speed)
    accuracy_window = WINDOW[rpm]
    window = (0.0, accuracy_window)
    out = dict(name=name, rpm=rpm, n=system.n, m=system.m, check=(check_r, check_j), window=accuracy_window)

    # Reference over the window: rotorgen's Newmark at h = 1e-6, checked against Radau at rtol 1e-10
    # over its first CHECK_WINDOW (Radau that tight over the whole window costs minutes).
    fine, _ = run_rotorgen(system, REFERENCE_H, speed, q0, t_end=accuracy_window, block_size=2000)
    t_ref, q_ref = fine.t, fine.q[:, dofs]
    scale = np.maximum(np.abs(np.hstack([fine.q, fine.qd])).max(axis=0), 1e-12)  # Radau's atol = rtol × scale
    check, _ = run_radau(model, q0, REFERENCE_RTOL, scale, t_end=CHECK_WINDOW, t_eval=t_ref[t_ref <= CHECK_WINDOW])
    out["reference_check"] = error(t_ref, q_ref, check.t, check.y[dofs].T, (0.0, CHECK_WINDOW))

    # rotorgen: the largest step with window error <= TARGET_ERROR (first run of each h compiles).
    for h in H_CANDIDATES[rpm]:
        tr, (first, _) = run_rotorgen(system, h, speed, q0)
        err = error(tr.t, tr.q[:, dofs], t_ref, q_ref, window) if tr.status == "completed" else np.inf
        if err <= TARGET_ERROR:
            break
    # SDIRK: its own largest step with window error <= TARGET_ERROR.
    for h_sdirk in SDIRK_H_CANDIDATES[rpm]:
        sd, (first_sdirk, _) = run_rotorgen(system, h_sdirk, speed, q0, scheme="sdirk", rtol=SDIRK_RTOL)
        err_sdirk = error(sd.t, sd.q[:, dofs], t_ref, q_ref, window) if sd.status == "completed" else np.inf
        if err_sdirk <= TARGET_ERROR:
            break
    # ... and at run's default Newton tolerance, for the difference that SDIRK_RTOL makes
    tight, _ = run_rotorgen(system, h_sdirk, speed, q0, scheme="sdirk")
    out.update(sdirk_to_default=error(sd.t, sd.q[:, dofs], tight.t, tight.q[:, dofs], window),
               sdirk_default_error=error(tight.t, tight.q[:, dofs], t_ref, q_ref, window),
               sdirk_default_iterations=float(tight.iterations.mean()))

    def radau_at(target):
        """The loosest rtol whose window error is at most ``target``, and that error."""
        for rtol in RTOL_CANDIDATES:
            sol, _ = run_radau(model, q0, rtol, scale, t_end=accuracy_window)
            err_radau = error(sol.t, sol.y[dofs].T, t_ref, q_ref, window)
            if err_radau <= target:
                return rtol, err_radau
        return rtol, err_radau

    rtol, err_radau = radau_at(err)  # Radau at Newmark's accuracy
    rtol_sdirk, err_radau_sdirk = radau_at(err_sdirk)  # and at SDIRK's
    rtols = sorted({rtol, rtol_sdirk}, reverse=True)

    # The timed runs over the whole second, interleaved in ROUNDS so that all programs see the
    # same load: per round REPEATS of rotorgen's Newmark (cache warm), REPEATS of SDIRK, one Radau
    # at each setting, one NumPy loop (the same algorithm and tolerance as rotorgen's Newmark: the
    # identical trajectory).
    times = {"rotorgen": [], "sdirk": [], "numpy": [], **{("radau", r): [] for r in rtols}}
    solutions = {}
    for _ in range(ROUNDS):
        for _ in range(REPEATS):
            tr, t_rg = run_rotorgen(system, h, speed, q0)
            times["rotorgen"].append(t_rg)
        for _ in range(REPEATS):
            sd, t_sd = run_rotorgen(system, h_sdirk, speed, q0, scheme="sdirk", rtol=SDIRK_RTOL)
            times["sdirk"].append(t_sd)
        for r in rtols:
            solutions[r], t_radau = run_radau(model, q0, r, scale)
            times[("radau", r)].append(t_radau)
        Q, its, t_np, np_worst = run_numpy_newmark(model, h, q0, tr.tolerance, FIRST_CHECK)
        times["numpy"].append(t_np)
    timed = {}
    for program, ts in times.items():
        wall, cpu = np.array(ts).T
        timed[program] = dict(wall=float(np.median(wall)), cpu=float(np.median(cpu)), wall_all=list(wall), cpu_all=list(cpu))
    out.update(rotorgen=timed["rotorgen"], sdirk=timed["sdirk"], numpy=timed["numpy"], radau=timed[("radau", rtol)],
               radau_sdirk=timed[("radau", rtol_sdirk)])
    sol, sol_sdirk = solutions[rtol], solutions[rtol_sdirk]
    out.update(sdirk_h=h_sdirk, sdirk_error=err_sdirk, sdirk_steps=sd.steps, sdirk_status=sd.status,
               sdirk_compile_time=first_sdirk - min(out["sdirk"]["wall_all"]), sdirk_worst_residual=sd.worst_residual,
               sdirk_iterations=np.bincount(sd.iterations), sdirk_retries=sd.retries,
               sdirk_operations=step_operations(system, h_sdirk, sd.iterations, "sdirk"),
               rtol_sdirk=rtol_sdirk, radau_sdirk_error=err_radau_sdirk, radau_sdirk_steps=len(sol_sdirk.t) - 1)
    out.update(h=h, compile_time=first - min(out["rotorgen"]["wall_all"]), rotorgen_error=err, steps=tr.steps,
               status=tr.status, worst_residual=tr.worst_residual, iterations=np.bincount(tr.iterations), retries=tr.retries)
    out.update(rtol=rtol, radau_error=err_radau, radau_steps=len(sol.t) - 1, radau_nfev=sol.nfev, radau_njev=sol.njev,
               radau_nlu=sol.nlu)
    # The late error, over the last 0.5 s, of both against each other: the sensitivity of the trajectory.
    late = (0.5, T_END)
    out["late_difference"] = error(tr.t, tr.q[:, dofs], sol.t, sol.y[dofs].T, late)
    ptp = np.ptp(tr.q[:, dofs], axis=0)
    diff = np.abs(Q[: len(tr.t), dofs] - tr.q[:, dofs]) / ptp
    early = tr.t <= accuracy_window + 1e-12
    same = its[: int(round(accuracy_window / h))] == tr.iterations[: int(round(accuracy_window / h))]
    out.update(numpy_diff_window=diff[early].max(), numpy_diff_all=diff.max(), numpy_worst=np_worst,
               numpy_same_iterations=float(same.mean()), numpy_iterations=np.bincount(its))

    out["operations"] = step_operations(system, h, tr.iterations)

    # rotorgen with a Newton tolerance of LOOSE_RTOL of the force scale instead of run's default 1e-8.
    if rpm in LOOSE_RPM:
        ts = [run_rotorgen(system, h, speed, q0, rtol=LOOSE_RTOL) for _ in range(REPEATS)]
        loose = ts[-1][0]
        wall, cpu = np.array([t for _, t in ts]).T
        out["loose"] = dict(wall=float(np.median(wall)), cpu=float(np.median(cpu)), iterations=np.bincount(loose.iterations),
                            error=error(loose.t, loose.q[:, dofs], t_ref, q_ref, window),
                            to_default=error(loose.t, loose.q[:, dofs], tr.t, tr.q[:, dofs], window))
    if profile:
        out["profile"] = profile_blocks(system, h, speed, q0, [(4, 1, 500), (4, 2, 500), (2, 2, 500), (1, 1, 500),
                                                               (4, 1, 50), (4, 1, 2000)])
    return out


def report(r):
    rg, ra, nl, sd, ras = r["rotorgen"], r["radau"], r["numpy"], r["sdirk"], r["radau_sdirk"]
    us = rg["wall"] / r["steps"] * 1e6
    ops = r["operations"]
    total = sum(ops.values())
    floor = [total / rate * 1e6 for rate in FLOP_RATE]
    listed = lambda xs: ", ".join(f"{x:.3g}" for x in xs)  # noqa: E731
    print(f"\n== {r['name']}, {r['rpm']} rpm: n = {r['n']}, m = {r['m']}; NumPy model vs CasADi residual {r['check'][0]:.1e}, "
          f"analytic vs FD Jacobian {r['check'][1]:.1e}")
    print(f"   reference rotorgen h {REFERENCE_H:g} vs Radau rtol {REFERENCE_RTOL:g} over [0, {CHECK_WINDOW}] s: {r['reference_check']:.1e}")
    print(f"   rotorgen   h = {r['h']:g} s, {r['steps']} steps: median {rg['wall']:.3f} s (CPU {rg['cpu']:.3f} s) of "
          f"{listed(rg['wall_all'])} (compile {r['compile_time']:.1f} s), error {r['rotorgen_error']:.1e} "
          f"over [0, {r['window']}] s, status {r['status']}, worst residual {r['worst_residual']:.1e} N")
    print(f"              Newton iterations per step (count of steps with 0, 1, 2, ...): {r['iterations'].tolist()}, "
          f"blocks redone {r['retries']}")
    print(f"   Radau      rtol = {r['rtol']:g}: median {ra['wall']:.2f} s (CPU {ra['cpu']:.2f} s) of {listed(ra['wall_all'])}, "
          f"{r['radau_steps']} steps, {r['radau_nfev']} f, {r['radau_njev']} J, {r['radau_nlu']} LU; error {r['radau_error']:.1e}"
          f"  -> {ra['wall'] / rg['wall']:.1f}× rotorgen (CPU {ra['cpu'] / rg['cpu']:.1f}×)")
    print(f"   NumPy loop same h: median {nl['wall']:.2f} s (CPU {nl['cpu']:.2f} s) of {listed(nl['wall_all'])} -> "
          f"{nl['wall'] / rg['wall']:.1f}× rotorgen (CPU {nl['cpu'] / rg['cpu']:.1f}×); |Δq|/ptp to rotorgen "
          f"{r['numpy_diff_window']:.1e} over [0, {r['window']}] s, {r['numpy_diff_all']:.1e} over the second; worst residual / "
          f"tolerance {r['numpy_worst']:.2f}; iterations {r['numpy_iterations'].tolist()}, the same as rotorgen's at "
          f"{100 * r['numpy_same_iterations']:.1f} % of the steps over [0, {r['window']}] s")
    print(f"   late (0.5–1 s) difference rotorgen vs Radau: {r['late_difference']:.1e} of ptp (sensitive trajectory)")
    sd_ops = r["sdirk_operations"]
    sd_total = sum(sd_ops.values())
    print(f"   SDIRK      h = {r['sdirk_h']:g} s, {r['sdirk_steps']} steps: median {sd['wall']:.3f} s (CPU {sd['cpu']:.3f} s) of "
          f"{listed(sd['wall_all'])} (compile {r['sdirk_compile_time']:.1f} s), error {r['sdirk_error']:.1e}, status "
          f"{r['sdirk_status']}, worst residual {r['sdirk_worst_residual']:.1e} N, blocks redone {r['sdirk_retries']}")
    print(f"              Newton iterations per step, all five stages (count of steps with 0, 1, 2, ...): "
          f"{r['sdirk_iterations'].tolist()}; {sd['wall'] / r['sdirk_steps'] * 1e6:.2f} µs/step, floor {sd_total:.0f} "
          f"operations/step ({', '.join(f'{k} {v:.0f}' for k, v in sd_ops.items())}) = {sd_total / FLOP_RATE[1] * 1e6:.2f}–"
          f"{sd_total / FLOP_RATE[0] * 1e6:.2f} µs")
    print(f"              Newton tolerance {SDIRK_RTOL:g}: from the trajectory at run's default 1e-8 {r['sdirk_to_default']:.1e} "
          f"of the swing over the window (that one's error {r['sdirk_default_error']:.1e}, "
          f"{r['sdirk_default_iterations']:.2f} iterations a step against {np.average(np.arange(len(r['sdirk_iterations'])), weights=r['sdirk_iterations']):.2f})")
    print(f"              {rg['wall'] / sd['wall']:.2f}× Newmark (CPU {rg['cpu'] / sd['cpu']:.2f}×); Radau at SDIRK's accuracy: "
          f"rtol {r['rtol_sdirk']:g}, error {r['radau_sdirk_error']:.1e}, {r['radau_sdirk_steps']} steps, median "
          f"{ras['wall']:.2f} s (CPU {ras['cpu']:.2f} s) -> {ras['wall'] / sd['wall']:.1f}× SDIRK (CPU {ras['cpu'] / sd['cpu']:.1f}×)")
    print(f"   cost per step {us:.2f} µs (median run, CPU {rg['cpu'] / r['steps'] * 1e6:.2f} µs); floor {total:.0f} operations/step "
          f"({', '.join(f'{k} {v:.0f}' for k, v in ops.items())}) = {floor[1]:.2f}–{floor[0]:.2f} µs at "
          f"{FLOP_RATE[1] / 1e9:g}–{FLOP_RATE[0] / 1e9:g} Gop/s")
    if "loose" in r:
        lo = r["loose"]
        print(f"   rtol {LOOSE_RTOL:g}: rotorgen median {lo['wall']:.3f} s (CPU {lo['cpu']:.3f} s), iterations {lo['iterations'].tolist()}, "
              f"error {lo['error']:.1e} (from the default rtol's trajectory {lo['to_default']:.1e})")
    if "profile" in r:
        prof = dict(r["profile"])
        print(f"   fixed cost of each run() call (cache warm; a one-block run less the block): {prof.pop('run_fixed_ms'):.1f} ms")
        print("   compiled block alone, µs/step by (most iterations, first check, block size): "
              + ", ".join(f"({k}, {c}, {b}) {v:.2f}" for (k, c, b), v in prof.items()))


def main():
    # A fresh compile cache, so that the first run of each step size shows the compile time.
    os.environ["ROTORGEN_CACHE"] = tempfile.mkdtemp(prefix="rotorgen-bench-cache-")
    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} cores)")
    rotor = load(bundled_example())
    cases = [("turbocharger, 4 elements", rotor, 1000, True), ("turbocharger, 4 elements", rotor, 15000, False),
             ("turbocharger, 16 elements", refined(rotor, 4), 1000, True)]
    results = []
    for name, rot, rpm, profile in cases:
        r = case(name, rot, rpm, profile)
        report(r)
        print(f"   load average now: {' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
        results.append(r)
    print(f"\nload average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    wall_cpu = lambda d, f: f"{d['wall']:{f}} ({d['cpu']:{f}})"  # noqa: E731
    per_step = lambda d, steps: f"{d['wall'] / steps * 1e6:.1f} ({d['cpu'] / steps * 1e6:.1f})"  # noqa: E731
    ratio = lambda a, b, f=".0f": f"{a['wall'] / b['wall']:{f}}× ({a['cpu'] / b['cpu']:{f}}×)"  # noqa: E731
    floor = lambda ops: "–".join(f"{sum(ops.values()) / rate * 1e6:.1f}" for rate in reversed(FLOP_RATE))  # noqa: E731
    markdown_table(["case", "rotorgen h", "rotorgen s (CPU)", "µs/step (CPU)", "floor µs", "error", "Radau rtol", "Radau s (CPU)",
                    "error", "Radau/rotorgen (CPU)", "NumPy loop s (CPU)", "NumPy/rotorgen (CPU)", "Δ NumPy loop"],
                   [[f"{r['name']}, {r['rpm']} rpm", f"{r['h']:g}", wall_cpu(r["rotorgen"], ".3f"), per_step(r["rotorgen"], r["steps"]),
                     floor(r["operations"]), f"{r['rotorgen_error']:.1e}", f"{r['rtol']:g}", wall_cpu(r["radau"], ".2f"),
                     f"{r['radau_error']:.1e}", ratio(r["radau"], r["rotorgen"]), wall_cpu(r["numpy"], ".2f"),
                     ratio(r["numpy"], r["rotorgen"]), f"{r['numpy_diff_window']:.0e}"] for r in results])
    markdown_table(["case", "SDIRK h", "steps", "SDIRK s (CPU)", "µs/step (CPU)", "floor µs", "error", "Radau rtol", "Radau s (CPU)",
                    "error", "Radau/SDIRK (CPU)", "Newmark/SDIRK (CPU)"],
                   [[f"{r['name']}, {r['rpm']} rpm", f"{r['sdirk_h']:g}", str(r["sdirk_steps"]), wall_cpu(r["sdirk"], ".3f"),
                     per_step(r["sdirk"], r["sdirk_steps"]), floor(r["sdirk_operations"]), f"{r['sdirk_error']:.1e}",
                     f"{r['rtol_sdirk']:g}", wall_cpu(r["radau_sdirk"], ".2f"), f"{r['radau_sdirk_error']:.1e}",
                     ratio(r["radau_sdirk"], r["sdirk"]), ratio(r["rotorgen"], r["sdirk"], ".2f")] for r in results])


def markdown_table(header, rows):
    """Print a Markdown table: the header's cells, then each row's."""
    print("\n| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(row) + " |")

if __name__ == "__main__":
    main()
