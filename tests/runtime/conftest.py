"""Fixtures shared between the runtime tests' modules."""

import pytest


@pytest.fixture(scope="session")
def short_rotor_shooting():
    """(RotorForced, PeriodicOrbit): the balanced short rotor of test_rotor_periodic.py as a shooting problem of 128
    collocation steps per ball pass, and its orbit at 3000 rpm from a transient.  Built once for the doubling and
    continuation tests there and the harmonic-balance tests of test_rotor_hb.py, whose reference it is."""
    from rotors import RPM, short_rotor

    from rotorgen.runtime.nonlinear import rotor_periodic as rp

    rf = rp.forced_system(short_rotor(), n_steps=128)
    return rf, rp.periodic_orbit(rf, 3000 / RPM)


@pytest.fixture
def drawn(monkeypatch):
    """{file name: matplotlib Figure} of every plot a command draws in this test (the figures Job.plot returns,
    kept), so that a test can check what was drawn against the command's results."""
    from rotorgen.runtime.cli.common import Job

    figures, draw_and_save = {}, Job.plot

    def plot(job, name, draw, *args, **kwargs):
        figures[name] = draw_and_save(job, name, draw, *args, **kwargs)
        return figures[name]

    monkeypatch.setattr(Job, "plot", plot)
    return figures

