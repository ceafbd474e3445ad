"""The nonlinear transient of the paper's turbocharger: a second method, its spectral lines, its events."""

import dataclasses

import numpy as np
import pytest
import scipy.integrate

from rotorgen.runtime.transient import integrate
from rotorgen.runtime.cli.common import bundled_example
from rotorgen.runtime.model.toml_io import load
from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient.post import poincare, spectrum
from rotorgen.runtime.transient.stepper import Stepper

RPM = 30 / np.pi
SPEED = 1000 / RPM  # the paper's 1000 rpm


@pytest.fixture(scope="module")
def rotor():
    return load(bundled_example())


@pytest.fixture(scope="module")
def system(rotor):
    return System(rotor)


def rhs_for_radau(system, speed):
    """ż = (q̇, q̈) with q̈ from r(q, q̇, q̈, t) = 0 (affine in q̈; the seal's mass depends on q), and its
    Jacobian, by CasADi's AD of the same residual: (rhs(t, z), jac(t, z)) for solve_ivp.  The right-hand side,
    called some 50,000 times, goes through a BufferedCall (the same function, without DM conversions)."""
    import casadi as ca

    from rotorgen.runtime.compile import BufferedCall

    n, p = system.n, ca.DM([speed, 0.0])
    z, t = ca.SX.sym("z", 2 * n), ca.SX.sym("t")
    q, v, a = z[:n], z[n:], ca.SX.sym("a", n)
    r = system.residual(q, v, a, t, p)
    J = ca.substitute(ca.jacobian(r, a), a, ca.DM.zeros(n))
    acc = ca.solve(J, -ca.substitute(r, a, ca.DM.zeros(n)))
    f = ca.vertcat(v, acc)
    F = BufferedCall(ca.Function("rhs", [t, z], [f], ["t", "z"], ["zdot"]))
    Jf = ca.Function("rhs_jac", [t, z], [ca.jacobian(f, z)], ["t", "z"], ["zdot_z"])
    return (lambda t, z: F(t, z)[0].ravel()), (lambda t, z: np.asarray(Jf(t, z)))


@pytest.fixture(scope="module")
def radau_10ms(system):
    """solve_ivp's Radau IIA (order 5, rtol 1e-8) over 10 ms from the static equilibrium at 1000 rpm.  Its end
    state at the discs is within 3e-12 of the disc swing of the run at rtol 1e-10 (measured; three times the steps),
    far below the 1e-4 of the swing that the test allows and the 4e-8 by which Newmark differs from it."""
    q0 = system.static_equilibrium(SPEED)
    rhs, jac = rhs_for_radau(system, SPEED)
    ref = scipy.integrate.solve_ivp(rhs, (0, 0.01), np.concatenate([q0, np.zeros(system.n)]),
                                    method="Radau", rtol=1e-8, atol=1e-14, dense_output=True, jac=jac)
    assert ref.success
    return q0, ref


@pytest.mark.parametrize("name, h", [("newmark", 1e-6), ("sdirk", 5e-5)])
def test_agrees_with_scipy_radau_on_the_nonlinear_turbocharger(system, radau_10ms, name, h):
    """Newmark at a fine step, and SDIRK4 at a 50 times longer one, against solve_ivp's Radau IIA over 10 ms
    from equilibrium: independent integrations of the same equations (seal, Hertz contacts, unbalance, gravity)."""
    q0, ref = radau_10ms
    t_end = 0.01
    # (SDIRK's 200 steps in CasADi's virtual machine: quicker than compiling its five-stage block)
    tr = integrate.run(system, integrate.Scheme(name), h=h, t_end=t_end, speed=SPEED, q0=q0, block_size=1000 if h < 1e-5 else 200,
                       compile=name != "sdirk")
    assert tr.status == "completed"
    z_ref = ref.sol(tr.t[-1])[: system.n]
    for node in (2, 4):  # the discs
        for dof in ("v", "w"):
            i = system.rotor.dof(node, dof)
            swing = np.ptp(tr.q[:, i])
            assert abs(tr.q[-1, i] - z_ref[i]) < 1e-4 * swing, (node, dof)


