"""Campbell diagram at 200 speeds: rotorgen against ROSS (ross-rotordynamics), timed in one run.

Rotors: (a) the paper's turbocharger (4 Timoshenko elements, discs at nodes 2 and 4, isotropic
linear bearings 4e7 N/m at node 1 and 1e8 N/m at node 3: examples/turbocharger.toml with the ball
bearings replaced by their linear stiffness, built here in Python); (b) the same rotor refined to
40 elements (10 per 0.15 m bay, discs and bearings at the same positions).  Both programs get the
same data: E, G (so ν), ρ, Hutchinson's κ (ROSS: shear_method_calc="hutchinson"), discs as
(m, J_d, J_p) (ROSS: DiskElement(m, Id, Ip)), bearings kxx = kyy, no damping (unless --damping).

How to run (ROSS is not a dependency of rotorgen; it lives in its own venv):

    python3 -m venv /tmp/rossvenv
    /tmp/rossvenv/bin/pip install ross-rotordynamics 'plotly<7'
    /tmp/venv/bin/python benchmarks/campbell_vs_ross.py [--ross-python /tmp/rossvenv/bin/python] [--repeat 3]
        [--repeat-rotorgen 15] [--damping 500]

The script runs rotorgen in this process and ROSS in a subprocess of the ROSS venv (this same
file with ``--ross-worker``), each timed around its own Campbell call only (model building and
imports excluded, one warm-up call each excluded too), ``--repeat`` times for ROSS and
``--repeat-rotorgen`` times for rotorgen (whose calls are short, so that their median averages
the machine's load as well as ROSS's few long calls do): the table gives the median and the
spread (min-max) of each, and the load average before and after, since the machine may be
shared.  ``--damping c`` gives both programs' bearings a damping c (N s/m) in both directions:
the undamped rotor is a conservative gyroscopic system, which rotorgen solves by a Hermitian
eigenproblem (runtime/linear/modal_sweep.py, _gyroscopic_modes), a damped one by the general eig.  It prints a
table and writes nothing; the numbers in benchmarks/RESULTS_campbell.md come from its output.

The frequencies compared, at the speeds COMPARE_AT: rotorgen's N_MODES tracked branches sorted by
frequency, and ROSS's N_MODES lowest lateral modes from run_modal (its torsional and axial modes
filtered out by eigenvector content).  The two sets can differ in the last mode, where a branch
tracked from rest has risen above a mode that starts higher (see RESULTS_campbell.md).  rotorgen
is given ROSS's κ, so that both solve the same model.  Against rotorgen's own dense path: at every
speed, each branch's eigenvalue against the nearest eigenvalue of the dense ``eig`` of the full
state matrix (not timed).
"""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

N_SPEEDS = 200
SPEED_MAX = 2 * np.pi * 50000 / 60  # rad/s: 0 .. 50,000 rpm, the turbocharger's range
N_MODES = 6
COMPARE_AT = (0, 66, 133, 199)  # indices of the speeds where frequencies are compared

# The paper's turbocharger (examples/turbocharger.toml), SI units.
E, G_SHEAR, RHO = 197e9, 80e9, 7810.0
LENGTH, DIAMETER = 0.6, 0.024
DISCS = ((2, 7.422222222222222, 0.04175, 0.0835), (4, 29.884444444444444, 0.1681, 0.3362))  # (coarse node, m, J_d, J_p)
BEARINGS = ((1, 4e7), (3, 1e8))  # (coarse node, k)
ROTORS = (("turbocharger, 4 elements", 1), ("turbocharger, 40 elements", 10))  # (name, elements per bay)


def speeds():
    return np.linspace(0.0, SPEED_MAX, N_SPEEDS)


def rotorgen_rotor(per_bay, kappa="hutchinson", damping=0.0):
    from rotorgen.runtime.forces.linear_bearing import LinearBearing
    from rotorgen.runtime.model.rotor import Disc, Material, Rotor, ShaftSection

    mat = Material(E=E, rho=RHO, G_shear=G_SHEAR, name="steel")
    return Rotor(
        sections=(ShaftSection(LENGTH, DIAMETER, mat, n_elements=4 * per_bay, kappa=kappa),),
        discs=tuple(Disc(n * per_bay, m, jd, jp) for n, m, jd, jp in DISCS),
        bearings=tuple(LinearBearing(n * per_bay, k * np.eye(2), damping * np.eye(2)) for n, k in BEARINGS),
    )


def ross_rotor(per_bay, damping=0.0):
    import ross as rs

    steel = rs.Material(name="turbo_steel", rho=RHO, E=E, G_s=G_SHEAR)
    n_el = 4 * per_bay
    shaft = [
        rs.ShaftElement(LENGTH / n_el, idl=0.0, odl=DIAMETER, material=steel, n=i, shear_method_calc="hutchinson")
        for i in range(n_el)
    ]
    discs = [rs.DiskElement(n=n * per_bay, m=m, Id=jd, Ip=jp) for n, m, jd, jp in DISCS]
    bearings = [rs.BearingElement(n=n * per_bay, kxx=k, kyy=k, cxx=damping, cyy=damping) for n, k in BEARINGS]
    return rs.Rotor(shaft, discs, bearings)


def time_rotorgen(per_bay, kappa, damping, repeat):
    from rotorgen.runtime.system.assembly import assemble
    from rotorgen.runtime.linear.campbell import campbell

    a = assemble(rotorgen_rotor(per_bay, kappa, damping))
    campbell(a, speeds()[:3], n_modes=N_MODES)  # warm-up (imports, first LAPACK call)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = campbell(a, speeds(), n_modes=N_MODES)
        times.append(time.perf_counter() - t0)
    return times, result


