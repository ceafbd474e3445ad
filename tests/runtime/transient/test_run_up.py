"""Order tracking of a run-up (transient_post.run_up) on signals whose 1× content is known in closed form."""

import math

import numpy as np
import pytest

from rotorgen.runtime.cli.common import bundled_example
from rotorgen.runtime.model.toml_io import load
from rotorgen.runtime.transient.post import run_up, run_up_spectra

OMEGA0, OMEGA_DOT, T_END = 100.0, 200.0, 1.0  # rad/s, rad/s², s: 955 → 2865 rpm


class Signal:
    """A stand-in for a Transient: times, speed programme and v, w at one node given as functions of (t, φ)."""

    def __init__(self, v, w, dt=2e-5, p=(OMEGA0, OMEGA_DOT)):
        self.system = type("System", (), {"rotor": load(bundled_example())})  # for the spectra's rotor lines
        self.p = np.array(p, float)
        self.t = np.arange(0.0, T_END + dt / 2, dt)
        phi = self.p[0] * self.t + 0.5 * self.p[1] * self.t**2
        self.x = {"v": v(self.t, phi), "w": w(self.t, phi)}

    def dof(self, node, name):
        return self.x[name]


def middle_time(k):
    """t at φ = 2π(k + ½) for φ = Ω₀ t + ½ Ω̇ t² (the quadratic's positive root)."""
    phi = 2 * math.pi * (k + 0.5)
    return (-OMEGA0 + math.sqrt(OMEGA0**2 + 2 * OMEGA_DOT * phi)) / OMEGA_DOT


def test_constant_amplitudes_phases_and_speeds_in_closed_form():
    """v = 10 µm + A cos(φ + 0.4) + 0.3 A cos(3φ − 1), w = B sin φ during a ramp: the 1× amplitude is A and B, the
    phase 0.4 and −π/2 (other orders and the offset drop out), w's peak-to-peak 2B, and each revolution's speed
    Ω₀ + Ω̇ t at the time where φ = 2π(k + ½), all to the interpolation error of a 2e-5 s grid."""
    A, B = 3e-5, 2e-5
    r = run_up(Signal(lambda t, f: 1e-5 + A * np.cos(f + 0.4) + 0.3 * A * np.cos(3 * f - 1), lambda t, f: B * np.sin(f)), 4)
    phi_end = OMEGA0 * T_END + 0.5 * OMEGA_DOT * T_END**2
    assert len(r.t) == math.floor(phi_end / (2 * math.pi))  # every whole revolution from φ = 0
    np.testing.assert_allclose(r.amplitude_v, A, rtol=1e-5)
    np.testing.assert_allclose(r.amplitude_w, B, rtol=1e-5)
    np.testing.assert_allclose(r.phase_v, 0.4, atol=1e-5)
    np.testing.assert_allclose(r.phase_w, -math.pi / 2, atol=1e-5)
    np.testing.assert_allclose(r.peak_to_peak_w, 2 * B, rtol=1e-5)
    t_mid = np.array([middle_time(k) for k in range(len(r.t))])
    np.testing.assert_allclose(r.t, t_mid, atol=1e-9)
    np.testing.assert_allclose(r.speed_rpm, (OMEGA0 + OMEGA_DOT * t_mid) * 30 / math.pi, rtol=1e-9)


def test_a_growing_amplitude_is_tracked_within_its_variation_over_the_revolution():
    """A(t) = A0 (1 + 2t): the 1× coefficient of a revolution is A at its middle within ½ |dA/dφ| (the run_up
    docstring's bound: the linear part of A over the revolution adds (dA/dφ) i e^{−iβ}/2 to the coefficient)."""
    A0 = 1e-5
    r = run_up(Signal(lambda t, f: A0 * (1 + 2 * t) * np.cos(f), lambda t, f: 0 * t), 4)
    dA_dphi = 2 * A0 / (OMEGA0 + OMEGA_DOT * r.t)  # dA/dt / Ω
    assert np.all(np.abs(r.amplitude_v - A0 * (1 + 2 * r.t)) <= 0.5 * dA_dphi * 1.001)


def test_bad_runs_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="positive speed throughout"):
        run_up(Signal(np.cos, np.sin, p=(100.0, -200.0)), 4)  # a coast-down through rest
    with pytest.raises(ValueError, match="samples a revolution; at least 8"):
        run_up(Signal(lambda t, f: np.cos(f), lambda t, f: np.sin(f), dt=5e-3), 4)


def test_run_up_spectra_follow_the_1x_line_window_by_window():
    """A pure 1× signal during the ramp: each window's spectrum peaks at the window's mean speed / 2π (within
    its resolution and the speed's change across the window), and its 1× line is drawn there."""
    A = 1e-5
    spectra, speeds = run_up_spectra(Signal(lambda t, f: A * np.cos(f), lambda t, f: 0 * t), 4, "v", windows=5)
    assert len(spectra) == 5
    np.testing.assert_allclose(speeds, (OMEGA0 + OMEGA_DOT * (np.arange(5) + 0.5) / 5 * T_END) * 30 / math.pi, rtol=1e-4)
    for s, rpm in zip(spectra, speeds):
        f_1x = rpm / 60
        change = OMEGA_DOT * (s.t_end - s.t_start) / (2 * math.pi)  # Hz swept within the window
        assert abs(s.frequency_hz[np.argmax(s.amplitude)] - f_1x) <= s.resolution_hz + change / 2
        assert s.lines["1×"] == pytest.approx(f_1x, rel=1e-9)
