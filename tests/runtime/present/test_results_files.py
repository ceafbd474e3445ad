"""Every results file the project writes follows the CF conventions and reads back as the Dataset written.

Each dataset is built from a small fixture: the linear analyses and a transient run on a three-node rotor on linear
bearings (milliseconds), the nonlinear results as hand-made objects with the attributes the writers read.  The
checks are the conventions' (CF-1.10 §2.5.1, §3.1, §3.3, §3.5, §5), not the writers' own output: every dimension
has a coordinate, every variable a long_name, every real quantity a units string from the list below (each one
checked with UDUNITS-2's own ``udunits2`` program: "rpm" is defined there as 2π/60 s-1, "rad s-1" as s-1, …),
frequencies in Hz, speeds in rpm beside rad/s, no float32 attribute; the coordinates map back to the flat DOF
vector by the model's own rule (``Rotor.dof``); and each file opens in xarray, in the netCDF library itself
(netCDF4-python) and in a second HDF5 reader (h5netcdf), compressed, and reads back identical.
"""

from fractions import Fraction
from types import SimpleNamespace

import netCDF4
import numpy as np
import pytest
import xarray

from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.linear import campbell, modal, unbalance
from rotorgen.runtime.model.rotor import Disc, Material, Rotor, ShaftSection, Unbalance
from rotorgen.runtime.present import files_linear, files_nonlinear, files_static, files_transient
from rotorgen.runtime.present.files_nonlinear import complex_harmonics
from rotorgen.runtime.present.results import read_dataset, write_dataset
from rotorgen.runtime.system import diagrams, static
from rotorgen.runtime.system.assembly import assemble
from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient import integrate

STEEL = Material(E=2.1e11, rho=7800.0, nu=0.3)
ROTOR = Rotor(  # 3 nodes, 12 DOFs
    sections=(ShaftSection(0.3, 0.02, STEEL, n_elements=2),),
    discs=(Disc(1, 2.0, 0.01, 0.02),),
    bearings=(LinearBearing(0, 1e7 * np.eye(2), 30 * np.eye(2)), LinearBearing(2, 1e7 * np.eye(2), 30 * np.eye(2))),
    unbalances=(Unbalance(1, 1e-5),), node_labels={1: "disc"}, name="three nodes",
)
N_DOFS = 12
#: The units strings the files may use, each a valid UDUNITS-2 unit.
UNITS = {"m", "rad", "m s-1", "rad s-1", "s", "s-1", "Hz", "rpm", "N", "N m", "1"}
#: Real variables without one unit, and the coordinate that gives their entries' units: the monodromy's entries are
#: in state_units[i] per state_units[j], a harmonic balance's unknowns in unknown_units[j].
MIXED_UNITS = {"monodromy": "state_units", "unknowns": "unknown_units"}
SPEEDS = np.array([300.0, 310.0, 320.0])  # rad/s
COMMON = SimpleNamespace(revolutions=Fraction(10, 31), note="common period 10/31 revolution(s)")
AMPLITUDE = SimpleNamespace(values=np.array([1e-5, 2e-5, 3e-5]), special=np.array([2.5e-5]), label="peak-to-peak v, node 1",
                            node=1, dof="v", kind="peak_to_peak")
SPECIAL = [SimpleNamespace(kind="PD", lam=315.0, after=1, test_value=1e-9)]
#: A bounded peak with its amplification factor and separation margin, and an unbounded one without them.
PEAKS = [SimpleNamespace(node=1, speed_rpm=2950.0, amplitude=1e-5, unbounded=False, amplification_factor=6.5,
                         separation_margin=12.0),
         SimpleNamespace(node=1, speed_rpm=9000.0, amplitude=np.inf, unbounded=True, amplification_factor=None,
                         separation_margin=None)]
STATUS = dict(status="completed", message="", interrupted=False, nonsmooth="smooth", interrupted_by="", rejected=0,
              kind="periodic", parameter="speed")
RNG = np.random.default_rng(5)


def _state(*shape):
    return RNG.standard_normal(shape + (2 * N_DOFS,)) * 1e-5


