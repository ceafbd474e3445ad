"""The Python API's stability map and seal-whirl cycles (runtime/api/nonlinear.py), on the bundled turbocharger with
linear bearings in place of its ball bearings and without unbalance: the seal alone is nonlinear, so that the Hopf
point and a short whirl branch cost a second or two."""

import re

import numpy as np
import pytest
import scipy.linalg
import xarray
from figure_files import branch_points
from matplotlib.figure import Figure

from rotorgen.runtime.api.nonlinear import equilibria, whirl
from rotorgen.runtime.api.rotor import Rotor
from rotorgen.runtime.cli.common import bundled_example
from rotorgen.runtime.errors import ModelError, OptionError
from rotorgen.runtime.nonlinear import equilibria as eq_module
from rotorgen.runtime.present import files_nonlinear

RPM = 30 / np.pi
LINEAR_BEARINGS = """
[[bearing]]
node = 1
type = "linear"
kvv = 4e7
kww = 4e7

[[bearing]]
node = 3
type = "linear"
kvv = 1e8
kww = 1e8

"""


def seal_rotor_toml():
    """The bundled model with its ball bearings replaced by linear ones of their linear stiffness (4e7 and 1e8 N/m)
    and its unbalance removed."""
    text = bundled_example().read_text()
    head, rest = text.split("[[bearing]]", 1)
    head = re.sub(r"\[\[unbalance\]\][^\[]*", "", head)
    return head + LINEAR_BEARINGS + "[[seal]]" + rest.split("[[seal]]", 1)[1]


@pytest.fixture(scope="module")
def rotor():
    return Rotor.loads(seal_rotor_toml())


@pytest.fixture(scope="module")
def stability(rotor):
    return equilibria(rotor, np.linspace(1000, 12000, 23))


@pytest.fixture(scope="module")
def cycles(rotor):
    """Three whirl cycles from 1.04 × the Hopf speed (the default start), H = 3, from 100 µm of the critical mode."""
    return whirl(rotor, 9000, harmonics=3, amplitude=1e-4, max_points=3)


def onset_by_bisection(rotor, lo_rpm=1000.0, hi_rpm=12000.0, tol_rpm=1e-4):
    """(speed rpm, frequency Hz) where the equilibrium loses stability, by a second method: the spectral abscissa
    max Re λ of the generalised problem [[0, I], [−K, −C]] x = λ [[I, 0], [0, M]] x of the linearisation about the
    equilibrium (Hopf's condition: Kuznetsov, Elements of Applied Bifurcation Theory, 3rd ed. 2004, §3.4), bisected
    from a 500 rpm grid; the frequency is Im λ / 2π of the eigenvalue of largest real part there."""
    auto = eq_module.autonomous(rotor.runtime_system)
    n = auto.n
    identity, zero = np.eye(n), np.zeros((n, n))

    def rightmost(speed_rpm):
        q, _ = eq_module.solve(auto, speed_rpm / RPM, np.zeros(n))
        K, C, M = (np.asarray(x) for x in auto.linearization(q, speed_rpm / RPM))
        lam = scipy.linalg.eigvals(np.block([[zero, identity], [-K, -C]]), np.block([[identity, zero], [zero, M]]))
        lam = lam[np.isfinite(lam)]
        return lam[np.argmax(lam.real + 1e-9 * np.sign(lam.imag))]  # of a pair, the one with Im λ > 0

    grid = np.arange(lo_rpm, hi_rpm + 1, 500.0)
    k = next(i for i, s in enumerate(grid) if rightmost(s).real > 0)
    lo, hi = grid[k - 1], grid[k]
    while hi - lo > tol_rpm:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if rightmost(mid).real < 0 else (lo, mid)
    return 0.5 * (lo + hi), abs(rightmost(0.5 * (lo + hi)).imag) / (2 * np.pi)


