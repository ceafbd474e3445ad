"""Resolving the Hertz contact onsets in time: does it give SDIRK4 (and Newmark) their order back?  (issue 17)

A NumPy prototype, measured before anything is built (as the adaptive-SDIRK prototype of RESULTS_transient.md,
"15,000 rpm: what else was tried").  The model is transient_speed.py's :class:`NumpyModel` of
examples/turbocharger.toml (both ball bearings, the seal, the unbalance, gravity) in first-order form z = (q, q̇),
from the static equilibrium at the speed; the error is transient_speed.py's (the largest error of pump and turbine
v, w relative to the reference's peak-to-peak over the first 10 ms at 15,000 rpm, 50 ms at 1000 rpm).  The reference
is rotorgen's compiled Newmark at h = REFERENCE_H (finer than the benchmark's 1e-6, so that errors down to 1e-5 can
be read), checked against the same at 2 × REFERENCE_H.

Schemes, at fixed steps, Newton to convergence (every stage's update below NEWTON_TOL of each component's scale, the
exact Jacobian at every iteration) so that the error is the scheme's:

``sdirk``      Hairer & Wanner's 5-stage SDIRK4 (schemes.SDIRK_A; rotorgen's SDIRK).
``trapezoid``  the trapezoidal rule on z, i.e. Newmark's average acceleration (the same trajectory for this model,
               whose mass matrix is constant).

each in three ways:

``fixed``      the plain fixed step.
``located``    every ball's δ_j = w cos θ_j + v sin θ_j − r₀ (θ_j = c Ω t + 2π j / N_b) is followed along each trial
               step on the cubic Hermite interpolant of q (from q, q̇ at both ends); where some δ_j changes sign inside
               the step, its first root (brentq on the interpolant) becomes the step's end, the step is redone to it,
               and checked again (at most LOCATE_TRIES times); the next step starts there with the full h.  So no
               step has a ball entering or leaving contact inside it.
``graded``     as ``located``, and after each located crossing the next steps are the fractions GRADING of h: the
               solution just after an onset behaves like s^{7/2} (s the time since it; the Hertz force like s^{3/2}),
               which no polynomial of a step starting at s = 0 follows, so a step starting at an onset keeps an
               error of low order; grading the steps after it is the classical remedy.

A smooth check of the prototype itself: the same rotor with the ball bearings replaced by their linear stiffness
(``--smooth``): there SDIRK4 must show order 4 (or the stiff order of its stage order, 1 + …, if the shaft's
undamped high modes set it), against its own result at h / 16.

Counted per run: accepted steps, all trial steps (the redone ones too), force evaluations (each Newton iteration
evaluates f and its Jacobian once), roots located; the ball crossings of the reference (onsets and ends) and the
steps between them.  Estimated: the ratio to Radau of a compiled version, from the compiled SDIRK's cost a step
(COMPILED_US, measured by transient_speed.py) times the trial steps over the second (the window's × 1/window), and
Radau's time for the second at the same error (this run measures Radau's error over the window for each rtol; the
time of the whole second is the window's × 1/window as well).

How to run (about 10 minutes on a quiet 2-core machine; prints tables, writes nothing):

    python benchmarks/contact_onsets.py            # 15,000 and 1000 rpm
    python benchmarks/contact_onsets.py --smooth   # the linear-bearing check

The numbers in benchmarks/RESULTS_transient.md ("Resolving the contact onsets") come from one run of it.
"""

import argparse
import os
import sys
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import scipy.optimize  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import transient_speed as ts  # noqa: E402

from rotorgen.runtime.cli.common import bundled_example  # noqa: E402
from rotorgen.runtime.model.toml_io import load  # noqa: E402
from rotorgen.runtime.system.system import System  # noqa: E402
from rotorgen.runtime.transient.schemes import SDIRK_A, SDIRK_C, SDIRK_GAMMA  # noqa: E402

REFERENCE_H = 2.5e-7  # s
NEWTON_TOL = 1e-10  # of each component's scale
LOCATE_TRIES = 4  # trial steps at most per accepted step, when locating a crossing
SAMPLES = 48  # points along a trial step where the balls' δ are looked at for a sign change
GRADING = (1 / 8, 1 / 8, 1 / 4, 1 / 2)  # the steps after a located crossing, in h
H = {15000: {"sdirk": (1e-4, 8e-5, 6.25e-5, 5e-5, 4e-5, 2.5e-5), "trapezoid": (2.5e-5, 1.25e-5, 6.25e-6, 3.125e-6)},
     1000: {"sdirk": (2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4), "trapezoid": (2e-4, 1e-4, 5e-5, 2.5e-5)}}
