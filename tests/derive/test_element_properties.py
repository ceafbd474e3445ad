"""Exact properties of the derived Timoshenko shaft element, and its Euler–Bernoulli limit.

Closed forms typed from Przemieniecki (1968), *Theory of Matrix Structural Analysis*,
McGraw-Hill (Dover 1985), for bending in one plane with the coordinates (w1, w1', w2, w2'):

- beam stiffness (ch. 5, beam elements):  EI/L³ [[12, 6L, −12, 6L], [6L, 4L², −6L, 2L²], ...]
- consistent translational mass (ch. 11, inertia of beam elements):  ρAL/420 [[156, 22L, 54, −13L], ...]
- rotary inertia (ch. 11, the same section):  ρI/(30L) [[36, 3L, −36, 3L], ...]
- geometric stiffness of an axial force (ch. 15, stability):  P/(30L) [[36, 3L, −36, 3L], ...]

The same matrices, in the rotordynamic coordinates, are Lalanne & Ferraris (1998),
*Rotordynamics Prediction in Engineering*, 2nd ed., §2.2.2, and Nelson (1980), ASME J. Mech.
Des. 102, 793–803, with Φ = 0.  Mapping to the element's (v, w, θ_y, θ_z) per node, with the
convention θ_y = w', θ_z = −v' (rotorgen.derive.energies): the w-plane coordinates
(w, w') are (w, θ_y); the v-plane coordinates (v, v') are (v, −θ_z).
"""

import pytest
import sympy as sp

from rotorgen.derive.reference import element_reference
from rotorgen.derive.symbols import A, E, I_d, I_p, L, Phi, rho


def published(rows):
    return sp.Matrix(rows)


def bending_stiffness():
    """Przemieniecki's beam stiffness without EI/L³, coordinates (w1, w1', w2, w2')."""
    return published([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                      [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]])


