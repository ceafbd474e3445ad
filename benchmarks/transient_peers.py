"""Transient of the paper's turbocharger, 1 s: rotorgen's peers — SUNDIALS IDAS through CasADi, and ROSS's Newmark.

The same rotor, speed, start and accuracy measure as benchmarks/transient_speed.py (its docstring): the
turbocharger of examples/turbocharger.toml at 1000 rpm (and, with ``--all``, at 15,000 rpm and refined to 16
elements), 1 s from the static equilibrium at that speed; the error is the largest absolute error of pump and
turbine v, w relative to the reference's peak-to-peak over the first WINDOW (50 ms at 1000 rpm), against
rotorgen's Newmark at h = 1e-6.  rotorgen's Newmark and SDIRK take the largest step of transient_speed's
candidates whose error is at most TARGET_ERROR; each peer then takes its loosest setting whose error is at
most rotorgen's ("equal accuracy"), and the timed runs of the whole second are interleaved in ROUNDS (the
machine is shared): medians compared, wall clock and the process's CPU time beside it.

Programs (besides rotorgen and SciPy's Radau, which transient_speed.py describes):

``IDAS``  SUNDIALS IDAS (variable order 1–5 BDF, CasADi 3.x's ``integrator("idas")``) on rotorgen's own
          residual, written as the semi-explicit DAE a CasADi user would write from ``System.residual``
          (:func:`idas_dae`): x = (q, v), z = a,  q̇ = v,  v̇ = a,  0 = r(q, v, a, t, p).  CasADi's defaults
          (its Jacobians by AD, its dense QR linear solver, IDACalcIC for the consistent a₀, given a₀ from
          M_eff a₀ = −r(q₀, 0, 0, 0) as the guess) but for the tolerances: reltol = tol, abstolv = tol × each
          component's largest value in the reference (q, v and a; as Radau's atol), swept over
          IDAS_TOLERANCES.  Two further settings are measured, each what a user might try next:
          ``suppress_algebraic`` (a out of the error test: it is an index-1 algebraic variable) and
          ``max_multistep_order = 2`` (BDF2, A-stable: the shaft's undamped modes sit on the imaginary axis,
          where BDF3–5 are not stable).  Its statistics are printed: steps, Newton iterations, error-test and
          Newton-convergence failures, Jacobian evaluations (linear-solver set-ups).
``ROSS``  ross-rotordynamics 2.3 (``rotor.run_time_response(..., method="newmark", add_to_RHS=...)``) in its own
          venv (its python from ROSS_PYTHON or ``--ross-python``; "ROSS not installed" otherwise), run in a
          subprocess of that venv (benchmarks/ross_transient.py: the ROSS model, the coordinate map, why its
          Hertz force is explicit).  Its error is taken against rotorgen's reference of the same model (rotorgen
          given ROSS's κ), at the steps ROSS_STEPS over the window only: at the step that matches rotorgen's
          error a whole second takes minutes, so its cost for 1 s is the window's × 1/WINDOW (stated as such), and
          its runs, one process, are not interleaved with the others.

How to run (prints tables, writes nothing; compiles into a fresh temporary ROTORGEN_CACHE; about 15 minutes at
load 6 on 2 cores, ROSS included):

    python3 -m venv /tmp/ross-venv && /tmp/ross-venv/bin/pip install ross-rotordynamics "plotly<7" -e .
    ROSS_PYTHON=/tmp/ross-venv/bin/python .venv/bin/python benchmarks/transient_peers.py [--all]

(rotorgen in ROSS's venv too: the ROSS worker takes its forces from transient_speed.py's NumpyModel.)  ``--why``
prints only IDAS's steps over the window with the ball bearings replaced by linear ones and with light shaft
damping, and the rotor's highest natural frequencies (:func:`why_steps`; about half a minute).

The numbers in benchmarks/RESULTS_transient.md's section "Peers" come from one run of it.
"""

import argparse
import os
import tempfile
import time

