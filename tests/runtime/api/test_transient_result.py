"""The Python API's transient (runtime/api/transient.py): a linear rotor's run against the exact solution of its
equations of motion, the accessors, plots and results file of the result object, and its refusals."""

from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg
import xarray
from matplotlib.figure import Figure
from rotors import STEEL

from rotorgen.runtime.api.rotor import Rotor
from rotorgen.runtime.api.transient import transient
from rotorgen.runtime.errors import OptionError, PlotError
from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.forces.seal import Seal
from rotorgen.runtime.model import rotor as model
from rotorgen.runtime.present import files_transient

BEARING_K, BEARING_C = 1e7, 200.0  # N/m, N·s/m, on v and w at both ends


def linear_rotor():
    """The short rotor of tests/runtime/rotors.py (one 0.1 m × 30 mm element, a 2 kg disc at each end) on linear
    bearings: a linear system, whose motion has a closed form.  Rayleigh β damps the stiff shaft's bending modes,
    which a step of 20 µs does not resolve (ω h ≈ 1)."""
    bearings = tuple(LinearBearing(n, BEARING_K * np.eye(2), BEARING_C * np.eye(2)) for n in (0, 1))
    return model.Rotor(sections=(model.ShaftSection(0.1, 0.03, STEEL, n_elements=1),),
                       discs=(model.Disc(0, 2.0, 0.005, 0.01), model.Disc(1, 2.0, 0.005, 0.01)), bearings=bearings,
                       gravity=(-9.81, 0.0), damping=model.Damping(beta=2e-5), name="linear short")


@pytest.fixture(scope="module")
def rotor():
    return Rotor(linear_rotor())


@pytest.fixture(scope="module")
def from_rest(rotor):
    """3000 rpm from rest (q = 0) under gravity, 500 steps of 20 µs: the rotor falls onto its bearings and rings."""
    return transient(rotor, 0.01, speed_rpm=3000, step=2e-5, start="rest")


def exact_from_rest(rotor, speed, t):
    """q(t) of M q̈ + (C + Ω G) q̇ + K q = F_g from q = q̇ = 0 at the equally spaced times ``t``: the closed form
    x(t) = x_s + e^{A t}(x(0) − x_s) of the first-order system ẋ = A x + b, x = (q, q̇), x_s = −A⁻¹ b the static
    deflection, stepped by the exact propagator e^{A Δt}.  M, C, G, K are the assembly's (shaft and discs) with the
    bearings' K and C added here by hand at each bearing node's v and w."""
    a = rotor.assembly
    n = rotor.model.n_dofs
    K, C = np.array(a.K, float), np.array(a.C, float)
    for node in (0, 1):
        for d in (0, 1):
            K[4 * node + d, 4 * node + d] += BEARING_K
            C[4 * node + d, 4 * node + d] += BEARING_C
    M_inv = np.linalg.inv(np.array(a.M, float))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-M_inv @ K, -M_inv @ (C + speed * np.array(a.G, float))]])
    b = np.concatenate([np.zeros(n), M_inv @ np.ravel(a.F_gravity)])
    x_s = -np.linalg.solve(A, b)
    step = scipy.linalg.expm(A * (t[1] - t[0]))
    x = [-x_s]  # x(t) − x_s
    for _ in t[1:]:
        x.append(step @ x[-1])
    return (np.array(x) + x_s)[:, :n], x_s[:n]


def test_a_linear_rotor_from_rest_rings_about_its_static_deflection_as_the_closed_form_says(rotor, from_rest):
    """Newmark's average acceleration against the exact solution (:func:`exact_from_rest`).  Its error is its phase
    error (ω h)²/12 per radian of the bounce ω = √(2 K_b / m) of the rotor on its bearings (ω h ≈ 0.04): after ω t
    radians, at most (ω h)²/12 · ω t times the swing, the static deflection."""
    exact, static = exact_from_rest(rotor, 3000 * np.pi / 30, from_rest.time)
    weight = 9.81 * (4.0 + STEEL.rho * np.pi * 0.015**2 * 0.1)  # N: the discs and the shaft
    omega = np.sqrt(2 * BEARING_K / (weight / 9.81))
    bound = (omega * 2e-5) ** 2 / 12 * omega * 0.01 * abs(static[0])
    for node in (0, 1):
        for d, k in (("v", 0), ("w", 1)):
            assert np.max(np.abs(from_rest.displacement(node, d) - exact[:, 4 * node + k])) < bound
    # the shaft, stiff beside the bearings, sinks by the weight over their stiffness
    assert static[0] == pytest.approx(-weight / (2 * BEARING_K), rel=1e-3)
    assert from_rest.status == "completed" and len(from_rest.time) == 501