def time_ross(per_bay, damping, repeat):
    rotor = ross_rotor(per_bay, damping)
    rotor.run_campbell(speeds()[:3], frequencies=N_MODES)  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = rotor.run_campbell(speeds(), frequencies=N_MODES)
        times.append(time.perf_counter() - t0)
        del result  # its rows hold ROSS's torsional mode too: the comparison uses lateral_frequencies
    return times, rotor


def dense_difference(result):
    """Largest |Δλ|/|λ| of each branch against the nearest eigenvalue of the dense eig, over all speeds."""
    import scipy.linalg

    from rotorgen.runtime.linear.modal import StateSpace

    space = StateSpace(result.assembly)
    worst = np.zeros(result.eigenvalues.shape[1])
    for speed, lam in zip(result.speeds, result.eigenvalues):
        dense = scipy.linalg.eig(space.A(speed), right=False)
        nearest = dense[np.argmin(np.abs(dense[None, :] - lam[:, None]), axis=1)]
        worst = np.maximum(worst, np.abs(lam - nearest) / np.abs(nearest))
    return worst


def lateral_frequencies(rotor, speed):
    """ROSS's damped frequencies (Hz) of its N_MODES lowest lateral modes at ``speed``.

    ROSS 2.x has 6 DOFs per node (x, y, z, α, β, θ) and keeps the torsional and axial modes
    beside the lateral ones; a mode counts as lateral when its eigenvector's x, y, α, β part
    holds most of its norm."""
    modal = rotor.run_modal(speed, num_modes=4 * N_MODES)
    ndof = modal.ndof
    vec = np.asarray(modal.evectors)[:ndof]
    lateral = np.zeros(ndof, bool)
    for k in (0, 1, 3, 4):
        lateral[k::6] = True
    share = np.linalg.norm(vec[lateral], axis=0) / np.linalg.norm(vec, axis=0)
    lam = np.asarray(modal.evalues)  # one per column of evectors
    wd = lam.imag[(share > 0.9) & (lam.imag > 0)]
    return np.sort(wd)[:N_MODES] / (2 * np.pi)


def ross_worker(damping, repeat):
    out = {}
    for name, per_bay in ROTORS:
        times, rotor = time_ross(per_bay, damping, repeat)
        freq = [lateral_frequencies(rotor, speeds()[k]).tolist() for k in COMPARE_AT]
        # ROSS's κ, so that rotorgen can be given the same (ROSS 2.3's "hutchinson" differs from
        # Hutchinson's (2001) formula for a solid circle: see RESULTS_campbell.md).
        out[name] = {"times": times, "frequency_hz": freq, "kappa": float(rotor.shaft_elements[0].kappa)}
    json.dump(out, sys.stdout)


def spread(times):
    return f"{np.median(times):8.3f} ({min(times):.3f}-{max(times):.3f})"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ross-python", default="/tmp/rossvenv/bin/python")
    parser.add_argument("--repeat", type=int, default=3, help="timed calls of ROSS (median reported)")
    parser.add_argument("--repeat-rotorgen", type=int, default=15,
                        help="timed calls of rotorgen (median reported): its calls are short, so more of them to average the load")
    parser.add_argument("--damping", type=float, default=0.0, help="bearing damping c (N s/m), both directions")
    parser.add_argument("--ross-worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.ross_worker:
        return ross_worker(args.damping, args.repeat)
    load = os.getloadavg()
    command = [args.ross_python, __file__, "--ross-worker", "--damping", str(args.damping), "--repeat", str(args.repeat)]
    proc = subprocess.run(command, capture_output=True, text=True, check=True)
    ross = json.loads(proc.stdout.strip().splitlines()[-1])
    print(f"Campbell, {N_SPEEDS} speeds 0..{SPEED_MAX * 30 / np.pi:.0f} rpm, {N_MODES} modes, bearing damping "
          f"{args.damping:g} N s/m, timed calls: rotorgen {args.repeat_rotorgen}, ROSS {args.repeat}; "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'default')}")
    print(f"{'rotor':28s} {'rotorgen s, median (range)':>27s} {'ROSS s, median (range)':>27s} {'ROSS/rotorgen':>14s}")
    rows = []
    for name, per_bay in ROTORS:
        kappa = ross[name]["kappa"]
        times, result = time_rotorgen(per_bay, kappa, args.damping, args.repeat_rotorgen)
        t_ross = ross[name]["times"]
        print(f"{name:28s} {spread(times):>27s} {spread(t_ross):>27s} {np.median(t_ross) / np.median(times):14.1f}")
        rows.append((name, kappa, result))
    print(f"load average (1, 5, 15 min): before {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, after "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    for name, kappa, result in rows:
        f_ross = np.asarray(ross[name]["frequency_hz"])
        f_rg = np.sort(result.frequency_hz, axis=1)[list(COMPARE_AT)]
        per_mode = (np.abs(f_rg - f_ross) / f_ross).max(axis=0)
        print(f"{name}: same κ = {kappa:.6f} in both (ROSS's 'hutchinson')")
        print(f"    max |Δf|/f against ROSS per mode at speeds {COMPARE_AT}: " + " ".join(f"{x:.1e}" for x in per_mode))
        print("    max |Δλ|/|λ| against rotorgen's dense eig per branch, all speeds: "
              + " ".join(f"{x:.1e}" for x in dense_difference(result)))
        for row, k in enumerate(COMPARE_AT):
            print(f"    Ω = {speeds()[k] * 30 / np.pi:7.0f} rpm  rotorgen Hz {np.round(f_rg[row], 4).tolist()}")
            print(f"    {'':16s}ROSS     Hz {np.round(f_ross[row], 4).tolist()}")


if __name__ == "__main__":
    main()
