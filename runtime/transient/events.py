"""The events that stop a run, and what the user is told: a step whose Newton residual stays above the
tolerance, a state that is not finite, a seal reaching its clearance, a ball passing its max_deflection."""

import numpy as np

from rotorgen.runtime.forces.ball_bearing import ball_angles, deflection
from rotorgen.runtime.system.system import System


def _tolerance(diag, tol):
    force_tol, floor = tol
    return force_tol + floor * diag[2]


def _first_bad(Xs, diag, tol):
    bad = ~np.all(np.isfinite(Xs), axis=0) | ~np.isfinite(diag[0]) | (diag[0] > _tolerance(diag, tol)) | (diag[1] <= 0)
    idx = np.nonzero(bad)[0]
    return int(idx[0]) if len(idx) else None


def _seal_states(system, q):
    """(node, e, v, w, clearance) of every seal at the displacement q."""
    out = []
    for seal in system.rotor.seals:
        v, w = q[4 * seal.node], q[4 * seal.node + 1]
        out.append((seal.node, float(np.hypot(v, w) / seal.clearance), float(v), float(w), seal.clearance))
    return out


def _bearing_states(system, q, t, p):
    """(bearing, node, largest ball deflection δ (m), that ball (1..N_b), v, w) of every ball bearing with a
    max_deflection, at the displacement q and time t (speed programme p), by Eqs. 16–17."""
    out = []
    for e in system.elements:
        if e.kind == "ball_bearing" and e.model.max_deflection:
            b = e.model
            v, w = float(q[e.dofs[0]]), float(q[e.dofs[1]])
            delta = deflection(b, v, w, np.array(ball_angles(b, System.angle(t, p))))
            j = int(np.argmax(delta))
            out.append((b, e.node, float(delta[j]), j + 1, v, w))
    return out


def _event_message(system, X, diag, t, tol, X_prev, p=(0.0, 0.0), near=0.9):
    """What stopped the run at time t, with the node and the values (X_prev: the last good state;
    p the speed programme, for the ball angles)."""
    n = system.n
    if not np.all(np.isfinite(X[:n])):
        for node, e, v, w, c in _seal_states(system, X_prev[:n]):
            if e >= near:
                return (f"t = {t:.6g} s: the rotor reached the seal clearance at node {node}: the step from "
                        f"eccentricity e = {e:.4f} (v = {v:.4e} m, w = {w:.4e} m, clearance {c:.4e} m) crossed e = 1, "
                        "where the seal force (1 − e²)^(−n) is undefined")
        i = int(np.nonzero(~np.isfinite(X[:n]))[0][0])
        return f"t = {t:.6g} s: the displacement became non-finite at node {i // 4} ({['v', 'w', 'theta_y', 'theta_z'][i % 4]})"
    newton = diag[1] > 0
    for b, node, d, j, v, w in _bearing_states(system, X[:n], t, p):
        if d >= b.max_deflection:
            name = f" '{b.name}'" if b.name else ""
            return (f"t = {t:.6g} s: the rotor reached the limit of ball bearing{name} at node {node}: ball {j} is "
                    f"deflected by δ = {d * 1e6:.4g} µm, more than its max_deflection {b.max_deflection * 1e6:.4g} µm "
                    f"(v = {v:.4e} m, w = {w:.4e} m, clearance {b.clearance:.4e} m)")
    before = {node: e for node, e, *_ in _seal_states(system, X_prev[:n])}
    for node, e, v, w, c in _seal_states(system, X[:n]):
        if e >= 1 or (newton and e >= near):
            why = "" if e >= 1 else (f"; Newton did not converge there (final residual {diag[0]:.3e} N), the seal force "
                                     "growing as (1 − e²)^(−n)")
            return (f"t = {t:.6g} s: the rotor reached the seal clearance at node {node}: eccentricity e = {before[node]:.4f} "
                    f"at the step's start, {e:.4f} at its end (v = {v:.4e} m, w = {w:.4e} m, clearance {c:.4e} m){why}")
    if not newton:
        return (f"t = {t:.6g} s: a limit was reached within the step (a seal's gap 1 − e or a ball bearing's "
                f"1 − δ/max_deflection; smallest {diag[1]:.3e})")
    return (f"t = {t:.6g} s: Newton did not converge: final residual {diag[0]:.3e} N above the tolerance "
            f"{_tolerance(diag, tol):.3e} N after {int(diag[3])} iterations; reduce the step h or raise newton_iterations")