RTOLS = (1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5)
# The compiled SDIRK's and Newmark's cost a step (µs, CPU), measured by transient_speed.py on 2026-12-22 15:09 (load ~1).
COMPILED_US = {15000: {"sdirk": 14.0, "trapezoid": 3.1}, 1000: {"sdirk": 18.8, "trapezoid": 4.0}}


class Balls:
    """Every ball of every ball bearing of a :class:`transient_speed.NumpyModel`: δ_j(q, t) along a step."""

    def __init__(self, model):
        rows = [(i, c, off, r0) for i, c, offsets, _, r0, _ in model.balls for off in offsets]
        self.i = np.array([r[0] for r in rows])
        self.c = np.array([r[1] for r in rows])
        self.offset = np.array([r[2] for r in rows])
        self.r0 = np.array([r[3] for r in rows])
        self.Omega = model.Omega

    def delta(self, q, t):
        """δ of every ball (m), shape (len(t), balls) for q of shape (len(t), n) at the times t (s)."""
        theta = self.c * self.Omega * np.asarray(t)[:, None] + self.offset
        return q[:, self.i + 1] * np.cos(theta) + q[:, self.i] * np.sin(theta) - self.r0


def hermite(q0, v0, q1, v1, h, s):
    """The cubic Hermite interpolant of q between (q0, v0) at 0 and (q1, v1) at h, at the times s (shape (k,))."""
    x = (np.asarray(s) / h)[:, None]
    h00, h10, h01, h11 = 2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x, -2 * x**3 + 3 * x**2, x**3 - x**2
    return h00 * q0 + h10 * h * v0 + h01 * q1 + h11 * h * v1


class Integrator:
    """Fixed-step SDIRK4 or trapezoidal rule on z' = F(t, z), Newton to convergence, optionally stepping to each ball's
    δ = 0 crossing.  Counts: trial steps, force evaluations (f with its Jacobian), located roots."""

    def __init__(self, model, scale):
        self.model, self.n, self.scale = model, model.n, scale
        self.balls = Balls(model) if model.balls else None
        self.nfev = 0

    def F(self, t, z):
        self.nfev += 1
        return self.model.rhs(t, z), self.model.jac(t, z)

    def solve(self, t, base, coeff, guess):
        """Z = base + coeff F(t, Z) by Newton (exact Jacobian each iteration)."""
        Z = guess.copy()
        eye = np.eye(2 * self.n)
        for _ in range(30):
            f, J = self.F(t, Z)
            dZ = np.linalg.solve(eye - coeff * J, base + coeff * f - Z)
            Z += dZ
            if np.all(np.abs(dZ) <= NEWTON_TOL * self.scale):
                return Z, self.model.rhs(t, Z)
        raise RuntimeError(f"Newton did not converge at t = {t:.6g} s")

    def step(self, scheme, t, z, f0, h):
        """One step of h from (t, z) with f0 = F(t, z); returns z at t + h and F there."""
        if scheme == "trapezoid":
            return self.solve(t + h, z + h / 2 * f0, h / 2, z + h * f0)
        K = []
        guess = z
        for i in range(5):
            base = z + h * sum(SDIRK_A[i, j] * K[j] for j in range(i))
            Z, k = self.solve(t + SDIRK_C[i] * h, base, h * SDIRK_GAMMA, guess + (h * SDIRK_GAMMA * K[-1] if K else 0))
            K.append(k)
            guess = Z
        return Z, K[-1]  # stiffly accurate: the last stage is the step's end

    def crossing(self, t, z, z1, h, skip):
        """The first time in (0, h) (from t) where some ball's δ changes sign on the step's Hermite interpolant, and
        which ball; None if none.  Balls in ``skip`` (just crossed at t) are looked at from the first sample on."""
        n = self.n
        s = np.linspace(0.0, h, SAMPLES + 1)
        q = lambda tau: hermite(z[:n], z[n:], z1[:n], z1[n:], h, tau)  # noqa: E731
        d = self.balls.delta(q(s), t + s)
        best = None
        for b in range(d.shape[1]):
            first = 1 if b in skip else 0
            sign = np.sign(d[first:, b])
            change = np.nonzero(sign[1:] * sign[:-1] < 0)[0]
            if not len(change):
                continue
            k = first + change[0]
            f = lambda tau: self.balls.delta(q([tau]), [t + tau])[0, b]  # noqa: E731
            root = scipy.optimize.brentq(f, s[k], s[k + 1], xtol=1e-13 * h, rtol=1e-15)
            if root < h * (1 - 1e-6) and (best is None or root < best[0]):
                best = (root, b)
        return best

    def run(self, scheme, h, t_end, q0, mode="fixed"):
        """Integrate from (q0, 0) to t_end; returns times (s), states (steps + 1, 2n) and the counts."""
        z = np.concatenate([q0, np.zeros(self.n)])
        t, f = 0.0, self.model.rhs(0.0, z)
        T, Z = [t], [z]
        self.nfev = 0
        trials, unresolved, skip, queue, located = 0, 0, set(), [], []
        while t < t_end - 1e-9 * h:
            h_try = min(queue.pop(0) * h if queue else h, t_end - t)
            ball = None
            for attempt in range(LOCATE_TRIES):
                z1, f1 = self.step(scheme, t, z, f, h_try)
                trials += 1
                hit = self.crossing(t, z, z1, h_try, skip) if mode != "fixed" else None
                if hit is None:
                    break
                if attempt == LOCATE_TRIES - 1:  # out of tries: the step keeps a crossing inside
                    unresolved += 1
                    break
                h_try, ball = hit  # redo the step to the crossing
            skip = set()
            if ball is not None:
                located.append(t + h_try)
                skip = {ball}
                if mode == "graded":
                    queue = list(GRADING)
            t, z, f = t + h_try, z1, f1
            T.append(t)
            Z.append(z)
        return np.array(T), np.array(Z), dict(steps=len(T) - 1, trials=trials, nfev=self.nfev, roots=len(located),
                                              located=np.array(located), unresolved=unresolved)