def _linear():
    a = assemble(ROTOR)
    c = campbell.campbell(a, np.array([0.0, 500.0, 1000.0]), 4)
    return {"modes": files_linear.modes_dataset(modal.modes(a, 300.0, 4)), "campbell": files_linear.campbell_dataset(c),
            "unbalance": files_linear.unbalance_dataset(unbalance.unbalance_response(a, SPEEDS), PEAKS, "bearings")}


def _static():
    eq = static.equilibrium(System(ROTOR))
    return files_static.static_dataset(eq, diagrams.section_forces(ROTOR, eq.q))


def _transient():
    tr = integrate.run(System(ROTOR), integrate.Scheme("newmark"), h=1e-4, t_end=1e-3, speed=300.0, block_size=5,
                       compile=False)
    return files_transient.transient_dataset(tr)


def _bifurcation():
    result = SimpleNamespace(
        rotor=ROTOR, values=SPEEDS[:2], unit="rad/s", parameter="speed", direction=np.array([1, -1]), speeds=SPEEDS[:2],
        samples=[np.array([1e-6, 2e-6]), np.array([3e-6])], periods=np.array([0.02, 0.019]), sampling="revolution",
        status=("completed", "failed"), q_end=_state(2)[:, :N_DOFS], qd_end=_state(2)[:, N_DOFS:],
        wall_time=np.array([0.5, 0.4]), dof="v", node=1, t_end=0.1, h=1e-4, skip=0.5, scheme="houbolt",
        continuation=True, interrupted=False, interrupted_by="", messages=("", "diverged"))
    return files_transient.bifurcation_dataset(result, ("completed", "failed"))


