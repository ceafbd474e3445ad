"""A results file opened back into its result object: ``rg.open(path)``.

A results file (docs/results-files.md) carries the kind of its analysis (the global attribute ``analysis``) and the
model it was computed on (``model_toml``).  :func:`open` reads the file
(:func:`~rotorgen.runtime.present.results.read_dataset`), reloads the model as model text
(:func:`~rotorgen.runtime.model.toml_io.loads`), rebuilds from the model what the analysis ran on (assembly, system,
shooting or harmonic-balance problem) and the analysis' own object from the file's variables, so that the result's
``summary()``, accessors, ``plot()`` and ``to_xarray()`` are those of the result that wrote it.  Each kind is rebuilt
by one function of :data:`REBUILDERS`; what an analysis object holds and its file does not is listed in
:func:`open`'s docstring.
"""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from rotorgen.runtime.api.bifurcation import BifurcationResult
from rotorgen.runtime.api.frf import FRFResult
from rotorgen.runtime.api.stability import Level1Result
from rotorgen.runtime.api.linear import CampbellResult, ModalResult
from rotorgen.runtime.api.nonlinear import EquilibriaResult, WhirlResult
from rotorgen.runtime.api.branches import START_ORBIT
from rotorgen.runtime.api.periodic import HBBranchResult, PeriodicResult, ShootingBranchResult
from rotorgen.runtime.api.rotor import Rotor
from rotorgen.runtime.api.static import StaticResult
from rotorgen.runtime.api.transient import TransientResult
from rotorgen.runtime.api.unbalance import UnbalanceResult
from rotorgen.runtime.errors import ResultsFileError
from rotorgen.runtime.linear.campbell import Campbell, CriticalSpeed, Threshold
from rotorgen.runtime.linear.frf import FRF
from rotorgen.runtime.linear.level1 import Level1, Stage
from rotorgen.runtime.linear.modal import Modes
from rotorgen.runtime.linear.pairs import Pair
from rotorgen.runtime.linear.unbalance import UnbalanceResponse
from rotorgen.runtime.linear.whirl import orbits
from rotorgen.runtime.model import toml_io
from rotorgen.runtime.nonlinear import rotor_hb as rh
from rotorgen.runtime.nonlinear import rotor_periodic as rp
from rotorgen.runtime.nonlinear import whirl as whirl_module
from rotorgen.runtime.nonlinear.equilibria import Equilibria, HopfPoint
from rotorgen.runtime.nonlinear.measure import BranchMeasure
from rotorgen.runtime.nonlinear.whirl_checks import SpecialCheck
from rotorgen.runtime.numerics.continuation import Branch, SpecialPoint
from rotorgen.runtime.numerics.fourier import HBSolution, harmonic_amplitudes
from rotorgen.runtime.numerics.hb_limit_cycles import CondensedCycle
from rotorgen.runtime.numerics.shooting import PeriodicOrbit
from rotorgen.runtime.present.files_nonlinear import CHECK_KINDS, CHECK_STATUS, SPECIAL_CODES, real_harmonics
from rotorgen.runtime.present.results import WHIRL_CODES, read_dataset, support_variable
from rotorgen.runtime.studies.bifurcation_diagram import STATUSES, BifurcationDiagram
from rotorgen.runtime.system.static import StaticEquilibrium
from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient.contacts import ContactEvent
from rotorgen.runtime.transient.integrate import Transient
from rotorgen.runtime.transient.schemes import Scheme
from rotorgen.runtime.units import RPM_PER_RAD_S

#: The whirl labels of the files' codes (present.results.WHIRL_CODES inverted).
_WHIRL_LABELS = {code: label for label, code in WHIRL_CODES.items()}
#: The equilibria's stability and a node's sense of whirl at a Hopf point, by their codes in the file.
_STABILITY_LABELS = {1: "stable", 0: "marginal", -1: "unstable", -2: "failed"}
_NODE_WHIRL_LABELS = {1: "forward", 0: "still", -1: "backward"}
#: The special points' kinds by their codes (present.files_nonlinear.SPECIAL_CODES inverted).
_SPECIAL_KINDS = {code: kind for kind, code in SPECIAL_CODES.items()}


