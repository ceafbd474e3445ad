"""ROSS's Newmark time response of the paper's turbocharger, with the Hertz balls and the seal through its callback.

Run by benchmarks/transient_peers.py in a subprocess of ROSS's own venv (ross-rotordynamics is not a dependency
of rotorgen), in which rotorgen is installed as well (``pip install -e .``): the forces are
benchmarks/transient_speed.py's :class:`NumpyModel` (plain NumPy, checked there against rotorgen's CasADi
residual), so that ROSS gets exactly the equations rotorgen integrates.

The ROSS model: 4 ``ShaftElement`` of 0.15 m (ROSS's Timoshenko element, its "hutchinson" κ, which rotorgen's
model is given here too), the two discs as ``DiskElement(m, Id, Ip)``, zero-stiffness ``BearingElement`` at the
ball bearings' nodes (the balls are in the callback), the seal's inertia m_g added to M on the seal node.  ROSS has 6 coordinates a node (x, y, z, α, β, θ);
rotorgen's (v, w, β, γ) are ROSS's (y, x, β, α): checked by the script against rotorgen's M, K and G (the
gyroscopic coupling has the sign of the spin only under this map).

What ROSS's Newmark does with a nonlinear force (ross/utils.py, ``newmark`` and ``_converge_newmark``, ROSS
2.3): the right-hand side, ``add_to_RHS`` included, is evaluated once a step, at the state of the *previous* step,
and the Newton loop then iterates on the linear part only (the force is not updated in it, so it converges in
one iteration): the nonlinear forces are explicit, lagged by one step (first order in h), whatever the
Newmark parameters.  Its start is fixed: y = ẏ = ÿ = 0.  So the run is written in u = q − q₀ from the static
equilibrium q₀ of ROSS's model (solved here with the same forces at t = 0), with F_g − K q₀ in the callback; the
initial acceleration ROSS assumes (0) is not the consistent one (M⁻¹ F_u(0)), a further O(h) start error.
"""

import argparse
import json
import sys
import time

import numpy as np

ROSS_DOFS = 6  # x, y, z, α, β, θ


def ross_rotor(rotor, kappa_method="hutchinson"):
    """ROSS's Rotor of rotorgen's one-section ``rotor`` (elements, discs, zero bearings at the ball bearings)."""
    import ross as rs

    (section,) = rotor.sections
    mat = section.material
    steel = rs.Material(name="rotorgen_steel", rho=mat.rho, E=mat.E, G_s=mat.G_shear)
    n_el, length = section.n_elements, section.length / section.n_elements
    shaft = [rs.ShaftElement(length, idl=0.0, odl=section.outer_diameter, material=steel, n=i,
                             shear_method_calc=kappa_method) for i in range(n_el)]
    discs = [rs.DiskElement(n=d.node, m=d.mass, Id=d.J_d, Ip=d.J_p) for d in rotor.discs]
    bearings = [rs.BearingElement(n=b.node, kxx=0.0, kyy=0.0, cxx=0.0, cyy=0.0) for b in rotor.bearings]
    return rs.Rotor(shaft, discs, bearings)


def lateral_map(n_nodes):
    """ROSS's index of each rotorgen coordinate (v, w, β, γ of every node): (4 n_nodes,)."""
    return np.array([ROSS_DOFS * k + j for k in range(n_nodes) for j in (1, 0, 4, 3)])


def static_equilibrium(model, K, F_g, guess, tol=1e-12, max_iter=50):
    """q₀ with K q₀ = F_g + F_nl(q₀, 0, t = 0) by Newton from ``guess`` (rotorgen's coordinates; K, ROSS's lateral
    stiffness, is singular without the balls: the shaft is free-free)."""
    q = np.array(guess, float)
    for _ in range(max_iter):
        F, Jq, _ = model.forces(q, np.zeros_like(q), 0.0, jacobian=True)
        r = K @ q - F_g - F
        dq = np.linalg.solve(K - Jq, r)
        q -= dq
        if np.abs(dq).max() <= tol * np.abs(q).max():
            return q
    raise RuntimeError(f"ROSS model's static equilibrium: no convergence in {max_iter} Newton steps (last |Δq| {np.abs(dq).max():.1e} m)")