def test_sdirk_and_newmark_converge_to_the_same_trajectory(system):
    """Over the first 20 ms at 1000 rpm SDIRK4 at h = 0.1 ms and Newmark at h = 5 µs (errors about 1e-5 and
    1e-6 of the disc orbit, benchmarks/RESULTS_transient.md) agree to 1e-4 of the orbit at every SDIRK
    step, while Newmark at SDIRK's step is far off (its error there is 5e-4 over 50 ms)."""
    q0 = system.static_equilibrium(SPEED)
    kw = dict(t_end=0.02, speed=SPEED, q0=q0, block_size=200, compile=False)  # short runs: the virtual machine
    sdirk = integrate.run(system, integrate.Scheme("sdirk"), h=1e-4, **kw)
    fine = integrate.run(system, integrate.Scheme("newmark"), h=5e-6, **kw)
    coarse = integrate.run(system, integrate.Scheme("newmark"), h=1e-4, **kw)
    assert sdirk.status == fine.status == coarse.status == "completed"
    for i in (system.rotor.dof(node, dof) for node in (2, 4) for dof in ("v", "w")):
        swing = np.ptp(fine.q[:, i])
        assert np.abs(sdirk.q[:, i] - fine.q[::20, i]).max() < 1e-4 * swing
        assert np.abs(coarse.q[:, i] - fine.q[::20, i]).max() > 3 * np.abs(sdirk.q[:, i] - fine.q[::20, i]).max()


def test_varying_compliance_is_a_spectral_line_of_the_balanced_rotor(rotor):
    """A balanced rotor on ball bearings under gravity vibrates at the ball-pass rate N_b ω_cage
    = N_b r_i/(r_i + R) f_Ω (the varying-compliance frequency; Sunnersjö 1978, J. Sound Vib. 58;
    Fukata et al. 1985): 8 × 0.031/0.080 × 1000/60 Hz = 51.67 Hz for the paper's bearing.  CasADi's virtual
    machine, not compiled C (checked by the other runs here): on a cold cache the compile of this balanced rotor's
    stepper costs several times the 40,000 steps themselves, whose spectrum is the same to the digits printed."""
    balanced = System(dataclasses.replace(rotor, unbalances=()))
    tr = integrate.run(balanced, integrate.Scheme("houbolt"), h=1e-4, t_end=4.0, speed=SPEED,
                       q0=balanced.static_equilibrium(SPEED), compile=False)
    assert tr.status == "completed"
    expected = 8 * 0.031 / (0.031 + 0.049) * 1000 / 60
    s = spectrum(tr, node=1, dof="v", skip=0.5)
    peak = s.frequency_hz[1:][np.argmax(s.amplitude[1:])]
    assert abs(peak - expected) <= s.resolution_hz
    assert s.lines["N_b·cage (node 1)"] == pytest.approx(expected, rel=1e-12)


def test_the_paper_case_settles_to_a_bounded_orbit(system):
    """At 1000 rpm with e = 1 mm the rotor settles: its orbit in the third second repeats the second's."""
    tr = integrate.run(system, integrate.Scheme("houbolt"), h=1e-4, t_end=3.0, speed=SPEED,
                       q0=system.static_equilibrium(SPEED))
    assert tr.status == "completed"
    turbine = tr.dof(4, "v")
    second, third = turbine[(tr.t >= 1) & (tr.t < 2)], turbine[tr.t >= 2]
    assert np.ptp(third) == pytest.approx(np.ptp(second), rel=0.02)
    assert np.all(np.isfinite(tr.q))
    p = poincare(tr, 4, skip=0.5)
    assert len(p.t) == pytest.approx(1.5 * 1000 / 60, abs=1)