# One BLAS thread, set before NumPy loads (as transient_speed.py: its reason).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

IDAS_TOLERANCES = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)  # the sweep printed (window and whole second)
# Equal accuracy: the loosest of these whose window error is at most rotorgen's (a finer ladder than the sweep's:
# IDAS's error falls steeply between 1e-2 and 1e-3).
IDAS_CANDIDATES = tuple(10.0 ** (-k / 4) for k in range(8, 25))
IDAS_VARIANTS = {"default": {}, "suppress_algebraic": {"suppress_algebraic": True}, "BDF2": {"max_multistep_order": 2}}
IDAS_STATISTICS = ("nsteps", "nniters", "netfails", "nncfails", "nlinsetups", "nfevals")
GRID = 1e-5  # s: IDAS's output grid over the window (it steps past a grid point and interpolates back to it)
GRID_TIMED = 1e-4  # s: over the timed second (10,000 outputs; the step count is the same within 5 %)
REPEATS = 5  # timed rotorgen runs per round
ROUNDS = 3  # rounds of every program, interleaved: medians reported


# -- IDAS ---------------------------------------------------------------------------------------
def idas_dae(system):
    """The rotor as CasADi's semi-explicit DAE: x = (q, v), z = a, q̇ = v, v̇ = a, 0 = r(q, v, a, t, p).

    Parameters
    ----------
    system : rotorgen.runtime.system.system.System
        its ``residual(q, qd, qdd, t, p)`` (N) is the algebraic equation.

    Returns
    -------
    dict
        CasADi's DAE dictionary: ``x`` (2n,) = (q (m, rad), v (m/s, rad/s)), ``z`` (n,) = a (m/s², rad/s²),
        ``t`` (s), ``p`` (2,) = (Ω₀ (rad/s), Ω̇ (rad/s²)), ``ode`` (2n,), ``alg`` (n,).
    """
    n = system.n
    q, v, a = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    t, p = ca.SX.sym("t"), ca.SX.sym("p", 2)
    return {"x": ca.vertcat(q, v), "z": a, "t": t, "p": p, "ode": ca.vertcat(v, a), "alg": system.residual(q, v, a, t, p)}


def consistent_acceleration(system, q0, qd0, p):
    """a₀ with r(q₀, q̇₀, a₀, 0, p) = 0: r is affine in q̈, so a₀ = −M_eff⁻¹ r(q₀, q̇₀, 0, 0, p) (m/s², rad/s²), (n,)."""
    r0 = np.asarray(system.residual(q0, qd0, np.zeros(system.n), 0.0, p), float).ravel()
    return -np.linalg.solve(system.effective_mass(q0, qd0, 0.0, p), r0)


def idas(system, grid, tol, scale, **options):
    """CasADi's IDAS integrator of :func:`idas_dae` from t = 0 to the times ``grid`` (s, increasing, > 0).

    Parameters
    ----------
    system : System
    grid : array_like of shape (N,)
        output times (s).
    tol : float
        reltol; the absolute tolerance of each of the 3n components x, z is ``tol × scale``.
    scale : array_like of shape (3n,)
        each component's size: q (m, rad), v (m/s, rad/s), a (m/s², rad/s²).
    **options
        further IDAS options (``suppress_algebraic``, ``max_multistep_order``, ...).

    Returns
    -------
    casadi.Function
        ``F(x0=(q0, v0), z0=a0, p=(Ω₀, Ω̇)) -> xf (2n, N), zf (n, N)``.
    """
    opts = {"reltol": tol, "abstolv": list(tol * np.asarray(scale, float)), "max_num_steps": 10**8, **options}
    return ca.integrator("idas", "idas", idas_dae(system), 0.0, np.asarray(grid, float), opts)


