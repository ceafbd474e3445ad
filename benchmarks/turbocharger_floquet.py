"""Floquet answer to the paper's claim "the system becomes stable (periodic) after 15,000 rpm".

Model: examples/turbocharger.toml as bundled (paper's seal closure, ball bearings with the exact Hertz force
max(δ, 0)^1.5, gravity).  Two phases:

``balanced``   the unbalances removed: the forcing is the ball pass alone, period 10/31 revolution.  Single
               shooting from the cage-averaged equilibrium (zero velocity), falling back to the end of a
               Newmark transient (rotor_periodic.transient_start); default 32 collocation steps per period,
               re-converged at 64 steps as the step check.
``unbalance``  parameter "unbalance_scale": period 10 revolutions (31 ball passes), 31-segment multiple shooting
               (one ball pass per segment, so the balanced orbit's z0 tiled is the start), 32 steps per ball pass.
               Solve at scale 0.01, then continue_branch in the scale towards 1 (shooting.zero_problem, unknowns
               scaled as in RotorForced.continue_branch), stopped after a wall-clock budget per speed.

Per orbit: period, max |μ| (and σ = ln max|μ| / T, s⁻¹, comparable with Re λ of the averaged equilibrium), the
Liouville diagnostic |log det Φ − ∮ tr ∂f/∂z dt|, the residual.

Run:  /tmp/venv/bin/python benchmarks/turbocharger_floquet.py [balanced|unbalance] [rpm ...]
      (env FLOQUET_BUDGET = seconds per speed for the unbalance phase, default 180;
      FLOQUET_SCALE0 = the starting unbalance scale, default 1e-3)
"""

import math
import os
import sys
import time
from dataclasses import replace

import numpy as np

from rotorgen.runtime.nonlinear import equilibria
from rotorgen.runtime.model import toml_io as model_io
from rotorgen.runtime.nonlinear import rotor_periodic as rp
from rotorgen.runtime.system.static import linear_guess

HERE = os.path.dirname(os.path.abspath(__file__))
ROTOR = model_io.load(os.path.join(HERE, "..", "examples", "turbocharger.toml"))
BALANCED = replace(ROTOR, unbalances=())
SPEEDS_RPM = (3000, 6000, 10000, 15000, 20000)
BUDGET = float(os.environ.get("FLOQUET_BUDGET", 180))
SCALE0 = float(os.environ.get("FLOQUET_SCALE0", 1e-3))


def rad(rpm):
    return rpm * 2 * math.pi / 60


def describe(o):
    mu = abs(o.multipliers[0])
    return dict(T=o.period, mu=mu, sigma=math.log(mu) / o.period, liouville=o.diagnostic, residual=o.residual,
                arg=float(np.angle(o.multipliers[0])))


def averaged_start(rf, speed):
    auto = equilibria.autonomous(rf.system, "averaged", quadrature=16)
    q0 = equilibria.solve(auto, speed, linear_guess(rf.system))[0]
    return np.concatenate([q0, np.zeros_like(q0)])


def balanced(speeds_rpm, steps=(32, 64)):
    rfs = {n: rp.forced_system(BALANCED, n_steps=n) for n in steps}
    out = {}
    for rpm in speeds_rpm:
        speed, t0 = rad(rpm), time.time()
        rf = rfs[steps[0]]
        orbit, how = None, None
        for how, start in (("averaged equilibrium", lambda: averaged_start(rf, speed)),
                           ("transient 20 T", lambda: rp.transient_start(rf, speed, 20)[0])):
            try:
                orbit = rf.shooting.solve(start(), rf.p(speed), max_iter=20)
                break
            except Exception as e:  # noqa: BLE001 - report and try the next start
                print(f"  {rpm} rpm: start from {how} failed: {type(e).__name__}: {e}", flush=True)
        row = dict(rpm=rpm, start=how, time=None)
        if orbit is None:
            row.update(converged=False)
        else:
            row.update(converged=True, **{f"{k}_{steps[0]}": v for k, v in describe(orbit).items()})
            try:
                o2 = rfs[steps[1]].shooting.solve(orbit.z0, rf.p(speed), max_iter=20)
                row.update({f"{k}_{steps[1]}": v for k, v in describe(o2).items()})
                row["dz0"] = float(np.max(np.abs(o2.z0 - orbit.z0)))
                row["z0"] = o2.z0
            except Exception as e:  # noqa: BLE001
                row[f"fail_{steps[1]}"] = str(e)
                row["z0"] = orbit.z0
            row["mults"] = orbit.multipliers[:6]
        row["time"] = time.time() - t0
        out[rpm] = row
        r = row
        if r["converged"]:
            print(f"balanced {rpm:6d} rpm  T = {r['T_32']*1e3:.4f} ms  start {r['start']}  "
                  f"max|mu| 32: {r['mu_32']:.6f} (sigma {r['sigma_32']:+.2f}/s, Liouville {r['liouville_32']:.1e})  "
                  f"64: {r.get('mu_64', float('nan')):.6f} (sigma {r.get('sigma_64', float('nan')):+.2f}/s, "
                  f"Liouville {r.get('liouville_64', float('nan')):.1e})  |dz0| {r.get('dz0', float('nan')):.1e}  "
                  f"mu1 {r['mults'][0]:.4f}  {r['time']:.1f} s", flush=True)
        else:
            print(f"balanced {rpm:6d} rpm  not converged  {r['time']:.1f} s", flush=True)
    return out