def test_reaching_the_seal_clearance_stops_the_run_with_time_node_and_eccentricity(system):
    """The seal force (1 − e²)^(−n) keeps a continuous orbit off the wall; a step that crosses e = 1 is an
    event: the rotor thrown at the seal wall (e = 0.98, 5 m/s outwards) stops the run at once, with a
    message naming the time, the node and the eccentricity, and the history before it kept."""
    q0, v0 = system.static_equilibrium(SPEED), np.zeros(system.n)
    seal = system.rotor.seals[0]
    q0[4 * seal.node : 4 * seal.node + 2] = (-0.98 * seal.clearance, 0.0)
    v0[4 * seal.node] = -5.0
    tr = integrate.run(system, integrate.Scheme("newmark"), h=1e-4, t_end=0.1, speed=SPEED, q0=q0, v0=v0)
    assert tr.status == "stopped"
    assert "seal clearance at node 2" in tr.message and "eccentricity e = 0.98" in tr.message and "t = 0.0001 s" in tr.message
    assert len(tr.t) == 1 and np.all(np.isfinite(tr.q))


def test_a_transient_evaluates_nothing_where_it_is_undefined_and_still_reports_a_seal_at_its_wall(system, tmp_path, capfd):
    """`rotorgen transient` printed CasADi's "static:g failed: NaN detected for output r": the static equilibrium's
    Newton stepped past the seal's clearance, where (1 − e²)^(−n) is undefined.  Its steps now stay inside; the
    C-level stderr of a short run holds no CasADi warning.  A genuine crossing (the rotor thrown at the seal wall)
    is still the project's own event, now also in Houbolt's Newmark start, which was not checked."""
    from rotorgen.runtime.cli.main import main

    assert main(["transient", "--t-end", "0.002", "--no-plots", "--out", str(tmp_path)]) == 0
    out, err = capfd.readouterr()
    assert "houbolt, h = 0.0001 s: completed after 20 steps" in out and "NaN detected" not in err and "CasADi" not in err
    q0, v0 = system.static_equilibrium(SPEED), np.zeros(system.n)
    seal = system.rotor.seals[0]
    q0[4 * seal.node : 4 * seal.node + 2] = (-0.98 * seal.clearance, 0.0)
    v0[4 * seal.node] = -5.0
    tr = integrate.run(system, integrate.Scheme("houbolt"), h=1e-4, t_end=0.01, speed=SPEED, q0=q0, v0=v0)
    assert tr.status == "stopped" and "seal clearance at node 2" in tr.message and "t = 0.0001 s" in tr.message
    assert len(tr.t) == 1 and np.all(np.isfinite(tr.qd))
    assert "NaN detected" not in capfd.readouterr().err


def test_a_whirl_growing_into_the_seal_within_one_step_is_named_as_the_seal_not_as_a_non_finite_node(system):
    """At 22,343 rpm the unbalance drives the seal node from the static equilibrium towards its wall (with steps of
    50 or 25 µs it settles at e ≈ 0.97, held off by the seal force (1 − e²)^(−n)); with 0.1 ms steps the orbit
    grows from 50 to 380 µm of the 500 µm clearance in four steps and the fifth crosses e = 1, where the seal force
    is undefined.  The run said "the displacement became non-finite at node 0 (v)"; it names
    the seal, as a check independent of the message shows: the last recorded state's Taylor step
    q + h q̇ (+ h²/2 q̈ ≥ 0 along the growth) takes the seal node past 0.9 of the clearance, while q itself is
    below it."""
    speed = 22343.0 * 2 * np.pi / 60
    h = 1e-4
    tr = integrate.run(system, integrate.Scheme("newmark"), h=h, t_end=2e-3, speed=speed,
                       q0=system.static_equilibrium(speed), compile=False)
    seal = system.rotor.seals[0]
    i = slice(4 * seal.node, 4 * seal.node + 2)
    e = np.hypot(*tr.q[-1, i]) / seal.clearance
    ahead = np.hypot(*(tr.q[-1, i] + h * tr.qd[-1, i])) / seal.clearance
    assert tr.status == "stopped" and e < 0.9 <= ahead
    assert f"seal clearance at node {seal.node}" in tr.message and f"eccentricity e = {e:.4f}" in tr.message
    assert "heading for e =" in tr.message and "non-finite" not in tr.message and "a smaller step" in tr.message