def run_idas(F, system, q0, p):
    """Integrate with ``F`` (:func:`idas`) from rest at q0: (q (N, n) on F's grid, IDAS's statistics, (wall, CPU) s).

    Raises RuntimeError naming the time reached and the step size there if IDAS fails."""
    n = system.n
    a0 = consistent_acceleration(system, q0, np.zeros(n), p)
    t0 = np.array([time.perf_counter(), time.process_time()])
    try:
        out = F(x0=np.concatenate([q0, np.zeros(n)]), z0=a0, p=p)
    except RuntimeError as failure:
        stats = F.stats()
        raise RuntimeError(f"IDAS failed at t = {stats.get('tcur')} s, step {stats.get('hcur')} s: {failure}") from failure
    elapsed = np.array([time.perf_counter(), time.process_time()]) - t0
    return np.asarray(out["xf"])[:n].T, F.stats(), elapsed


# -- ROSS, in its own venv ----------------------------------------------------------------------
ROSS_STEPS = (2e-6, 1e-6, 5e-7, 2.5e-7)  # s: ROSS's Newmark steps tried over the window, largest first (4e-6 blows up)


def run_ross(ross_python, rpm, steps, t_end):
    """ROSS's runs (benchmarks/ross_transient.py in ``ross_python``): (dict with the map check, ROSS's κ, and per
    step (t, disc v/w, (wall, CPU) s, status, s in the callback), None), or (None, why not) if ROSS is not there."""
    import subprocess

    if not ross_python or not os.path.exists(ross_python):
        return None, f"ROSS not installed (no python at ROSS_PYTHON / --ross-python: {ross_python!r})"
    probe = subprocess.run([ross_python, "-c", "import ross, rotorgen"], capture_output=True, text=True)
    if probe.returncode:
        return None, f"ROSS not installed with rotorgen in {ross_python}: {probe.stderr.strip().splitlines()[-1]}"
    with tempfile.TemporaryDirectory(prefix="ross-") as folder:
        out = os.path.join(folder, "ross.npz")
        command = [ross_python, os.path.join(os.path.dirname(os.path.abspath(__file__)), "ross_transient.py"),
                   "--rpm", str(rpm), "--t-end", str(t_end), "--out", out, "--dt", *(str(dt) for dt in steps)]
        subprocess.run(command, check=True, capture_output=True, text=True)
        data = dict(np.load(out))
    runs = [(data[f"t{k}"], data[f"q{k}"], data[f"wall{k}"], str(data[f"status{k}"]), float(data[f"callback{k}"]))
            for k in range(len(steps))]
    return {"check": str(data["check"]), "kappa": float(data["kappa"]), "q0_difference": float(data["q0_difference"]),
            "runs": dict(zip(steps, runs))}, None


# -- one case -----------------------------------------------------------------------------------
def loosest(settings, error_of, target):
    """The first of ``settings`` (loosest first) whose ``error_of(setting)`` is at most ``target``, and that error;
    the last setting and its error if none is."""
    for setting in settings:
        err = error_of(setting)
        if err <= target:
            return setting, err
    return setting, err


def median_times(ts):
    wall, cpu = np.array(ts).T
    return dict(wall=float(np.median(wall)), cpu=float(np.median(cpu)), wall_all=list(wall))