class LinearBearings(ts.NumpyModel):
    """The same rotor with each ball bearing replaced by its linear_stiffness (N/m) in v and w: a smooth model."""

    def __init__(self, system, speed):
        super().__init__(system, speed)
        for b in system.rotor.bearings:
            if hasattr(b, "n_balls"):
                i = ts.DOFS_PER_NODE * b.node
                self.K[i, i] += b.linear_stiffness
                self.K[i + 1, i + 1] += b.linear_stiffness
        self.balls = []


def setup(rpm, smooth=False):
    """The model at ``rpm``, its initial state, the disc coordinates and the error window (s)."""
    speed = rpm * ts.RPM
    system = System(load(bundled_example()))
    q0 = system.static_equilibrium(speed)
    model = (LinearBearings if smooth else ts.NumpyModel)(system, speed)
    return system, model, q0, ts.disc_dofs(system.rotor), ts.WINDOW[rpm], speed


def crossings(model, t, Q):
    """The balls' δ = 0 crossings along a trajectory (times t (s), displacements Q (len(t), n)): their times (s,
    linearly interpolated, sorted) and how many are onsets."""
    d = Balls(model).delta(Q, t)
    touching = d > 0  # in contact: δ > 0 (the Hertz load is max(δ, 0)^{3/2})
    times, onsets = [], 0
    for b in range(d.shape[1]):
        k = np.nonzero(touching[1:, b] != touching[:-1, b])[0]
        times += list(t[k] + (t[k + 1] - t[k]) * d[k, b] / (d[k, b] - d[k + 1, b]))
        onsets += int(np.sum(touching[k + 1, b]))
    return np.sort(times), onsets


def order(hs, errors):
    """The slopes of log(error) against log(h) between neighbouring step sizes."""
    return [np.log(errors[k] / errors[k + 1]) / np.log(hs[k] / hs[k + 1]) for k in range(len(hs) - 1)]