def test_the_hopf_point_is_where_the_spectral_abscissa_changes_sign(rotor, stability):
    """The Hopf point in rpm and Hz is the bisection's (:func:`onset_by_bisection`): both solve the equilibrium to
    1e-10 of the force scale; 1e-3 rpm is ten bisection brackets."""
    speed_rpm, frequency_hz = onset_by_bisection(rotor)
    assert stability.hopf_speeds_rpm == pytest.approx([speed_rpm], abs=1e-3)
    assert stability.onset_rpm == pytest.approx(speed_rpm, abs=1e-3)
    assert stability.hopf_frequencies_hz == pytest.approx([frequency_hz], rel=1e-6)
    np.testing.assert_allclose(stability.speeds_rpm, np.linspace(1000, 12000, 23), rtol=1e-15)
    assert [s for s, x in zip(stability.stability, stability.speeds_rpm) if x < speed_rpm] == ["stable"] * 11
    assert stability.to_dict()["hopf_points"][0]["frequency_hz"] == stability.hopf_frequencies_hz[0]


def test_the_stability_map_plots_files_and_reads(stability, tmp_path):
    """to_xarray is files_nonlinear.equilibria_dataset; to_netcdf round-trips; plot draws max Re λ against rpm, into
    axes given; summary names the Hopf point."""
    assert stability.to_xarray().identical(files_nonlinear.equilibria_dataset(stability.data))
    with xarray.open_dataset(stability.to_netcdf(tmp_path / "stability.nc")) as ds:
        np.testing.assert_array_equal(ds["spectral_abscissa"].values, stability.spectral_abscissa)
    fig = Figure()
    ax = fig.add_subplot()
    assert stability.plot(ax=ax) is fig and isinstance(stability.plot(), Figure)
    x, y = ax.get_lines()[0].get_data()
    np.testing.assert_allclose(x, stability.speeds_rpm, rtol=1e-12)
    np.testing.assert_array_equal(y, stability.spectral_abscissa)
    assert f"Hopf point at {stability.onset_rpm:.0f} rpm" in repr(stability)


def test_the_whirl_cycles_grow_from_the_hopf_point_as_its_normal_form_says(stability, cycles):
    """A supercritical Hopf bifurcation (Kuznetsov §3.4, the normal form ṙ = r (μ − r²)): near it the cycle's
    amplitude² grows linearly with the speed from zero at the Hopf point, and its frequency starts at the Hopf
    frequency.  The three cycles' amplitude², extrapolated linearly, vanish within 1 % of the Hopf speed (higher
    terms of the normal form), their frequencies extrapolated to it are the Hopf frequency within 0.1 %."""
    # the whirl's own search for it (from 500 rpm, 40 speeds) finds the same point
    assert cycles.hopf_speed_rpm == pytest.approx(stability.onset_rpm, abs=1e-3)
    assert cycles.hopf_frequency_hz == pytest.approx(stability.hopf_frequencies_hz[0], rel=1e-9)
    speeds, a2 = cycles.speeds_rpm, cycles.amplitudes_m**2
    slope, intercept = np.polyfit(speeds, a2, 1)
    assert -intercept / slope == pytest.approx(cycles.hopf_speed_rpm, rel=1e-2)
    frequency = np.polyval(np.polyfit(speeds, cycles.whirl_frequencies_hz, 1), cycles.hopf_speed_rpm)
    assert frequency == pytest.approx(cycles.hopf_frequency_hz, rel=1e-3)
    assert speeds[0] == pytest.approx(1.04 * cycles.hopf_speed_rpm, rel=1e-12) and all(cycles.stable)
    np.testing.assert_allclose(cycles.whirl_frequencies_hz, cycles.data.u[:, -1] / (2 * np.pi), rtol=1e-15)


