"""Results of the nonlinear analyses as netCDF files: equilibria and their Hopf points, a periodic orbit, and the
branches continued in speed (periodic orbits by shooting or harmonic balance, seal-whirl limit cycles).

Every branch is written by one writer (:func:`_branch_dataset`): the speed of each point, its stability, the special
points and the amplitude along it are the same variables in every branch file; each kind adds its unknowns (the
periodic orbits' as complex Fourier coefficients X_k, x(t) = Re Σ X_k exp(i k ω t), of ``harmonic`` k = 0 … H).
"""

import numpy as np

from rotorgen.runtime.present.results import (STABLE_ATTRS, WHIRL_ATTRS, dataset, dof_variables, index_coordinate,
                                              node_coordinates, rotor_dims, speed_variables, state_variables,
                                              whirl_codes, write_dataset)

#: Codes of the special points' kinds in the branch files.
SPECIAL_CODES = {"fold": 1, "BP": 2, "PD": 3, "NS": 4, "Hopf": 5}
_SPECIAL_ATTRS = {"flag_values": np.array(list(SPECIAL_CODES.values()), np.int32),
                  "flag_meanings": " ".join(SPECIAL_CODES)}
_EQUILIBRIUM_CODES = {"stable": 1, "marginal": 0, "unstable": -1, "failed": -2}
#: Codes of the sense of a node's orbit in a Hopf point's critical mode ("still": the node does not move).
_NODE_WHIRL_CODES = {"forward": 1, "still": 0, "backward": -1}
_NODE_WHIRL_ATTRS = {"flag_values": np.array([-1, 0, 1], np.int32), "flag_meanings": "backward still forward"}
#: The Fourier coefficients' convention of the periodic orbits' files.
_FOURIER = "Fourier coefficients of the {}: x(t) = Re(sum over k of X_k exp(i k omega t)), omega the fundamental"


def equilibria_dataset(result):
    """The equilibria against ``speed_rpm``, their eigenvalues, stability and Newton's messages, and the Hopf points
    (speed, frequency, whirl, the equilibrium there) as a dataset.

    Parameters
    ----------
    result : :class:`~rotorgen.runtime.nonlinear.equilibria.Equilibria`

    Returns
    -------
    xarray.Dataset
    """
    ns, n = result.q.shape
    h, rotor = result.hopf, result.rotor
    variables = {
        **dof_variables(rotor, result.q, ("speed_rpm",), "equilibrium {}"),
        "residual": (("speed_rpm",), result.residual, {"units": "N", "long_name": "largest force residual of the "
                                                                                  "equilibrium"}),
        "eigenvalue": (("speed_rpm", "mode"), result.eigenvalues,
                       {"units": "s-1", "long_name": "eigenvalue lambda of the linearisation, time dependence "
                                                     "exp(lambda t)"}),
        "spectral_abscissa": (("speed_rpm",), result.spectral_abscissa,
                              {"units": "s-1", "long_name": "largest real part of the eigenvalues"}),
        "stability": (("speed_rpm",), np.array([_EQUILIBRIUM_CODES[s] for s in result.stability], np.int32),
                      {"long_name": "stability of the equilibrium", "flag_values": np.array([-2, -1, 0, 1], np.int32),
                       "flag_meanings": "failed unstable marginal stable"}),
        **speed_variables("hopf_speed", ("hopf",), [x.speed for x in h], "speed of the Hopf point"),
        "hopf_frequency": (("hopf",), np.array([x.frequency_hz for x in h], float),
                           {"units": "Hz", "long_name": "frequency of the critical mode at the Hopf point"}),
        "hopf_whirl": (("hopf",), whirl_codes([x.whirl for x in h]), {"long_name": "whirl of the critical mode",
                                                                      **WHIRL_ATTRS}),
        "hopf_unstable_above": (("hopf",), np.array([x.unstable_above for x in h], np.int32),
                                {"long_name": "the critical pair is unstable above the Hopf point",
                                 "flag_values": np.array([0, 1], np.int32), "flag_meanings": "below above"}),
        "hopf_real_part": (("hopf",), np.array([x.real_part for x in h], float),
                           {"units": "s-1", "long_name": "real part of the critical eigenvalue at the located speed "
                                                         "(the root's residual)"}),
        "hopf_node_whirl": (("hopf", "node"), np.array([[_NODE_WHIRL_CODES[w] for w in x.node_whirl] for x in h],
                                                       np.int32).reshape(len(h), rotor.n_nodes),
                            {"long_name": "sense of the node's orbit in the critical mode", **_NODE_WHIRL_ATTRS}),
        **dof_variables(rotor, np.reshape([x.q for x in h], (len(h), n)), ("hopf",), "equilibrium {} at the Hopf point",
                        ("hopf_displacement", "hopf_rotation")),
        "newton_message": (("speed_rpm",), np.array(result.messages, str),
                           {"long_name": "why Newton found no equilibrium at the speed (empty: it did)"}),
    }
    rotor = result.rotor
    coords = {**node_coordinates(rotor), **speed_variables("speed", ("speed_rpm",), result.speeds, "rotor speed"),
              **index_coordinate("mode", 2 * n, "eigenvalue number", start=1),
              **index_coordinate("hopf", len(h), "Hopf point number")}
    return dataset("equilibria", rotor, rotor_dims(rotor, speed_rpm=ns, mode=2 * n, hopf=len(h)), variables,
                   {"bearings": result.bearings, "quadrature": result.quadrature, "note": result.note}, coords)


