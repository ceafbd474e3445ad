"""Brute-force bifurcation diagrams on a small balanced rotor on two ball bearings.

Balanced and gravity-loaded, the rotor is driven only by the varying compliance of its bearings, at the
ball-pass rate N_b ω_cage = N_b r_i/(r_i + R) Ω (Sunnersjö 1978, J. Sound Vib. 58; Fukata et al. 1985);
with well-damped bearings its steady motion is periodic with the ball-pass period.  Sampled once per
ball pass it is one point.  Sampled once per revolution it is N points, N the denominator of the ratio
N_b r_i/(r_i + R) = 8 × 0.031/0.080 = 3.1 = 31/10 (NOTES.md: "N_b ω_cage = 3.1 Ω"): the k-th revolution
meets the ball-pass cycle at phase 0.1 k modulo 1, so at 10 distinct points.
"""

import numpy as np
import pytest

from rotorgen.runtime.studies import bifurcation_diagram as bd
from rotorgen.runtime.present.files_transient import save_bifurcation
from rotorgen.runtime.present.plots_bifurcation import bifurcation_plot
from rotorgen.runtime.present.results import read_netcdf
from rotors import RPM, small_rotor

SPEED = 3000 / RPM


def test_period_one_is_one_point_per_ball_pass_and_ten_per_revolution():
    rotor = small_rotor()
    per_pass = bd.speed_sweep(rotor, [SPEED], node=1, sampling="ball_pass", t_end=0.6)
    per_rev = bd.speed_sweep(rotor, [SPEED], node=1, sampling="revolution", t_end=0.6)
    assert per_pass.status == per_rev.status == ("completed",)
    swing = np.ptp(per_rev.samples[0])
    assert swing > 1e-7  # the varying compliance moves the disc by about a micrometre
    # 0.6 s = 93 ball passes (3.1 × 50 Hz); the last 0.3 s hold passes 47..93.
    assert len(per_pass.samples[0]) == 47 and bd.distinct_points(per_pass.samples[0], 1e-3 * swing) == 1
    assert bd.distinct_points(per_rev.samples[0], 1e-3 * swing) == 10
    assert per_pass.periods[0] == pytest.approx(2 * np.pi / (3.1 * SPEED), rel=1e-12)


def test_continued_sweep_up_and_down():
    """Continued from one end state to the next, up and back down: every point period-1 (one point per ball
    pass), and the downward sweep finds the same orbit as the upward one (one attractor here)."""
    speeds = np.array([2800.0, 3200.0]) / RPM
    result = bd.speed_sweep(small_rotor(), speeds, node=1, sampling="ball_pass", t_end=0.5, down=True)
    assert result.status == ("completed",) * 4
    np.testing.assert_array_equal(result.direction, [1, 1, -1, -1])
    np.testing.assert_allclose(result.speeds, np.r_[speeds, speeds[::-1]])
    tol = 3e-9  # 1e-3 of the disc's 3 µm swing at 3000 rpm (the test above)
    for s in result.samples:
        assert bd.distinct_points(s, tol) == 1
    for up, down in ((0, 3), (1, 2)):
        assert np.median(result.samples[up]) == pytest.approx(np.median(result.samples[down]), abs=tol)
    assert np.all(np.isfinite(result.q_end))


def test_failed_points_are_recorded_and_the_sweep_goes_on():
    def model(mass):
        if mass < 0:
            raise ValueError(f"disc mass {mass} kg: must be positive")
        return small_rotor(mass)

    result = bd.parameter_sweep(model, [3.0, -1.0, 4.0], SPEED, node=1, name="disc mass", unit="kg", t_end=0.05)
    assert result.status == ("completed", "failed", "completed")
    assert "disc mass -1.0 kg: must be positive" in result.messages[1]
    assert len(result.samples[1]) == 0 and len(result.samples[2]) > 0
    assert np.all(np.isnan(result.q_end[1]))


def test_interruption_keeps_the_finished_points(tmp_path):
    seen = []

    def progress(done, total, value, status):
        seen.append((done, status))
        if done == 1:
            raise KeyboardInterrupt

    speeds = np.array([2500.0, 3000.0, 3500.0]) / RPM
    result = bd.speed_sweep(small_rotor(), speeds, node=1, t_end=0.05, progress=progress)
    assert seen == [(1, "completed")]
    assert result.status == ("completed", "not run", "not run")
    assert len(result.samples[0]) > 0
    save_bifurcation(result, tmp_path / "b.nc", bd.STATUSES)
    data, attrs = read_netcdf(tmp_path / "b.nc")
    np.testing.assert_array_equal(data["status"], [0, 4, 4])
    np.testing.assert_allclose(data["samples"][0, : data["n_samples"][0]], result.samples[0])
    assert attrs["parameter"] == "speed" and "interrupted" in attrs["messages"]
    assert attrs["model_name"] == "small"
    # the figure draws the finished point's samples (µm) at its speed (rpm), and marks no point as failed
    ax = bifurcation_plot(result).axes[0]
    (up,) = ax.get_lines()
    assert up.get_label() == "sweep up"
    np.testing.assert_allclose(up.get_xdata(), np.full(len(result.samples[0]), 2500.0))
    np.testing.assert_allclose(up.get_ydata(), result.samples[0] * 1e6)
    assert ax.get_xlabel() == "speed (rpm)" and ax.get_ylabel() == "v at node 1 (µm)"


def test_independent_points_on_two_processes_equal_the_sequential_ones():
    speeds = np.array([2500.0, 3500.0]) / RPM
    options = dict(node=1, t_end=0.05, continuation=False)
    parallel = bd.speed_sweep(small_rotor(), speeds, workers=2, **options)
    serial = bd.speed_sweep(small_rotor(), speeds, workers=1, **options)
    assert parallel.status == serial.status == ("completed", "completed")
    for a, b in zip(parallel.samples, serial.samples):
        np.testing.assert_array_equal(a, b)


def test_bad_inputs():
    with pytest.raises(ValueError, match="dof = 'x'"):
        bd.speed_sweep(small_rotor(), [SPEED], node=1, dof="x")
    with pytest.raises(ValueError, match="sampling = 'cage'"):
        bd.speed_sweep(small_rotor(), [SPEED], node=1, sampling="cage")
    with pytest.raises(ValueError, match="node = 7"):
        bd.speed_sweep(small_rotor(), [SPEED], node=7)