def test_a_history_beyond_memory_is_refused_by_the_command_before_it_runs(tmp_path, capfd):
    """--t-end 1e5 --step 1e-6: 1e11 steps, tens of TB; exit 2 at once with the figure (no step compiled, no file)."""
    import time

    from rotorgen.runtime.cli.main import main

    start = time.perf_counter()
    assert main(["transient", "--t-end", "1e5", "--step", "1e-6", "--no-plots", "--out", str(tmp_path)]) == 2
    assert time.perf_counter() - start < 5
    err = capfd.readouterr().err
    # every 10th step kept (the default --output-every): (1e10 + 1 kept rows + 500 of a block) × 3 × 20 coordinates
    # × 8 bytes + 1e11 iterations × 4 bytes = 4.8e12 + 0.4e12 = 5.2e12
    assert "the history would need 5.2 TB" in err and "available ~" in err and "--t-end" in err
    assert not (tmp_path / "transient.nc").exists()


def test_a_ball_passing_its_bearings_max_deflection_stops_the_run_with_time_node_ball_and_deflection(rotor, system):
    """The bearing's limit: with max_deflection = 15 µm at the turbine-side bearing (its balls reach 20.7 µm in the
    first 50 ms at 1000 rpm without it) the run stops at the first step whose end has a ball beyond 15 µm, by
    Eqs. 16–17 evaluated here in NumPy on the kept history: below the limit at every earlier step, above it at
    the stopping one (computed again from the unlimited run, which is the same trajectory up to there)."""
    from rotorgen.runtime.forces.ball_bearing import cage_ratio
    from rotorgen.runtime.forces.ball_bearing import BallBearing

    limit = 15e-6
    bearings = tuple(dataclasses.replace(b, max_deflection=limit) if isinstance(b, BallBearing) and b.node == 3 else b
                     for b in rotor.bearings)
    limited = System(dataclasses.replace(rotor, bearings=bearings))
    q0 = system.static_equilibrium(SPEED)
    kw = dict(h=1e-4, t_end=0.05, speed=SPEED, q0=q0, compile=False, block_size=100)
    tr = integrate.run(limited, integrate.Scheme("newmark"), **kw)
    free = integrate.run(system, integrate.Scheme("newmark"), **kw)
    b = next(x for x in bearings if isinstance(x, BallBearing) and x.node == 3)

    def deflection(q, t):
        theta = cage_ratio(b) * SPEED * t + 2 * np.pi * np.arange(b.n_balls) / b.n_balls
        return np.max(q[4 * b.node + 1] * np.cos(theta) + q[4 * b.node] * np.sin(theta) - b.clearance)

    assert tr.status == "stopped" and free.status == "completed"
    k = len(tr.t)  # the stopping step is step k (kept: steps 0 .. k − 1)
    assert all(deflection(q, t) < limit for q, t in zip(tr.q, tr.t))
    np.testing.assert_array_equal(tr.q, free.q[:k])
    d = deflection(free.q[k], free.t[k])
    assert d > limit
    assert f"t = {free.t[k]:.6g} s" in tr.message and "ball bearing 'bearing 2' at node 3" in tr.message
    assert f"δ = {d * 1e6:.4g} µm" in tr.message and "max_deflection 15 µm" in tr.message


def test_newton_failure_is_reported_with_time_and_residual(system):
    """One Newton iteration per step cannot follow the Hertz contacts: the run says so and where."""
    tr = integrate.run(system, integrate.Scheme("newmark"), h=1e-3, t_end=0.5, speed=SPEED, newton_iterations=1)
    assert tr.status == "stopped"
    assert "Newton did not converge" in tr.message and "t = " in tr.message and "N above the tolerance" in tr.message