def _period_attrs(common):
    """The common period of the forced rotor (a :class:`~rotorgen.runtime.nonlinear.rotor_periodic.CommonPeriod`)
    as file attributes."""
    return {"revolutions": str(common.revolutions), "common_period": common.note}


def _shooting_attrs(rf):
    """The settings of a shooting problem (a RotorForced) its files keep, from which it is built again: collocation
    steps per period, segments, the model parameter in p ("" for none)."""
    return {"n_steps": int(rf.n_steps), "segments": int(rf.shooting.n_segments), "model_parameter": rf.parameter or ""}


def _state_coordinates(rotor):
    """The coordinates of a flat state z = (q, q̇) (``state`` from 0, as the monodromy's rows and columns): each
    entry's name and unit."""
    names = [rotor.coordinate_label(i) for i in range(rotor.n_dofs)]
    units = [rotor.coordinate_unit(i) for i in range(rotor.n_dofs)]
    return {**index_coordinate("state", 2 * len(names), "index into the state (q, dq/dt)"),
            "state_name": (("state",), np.array(names + [f"d{x}/dt" for x in names]), {"long_name": "entry of the state"}),
            "state_units": (("state",), np.array(units + [f"{u} s-1" for u in units]), {"long_name": "unit of the entry"})}


def _mode_coordinate(n):
    return index_coordinate("mode", n, "Floquet mode number, by decreasing modulus of the multiplier", start=1)


def _multipliers(dims, values, what="Floquet multiplier"):
    return {"multiplier": (dims, values, {"units": "1", "long_name": f"{what}, by decreasing modulus"})}