def _equilibria():
    hopf = [SimpleNamespace(speed=310.0, frequency=600.0, frequency_hz=600.0 / (2 * np.pi), whirl="forward",
                            unstable_above=True, node_whirl=("forward",) * (N_DOFS // 4), q=_state()[:N_DOFS],
                            real_part=1e-12)]
    result = SimpleNamespace(
        rotor=ROTOR, speeds=SPEEDS, q=_state(3)[:, :N_DOFS], residual=np.array([1e-9, 2e-9, 1e-9]),
        eigenvalues=RNG.standard_normal((3, 2 * N_DOFS)) + 1j * RNG.standard_normal((3, 2 * N_DOFS)),
        spectral_abscissa=np.array([-1.0, 0.5, 1.0]), stability=("stable", "unstable", "unstable"), hopf=hopf,
        bearings="linear", quadrature=8, note="", messages=("", "", ""))
    return files_nonlinear.equilibria_dataset(result)


def _forced():
    return SimpleNamespace(rotor=ROTOR, common=COMMON, shooting=SimpleNamespace(description="RK4, 128 steps",
                                                                                 n_segments=2),
                           n_steps=128, parameter=None)


def _orbit():
    n2 = 2 * N_DOFS
    orbit = SimpleNamespace(t=np.linspace(0, 0.02, 5), z=_state(5), z0=_state(), multipliers=np.linspace(0.9, 0.1, n2) + 0.1j,
                            monodromy=RNG.standard_normal((n2, n2)), method="shooting", integrator="RK4",
                            nonsmooth="smooth", period=0.02, stable=True, diagnostic=1e-9, diagnostic_kind="Liouville",
                            residual=1e-12, p=np.array([310.0 * 31 / 10]), parameter_names=("omega",))
    return files_nonlinear.orbit_dataset(_forced(), orbit, 310.0)


def _shooting_branch():
    branch = SimpleNamespace(lam=SPEEDS, u=_state(3, 2).reshape(3, -1), spectrum=RNG.standard_normal((3, 2 * N_DOFS)) + 0j,
                             stable=np.array([True, True, False]), special=SPECIAL, **STATUS)
    return files_nonlinear.shooting_branch_dataset(_forced(), branch, AMPLITUDE)


def _hb_branch():
    checks = [SimpleNamespace(hb_speed=312.0, shooting_speed=None, confirmed=False, tolerance=1e-3,
                              message="no fold found by shooting")]
    branch = SimpleNamespace(lam=SPEEDS, u=np.zeros((3, 5)), stable=np.array([True, False, True]),
                             spectrum=np.array([[0.9j], [-1.2], [0.8]]), checks=checks, special=SPECIAL, **STATUS)
    rhb = SimpleNamespace(rotor=ROTOR, common=COMMON, condensed=True, H=2, omega=lambda speed: speed,
                          hb=SimpleNamespace(n_time=16, nl_dofs=[0],
                                             coefficients_along=lambda u, omega: RNG.standard_normal((3, 5, N_DOFS))))
    return files_nonlinear.hb_branch_dataset(rhb, branch, AMPLITUDE)


def _cycles():
    H, S = 1, [4, 5]  # node 1: v, w
    checks = [SimpleNamespace(kind="PD", after=1, hb_speed=312.0, hb_multiplier=-1.0 + 0j, shooting_speed=312.1,
                              shooting_multiplier=-1.0 + 1e-4j, confirmed=True, status="confirmed", tolerance=1e-2,
                              message="confirmed by shooting", seconds=3.0)]
    branch = SimpleNamespace(lam=SPEEDS, u=np.column_stack([RNG.standard_normal((3, 3 * len(S))), [600.0, 601.0, 602.0]]),
                             spectrum=np.array([[0.5], [0.7], [0.99]]), stable=np.array([True] * 3), special=[],
                             checks=checks, **STATUS)
    rc = SimpleNamespace(system=SimpleNamespace(rotor=ROTOR), cycles=SimpleNamespace(hb=SimpleNamespace(H=H)), S=S)
    amplitude = SimpleNamespace(values=AMPLITUDE.values, special=np.zeros(0), label=AMPLITUDE.label,
                                node=1, dof="v", kind="peak_to_peak")
    return files_nonlinear.cycles_dataset(rc, branch, amplitude, {"hopf_speed_rad_s": 290.0})


@pytest.fixture(scope="module")
def datasets():
    """{name: Dataset} of every kind of results file."""
    return {**_linear(), "static": _static(), "transient": _transient(), "bifurcation": _bifurcation(), "equilibria": _equilibria(),
            "orbit": _orbit(), "shooting_branch": _shooting_branch(), "hb_branch": _hb_branch(), "cycles": _cycles()}


KINDS = ["modes", "campbell", "unbalance", "static", "transient", "bifurcation", "equilibria", "orbit", "shooting_branch",
         "hb_branch", "cycles"]


def _no_float32(attrs, where):
    for key, value in attrs.items():
        assert np.asarray(value).dtype != np.float32, f"{where}: attribute {key} is float32"


@pytest.mark.parametrize("kind", KINDS)
def test_every_results_dataset_follows_the_cf_conventions(datasets, kind):
    ds = datasets[kind]
    assert ds.attrs["Conventions"] == "CF-1.10" and ds.attrs["model_toml"] and ds.attrs["model_name"] == ROTOR.name
    _no_float32(ds.attrs, kind)
    for dim in ds.dims:
        assert dim in ds.coords and ds[dim].dims == (dim,), f"{kind}: dimension {dim} has no coordinate"
    for name, var in ds.variables.items():
        where = f"{kind}: {name}"
        assert var.attrs.get("long_name"), f"{where} has no long_name"
        _no_float32(var.attrs, where)
        units = var.attrs.get("units")
        if var.dtype.kind in "fc" and name not in MIXED_UNITS:
            assert units in UNITS, f"{where}: units {units!r}"
        assert units is None or units in UNITS, f"{where}: units {units!r}"
        if "flag_values" in var.attrs:
            assert len(var.attrs["flag_values"]) == len(var.attrs["flag_meanings"].split()), where
        if "frequency" in name:
            assert units == "Hz", f"{where}: a frequency in {units}"
        if name.endswith("_rpm"):
            assert units == "rpm" and np.allclose(var.values, ds[name[:-4] + "_rad_s"].values * 60 / (2 * np.pi),
                                                  rtol=1e-15, equal_nan=True), where
    for name in MIXED_UNITS.keys() & set(ds.variables):
        assert MIXED_UNITS[name] in ds[name].attrs["long_name"] and MIXED_UNITS[name] in ds.coords


@pytest.mark.parametrize("kind", KINDS)
def test_every_results_file_reads_back_as_the_dataset_written(datasets, kind, tmp_path):
    """Written (compressed netCDF-4), read back with xarray: identical, complex variables joined; the same through
    h5netcdf; the netCDF library opens it, every numeric variable deflated with the shuffle filter, complex ones as
    real and imaginary parts."""
    ds, path = datasets[kind], tmp_path / f"{kind}.nc"
    write_dataset(ds, path)
    back = read_dataset(path)
    xarray.testing.assert_identical(back, ds)
    with xarray.open_dataset(path, engine="h5netcdf") as other, xarray.open_dataset(path, engine="netcdf4") as raw:
        xarray.testing.assert_identical(other.load(), raw.load())
    with netCDF4.Dataset(path) as f:
        assert f.data_model == "NETCDF4" and f.Conventions == "CF-1.10"
        for name, var in f.variables.items():
            if var.dtype != str and var.size:
                assert var.filters()["zlib"] and var.filters()["shuffle"], f"{kind}: {name} not compressed"
        for name in (n for n, v in ds.data_vars.items() if v.dtype.kind == "c"):
            assert name not in f.variables and f[name + "_imag"].complex_part == "imag"
            np.testing.assert_array_equal(f[name + "_real"][:] + 1j * f[name + "_imag"][:], ds[name].values)


def test_the_coordinates_of_a_node_are_the_model_s_dofs(datasets):
    """The unbalance response's displacement and rotation at (node, direction) are the flat amplitude vector Q at
    Rotor.dof(node, name), the model's own index rule (4 node + k)."""
    u = unbalance.unbalance_response(assemble(ROTOR), SPEEDS)
    ds = datasets["unbalance"]
    for node in range(ROTOR.n_nodes):
        for name in ("v", "w"):
            np.testing.assert_array_equal(ds["displacement"].sel(node=node, direction=name), u.Q[:, ROTOR.dof(node, name)])
        for name in ("theta_y", "theta_z"):
            np.testing.assert_array_equal(ds["rotation"].sel(node=node, angle=name), u.Q[:, ROTOR.dof(node, name)])
    assert ds["node_label"].values.tolist() == ["", "disc", ""]
    np.testing.assert_allclose(ds["node_position"], [0.0, 0.15, 0.3], rtol=1e-15)


def test_complex_fourier_coefficients_give_the_real_series():
    """a0 + Σ (a_k cos kθ + b_k sin kθ) = Re Σ X_k exp(i k θ) at any θ (the identity a cos + b sin = Re((a − ib) e^{iθ}))."""
    C = RNG.standard_normal((5, 3))  # a0, a1, b1, a2, b2 of 3 coordinates
    theta = np.linspace(0, 2 * np.pi, 7)
    series = C[0] + sum(C[2 * k - 1] * np.cos(k * t) + C[2 * k] * np.sin(k * t) for k, t in
                        ((k, theta[:, None]) for k in (1, 2)))
    X = complex_harmonics(C)
    assert X.shape == (3, 3)
    np.testing.assert_allclose((X[None] * np.exp(1j * np.arange(3)[None, :, None] * theta[:, None, None])).sum(1).real,
                               series, rtol=1e-13, atol=1e-13)


def test_frequencies_are_in_hertz(datasets):
    """The Hopf point's and the whirl cycle's frequencies, given in rad/s, are written in Hz (ω / 2π)."""
    assert datasets["equilibria"]["hopf_frequency"].values.tolist() == pytest.approx([600.0 / (2 * np.pi)], rel=1e-15)
    np.testing.assert_allclose(datasets["cycles"]["whirl_frequency"], np.array([600.0, 601.0, 602.0]) / (2 * np.pi),
                               rtol=1e-15)
