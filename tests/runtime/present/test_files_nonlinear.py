"""The branch files: one writer behind the shooting, harmonic-balance and whirl-cycle branches.

The branches are small hand-made objects with the attributes the writers read (on the short rotor of rotors.py);
each file read back (xarray, as a user reads it) must hold exactly what was given — the speeds, unknowns, multipliers, stability and amplitude — and
the special points' kinds decoded through the file's own flag_values/flag_meanings (CF conventions §3.5).
"""

from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest
import xarray

from rotors import short_rotor
from rotorgen.runtime.present.files_nonlinear import cycles_dataset, save_cycles, save_hb_branch, save_shooting_branch
from rotorgen.runtime.present.results import read_netcdf

ROTOR = short_rotor()  # 2 nodes, 8 coordinates
SPEEDS = np.array([300.0, 310.0, 320.0])  # rad/s
COMMON = SimpleNamespace(revolutions=Fraction(10, 31), note="common period 10/31 revolution(s)")
AMPLITUDE = SimpleNamespace(values=np.array([1e-5, 2e-5, 3e-5]), special=np.array([2.5e-5]), label="peak-to-peak v, node 1",
                            node=1, dof="v", kind="peak_to_peak")


def point(kind, lam, after):
    return SimpleNamespace(kind=kind, lam=lam, after=after, test_value=1e-10)


def status(**more):
    return {"status": "interrupted", "message": "interrupted (Ctrl-C) after 3 points", "interrupted": True,
            "interrupted_by": "Ctrl-C", "rejected": 0, "kind": "periodic", "parameter": "speed",
            "nonsmooth": "exact Hertz contact", **more}


def kinds(ds):
    """The special points' kinds, decoded by the file's own flags."""
    var = ds["special_kind"]
    names = dict(zip(var.attrs["flag_values"].tolist(), var.attrs["flag_meanings"].split()))
    return [names[int(code)] for code in var.values]


def test_a_shooting_branch_file_holds_the_branch(tmp_path):
    """The shooting unknowns (q, q̇) of each point are the segment's displacements, rotations and velocities at
    (node, direction): entry 4 node + k of q and 8 + 4 node + k of q̇ (v, w = k 0, 1; theta_y, theta_z = 2, 3)."""
    spectrum = np.array([[0.9 + 0.1j, 0.5], [0.95 + 0.2j, 0.4], [-1.1, 0.3]])
    u = np.arange(48.0).reshape(3, 16)
    branch = SimpleNamespace(lam=SPEEDS, u=u, spectrum=spectrum, stable=np.array([True, True, False]),
                             special=[point("PD", 315.0, 1)], **status())
    rf = SimpleNamespace(rotor=ROTOR, common=COMMON, shooting=SimpleNamespace(description="RK4, 128 steps", n_segments=1),
                         n_steps=128, parameter=None)
    save_shooting_branch(rf, branch, tmp_path / "b.nc", AMPLITUDE)
    with xarray.open_dataset(tmp_path / "b.nc") as ds:
        np.testing.assert_array_equal(ds["speed_rad_s"], SPEEDS)
        np.testing.assert_allclose(ds["speed_rpm"], SPEEDS * 60 / (2 * np.pi), rtol=1e-15)
        for node in (0, 1):
            np.testing.assert_array_equal(ds["segment_displacement"].sel(segment=0, node=node, direction="w"), u[:, 4 * node + 1])
            np.testing.assert_array_equal(ds["segment_rotation"].sel(segment=0, node=node, angle="theta_y"), u[:, 4 * node + 2])
            np.testing.assert_array_equal(ds["segment_angular_velocity"].sel(segment=0, node=node, angle="theta_z"),
                                          u[:, 8 + 4 * node + 3])
        np.testing.assert_array_equal(ds["multiplier_real"] + 1j * ds["multiplier_imag"], spectrum)
        np.testing.assert_array_equal(ds["stable"], [1, 1, 0])
        np.testing.assert_allclose(ds["max_multiplier_modulus"], [np.hypot(0.9, 0.1), np.hypot(0.95, 0.2), 1.1], rtol=1e-15)
        assert kinds(ds) == ["PD"] and ds["special_speed_rad_s"].values.tolist() == [315.0]
        assert ds["special_after"].values.tolist() == [1]
        np.testing.assert_array_equal(ds["amplitude"], AMPLITUDE.values)
        np.testing.assert_array_equal(ds["special_amplitude"], AMPLITUDE.special)
        assert ds["amplitude"].attrs == {"units": "m", "long_name": "peak-to-peak v, node 1", "measure_node": 1,
                                         "measure_dof": "v", "measure_kind": "peak_to_peak"}
    _, attrs = read_netcdf(tmp_path / "b.nc")
    assert attrs["analysis"] == "speed_continuation" and "[[bearing]]" in attrs["model_toml"]
    assert attrs["status"] == "interrupted" and attrs["interrupted"] == 1 and attrs["nonsmooth"] == "exact Hertz contact"
    assert attrs["revolutions"] == "10/31" and attrs["integrator"] == "RK4, 128 steps"