def step_jacobian(system, q, v, a, t, p, c_v, c_a):
    """dR/dq of the Newmark step's residual R(q) = r(q, v(q), a(q), t) with v' = c_v, a' = c_a (AD of r)."""
    jac = system.residual_jacobians()
    return sum(c * np.asarray(jac[f"residual_jac_{w}"](q, v, a, t, p)) for w, c in (("q", 1.0), ("qd", c_v), ("qdd", c_a)))


def test_adaptive_newton_gives_the_fixed_iteration_trajectory(system):
    """A step that stops iterating once its residual meets the tolerance lands where four iterations land,
    to the Newton tolerance: both satisfy R(q) = ρ with ‖ρ‖ at most the tolerance, so, to first order in
    their (femtometre) difference, ‖q_adaptive − q_4‖ ≤ ‖J⁻¹‖ (‖ρ_adaptive‖ + ‖ρ_4‖), J = dR/dq.  Checked
    step by step from the same states; then over 50 ms of trajectory, where such differences can grow
    about tenfold every 30 ms on this rotor (benchmarks/RESULTS_transient.md): 500 steps × 1e-15 m × 10^(5/3)
    is 2e-11 m, 2e-6 of the disc orbit, so a difference above 1e-5 of it would not be Newton's tolerance."""
    h, p = 1e-4, np.array([SPEED, 0.0])
    q0 = system.static_equilibrium(SPEED)
    # (the steppers' single steps are CasADi functions, not compiled: their one-step blocks are not used)
    adaptive = Stepper(system, integrate.Scheme("newmark"), h, p, newton_iterations=4, block_size=1, first_check=1,
                       compile=False)
    fixed = Stepper(system, integrate.Scheme("newmark"), h, p, newton_iterations=4, block_size=1, first_check=4,
                    compile=False)
    tr = integrate.run(system, integrate.Scheme("newmark"), h=h, t_end=0.05, speed=SPEED, q0=q0)
    four = integrate.run(system, integrate.Scheme("newmark"), h=h, t_end=0.05, speed=SPEED, q0=q0, first_check=4,
                         compile=False)  # 500 steps: the virtual machine rather than a block compiled for them
    assert tr.status == four.status == "completed" and set(four.iterations) == {4} and tr.iterations.max() < 4
    c_v, c_a = integrate.Scheme("newmark").coefficients(h)
    n = system.n
    for k in range(0, 500, 25):
        q, v, a = tr.q[k], tr.qd[k], tr.qdd[k]
        A = adaptive.initial_linearization(adaptive.scheme, q, v, a, k * h, np.zeros((1, 1)))
        t_row = np.array([[k * h]])
        (Xa, da, _), (Xf, df, _) = (s.advance(s.step, np.concatenate([q, v, a]), A, t_row, tr.tolerance) for s in (adaptive, fixed))
        Xa, Xf = Xa.ravel(), Xf.ravel()
        assert df[3, 0] == 4 and da[3, 0] <= 3
        residuals = [np.abs(np.asarray(system.residual(X[:n], X[n : 2 * n], X[2 * n :], (k + 1) * h, p))).max() for X in (Xa, Xf)]
        J = step_jacobian(system, Xf[:n], Xf[n : 2 * n], Xf[2 * n :], (k + 1) * h, p, c_v, c_a)
        bound = np.abs(np.linalg.inv(J)).sum(axis=1).max() * sum(residuals)
        assert np.abs(Xa[:n] - Xf[:n]).max() <= bound, (k, np.abs(Xa[:n] - Xf[:n]).max(), bound)
    for node in (2, 4):
        for dof in ("v", "w"):
            i = system.rotor.dof(node, dof)
            assert np.abs(tr.q[:, i] - four.q[:, i]).max() < 1e-5 * np.ptp(four.q[:, i]), (node, dof)


