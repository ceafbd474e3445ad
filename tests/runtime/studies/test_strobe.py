"""One strobed run (runtime/studies/strobe.py): the Hermite samples against the stored steps and Poincaré's times."""

import numpy as np

from rotorgen.runtime.studies.strobe import strobe
from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient import integrate
from rotorgen.runtime.transient.post import poincare
from rotors import small_rotor


def test_strobe_samples_the_steps_exactly_and_at_poincares_times():
    """With T a whole number of steps the samples fall on steps, where the Hermite interpolant is the stored q;
    once per revolution they fall at the times of transient_post.poincare."""
    h = 1e-4
    speed = 2 * np.pi / (200 * h)  # T = 200 steps
    tr = integrate.run(System(small_rotor()), h=h, t_end=0.1, speed=speed, compile=False)
    times, values = strobe(tr, 1, "v", 2 * np.pi / speed, 0.5)
    steps = np.rint(times / h).astype(int)
    np.testing.assert_allclose(values, tr.q[steps, 4], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(times, poincare(tr, 1, skip=0.5).t, rtol=1e-12)