def contacts_case(rpm):
    system, model, q0, dofs, window, speed = setup(rpm)
    ref, _ = ts.run_rotorgen(system, REFERENCE_H, speed, q0, t_end=window, block_size=2000)
    ref2, _ = ts.run_rotorgen(system, 2 * REFERENCE_H, speed, q0, t_end=window, block_size=2000)
    t_ref, q_ref = ref.t, ref.q[:, dofs]
    print(f"\n== {rpm} rpm, window {window * 1e3:g} ms; load {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"   reference Newmark h = {REFERENCE_H:g} s against h = {2 * REFERENCE_H:g}: "
          f"{ts.error(ref2.t, ref2.q[:, dofs], t_ref, q_ref, (0, window)):.1e}")
    times, onsets = crossings(model, ref.t, ref.q)
    gaps = np.diff(times)
    print(f"   ball crossings in the window: {len(times)} ({onsets} onsets, {len(times) - onsets} ends) over "
          f"{len(Balls(model).i)} balls; the time between crossings: median {np.median(gaps) * 1e6:.1f} µs, "
          f"10 % below {np.percentile(gaps, 10) * 1e6:.1f} µs, smallest {gaps.min() * 1e6:.2f} µs")
    for scheme in ("sdirk", "trapezoid"):
        print(f"   {scheme}: crossings per step of h: " + ", ".join(
            f"h {h:g}: {len(times) * h / window:.2f} (steps with one or more {np.unique(np.floor(times / h)).size} "
            f"of {round(window / h)})" for h in H[rpm][scheme]))
    scale = np.maximum(np.abs(np.hstack([ref.q, ref.qd])).max(axis=0), 1e-12)
    integ = Integrator(model, scale)
    rows = []
    for scheme in ("sdirk", "trapezoid"):
        for mode in ("fixed", "located", "graded"):
            errs = []
            for h in H[rpm][scheme]:
                t0 = time.process_time()
                t, Z, c = integ.run(scheme, h, window, q0, mode)
                e = ts.error(t, Z[:, dofs], t_ref, q_ref, (0, window))
                errs.append(e)
                cpu = time.process_time() - t0
                est = c["trials"] * COMPILED_US[rpm][scheme] * 1e-6 / window
                rows.append((scheme, mode, h, e, c, est))
                found = ""
                if c["roots"]:  # each located time against the nearest crossing of the reference (its own root)
                    gap = np.abs(c["located"][:, None] - times[None, :]).min(axis=1)
                    found = (f"; located vs reference crossings: median {np.median(gap) * 1e9:.1f} ns, "
                             f"{np.sum(gap < 1e-7)} within 0.1 µs; steps left with a crossing inside {c['unresolved']}")
                print(f"   {scheme:9s} {mode:8s} h {h:9.3g}: error {e:.2e}, steps {c['steps']}, trials {c['trials']}, "
                      f"f {c['nfev']}, roots {c['roots']}; compiled estimate {est:.3f} s a second  ({cpu:.1f} s here)"
                      + found, flush=True)
            print(f"   {scheme} {mode}: slopes {', '.join(f'{x:.2f}' for x in order(H[rpm][scheme], errs))}")
    radau = []
    for rtol in RTOLS:
        sol, (wall, cpu) = ts.run_radau(model, q0, rtol, scale, t_end=window)
        e = ts.error(sol.t, sol.y[dofs].T, t_ref, q_ref, (0, window))
        radau.append((rtol, e, cpu / window, len(sol.t) - 1, sol.nfev))
        print(f"   Radau rtol {rtol:g}: error {e:.2e}, {len(sol.t) - 1} steps, {sol.nfev} f, {sol.njev} J; "
              f"{cpu:.2f} s CPU for the window, {cpu / window:.1f} s a second", flush=True)
    print("\n| scheme | mode | h | error | steps | trial steps | f evaluations | roots | compiled s/s (est.) | "
          "Radau rtol at ≤ error | Radau s/s | ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for scheme, mode, h, e, c, est in rows:
        match = next((r for r in radau if r[1] <= e), None)
        ratio = f"{match[2] / est:.0f}×" if match else "—"
        print(f"| {scheme} | {mode} | {h:g} | {e:.2e} | {c['steps']} | {c['trials']} | {c['nfev']} | {c['roots']} | "
              f"{est:.3f} | {match[0] if match else '—'} | {match[2] if match else float('nan'):.1f} | {ratio} |")


def smooth_case(rpm):
    """SDIRK4 and the trapezoid on the linear-bearing rotor: the orders the prototype shows on a smooth model."""
    system, model, q0, dofs, window, speed = setup(rpm, smooth=True)
    sol, _ = ts.run_radau(model, q0, 1e-6, np.full(2 * model.n, 1e-6), t_end=window)
    integ = Integrator(model, np.maximum(np.abs(sol.y).max(axis=1), 1e-12))
    print(f"\n== smooth (linear bearings), {rpm} rpm, window {window * 1e3:g} ms")
    for scheme in ("sdirk", "trapezoid"):
        hs = H[rpm][scheme]
        t_r, Z_r, _ = integ.run(scheme, hs[-1] / 16, window, q0)
        errs = []
        for h in hs:
            t, Z, _ = integ.run(scheme, h, window, q0)
            errs.append(ts.error(t, Z[:, dofs], t_r, Z_r[:, dofs], (0, window)))
        print(f"   {scheme}: h {', '.join(f'{h:g}' for h in hs)}: error {', '.join(f'{e:.2e}' for e in errs)}; "
              f"slopes {', '.join(f'{x:.2f}' for x in order(hs, errs))}", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smooth", action="store_true", help="the linear-bearing check only")
    parser.add_argument("--rpm", type=int, nargs="*", default=[15000, 1000])
    args = parser.parse_args()
    for rpm in args.rpm:
        (smooth_case if args.smooth else contacts_case)(rpm)


if __name__ == "__main__":
    main()