def test_a_block_whose_step_needs_more_iterations_is_redone_and_reported(system):
    """At h = 0.1 ms a few steps in a hundred need three Newton iterations: with at most two, their block is
    redone with three times as many (counted in ``retries``, the steps' counts in ``iterations``), and the
    run is the one with at most six (every other step converges within two either way), to round-off."""
    q0 = system.static_equilibrium(SPEED)
    # the virtual machine: each iteration limit and first check would compile a block of its own for 2000 steps
    kw = dict(h=1e-4, t_end=0.2, speed=SPEED, q0=q0, block_size=100, compile=False)
    tr = integrate.run(system, integrate.Scheme("newmark"), newton_iterations=2, **kw)
    six = integrate.run(system, integrate.Scheme("newmark"), newton_iterations=6, **kw)
    assert tr.status == six.status == "completed" and tr.retries >= 1 and six.retries == 0
    assert tr.iterations.max() == six.iterations.max() >= 3 and np.array_equal(tr.iterations, six.iterations)
    np.testing.assert_allclose(tr.q, six.q, rtol=0, atol=1e-12 * np.abs(six.q).max())


def test_the_default_iteration_limit_takes_the_steps_that_need_five_in_the_block(system):
    """At 15,000 rpm and h = 0.1 ms some steps of the turbocharger need five Newton iterations (the 7th, of the
    first 100): the default limit (12) takes them inside the block, none redone; with the earlier default 4 their
    blocks are redone, to the same trajectory (the redo is the same step with more iterations allowed)."""
    speed = 15000 * np.pi / 30
    kw = dict(h=1e-4, t_end=0.01, speed=speed, q0=system.static_equilibrium(speed), block_size=100, compile=False)
    default, four = (integrate.run(system, integrate.Scheme("newmark"), newton_iterations=k, **kw) for k in (None, 4))
    assert default.status == four.status == "completed" and default.iterations.max() >= 5
    assert default.retries == 0 < four.retries and np.array_equal(default.q, four.q)


@pytest.mark.parametrize("scheme, acceleration", [(integrate.Scheme("newmark"), 0.0), (integrate.Scheme("hht", -0.1), 0.0),
                                                  (integrate.Scheme("houbolt"), 0.0), (integrate.Scheme("newmark"), 2000.0),
                                                  (integrate.Scheme("sdirk"), 0.0), (integrate.Scheme("sdirk"), 2000.0)])
def test_the_reported_residual_is_the_residual_of_the_equations(system, scheme, acceleration):
    """The condensed Newton reports the residual of the nonlinear coordinates; the scheme's residual of the
    whole system, evaluated afresh from the output (q, q̇, q̈) with the System's residual r, is within the
    run's tolerance at every step (Newmark, Houbolt, SDIRK's last stage: r(q_{n+1}, q̇_{n+1}, q̈_{n+1}, t_{n+1});
    HHT-α: (1 + α) r_{n+1} − α M q̈_{n+1} − α (r_n − M q̈_n)), and the worst of them is the reported worst
    residual up to the round-off allowance (for SDIRK at most it: it reports the worst of all five stages,
    whose other four are not in the output)."""
    h, p = 1e-4, np.array([SPEED, acceleration])
    tr = integrate.run(system, scheme, h=h, t_end=0.02, speed=SPEED, q0=system.static_equilibrium(SPEED), acceleration=acceleration,
                       compile=False)  # 200 steps: the virtual machine, whose residuals the compiled block reproduces
                                       # (test_compiled_nonlinear_block_equals_the_casadi_function_...)
    assert tr.status == "completed"
    r = np.array([np.asarray(system.residual(tr.q[k], tr.qd[k], tr.qdd[k], tr.t[k], p)).ravel() for k in range(len(tr.t))])
    if scheme.alpha:
        a = scheme.alpha
        r = (1 + a) * r[1:] - a * tr.qdd[1:] @ system.M.T - a * (r[:-1] - tr.qdd[:-1] @ system.M.T)
    else:
        r = r[3:] if scheme.name == "houbolt" else r[1:]
    worst = np.abs(r).max(axis=1)
    scale = np.abs(tr.q[: len(tr.q) - 1]).max(axis=1)[-len(worst) :]
    allowed = tr.tolerance[0] + tr.tolerance[1] * scale
    assert np.all(worst <= allowed), (worst / allowed).max()
    if scheme.name == "sdirk":
        assert worst.max() <= tr.worst_residual + tr.tolerance[1] * np.abs(tr.q).max()
    else:
        assert abs(worst.max() - tr.worst_residual) <= tr.tolerance[1] * np.abs(tr.q).max()