def test_a_harmonic_balance_branch_without_special_points_or_stability_has_them_empty(tmp_path):
    """No special point and no fold: their variables are there, of length zero; continued without stability, the
    file has no stability variables.  Every row of the real coefficients k gives X_0 = k, X_1 = X_2 = k (1 − i)."""
    coefficients = [np.full((5, 8), k) for k in (1.0, 2.0, 3.0)]  # 2H + 1 = 5 rows (H = 2), 8 coordinates
    branch = SimpleNamespace(lam=SPEEDS, u=np.zeros((3, 40)), checks=[], special=[], **status(kind="algebraic"))
    rhb = SimpleNamespace(rotor=ROTOR, common=COMMON, condensed=False, H=2, omega=lambda speed: speed / 2,
                          hb=SimpleNamespace(n_time=64, coefficients_along=lambda u, omega: np.array(coefficients)))
    save_hb_branch(rhb, branch, tmp_path / "hb.nc")
    data, attrs = read_netcdf(tmp_path / "hb.nc")
    assert "stable" not in data and "max_multiplier_modulus" not in data
    assert data["special_kind"].size == 0 and data["fold_speed_rpm"].size == 0
    k = np.array([1.0, 2.0, 3.0])[:, None, None, None]
    np.testing.assert_array_equal(data["displacement"], k * np.array([1, 1 - 1j, 1 - 1j])[None, :, None, None] * np.ones((3, 3, 2, 2)))
    np.testing.assert_array_equal(data["harmonic"], [0, 1, 2])
    np.testing.assert_allclose(data["fundamental_frequency"], SPEEDS / 2 / (2 * np.pi), rtol=1e-15)  # Hz
    assert attrs["H"] == 2 and attrs["n_time"] == 64
    assert attrs["method"] == "harmonic balance" and attrs["analysis"] == "speed_continuation_hb"


def test_a_harmonic_balance_branch_file_holds_the_fold_verdicts(tmp_path):
    checks = [SimpleNamespace(hb_speed=312.0, shooting_speed=312.5, confirmed=True, tolerance=1e-3, message="confirmed"),
              SimpleNamespace(hb_speed=318.0, shooting_speed=None, confirmed=False, tolerance=1e-3, message="none found")]
    branch = SimpleNamespace(lam=SPEEDS, u=np.zeros((3, 12)), stable=np.array([True, False, True]),
                             spectrum=np.array([[0.9j, 0.1], [-1.2, 0.5], [0.8, 0.2]]),  # by decreasing modulus
                             checks=checks, special=[point("fold", 312.0, 0), point("fold", 318.0, 1)], **status())
    rhb = SimpleNamespace(rotor=ROTOR, common=COMMON, condensed=True, H=1, omega=lambda speed: speed,
                          hb=SimpleNamespace(n_time=16, nl_dofs=[0, 1, 4, 5],
                                             coefficients_along=lambda u, omega: np.zeros((3, 3, 8))))
    amplitude = SimpleNamespace(values=AMPLITUDE.values, special=np.array([2.5e-5, 2.6e-5]), label=AMPLITUDE.label,
                                node=1, dof="v", kind="peak_to_peak")
    save_hb_branch(rhb, branch, tmp_path / "hb.nc", amplitude)  # one amplitude per special point
    with xarray.open_dataset(tmp_path / "hb.nc") as ds:
        np.testing.assert_array_equal(ds["fold_speed_rad_s"], [312.0, 318.0])
        np.testing.assert_array_equal(ds["fold_shooting_speed_rad_s"], [312.5, np.nan])  # NaN: no fold found by shooting
        np.testing.assert_array_equal(ds["fold_confirmed"], [1, 0])
        assert kinds(ds) == ["fold", "fold"]
        np.testing.assert_array_equal(ds["stable"], [1, 0, 1])
        np.testing.assert_array_equal(ds["max_multiplier_modulus"], [0.9, 1.2, 0.8])
        assert ds["max_multiplier_modulus"].attrs["long_name"].endswith("monodromy along the orbit (Lawson RK4)")


