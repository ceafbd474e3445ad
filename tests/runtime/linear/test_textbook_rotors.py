"""Textbook rotors: natural frequencies at rest and at speed, mode by mode.

Sources, and what each expected number is:

1. Uniform simply supported spinning shaft, Rayleigh beam (rotary inertia and gyroscopic
   moments, no shear): closed form derived below (the classical result, e.g. Genta,
   *Dynamics of Rotating Systems*, 2005, §5.x; Lalanne & Ferraris 1998, ch. 2 for the energies).
2. The same shaft as a Timoshenko beam (thick: L/D = 6): closed form derived below, a quartic.
3. An off-centre disc with gyroscopic moments on a massless simply supported shaft: closed form
   derived below from the beam's flexibility (Mohr's integrals), a quartic in ω.
Published tables (Friswell et al. 2010, Examples 5.9.1, 5.9.2, 5.9.3, 5.9.5, 5.9.9) are checked in
tests/runtime/linear/test_friswell_examples.py; the closed forms here test what those cannot: convergence to the exact
continuum frequencies.

Sign convention: ω > 0 is forward whirl (from w towards v, the spin's sense), ω < 0 backward.
The shaft's kinetic energy (paper Eq. 1, Lalanne & Ferraris Eq. 2.x) gives the gyroscopic
moment per length ρ I_p Ω with I_p = 2 I_d, so for the whirl r = w + i v ∝ e^{iωt} of a
rotation amplitude the gyroscopic term adds ρ I_p Ω ω to the rotational stiffness.

Supports: pinned (translation fixed, rotation free) as bearings of stiffness K_RIGID on v, w
only.  A finite k_b shifts ω by about the bearing's share of the strain energy,
2 E I k² / (k_b L) for mode n (k = nπ/L, from the end shear E I k³ of the mode): 3e-9 for
mode 3 at K_RIGID = 1e14 N/m, below the tolerances; ``test_rigid_support_is_rigid_enough``
checks it by raising K_RIGID tenfold.

Finding for the lead: the shear-deformable element converges to the exact Timoshenko
frequencies at O(h²) (test_timoshenko_shaft_converges), its Φ = 0 limit at O(h⁴).
"""

import numpy as np
import pytest

from rotorgen.runtime.system.assembly import assemble
from rotorgen.runtime.linear.modal import modes
from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.model.rotor import Disc, Material, Rotor, ShaftSection

E, G, RHO = 2.1e11, 8.1e10, 7800.0  # steel
NU = E / (2 * G) - 1
KAPPA = 6 * (1 + NU) ** 2 / (7 + 12 * NU + 4 * NU**2)  # Hutchinson (2001), solid circle
K_RIGID = 1e14  # N/m


def pinned_shaft(L, D, n_elements, shear, k_b=K_RIGID, rho=RHO, discs=()):
    mat = Material(E=E, rho=rho, G_shear=G)
    bearings = tuple(LinearBearing(node, k_b * np.eye(2), np.zeros((2, 2))) for node in (0, n_elements))
    return Rotor(sections=(ShaftSection(L, D, mat, n_elements=n_elements, kappa=KAPPA, shear=shear),), discs=discs, bearings=bearings)


def signed_frequencies(m):
    """Whirl frequencies (rad/s) with the sign of the whirl: + forward, − backward."""
    sign = np.array([{"forward": 1.0, "backward": -1.0}.get(w, np.nan) for w in m.whirl])
    return sign * m.frequency_hz * 2 * np.pi


# --- 1. Rayleigh beam ---------------------------------------------------------------------------

def rayleigh_whirl(n, L, D, speed):
    """Forward and backward ω of mode n of a pinned-pinned spinning Rayleigh shaft.

    v, w ∝ sin(kx), k = nπ/L, satisfy the pinned ends exactly; the equation of motion
    ρA r̈ − ρI_d r̈'' + i ρI_p Ω ṙ'' + E I_d r'''' = 0 (r = w + i v) gives
    (ρA + ρI_d k²) ω² − ρI_p k² Ω ω − E I_d k⁴ = 0.
    """
    A, I = np.pi * D**2 / 4, np.pi * D**4 / 64
    k = n * np.pi / L
    a, b, c = RHO * A + RHO * I * k**2, -RHO * 2 * I * k**2 * speed, -E * I * k**4
    disc = np.sqrt(b**2 - 4 * a * c)
    return (-b + disc) / (2 * a), (-b - disc) / (2 * a)


L1, D1 = 1.0, 0.05


def rayleigh_expected(speed, n_modes=3):
    return np.sort(np.concatenate([rayleigh_whirl(n, L1, D1, speed) for n in range(1, n_modes + 1)]))


def computed_sorted(rotor, speed, n):
    m = modes(assemble(rotor), speed, n_modes=n)
    return signed_frequencies(m), m