def test_the_block_size_does_not_change_the_trajectory(system):
    """The linearisation that starts each step's Newton is carried from block to block: blocks of 37
    steps (one chain of 25 and 12 single steps) give the trajectory of blocks of 500, bit for bit, at a
    fixed ``first_check``.  Choosing it per block (the default) moves the trajectory only within Newton's
    tolerance (the bound of test_adaptive_newton_gives_the_fixed_iteration_trajectory)."""
    kw = dict(h=1e-4, t_end=0.05, speed=SPEED, q0=system.static_equilibrium(SPEED))
    a = integrate.run(system, integrate.Scheme("newmark"), block_size=37, first_check=1, **kw)
    b = integrate.run(system, integrate.Scheme("newmark"), block_size=500, first_check=1, **kw)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.iterations, b.iterations)
    auto = integrate.run(system, integrate.Scheme("newmark"), block_size=37, **kw)
    assert np.all(auto.iterations[37:] >= 2)  # most steps here need two: from the second block on all take two
    for i in (system.rotor.dof(node, dof) for node in (2, 4) for dof in ("v", "w")):
        assert np.abs(auto.q[:, i] - b.q[:, i]).max() < 1e-5 * np.ptp(b.q[:, i])


def test_compiled_nonlinear_block_equals_the_casadi_function_and_serves_every_speed(system, tmp_path, monkeypatch):
    """The turbocharger's block (seal and Hertz contacts, the conditional further Newton iterations, a chain
    of 25 steps and 5 more) compiled with -Wall -Werror gives the states, iteration counts and residuals of
    CasADi's virtual machine to many digits; a stepper built at another speed has the same code."""
    from rotorgen.runtime.compile import compiled

    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    scheme, h = integrate.Scheme("hht", -0.1), 1e-4
    stepper = Stepper(system, scheme, h, [SPEED, 0.0], block_size=30, compile=False)
    fast = compiled(stepper.block, flags=("-O2", "-Wall", "-Werror"))
    assert fast is not stepper.block
    # a state of the running rotor to start from, by the virtual machine (a compiled block of 500 steps would be
    # built for these 100)
    tr = integrate.run(system, scheme, h=h, t_end=0.01, speed=SPEED, q0=system.static_equilibrium(SPEED), compile=False)
    X = np.concatenate([tr.q[-1], tr.qd[-1], tr.qdd[-1]])
    A = stepper.initial_linearization(scheme, tr.q[-1], tr.qd[-1], tr.qdd[-1], tr.t[-1], np.zeros((1, 1)))
    t = (tr.t[-1] + h * np.arange(30)).reshape(1, -1)
    (Xa, da, Aa), (Xb, db, Ab) = (stepper.advance(f, X, A, t, tr.tolerance) for f in (stepper.block, fast))
    assert np.array_equal(da[3], db[3]) and da[3].max() >= 2
    np.testing.assert_allclose(Xb, Xa, rtol=1e-12, atol=1e-12 * np.abs(Xa).max())
    np.testing.assert_allclose(db[0], da[0], rtol=0, atol=1e-12 * np.abs(tr.tolerance[0]))
    other = Stepper(system, scheme, h, [15 * SPEED, 0.0], block_size=30, compile=False)
    assert other.block.serialize() == stepper.block.serialize()


def test_effective_mass_is_the_residuals_acceleration_jacobian(system):
    """M + Sᵀ ∂f/∂ÿ S (the seal's inertia added to M), which starts every run, equals ∂r/∂q̈ of the whole
    residual by AD, at a displaced, moving state."""
    q = system.static_equilibrium(SPEED)
    q[system.S] += 1e-5
    qd = np.random.default_rng(3).normal(size=system.n) * 1e-2
    jac = np.asarray(system.residual_jacobians()["residual_jac_qdd"](q, qd, np.zeros(system.n), 0.01, [SPEED, 0.0]))
    np.testing.assert_allclose(system.effective_mass(q, qd, 0.01, [SPEED, 0.0]), jac, rtol=1e-14, atol=0)