def open(path):  # rg.open; this module never needs the builtin
    """The result object a results file was written from, its model reloaded from the file.

    A results file is data: its model is read as any model file is, and a model that names ``.py`` element modules
    (code a model file may run only when its user allows it) is refused; nothing in the file is ever executed.
    What the analysis objects hold and the files do not comes back as follows: a transient's accelerations
    (``data.qdd``) and Newton iterations per step (``data.iterations``) are None, and so are a branch's tangents
    and steps and its special points' unknowns, spectra and vectors (it cannot be continued further); a Campbell
    diagram's and an unbalance response's assembly, an equilibrium's and a transient's system, a periodic orbit's
    and a forced branch's shooting problem (its common period, its collocation of the file's settings) and a
    harmonic-balance branch's problem (of the file's H, samples and condensation) and a whirl branch's (of its H
    and bearings) are rebuilt from the model.

    Parameters
    ----------
    path : str or Path
        a netCDF file written by a result's ``to_netcdf`` or by the command line.

    Returns
    -------
    Result
        of the class that wrote the file (ModalResult, CampbellResult, UnbalanceResult, FRFResult, Level1Result,
        StaticResult, TransientResult, EquilibriaResult, PeriodicResult, ShootingBranchResult, HBBranchResult,
        WhirlResult, BifurcationResult), on
        the model the file carries (``result.rotor``).

    Raises
    ------
    ResultsFileError
        for a file that is missing, not netCDF, not a rotorgen results file, of an analysis this version cannot
        open, or damaged (a variable or attribute missing or of the wrong shape).
    ModelError
        for a model in the file that does not load (the model file's own message, the results file named).
    """
    path = Path(path)
    ds = _read(path)
    analysis = ds.attrs.get("analysis")
    if analysis not in REBUILDERS:
        raise ResultsFileError(f"{path}: analysis = {analysis!r}; allowed (this version opens): "
                               f"{', '.join(REBUILDERS)}")
    rotor = _model(path, ds)
    try:
        return REBUILDERS[analysis](ds, rotor)
    except (KeyError, ValueError, IndexError) as exc:
        raise ResultsFileError(f"{path}: a {analysis} results file, damaged: {_what(exc)}") from exc


def _read(path):
    """The file's dataset; ResultsFileError for a file that is missing, not netCDF or not rotorgen's."""
    if not path.is_file():
        raise ResultsFileError(f"{path}: no such file")
    try:
        ds = read_dataset(path)
    except (OSError, ValueError) as exc:
        raise ResultsFileError(f"{path}: not a netCDF results file ({exc})") from exc
    missing = [key for key in ("analysis", "model_toml") if key not in ds.attrs]
    if missing:
        raise ResultsFileError(f"{path}: not a rotorgen results file: global attribute(s) {', '.join(missing)} "
                               "missing (a results file names its analysis and carries its model's TOML)")
    return ds


def _model(path, ds):
    """The API's Rotor of the file's model (``model_toml``), read as model text is (``.py`` element modules
    refused); its ModelError names the file."""
    model = toml_io.loads(ds.attrs["model_toml"], source_name=f"the model of results file {path} (model_toml)")
    return Rotor(model, checked=True)


def _what(exc):
    """What a rebuilding found wrong, in words (xarray's KeyError names a missing variable in a sentence)."""
    if isinstance(exc, KeyError):
        text = str(exc.args[0])
        missing = text.split("'")[1] if text.startswith("No variable named") else text
        return f"variable or attribute {missing!r} missing"
    return str(exc)


# -- the pieces every kind reads -------------------------------------------------------------------------------------


def _coordinates(ds, translation, rotation):
    """A field along the rotor's coordinates, joined from its (..., node, direction) and (..., node, angle)
    variables, and the supports' (..., support, direction) where the file has them: shape (..., n_dofs), the order
    of q (v, w, θ_y, θ_z per node, then v, w per support)."""
    nodal = np.concatenate([ds[translation].values, ds[rotation].values], axis=-1)
    field = nodal.reshape(nodal.shape[:-2] + (-1,))
    supports = support_variable(translation)
    if supports not in ds:
        return field
    values = ds[supports].values
    return np.concatenate([field, values.reshape(values.shape[:-2] + (-1,))], axis=-1)


