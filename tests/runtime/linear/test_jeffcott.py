"""The Jeffcott rotor: a point-mass disc at mid-span of a massless shaft on linear bearings.

Closed forms (Jeffcott 1919; e.g. Friswell, Penny, Garvey & Lees, *Dynamics of Rotating Machines*,
2010, §2.6 and §3.5), derived here:

* The shaft, simply supported and loaded by P at mid-span, deflects there by
  δ = P L³/(48 E I) + P L/(4 κ G A) (bending + shear: each half carries P/2 over L/2 as a
  cantilever, shear strain (P/2)/(κ G A)), so k_s = P/δ.  Two bearings of stiffness k_b carry
  P/2 each, so the disc sees k_s in series with 2 k_b:  1/k = 1/k_s + 1/(2 k_b).
* At mid-span of a symmetric shaft the disc's translation and tilt are uncoupled by symmetry,
  so the disc's J_d, J_p do not enter the translational mode and may be realistic.  The
  critical speed is Ω_c = √(k/m) for forward and backward whirl alike (no gyroscopic split).
* Unbalance m e at phase 0 spinning from w to v: F_w + i F_v → forces w: Re(m e Ω² e^{iΩt}),
  v: Re(−i m e Ω² e^{iΩt}).  With damping, the condensation above holds with complex
  stiffnesses: bearings k_b + iΩ c_b, shaft with Rayleigh β: (1 + iΩβ) k_s (its damping is
  β K_shaft, proportional to its stiffness), Rayleigh α: iΩ α m on the disc.  So
      W = m e Ω² / (k(Ω) − m Ω² + iΩ α m),  1/k(Ω) = 1/((1 + iΩβ) k_s) + 1/(2 (k_b + iΩ c_b)),
      V = −i W  (a forward circle of radius |W|).
  With c_b = β = 0 this is the textbook m e Ω² / |k − m Ω² + i c Ω| with c = α m.

Why 1e-8 holds.  The model is exact for this rotor except for the shaft's residual mass and
round-off: the Timoshenko element (shape functions from the static Timoshenko equations)
reproduces the static nodal deflections exactly, so condensing the massless shaft gives k_s
exactly.  "Massless" is ρ = 1e-4 kg/m³ (steel's 7810 / 8e7): the shaft then weighs
m_s = ρ A L ≈ 6e-8 kg against m = 20 kg, m_s/m ≈ 3e-9, and by Rayleigh's quotient its effect on
ω is below m_s/(2m) ≈ 1.5e-9 (the effective mass of a distributed mode is below its total
mass).  A smaller ρ does not help: the bearing nodes' rotations then carry only ρ I L of
inertia, their frequencies rise as ρ^(-1/2) and the round-off of the state-space eigenvalues
of the low modes grows with that spread (about 2e-9 at this ρ, 4e-8 at ρ = 1e-8).  The
unbalance response is a linear solve and is exact to round-off; the shaft's residual mass
enters it as m_s Ω² beside k − m Ω², which near resonance is amplified by m Ω² / |k − m Ω²|
(50 at 1 % from Ω_c): there the response tests use ρ = 1e-12 kg/m³ (m_s/m ≈ 4e-17), harmless to a
linear solve, whose conditioning depends on K and not on ρ.
"""

import numpy as np
import pytest

from rotorgen.runtime.system.assembly import assemble
from rotorgen.runtime.linear.campbell import campbell
from rotorgen.runtime.linear.modal import modes
from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.model.rotor import Damping, Disc, Material, Rotor, ShaftSection, Unbalance
from rotorgen.runtime.linear.unbalance import unbalance_response

E, G = 2.1e11, 8.1e10  # Pa: steel
RHO_MASSLESS = 1e-4  # kg/m³, for the modal tests: see the module docstring
RHO_RESPONSE = 1e-12  # kg/m³, for the unbalance response: see the module docstring
L, D = 0.6, 0.04  # m: span and diameter; L/D = 15, so shear is about 1 % of the deflection
M_DISC, J_D, J_P = 20.0, 0.05, 0.1  # kg, kg·m²: translation and tilt uncouple at mid-span
ME = 2e-4  # kg·m, unbalance
K_B = 5e7  # N/m, each bearing
REL = 1e-8