def test_a_whirl_cycle_file_holds_the_whirl_frequency_and_the_extra_attributes(tmp_path):
    """u = (Y, ω), Y harmonic-major (a0, a1, b1 of v and w at node 1): X_0 = a0, X_1 = a1 − i b1; ω (rad/s)
    written as the whirl frequency in Hz."""
    Y = np.arange(18.0).reshape(3, 6)
    u = np.column_stack([Y, [200.0, 201.0, 202.0]])
    from rotorgen.runtime.nonlinear.whirl_checks import SpecialCheck

    checks = [SpecialCheck("NS", 0, 305.0, 0.6 + 0.8j, 306.0, 0.61 + 0.79j, True, "confirmed", 0.01, "ok", 2.5),
              SpecialCheck("stability", 1, 310.0, 1.0 + 0j, None, None, False, "skipped", 0.01, "budget", 0.0)]
    branch = SimpleNamespace(lam=SPEEDS, u=u, spectrum=np.array([[0.5], [0.7], [0.99]]), stable=np.array([True] * 3),
                             special=[point("NS", 305.0, 0)], checks=checks, **status())
    rc = SimpleNamespace(system=SimpleNamespace(rotor=ROTOR), cycles=SimpleNamespace(hb=SimpleNamespace(H=1)), S=[4, 5])
    save_cycles(rc, branch, tmp_path / "w.nc", AMPLITUDE, {"hopf_speed_rad_s": 290.0})
    data, attrs = read_netcdf(tmp_path / "w.nc")
    np.testing.assert_allclose(data["whirl_frequency"], np.array([200.0, 201.0, 202.0]) / (2 * np.pi), rtol=1e-15)
    np.testing.assert_array_equal(data["displacement"][:, 0], Y[:, 0:2])
    np.testing.assert_array_equal(data["displacement"][:, 1], Y[:, 2:4] - 1j * Y[:, 4:6])
    assert data["nl_node"].tolist() == [1, 1] and data["nl_direction"].tolist() == ["v", "w"]
    np.testing.assert_array_equal(data["max_multiplier_modulus"], [0.5, 0.7, 0.99])
    np.testing.assert_array_equal(data["amplitude"], AMPLITUDE.values)
    assert attrs["harmonics"] == 1 and attrs["nl_dofs"] == "4 5" and attrs["hopf_speed_rad_s"] == pytest.approx(290.0)
    assert attrs["analysis"] == "whirl_cycles"
    # shooting's verdicts along "check": both speeds (NaN where shooting gave none) and multipliers, the status flags
    np.testing.assert_array_equal(data["check_shooting_speed_rad_s"], [306.0, np.nan])
    np.testing.assert_array_equal(data["check_hb_multiplier"], [0.6 + 0.8j, 1.0])
    assert data["check_status"].tolist() == [0, 3] and data["check_kind"].tolist() == [4, 6]
    assert data["check_message"].tolist() == ["ok", "budget"]
    from rotorgen.runtime.api.open import _special_checks  # rg.open reads them back as they were

    assert _special_checks(cycles_dataset(rc, branch, AMPLITUDE)) == checks