def _orbits(field, rotor):
    """The whirl ellipses of a complex field (..., n_dofs) at the nodes, as the analyses compute them."""
    nodes = rotor.nodal(field)
    return orbits(nodes[..., 0], nodes[..., 1])


def _whirl(codes):
    """Whirl labels of the files' codes, of the codes' shape."""
    return np.vectorize(_WHIRL_LABELS.__getitem__, otypes=[object])(np.asarray(codes))


def _values(ds, name):
    """A variable as an array, one value a row (an empty dimension: an empty array)."""
    return np.atleast_1d(ds[name].values)


# -- one rebuilder per kind ------------------------------------------------------------------------------------------


def _modal(ds, rotor):
    lam = ds["eigenvalue"].values
    shapes = _coordinates(ds, "shape_displacement", "shape_rotation")
    wn = np.abs(lam)  # as the analysis computes it (the file's natural_frequency is wn / 2π)
    modes = Modes(speed=float(ds.attrs["speed_rad_s"]), eigenvalues=lam, shapes=shapes,
                  frequency_hz=ds["frequency"].values, natural_frequency=wn, damping_ratio=ds["damping_ratio"].values,
                  log_decrement=ds["log_decrement"].values, orbit=_orbits(shapes, rotor.model),
                  whirl=tuple(_whirl(ds["whirl"].values)), assembly=rotor.assembly,
                  signed_shape=ds["signed_shape"].values if "signed_shape" in ds else None,
                  out_of_plane=ds["out_of_plane"].values if "out_of_plane" in ds else None, pairs=_pairs(ds))
    return ModalResult(rotor, modes)


def _pairs(ds):
    """The degenerate pairs of a modes file (:class:`~rotorgen.runtime.linear.pairs.Pair`, modes from 0)."""
    member, partner = ds["pair_member"].values, ds["pair_partner"].values
    slope, split = ds["pair_slope"].values, ds["pair_split"].values
    return tuple(Pair((k, int(partner[k]) - 1), (float(slope[k]), float(slope[partner[k] - 1])), bool(split[k]))
                 for k in np.flatnonzero(member == 1))


def _campbell(ds, rotor):
    """The Campbell diagram of a file (which numbers its branches from 1, as everything shown to a user)."""
    critical = [CriticalSpeed(int(b) - 1, float(o), float(s), float(f), str(w), bool(r)) for b, o, s, f, w, r in zip(
        _values(ds, "critical_branch"), _values(ds, "critical_order"), _values(ds, "critical_speed_rad_s"),
        _values(ds, "critical_frequency"), _whirl(_values(ds, "critical_whirl")), _values(ds, "critical_refined"))]
    thresholds = [Threshold(int(b) - 1, float(s), float(f), bool(u), bool(r)) for b, s, f, u, r in zip(
        _values(ds, "threshold_branch"), _values(ds, "threshold_speed_rad_s"), _values(ds, "threshold_frequency"),
        _values(ds, "threshold_unstable_above"), _values(ds, "threshold_refined"))]
    diagram = Campbell(assembly=rotor.assembly, speeds=ds["speed_rad_s"].values, eigenvalues=ds["eigenvalue"].values,
                       frequency_hz=ds["frequency"].values, damping_ratio=ds["damping_ratio"].values,
                       log_decrement=ds["log_decrement"].values, whirl=_whirl(ds["whirl"].values),
                       branch_whirl=tuple(_whirl(_values(ds, "branch_whirl"))), critical_speeds=critical,
                       thresholds=thresholds, orders=tuple(np.atleast_1d(ds.attrs["orders"]).tolist()),
                       interrupted_by=ds.attrs["interrupted_by"], message=ds.attrs["message"])
    return CampbellResult(rotor, diagram)