def test_the_whirl_branch_plots_files_and_summarises(cycles, tmp_path):
    """to_xarray is files_nonlinear.cycles_dataset with the result's file attributes (the Hopf point's speed among
    them); the plot draws each cycle at its speed (rpm) and amplitude (µm); the summary and its plain data list each
    cycle."""
    assert cycles.file_attributes()["hopf_speed_rad_s"] == cycles.hopf.speed
    expected = files_nonlinear.cycles_dataset(cycles.problem, cycles.data, cycles.amplitude, cycles.file_attributes())
    assert cycles.to_xarray().identical(expected)
    with xarray.open_dataset(cycles.to_netcdf(tmp_path / "whirl.nc")) as ds:
        np.testing.assert_array_equal(ds["amplitude"].values, cycles.amplitudes_m)
    fig = Figure()
    assert cycles.plot(ax=fig.add_subplot()) is fig
    x, y = branch_points(fig)
    np.testing.assert_allclose(x, cycles.speeds_rpm, rtol=1e-12)
    np.testing.assert_allclose(y, cycles.amplitudes_m * 1e6, rtol=1e-12)
    points = cycles.to_dict()["points"]
    assert [p["speed_rpm"] for p in points] == pytest.approx(cycles.speeds_rpm, rel=1e-15)
    assert len(cycles.summary()) == 3 + 3 and "completed" in repr(cycles)


def test_an_interrupted_whirl_keeps_its_cycles_and_says_so(rotor, cycles):
    """Ctrl-C at the first report (of the second cycle; the start is not reported): those two cycles, the first two of
    the uninterrupted branch."""

    def stop(i, speed, h):
        raise KeyboardInterrupt

    cut = whirl(rotor, 9000, harmonics=3, amplitude=1e-4, max_points=3, progress=stop)
    assert cut.interrupted and cut.status == "interrupted" and "interrupted" in repr(cut)
    np.testing.assert_allclose(cut.speeds_rpm, cycles.speeds_rpm[:2], rtol=1e-12)
    np.testing.assert_allclose(cut.amplitudes_m, cycles.amplitudes_m[:2], rtol=1e-12)


def test_whirl_refuses_a_rotor_without_seal_and_a_start_below_the_hopf_point(rotor):
    no_seal = Rotor.loads(seal_rotor_toml().split("[[seal]]")[0] + "[damping]\nbeta = 1e-5\n")
    with pytest.raises(ModelError, match="the rotor has no seal"):
        whirl(no_seal)
    with pytest.raises(ModelError, match=r"start_rpm = 3000 must lie between the Hopf point \(\d+ rpm\) and end_rpm"):
        whirl(rotor, 9000, start_rpm=3000)


@pytest.mark.parametrize("call, message", [
    (lambda r: equilibria(r, [2000, 1000]), r"speeds_rpm = \[2000, 1000\]: allowed are strictly increasing speeds"),
    (lambda r: equilibria(r, [1000]), r"speeds_rpm: 1 speeds; allowed are 2 to 100,000"),
    (lambda r: equilibria(r, (1000, 900, 5)), r"speeds_rpm = \(1000, 900, 5\): allowed is \(low, high, n\) with low < high"),
    (lambda r: equilibria(r, [1000, 2000], bearings="hertz"), r"bearings = 'hertz': allowed one of 'averaged', 'linear'"),
    (lambda r: whirl(r, 9000, start_rpm=9500), r"start_rpm = 9500 and end_rpm = 9000: allowed is start_rpm < end_rpm"),
    (lambda r: whirl(r, harmonics=0), r"harmonics = 0: allowed a whole number >= 1"),
    (lambda r: whirl(r, node=7), r"node = 7: allowed a node of 'turbocharger', 0..4"),
    (lambda r: whirl(r, confirm_steps=2), r"confirm_steps = 2: allowed a whole number >= 4"),
    (lambda r: whirl(r, confirm_budget_s=-1), r"confirm_budget_s = -1"),
])
def test_bad_arguments_are_refused_by_name(rotor, call, message):
    with pytest.raises(OptionError, match=message):
        call(rotor)
