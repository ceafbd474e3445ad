"""The autonomous rotor's first-order form, the system its limit cycles are shot on (runtime/nonlinear/whirl.py)."""

import numpy as np
import pytest

from rotorgen.runtime.nonlinear.whirl import rotor_first_order


def test_rotor_first_order_form_satisfies_the_autonomous_residual():
    """The bundled turbocharger without unbalance (seal with its eccentricity-dependent added mass, averaged ball
    bearings): at random states q̈ = f(z)[n:] makes the residual r(q, q̇, q̈, Ω) of the autonomous rotor vanish, i.e.
    the Woodbury solve equals a direct solve with the state-dependent mass (rotorgen.runtime.nonlinear.equilibria)."""
    from dataclasses import replace

    from rotorgen.runtime.nonlinear import equilibria
    from rotorgen.runtime.cli.common import bundled_example
    from rotorgen.runtime.model.toml_io import load
    from rotorgen.runtime.system.system import System

    system = System(replace(load(bundled_example()), unbalances=()))
    auto = equilibria.autonomous(system, "averaged")
    f = rotor_first_order(auto, system.M)
    n = system.n
    rng = np.random.default_rng(3)
    for speed in (1000.0, 2000.0):
        q, qd = rng.normal(scale=2e-5, size=n), rng.normal(scale=2e-2, size=n)
        zdot = np.asarray(f(np.concatenate([q, qd]), [speed])).ravel()
        assert zdot[:n] == pytest.approx(qd, abs=0)
        r = np.asarray(auto.residual(q, qd, zdot[n:], speed)).ravel()
        scale = np.max(np.abs(np.asarray(auto.residual(q, qd, np.zeros(n), speed))))
        assert np.max(np.abs(r)) < 1e-10 * scale
        M_q = np.asarray(auto.linearization(q, speed)[2])  # ∂r/∂q̈: M plus the seal's added mass at this q
        assert np.max(np.abs(M_q - system.M)) > 0  # the seal's added mass is there: the test is not of M alone