def _unbalance(ds, rotor):
    a = ds.attrs
    Q = _coordinates(ds, "displacement", "rotation")
    zeta = np.atleast_1d(a["modal_damping"]).astype(float)
    modal_damping = {"none": None, "every mode": float(zeta[0]) if zeta.size else None}.get(
        a["modal_damping_applies_to"], tuple(zeta.tolist()))
    singular = tuple((np.atleast_1d(a["singular_speeds_rpm"]).astype(float) / RPM_PER_RAD_S).tolist())
    response = UnbalanceResponse(rotor.assembly, ds["speed_rad_s"].values, Q, _orbits(Q, rotor.model), modal_damping, singular)
    operating = np.atleast_1d(a["operating_speeds_rpm"]).astype(float)
    return UnbalanceResult(rotor, response, np.atleast_1d(a["reported_nodes"]).tolist(),
                           tuple(operating.tolist()) or None)


def _frf(ds, rotor):
    a = ds.attrs
    zeta = np.atleast_1d(a["modal_damping"]).astype(float)
    modal_damping = {"none": None, "every mode": float(zeta[0]) if zeta.size else None}.get(
        a["modal_damping_applies_to"], tuple(zeta.tolist()))
    outputs = tuple((int(n), str(d)) for n, d in zip(_values(ds, "output_node"), _values(ds, "output_direction")))
    singular = tuple((np.atleast_1d(a["singular_frequencies_hz"]).astype(float) * 2 * np.pi).tolist())
    data = FRF(rotor.assembly, ds["frequency_rad_s"].values, ds["speed_rad_s"].values,
               (int(a["input_node"]), str(a["input_direction"])), outputs, np.atleast_2d(ds["receptance"].values),
               bool(a["synchronous"]), modal_damping, singular)
    return FRFResult(rotor, data, str(a["kind"]))


def _level1(ds, rotor):
    a = ds.attrs
    stages = tuple(Stage(int(n), float(p), float(d), float(w), float(r)) for n, p, d, w, r in zip(
        *(np.atleast_1d(a[f"stage_{k}"]) for k in ("node", "power", "diameter", "width", "density_ratio"))))
    shares = tuple((int(n), float(f)) for n, f in zip(np.atleast_1d(a["Q_nodes"]), np.atleast_1d(a["Q_shares"])))
    data = Level1(rotor.assembly, float(a["speed_rpm"]) / RPM_PER_RAD_S, float(a["Q_A_N_m"]), shares, str(a["placement"]),
                  ds["cross_coupling"].values, _values(ds, "eigenvalue"), float(a["Q_0_N_m"]),
                  float(a["log_decrement_A"]), stages)
    return Level1Result(rotor, data)


def _static(ds, rotor):
    forces = tuple(rotor.model.forces)
    if len(forces) != ds.sizes["force"]:
        raise ValueError(f"{ds.sizes['force']} forces in the file, {len(forces)} in its model")
    eq = StaticEquilibrium(rotor.model, float(ds.attrs["speed_rad_s"]), _coordinates(ds, "displacement", "rotation"),
                           forces, ds["force_on_shaft"].values)
    return StaticResult(rotor, eq)


def _transient(ds, rotor):
    a = ds.attrs
    run = Transient(system=rotor.runtime_system, scheme=Scheme(a["scheme"], float(a["alpha"])), h=float(a["step_s"]),
                    p=np.array([a["speed_rad_s"], a["acceleration_rad_s2"]], float), t=ds["time"].values,
                    q=_coordinates(ds, "displacement", "rotation"), qd=_coordinates(ds, "velocity", "angular_velocity"),
                    qdd=None, status=a["status"], message=a["message"], worst_residual=float(a["worst_residual_N"]),
                    steps=int(a["steps"]), wall_time=float(a["wall_time_s"]), iterations=None,
                    retries=int(a["retries"]),
                    tolerance=(float(a["newton_tolerance_N"]), float(a["newton_tolerance_N_per_m"])),
                    contacts=_contacts(ds))
    return TransientResult(rotor, run, float(a["t_end_s"]))


def _contacts(ds):
    """The contact events of a transient's file (:func:`~rotorgen.runtime.present.files_transient.contact_variables`)."""
    if "contact_time" not in ds:
        return ()
    columns = [ds[f"contact_{k}"].values for k in ("time", "node", "force", "start", "eccentricity", "normal_force")]
    return tuple(ContactEvent(float(t), int(n), str(f), "start" if s else "end", float(r), float(F))
                 for t, n, f, s, r, F in zip(*columns))