@pytest.mark.parametrize("closure", ["paper", "childs"])
def test_the_steps_force_with_speed_factors_from_its_data_is_the_systems(rotor, closure):
    """At constant speed the step takes the seals' factors (K0, D0, m_g) from its speed data L, computed once
    (for Childs' closure 60 fixed-point steps that the residual would otherwise repeat at every evaluation):
    its force and Jacobians equal System.nonlinear's, which computes them from Ω, at several states and speeds."""
    import casadi as ca

    seals = tuple(dataclasses.replace(s, closure=closure) for s in rotor.seals)
    system = System(dataclasses.replace(rotor, seals=seals))
    assert system.n_speed_factors == 3
    rng = np.random.default_rng(3)
    for speed in (400.0, 1571.0):
        stepper = Stepper(system, integrate.Scheme("newmark"), 1e-4, [speed, 0.0], block_size=1, compile=False)
        assert stepper.newton.n_factors == 3
        L = stepper.linear_data(stepper.scheme, speed)
        factors = stepper.newton.L_layout.unpack(L)["factors"]
        p = [speed, 0.0]
        for _ in range(3):
            y, yd, ydd = rng.normal(0, 1e-5, system.m), rng.normal(0, 1e-2, system.m), rng.normal(0, 1.0, system.m)
            t = rng.uniform(0, 0.1)
            f, lowest = stepper.newton.force(y, yd, ydd, t, p, factors)
            f_ref, limits = system.nonlinear(y, yd, ydd, t, p)
            np.testing.assert_allclose(np.asarray(f).ravel(), np.asarray(f_ref).ravel(), rtol=1e-13, atol=1e-12)
            assert float(lowest) == pytest.approx(float(np.min(np.asarray(limits))), rel=1e-14)
            Y = ca.SX.sym("y", system.m)
            J_ref = ca.Function("J", [Y], [ca.jacobian(system.nonlinear(Y, yd, ydd, t, p)[0], Y)])(y)
            np.testing.assert_allclose(np.asarray(stepper.newton.partials(y, yd, ydd, t, p, factors)[0]), np.asarray(J_ref),
                                       rtol=1e-12, atol=1e-6)
    ramp = Stepper(system, integrate.Scheme("newmark"), 1e-4, [400.0, 100.0], block_size=1, compile=False)
    assert ramp.newton.n_factors == 0  # under a ramp the factors follow Ω(t), computed in the force itself


def test_the_command_lines_memory_check_counts_only_the_kept_rows(monkeypatch):
    """The refusal before the run (cli.common.history_fits) is the integrator's own estimate, so --output-every makes
    a long run fit. By hand, for the turbocharger's 20 coordinates, 1e9 steps, 20 GB available (10 GB for a run):
    every step kept, (1e9 + 501) rows × 60 × 8 bytes = 480 GB plus the 1e9 steps' iteration counts (4 bytes each),
    4 GB: 484 GB, refused; every 1e5-th kept, 10,501 rows × 480 bytes + 4 GB = 4.0 GB, accepted."""
    from rotorgen.runtime.transient import history
    from rotorgen.runtime.cli.common import bundled_example, history_fits
    from rotorgen.runtime.errors import OptionError
    from rotorgen.runtime.model.toml_io import load

    monkeypatch.setattr(history, "available_memory", lambda: 20e9)
    rotor = load(bundled_example())
    assert rotor.n_dofs == 20
    with pytest.raises(OptionError, match=r"--t-end 1000 s at --step 1e-06 s and --output-every 1: not enough memory: "
                                          r"the history would need 484 GB"):
        history_fits(rotor, 1e3, 1e-6)
    history_fits(rotor, 1e3, 1e-6, 10**5)
