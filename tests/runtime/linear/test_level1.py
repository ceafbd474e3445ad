"""API 684 Level I stability (runtime/linear/level1.py) against closed forms and a published example.

The Jeffcott rotor with cross-coupling Q (F_w + iF_v = iQ(w + iv), the spin from w towards v): its forward root
solves m s² + c s + k − iQ = 0 (e.g. Childs, *Turbomachinery Rotordynamics*, 1993, §3.4; Friswell et al. 2010
§3.6), so δ(Q) = −2π Re s / Im s of the root with Im s > 0, and the root is on the imaginary axis, s = iω_n, where
Q₀ = c ω_n.  Checked to 1e-9 on an assembly that is exactly that system (its other coordinates decoupled); on the
finite-element model of the massless-shaft Jeffcott rotor to 1e-8, the budget of
tests/runtime/linear/test_jeffcott.py (its shaft's residual mass m_s/m ≈ 1e-9 at ρ = 3e-5 kg/m³ and the eigenvalue
round-off of the stiff shaft nodes: 1e-8 in δ, absolute; measured 4e-9, and 2e-9 in Q₀).

The anticipated cross-coupling against ROSS's documented example (ross.Report.stability_level_1, docstring:
D = 0.35 m, H = 0.08 m, 10 kW per impeller, density ratios 1.11 and 1.14, 1000 rpm: Qa = 23022.32142857143 N/m)
and against the torque form it comes from, q = B T/(D H) with T = P/Ω (Wachel & von Nimitz 1981).
"""

from dataclasses import replace

import numpy as np
import pytest

from rotors import JEFFCOTT_MASS, jeffcott_stiffness, massless_jeffcott, overhung_rotor

from rotorgen.runtime.errors import ModelError, OptionError
from rotorgen.runtime.linear.level1 import Stage, anticipated_cross_coupling, level1, placement
from rotorgen.runtime.linear.modal import modes
from rotorgen.runtime.model.rotor import Disc
from rotorgen.runtime.system.assembly import assemble

SPEED = 3000 * np.pi / 30


def forward_log_decrement(m, c, k, Q):
    """δ of the forward root of m s² + c s + k − iQ = 0."""
    s = np.roots([m, c, k - 1j * Q])
    s = s[s.imag > 0][0]
    return -2 * np.pi * s.real / s.imag