def test_a_run_in_the_virtual_machine_compiles_nothing_and_is_the_compiled_run(rotor, from_rest, tmp_path, monkeypatch):
    """``compile=False`` runs the steps in CasADi's virtual machine: no library is written, and the history is the
    compiled run's bit for bit (the same operations in the same order)."""
    monkeypatch.setenv("ROTORGEN_CACHE", str(tmp_path))
    vm = transient(Rotor(linear_rotor()), 0.01, speed_rpm=3000, step=2e-5, start="rest", compile=False)
    assert not list(tmp_path.iterdir())
    assert np.array_equal(vm.q, from_rest.q)


def test_the_accessors_name_nodes_and_directions_as_the_model_file(rotor, from_rest):
    """displacement and velocity are the columns 4 node + (v, w, θy, θz) of q and q̇; speed_rpm the speed asked."""
    for node in (0, 1):
        for k, d in enumerate(model.DOF_NAMES):
            np.testing.assert_array_equal(from_rest.displacement(node, d), from_rest.q[:, 4 * node + k])
            np.testing.assert_array_equal(from_rest.velocity(node, d), from_rest.qd[:, 4 * node + k])
    np.testing.assert_allclose(from_rest.speed_rpm, 3000.0, rtol=1e-15)
    with pytest.raises(OptionError, match=r"node = 2: allowed a node of 'linear short', 0..1"):
        from_rest.displacement(2, "v")
    with pytest.raises(OptionError, match=r"direction = 'x': allowed one of 'v', 'w', 'theta_y', 'theta_z'"):
        from_rest.velocity(0, "x")


def test_the_result_file_is_the_commands_and_round_trips_through_xarray(from_rest, tmp_path):
    """to_xarray is files_transient.transient_dataset of the run with its planned end (t_end_s); to_netcdf writes it
    and xarray reads the same numbers back."""
    expected = files_transient.transient_dataset(from_rest.data).assign_attrs(t_end_s=0.01)
    assert from_rest.to_xarray().identical(expected)
    path = from_rest.to_netcdf(tmp_path / "run.nc")
    with xarray.open_dataset(path) as ds:
        per_node = from_rest.q.reshape(len(from_rest.time), -1, 4)  # v, w, theta_y, theta_z of each node
        np.testing.assert_array_equal(ds["displacement"].values, per_node[..., :2])
        np.testing.assert_array_equal(ds["rotation"].values, per_node[..., 2:])
        np.testing.assert_array_equal(ds["time"].values, from_rest.time)
        assert ds.attrs["status"] == "completed" and ds.attrs["model_name"] == "linear short"


def test_plots_are_figures_and_draw_into_given_axes(from_rest):
    """plot, orbit, phase_plane and spectrum return Figures; given one Axes each draws its one panel there, the time
    history's line being the displacement in µm."""
    for figure in (from_rest.plot(), from_rest.orbit(), from_rest.phase_plane(), from_rest.spectrum()):
        assert isinstance(figure, Figure)
    fig = Figure()
    axes = fig.subplots(2, 2).ravel()
    assert from_rest.plot(ax=axes[0], nodes=[1], directions=["v"]) is fig
    (line,) = axes[0].get_lines()
    np.testing.assert_allclose(line.get_ydata(), from_rest.displacement(1, "v") * 1e6, rtol=1e-12)
    assert from_rest.orbit(1, ax=axes[1]) is fig and from_rest.phase_plane(0, "w", ax=axes[2]) is fig
    assert from_rest.spectrum(1, "w", ax=axes[3]) is fig and len(fig.axes) == 4
    with pytest.raises(PlotError, match=r"ax: one Axes holds one panel, and the nodes times the coordinates make 4"):
        from_rest.plot(ax=axes[0])


def test_summary_and_repr_give_the_run(from_rest):
    lines = from_rest.summary()
    assert lines[0].startswith("transient at 3000 rpm, newmark, h = 2e-05 s: completed after 500 steps")
    assert len(lines) == 3 and "node 1" in lines[2]  # the disc and bearing nodes, 0 and 1
    assert repr(from_rest).startswith("<TransientResult of 'linear short': transient at 3000 rpm")
    assert from_rest.to_dict()["nodes"][1]["peak_to_peak_v_m"] == pytest.approx(np.ptp(from_rest.displacement(1)[250:]))


def test_an_interrupted_run_keeps_its_history_and_says_so(rotor):
    """Ctrl-C in the progress report after the first block: the steps done are kept, status and repr say it."""

    def stop(t, t_end):
        raise KeyboardInterrupt

    cut = transient(rotor, 0.03, speed_rpm=3000, step=2e-5, start="rest", progress=stop)
    assert cut.status == "interrupted" and 1 < len(cut.time) < 1501
    assert "interrupted after" in repr(cut) and "interrupted (Ctrl-C) at t =" in repr(cut)


