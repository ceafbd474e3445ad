"""benchmarks/contact_onsets.py's prototype: its schemes have their orders, and it locates a ball's δ = 0 crossing
where the closed form puts it.

- Orders (Hairer & Wanner, *Solving ODEs II*, §IV.6, Eq. 6.16: the 5-stage SDIRK is of order 4; the trapezoidal
  rule of order 2): on the undamped oscillator q̈ = −ω² q from (1, 0), exact q = cos ωt, halving h divides the
  error at t = 1 s by 2⁴ and 2² (measured 15.9 and 4.0; bounds 13–19 and 3.6–4.4).
- The crossing: a shaft centre whirling with ball 0 at the cage's angle θ(t) = c Ω t at the radius
  R(t) = r₀ + A (t − t*) has δ₀ = w cos θ + v sin θ − r₀ = R(t) − r₀ (Eqs. 14–17's deflection), zero at t* exactly;
  the opposite ball (offset π) has δ = −R − r₀ < 0 and never crosses.  Located on the step's Hermite interpolant:
  t* to 1e-9 of the step (the interpolant's error for the whirl's small angle c Ω h = 5e-3 rad is ~1e-13 of it).
- The crossings of a sampled trajectory: δ₀ = A sin(2π f t) over [0.01, 0.99] s crosses zero 2f − 1 times, at k/(2f),
  f − 1 of them onsets (δ rising: even k).
"""

import importlib.util
from pathlib import Path

import numpy as np

SPEC = importlib.util.spec_from_file_location("contact_onsets", Path(__file__).resolve().parents[2] / "benchmarks" / "contact_onsets.py")
onsets = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(onsets)

OMEGA, CAGE, R0 = 100.0, 0.5, 2e-6  # rad/s, cage ratio, clearance (m)


class Oscillator:
    """q̈ = −ω² q in first-order form, n = 1, no balls."""

    n, balls, omega = 1, [], 7.0

    def rhs(self, t, z):
        return np.array([z[1], -self.omega**2 * z[0]])

    def jac(self, t, z):
        return np.array([[0.0, 1.0], [-self.omega**2, 0.0]])


class Whirl:
    """Two coordinates (v, w) of one node, one bearing with two balls (offsets 0 and π); only the geometry is used."""

    n, Omega = 2, OMEGA
    balls = [(0, CAGE, np.array([0.0, np.pi]), 1e9, R0, 0.0)]


def test_orders_on_the_oscillator():
    model = Oscillator()
    integ = onsets.Integrator(model, np.ones(2))
    q0 = np.array([1.0])
    for scheme, h, expected, (low, high) in (("sdirk", 0.02, 16, (13, 19)), ("trapezoid", 0.005, 4, (3.6, 4.4))):
        errors = []
        for step in (h, h / 2):
            t, Z, counts = integ.run(scheme, step, 1.0, q0)
            assert counts["roots"] == 0 and counts["steps"] == round(1.0 / step)
            errors.append(abs(Z[-1, 0] - np.cos(model.omega * t[-1])))
        assert low < errors[0] / errors[1] < high, (scheme, errors)


def whirl_state(t, t_star, A):
    """(v, w, v̇, ẇ) of the centre at radius R = r₀ + A (t − t*) and angle c Ω t (closed form)."""
    theta, rate = CAGE * OMEGA * t, CAGE * OMEGA
    R = R0 + A * (t - t_star)
    v, w = R * np.sin(theta), R * np.cos(theta)
    return np.array([v, w, A * np.sin(theta) + R * rate * np.cos(theta), A * np.cos(theta) - R * rate * np.sin(theta)])


def test_crossing_where_the_closed_form_puts_it():
    integ = onsets.Integrator(Whirl(), np.ones(4))
    t0, h, A = 0.01, 1e-4, 0.01  # s, s, m/s: A h < r₀, so that R stays positive and ball 1 never touches
    for fraction in (0.013, 0.4, 0.97):
        t_star = t0 + fraction * h
        hit = integ.crossing(t0, whirl_state(t0, t_star, A), whirl_state(t0 + h, t_star, A), h, skip=set())
        assert hit is not None and hit[1] == 0
        assert abs(t0 + hit[0] - t_star) < 1e-9 * h
    # a ball that has just crossed (δ = 0 at the start) is not found again at the start
    z0, z1 = whirl_state(t0, t0, A), whirl_state(t0 + h, t0, A)
    assert integ.crossing(t0, z0, z1, h, skip={0}) is None
    # and a step without a crossing (R above r₀ throughout) gives none
    assert integ.crossing(t0, whirl_state(t0, t0 - h, A), whirl_state(t0 + h, t0 - h, A), h, skip=set()) is None


def test_crossings_of_a_trajectory_are_counted():
    f, A = 5.0, 1e-6  # Hz, m
    t = np.linspace(0.01, 0.99, 19601)  # the zeros k/10 fall on samples, where δ rounds to 0 exactly
    theta = CAGE * OMEGA * t
    R = R0 + A * np.sin(2 * np.pi * f * t)
    Q = np.column_stack([R * np.sin(theta), R * np.cos(theta)])
    times, n_onsets = onsets.crossings(Whirl(), t, Q)
    assert len(times) == 2 * f - 1 and n_onsets == f - 1  # zeros at k/(2f), k = 1 … 9; onsets (δ rising) at even k
    assert np.allclose(times, np.arange(1, 2 * f) / (2 * f), atol=1e-6)