def _equilibria(ds, rotor):
    stability = tuple(_STABILITY_LABELS[int(c)] for c in _values(ds, "stability"))
    hopf_q = _coordinates(ds, "hopf_displacement", "hopf_rotation")
    hopf = tuple(HopfPoint(float(s), 2 * np.pi * float(f), float(f), str(w), bool(u),
                           tuple(_NODE_WHIRL_LABELS[int(c)] for c in nw), q, float(re))
                 for s, f, w, u, nw, q, re in zip(
                     _values(ds, "hopf_speed_rad_s"), _values(ds, "hopf_frequency"), _whirl(_values(ds, "hopf_whirl")),
                     _values(ds, "hopf_unstable_above"), ds["hopf_node_whirl"].values, hopf_q,
                     _values(ds, "hopf_real_part")))
    a = ds.attrs
    eq = Equilibria(speeds=ds["speed_rad_s"].values, q=_coordinates(ds, "displacement", "rotation"),
                    residual=ds["residual"].values, converged=np.array([s != "failed" for s in stability]),
                    messages=tuple(str(m) for m in _values(ds, "newton_message")),
                    eigenvalues=ds["eigenvalue"].values, spectral_abscissa=ds["spectral_abscissa"].values,
                    stability=stability, hopf=hopf, bearings=a["bearings"], quadrature=int(a["quadrature"]),
                    note=a["note"], rotor=rotor.model)
    return EquilibriaResult(rotor, eq)


def _periodic_orbit(ds, rotor):
    return PeriodicResult(rotor, _orbit(ds), _forced(ds, rotor))


def _forced(ds, rotor):
    """The shooting problem of the file's settings; ValueError where its integrator is not the file's."""
    a = ds.attrs
    rf = rp.forced_system(rotor.runtime_system, parameter=a["model_parameter"] or None, n_steps=int(a["n_steps"]),
                          n_segments=int(a["segments"]))
    if rf.shooting.description != a["integrator"]:
        raise ValueError(f"its integrator {a['integrator']!r} is not the one rotorgen builds for its settings "
                         f"({rf.shooting.description!r})")
    return rf


def _orbit(ds):
    a = ds.attrs
    return PeriodicOrbit(z0=_state(ds, "start_"), period=float(a["period_s"]),
                         p=np.atleast_1d(a["parameters"]).astype(float),
                         parameter_names=tuple(a["parameter_names"].split()), multipliers=ds["multiplier"].values,
                         monodromy=ds["monodromy"].values, stable=bool(a["stable"]),
                         diagnostic=float(a["diagnostic"]), diagnostic_kind=a["diagnostic_kind"],
                         residual=float(a["residual"]), t=ds["time"].values, z=_state(ds), method=a["method"],
                         integrator=a["integrator"], nonsmooth=a["nonsmooth"])


def _state(ds, prefix=""):
    """A state z = (q, q̇) joined from its four variables (present.results.state_variables), shape (..., 8 n_nodes)."""
    return np.concatenate([_coordinates(ds, prefix + "displacement", prefix + "rotation"),
                           _coordinates(ds, prefix + "velocity", prefix + "angular_velocity")], axis=-1)


def _start_orbit(ds):
    """The dataset of a branch file's start orbit, its names and attributes as :func:`orbit_dataset` wrote them
    (api.branches.with_start's inverse)."""
    names = [name for name in ds.data_vars if name.startswith(START_ORBIT)]
    orbit = ds[names]
    orbit = orbit.rename({name: name.removeprefix(START_ORBIT) for name in orbit.variables
                          if name.startswith(START_ORBIT)})
    orbit.attrs = {key.removeprefix(START_ORBIT): value for key, value in ds.attrs.items()
                   if key.startswith(START_ORBIT)}
    return orbit


