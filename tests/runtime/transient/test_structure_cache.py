"""The compiled step is keyed by the model's structure alone: its numbers are inputs (lifting), and large models take
a looped linear part whose code does not grow with n, computing what the written-out step computes."""

import dataclasses

import casadi as ca
import numpy as np
import pytest

from rotorgen.runtime.cli.common import bundled_example
from rotorgen.runtime.model.toml_io import load
from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient import banded, integrate, stepper as stepper_module
from rotorgen.runtime.transient.lifting import lift
from rotorgen.runtime.transient.stepper import Stepper

SPEED = 1000 * np.pi / 30  # the paper's 1000 rpm


@pytest.fixture(scope="module")
def rotor():
    return load(bundled_example())


def varied(rotor, factor=1.1):
    """The turbocharger with other numbers, the same structure: disc masses, the ball bearings' Hertz constant and
    clearance, the seal's pressure drop and clearance, the unbalance, the shaft's modulus, all scaled by ``factor``."""
    scale = lambda x, **names: dataclasses.replace(x, **{k: getattr(x, k) * factor for k in names})  # noqa: E731
    section = rotor.sections[0]
    return dataclasses.replace(
        rotor,
        sections=(dataclasses.replace(section, material=scale(section.material, E=1)),) + rotor.sections[1:],
        discs=tuple(scale(d, mass=1) for d in rotor.discs),
        bearings=tuple(scale(b, contact_stiffness=1, clearance=1) for b in rotor.bearings),
        seals=tuple(scale(s, pressure_drop=1, clearance=1) for s in rotor.seals),
        unbalances=tuple(scale(u, me=1) for u in rotor.unbalances),
    )


def test_a_lifted_function_computes_the_original_bit_for_bit_and_its_code_holds_no_number(rotor):
    """Every force of the turbocharger, lifted: its outputs equal the original's exactly at random inputs (the same
    operations in the same order), and the lifted function of the same force with other numbers serialises to the
    same text (its numbers are the input's values only)."""
    rng = np.random.default_rng(7)
    other = varied(rotor)
    for force, changed in zip(rotor.forces, other.forces):
        f, g = force.function("x"), changed.function("x")
        lf, values = lift(f)
        lg, values_g = lift(g)
        assert lf.serialize() == lg.serialize() and not np.array_equal(values, values_g)
        for _ in range(3):
            args = [rng.normal(size=f.nnz_in(i)) * 1e-5 for i in range(f.n_in())]
            for a, b in zip(f.call(args), lf.call([*args, values])):
                assert np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)


def test_a_model_with_other_numbers_or_another_step_shares_the_compiled_block(rotor):
    """The block of the turbocharger, of the same rotor with other numbers, and at another step size are one
    function (one cache key, :func:`rotorgen.runtime.compile.compiled`); their data inputs carry the difference.
    A rotor of another structure (a ball more in a bearing) is another function.  So are the ramp steps of the
    turbocharger and of the varied one."""
    def block(r, h=1e-4):
        s = Stepper(System(r), integrate.Scheme("newmark"), h, [SPEED, 0.0], block_size=30, compile=False)
        return s.block.serialize(), s.data["newmark"]

    base, data = block(rotor)
    for key, values in (block(varied(rotor)), block(rotor, 5e-5)):
        assert key == base and any(not np.array_equal(a, b) for a, b in zip(values, data))
    bearings = (dataclasses.replace(rotor.bearings[0], n_balls=rotor.bearings[0].n_balls + 1),) + rotor.bearings[1:]
    assert block(dataclasses.replace(rotor, bearings=bearings))[0] != base
    sdirk = [Stepper(System(rotor), integrate.Scheme("sdirk"), h, [SPEED, 0.0], block_size=5, compile=False).block
             for h in (1e-3, 5e-4)]  # SDIRK's stage times t + c_i h: h an input too
    assert sdirk[0].serialize() == sdirk[1].serialize()
    # under a speed ramp (Ω̇ = 100 rad/s², the step written out whole) likewise, the seal's clearance kept: in the
    # ramp's expressions (the seal's speed factors follow Ω(t)) the bundled clearance and the one 10 % larger give
    # another structure (found: 94 against 95 numbers; two equal numbers are one CasADi node, lifting.py)
    ramps = [Stepper(System(r), integrate.Scheme("newmark"), 1e-4, [SPEED, 100.0], block_size=5, compile=False)
             for r in (rotor, dataclasses.replace(varied(rotor), seals=rotor.seals))]
    assert all(s.ramp for s in ramps) and ramps[0].block.serialize() == ramps[1].block.serialize()
    assert any(not np.array_equal(a, b) for a, b in zip(ramps[0].data["newmark"], ramps[1].data["newmark"]))