def case(name, rotor, rpm, ross_python, primary):
    """Everything printed for one case (dict); ``primary``: also ROSS and IDAS's whole-second sweep (the issue's case)."""
    # transient_speed.py holds the models, the reference, the error measure and rotorgen's and Radau's runs; imported
    # here so that the IDAS set-up above can be imported (and tested) without rotorgen's transient internals.
    import transient_speed as base
    from rotorgen.runtime.system.system import System

    speed = rpm * base.RPM
    system = System(rotor)
    dofs = base.disc_dofs(rotor)
    q0 = system.static_equilibrium(speed)
    p = [speed, 0.0]
    W = base.WINDOW[rpm]
    window = (0.0, W)
    fine, _ = base.run_rotorgen(system, base.REFERENCE_H, speed, q0, t_end=W, block_size=2000)
    t_ref, q_ref = fine.t, fine.q[:, dofs]
    scale = np.maximum(np.abs(np.hstack([fine.q, fine.qd, fine.qdd])).max(axis=0), 1e-12)  # (3n,)
    err_of = lambda t, q: base.error(t, q, t_ref, q_ref, window)  # noqa: E731
    out = dict(name=name, rpm=rpm, n=system.n, window=W)

    # rotorgen, as transient_speed.py: the largest step with window error <= TARGET_ERROR, each scheme
    runs = {}

    def rotorgen_error(scheme, h):
        kw = {"rtol": base.SDIRK_RTOL} if scheme == "sdirk" else {}
        tr, elapsed = base.run_rotorgen(system, h, speed, q0, scheme=scheme, **kw)
        runs[scheme, h] = (tr, elapsed)
        return err_of(tr.t, tr.q[:, dofs]) if tr.status == "completed" else np.inf

    h, err_nm = loosest(base.H_CANDIDATES[rpm], lambda h: rotorgen_error("newmark", h), base.TARGET_ERROR)
    h_sd, err_sd = loosest(base.SDIRK_H_CANDIDATES[rpm], lambda h: rotorgen_error("sdirk", h), base.TARGET_ERROR)
    out.update(h=h, err_newmark=err_nm, h_sdirk=h_sd, err_sdirk=err_sd, steps_newmark=runs["newmark", h][0].steps,
               steps_sdirk=runs["sdirk", h_sd][0].steps)
    targets = {"newmark": err_nm, "sdirk": err_sd}

    # IDAS over the window, every variant, the whole ladder (memoised: each setting runs once)
    grid = np.arange(1, int(round(W / GRID)) + 1) * GRID
    idas_window = {}

    def idas_error(variant, tol):
        if (variant, tol) not in idas_window:
            F = idas(system, grid, tol, scale, **IDAS_VARIANTS[variant])
            Q, stats, elapsed = run_idas(F, system, q0, p)
            err = err_of(np.concatenate([[0.0], grid]), np.vstack([q0, Q])[:, dofs])
            idas_window[variant, tol] = dict(error=err, wall=elapsed[0], **{k: stats[k] for k in IDAS_STATISTICS})
        return idas_window[variant, tol]["error"]

    for variant in IDAS_VARIANTS:
        for tol in IDAS_CANDIDATES:
            idas_error(variant, tol)
    out["idas_window"] = idas_window
    chosen = {(variant, scheme): loosest(IDAS_CANDIDATES, lambda tol: idas_error(variant, tol), target)
              for variant in IDAS_VARIANTS for scheme, target in targets.items()}
    out["idas_chosen"] = chosen

    # Radau at the same targets (transient_speed's runs), memoised
    radau_window = {}
    model = base.NumpyModel(system, speed)

    def radau_error(rtol):
        if rtol not in radau_window:
            sol, _ = base.run_radau(model, q0, rtol, scale[: 2 * system.n], t_end=W)
            radau_window[rtol] = err_of(sol.t, sol.y[dofs].T)
        return radau_window[rtol]

    radau_chosen = {scheme: loosest(base.RTOL_CANDIDATES, radau_error, target) for scheme, target in targets.items()}
    out["radau_chosen"] = radau_chosen

    # ROSS over the window at each step; its error against rotorgen's reference and against its own finest run
    ross, out["ross_reason"] = run_ross(ross_python, rpm, ROSS_STEPS, W) if primary else (None, "ROSS: run at 1000 rpm, 4 elements only")
    if ross is not None:
        # ROSS's error against rotorgen's reference of the same model: rotorgen given ROSS's κ (ross_transient.py)
        from ross_transient import with_kappa

        same = System(with_kappa(rotor, ross["kappa"]))
        ref_ross, _ = base.run_rotorgen(same, base.REFERENCE_H, speed, same.static_equilibrium(speed), t_end=W, block_size=2000)
        t_fine, q_fine, *_ = ross["runs"][ROSS_STEPS[-1]]
        for dt, (t, q, wall, status, callback) in ross["runs"].items():
            ok = status == "completed" and np.abs(q).max() < 1e-2  # else blown up: the explicit Hertz force
            ross["runs"][dt] = dict(error=base.error(t, q, ref_ross.t, ref_ross.q[:, dofs], window) if ok else np.inf,
                                    wall=float(wall[0]), cpu=float(wall[1]), steps=int(round(W / dt)), callback=callback,
                                    status=status if ok or status != "completed" else "diverged (|q| > 1 cm)",
                                    to_finest=base.error(t, q, t_fine, q_fine, window) if ok else np.inf)
        out["ross"] = ross
        out["ross_chosen"] = {scheme: loosest(ROSS_STEPS, lambda dt: ross["runs"][dt]["error"], target)
                              for scheme, target in targets.items()}

    # The whole second at the sweep's decades (default IDAS): the figure
    timed_grid = np.arange(1, int(round(base.T_END / GRID_TIMED)) + 1) * GRID_TIMED
    if primary:
        second = {}
        for tol in IDAS_TOLERANCES:
            _, stats, elapsed = run_idas(idas(system, timed_grid, tol, scale), system, q0, p)
            second[tol] = dict(wall=elapsed[0], **{k: stats[k] for k in IDAS_STATISTICS})
        out["idas_second"] = second

    # Timed rounds over the whole second, interleaved: rotorgen's two schemes, IDAS (each variant at each chosen
    # tolerance), Radau at its chosen rtols
    idas_timed = {key: idas(system, timed_grid, tol, scale, **IDAS_VARIANTS[key[0]])
                  for key, tol in {(v, tol): tol for (v, _), (tol, _) in chosen.items()}.items()}
    rtols = sorted({r for r, _ in radau_chosen.values()}, reverse=True)
    times = {"newmark": [], "sdirk": [], **{("idas",) + key: [] for key in idas_timed}, **{("radau", r): [] for r in rtols}}
    idas_stats = {}
    for _ in range(ROUNDS):
        for _ in range(REPEATS):
            times["newmark"].append(base.run_rotorgen(system, h, speed, q0)[1])
        for _ in range(REPEATS):
            times["sdirk"].append(base.run_rotorgen(system, h_sd, speed, q0, scheme="sdirk", rtol=base.SDIRK_RTOL)[1])
        for key, F in idas_timed.items():
            _, stats, elapsed = run_idas(F, system, q0, p)
            times[("idas",) + key].append(elapsed)
            idas_stats[key] = {k: stats[k] for k in IDAS_STATISTICS}
        for r in rtols:
            times[("radau", r)].append(base.run_radau(model, q0, r, scale[: 2 * system.n])[1])
    out["timed"] = {k: median_times(v) for k, v in times.items()}
    out["idas_second_stats"] = idas_stats
    return out


