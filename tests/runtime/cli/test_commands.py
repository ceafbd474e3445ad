"""The commands on the bundled turbocharger: files other tools open, JSON, clear errors."""

import json
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg
import xarray

from figure_files import assert_figure_file, branch_points
from rotorgen.runtime.cli.main import main
from rotorgen.runtime.cli.common import bundled_example
from rotorgen.runtime.model.toml_io import load
from rotorgen.runtime.nonlinear import equilibria
from rotorgen.runtime.present.results import read_netcdf
from rotorgen.runtime.system.system import System
from rotorgen.runtime.system.static import linear_guess


@pytest.fixture
def on_casadi_vm(monkeypatch):
    """The command's transient on CasADi's virtual machine instead of compiled C: on a cold cache the compile of a
    stepper costs several times a run of a few thousand steps, and the numbers are the same (test_transient.py); the
    compiled path of the commands is run by ``run_output`` (``rotorgen run``) and the compiled ramp by
    test_transient.py."""
    from functools import partial

    from rotorgen.runtime.transient import integrate

    monkeypatch.setattr(integrate, "run", partial(integrate.run, compile=False))


@pytest.fixture(scope="module")
def run_output(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "--out", str(out), "--no-plots", "--t-end", "0.5"]) == 0
    return out


def test_run_writes_results_that_xarray_opens_with_the_model_embedded(run_output):
    for name in ("modal_0rpm.nc", "modal_1000rpm.nc", "campbell.nc", "unbalance.nc", "transient.nc"):
        ds = xarray.open_dataset(run_output / name)
        assert ds.attrs["model_name"] == "turbocharger" and ds.attrs["Conventions"] == "CF-1.10"
        assert ds.attrs["model_toml"] == bundled_example().read_text()
        ds.close()
    ds = xarray.open_dataset(run_output / "campbell.nc")
    assert ds["frequency"].dims == ("speed_rpm", "branch") and ds["frequency"].attrs["units"] == "Hz"
    np.testing.assert_allclose(ds["speed_rpm"].values, ds["speed_rad_s"].values * 30 / np.pi)
    ds.close()


def test_results_file_round_trips_complex_amplitudes(run_output):
    data, attrs = read_netcdf(run_output / "unbalance.nc")
    assert np.iscomplexobj(data["displacement"]) and data["displacement"].shape == (400, 5, 2)
    assert np.iscomplexobj(data["rotation"]) and data["rotation"].shape == (400, 5, 2)
    assert attrs["analysis"] == "unbalance"


def test_summary_json_agrees_with_the_results_file(run_output):
    summary = json.loads((run_output / "summary.json").read_text())
    data, _ = read_netcdf(run_output / "campbell.nc")
    rpm = [c["speed_rpm"] for c in summary["campbell"]["critical_speeds"]]
    np.testing.assert_allclose(rpm, data["critical_speed_rpm"])
    assert summary["modal_0rpm"]["modes"][0]["frequency_hz"] == pytest.approx(
        read_netcdf(run_output / "modal_0rpm.nc")[0]["frequency"][0])