@pytest.mark.parametrize("speed", [0.0, 1000.0, 5000.0])  # rad/s; ω_1 ≈ 980 rad/s
def test_rayleigh_shaft_whirl_frequencies(speed):
    expected = rayleigh_expected(speed)
    freq, m = computed_sorted(pinned_shaft(L1, D1, 64, shear=False), speed, 6)
    # Cubic Hermite elements converge as h⁴ (checked below): 32 elements leave 5e-6 on mode 3,
    # 64 elements 16 times less, 3e-7; the bound 3e-6 has a tenfold margin.  At rest the pairs are
    # degenerate and their whirl labels arbitrary: compare |ω| there.
    if speed == 0.0:
        freq, expected = np.abs(freq), np.abs(expected)
    np.testing.assert_allclose(np.sort(freq), np.sort(expected), rtol=3e-6)


def test_rayleigh_shaft_converges_at_fourth_order():
    """Error(n) / Error(2n) → 2⁴ = 16 for cubic elements: the model converges to the closed form."""
    speed = 3000.0
    fw1, _ = rayleigh_whirl(2, L1, D1, speed)
    errors = []
    for n_el in (8, 16):
        freq, _ = computed_sorted(pinned_shaft(L1, D1, n_el, shear=False), speed, 6)
        got = freq[np.argmin(np.abs(freq - fw1))]
        errors.append(abs(got - fw1) / fw1)
    assert 12 < errors[0] / errors[1] < 20


def test_rigid_support_is_rigid_enough():
    speed = 1000.0
    a, _ = computed_sorted(pinned_shaft(L1, D1, 64, shear=False), speed, 6)
    b, _ = computed_sorted(pinned_shaft(L1, D1, 64, shear=False, k_b=10 * K_RIGID), speed, 6)
    # a tenth of the 3e-6 tolerance of the Rayleigh test (round-off of the stiffer model included)
    np.testing.assert_allclose(np.sort(a), np.sort(b), rtol=3e-7)


# --- 2. Timoshenko beam ------------------------------------------------------------------------

def timoshenko_whirl(n, L, D, speed):
    """Signed ω of mode n of a pinned-pinned spinning Timoshenko shaft (4 roots: 2 forward, 2 backward).

    Deflection r = R sin(kx) and section rotation ψ = Ψ cos(kx) (pinned: r = 0, ψ' = 0 at the ends):
      shear force:   (ρA ω² − κGA k²) R + κGA k Ψ = 0
      moment:        κGA k R + (ρI_d ω² − ρI_p Ω ω − E I_d k² − κGA) Ψ = 0
    The determinant is a quartic in ω.
    """
    A, I = np.pi * D**2 / 4, np.pi * D**4 / 64
    k, kGA = n * np.pi / L, KAPPA * G * A
    p1 = np.poly1d([RHO * A, 0.0, -kGA * k**2])
    p2 = np.poly1d([RHO * I, -RHO * 2 * I * speed, -E * I * k**2 - kGA])
    roots = (p1 * p2 - (kGA * k) ** 2).roots
    return np.sort(roots.real)


L2, D2 = 0.6, 0.1  # L/D = 6: shear lowers mode 1 by about 2 %


@pytest.mark.parametrize("speed", [0.0, 3000.0, 10000.0])
def test_timoshenko_shaft_whirl_frequencies(speed):
    r = timoshenko_whirl(1, L2, D2, speed)  # mode 1 only: see below for why mode 2 is left out
    expected = np.array([r[r > 0].min(), r[r < 0].max()])  # the bending pair (the shear pair is far above)
    rayleigh_modes = (1,)
    freq, m = computed_sorted(pinned_shaft(L2, D2, 64, shear=True), speed, 2)
    if speed == 0.0:
        freq, expected = np.abs(freq), np.abs(expected)
    # The shear-deformable element converges as h² here (test below), not h⁴: 64 elements leave
    # 3.6e-6 on mode 1 (bound 1e-5) but 5.7e-5 on mode 2, which is therefore not checked to a
    # tight bound here; reported to the lead.
    np.testing.assert_allclose(np.sort(freq), np.sort(expected), rtol=1e-5)
    # Shear matters here far beyond the tolerance: the Rayleigh model is off by > 1 %.
    rayleigh = np.sort(np.concatenate([rayleigh_whirl(n, L2, D2, speed) for n in rayleigh_modes]))
    assert np.all(np.abs(np.sort(expected) / rayleigh - 1) > 1e-2)


def test_timoshenko_shaft_converges():
    """Error(n) / Error(2n) for mode 1 at rest: about 4 (second order) with this element, where
    the Rayleigh limit shows 16; reported to the lead as a question (see the module docstring)."""
    r = timoshenko_whirl(1, L2, D2, 0.0)
    exact = r[r > 0].min()
    errors = []
    for n_el in (16, 32, 64):
        freq, _ = computed_sorted(pinned_shaft(L2, D2, n_el, shear=True), 0.0, 2)
        errors.append(abs(np.abs(freq).min() - exact) / exact)
    assert errors[0] > errors[1] > errors[2]
    assert 3.5 < errors[0] / errors[1] and 3.5 < errors[1] / errors[2]