# -- why IDAS takes so many steps ---------------------------------------------------------------
def why_steps(rotor, rpm, tolerances=(1e-2, 1e-3, 1e-4)):
    """IDAS's steps over the window for the rotor as benchmarked, with its ball bearings replaced by linear ones
    (their ``linear_stiffness``), and both with light shaft damping (β = 1e-6 s); and the highest natural
    frequencies of the linear-bearing rotor (rad/s): is it the Hertz contact or the undamped high modes?"""
    import dataclasses

    import transient_speed as base
    from rotorgen.runtime.forces.linear_bearing import LinearBearing
    from rotorgen.runtime.model.rotor import Damping
    from rotorgen.runtime.system.system import System

    speed = rpm * base.RPM
    W = base.WINDOW[rpm]
    linear = dataclasses.replace(rotor, bearings=tuple(LinearBearing(b.node, b.linear_stiffness * np.eye(2), np.zeros((2, 2)))
                                                       for b in rotor.bearings))
    s = System(linear)
    n = s.n
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(s.M, s.K), -np.linalg.solve(s.M, s.C + speed * s.G)]])
    omega = np.sort(np.abs(np.linalg.eigvals(A).imag))[::-2]
    print(f"\n== why: highest natural frequencies with linear bearings at {rpm} rpm: {np.round(omega[:4]).tolist()} rad/s "
          f"(period of the highest {2 * np.pi / omega[0] * 1e6:.0f} µs); IDAS's steps over [0, {W}] s (steps, error-test "
          f"fails, mean step µs) at tol {', '.join(f'{t:g}' for t in tolerances)}:")
    damped = Damping(beta=1e-6)
    for name, rot in (("ball bearings (benchmarked)", rotor), ("linear bearings", linear),
                      ("ball bearings, β = 1e-6 s", dataclasses.replace(rotor, damping=damped)),
                      ("linear bearings, β = 1e-6 s", dataclasses.replace(linear, damping=damped))):
        system = System(rot)
        q0 = system.static_equilibrium(speed)
        fine, _ = base.run_rotorgen(system, base.REFERENCE_H, speed, q0, t_end=W, block_size=2000)
        scale = np.maximum(np.abs(np.hstack([fine.q, fine.qd, fine.qdd])).max(axis=0), 1e-12)
        grid = np.arange(1, int(round(W / GRID)) + 1) * GRID
        row = []
        for tol in tolerances:
            _, stats, _ = run_idas(idas(system, grid, tol, scale), system, q0, [speed, 0.0])
            row.append(f"{stats['nsteps']}, {stats['netfails']}, {W / stats['nsteps'] * 1e6:.1f}")
        print(f"   {name:30s} " + "; ".join(row), flush=True)