def exact_jeffcott(m=20.0, c=1500.0, k=2e7):
    """An assembly whose node 1 (v, w) is exactly the Jeffcott rotor: every other coordinate on its own, unit mass,
    frequencies 3 to 12 times ω_n, light damping; no gyroscopic coupling, no bearings."""
    rotor = replace(massless_jeffcott(1e-4), bearings=())
    n = rotor.n_dofs
    wn = np.sqrt(k / m)
    mass, damping, stiffness = np.ones(n), np.full(n, 1.0), (wn * np.repeat(np.arange(3, 3 + n // 2), 2)) ** 2
    for d in (rotor.dof(1, "v"), rotor.dof(1, "w")):
        mass[d], damping[d], stiffness[d] = m, c, k
    a = assemble(rotor)
    return replace(a, M=np.diag(mass), C=np.diag(damping), G=np.zeros((n, n)), K=np.diag(stiffness)), (m, c, k)


@pytest.mark.parametrize("Q_A_share", [0.2, 0.7])
def test_exact_jeffcott_log_decrement_and_Q0(Q_A_share):
    a, (m, c, k) = exact_jeffcott()
    Q0 = c * np.sqrt(k / m)
    result = level1(a, SPEED, Q_A_share * Q0, ((1, 1.0),), points=6)
    expected = np.array([forward_log_decrement(m, c, k, q) for q in result.Q])
    np.testing.assert_allclose(result.log_decrement, expected, rtol=0, atol=1e-9 * expected[0])
    assert result.Q_0 == pytest.approx(Q0, rel=1e-9)
    assert result.log_decrement_A == pytest.approx(forward_log_decrement(m, c, k, Q_A_share * Q0), rel=1e-9)
    assert result.ratio == pytest.approx(1 / Q_A_share, rel=1e-9)
    # Q₀/Q_A = 5 ≥ 2 and δ_A = 0.38 ≥ 0.1 pass; Q₀/Q_A = 1.43 fails (API 617 §2.6.5.8)
    assert result.passed == (Q_A_share == 0.2)


def test_cross_coupling_destabilises_the_forward_mode_only():
    """The sign: δ of the tracked (forward) mode falls with Q; it is the forward root of the closed form."""
    a, (m, c, k) = exact_jeffcott()
    result = level1(a, SPEED, 0.1 * c * np.sqrt(k / m), ((1, 1.0),), points=5)
    assert np.all(np.diff(result.log_decrement) < 0)
    backward = np.roots([m, c, k - 1j * result.Q[-1]])
    assert forward_log_decrement(m, c, k, result.Q[-1]) < -2 * np.pi * backward[backward.imag < 0][0].real / abs(
        backward[backward.imag < 0][0].imag)


def test_finite_element_jeffcott():
    """The model of the massless-shaft rotor with C = α M (c = α m): mid-span is its disc's node."""
    alpha = 30.0
    k, _ = jeffcott_stiffness()
    m, c = JEFFCOTT_MASS, alpha * JEFFCOTT_MASS
    rotor = massless_jeffcott(3e-5, alpha)
    shares, rule = placement(rotor)
    assert shares == ((1, 1.0),) and "mid-span" in rule
    Q0 = c * np.sqrt(k / m)
    result = level1(assemble(rotor), SPEED, 0.25 * Q0, shares, rule, points=5)
    expected = np.array([forward_log_decrement(m, c, k, q) for q in result.Q])
    np.testing.assert_allclose(result.log_decrement, expected, rtol=0, atol=1e-8)  # δ itself ~0.2 here
    assert result.Q_0 == pytest.approx(Q0, rel=1e-8)


def test_sweep_extends_until_the_mode_is_unstable():
    """Q₀ = 40 Q_A lies beyond the 10 Q_A of the standard's sweep: the sweep doubles on until δ < 0."""
    a, (m, c, k) = exact_jeffcott()
    Q0 = c * np.sqrt(k / m)
    result = level1(a, SPEED, Q0 / 40, ((1, 1.0),), points=5)
    assert result.Q[-1] >= Q0 > 10 * result.Q_A
    assert result.Q_0 == pytest.approx(Q0, rel=1e-9)


def test_anticipated_cross_coupling_of_ross_example():
    """ROSS's documented example (module docstring): the sum over its two impellers."""
    stages = [Stage(1, 10e3, 0.35, 0.08, 1.11), Stage(2, 10e3, 0.35, 0.08, 1.14)]
    Q_A = sum(anticipated_cross_coupling(s, 1000.0) for s in stages)
    assert Q_A == pytest.approx(23022.32142857143, rel=1e-12)


def test_anticipated_cross_coupling_is_torque_over_area():
    """q = B T (ρ_d/ρ_s)/(D H), T = P/Ω: the standard's C = 9.55 is 60/(2π) to 3 digits (B = 3 compressor,
    1.5 turbine)."""
    P, D, H, N = 2.5e6, 0.45, 0.022, 11000.0
    T = P / (N * 2 * np.pi / 60)
    stage = Stage(3, P, D, H, 1.3)
    assert anticipated_cross_coupling(stage, N) == pytest.approx(3 * T * 1.3 / (D * H), rel=2e-4)
    assert anticipated_cross_coupling(Stage(3, P, D, H), N, "turbine") == pytest.approx(1.5 * T / (D * H), rel=2e-4)


def test_placement_of_an_overhung_rotor():
    """Overhung stages: each its q_A share at its node (API 617 §2.6.5.6); between bearings: mid-span."""
    rotor = replace(massless_jeffcott(1e-4), discs=(Disc(2, 5.0, 0.01, 0.02),))
    rotor = replace(rotor, bearings=rotor.bearings[:1] + (replace(rotor.bearings[1], node=1),))
    stages = [Stage(2, 2e6, 0.4, 0.02)]
    shares, rule = placement(rotor, stages)
    assert shares == ((2, 1.0),) and "overhung" in rule
    shares, _ = placement(rotor, [Stage(2, 2e6, 0.4, 0.02), Stage(0, 1e6, 0.4, 0.02)], nodes=[2, 0])
    assert [s for _, s in shares] == pytest.approx([2 / 3, 1 / 3], rel=1e-15)


@pytest.mark.parametrize("stage, machine, message", [
    (Stage(1, 1e6, 0.3, 0.02), "pump", "machine = 'pump'"),
    (Stage(1, 1e6, 0.3, 0.02, 1.2), "turbine", "density_ratio"),
    (Stage(1, -1e6, 0.3, 0.02), "compressor", "power = -1000000.0"),
])
def test_bad_stages_are_refused(stage, machine, message):
    with pytest.raises(OptionError, match=message):
        anticipated_cross_coupling(stage, 3000.0, machine)


def test_bad_analysis_arguments_are_refused():
    a, _ = exact_jeffcott()
    with pytest.raises(OptionError, match="Q_A = 0.0"):
        level1(a, SPEED, 0.0, ((1, 1.0),))
    with pytest.raises(ModelError, match="needs bearings"):
        placement(replace(a.rotor, bearings=()))
    with pytest.raises(ModelError, match="no discs and no stages"):
        placement(replace(massless_jeffcott(1e-4), discs=()))


def test_first_forward_mode_of_a_gyroscopic_rotor():
    """At 12,000 rpm the overhung rotor's lowest mode whirls backward: Level I tracks the lowest forward one, as the
    modal analysis names it (its whirl from the node orbits), from δ at Q = 0 on; with a disc overhung, Q acts at the
    discs in equal shares."""
    a = assemble(overhung_rotor(c_b=800.0))
    speed = 12000 * np.pi / 30
    m = modes(a, speed, n_modes=6)
    first = m.whirl.index("forward")
    assert first > 0 and m.whirl[0] == "backward"
    shares, rule = placement(a.rotor)
    assert shares == ((1, 0.5), (4, 0.5)) and "overhung" in rule
    result = level1(a, speed, 1e5, shares, rule, points=3)
    assert result.eigenvalue[0] == pytest.approx(m.eigenvalues[first], rel=1e-12)