def orbit_dataset(rf, orbit, speed):
    """A periodic orbit of the forced rotor as a dataset: the state over one period, at its start, the
    multipliers and the monodromy; the period, speed, diagnostic and nonsmooth note as attributes, and the shooting
    problem's settings (``n_steps`` collocation steps per period, ``segments``, ``model_parameter``: "" or the model
    parameter in p) with the orbit's ``parameters`` p (ω = Ω / L in rad/s first) named by ``parameter_names``.

    Parameters
    ----------
    rf : :class:`~rotorgen.runtime.nonlinear.rotor_periodic.RotorForced`, the problem the orbit solves
    orbit : :class:`~rotorgen.runtime.numerics.shooting.PeriodicOrbit`
    speed : the rotor's speed Ω of the orbit (rad/s; ``rf.speed_of(orbit)``)

    Returns
    -------
    xarray.Dataset
    """
    rotor = rf.rotor
    n2 = orbit.z.shape[1]
    variables = {
        **state_variables(rotor, orbit.z, ("time",), "{} over one period"),
        **state_variables(rotor, orbit.z0, (), "{} at the start of the period", prefix="start_"),
        **_multipliers(("mode",), orbit.multipliers),
        "monodromy": (("state", "initial_state"), orbit.monodromy,
                      {"long_name": "monodromy matrix dz(T)/dz(0): entry (i, j) in state_units[i] per state_units[j]"}),
    }
    coords = {**node_coordinates(rotor), **_state_coordinates(rotor),
              **index_coordinate("initial_state", n2, "index into the state at the start, as state"),
              **_mode_coordinate(n2),
              "time": (("time",), orbit.t, {"units": "s", "standard_name": "time",
                                            "long_name": "time from the start of the period"})}
    attrs = {"method": orbit.method, "integrator": orbit.integrator, "nonsmooth": orbit.nonsmooth,
             **_shooting_attrs(rf), "parameters": np.asarray(orbit.p, float), "parameter_names": " ".join(orbit.parameter_names),
             "period_s": float(orbit.period), "speed_rad_s": float(speed), **_period_attrs(rf.common),
             "stable": int(orbit.stable), "max_multiplier_modulus": float(abs(orbit.multipliers[0])),
             "diagnostic": float(orbit.diagnostic), "diagnostic_kind": orbit.diagnostic_kind, "residual": float(orbit.residual)}
    dims = rotor_dims(rotor, time=len(orbit.t), state=n2, initial_state=n2, mode=n2)
    return dataset("periodic_orbit", rotor, dims, variables, attrs, coords)


def shooting_branch_dataset(rf, branch, amplitude=None):
    """A branch of periodic orbits continued in speed by shooting as a dataset (:func:`_branch_dataset`),
    with the shooting unknowns (the state at the start of each segment) and the Floquet multipliers of each point.

    Parameters
    ----------
    rf : :class:`~rotorgen.runtime.nonlinear.rotor_periodic.RotorForced`, the problem continued
    branch : :class:`~rotorgen.runtime.numerics.continuation.Branch` in speed (``lam`` Ω in rad/s)
    amplitude : :class:`~rotorgen.runtime.nonlinear.measure.BranchMeasure` along it, or None

    Returns
    -------
    xarray.Dataset
    """
    rotor, segments = rf.rotor, rf.shooting.n_segments
    points, n2 = len(branch.lam), branch.spectrum.shape[1]
    variables = {
        **state_variables(rotor, np.reshape(branch.u, (points, segments, -1)), ("point", "segment"),
                          "{} at the start of the segment (shooting unknowns)", prefix="segment_"),
        **_multipliers(("point", "mode"), branch.spectrum),
    }
    coords = {**node_coordinates(rotor), **index_coordinate("segment", segments, "shooting segment"),
              **_mode_coordinate(n2)}
    attrs = {"integrator": rf.shooting.description, **_shooting_attrs(rf),
             **_period_attrs(rf.common)}
    return _branch_dataset("speed_continuation", rotor, branch, amplitude,
                           stability=(branch.stable, np.abs(branch.spectrum[:, 0]), "Floquet multipliers of shooting"),
                           variables=variables, coords=coords,
                           dims=rotor_dims(rotor, segment=segments, mode=n2), attrs=attrs)