def test_a_run_stopped_by_a_seal_closing_says_when_and_where(rotor):
    """The linear rotor with a seal of 1 µm clearance and a negligible pressure drop at node 1, falling from rest: the
    run stops in the step where the closed form of the rotor without the seal (:func:`exact_from_rest`, on a 0.1 µs
    grid) reaches the clearance, after 4.7e-4 s; it keeps the steps before, and its repr says why it stopped."""
    sealed = Rotor(replace(linear_rotor(), seals=(Seal(1, 0.02, 0.01, 1e-6, 1.0),)))
    stopped = transient(sealed, 0.002, speed_rpm=3000, step=2e-5, start="rest")
    t = np.arange(0, 1e-3, 1e-7)
    free, _ = exact_from_rest(rotor, 3000 * np.pi / 30, t)
    closing = t[np.argmax(np.hypot(free[:, 4], free[:, 5]) >= 1e-6)]
    assert stopped.status == "stopped" and stopped.time[-1] < closing <= stopped.time[-1] + 2e-5
    assert "the rotor reached the seal clearance at node 1" in stopped.message
    assert f"stopped after {len(stopped.time) - 1} steps" in repr(stopped) and stopped.message in repr(stopped)


def test_a_run_up_follows_the_speed_ramp(rotor):
    """acceleration_rpm_s: Ω(t) = 1000 rpm + 20000 rpm/s × t, so 1200 rpm at 0.01 s."""
    ramp = transient(rotor, 0.01, speed_rpm=1000, acceleration_rpm_s=2e4, step=1e-4)
    np.testing.assert_allclose(ramp.speed_rpm, 1000 + 2e4 * ramp.time, rtol=1e-12)
    assert ramp.summary()[0].startswith("transient at 1000 → 1200 rpm")
    with pytest.raises(OptionError, match=r"poincare: the section samples once per revolution and needs a run at a "
                                          r"constant speed > 0; allowed: a run with acceleration_rpm_s = 0"):
        ramp.poincare()


def test_a_constant_speed_run_has_a_waterfall_in_time_and_a_poincare_section(from_rest):
    """At 3000 rpm the run's 0.01 s is half a revolution: the waterfall's rows are 4 windows of a quarter of the run
    each (at least 4, one per 8 revolutions), their middles at 1/8, 3/8, 5/8 and 7/8 of it, and the 1× line at
    rpm/60 = 50 Hz in every row; the Poincaré section of the second half has no revolution to sample, said so."""
    (ax,) = from_rest.waterfall().axes
    assert ax.get_ylabel() == "time, middle of each window (s)"
    (one,) = [line for line in ax.get_lines() if line.get_label() == "1×"]
    np.testing.assert_allclose(one.get_xdata(), 50.0, rtol=1e-12)
    np.testing.assert_allclose(one.get_ydata(), 0.01 * np.array([1, 3, 5, 7]) / 8, atol=2e-5)  # to a step of 20 µs
    with pytest.raises(PlotError, match="has no samples; run longer or skip less"):
        from_rest.poincare(skip=0.5)


@pytest.mark.parametrize("kwargs, message", [
    ({"t_end": 0.0}, r"t_end = 0.0: allowed a finite number > 0"),
    ({"step": 0.1}, r"step = 0.1: allowed a finite number > 0 and <= 0.01"),
    ({"step": 3e-4}, r"t_end = 0.01 s is 33.3333 steps of step = 0.0003 s"),
    ({"output_every": 101}, r"output_every = 101: allowed a whole number >= 1 and <= 100"),
    ({"scheme": "euler"}, r"scheme = 'euler': allowed one of 'newmark', 'hht', 'houbolt', 'sdirk'"),
    ({"alpha": -0.1}, r"alpha = -0.1 for scheme = 'newmark': allowed for scheme 'hht' only"),
    ({"scheme": "hht", "alpha": 0.1}, r"alpha = 0.1: allowed a finite number >= -0.333333 and <= 0"),
    ({"speed_rpm": 0, "acceleration_rpm_s": 100}, r"the start speed must be > 0"),
    ({"acceleration_rpm_s": -2e5}, r"ends at -1000 rpm; allowed: an end speed > 0"),
    ({"start": "moving"}, r"start = 'moving': allowed one of 'equilibrium', 'rest'"),
    ({"newton_rtol": 1.0}, r"newton_rtol = 1.0: allowed a finite number > 0 and < 1"),
    ({"speed_rpm": float("nan")}, r"speed_rpm = nan: allowed a speed from 0 to 1e\+07 rpm"),
    ({"compile": "yes"}, r"compile = 'yes': allowed are True \(compile the steps to C\) and False"),
])
def test_bad_arguments_are_refused_by_name_before_any_work(rotor, kwargs, message):
    with pytest.raises(OptionError, match=message):
        transient(rotor, **{"t_end": 0.01, "step": 1e-4, **kwargs})