def _branch(ds, u):
    """The continuation's Branch of unknowns ``u`` as far as its file keeps it: the tangents, the steps and the
    special points' unknowns, spectra and vectors are None."""
    a = ds.attrs
    special = [SpecialPoint(kind=_SPECIAL_KINDS[int(k)], u=None, lam=float(lam), after=int(after), test_value=float(t))
               for k, lam, after, t in zip(_values(ds, "special_kind"), _values(ds, "special_speed_rad_s"),
                                            _values(ds, "special_after"), _values(ds, "special_test_value"))]
    points, periodic = ds.sizes["point"], a["branch_kind"] == "periodic"  # else no stability: no multipliers
    spectrum = ds["multiplier"].values if periodic else np.empty((points, 0), complex)
    stable = ds["stable"].values.astype(bool) if periodic else np.zeros(points, bool)
    return Branch(u=u, lam=ds["speed_rad_s"].values, tangent=None, step=None, spectrum=spectrum,
                  stable=stable, special=special, status=a["status"], message=a["message"],
                  rejected=int(a["rejected_steps"]), kind=a["branch_kind"], parameter=a["parameter"],
                  nonsmooth=a["nonsmooth"], interrupted_by=a["interrupted_by"])


def _measure(ds):
    """The amplitude along a branch (a BranchMeasure) of the file's ``amplitude`` and ``special_amplitude``."""
    amplitude = ds["amplitude"]
    return BranchMeasure(amplitude.values, _values(ds, "special_amplitude"), amplitude.attrs["long_name"],
                         int(amplitude.attrs["measure_node"]), amplitude.attrs["measure_dof"],
                         amplitude.attrs["measure_kind"])


def _shooting_branch(ds, rotor):
    rf = _forced(ds, rotor)
    branch = _branch(ds, _state(ds, "segment_").reshape(ds.sizes["point"], -1))
    start = PeriodicResult(rotor, _orbit(_start_orbit(ds)), rf)
    speed_range_rpm = (float(ds.attrs["start_rpm"]), float(ds.attrs["end_rpm"]))
    return ShootingBranchResult(rotor, branch, _measure(ds), speed_range_rpm, rf, start)


def _hb_branch(ds, rotor):
    start = _start_orbit(ds)
    rf = _forced(start, rotor)
    a = ds.attrs
    rhb = rh.harmonic_balance(rotor.runtime_system, int(a["H"]), int(a["n_time"]),
                              condensed=a["method"] != "harmonic balance")
    checks = [rh.FoldCheck(float(hb), None if np.isnan(shooting) else float(shooting), bool(ok), float(tol), str(m))
              for hb, shooting, ok, tol, m in zip(
                  _values(ds, "fold_speed_rad_s"), _values(ds, "fold_shooting_speed_rad_s"),
                  _values(ds, "fold_confirmed"), _values(ds, "fold_tolerance"), _values(ds, "fold_message"))]
    branch = replace(_branch(ds, ds["unknowns"].values), checks=checks)
    return HBBranchResult(rotor, branch, _measure(ds), (float(a["start_rpm"]), float(a["end_rpm"])), rhb,
                          PeriodicResult(rotor, _orbit(start), rf))


def _whirl_cycles(ds, rotor):
    a = ds.attrs
    system = System(replace(rotor.model, unbalances=()))  # as api.nonlinear.whirl builds it
    rc = whirl_module.autonomous_hb(system, int(a["harmonics"]), a["bearings"])
    if " ".join(str(i) for i in rc.S) != str(a["nl_dofs"]):
        raise ValueError(f"its nonlinear coordinates {a['nl_dofs']} are not those of its model ({rc.S})")
    Y = real_harmonics(ds["displacement"].values)  # (point, 2H + 1, nl_coordinate), harmonic-major as the unknowns
    branch = replace(_branch(ds, np.column_stack([Y.reshape(len(Y), -1), ds["whirl_omega"].values])),
                     checks=_special_checks(ds))
    hopf = HopfPoint(float(a["hopf_speed_rad_s"]), float(a["hopf_frequency_rad_s"]), float(a["hopf_frequency_hz"]),
                     a["hopf_whirl"], bool(a["hopf_unstable_above"]), tuple(a["hopf_node_whirl"].split()),
                     np.atleast_1d(a["hopf_q"]).astype(float), float(a["hopf_real_part"]))
    return WhirlResult(rotor, branch, rc, _measure(ds), (float(a["start_rpm"]), float(a["end_rpm"])), hopf,
                       _start_cycle(a, rc.cycles.hb), a["bearings"])


