"""Assembly: a user-derived element reaches the analyses unchanged; model parameters as CasADi symbols."""

import casadi as ca
import numpy as np
import pytest

from rotorgen.runtime.system.assembly import assemble
from rotorgen.runtime.linear.modal import modes
from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.model.rotor import Damping, Disc, Material, Rotor, ShaftSection

E, RHO, D, L = 2.1e11, 7800.0, 0.01, 1.0  # a slender steel shaft, L/D = 100
STEEL = Material(E=E, rho=RHO, nu=0.3)


@pytest.fixture(scope="module")
def preloaded_element(example_element_files):
    return str(example_element_files("preloaded_timoshenko") / "preloaded_timoshenko_shaft.py")


def pinned_shaft(element, P, n_elements=24):
    """A simply supported shaft: very stiff bearings at both ends, no shear (Φ = 0)."""
    stiff = 1e13 * np.eye(2)
    return Rotor(
        sections=(ShaftSection(L, D, STEEL, n_elements=n_elements, shear=False, element=element, element_parameters={"P": P}),),
        bearings=(LinearBearing(0, stiff, np.zeros((2, 2))), LinearBearing(n_elements, stiff, np.zeros((2, 2)))),
    )


def test_axial_load_moves_the_frequencies_as_the_closed_form_says(preloaded_element):
    """A pinned-pinned beam under tension P: ω₁² = (π/L)⁴ (EI/ρA) (1 + P L²/(π² EI))
    (Timoshenko, Young & Weaver, *Vibration Problems in Engineering*, 4th ed., §5.12).  The ratio
    ω₁(P)/ω₁(0) is compared, so that the rotary inertia the element carries (a 6e-5 effect at
    L/D = 100) drops out to first order."""
    I = np.pi * D**4 / 64
    P_euler = np.pi**2 * E * I / L**2
    f0 = modes(assemble(pinned_shaft(preloaded_element, 0.0)), 0.0, 2).frequency_hz[0]
    for P in (0.5 * P_euler, 2 * P_euler, -0.5 * P_euler):
        f = modes(assemble(pinned_shaft(preloaded_element, P)), 0.0, 2).frequency_hz[0]
        assert f / f0 == pytest.approx(np.sqrt(1 + P / P_euler), rel=2e-5), P
    # The unloaded user element is the built-in one.
    plain = Rotor(sections=(ShaftSection(L, D, STEEL, n_elements=24, shear=False),), bearings=pinned_shaft(preloaded_element, 0.0).bearings)
    builtin = modes(assemble(plain), 0.0, 2)
    assert builtin.frequency_hz[0] == pytest.approx(f0, rel=1e-12)


def test_model_parameters_can_be_casadi_symbols_and_differentiated_through():
    m = ca.SX.sym("m")
    rotor = lambda mass: Rotor(  # noqa: E731
        sections=(ShaftSection(0.5, 0.02, STEEL, n_elements=2),),
        discs=(Disc(1, mass, 0.01, 0.02),),
        bearings=(LinearBearing(0, 1e7 * np.eye(2), np.zeros((2, 2))), LinearBearing(2, 1e7 * np.eye(2), np.zeros((2, 2)))),
        damping=Damping(alpha=1.0),
    )
    symbolic = assemble(rotor(m))
    assert isinstance(symbolic.M, ca.SX)
    numeric = assemble(rotor(3.0))
    M3 = np.asarray(ca.Function("M", [m], [symbolic.M])(3.0))
    np.testing.assert_allclose(M3, numeric.M, rtol=1e-14, atol=0)
    # dM/dm is the disc's translational pattern at node 1; C = α M follows it.
    dM = np.asarray(ca.Function("dM", [m], [ca.jacobian(ca.vec(symbolic.M), m)])(3.0)).reshape(numeric.M.shape, order="F")
    expected = np.zeros_like(numeric.M)
    expected[4, 4] = expected[5, 5] = 1.0
    np.testing.assert_array_equal(dM, expected)
    dC = np.asarray(ca.Function("dC", [m], [ca.jacobian(ca.vec(symbolic.C), m)])(3.0)).reshape(numeric.M.shape, order="F")
    np.testing.assert_allclose(dC, expected, rtol=1e-14)


def test_modal_damping_ratios_are_those_asked_for():
    """Modal damping C = M Φ diag(2 ζ ω) Φᵀ M gives the undamped modes exactly the ratios ζ (at rest)."""
    rotor = Rotor(
        sections=(ShaftSection(0.8, 0.03, STEEL, n_elements=6),),
        discs=(Disc(3, 4.0, 0.02, 0.04),),
        bearings=(LinearBearing(0, 5e7 * np.eye(2), np.zeros((2, 2))), LinearBearing(6, 5e7 * np.eye(2), np.zeros((2, 2)))),
        damping=Damping(modal_ratios=(0.01, 0.01, 0.02, 0.02)),
    )
    m = modes(assemble(rotor), 0.0, 4)
    np.testing.assert_allclose(m.damping_ratio, [0.01, 0.01, 0.02, 0.02], rtol=1e-9)


def test_sparse_matrices_equal_the_dense_ones_and_are_banded():
    rotor = Rotor(
        sections=(ShaftSection(0.8, 0.03, STEEL, n_elements=10),),
        discs=(Disc(5, 4.0, 0.02, 0.04),),
        bearings=(LinearBearing(0, 5e7 * np.eye(2), 10 * np.eye(2)), LinearBearing(10, 5e7 * np.eye(2), 10 * np.eye(2))),
    )
    a = assemble(rotor)
    sparse = a.sparse(300.0)
    for name, dense in zip(("M", "C", "G", "K"), a.at(300.0)):
        np.testing.assert_array_equal(sparse[name].toarray(), dense)
        rows, cols = sparse[name].nonzero()
        assert np.abs(rows - cols).max() <= 7  # two 4-DOF nodes per element: bandwidth 8
