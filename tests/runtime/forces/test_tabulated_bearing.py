"""Speed-tabulated linear bearings through the one force interface: modal, the transient and a run-up.

The expected values come from the table interpolated by hand: at 250 rad/s, a quarter of the way from the
table's 200 rad/s to its 400 rad/s, every coefficient is 0.75 × its value at 200 plus 0.25 × its value at 400
(numbers chosen so that this is exact in floating point).
"""

import numpy as np
import pytest

from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.linear import modal
from rotorgen.runtime.model.rotor import Damping, Disc, Material, Rotor, ShaftSection, Unbalance
from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient import integrate

STEEL = Material(E=2.1e11, rho=7800, G_shear=8.1e10)
SPEEDS = np.array([100.0, 200.0, 400.0])  # rad/s
# (n_speeds, 2, 2) on (v, w): direct terms rising with speed, a cross-coupled stiffness and damping
K_TABLE = np.array([[[8e6, 0.0], [0.0, 9e6]], [[1e7, 1e6], [-1e6, 1.2e7]], [[2e7, 2e6], [-2e6, 1.6e7]]])
C_TABLE = np.array([[[400.0, 0.0], [0.0, 400.0]], [[200.0, 40.0], [-40.0, 240.0]], [[600.0, 80.0], [-80.0, 400.0]]])
SPEED = 250.0  # rad/s
K_HAND = 0.75 * K_TABLE[1] + 0.25 * K_TABLE[2]  # [[1.25e7, 1.25e6], [-1.25e6, 1.3e7]]
C_HAND = 0.75 * C_TABLE[1] + 0.25 * C_TABLE[2]


def jeffcott(bearing):
    """A 0.4 m × 30 mm shaft (two elements) with a 10 kg disc at mid-span and ``bearing(node)`` at each end."""
    return Rotor(sections=(ShaftSection(0.4, 0.03, STEEL, n_elements=2),), discs=(Disc(1, 10.0, 0.05, 0.1),),
                 bearings=(bearing(0), bearing(2)), unbalances=(Unbalance(1, 1e-4),), damping=Damping(beta=1e-5))


def tabulated(node):
    return LinearBearing(node, K=K_TABLE, C=C_TABLE, speeds=SPEEDS)


def constant(node):
    return LinearBearing(node, K=K_HAND, C=C_HAND)


def test_hand_interpolation_is_the_bearings_own():
    np.testing.assert_array_equal(K_HAND, [[1.25e7, 1.25e6], [-1.25e6, 1.3e7]])
    K, C = tabulated(0).coefficients(SPEED)
    np.testing.assert_array_equal(K, K_HAND)
    np.testing.assert_array_equal(C, C_HAND)


def test_modes_between_two_table_speeds_are_those_of_the_interpolated_bearings():
    found = modal.modes(System(jeffcott(tabulated)).assembly, SPEED, n_modes=6)
    expected = modal.modes(System(jeffcott(constant)).assembly, SPEED, n_modes=6)
    np.testing.assert_allclose(found.eigenvalues, expected.eigenvalues, rtol=1e-12)


def test_the_transient_at_constant_speed_is_that_of_the_interpolated_bearings():
    """The tabulated bearings act on y (their force function); the constant ones are in K and C."""
    runs = [integrate.run(System(jeffcott(kind)), integrate.Scheme("newmark"), h=1e-4, t_end=0.03, speed=SPEED)
            for kind in (tabulated, constant)]
    assert System(jeffcott(tabulated)).m == 4 and System(jeffcott(constant)).m == 0
    for tr in runs:
        assert tr.status == "completed"
    scale = np.abs(runs[1].q).max()
    assert scale > 0
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0, atol=1e-10 * scale)


def test_a_run_up_applies_the_table_at_the_speed_of_each_moment():
    """Ω(t) = 150 + 8000 t rad/s over 40 ms sweeps the table from below its second speed to above its last; the
    force the system applies at node 0 at a few kept times is −(K(Ω(t)) x + C(Ω(t)) ẋ), interpolated by np.interp."""
    system = System(jeffcott(tabulated))
    tr = integrate.run(system, integrate.Scheme("newmark"), h=1e-4, t_end=0.04, speed=150.0, acceleration=8000.0)
    assert tr.status == "completed"
    for k in np.linspace(10, len(tr.t) - 1, 6).astype(int):
        t, q, qd = tr.t[k], tr.q[k], tr.qd[k]
        Omega = 150.0 + 8000.0 * t
        K = np.array([[np.interp(Omega, SPEEDS, K_TABLE[:, i, j]) for j in range(2)] for i in range(2)])
        C = np.array([[np.interp(Omega, SPEEDS, C_TABLE[:, i, j]) for j in range(2)] for i in range(2)])
        S = system.S
        f = np.asarray(system.nonlinear(q[S], qd[S], np.zeros(len(S)), t, tr.p)[0]).ravel()
        x, xd = q[0:2], qd[0:2]
        assert list(S[:2]) == [0, 1]
        np.testing.assert_allclose(-f[:2], -(K @ x + C @ xd), rtol=1e-12, atol=1e-12 * np.abs(K @ x).max())


@pytest.mark.parametrize("speed", [50.0, 500.0])
def test_outside_the_table_the_end_values_hold(speed):
    K, _ = tabulated(0).coefficients(speed)
    np.testing.assert_array_equal(K, K_TABLE[0] if speed < SPEEDS[0] else K_TABLE[-1])