# -- the report ---------------------------------------------------------------------------------
def report(r):
    tm = r["timed"]
    nm, sd = tm["newmark"], tm["sdirk"]
    print(f"\n== {r['name']}, {r['rpm']} rpm (n = {r['n']}); error over [0, {r['window']}] s")
    print(f"   rotorgen Newmark h = {r['h']:g} s: error {r['err_newmark']:.1e}, median {nm['wall']:.3f} s (CPU {nm['cpu']:.3f} s) "
          f"for 1 s, {r['steps_newmark']} steps")
    print(f"   rotorgen SDIRK   h = {r['h_sdirk']:g} s: error {r['err_sdirk']:.1e}, median {sd['wall']:.3f} s (CPU {sd['cpu']:.3f} s) "
          f"for 1 s, {r['steps_sdirk']} steps")
    print("   IDAS over the window (tol: error, steps, Newton iterations, error-test fails, Newton-convergence fails, "
          "Jacobian set-ups, wall s):")
    for variant in IDAS_VARIANTS:  # the default on the whole ladder (where its error crosses rotorgen's), the others at the decades
        for tol in IDAS_CANDIDATES if variant == "default" else IDAS_TOLERANCES:
            w = r["idas_window"][variant, tol]
            print(f"     {variant:18s} {tol:7.1e}: {w['error']:.1e}, {w['nsteps']}, {w['nniters']}, {w['netfails']}, "
                  f"{w['nncfails']}, {w['nlinsetups']}, {w['wall']:.2f}")
    if "idas_second" in r:
        print("   IDAS (default) over the whole second (tol: steps, Newton iterations, error-test fails, Newton-convergence "
              "fails, Jacobian set-ups, wall s):")
        for tol, s in r["idas_second"].items():
            print(f"     {tol:7.0e}: {s['nsteps']}, {s['nniters']}, {s['netfails']}, {s['nncfails']}, {s['nlinsetups']}, "
                  f"{s['wall']:.2f}")
    print("   equal accuracy (the loosest setting with window error at most rotorgen's), timed over 1 s:")
    for scheme, rg in (("newmark", nm), ("sdirk", sd)):
        for variant in IDAS_VARIANTS:
            tol, err = r["idas_chosen"][variant, scheme]
            t = tm[("idas", variant, tol)]
            s = r["idas_second_stats"][variant, tol]
            print(f"     vs {scheme:7s}: IDAS {variant:18s} tol {tol:.2g}: error {err:.1e}, {s['nsteps']} steps, "
                  f"{s['nniters']} Newton, {s['netfails']} error-test fails; median {t['wall']:.2f} s (CPU {t['cpu']:.2f} s) "
                  f"-> {t['wall'] / rg['wall']:.0f}× rotorgen (CPU {t['cpu'] / rg['cpu']:.0f}×)")
        rtol, err = r["radau_chosen"][scheme]
        t = tm[("radau", rtol)]
        print(f"     vs {scheme:7s}: Radau rtol {rtol:g}: error {err:.1e}; median {t['wall']:.2f} s (CPU {t['cpu']:.2f} s) -> "
              f"{t['wall'] / rg['wall']:.0f}× rotorgen (CPU {t['cpu'] / rg['cpu']:.0f}×)")
    if "ross" not in r:
        print(f"   {r['ross_reason']}")
        return
    ro = r["ross"]
    print(f"   ROSS: its lateral M, K, G against rotorgen's (largest difference / largest entry) {ro['check']}; ROSS's κ "
          f"{ro['kappa']:.6f}; its static equilibrium against rotorgen's {ro['q0_difference']:.1e}")
    print("   ROSS Newmark over the window (dt: error against rotorgen's reference with ROSS's κ, against ROSS's finest "
          "step, steps, wall s, µs/step, of which in the force callback):")
    for dt, run in ro["runs"].items():
        print(f"     {dt:7.1e}: {run['error']:.1e}, {run['to_finest']:.1e}, {run['steps']}, {run['wall']:.2f}, "
              f"{run['wall'] / run['steps'] * 1e6:.0f}, {run['callback'] / run['steps'] * 1e6:.0f}; {run['status']}")
    for scheme, rg in (("newmark", nm), ("sdirk", sd)):
        dt, err = r["ross_chosen"][scheme]
        run = ro["runs"][dt]
        whole, whole_cpu = run["wall"] / r["window"], run["cpu"] / r["window"]  # 1 s at the window's cost a second
        print(f"     vs {scheme:7s}: ROSS dt {dt:g}: error {err:.1e}; 1 s ≈ {whole:.0f} s (CPU {whole_cpu:.0f} s; the window's "
              f"{run['wall']:.1f} s × {1 / r['window']:.0f}) -> ≈ {whole / rg['wall']:.0f}× rotorgen (CPU "
              f"{whole_cpu / rg['cpu']:.0f}×)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ross-python", default=os.environ.get("ROSS_PYTHON"),
                        help="python of a venv with ross-rotordynamics (and rotorgen); default $ROSS_PYTHON")
    parser.add_argument("--all", action="store_true", help="also 15,000 rpm and 16 elements (IDAS and Radau only)")
    parser.add_argument("--why", action="store_true",
                        help="only IDAS's steps with linear bearings and with shaft damping (about a minute)")
    args = parser.parse_args()
    os.environ["ROTORGEN_CACHE"] = tempfile.mkdtemp(prefix="rotorgen-bench-cache-")
    import transient_speed as base
    from rotorgen.runtime.cli.common import bundled_example
    from rotorgen.runtime.model.toml_io import load

    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} cores); "
          f"CasADi {ca.__version__}")
    rotor = load(bundled_example())
    if args.why:
        return why_steps(rotor, 1000)
    cases = [("turbocharger, 4 elements", rotor, 1000, True)]
    if args.all:
        cases += [("turbocharger, 4 elements", rotor, 15000, False), ("turbocharger, 16 elements", base.refined(rotor, 4), 1000, False)]
    for name, rot, rpm, primary in cases:
        report(case(name, rot, rpm, args.ross_python, primary))
        print(f"   load average now: {' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)


if __name__ == "__main__":
    main()
