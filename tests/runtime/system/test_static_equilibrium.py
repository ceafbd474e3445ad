"""The static equilibrium of the turbocharger under gravity on any mesh: checked by an independent residual and
the closed-form balance of forces and moments; a failure names the speed, the residual and where it is largest."""

import math
import re

import numpy as np
import pytest

from rotorgen.runtime.forces import ball_bearing
from rotorgen.runtime.forces import seal
from rotorgen.runtime.cli.common import bundled_example
from rotorgen.runtime.errors import EquilibriumError
from rotorgen.runtime.model.toml_io import loads
from rotorgen.runtime.system.system import System

SPEED = 1000 * math.pi / 30  # the paper's 1000 rpm, rad/s
TEXT = open(bundled_example(), encoding="utf-8").read()


def refined(factor):
    """The bundled turbocharger with each of its 4 elements cut into ``factor`` (its nodes k at k × factor)."""
    text = TEXT.replace("elements = 4 ", f"elements = {4 * factor} ")
    text = re.sub(r"^node = (\d+)", lambda m: f"node = {int(m.group(1)) * factor}", text, flags=re.M)
    text = re.sub(r"^(\d+) = ", lambda m: f"{int(m.group(1)) * factor} = ", text, flags=re.M)  # node labels
    return System(loads(text))


@pytest.fixture(scope="module")
def meshes():
    """{factor: (system, equilibrium)} for 4, 32 and 128 elements."""
    out = {}
    for factor in (1, 8, 32):
        system = refined(factor)
        out[factor] = system, system.static_equilibrium(SPEED)
    return out


def support_forces(system, q):
    """Force on the shaft of every seal and ball bearing at q, rest, balls at φ = 0: {node: (F_v, F_w)} in NumPy,
    from the paper's formulas (Eq. 11 with Eqs. 12–13 for the seal, Eqs. 14–17 for the balls), not the CasADi system."""
    out = {}
    for s in system.rotor.seals:
        x = q[4 * s.node : 4 * s.node + 2]
        K = seal.muszynska_matrices(*seal.coefficients(s, SPEED, np.hypot(*x) / s.clearance), SPEED)[0]
        out[s.node] = out.get(s.node, 0) - K @ x
    for b in system.rotor.bearings:
        v, w = q[4 * b.node : 4 * b.node + 2]
        theta = np.array(ball_bearing.ball_angles(b, 0.0))
        load = b.contact_stiffness * np.maximum(ball_bearing.deflection(b, v, w, theta), 0) ** 1.5
        out[b.node] = out.get(b.node, 0) - np.array([load @ np.sin(theta), load @ np.cos(theta)])
    return out


@pytest.mark.parametrize("factor", [1, 8, 32])
def test_the_equilibrium_is_the_rotors_weight_carried_by_its_seal_and_bearings(meshes, factor):
    """On 4, 32 and 128 elements: the residual K q − F_g − F_supports, with the supports' forces computed here from
    the paper's formulas, vanishes; and the supports carry the rotor's weight, m g = (ρ π d²/4 L + m_pump + m_turbine) g,
    with its moment about the free end, g (ρ π d²/4 L²/2 + Σ m_disc x_disc): the balance of a free body, which holds
    whatever the shaft's stiffness."""
    system, q = meshes[factor]
    rotor = system.rotor
    forces = support_forces(system, q)
    applied = np.zeros(system.n)
    for node, f in forces.items():
        applied[4 * node : 4 * node + 2] += f
    weight = 9.81 * 29.884444444444444
    r = system.K @ q - system.F_gravity - applied
    assert np.abs(r).max() < 1e-9 * weight
    x = rotor.node_positions
    shaft = 7810 * math.pi * 0.024**2 / 4 * 0.6
    discs = [(d.mass, x[d.node]) for d in rotor.discs]
    assert [m for m, _ in discs] == [7.422222222222222, 29.884444444444444]
    total = 9.81 * (shaft + sum(m for m, _ in discs))
    moment = 9.81 * (shaft * 0.3 + sum(m * xd for m, xd in discs))
    F_v = sum(f[0] for f in forces.values())
    F_w = sum(f[1] for f in forces.values())
    M_v = sum(f[0] * x[node] for node, f in forces.items())
    assert F_v == pytest.approx(total, rel=1e-10) and abs(F_w) < 1e-10 * total
    assert M_v == pytest.approx(moment, rel=1e-10)
    # The balls are in contact (journal past its 20 µm clearance) and the seal well inside its clearance.
    for b in rotor.bearings:
        assert np.hypot(*q[4 * b.node : 4 * b.node + 2]) > b.clearance
    s = rotor.seals[0]
    assert np.hypot(*q[4 * s.node : 4 * s.node + 2]) < 0.2 * s.clearance


def test_refined_meshes_agree_at_the_bearings_and_discs(meshes):
    """The Timoshenko element's shape functions solve the static beam equations, so its nodal displacements are exact
    in statics under consistent loads (Reddy 1997, CMAME 149, "On locking-free shear deformable beam finite
    elements"): 4, 32 and 128 elements agree at the common nodes (bearings, discs, seal) to the solver's tolerance,
    where a mesh error would show at 1e-3 and more."""
    coarse = meshes[1][1]
    for factor in (8, 32):
        q = meshes[factor][1]
        for node in range(5):  # the bundled model's nodes: free end, bearing 1, pump and seal, bearing 2, turbine
            np.testing.assert_allclose(q[4 * node * factor : 4 * node * factor + 4], coarse[4 * node : 4 * node + 4],
                                       rtol=0, atol=1e-8 * np.abs(coarse).max())


def test_from_a_start_with_no_ball_in_contact_the_homotopy_reaches_the_same_equilibrium(meshes):
    """From q = 0 every ball is off its race (the journal inside its 20 µm clearance: no stiffness there) and the
    direct Newton does not converge; the homotopy from the linear model's solution does, to the same point."""
    system, q = meshes[1]
    again = system.static_equilibrium(SPEED, guess=np.zeros(system.n))
    np.testing.assert_allclose(again, q, rtol=0, atol=1e-9 * np.abs(q).max())


def test_a_failed_equilibrium_names_the_speed_the_residual_the_tolerance_and_where(meshes):
    system, _ = meshes[8]
    with pytest.raises(EquilibriumError) as e:
        system.static_equilibrium(SPEED, max_iter=1)
    message = str(e.value)
    assert "at 104.72 rad/s (1000 rpm)" in message and "in 1 iterations (max_iter = 1)" in message
    residual, tolerance = (float(x) for x in re.search(r"residual (\S+) N, tolerance (\S+) N", message).groups())
    # 1e-10 of the largest gravity load, plus the round-off of K q (64 ε Σ |K_ij q_j|, at most 1e-6 N at this q)
    assert 1e-10 * np.abs(system.F_gravity).max() <= tolerance < 1e-10 * np.abs(system.F_gravity).max() + 1e-6 < residual
    node, dof, value = re.search(r"largest at node (\d+) \((v|w|theta_y|theta_z), .*: (\S+) N\)", message).groups()
    assert 0 <= int(node) < system.rotor.n_nodes and abs(float(value)) == pytest.approx(residual, rel=1e-3)


def test_the_paper_seal_at_rest_is_refused_by_name():
    """The paper's closure v_a = ω R_g has no coefficients at Ω = 0: said before any evaluation (no NaN)."""
    from rotorgen.runtime.errors import ModelError

    with pytest.raises(ModelError, match="closure 'paper': speed Omega = 0.0 rad/s; allowed: > 0"):
        refined(1).static_equilibrium(0.0)