def complex_harmonics(C):
    """Real Fourier coefficients as complex ones: rows (a0, a1, b1, …, aH, bH) → X_0 = a0, X_k = a_k − i b_k, so
    that a0 + Σ (a_k cos kθ + b_k sin kθ) = Re Σ X_k exp(i k θ).

    Parameters
    ----------
    C : array_like, shape (..., 2 H + 1, n)

    Returns
    -------
    ndarray of complex, shape (..., H + 1, n)
    """
    C = np.asarray(C, float)
    X = np.empty(C.shape[:-2] + ((C.shape[-2] + 1) // 2, C.shape[-1]), complex)
    X[..., 0, :] = C[..., 0, :]
    X[..., 1:, :] = C[..., 1::2, :] - 1j * C[..., 2::2, :]
    return X


def real_harmonics(X):
    """:func:`complex_harmonics` inverted: complex Fourier coefficients X_k = a_k − i b_k as the real rows
    (a0, a1, b1, …, aH, bH), exactly (the real and imaginary parts are the numbers stored).

    Parameters
    ----------
    X : array_like of complex, shape (..., H + 1, n)

    Returns
    -------
    ndarray of float, shape (..., 2 H + 1, n)
    """
    X = np.asarray(X, complex)
    C = np.empty(X.shape[:-2] + (2 * X.shape[-2] - 1, X.shape[-1]))
    C[..., 0, :], C[..., 1::2, :], C[..., 2::2, :] = X[..., 0, :].real, X[..., 1:, :].real, -X[..., 1:, :].imag
    return C


def hb_branch_dataset(rhb, branch, amplitude=None):
    """A harmonic-balance branch of periodic orbits continued in speed as a dataset (:func:`_branch_dataset`),
    with the complex Fourier coefficients of each point, its unknowns and multipliers, and the shooting verdict on
    each fold.

    Parameters
    ----------
    rhb : :class:`~rotorgen.runtime.nonlinear.rotor_hb.RotorHB`, the harmonic balance continued
    branch : :class:`~rotorgen.runtime.numerics.continuation.Branch` of its continue_branch (parameter the speed)
    amplitude : :class:`~rotorgen.runtime.nonlinear.measure.BranchMeasure` along it, or None

    Returns
    -------
    xarray.Dataset
    """
    rotor, omega = rhb.rotor, rhb.omega(branch.lam)
    X = complex_harmonics(rhb.hb.coefficients_along(branch.u, omega))
    checks = branch.checks
    variables = {
        **dof_variables(rotor, X, ("point", "harmonic"), _FOURIER),
        "fundamental_frequency": (("point",), np.asarray(omega, float) / (2 * np.pi),
                                  {"units": "Hz", "long_name": "fundamental frequency omega / (2 pi) of the orbit"}),
        **speed_variables("fold_speed", ("fold",), [c.hb_speed for c in checks], "fold found by harmonic balance"),
        **speed_variables("fold_shooting_speed", ("fold",), [np.nan if c.shooting_speed is None else c.shooting_speed
                                                             for c in checks], "fold found by shooting (NaN: none)"),
        "fold_confirmed": (("fold",), np.array([int(c.confirmed) for c in checks], np.int32),
                           {"long_name": "shooting confirms the fold", "flag_values": np.array([0, 1], np.int32),
                            "flag_meanings": "unconfirmed confirmed"}),
        "fold_tolerance": (("fold",), np.array([c.tolerance for c in checks], float),
                           {"units": "1", "long_name": "relative distance of the two folds that confirms"}),
        "fold_message": (("fold",), np.array([c.message for c in checks], str), {"long_name": "the verdict in words"}),
        "unknowns": (("point", "unknown"), branch.u,
                     {"long_name": "the harmonic balance's unknowns: real Fourier coefficients, harmonic-major, of "
                                   "every coordinate (condensed: of the nonlinear ones): entry j (unknown_name[j]) "
                                   "in unknown_units[j]"}),
    }
    stability, periodic = None, branch.kind == "periodic"  # else continued without stability: no multipliers
    if periodic:
        variables.update(_multipliers(("point", "mode"), branch.spectrum))
        how = "monodromy along the orbit (Lawson RK4)" if rhb.condensed else "Hill's method"
        stability = (branch.stable, np.abs(branch.spectrum[:, 0]), how)
    method = "harmonic balance condensed onto the nonlinear coordinates" if rhb.condensed else "harmonic balance"
    attrs = {"method": method, "H": rhb.H, "n_time": rhb.hb.n_time, **_period_attrs(rhb.common)}
    coords = {**node_coordinates(rotor), **index_coordinate("harmonic", X.shape[1], "harmonic order k"),
              **index_coordinate("fold", len(checks), "fold number"),
              **_unknown_coordinates(rhb, branch.u.shape[1]),
              **(_mode_coordinate(branch.spectrum.shape[1]) if periodic else {})}
    dims = rotor_dims(rotor, harmonic=X.shape[1], fold=len(checks), unknown=branch.u.shape[1],
                      **({"mode": branch.spectrum.shape[1]} if periodic else {}))
    return _branch_dataset("speed_continuation_hb", rotor, branch, amplitude, stability=stability,
                           variables=variables, coords=coords, dims=dims, attrs=attrs)


def _unknown_coordinates(rhb, size):
    """The coordinates of a harmonic balance's unknowns (a0, a1, b1, …, aH, bH of each of its coordinates, harmonic-
    major): each entry's index, name and unit."""
    dofs = list(rhb.hb.nl_dofs) if rhb.condensed else list(range(rhb.rotor.n_dofs))
    terms = ["a0"] + [f"{ab}{k}" for k in range(1, rhb.H + 1) for ab in "ab"]
    names = [f"{term} of {rhb.rotor.coordinate_label(i)}" for term in terms for i in dofs]
    if len(names) != size:
        raise ValueError(f"harmonic balance: {size} unknowns a point, {len(terms)} terms of {len(dofs)} coordinates say "
                         f"{len(names)}")
    units = [rhb.rotor.coordinate_unit(i) for _ in terms for i in dofs]
    return {**index_coordinate("unknown", size, "index into the unknowns"),
            "unknown_name": (("unknown",), np.array(names), {"long_name": "the unknown"}),
            "unknown_units": (("unknown",), np.array(units), {"long_name": "unit of the unknown"})}


def cycles_dataset(rc, branch, amplitude, attrs=None):
    """A branch of seal-whirl limit cycles continued in speed as a dataset (:func:`_branch_dataset`), with
    the whirl frequency, the complex Fourier coefficients of the nonlinear coordinates and the nontrivial
    multipliers of each point.

    Parameters
    ----------
    rc : :class:`~rotorgen.runtime.nonlinear.whirl.RotorCycles`, the limit cycles continued
    branch : :class:`~rotorgen.runtime.numerics.continuation.Branch` in speed, rows u = (Y, ω): Y the Fourier
        coefficients, harmonic-major (a0, a1, b1, …, aH, bH of every nonlinear coordinate), ω (rad/s)
    amplitude : :class:`~rotorgen.runtime.nonlinear.measure.BranchMeasure` along it
    attrs : more attributes of the file (e.g. the Hopf point's speed)

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    ValueError
        where a nonlinear coordinate is a rotation (the forces act on translations: a caller's bug).
    """
    S, rotor = np.asarray(rc.S, int), rc.system.rotor
    if any(rotor.coordinate_unit(i) == "rad" for i in S):
        raise ValueError(f"whirl cycles: nonlinear coordinates {S.tolist()} include rotations; allowed are v and w")
    H, points = rc.cycles.hb.H, len(branch.lam)
    X = complex_harmonics(np.reshape(branch.u[:, :-1], (points, 2 * H + 1, len(S))))
    variables = {
        "whirl_frequency": (("point",), branch.u[:, -1] / (2 * np.pi), {"units": "Hz", "long_name": "whirl frequency "
                                                                        "(the limit cycle's fundamental)"}),
        "whirl_omega": (("point",), branch.u[:, -1], {"units": "rad s-1", "long_name": "angular whirl frequency "
                                                      "omega, the continuation's unknown"}),
        "displacement": (("point", "harmonic", "nl_coordinate"), X,
                         {"units": "m", "long_name": _FOURIER.format("nonlinear coordinates")}),
        **_multipliers(("point", "mode"), branch.spectrum, "nontrivial Floquet multiplier"),
    }
    coords = {**index_coordinate("harmonic", H + 1, "harmonic order k"),
              **index_coordinate("nl_coordinate", len(S), "nonlinear coordinate"),
              "nl_node": (("nl_coordinate",), np.array([rotor.coordinate(i)[0] for i in S], np.int32),
                          {"long_name": "node of the coordinate (of the bearing, for a support's)"}),
              "nl_direction": (("nl_coordinate",), np.array([rotor.coordinate(i)[1] for i in S]),
                               {"long_name": "translation of the coordinate"}),
              "nl_name": (("nl_coordinate",), np.array([rotor.coordinate_label(i) for i in S]),
                          {"long_name": "the coordinate"}),
              **_mode_coordinate(branch.spectrum.shape[1])}
    stability = (branch.stable, np.abs(branch.spectrum[:, 0]), "nontrivial Floquet multipliers of the monodromy")
    variables.update(_check_variables(branch.checks))
    coords.update(index_coordinate("check", len(branch.checks), "special point examined by shooting"))
    dims = {"harmonic": H + 1, "nl_coordinate": len(S), "mode": branch.spectrum.shape[1], "check": len(branch.checks)}
    return _branch_dataset("whirl_cycles", rc.system.rotor, branch, amplitude, stability=stability,
                           variables=variables, coords=coords, dims=dims,
                           attrs={"harmonics": H, "nl_dofs": " ".join(str(i) for i in S), **(attrs or {})})


#: The verdicts of shooting on a whirl branch's special points (runtime/nonlinear/whirl_checks.py), by code.
CHECK_KINDS = {"fold": 1, "BP": 2, "PD": 3, "NS": 4, "stability": 6}
CHECK_STATUS = {"confirmed": 0, "disagrees": 1, "failed": 2, "skipped": 3}


def _check_variables(checks):
    """Shooting's verdicts (SpecialCheck) along ``check``: kind, status, the two speeds and critical multipliers
    (NaN where shooting gave none), the tolerance, the message and the shooting's wall time."""
    nan = complex(np.nan, np.nan)
    return {
        "check_kind": (("check",), np.array([CHECK_KINDS[c.kind] for c in checks], np.int32),
                       {"long_name": "kind of the special point examined (stability: a change of stability between "
                                     "two points)", "flag_values": np.array(list(CHECK_KINDS.values()), np.int32),
                        "flag_meanings": " ".join(CHECK_KINDS)}),
        "check_status": (("check",), np.array([CHECK_STATUS[c.status] for c in checks], np.int32),
                         {"long_name": "shooting's verdict", "flag_values": np.array(list(CHECK_STATUS.values()), np.int32),
                          "flag_meanings": " ".join(CHECK_STATUS)}),
        "check_after": (("check",), np.array([c.after for c in checks], np.int32),
                        {"long_name": "the point before the special point"}),
        **speed_variables("check_hb_speed", ("check",), [c.hb_speed for c in checks],
                          "speed of the special point by harmonic balance"),
        **speed_variables("check_shooting_speed", ("check",), [np.nan if c.shooting_speed is None else c.shooting_speed
                                                               for c in checks],
                          "speed of the special point by shooting (NaN: none)"),
        "check_hb_multiplier": (("check",), np.array([c.hb_multiplier for c in checks], complex),
                                {"units": "1", "long_name": "critical Floquet multiplier by harmonic balance"}),
        "check_shooting_multiplier": (("check",), np.array([nan if c.shooting_multiplier is None else
                                                            c.shooting_multiplier for c in checks], complex),
                                      {"units": "1", "long_name": "critical Floquet multiplier by shooting (NaN: none)"}),
        "check_tolerance": (("check",), np.array([c.tolerance for c in checks], float),
                            {"units": "1", "long_name": "relative distance of the two speeds that confirms"}),
        "check_seconds": (("check",), np.array([c.seconds for c in checks], float),
                          {"units": "s", "long_name": "wall time of the shooting"}),
        "check_message": (("check",), np.array([c.message for c in checks], str), {"long_name": "the verdict in words"}),
    }


def _branch_dataset(analysis, rotor, branch, amplitude, stability, variables, coords, dims, attrs):
    """The writer of every branch continued in speed: along ``point`` (from 0) the speed (rpm and rad/s, coordinates),
    the ``stability`` (stable flags, largest multiplier modulus, how it was computed; or None) and the ``amplitude``
    (a BranchMeasure or None); the branch's special points (kind, speed, the point before) with the amplitude there;
    the ``branch``'s status, message, interruption and nonsmooth note; and the kind's own ``variables``,
    ``coords``, ``dims`` and ``attrs``."""
    special = branch.special
    variables = {
        **variables,
        "special_kind": (("special",), np.array([SPECIAL_CODES[s.kind] for s in special], np.int32),
                         {"long_name": "kind of the special point", **_SPECIAL_ATTRS}),
        **speed_variables("special_speed", ("special",), [s.lam for s in special], "speed of the special point"),
        "special_after": (("special",), np.array([s.after for s in special], np.int32),
                          {"long_name": "the point before the special point"}),
        "special_test_value": (("special",), np.array([s.test_value for s in special], float),
                               {"units": "1", "long_name": "the test function at the located special point (about 0)"}),
    }
    if stability is not None:
        stable, max_multiplier, how = stability
        variables["stable"] = (("point",), np.asarray(stable).astype(np.int32),
                               {"long_name": "stability of the point", **STABLE_ATTRS})
        variables["max_multiplier_modulus"] = (("point",), max_multiplier,
                                               {"units": "1", "long_name": f"largest multiplier modulus: {how}"})
    if amplitude is not None:
        measured = {"measure_node": amplitude.node, "measure_dof": amplitude.dof, "measure_kind": amplitude.kind}
        variables["amplitude"] = (("point",), amplitude.values, {"units": "m", "long_name": amplitude.label, **measured})
        variables["special_amplitude"] = (("special",), amplitude.special, {"units": "m", "long_name": amplitude.label})
    coords = {**coords, **index_coordinate("point", len(branch.lam), "point of the branch"),
              **index_coordinate("special", len(special), "special point number"),
              **speed_variables("speed", ("point",), branch.lam, "rotor speed")}
    attrs = {"status": branch.status, "message": branch.message, "interrupted": int(branch.interrupted),
             "interrupted_by": branch.interrupted_by, "rejected_steps": int(branch.rejected),
             "branch_kind": branch.kind, "parameter": branch.parameter, "nonsmooth": branch.nonsmooth, **attrs}
    return dataset(analysis, rotor, {"point": len(branch.lam), **dims, "special": len(special)}, variables, attrs,
                   coords)


def save_equilibria(result, path):
    """Write the equilibria, their stability and Hopf points to a netCDF file (:func:`equilibria_dataset`).

    Parameters
    ----------
    result : :class:`~rotorgen.runtime.nonlinear.equilibria.Equilibria`
    path : str or Path
        the file.
    """
    write_dataset(equilibria_dataset(result), path)


def save_orbit(rf, orbit, speed, path):
    """Write a periodic orbit of the forced rotor to a netCDF file (:func:`orbit_dataset`).

    Parameters
    ----------
    rf, orbit, speed
        as :func:`orbit_dataset` takes them.
    path : str or Path
        the file.
    """
    write_dataset(orbit_dataset(rf, orbit, speed), path)


def save_shooting_branch(rf, branch, path, amplitude=None):
    """Write a branch continued in speed by shooting to a netCDF file (:func:`shooting_branch_dataset`).

    Parameters
    ----------
    rf, branch, amplitude
        as :func:`shooting_branch_dataset` takes them.
    path : str or Path
        the file.
    """
    write_dataset(shooting_branch_dataset(rf, branch, amplitude), path)


def save_hb_branch(rhb, branch, path, amplitude=None):
    """Write a harmonic-balance branch to a netCDF file (:func:`hb_branch_dataset`).

    Parameters
    ----------
    rhb, branch, amplitude
        as :func:`hb_branch_dataset` takes them.
    path : str or Path
        the file.
    """
    write_dataset(hb_branch_dataset(rhb, branch, amplitude), path)


def save_cycles(rc, branch, path, amplitude, attrs=None):
    """Write a branch of seal-whirl limit cycles to a netCDF file (:func:`cycles_dataset`).

    Parameters
    ----------
    rc, branch, amplitude, attrs
        as :func:`cycles_dataset` takes them.
    path : str or Path
        the file.
    """
    write_dataset(cycles_dataset(rc, branch, amplitude, attrs), path)
