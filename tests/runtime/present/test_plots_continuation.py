"""The figures of continued branches and Floquet multipliers, and the bifurcation diagram's: the plotted data are the
result's arrays, converted by hand (rpm = rad/s × 30/π, µm = m × 10⁶).

The results are small hand-made objects with the attributes the figures read (a continued branch, its amplitude
measure, a bifurcation diagram): what is drawn must be what they hold, whatever computed them.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from rotorgen.runtime.errors import PlotError
from rotorgen.runtime.present import plots_bifurcation, plots_continuation
from rotorgen.runtime.present.plots import UNSTABLE_COLOR

SPEEDS = np.array([300.0, 310.0, 320.0, 330.0, 340.0, 350.0])  # rad/s
AMPLITUDE = np.array([10.0, 12.0, 15.0, 19.0, 17.0, 14.0]) * 1e-6  # m


def rpm(speed):
    return speed * 30 / np.pi


@pytest.fixture
def branch():
    """Stable, then unstable past a Neimark–Sacker point between points 1 and 2, stable again past a fold."""
    special = [SimpleNamespace(kind="NS", lam=315.0), SimpleNamespace(kind="fold", lam=335.0)]
    return SimpleNamespace(lam=SPEEDS, stable=np.array([True, True, False, False, True, True]), special=special,
                           parameter="speed", status="completed")


@pytest.fixture
def measure():
    return SimpleNamespace(values=AMPLITUDE, special=np.array([13.5e-6, 18.0e-6]), label="peak-to-peak v, node 2")


def test_branch_plot_draws_the_amplitude_against_speed_stable_solid_unstable_dashed(branch, measure):
    ax = plots_continuation.branch_plot(branch, measure).axes[0]
    curves = [line for line in ax.get_lines() if line.get_linestyle() in ("-", "--")]
    # three runs, each sharing its end point with the next: points 0–2 stable, 2–4 unstable, 4–5 stable
    runs = [(0, 3, "-"), (2, 5, "--"), (4, 6, "-")]
    assert len(curves) == len(runs)
    for line, (a, b, style) in zip(curves, runs):
        np.testing.assert_allclose(line.get_xdata(), rpm(SPEEDS[a:b]))
        np.testing.assert_allclose(line.get_ydata(), AMPLITUDE[a:b] * 1e6)
        assert line.get_linestyle() == style
        assert (line.get_color() == UNSTABLE_COLOR) == (style == "--")
    for s, value in zip(branch.special, measure.special):
        (marker,) = [line for line in ax.get_lines() if line.get_marker() == plots_continuation.SPECIAL_MARKERS[s.kind]["marker"]]
        assert (marker.get_xdata()[0], marker.get_ydata()[0]) == pytest.approx((rpm(s.lam), value * 1e6))
        assert any(t.get_text() == f"{s.kind} {rpm(s.lam):,.0f} rpm" for t in ax.texts)
    assert ax.get_xlabel() == "speed (rpm)" and ax.get_ylabel() == "peak-to-peak v, node 2 (µm)"
    legend = {t.get_text() for t in ax.get_legend().get_texts()}
    assert legend == {"stable (all |μ| < 1)", "unstable", "Neimark-Sacker", "fold"}


def test_branch_plot_refuses_a_measure_of_another_branch_and_a_branch_not_in_speed(branch, measure):
    with pytest.raises(PlotError, match="measure: 5 values for a branch of 6 points"):
        plots_continuation.branch_plot(branch, SimpleNamespace(**{**vars(measure), "values": AMPLITUDE[:5]}))
    with pytest.raises(PlotError, match="branch: continued in 'unbalance_scale'; allowed: a branch in 'speed'"):
        plots_continuation.branch_plot(SimpleNamespace(**{**vars(branch), "parameter": "unbalance_scale"}), measure)


def test_floquet_plot_puts_the_multipliers_in_the_complex_plane_with_the_unit_circle():
    mu = np.array([1.2, 0.5 + 0.5j, 0.5 - 0.5j, -0.3])
    ax = plots_continuation.floquet_plot(mu).axes[0]
    (circle,) = [line for line in ax.get_lines() if line.get_label() == "unit circle"]
    np.testing.assert_allclose(np.hypot(circle.get_xdata(), circle.get_ydata()), 1.0)
    (inside,) = [line for line in ax.get_lines() if line.get_label() == "|μ| < 1"]
    np.testing.assert_allclose(inside.get_xdata() + 1j * inside.get_ydata(), mu[1:])
    (outside,) = [line for line in ax.get_lines() if line.get_label() == "|μ| ≥ 1"]
    np.testing.assert_allclose(outside.get_xdata() + 1j * outside.get_ydata(), [1.2])
    assert outside.get_color() == UNSTABLE_COLOR
    assert ax.get_xlabel() == "Re μ" and ax.get_ylabel() == "Im μ" and "max |μ| = 1.200000" in ax.get_title()
    orbit = SimpleNamespace(multipliers=mu[1:])  # a PeriodicOrbit's multipliers: all inside, none drawn red
    drawn = [line.get_label() for line in plots_continuation.floquet_plot(orbit).axes[0].get_lines()]
    assert [label for label in drawn if not label.startswith("_")] == ["unit circle", "|μ| < 1"]  # axes lines unnamed


def diagram(**changes):
    """Four points of a speed sweep up and back down; the down sweep's second point failed (no samples)."""
    values = np.array([1000.0, 2000.0, 2000.0, 1000.0]) * np.pi / 30
    fields = dict(parameter="speed", unit="rad/s", values=values, direction=np.array([1, 1, -1, -1]), speeds=values,
                  samples=(np.array([1e-6, 2e-6]), np.array([3e-6]), np.array([4e-6, 5e-6, 6e-6]), np.array([])),
                  sampling="revolution", status=("completed", "completed", "completed", "failed"), node=2, dof="v",
                  rotor=SimpleNamespace(name="test rotor"))
    return SimpleNamespace(**{**fields, **changes})


def test_bifurcation_plot_draws_each_sweep_s_samples_at_their_speed_and_marks_the_failed_points():
    result = diagram()
    ax = plots_bifurcation.bifurcation_plot(result).axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_allclose(lines["sweep up"].get_xdata(), [1000.0, 1000.0, 2000.0])
    np.testing.assert_allclose(lines["sweep up"].get_ydata(), [1.0, 2.0, 3.0])  # µm
    np.testing.assert_allclose(lines["sweep down"].get_xdata(), [2000.0] * 3)
    np.testing.assert_allclose(lines["sweep down"].get_ydata(), [4.0, 5.0, 6.0])
    np.testing.assert_allclose(lines["stopped or failed"].get_xdata(), [1000.0])
    assert ax.get_xlabel() == "speed (rpm)" and ax.get_ylabel() == "v at node 2 (µm)"
    assert ax.get_title() == "test rotor: bifurcation diagram, samples once per revolution"


def test_bifurcation_plot_of_a_parameter_sweep_names_the_parameter_and_its_unit():
    result = diagram(parameter="disc mass", unit="kg", values=np.array([3.0, 4.0, 4.0, 3.0]), dof="theta_y")
    ax = plots_bifurcation.bifurcation_plot(result).axes[0]
    up = [line for line in ax.get_lines() if line.get_label() == "sweep up"][0]
    np.testing.assert_allclose(up.get_xdata(), [3.0, 3.0, 4.0])
    np.testing.assert_allclose(up.get_ydata(), [1e-6, 2e-6, 3e-6])  # rotations in rad, unscaled
    assert ax.get_xlabel() == "disc mass (kg)" and ax.get_ylabel() == "theta_y at node 2 (rad)"