def test_the_compiled_block_of_one_model_runs_another_with_its_numbers(rotor, tmp_path, monkeypatch):
    """The varied turbocharger run after the original from the same cache compiles nothing and gives, bit for bit,
    the run of CasADi's virtual machine on its own numbers (the library computes the model it is given)."""
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    runs = {}
    for name, r in (("original", rotor), ("varied", varied(rotor))):
        system = System(r)
        runs[name] = integrate.run(system, integrate.Scheme("newmark"), 1e-4, 0.005, SPEED, block_size=25)
        libraries = sorted(p.name for p in tmp_path.glob("*.so"))
        assert len(libraries) == 1, libraries
    vm = integrate.run(System(varied(rotor)), integrate.Scheme("newmark"), 1e-4, 0.005, SPEED, block_size=25,
                       compile=False)
    assert np.array_equal(vm.q, runs["varied"].q) and not np.array_equal(vm.q, runs["original"].q)


def written_and_looped(system, scheme, monkeypatch, h, t_end, speed, **kw):
    """The run of ``system`` with its step's linear part written out, and looped (every size), in CasADi's VM."""
    runs = []
    for above in (10**9, 0):
        monkeypatch.setattr(stepper_module, "LOOP_ABOVE", above)
        system.steppers.clear()
        runs.append(integrate.run(system, scheme, h, t_end, speed, compile=False, **kw))
    return runs


@pytest.mark.parametrize("scheme", [integrate.Scheme("newmark"), integrate.Scheme("hht", -0.1),
                                    integrate.Scheme("houbolt"), integrate.Scheme("sdirk")])
def test_the_looped_step_computes_the_written_out_step(rotor, scheme, monkeypatch):
    """The looped linear part (the products in chunks of band rows, the band substitutions in chunks,
    q_lin = −J⁻¹ R_lin(0), C + Ω G as speed data) and the written-out one give the same run of the turbocharger to round-off: 60 steps from its static
    equilibrium (Hertz contacts, the seal), every coordinate within 1e-11 of its range."""
    system = System(rotor)
    h = 1e-3 if scheme.name == "sdirk" else 1e-4
    q0 = system.static_equilibrium(SPEED)
    written, looped = written_and_looped(system, scheme, monkeypatch, h, 60 * h, SPEED, q0=q0, block_size=20)
    assert looped.steps == written.steps == 60 and all(s.looped for s in system.steppers.values())
    swing = np.ptp(written.q, axis=0) + 1e-30
    assert np.all(np.abs(looped.q - written.q) <= 1e-11 * swing + 1e-18)