def translational_mass():
    """Przemieniecki's consistent translational mass without ρAL/420."""
    return published([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                      [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])


def slope_matrix():
    """∫ H'ᵀ H' ds of the Hermite cubics: Przemieniecki's rotary-inertia matrix without ρI,
    and his geometric stiffness without P; both are 1/(30L) times this pattern."""
    return published([[36, 3 * L, -36, 3 * L], [3 * L, 4 * L**2, -3 * L, -L**2],
                      [-36, -3 * L, 36, -3 * L], [3 * L, -L**2, -3 * L, 4 * L**2]]) / (30 * L)


# Rows: the planar coordinates (v1, v1', v2, v2', w1, w1', w2, w2'); columns: the element's
# (v1, w1, θ_y1, θ_z1, v2, w2, θ_y2, θ_z2).  v' = −θ_z, w' = θ_y.
T = sp.zeros(8, 8)
for row, (col, sign) in enumerate([(0, 1), (3, -1), (4, 1), (7, -1), (1, 1), (2, 1), (5, 1), (6, 1)]):
    T[row, col] = sign


def both_planes(a, b=None):
    """Element matrix of the planar blocks: a in the v-plane and the w-plane (or [[0, a], [b, 0]])."""
    z = sp.zeros(4, 4)
    planar = sp.BlockMatrix([[a, z], [z, a]]) if b is None else sp.BlockMatrix([[z, a], [b, z]])
    return T.T * sp.Matrix(planar) * T


def is_zero(mat):
    return all(sp.cancel(e) == 0 for e in mat)


@pytest.fixture(scope="module")
def timoshenko():
    return element_reference("timoshenko_shaft")


@pytest.fixture(scope="module")
def rayleigh(example_element):
    return example_element("rayleigh")


@pytest.fixture(scope="module")
def preloaded(example_element):
    return example_element("preloaded_timoshenko")


def test_dof_order(timoshenko):
    assert timoshenko.dofs == ("v1", "w1", "theta_y1", "theta_z1", "v2", "w2", "theta_y2", "theta_z2")


def test_mass_and_stiffness_symmetric(timoshenko):
    assert is_zero(timoshenko.M - timoshenko.M.T)
    assert is_zero(timoshenko.K - timoshenko.K.T)


def test_gyroscopic_skew_and_angular_acceleration_half_of_it(timoshenko):
    """G is skew.  K_Omega_dot is skew too, and exactly G/2.

    Why G/2: Eq. 1's spin term ½ ρ I_p Ω (θ̇_z θ_y − θ̇_y θ_z) is Ω q̇ᵀ B q with B skew once
    interpolated.  Lagrange: d/dt(Ω B q) − Ω Bᵀ q̇ = 2 Ω B q̇ + Ω̇ B q, so G = 2B and
    K_Omega_dot = B.  (Lalanne & Ferraris write the unsymmetrised term ρ I_p Ω θ̇_z θ_y, which
    gives the same G but K_Omega_dot with the full ρ I_p in one off-diagonal block and none in
    the other: the two differ by the symmetric ½ Ω̇ ρ I_p (θ_y θ_z) coupling, a different
    definition of the spin angle at second order.)
    """
    G, K_dot = timoshenko.G, timoshenko.K_Omega_dot
    assert not is_zero(G)
    assert is_zero(G + G.T)
    assert is_zero(K_dot + K_dot.T)
    assert is_zero(K_dot - G / 2)


def rigid_body_modes():
    """Rigid motions of the free element, from θ_y = w', θ_z = −v'."""
    return {
        "translation v": sp.Matrix([1, 0, 0, 0, 1, 0, 0, 0]),
        "translation w": sp.Matrix([0, 1, 0, 0, 0, 1, 0, 0]),
        "rotation w = s (θ_y = 1)": sp.Matrix([0, 0, 1, 0, 0, L, 1, 0]),
        "rotation v = s (θ_z = −1)": sp.Matrix([0, 0, 0, -1, L, 0, 0, -1]),
    }


@pytest.mark.parametrize("name", list(rigid_body_modes()))
def test_rigid_body_modes_in_null_space_of_K(timoshenko, name):
    assert is_zero(timoshenko.K * rigid_body_modes()[name])


def test_null_space_of_K_is_exactly_the_rigid_modes(timoshenko):
    """Rank 4 at a generic point, and a rotation with the mirrored sign (v = s, θ_z = +1) strains it."""
    point = {L: sp.Rational(3, 10), E: 7, I_d: sp.Rational(2, 3), Phi: sp.Rational(5, 11)}
    assert timoshenko.K.subs(point).rank() == 4
    mirrored = sp.Matrix([0, 0, 0, 1, L, 0, 0, 1])
    assert not is_zero(timoshenko.K * mirrored)


def test_mass_of_rigid_translation(timoshenko):
    """qᵀ M q = ρ A L for a unit rigid translation (twice the kinetic energy at unit speed), any Φ."""
    for name in ("translation v", "translation w"):
        q = rigid_body_modes()[name]
        assert sp.cancel((q.T * timoshenko.M * q)[0, 0] - rho * A * L) == 0


def test_euler_bernoulli_limit_equals_published_matrices(timoshenko):
    """At Φ = 0 exactly: Przemieniecki's K, M (translation + rotary inertia), and G from Eq. 1.

    G of the Rayleigh beam: with θ_y = H' b and θ_z = −H' a (a = (v, v'), b = (w, w') nodal,
    H the Hermite cubics), Eq. 1's ½ ρ I_p Ω (θ̇_z θ_y − θ̇_y θ_z) integrates to
    ½ ρ I_p Ω (ḃᵀ R a − ȧᵀ R b), R = ∫ H'ᵀH' ds; Lagrange's equations give −ρ I_p Ω R ḃ in the
    a-equations and +ρ I_p Ω R ȧ in the b-equations: G = ρ I_p [[0, −R], [R, 0]].  With
    I_p = 2I this is Nelson's (1980) ρI/(15L) [36, 3L, 4L², L²] gyroscopic pattern.
    """
    at_zero = {Phi: 0}
    K_ref = both_planes(E * I_d / L**3 * bending_stiffness())
    M_ref = both_planes(rho * A * L / 420 * translational_mass()) + both_planes(rho * I_d * slope_matrix())
    G_ref = both_planes(-rho * I_p * slope_matrix(), rho * I_p * slope_matrix())
    assert is_zero(timoshenko.K.subs(at_zero) - K_ref)
    assert is_zero(timoshenko.M.subs(at_zero) - M_ref)
    assert is_zero(timoshenko.G.subs(at_zero) - G_ref)


def test_rayleigh_energy_file_gives_hermite_cubics(rayleigh):
    """The Rayleigh element's interpolation is the Hermite cubics (Przemieniecki ch. 5), mapped."""
    x = sp.Symbol("s", real=True)
    xi = x / L
    hermite = [1 - 3 * xi**2 + 2 * xi**3, L * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3, L * (-(xi**2) + xi**3)]
    N = rayleigh.model.interpolation.N
    w_row = sp.Matrix([[0] * 4 + hermite]) * T  # w(s) in element coordinates
    v_row = sp.Matrix([hermite + [0] * 4]) * T
    assert is_zero(N[1, :] - w_row)
    assert is_zero(N[0, :] - v_row)


def test_rayleigh_energy_file_equals_timoshenko_at_zero_shear(timoshenko, rayleigh):
    assert rayleigh.dofs == timoshenko.dofs
    assert set(rayleigh.matrices) == set(timoshenko.matrices)
    for name, mat in rayleigh.matrices.items():
        assert is_zero(mat - timoshenko.matrices[name].subs(Phi, 0)), name
    assert is_zero(rayleigh.F - timoshenko.F.subs(Phi, 0))


def test_geometric_stiffness_of_preload_equals_przemieniecki(timoshenko, preloaded):
    """(K(P) − K(0)) at Φ = 0 is Przemieniecki's P/(30L)[[36, 3L, −36, 3L], ...] in both planes."""
    P = sp.Symbol("P", real=True)
    assert preloaded.model.parameters[-1] == P
    K_geo = (preloaded.K - timoshenko.K).subs(Phi, 0)
    assert is_zero(K_geo - both_planes(P * slope_matrix()))
    for name in ("M", "G", "K_Omega_dot"):
        assert is_zero(preloaded.matrices[name] - timoshenko.matrices[name]), name