class _Budget(Exception):
    pass


def unbalance(speeds_rpm, z0_balanced, scale0=SCALE0, segments=31, steps_per_cycle=32):
    rf = rp.forced_system(ROTOR, parameter="unbalance_scale", n_segments=segments, steps_per_cycle=steps_per_cycle)
    print(f"unbalance problem: L = {rf.common.revolutions} rev, {rf.shooting.description}", flush=True)
    for rpm in speeds_rpm:
        speed, t0 = rad(rpm), time.time()
        p = rf.p(speed, scale0)
        u0 = np.tile(z0_balanced[rpm], segments)
        try:
            useg = _u_of(rf, p, u0, t0=t0)
            start = rf.shooting.orbit(useg, p)
        except Exception as e:  # noqa: BLE001
            print(f"unbalance {rpm:6d} rpm  scale {scale0}: start not converged ({e}), {time.time()-t0:.0f} s",
                  flush=True)
            continue
        d = describe(start)
        print(f"unbalance {rpm:6d} rpm  scale {scale0}: T = {d['T']*1e3:.3f} ms  max|mu| {d['mu']:.6f} "
              f"(sigma {d['sigma']:+.2f}/s)  Liouville {d['liouville']:.1e}  residual {d['residual']:.1e}  "
              f"{time.time()-t0:.0f} s", flush=True)
        n = rf.system.n
        qs = max(np.max(np.abs(start.z[:, :n])), 1e-300)
        su = np.tile(np.concatenate([np.full(n, qs), np.full(n, qs * speed)]), segments)
        problem = rp._scaled(rf.shooting.zero_problem("unbalance_scale", p), su, 1.0, "unbalance_scale")

        def progress(i, lam, h):
            print(f"    point {i}: scale {lam:.4f}  h {h:.3g}  {time.time()-t0:.0f} s", flush=True)
            if time.time() - t0 > BUDGET:
                raise KeyboardInterrupt

        br = problem.continue_branch(useg / su, scale0, lam_range=(0.0, 1.0), h0=0.02, h_max=0.3,
                                     detect=("fold",), max_points=60, progress=progress, max_iter=6)
        mu = np.abs(br.spectrum[:, 0])
        print(f"unbalance {rpm:6d} rpm  branch {br.status}: {br.message}; reached scale {br.lam[-1]:.4f} in "
              f"{len(br.lam)} points, {br.rejected} rejected, {time.time()-t0:.0f} s", flush=True)
        for lam, m in zip(br.lam, mu):
            print(f"      scale {lam:.4f}  max|mu| {m:.6f}  sigma {math.log(m)/d['T']:+.2f}/s", flush=True)


def _u_of(rf, p, u0, max_iter=12, t0=None):
    """Newton on the multiple-shooting residual from u0 (as Shooting.solve, but returning all unknowns u);
    gives up when the wall-clock BUDGET since t0 is spent."""
    u = np.asarray(u0, float)
    t0 = time.time() if t0 is None else t0
    for k in range(max_iter):
        if time.time() - t0 > BUDGET:
            raise RuntimeError(f"budget of {BUDGET:.0f} s spent after {k} Newton iterations")
        r, r_u = (np.array(a) for a in rf.shooting.jacobian(u, p)[:2])
        du = np.linalg.solve(r_u, -r.ravel())
        u = u + du
        print(f"    Newton {k}: |r| {np.max(np.abs(r)):.2e}  |du| {np.max(np.abs(du)):.2e}  {time.time()-t0:.0f} s",
              flush=True)
        if np.max(np.abs(du)) <= 1e-10 * (1 + np.max(np.abs(u))):
            return u
    raise RuntimeError(f"Newton did not converge in {max_iter} iterations, last |du| = {np.max(np.abs(du)):.2e}")


if __name__ == "__main__":
    phase = sys.argv[1] if len(sys.argv) > 1 else "balanced"
    speeds = tuple(int(a) for a in sys.argv[2:]) or SPEEDS_RPM
    res = balanced(speeds)
    if phase == "unbalance":
        unbalance([s for s in speeds if res[s]["converged"]], {s: res[s]["z0"] for s in speeds if res[s]["converged"]})