def test_json_flag_prints_machine_readable_output(tmp_path, capsys):
    assert main(["modal", "--speed-rpm", "3000", "--modes", "4", "--json", "--no-plots", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["modal_3000rpm"]["speed_rpm"] == pytest.approx(3000, rel=1e-15)
    assert len(out["modal_3000rpm"]["modes"]) == 4


def test_a_bad_model_file_is_an_error_naming_the_key(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(bundled_example().read_text().replace("outer_diameter = 0.024", "outer_diameter = -0.024"))
    assert main(["modal", str(bad), "--no-plots", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "outer_diameter" in err and "-0.024" in err


def test_bad_speed_range_is_an_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["campbell", "--speeds-rpm", "500:100:3", "--no-plots", "--out", str(tmp_path)])
    assert exit_.value.code == 2
    assert "argument --speeds-rpm: invalid value '500:100:3': need LOW < HIGH" in capsys.readouterr().err


def test_transient_results_carry_status_and_history(run_output):
    ds = xarray.open_dataset(run_output / "transient.nc")
    assert ds.attrs["status"] == "completed"
    assert ds["displacement"].dims == ("time", "node", "direction") and ds["time"].values[-1] == pytest.approx(0.5)
    ds.close()
    summary = json.loads((run_output / "summary.json").read_text())
    assert summary["transient"]["status"] == "completed" and summary["transient"]["steps"] == 5000


def test_run_adds_a_quick_bifurcation_diagram_for_a_nonlinear_model(run_output):
    """The turbocharger has seals and ball bearings: run adds 8 runs of 0.3 s from 3,200 rpm (8 revolutions in the
    sampled half: 60 × 8 / 0.15) to the 30,000 rpm end of its --speeds-rpm; a completed run samples v at the last
    disc at t = kT (T = 60 / rpm s) over the second half of a run of 0.3 s rounded up to whole revolutions (and to
    its last whole step of h = 0.1 ms): k from ⌈t_last / 2T⌉ to ⌊t_last / T⌋; the summary's spread of each is the
    largest minus the smallest sample in bifurcation.nc."""
    summary = json.loads((run_output / "summary.json").read_text())["bifurcation"]
    ds = xarray.open_dataset(run_output / "bifurcation.nc")
    np.testing.assert_allclose(ds["speed_rpm"].values, np.linspace(3200.0, 30000.0, 8), rtol=1e-12)
    assert ds.attrs["t_end"] == pytest.approx(0.3) and summary["node"] == 4 and summary["dof"] == "v"
    completed = [k for k, p in enumerate(summary["points"]) if p["status"] == "completed"]
    assert completed[0] == 0 and len(completed) >= 4
    for k in completed:
        n, period = int(ds["n_samples"].values[k]), 60 / ds["speed_rpm"].values[k]
        t_run = np.ceil(0.3 / period) * period
        assert n in {np.floor(t / period) - np.ceil(t / (2 * period)) + 1 for t in (t_run - 1e-4, t_run)}
        samples = ds["samples"].values[k, :n]
        assert summary["points"][k]["spread_m"] == pytest.approx(np.ptp(samples), rel=1e-12)
    ds.close()


def test_run_adds_the_stability_map_of_the_equilibrium(run_output):
    summary = json.loads((run_output / "summary.json").read_text())
    stability = summary["stability"]
    assert "averaged" in stability["note"]
    for h in stability["hopf_points"]:
        assert h["whirl"] in ("forward", "backward", "mixed") and h["speed_rpm"] > 0
    ds = xarray.open_dataset(run_output / "stability.nc")
    assert ds.sizes["speed_rpm"] == 300
    ds.close()


def test_stability_map_plot_marks_the_hopf_points(tmp_path):
    from rotorgen.runtime.nonlinear import equilibria
    from rotorgen.runtime.present import plots, plots_linear
    from rotorgen.runtime.model.toml_io import load
    from rotorgen.runtime.system.system import System

    system = System(load(bundled_example()))
    speeds = np.linspace(1000, 12000, 40) / (30 / np.pi)
    eq = equilibria.equilibria(equilibria.autonomous(system), speeds, linear_guess(system))
    fig = plots_linear.stability_map(eq, path=tmp_path / "stability.png")
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert len(texts) == len(eq.hopf) and all(plots.rpm_text(h.speed) in t for h, t in zip(eq.hopf, texts))
    assert_figure_file(tmp_path / "stability.png", fig)


def hopf_speed_by_bisection(lo_rpm=1000.0, hi_rpm=8000.0, grid_step_rpm=500.0, tol_rpm=1e-4):
    """The lowest speed (rpm) at which the balanced turbocharger's equilibrium loses stability, by a second method:
    the spectral abscissa max Re λ of the linearisation about the equilibrium (Hopf's condition, a pair of eigenvalues
    crossing the imaginary axis: Kuznetsov, Elements of Applied Bifurcation Theory, 3rd ed. 2004, §3.4),
    scanned on a grid from ``lo_rpm`` for its first sign change and bisected there to ``tol_rpm``.  λ are the finite
    eigenvalues of the generalised problem [[0, I], [−K, −C]] x = λ [[I, 0], [0, M]] x of M ẍ + C ẋ + K x = 0 (no
    inverse of M), K, C, M the autonomous residual's Jacobians at the equilibrium.  The command instead follows each
    eigenvalue pair over its speed grid and finds Re λ = 0 of the one that crosses by Brent's method."""
    system = System(replace(load(bundled_example()), unbalances=()))  # the whirl command's rotor
    auto = equilibria.autonomous(system)
    n = system.n
    identity, zero = np.eye(n), np.zeros((n, n))

    def abscissa(speed_rpm, q_guess):
        q, _ = equilibria.solve(auto, speed_rpm * np.pi / 30, q_guess)
        K, C, M = (np.asarray(x) for x in auto.linearization(q, speed_rpm * np.pi / 30))
        lam = scipy.linalg.eigvals(np.block([[zero, identity], [-K, -C]]), np.block([[identity, zero], [zero, M]]))
        return lam[np.isfinite(lam)].real.max(), q

    q = linear_guess(system)
    grid = np.arange(lo_rpm, hi_rpm + grid_step_rpm / 2, grid_step_rpm)
    for k, speed in enumerate(grid):  # each equilibrium from the one before
        value, q_next = abscissa(speed, q)
        if value > 0:
            break
        q = q_next
    assert k > 0 and value > 0, f"need a stable equilibrium at {lo_rpm:g} rpm and an unstable one by {hi_rpm:g} rpm"
    lo, hi = grid[k - 1], grid[k]  # stable at lo (q its equilibrium), unstable at hi
    while hi - lo > tol_rpm:
        mid = 0.5 * (lo + hi)
        value, q_mid = abscissa(mid, q)
        lo, hi, q = (mid, hi, q_mid) if value < 0 else (lo, mid, q)
    return 0.5 * (lo + hi)


def test_whirl_command_continues_the_seal_whirl_cycle_with_files(tmp_path, capsys, monkeypatch, drawn):
    """`rotorgen whirl` on the bundled turbocharger: the Hopf point of the equilibrium, the whirl cycle past it and
    the branch with stability; the Hopf speed is where a second method (:func:`hopf_speed_by_bisection`) finds the
    equilibrium losing stability, the netCDF (xarray) and the JSON agree, the trivial multiplier is within 1e-4 of 1
    (the accuracy diagnostic), and the cycle at 5,800 rpm is stable with a seal amplitude of micrometres (as shooting
    finds it: benchmarks/RESULTS_floquet.md).  Interrupted (Ctrl-C) at the report of the second cycle of a longer
    branch, it exits 130 and keeps exactly these two cycles, marked interrupted."""
    args = ["whirl", "--harmonics", "3", "--max-points", "2", "--speeds-rpm", "5800:6500", "--json",
            "--out", str(tmp_path)]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)["whirl"]
    # both solve the equilibrium to 1e-10 of the force scale; 1e-3 rpm is ten bisection brackets
    assert summary["hopf_speed_rpm"] == pytest.approx(hopf_speed_by_bisection(), abs=1e-3)
    assert summary["whirl"] == "forward"
    assert summary["start"]["trivial_multiplier_error"] < 1e-4
    points = summary["points"]
    assert len(points) == 2 and points[0]["speed_rpm"] == pytest.approx(5800) and points[0]["stable"]
    assert 1e-6 < points[0]["amplitude_m"] < 1e-4
    ds = xarray.open_dataset(tmp_path / "whirl.nc")
    assert np.allclose(ds["amplitude"].values, [p["amplitude_m"] for p in points], rtol=1e-12)
    assert ds["whirl_frequency"].attrs["units"] == "Hz"
    assert np.allclose(ds["whirl_frequency"].values, [p["whirl_frequency_hz"] for p in points])
    assert ds["stable"].values.tolist() == [1, 1]
    ds.close()
    # the branch drawn is the one the summary lists: every cycle at its speed (rpm) and amplitude (µm)
    x, y = branch_points(drawn["whirl.png"])
    np.testing.assert_allclose(x, [p["speed_rpm"] for p in points], rtol=1e-12)
    np.testing.assert_allclose(y, [p["amplitude_m"] * 1e6 for p in points], rtol=1e-12)
    assert_figure_file(tmp_path / "whirl.png", drawn["whirl.png"])

    from rotorgen.runtime.cli import nonlinear

    kept = {}

    class Stop(nonlinear._PointReport):
        def __call__(self, i, speed, h):
            if i == 1:
                # A run killed here keeps the branch so far: whirl.nc already holds the start and the first point
                kept.update(zip(("data", "attrs"), read_netcdf(tmp_path / "cut" / "whirl.nc")))
                raise KeyboardInterrupt
            super().__call__(i, speed, h)

    monkeypatch.setattr(nonlinear, "_PointReport", Stop)
    cut_args = [a for a in args if a != "--json"] + ["--no-plots", "--max-points", "4", "--out", str(tmp_path / "cut")]
    assert main(cut_args) == 130
    full, full_attrs = read_netcdf(tmp_path / "whirl.nc")
    cut, attrs = read_netcdf(tmp_path / "cut" / "whirl.nc")
    assert attrs["interrupted"] == 1 and full_attrs["interrupted"] == 0
    for name in ("speed_rad_s", "amplitude", "whirl_frequency", "stable"):
        np.testing.assert_array_equal(cut[name], full[name])
    assert kept["attrs"]["status"] == "running" and kept["attrs"]["interrupted"] == 0
    for name in ("speed_rad_s", "amplitude", "whirl_frequency", "stable"):
        np.testing.assert_array_equal(kept["data"][name], full[name])
    summary = json.loads((tmp_path / "cut" / "summary.json").read_text())["whirl"]
    assert summary["interrupted"] is True and len(summary["points"]) == 2
    assert "rotorgen whirl: interrupted (Ctrl-C) at" in capsys.readouterr().err


def test_a_continuation_reports_each_point_its_speed_the_branch_so_far_and_the_time_left(caplog):
    """The whirl's and continue's progress, a line at every point (a point takes seconds to minutes): from 5,800 to
    6,500 rpm (700 rpm of range), points at 5,900, 6,000 and, past a fold, 5,950 rpm, 10 s apart.  By hand: shares
    100/700 = 14 %, 200/700 = 29 %, 150/700 = 21 %; the time left at the rate since the first report, 10 s per
    100 rpm: 500 rpm still to go at the second is 50 s, and 550 rpm at the third, at 20 s per 50 rpm, 220 s."""
    import logging

    from rotorgen.runtime.cli.nonlinear import _PointReport
    from rotorgen.runtime.units import RPM_PER_RAD_S

    report = _PointReport("whirl cycles", 5800.0, 6500.0, 4)
    ticks = iter([10.0, 20.0, 30.0])
    report.clock, report.start = lambda: next(ticks), 0.0
    with caplog.at_level(logging.INFO, logger="rotorgen"):
        for i, rpm in ((1, 5900.0), (2, 6000.0), (3, 5950.0)):
            report(i, rpm / RPM_PER_RAD_S, 0.05)
    assert [r.getMessage() for r in caplog.records] == [
        "whirl cycles: (14 %), 2 of at most 4 points, at 5,900 rpm; branch 5,800 to 5,900 rpm so far, arc step 0.05, "
        "10.0 s elapsed",
        "whirl cycles: (29 %), 3 of at most 4 points, at 6,000 rpm; branch 5,800 to 6,000 rpm so far, arc step 0.05, "
        "20.0 s elapsed, about 50.0 s left",
        "whirl cycles: (21 %), 4 of at most 4 points, at 5,950 rpm; branch 5,800 to 6,000 rpm so far, arc step 0.05, "
        "30.0 s elapsed, about 220.0 s left"]


def test_whirl_command_refuses_a_start_below_the_hopf_point(tmp_path, capsys):
    assert main(["whirl", "--speeds-rpm", "3000:15000", "--no-plots", "--out", str(tmp_path)]) == 2
    assert "must lie between the Hopf point" in capsys.readouterr().err


def test_transient_run_up_tracks_the_1x_amplitude_against_speed(tmp_path, capsys, drawn, on_casadi_vm):
    """`rotorgen transient --ramp-to-rpm`: a run-up 1000 → 3000 rpm over 0.3 s.  The results file holds the
    speed ramp; the summary's largest 1× amplitude at each node equals a second discretisation of the order
    coefficient (1/π) ∫ x e^{−iφ} dφ over that revolution — the history resampled at 8192 equal steps of φ and
    summed (run_up integrates the raw samples by the trapezoidal rule instead) — and lies inside the run's
    speeds; run_up.png and the run-up's waterfall are drawn."""
    args = ["transient", "--speed-rpm", "1000", "--ramp-to-rpm", "3000", "--t-end", "0.3", "--scheme", "newmark",
            "--output-every", "1", "--json", "--out", str(tmp_path)]  # every step: the two quadratures agree to 1e-3
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["transient"]["status"] == "completed"
    assert summary["transient"]["end_speed_rpm"] == pytest.approx(3000, rel=1e-12)
    ds = xarray.open_dataset(tmp_path / "transient.nc")
    assert ds.attrs["acceleration_rad_s2"] == pytest.approx(2000 * np.pi / 30 / 0.3, rel=1e-12)
    t, speed, v_w = ds["time"].values, ds["speed_rad_s"].values, ds["displacement"].values
    ds.close()
    np.testing.assert_allclose(speed * 30 / np.pi, 1000 + 2000 * t / 0.3, rtol=1e-12)
    omega0, omega_dot = 1000 * np.pi / 30, 2000 * np.pi / 30 / 0.3
    phi = omega0 * t + 0.5 * omega_dot * t**2
    assert len(summary["run_up"]) >= 4
    for entry in summary["run_up"]:
        for d, offset in (("v", 0), ("w", 1)):
            rpm = entry[f"at_rpm_{d}"]
            assert 1000 < rpm < 3000
            # the revolution whose middle is at that speed: φ from 2πk to 2π(k + 1)
            t_mid = (rpm * np.pi / 30 - omega0) / omega_dot
            k = int(round((omega0 * t_mid + 0.5 * omega_dot * t_mid**2) / (2 * np.pi) - 0.5))
            f = 2 * np.pi * (k + np.arange(8192) / 8192)
            coefficient = 2 / 8192 * np.sum(np.interp(f, phi, v_w[:, entry["node"], offset]) * np.exp(-1j * f))
            assert entry[f"largest_1x_{d}_m"] == pytest.approx(abs(coefficient), rel=1e-3)
    # run_up.png draws each node's 1× amplitude (µm) against speed (rpm): its largest is the summary's, at its speed
    from rotorgen.runtime.present.plots import node_name

    top, rotor = drawn["run_up.png"].axes[0], load(bundled_example())
    for entry in summary["run_up"]:
        for d in ("v", "w"):
            (line,) = [ln for ln in top.get_lines() if ln.get_label() == f"{node_name(rotor, entry['node'])}: {d}"]
            k = int(np.argmax(line.get_ydata()))
            assert line.get_ydata()[k] == pytest.approx(entry[f"largest_1x_{d}_m"] * 1e6, rel=1e-12)
            assert line.get_xdata()[k] == pytest.approx(entry[f"at_rpm_{d}"], rel=1e-12)
    assert top.get_ylabel() == "1× amplitude (µm)" and drawn["run_up.png"].axes[1].get_xlabel() == "speed (rpm)"
    assert_figure_file(tmp_path / "run_up.png", drawn["run_up.png"])
    assert "spectrum.png" not in drawn and not (tmp_path / "spectrum.png").exists()  # no steady spectrum of a ramp
    assert_figure_file(tmp_path / "waterfall.png", drawn["waterfall.png"])  # short-time spectra against speed


@pytest.mark.parametrize("damping, variable, ylabel", [("logdec", "log_decrement", "log decrement"),
                                                       ("ratio", "damping_ratio", "damping ratio"), ("none", None, None)])
def test_campbell_damping_option_chooses_the_panel(tmp_path, drawn, damping, variable, ylabel):
    """--damping: the panel under the diagram shows what campbell.nc holds of that measure, branch by branch."""
    argv = ["campbell", "--speeds-rpm", "0:3000:5", "--modes", "2", "--out", str(tmp_path), "-q"]
    assert main(argv + (["--damping", damping] if damping != "logdec" else [])) == 0  # logdec: the default
    fig = drawn["campbell.png"]
    assert len(fig.axes) == (1 if variable is None else 2)
    if variable is None:
        return
    panel = fig.axes[1]
    assert panel.get_ylabel().startswith(ylabel)
    ds = xarray.open_dataset(tmp_path / "campbell.nc")
    for j in range(2):
        drawn_values = {}
        for line in panel.get_lines():
            if line.get_label().startswith(f"branch {j + 1},"):
                drawn_values.update(zip(line.get_xdata(), line.get_ydata()))
        np.testing.assert_array_equal([drawn_values[x] for x in sorted(drawn_values)], ds[variable].values[:, j])
    ds.close()


def test_campbell_damping_option_names_what_is_allowed(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["campbell", "--damping", "percent", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--damping: invalid choice: 'percent'" in err and "'logdec', 'ratio', 'none'" in err


def test_transient_at_constant_speed_draws_its_poincare_section_and_waterfall_in_time(tmp_path, capsys, drawn,
                                                                                     on_casadi_vm):
    """`rotorgen transient` at 3000 rpm over 0.3 s: poincare.png holds one dot per revolution of the second half,
    at φ = Ω t = 2π k (the history read back from transient.nc and interpolated there, a second reading of the
    section), and waterfall.png the short-time spectra in rows of time, the 1× line at rpm/60 = 50 Hz."""
    args = ["transient", "--speed-rpm", "3000", "--t-end", "0.3", "--scheme", "newmark", "--output-every", "5",
            "--json", "--out", str(tmp_path)]
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["transient"]["status"] == "completed"
    ds = xarray.open_dataset(tmp_path / "transient.nc")
    t, v_w = ds["time"].values, ds["displacement"].values
    ds.close()
    last_disc = max(d.node for d in load(bundled_example()).discs)
    period = 60 / 3000  # s a revolution
    # revolutions k with 2πk in the second half; the one at the run's very end (15 × 0.02 s = 0.3 s) lies there only
    # to round-off of 2π/Ω and is not sampled
    k = np.arange(np.ceil(0.15 / period - 1e-9), 15)
    w, v = (np.interp(k * period, t, v_w[:, last_disc, j]) for j in (1, 0))
    ax = drawn["poincare.png"].axes[0]
    np.testing.assert_allclose(ax.collections[0].get_offsets(), np.column_stack([w, v]) * 1e6, rtol=1e-9, atol=1e-9)
    assert f"node {last_disc}" in ax.get_title() and "3,000 rpm" in ax.get_title()
    (ax,) = drawn["waterfall.png"].axes
    assert ax.get_ylabel() == "time, middle of each window (s)"
    (one,) = [ln for ln in ax.get_lines() if ln.get_label() == "1×"]
    np.testing.assert_allclose(one.get_xdata(), 50.0, rtol=1e-12)
    rows = [ln for ln in ax.get_lines() if ln.get_label().startswith("t = ")]
    assert len(rows) == len(one.get_ydata()) >= 4 and np.all(np.diff(one.get_ydata()) > 0)
    for name in ("poincare.png", "waterfall.png", "spectrum.png"):
        assert_figure_file(tmp_path / name, drawn[name])


def test_a_running_branch_file_is_rewritten_at_its_first_point_and_then_every_ten_seconds_at_most(monkeypatch):
    """The continuation's on_point (_kept_in): the first point written at once; later points only once 10 s have
    passed since the last write (a write of a long branch costs as much as a point); the clock is the test's."""
    from rotorgen.runtime.cli import nonlinear

    clock, writes = [100.0], []
    monkeypatch.setattr(nonlinear.time, "monotonic", lambda: clock[0])

    class Branch:
        def __init__(self, points):
            self.points = points

        def to_netcdf(self, path):
            writes.append((path, self.points))

    keep = nonlinear._kept_in("whirl.nc")
    for points, t in ((1, 100.0), (2, 101.0), (3, 109.9), (4, 110.0), (5, 115.0), (6, 120.5)):
        clock[0] = t
        keep(Branch(points))
    assert nonlinear.KEEP_EVERY_S == 10.0 and writes == [("whirl.nc", 1), ("whirl.nc", 4), ("whirl.nc", 6)]