def _special_checks(ds):
    """Shooting's verdicts on a whirl branch's special points (SpecialCheck) from its file (none in a file from
    before them)."""
    if "check_kind" not in ds:
        return []
    kinds = {code: kind for kind, code in CHECK_KINDS.items()}
    status = {code: s for s, code in CHECK_STATUS.items()}
    out = []
    for k in range(ds.sizes["check"]):
        sh, mu = float(ds["check_shooting_speed_rad_s"].values[k]), complex(ds["check_shooting_multiplier"].values[k])
        out.append(SpecialCheck(kinds[int(ds["check_kind"].values[k])], int(ds["check_after"].values[k]),
                                float(ds["check_hb_speed_rad_s"].values[k]), complex(ds["check_hb_multiplier"].values[k]),
                                None if np.isnan(sh) else sh, None if np.isnan(mu.real) else mu,
                                status[int(ds["check_status"].values[k])] == "confirmed",
                                status[int(ds["check_status"].values[k])], float(ds["check_tolerance"].values[k]),
                                str(ds["check_message"].values[k]), float(ds["check_seconds"].values[k])))
    return out


def _start_cycle(a, hb):
    """The whirl branch's start cycle (a CondensedCycle) of the file's attributes ``a``, on the harmonic balance
    ``hb``."""
    C = np.atleast_1d(a["start_cycle_coefficients"]).astype(float).reshape(2 * hb.H + 1, -1)
    solution = HBSolution(float(a["start_cycle_omega"]), hb.H, hb.n_time, C, harmonic_amplitudes(C),
                          float(a["start_cycle_residual_norm"]), int(a["start_cycle_iterations"]), hb.nonsmooth)
    multipliers = np.atleast_1d(a["start_cycle_multiplier_real"]) + 1j * np.atleast_1d(a["start_cycle_multiplier_imag"])
    trivial = complex(a["start_cycle_trivial_real"], a["start_cycle_trivial_imag"])
    return CondensedCycle(solution, float(a["start_cycle_speed_rad_s"]), multipliers, trivial,
                          float(a["start_cycle_trivial_error"]), float(a["start_cycle_liouville_error"]),
                          bool(a["start_cycle_stable"]), int(a["start_cycle_steps"]))


def _bifurcation(ds, rotor):
    a = ds.attrs
    samples = tuple(row[:n].copy() for row, n in zip(ds["samples"].values, ds["n_samples"].values))
    unit = {"rad s-1": "rad/s", "1": ""}.get(ds["value"].attrs["units"], ds["value"].attrs["units"])
    diagram = BifurcationDiagram(
        parameter=a["parameter"], unit=unit, values=ds["value"].values, direction=ds["sweep_direction"].values,
        speeds=ds["speed_rad_s"].values, samples=samples, sampling=a["sampling"], periods=ds["period"].values,
        status=tuple(STATUSES[k] for k in ds["status"].values), messages=tuple(json.loads(a["messages"])),
        node=int(a["node"]), dof=a["dof"], q_end=_coordinates(ds, "end_displacement", "end_rotation"),
        qd_end=_coordinates(ds, "end_velocity", "end_angular_velocity"), t_end=float(a["t_end"]), h=float(a["h"]),
        skip=float(a["skip"]), scheme=a["scheme"], continuation=bool(a["continuation"]),
        wall_time=ds["wall_time"].values, rotor=rotor.model, interrupted_by=a.get("interrupted_by", ""))
    return BifurcationResult(rotor, diagram)


#: The rebuilder of each analysis a results file names (its attribute ``analysis``).
REBUILDERS = {"bifurcation": _bifurcation, "modal": _modal, "campbell": _campbell, "unbalance": _unbalance, "static": _static,
              "transient": _transient, "equilibria": _equilibria, "periodic_orbit": _periodic_orbit,
              "speed_continuation": _shooting_branch, "speed_continuation_hb": _hb_branch,
              "whirl_cycles": _whirl_cycles, "frf": _frf, "stability_level1": _level1}