A = np.pi * D**2 / 4
I = np.pi * D**4 / 64
NU = E / (2 * G) - 1
# Hutchinson (2001), J. Appl. Mech. 68, 87-92, solid circle: κ = 6 (1 + ν)² / (7 + 12 ν + 4 ν²)
KAPPA = 6 * (1 + NU) ** 2 / (7 + 12 * NU + 4 * NU**2)


def shaft_stiffness(shear=True):
    """k_s = P / δ at mid-span of the simply supported shaft (bending + shear)."""
    delta = L**3 / (48 * E * I) + (L / (4 * KAPPA * G * A) if shear else 0.0)
    return 1.0 / delta


def jeffcott(shear=True, c_b=0.0, damping=Damping(), k_b=K_B, n_elements=2, rho=RHO_MASSLESS):
    mat = Material(E=E, rho=rho, G_shear=G)
    bearings = tuple(LinearBearing(node, k_b * np.eye(2), c_b * np.eye(2)) for node in (0, n_elements))
    return Rotor(
        sections=(ShaftSection(L, D, mat, n_elements=n_elements, kappa=KAPPA, shear=shear),),
        discs=(Disc(n_elements // 2, M_DISC, J_D, J_P),),
        bearings=bearings,
        unbalances=(Unbalance(n_elements // 2, ME, 0.0),),
        damping=damping,
    )


def critical_speed(shear=True, k_b=K_B):
    k = 1.0 / (1.0 / shaft_stiffness(shear) + 1.0 / (2 * k_b))
    return np.sqrt(k / M_DISC)


def test_residual_shaft_mass_is_negligible():
    """The bound used in the docstring: m_s / (2 m) is well below the tolerance."""
    assert RHO_MASSLESS * A * L / (2 * M_DISC) < 0.2 * REL


@pytest.mark.parametrize("shear", [True, False])
@pytest.mark.parametrize("n_elements", [2, 4])
def test_critical_speed_is_sqrt_k_over_m(shear, n_elements):
    omega_c = critical_speed(shear)
    result = campbell(assemble(jeffcott(shear, n_elements=n_elements)), np.linspace(0.0, 2 * omega_c, 21), n_modes=2)
    crossings = result.critical_speeds
    assert len(crossings) == 2  # the forward and the backward branch, degenerate here
    for c in crossings:
        assert c.speed == pytest.approx(omega_c, rel=REL)
        assert c.frequency_hz == pytest.approx(omega_c / (2 * np.pi), rel=REL)


def test_shear_is_resolved():
    """The shear term moves Ω_c by far more than the tolerance: the check above sees it."""
    assert abs(critical_speed(True) / critical_speed(False) - 1) > 1e4 * REL


def test_natural_frequency_is_speed_independent():
    """No gyroscopic coupling of the translational mode at mid-span: ω = √(k/m) at every speed."""
    omega_c = critical_speed()
    a = assemble(jeffcott())
    for speed in (0.0, 0.5 * omega_c, 3 * omega_c):
        m = modes(a, speed, n_modes=2)
        np.testing.assert_allclose(m.natural_frequency, omega_c, rtol=REL)


def closed_form_response(speeds, c_b=0.0, alpha=0.0, beta=0.0, shear=True):
    """Complex amplitude W of w at the disc (V = −i W), from the complex series stiffness."""
    ks = (1 + 1j * speeds * beta) * shaft_stiffness(shear)
    kb = K_B + 1j * speeds * c_b
    k = 1.0 / (1.0 / ks + 1.0 / (2 * kb))
    return M_DISC * (ME / M_DISC) * speeds**2 / (k - M_DISC * speeds**2 + 1j * speeds * alpha * M_DISC)


@pytest.mark.parametrize(
    "c_b, alpha, beta",
    [(0.0, 30.0, 0.0), (2e3, 0.0, 0.0), (0.0, 0.0, 2e-5), (1.5e3, 10.0, 1e-5)],
    ids=["rayleigh_alpha", "bearing_damping", "rayleigh_beta", "all_three"],
)
def test_unbalance_amplitude_and_phase(c_b, alpha, beta):
    omega_c = critical_speed()
    speeds = omega_c * np.array([0.3, 0.9, 0.99, 1.0, 1.01, 1.1, 2.5])
    response = unbalance_response(assemble(jeffcott(c_b=c_b, damping=Damping(alpha=alpha, beta=beta), rho=RHO_RESPONSE)), speeds)
    W = closed_form_response(speeds, c_b, alpha, beta)
    disc = 1
    np.testing.assert_allclose(response.amplitude(disc, "w"), np.abs(W), rtol=REL)
    np.testing.assert_allclose(response.amplitude(disc, "v"), np.abs(W), rtol=REL)
    np.testing.assert_allclose(response.phase(disc, "w"), np.angle(W), rtol=0, atol=REL)
    np.testing.assert_allclose(response.phase(disc, "v"), np.angle(-1j * W), rtol=0, atol=REL)


def test_textbook_form_with_viscous_damping():
    """α-damping alone: |W| = m e Ω² / |k − mΩ² + i c Ω| with c = α m, phase lag 90° at Ω_c."""
    alpha = 30.0
    c = alpha * M_DISC
    omega_c = critical_speed()
    k = M_DISC * omega_c**2
    speeds = omega_c * np.array([0.5, 1.0, 2.0])
    response = unbalance_response(assemble(jeffcott(damping=Damping(alpha=alpha), rho=RHO_RESPONSE)), speeds)
    expected = ME * speeds**2 / np.abs(k - M_DISC * speeds**2 + 1j * c * speeds)
    np.testing.assert_allclose(response.amplitude(1, "w"), expected, rtol=REL)
    assert response.phase(1, "w")[1] == pytest.approx(-np.pi / 2, abs=REL)


def test_unbalance_orbit_is_a_forward_circle():
    omega_c = critical_speed()
    speeds = omega_c * np.array([0.5, 1.0, 2.0])
    response = unbalance_response(assemble(jeffcott(c_b=2e3, rho=RHO_RESPONSE)), speeds)
    orbit = response.orbit
    disc = 1
    np.testing.assert_allclose(orbit.backward[:, disc], 0.0, atol=REL * orbit.forward[:, disc].max())
    np.testing.assert_allclose(orbit.minor[:, disc], orbit.major[:, disc], rtol=REL)
    assert np.all(orbit.minor[:, disc] > 0)  # > 0: forward (from w towards v, the spin's sense)
    np.testing.assert_allclose(orbit.forward[:, disc], np.abs(closed_form_response(speeds, c_b=2e3)), rtol=REL)


def test_stiff_bearing_limit():
    """A stiff bearing is not a rigid support: with k_b = 1e4 k_s, k lies k_s/(2 k_b) = 5e-5 below
    the rigid-support k_s (series formula, to first order); the model's response follows the
    series formula to 1e-8, so it resolves what a stiff bearing leaves of the support's give.
    (Checked on the response, a linear solve: the eigenvalues of a rotor whose bearing nodes carry
    only the residual mass ρ A L against 1e4 k_s are round-off limited to about 2e-8.)"""
    k_s = shaft_stiffness()
    k_b = 1e4 * k_s
    k = 1.0 / (1.0 / k_s + 1.0 / (2 * k_b))
    assert 1 - k / k_s == pytest.approx(k_s / (2 * k_b), rel=1e-4)
    alpha = 30.0
    speeds = np.sqrt(k / M_DISC) * np.array([0.5, 1.0, 2.0])
    response = unbalance_response(assemble(jeffcott(k_b=k_b, damping=Damping(alpha=alpha), rho=RHO_RESPONSE)), speeds)
    expected = ME * speeds**2 / np.abs(k - M_DISC * speeds**2 + 1j * alpha * M_DISC * speeds)
    np.testing.assert_allclose(response.amplitude(1, "w"), expected, rtol=REL)