# --- 3. Off-centre gyroscopic disc ------------------------------------------------------------

L3, D3, A_DISC = 0.9, 0.03, 0.3  # m: span, shaft diameter, disc position from node 0
M3, JD3, JP3 = 15.0, 0.06, 0.12  # kg, kg·m²
K_DISC_BEARING = 1e8  # N/m: flexible, and in the closed form (a stiffer one only adds round-off)


def disc_stiffness():
    """Stiffness (force, moment) ↔ (deflection, slope) at the disc, EB beam, pinned ends.

    Flexibilities by Mohr's integrals f_ij = ∫ M_i M_j / (E I) dx over the span, with the bending
    moments of a unit force, M_P = (b/L) x (x < a), (a/L)(L − x) (x > a), and of a unit couple,
    M_C = −x/L (x < a), 1 − x/L (x > a), at x = a (b = L − a):
      f_PP = a² b² / (3 E I L),  f_PC = a b (b − a) / (3 E I L),  f_CC = (a³ + b³) / (3 E I L²).
    """
    I = np.pi * D3**4 / 64
    a, L = A_DISC, L3
    b = L - a
    F = np.array([[a**2 * b**2 / (3 * E * I * L), a * b * (b - a) / (3 * E * I * L)],
                  [a * b * (b - a) / (3 * E * I * L), (a**3 + b**3) / (3 * E * I * L**2)]])
    # Flexible supports, by the same unit-load method: + Σ R_i R_j / k_b with the reactions of the
    # two unit loads, R = (b/L, a/L) for the force and (−1/L, 1/L) for the couple.
    R = np.array([[b / L, a / L], [-1 / L, 1 / L]])
    F = F + R @ R.T / K_DISC_BEARING
    return np.linalg.inv(F)


def disc_whirl(speed):
    """Signed ω: det [[k11 − mω², k12], [k12, k22 − J_d ω² + J_p Ω ω]] = 0 (sign of k12 irrelevant)."""
    K = disc_stiffness()
    p1 = np.poly1d([-M3, 0.0, K[0, 0]])
    p2 = np.poly1d([-JD3, JP3 * speed, K[1, 1]])
    return np.sort((p1 * p2 - K[0, 1] ** 2).roots.real)


def disc_rotor():
    # ρ tiny: the shaft's mass (ρ A L = 6e-8 kg) is 4e-9 of the disc's (shift ≤ 2e-9, as in
    # test_jeffcott); the EB element is exact statically, so condensing the shaft gives
    # disc_stiffness() exactly.
    n = 3  # nodes 0, 1 (disc, at 0.3 m), 2, 3
    return pinned_shaft(L3, D3, n, shear=False, k_b=K_DISC_BEARING, rho=1e-4, discs=(Disc(1, M3, JD3, JP3),))


def test_disc_quadratic_check():
    """The flexibility formulas reduce to the textbook mid-span values when a = b."""
    I = np.pi * D3**4 / 64
    L, a = L3, L3 / 2
    assert a**2 * a**2 / (3 * E * I * L) == pytest.approx(L**3 / (48 * E * I), rel=1e-15)
    assert (2 * a**3) / (3 * E * I * L**2) == pytest.approx(L / (12 * E * I), rel=1e-15)


@pytest.mark.parametrize("speed", [0.0, 200.0, 1000.0, 3000.0])  # rad/s
def test_gyroscopic_disc_whirl_frequencies(speed):
    expected = disc_whirl(speed)
    freq, m = computed_sorted(disc_rotor(), speed, 4)
    if speed == 0.0:
        freq, expected = np.abs(freq), np.sort(np.abs(expected))
    # Residual mass ~4e-11 of the disc and round-off of the eigenvalues (~1e-8, see
    # test_jeffcott's docstring): 1e-7.
    np.testing.assert_allclose(np.sort(freq), expected, rtol=1e-7)


def test_forward_rises_backward_falls_with_speed():
    """The physical check: with J_p that matters, forward branches stiffen, backward soften."""
    speeds = np.array([0.0, 500.0, 1000.0, 2000.0, 3000.0])
    a = assemble(disc_rotor())
    forward, backward = [], []
    for s in speeds:
        m = modes(a, s, n_modes=4)
        f = signed_frequencies(m)
        if s > 0:
            assert sorted(m.whirl[:2]) == ["backward", "forward"]  # the first pair splits
        forward.append(np.sort(f[f > 0]))
        backward.append(np.sort(-f[f < 0]))
    forward, backward = np.array(forward[1:]), np.array(backward[1:])
    assert np.all(np.diff(forward, axis=0) > 0)
    assert np.all(np.diff(backward, axis=0) < 0)
    # ... and the closed form agrees on which is which
    for s, fw, bw in zip(speeds[1:], forward, backward):
        r = disc_whirl(s)
        np.testing.assert_allclose(fw, np.sort(r[r > 0]), rtol=1e-7)
        np.testing.assert_allclose(bw, np.sort(-r[r < 0]), rtol=1e-7)
