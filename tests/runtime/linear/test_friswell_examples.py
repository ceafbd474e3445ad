"""Published natural frequencies: Friswell, Penny, Garvey & Lees, *Dynamics of Rotating Machines* (CUP 2010), ch. 5.

The book's examples 5.9.1 (p. 206), 5.9.2 (p. 208), 5.9.3 (p. 209), 5.9.5 (p. 212) and 5.9.9 (p. 218): a steel shaft
1.5 m long, 50 mm in diameter (E = 211 GN/m², G = 81.2 GN/m², ρ = 7,810 kg/m³), steel discs 70 mm thick on a 50 mm
bore, of 280 mm and 350 mm diameter, on linear bearings; natural frequencies at 0 and 4,000 rev/min, mode by mode.
The printed values are taken as typed into ROSS's test-suite (petrobras/ross, ``ross/tests/test_examples.py``,
which cites the book's pages): rad/s for 5.9.1, 5.9.2 and 5.9.9, Hz for 5.9.3 and 5.9.5; the book itself was not at
hand.  5.9.4 (cross-coupled bearings) is left out: the coefficients in ROSS's transcription do not give its
printed frequencies in either program.

The book's model, which these numbers come from: 6 Timoshenko elements with Cowper's (1966) shear coefficient
κ = 6(1 + ν)/(7 + 6ν), and each disc a rigid cylinder, J_p = m(D² + d²)/8, J_d = J_p/2 + m h²/12.  That model was
identified here by trying Hutchinson's and Cowper's κ and 6, 12 and 48 elements: only 6 elements with Cowper's κ
reproduce every printed digit (Hutchinson's κ misses by 1e-4 to 3e-4, 48 elements by up to 5e-4, since the book's
numbers carry its own discretisation error).

Tolerance: one unit in the last printed digit of each value.  Half a unit was tried first and failed for two
values, by 1.3e-3 rad/s (716.7863 against 716.78, 5.9.1) and 1.7e-4 Hz (78.7548 against 78.76, 5.9.3); the book's
last digit is itself good to one unit only: at rest the v-plane modes of 5.9.2 are those of 5.9.1 (the same
1 MN/m bearings in that plane, no gyroscopic coupling at rest), and the book prints that mode as 716.78 in 5.9.1
and as 716.79 in 5.9.2.
"""

import numpy as np
import pytest

from rotorgen.runtime.system.assembly import assemble
from rotorgen.runtime.linear.modal import modes
from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.model.rotor import Disc, Material, Rotor, ShaftSection

RHO = 7810.0
STEEL = Material(E=211e9, rho=RHO, G_shear=81.2e9)
RPM = np.pi / 30
ZERO = np.zeros((2, 2))


def disc(node, D, d=0.05, h=0.07):
    m = RHO * np.pi / 4 * (D**2 - d**2) * h
    J_p = m * (D**2 + d**2) / 8
    return Disc(node, m, J_p / 2 + m * h**2 / 12, J_p)


def bearing(node, k_v, k_w, c=0.0):
    return LinearBearing(node, np.diag([k_v, k_w]), c * np.eye(2))


def two_disc_rotor(k_v=1e6, k_w=1e6, c=0.0):
    """Examples 5.9.1–5.9.5: discs of 280 and 350 mm at 0.5 and 1.0 m, bearings at the ends (nodes 0 and 6)."""
    return Rotor(sections=(ShaftSection(1.5, 0.05, STEEL, n_elements=6, kappa="cowper"),),
                 discs=(disc(2, 0.28), disc(4, 0.35)), bearings=(bearing(0, k_v, k_w, c), bearing(6, k_v, k_w, c)))


def overhung_rotor():
    """Example 5.9.9: bearings of 10 MN/m at 0 and 1.0 m, the 350 mm disc at the free end, 1.5 m."""
    return Rotor(sections=(ShaftSection(1.5, 0.05, STEEL, n_elements=6, kappa="cowper"),),
                 discs=(disc(6, 0.35),), bearings=(bearing(0, 1e7, 1e7), bearing(4, 1e7, 1e7)))


def assert_printed(ours, printed):
    """Each computed value within one unit of the last digit printed (the values given as strings)."""
    for k, (x, text) in enumerate(zip(ours, printed)):
        decimals = len(text.split(".")[1]) if "." in text else 0
        unit = 10.0**-decimals
        assert abs(x - float(text)) <= unit * (1 + 1e-9), f"mode {k + 1}: {x:.6f} against the printed {text} (±{unit:g})"


CASES = {
    # name: (rotor, speed rpm, quantity, printed values)
    "5.9.1 at rest": (two_disc_rotor, 0, "rad/s", "86.66 86.66 274.31 274.31 716.78 716.78"),
    "5.9.1 at 4000 rpm": (two_disc_rotor, 4000, "rad/s", "85.39 87.80 251.78 294.71 600.18 827.08"),
    "5.9.2 at rest": (lambda: two_disc_rotor(1e6, 8e5), 0, "rad/s", "82.65 86.66 254.52 274.31 679.49 716.79"),
    "5.9.2 at 4000 rpm": (lambda: two_disc_rotor(1e6, 8e5), 4000, "rad/s", "82.33 86.86 239.64 287.25 583.49 806.89"),
    "5.9.3 at 4000 rpm": (lambda: two_disc_rotor(1e6, 2e5), 4000, "Hz", "8.545 13.77 22.35 44.06 78.76 120.4"),
    "5.9.9 at rest": (overhung_rotor, 0, "rad/s", "90.14 90.14 630.73 630.73 830.43 830.43"),
    "5.9.9 at 4000 rpm": (overhung_rotor, 4000, "rad/s", "76.19 103.91 565.99 634.23 647.75 1174.2"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_natural_frequencies_as_published(case):
    make, rpm, unit, printed = CASES[case]
    m = modes(assemble(make()), rpm * RPM, n_modes=6)
    ours = m.natural_frequency / (2 * np.pi if unit == "Hz" else 1.0)
    assert_printed(ours, printed.split())


@pytest.mark.parametrize("rpm, natural, damped", [
    (0, "13.91 13.91 48.18 48.18 137.06 137.06", "13.89 13.89 46.54 46.54 103.22 103.22"),
    (4000, "13.70 14.09 43.61 52.18 122.37 149.81", "13.68 14.07 41.98 50.65 104.25 105.66"),
])
def test_damped_bearings_example_5_9_5(rpm, natural, damped):
    """Example 5.9.5: the bearings of 5.9.1 with 3 kN·s/m damping: undamped natural frequencies |λ|/2π and damped
    natural frequencies Im λ/2π (Hz), both printed."""
    m = modes(assemble(two_disc_rotor(c=3e3)), rpm * RPM, n_modes=6)
    assert_printed(m.natural_frequency / (2 * np.pi), natural.split())
    assert_printed(m.frequency_hz, damped.split())