def time_response(rotor_ross, model, seal_mass, index, q0, dt, t_end):
    """ROSS's Newmark from q₀ over [0, t_end] at the step dt: t (N,), q (N, n) in rotorgen's coordinates, (wall, CPU) s
    of the run and the wall s spent in the force callback.

    ``seal_mass`` (n, n): the seals' m_g on their nodes (kg), added to ROSS's M."""
    ndof = rotor_ross.ndof
    t = np.arange(int(round(t_end / dt)) + 1) * dt
    K_R = rotor_ross.K(model.Omega)
    M_R = rotor_ross.M(model.Omega).copy()
    M_R[np.ix_(index, index)] += seal_mass
    offset = np.zeros(ndof)
    offset[index] = q0
    static = -K_R @ offset  # − K q₀ (the gravity is in model.external)

    in_callback = [0.0]

    def add_to_rhs(step, disp_resp, velc_resp, **_):
        start = time.perf_counter()
        q, qd = q0 + disp_resp[index], velc_resp[index]
        out = static.copy()
        out[index] += model.external(t[step]) + model.forces(q, qd, t[step])
        in_callback[0] += time.perf_counter() - start
        return out

    F = np.zeros((len(t), ndof))
    start = np.array([time.perf_counter(), time.process_time()])
    response = rotor_ross.run_time_response(model.Omega, F, t, method="newmark", M=M_R, add_to_RHS=add_to_rhs)
    elapsed = np.array([time.perf_counter(), time.process_time()]) - start  # (wall, CPU) s
    return t, q0 + np.asarray(response.yout)[:, index], elapsed, in_callback[0]


def with_kappa(rotor, kappa):
    """The one-section ``rotor`` with the shear coefficient ``kappa``."""
    import dataclasses

    (section,) = rotor.sections
    return dataclasses.replace(rotor, sections=(dataclasses.replace(section, kappa=kappa),))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rpm", type=float, required=True)
    parser.add_argument("--dt", type=float, nargs="+", required=True, help="Newmark steps (s)")
    parser.add_argument("--t-end", type=float, required=True, help="simulated time (s)")
    parser.add_argument("--out", required=True, help=".npz written: each run's t, disc v/w, (wall, CPU) s, status")
    args = parser.parse_args()
    import contextlib
    import io

    import transient_speed as base
    from rotorgen.runtime.cli.common import bundled_example
    from rotorgen.runtime.model.rotor import DOFS_PER_NODE
    from rotorgen.runtime.model.toml_io import load
    from rotorgen.runtime.system.system import System

    rotor_ross = ross_rotor(load(bundled_example()))
    kappa = float(rotor_ross.shaft_elements[0].kappa)
    # rotorgen's model with ROSS's κ (its "hutchinson" differs from Hutchinson's: RESULTS_campbell.md), so that the
    # two shafts are the same model (their frequencies then agree to 5e-12, RESULTS_campbell.md)
    rotor = with_kappa(load(bundled_example()), kappa)
    system = System(rotor)
    speed = args.rpm * base.RPM
    model = base.NumpyModel(system, speed)
    index = lateral_map(rotor.n_dofs // DOFS_PER_NODE)
    # The map, checked: ROSS's lateral M, K, G against rotorgen's (they differ by ROSS's κ and element only).
    check = {name: float(np.abs(A_R[np.ix_(index, index)] - A).max() / np.abs(A).max())
             for name, A_R, A in (("M", rotor_ross.M(0.0), system.M), ("K", rotor_ross.K(0.0), system.K),
                                  ("G", rotor_ross.G(), system.G))}
    K_lat = rotor_ross.K(speed)[np.ix_(index, index)]
    q0_rotorgen = system.static_equilibrium(speed)
    q0 = static_equilibrium(model, K_lat, model.F_g, q0_rotorgen)
    dofs = base.disc_dofs(rotor)
    out = {"check": json.dumps(check), "kappa": kappa,
           "q0_difference": float(np.abs(q0 - q0_rotorgen).max() / np.abs(q0).max())}
    for k, dt in enumerate(args.dt):
        start = time.perf_counter()
        try:
            with contextlib.redirect_stdout(io.StringIO()), np.errstate(all="ignore"):  # ROSS prints "Running direct method"
                t, q, elapsed, callback = time_response(rotor_ross, model, model.M_t - system.M, index, q0, dt, args.t_end)
            status = "completed" if np.all(np.isfinite(q)) else "diverged (not finite)"
        except Warning as failure:  # ROSS's Newton loop gives up after 1e5 iterations: the state has blown up
            t, q, status = np.zeros(1), np.zeros((1, len(index))), f"failed: {failure}"
            elapsed, callback = np.array([time.perf_counter() - start, np.nan]), np.nan
        out[f"t{k}"], out[f"q{k}"], out[f"wall{k}"], out[f"status{k}"] = t, q[:, dofs], elapsed, status
        out[f"callback{k}"] = callback
    np.savez(args.out, **out)


if __name__ == "__main__":
    sys.exit(main())