@pytest.mark.parametrize("scheme", [integrate.Scheme("newmark"), integrate.Scheme("hht", -0.2)])
def test_the_looped_step_of_a_linear_rotor_on_pedestals_computes_the_written_out_step(scheme, monkeypatch):
    """examples/pedestals.toml (linear bearings between the shaft and two pedestals: no nonlinear coordinate, the
    products and the solve in the node-by-node band order): looped and written out agree to round-off over 200 steps
    from rest under gravity and unbalance, and both report the linear solve's residual at round-off."""
    from pathlib import Path

    system = System(load(Path(bundled_example()).parent / "pedestals.toml"))
    assert system.m == 0 and system.rotor.supports
    written, looped = written_and_looped(system, scheme, monkeypatch, 1e-4, 0.02, 3000 * np.pi / 30, block_size=50)
    assert looped.steps == written.steps == 200 and all(s.looped for s in system.steppers.values())
    assert looped.status == written.status == "completed" and looped.worst_residual <= looped.tolerance[0]
    # each coordinate within 1e-10 of its swing, or of 1e-12 of the largest (the round-off of the sums of products)
    floor = 1e-12 * np.abs(written.q).max()
    assert np.all(np.abs(looped.q - written.q) <= 1e-10 * np.ptp(written.q, axis=0) + floor)


@pytest.mark.parametrize("scheme", [integrate.Scheme("newmark"), integrate.Scheme("hht", -0.1)])
def test_the_looped_step_in_several_chunks_with_a_seal_on_a_rotor_on_pedestals_computes_the_written_out_step(
        scheme, monkeypatch):
    """examples/pedestals.toml with the turbocharger's seal at mid-span (nonlinear coordinates, linear bearings on
    pedestals: the node-by-node band order) in chunks of 8 rows (32 coordinates: four chunks, the products' windows
    across their boundaries): looped and written out agree to round-off over 60 steps from rest."""
    from pathlib import Path

    from rotorgen.runtime.model.toml_io import loads

    turbocharger = Path(bundled_example()).read_text()
    seal = turbocharger[turbocharger.index("[[seal]]") : turbocharger.index("[damping]")].replace("node = 2 ", "node = 3 ")
    system = System(loads((Path(bundled_example()).parent / "pedestals.toml").read_text() + "\n" + seal))
    assert system.m == 2 and system.n == 32
    monkeypatch.setattr(stepper_module, "CHUNK", 8)
    written, looped = written_and_looped(system, scheme, monkeypatch, 1e-4, 0.006, 3000 * np.pi / 30, block_size=20)
    stepper = next(iter(system.steppers.values()))
    assert looped.steps == written.steps == 60 and stepper.looped and stepper.newton.order is not None
    floor = 1e-12 * np.abs(written.q).max()  # some coordinates stay at round-off (4e-19 m) throughout
    assert np.all(np.abs(looped.q - written.q) <= 1e-11 * np.ptp(written.q, axis=0) + floor)


def test_the_looped_band_substitutions_are_the_written_out_ones():
    """band_solve_looped in chunks (with padding rows, any chunk size) returns band_solve's solution bit for bit
    (the same products in the same order), and it solves J x = r (backward error of round-off)."""
    rng = np.random.default_rng(1)
    for n, b, chunk in ((20, 7, 8), (37, 3, 16), (9, 2, 4)):
        J = np.diag(10 + rng.random(n))
        for k in range(1, b + 1):
            J += np.diag(rng.normal(size=n - k), k) + np.diag(rng.normal(size=n - k), -k)
        Lb, Ub = banded.band_lu(J, b)
        rows = -(-n // chunk) * chunk
        Lp, Up = np.zeros((rows, b)), np.zeros((rows, b + 1))
        Lp[:n], Up[:n] = Lb, Ub[::-1]
        r = rng.normal(size=n)
        L_, U_, R = ca.MX.sym("L", rows * b), ca.MX.sym("U", rows * (b + 1)), ca.MX.sym("r", n)
        x = np.array(ca.Function("f", [L_, U_, R], [banded.band_solve_looped(L_, U_, R, b, chunk)])(
            Lp.ravel(), Up.ravel(), r)).ravel()
        written = np.array(ca.DM(banded.band_solve(lambda i, k: Lb[i, k], lambda i, k: Ub[i, k], ca.DM(r), b))).ravel()
        assert np.array_equal(x, written)
        assert np.abs(J @ x - r).max() < 1e-14 * np.abs(J).max() * np.abs(x).max() * n
