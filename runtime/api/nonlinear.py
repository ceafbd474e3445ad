"""The autonomous rotor's analyses of the Python API: the stability map of the equilibrium (:func:`equilibria`) and
the seal-whirl limit cycles past its Hopf point (:func:`whirl`), each returning its result object; the forced
periodic orbits are in :mod:`~rotorgen.runtime.api.periodic`.  ``rotorgen run`` (its stability map) and
``rotorgen whirl`` are these functions, their files, plots and summaries.

Speeds are in rpm and frequencies in Hz by name; the continuation's unknowns and the files stay in SI (rad/s).
"""

import logging
from dataclasses import replace

import numpy as np

from rotorgen.runtime.api import arguments
from rotorgen.runtime.api.arguments import MAX_POINTS
from rotorgen.runtime.api.branches import BranchResult, special_records
from rotorgen.runtime.api.result import Result
from rotorgen.runtime.errors import ConvergenceError, ModelError, OptionError
from rotorgen.runtime.nonlinear import equilibria as eq_module
from rotorgen.runtime.interrupts import reason
from rotorgen.runtime.nonlinear import whirl as whirl_module
from rotorgen.runtime.nonlinear import whirl_checks
from rotorgen.runtime.nonlinear.measure import measure
from rotorgen.runtime.present import files_nonlinear
from rotorgen.runtime.system.static import linear_guess
from rotorgen.runtime.system.system import System
from rotorgen.runtime.units import RPM_PER_RAD_S

log = logging.getLogger("rotorgen")

#: How the ball bearings enter the autonomous analyses: their Hertz force averaged over a ball pass, or their
#: linear stiffness.
BEARINGS = ("averaged", "linear")
#: The whirl branch's largest step in speed where none is given: 60 rad/s (573 rpm), the command's.
WHIRL_MAX_STEP_RPM = 60 * RPM_PER_RAD_S
#: The lowest speed and the number of speeds of the whirl's search for the Hopf point (rpm; the command's).
HOPF_SEARCH_FROM_RPM, HOPF_SEARCH_SPEEDS = 500.0, 40
#: The localisation of the whirl's special points stops at this relative arclength, about 0.06 rpm at the largest
#: step (60 rad/s): the test functions are known to the multipliers' accuracy only (about 1e-5, Liouville's check on
#: the Lawson steps, whose count can change between the secant's points and make them jump), and shooting confirms
#: within 1 % of the speed.  At the continuation's default 1e-13 a localisation on the turbocharger took 26
#: monodromies and did not end; each halving of the tolerance costs about one monodromy more.
WHIRL_LOCATE_TOL = 1e-4
#: Shooting's confirmation of the whirl's special points (runtime/nonlinear/whirl_checks.py): Gauss–Legendre steps a
#: period, the relative speed within which it confirms, and its time budget (s) by default.
CONFIRM_STEPS, CONFIRM_TOLERANCE, CONFIRM_BUDGET_S = 50, 0.01, 120.0


# -- the equilibria and their stability ------------------------------------------------------------------------------


def equilibria(rotor, speeds_rpm, bearings="averaged", progress=None):
    """The equilibria of the rotor without unbalance, their eigenvalues and stability, and the Hopf points where a
    seal's cross-coupling destabilises it, against speed.

    Parameters
    ----------
    rotor : rotorgen.runtime.api.rotor.Rotor
        the model.
    speeds_rpm : (low, high, n) or array_like of float
        the speeds (rpm), at least two, increasing, from 0 to MAX_RPM; the Hopf points are located between them.
    bearings : str, optional
        ball bearings by their Hertz force "averaged" over a ball pass (default) or their "linear" stiffness.
    progress : callable, optional
        ``progress(k, n_speeds)`` after each speed.

    Returns
    -------
    EquilibriaResult

    Raises
    ------
    OptionError
        for speeds that are not increasing or out of range, or another ``bearings``.
    """
    speeds = arguments.speeds_rpm("speeds_rpm", speeds_rpm, at_least=2)
    arguments.choice("bearings", bearings, BEARINGS)
    system = rotor.runtime_system
    auto = eq_module.autonomous(system, bearings)
    return EquilibriaResult(rotor, eq_module.equilibria(auto, speeds / RPM_PER_RAD_S, linear_guess(system), progress))


class EquilibriaResult(Result):
    """The stability map of the equilibrium: its largest real part of the eigenvalues against speed, Hopf points.

    Parameters
    ----------
    rotor : rotorgen.runtime.api.rotor.Rotor
    data : rotorgen.runtime.nonlinear.equilibria.Equilibria
        the equilibria (speeds in rad/s, coordinates, eigenvalues, Hopf points).
    """

    @property
    def speeds_rpm(self):
        """The speeds (rpm), shape (n_s,)."""
        return self.data.speeds * RPM_PER_RAD_S

    @property
    def stability(self):
        """Per speed "stable", "unstable", "marginal" or "failed" (Newton found no equilibrium there)."""
        return self.data.stability

    @property
    def spectral_abscissa(self):
        """max Re λ of the linearisation at each speed (1/s), shape (n_s,)."""
        return self.data.spectral_abscissa

    @property
    def hopf_speeds_rpm(self):
        """The Hopf points' speeds (rpm), by speed."""
        return np.array([h.speed for h in self.data.hopf]) * RPM_PER_RAD_S

    @property
    def hopf_frequencies_hz(self):
        """The Hopf points' whirl frequencies Im λ / 2π (Hz)."""
        return np.array([h.frequency_hz for h in self.data.hopf])

    @property
    def onset_rpm(self):
        """The speed where the equilibrium first loses stability (the first Hopf point unstable above it, rpm), or
        None."""
        return next((h.speed * RPM_PER_RAD_S for h in self.data.hopf if h.unstable_above), None)

    def to_xarray(self):
        """The equilibria as a dataset (:func:`~rotorgen.runtime.present.files_nonlinear.equilibria_dataset`).

        Returns
        -------
        xarray.Dataset
        """
        return files_nonlinear.equilibria_dataset(self.data)

    def to_dict(self):
        """The stability map as summary.json holds it: the note, the Hopf points, the first unstable speed.

        Returns
        -------
        dict
        """
        eq = self.data
        return {
            "note": eq.note,
            "hopf_points": [{"speed_rpm": h.speed * RPM_PER_RAD_S, "frequency_hz": h.frequency_hz, "whirl": h.whirl,
                             "unstable_above": h.unstable_above} for h in eq.hopf],
            "unstable_at_rpm": [float(s * RPM_PER_RAD_S) for s, st in zip(eq.speeds, eq.stability) if st == "unstable"][:1],
        }

    def summary(self):
        """What the ball bearings were replaced by, and each Hopf point (rpm, Hz, whirl, which side is unstable).

        Returns
        -------
        list of str
        """
        eq = self.data
        how = {"averaged": "Hertz forces averaged over a ball pass", "linear": "linear bearing stiffness"}[eq.bearings]
        lines = [f"stability of the equilibrium (no unbalance; {how}):"]
        return lines + ([f"  Hopf point at {h.speed * RPM_PER_RAD_S:.0f} rpm, {h.frequency_hz:.2f} Hz, {h.whirl} whirl, "
                         f"{'unstable above' if h.unstable_above else 'stable above'}" for h in eq.hopf]
                        or ["  no Hopf point in the range"])

    def plot(self, ax=None, path=None):
        """max Re λ against speed (rpm), unstable speeds shaded, Hopf points marked with their speed and frequency.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            default a new figure.
        path : str or Path, optional
            also save the figure there.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from rotorgen.runtime.present.plots_linear import stability_map

        return stability_map(self.data, path, ax)


# -- the seal-whirl limit cycles -------------------------------------------------------------------------------------


def whirl(rotor, end_rpm=15000.0, start_rpm=None, harmonics=5, amplitude=1e-5, max_step_rpm=WHIRL_MAX_STEP_RPM,
          max_points=100, node=None, bearings="averaged", progress=None, on_point=None, confirm=True,
          confirm_steps=CONFIRM_STEPS, confirm_budget_s=CONFIRM_BUDGET_S):
    """The seal-whirl limit cycles of the rotor without unbalance, born at the Hopf point of its equilibrium,
    continued in speed by the condensed harmonic balance with their Floquet stability.

    Parameters
    ----------
    rotor : rotorgen.runtime.api.rotor.Rotor
        the model; it needs a seal.
    end_rpm : float, optional
        the branch's end (rpm); default 15000.
    start_rpm : float, optional
        its start (rpm), between the Hopf point and ``end_rpm``; default 1.04 × the Hopf point's speed.
    harmonics : int, optional
        harmonics of the whirl frequency, >= 1; default 5 (check by raising it).
    amplitude : float, optional
        amplitude (m) of the critical mode in the start guess; default 1e-5.
    max_step_rpm : float, optional
        the largest continuation step in speed (rpm); default 573 (60 rad/s).
    max_points : int, optional
        most points on the branch; default 100 (the bundled turbocharger's default branch, to 15,000 rpm: 42).
    node : int, optional
        node of the amplitude; default the first seal's.
    bearings : str, optional
        "averaged" (default) or "linear", as :func:`equilibria`.
    progress : callable, optional
        ``progress(i, speed_rad_s, step)`` after each point.
    on_point : callable, optional
        ``on_point(result)`` after each point, with the WhirlResult of the branch so far (status "running"): e.g.
        ``lambda r: r.to_netcdf("whirl.nc")`` keeps a long branch's points in a file as it grows.
    confirm : bool, optional
        re-examine every special point (and change of stability) by shooting (default True;
        :mod:`rotorgen.runtime.nonlinear.whirl_checks`): verdicts in ``data.checks``, a warning where they disagree.
    confirm_steps, confirm_budget_s : int, float, optional
        the shooting's Gauss–Legendre steps a period (default 50), and its wall time (s) after which the special
        points left are reported "skipped" (default 120).

    Returns
    -------
    WhirlResult
        the branch, completed or not (Ctrl-C keeps the points finished: ``interrupted``).

    Raises
    ------
    ModelError
        where the rotor has no seal, the equilibrium has no Hopf point below ``end_rpm``, or ``start_rpm`` does not lie
        between the Hopf point and ``end_rpm``.
    OptionError
        for an argument out of its range.
    ConvergenceError
        where no whirl cycle is found at the start speed.
    """
    end_rpm, start_rpm = _speed_range(end_rpm, start_rpm)
    harmonics = arguments.whole("harmonics", harmonics, 1)
    amplitude = arguments.number("amplitude", amplitude, 0.0, low_open=True)
    step = arguments.number("max_step_rpm", max_step_rpm, 0.0, low_open=True) / RPM_PER_RAD_S
    max_points = arguments.whole("max_points", max_points, 1, MAX_POINTS)
    arguments.choice("bearings", bearings, BEARINGS)
    confirm_steps = arguments.whole("confirm_steps", confirm_steps, 4)
    confirm_budget_s = arguments.number("confirm_budget_s", confirm_budget_s, 0.0)
    if not rotor.model.seals:
        raise ModelError("whirl: the rotor has no seal; the whirl cycles start at a Hopf point of a seal's cross-coupling")
    node = rotor.model.seals[0].node if node is None else arguments.node(rotor.model, "node", node)
    system, top = System(replace(rotor.model, unbalances=())), end_rpm / RPM_PER_RAD_S
    rc = whirl_module.autonomous_hb(system, harmonics, bearings)
    hopf, start_speed = _hopf_and_start(rc, system, start_rpm, end_rpm)
    log.info("whirl: Hopf point at %.1f rpm (%.3f Hz, %s); cycle at %.0f rpm, H = %d, %d unknowns",
             hopf.speed * RPM_PER_RAD_S, hopf.frequency_hz, hopf.whirl, start_speed * RPM_PER_RAD_S, harmonics, rc.cycles.N)
    start = _start_cycle(rc, start_speed, amplitude)

    def result(branch):
        return WhirlResult(rotor, branch, rc, measure(rc, branch, node), (start_speed * RPM_PER_RAD_S, end_rpm), hopf,
                           start, bearings)

    branch = rc.cycles.continue_branch(start, top, h0=min(5.0, step), h_max=step, max_points=max_points,
                                       locate_tol=WHIRL_LOCATE_TOL, progress=progress, chain_steps=True,
                                       on_point=None if on_point is None else (lambda br: on_point(result(br))))
    return result(_confirmed(rc, system, branch, bearings, confirm_steps, confirm_budget_s) if confirm else branch)


def _start_cycle(rc, start_speed, amplitude):
    """The whirl cycle at ``start_speed`` (rad/s) from the critical mode at ``amplitude`` (m); ConvergenceError
    naming both where there is none."""
    try:
        return whirl_module.whirl_cycle(rc, start_speed, amplitude)
    except ConvergenceError as exc:
        raise ConvergenceError(f"no whirl cycle found at {start_speed * RPM_PER_RAD_S:.0f} rpm from the critical mode at "
                               f"amplitude = {amplitude:g} m ({exc}); try another amplitude or start_rpm") from exc


def _speed_range(end_rpm, start_rpm):
    """(end_rpm, start_rpm) checked: speeds > 0, start_rpm (or None) below end_rpm; OptionError otherwise."""
    end_rpm = arguments.speed_rpm("end_rpm", end_rpm, positive=True)
    if start_rpm is not None:
        start_rpm = arguments.speed_rpm("start_rpm", start_rpm, positive=True)
        if not start_rpm < end_rpm:
            raise OptionError(f"start_rpm = {start_rpm:g} and end_rpm = {end_rpm:g}: allowed is start_rpm < end_rpm")
    return end_rpm, start_rpm


def _confirmed(rc, system, branch, bearings, steps, budget_s):
    """``branch`` with shooting's verdicts on its special points in ``checks`` (whirl_checks.confirm_special); an
    interrupted branch, or an interruption of the shooting, leaves them out and says so in the message."""
    found = whirl_checks.sites(branch)
    if not found:
        return branch
    left = f"{len(found)} special point(s) not examined by shooting"
    if branch.interrupted:
        return replace(branch, message=f"{branch.message}; {left}")
    log.info("whirl: %d special point(s) to confirm by shooting (%d steps a period, budget %g s)", len(found), steps,
             budget_s)
    try:
        lc = whirl_module.rotor_limit_cycles(system, bearings, n_steps=steps)
        return replace(branch, checks=whirl_checks.confirm_special(rc.cycles.hb, lc, branch, CONFIRM_TOLERANCE,
                                                                   budget_s=budget_s))
    except KeyboardInterrupt as exc:
        return replace(branch, status="interrupted", interrupted_by=reason(exc),
                       message=f"{branch.message}; interrupted ({reason(exc)}) while shooting confirmed the special "
                               f"points: {left}")


def _hopf_and_start(rc, system, start_rpm, end_rpm):
    """The first Hopf point below ``end_rpm`` past which the equilibrium is unstable, and the whirl's start speed
    (rad/s): ``start_rpm``, or 1.04 × the Hopf point's speed; ModelError where there is none or the start is not
    between the two."""
    top = end_rpm / RPM_PER_RAD_S
    search = np.linspace(HOPF_SEARCH_FROM_RPM / RPM_PER_RAD_S, top, HOPF_SEARCH_SPEEDS)
    hopf = [h for h in eq_module.equilibria(rc.auto, search, linear_guess(system)).hopf if h.unstable_above]
    if not hopf:
        raise ModelError(f"whirl: the equilibrium has no Hopf point below end_rpm = {end_rpm:g} (stable throughout, or "
                         "unstable from the start); allowed: a speed range with one")
    hopf = hopf[0]
    start_speed = start_rpm / RPM_PER_RAD_S if start_rpm is not None else 1.04 * hopf.speed
    if not hopf.speed < start_speed < top:
        raise ModelError(f"whirl: start_rpm = {start_speed * RPM_PER_RAD_S:g} must lie between the Hopf point "
                         f"({hopf.speed * RPM_PER_RAD_S:.0f} rpm) and end_rpm = {end_rpm:g}")
    return hopf, start_speed


class WhirlResult(BranchResult):
    """A branch of seal-whirl limit cycles continued in speed, with the Hopf point it starts from.

    Parameters
    ----------
    rotor : rotorgen.runtime.api.rotor.Rotor
    data : rotorgen.runtime.numerics.continuation.Branch
        the branch (speeds in rad/s; unknowns: the Fourier coefficients on the seal and bearing coordinates, then
        the whirl frequency ω in rad/s).
    rc : rotorgen.runtime.nonlinear.whirl.RotorCycles
        the problem continued.
    amplitude : rotorgen.runtime.nonlinear.measure.BranchMeasure
        the amplitude along it.
    speed_range_rpm : (float, float)
        the start and end speed (rpm).
    hopf : rotorgen.runtime.nonlinear.equilibria.HopfPoint
        the Hopf point of the equilibrium.
    start : the first cycle (its trivial multiplier's and Liouville's errors: the accuracy diagnostics)
    bearings : str
        how the ball bearings entered.
    """

    def __init__(self, rotor, data, rc, amplitude, speed_range_rpm, hopf, start, bearings):
        super().__init__(rotor, data, amplitude, speed_range_rpm)
        self.problem, self.hopf, self.start, self.bearings = rc, hopf, start, bearings

    @property
    def harmonics(self):
        """The harmonics of the whirl frequency."""
        return self.problem.cycles.hb.H

    @property
    def whirl_frequencies_hz(self):
        """The whirl frequency ω / 2π of each cycle (Hz)."""
        return self.data.u[:, -1] / (2 * np.pi)

    @property
    def hopf_speed_rpm(self):
        """The Hopf point's speed (rpm)."""
        return self.hopf.speed * RPM_PER_RAD_S

    @property
    def hopf_frequency_hz(self):
        """The Hopf point's whirl frequency (Hz)."""
        return self.hopf.frequency_hz

    def to_xarray(self):
        """The branch as a dataset (:func:`~rotorgen.runtime.present.files_nonlinear.cycles_dataset`), with what
        the result holds beside it as attributes (:meth:`file_attributes`).

        Returns
        -------
        xarray.Dataset
        """
        return files_nonlinear.cycles_dataset(self.problem, self.data, self.amplitude, self.file_attributes())

    def file_attributes(self):
        """The attributes of the branch's file beside its arrays: how the ball bearings entered, the speed range
        asked for, the Hopf point (``hopf_*``: speed, frequency, whirl, side, real part, each node's whirl, the
        equilibrium there) and the start cycle (``start_cycle_*``: speed, ω, the Fourier coefficients of every
        coordinate (rows a0, a1, b1, …, aH, bH, flattened), its residual and iterations, multipliers, the
        trivial one and the accuracy diagnostics, Lawson's steps).

        Returns
        -------
        dict
        """
        h, s = self.hopf, self.start
        hopf = {"hopf_speed_rad_s": h.speed, "hopf_frequency_rad_s": h.frequency, "hopf_frequency_hz": h.frequency_hz,
                "hopf_whirl": h.whirl, "hopf_unstable_above": int(h.unstable_above), "hopf_real_part": h.real_part,
                "hopf_node_whirl": " ".join(h.node_whirl), "hopf_q": np.asarray(h.q, float)}
        start = {"start_cycle_speed_rad_s": s.speed, "start_cycle_omega": s.solution.omega,
                 "start_cycle_coefficients": s.solution.coefficients.ravel(),
                 "start_cycle_residual_norm": s.solution.residual_norm, "start_cycle_iterations": s.solution.iterations,
                 "start_cycle_multiplier_real": s.multipliers.real, "start_cycle_multiplier_imag": s.multipliers.imag,
                 "start_cycle_trivial_real": s.trivial.real, "start_cycle_trivial_imag": s.trivial.imag,
                 "start_cycle_trivial_error": s.trivial_error, "start_cycle_liouville_error": s.liouville_error,
                 "start_cycle_stable": int(s.stable), "start_cycle_steps": int(s.steps)}
        return {"bearings": self.bearings, "start_rpm": float(self.speed_range_rpm[0]),
                "end_rpm": float(self.speed_range_rpm[1]), **hopf, **start}

    def points(self):
        """Each cycle: speed (rpm), whirl frequency (Hz), stability, largest multiplier modulus, amplitude (m).

        Returns
        -------
        list of dict
        """
        b = self.data
        return [{"speed_rpm": float(p * RPM_PER_RAD_S), "whirl_frequency_hz": float(u[-1] / (2 * np.pi)),
                 "stable": bool(st), "max_multiplier_modulus": float(np.abs(mu).max()), "amplitude_m": float(a)}
                for p, u, st, mu, a in zip(b.lam, b.u, b.stable, b.spectrum, self.amplitude.values)]

    def to_dict(self):
        """The branch as summary.json holds it.

        Returns
        -------
        dict
        """
        b, h, s = self.data, self.hopf, self.start
        return {
            "hopf_speed_rpm": h.speed * RPM_PER_RAD_S, "hopf_frequency_hz": h.frequency_hz, "whirl": h.whirl,
            "harmonics": self.harmonics, "bearings": self.bearings, "node": self.amplitude.node,
            "amplitude": self.amplitude.label, "status": b.status, "message": b.message, "interrupted": b.interrupted,
            "nonsmooth": b.nonsmooth,
            "start": {"trivial_multiplier_error": s.trivial_error, "liouville_error": s.liouville_error,
                      "lawson_steps": s.steps},
            "points": self.points(), "special": special_records(b),
            "checks": [{"kind": c.kind, "status": c.status, "confirmed": c.confirmed,
                        "hb_speed_rpm": c.hb_speed * RPM_PER_RAD_S, "hb_multiplier": [c.hb_multiplier.real,
                                                                                        c.hb_multiplier.imag],
                        "shooting_speed_rpm": None if c.shooting_speed is None else c.shooting_speed * RPM_PER_RAD_S,
                        "shooting_multiplier": None if c.shooting_multiplier is None else
                        [c.shooting_multiplier.real, c.shooting_multiplier.imag],
                        "tolerance": c.tolerance, "seconds": c.seconds, "message": c.message} for c in b.checks],
        }

    def summary(self):
        """The branch in lines: its range and status, the Hopf point, the start's accuracy, each cycle.

        Returns
        -------
        list of str
        """
        b, h, s, amp = self.data, self.hopf, self.start, self.amplitude
        lines = [f"seal-whirl limit cycles (condensed harmonic balance, H = {self.harmonics}) from "
                 f"{self.speed_range_rpm[0]:.0f} to {self.speed_range_rpm[1]:g} rpm: {b.status} ({b.message})",
                 f"  Hopf point of the equilibrium {h.speed * RPM_PER_RAD_S:.1f} rpm, {h.frequency_hz:.3f} Hz, "
                 f"{h.whirl}; {b.nonsmooth}",
                 f"  start: trivial multiplier {s.trivial_error:.1e} from 1, Liouville {s.liouville_error:.1e}"]
        lines += [f"  {p['speed_rpm']:9.1f} rpm  {p['whirl_frequency_hz']:8.3f} Hz  max |mu| {p['max_multiplier_modulus']:.6f}  "
                  f"{'stable  ' if p['stable'] else 'unstable'}  {amp.label} {p['amplitude_m'] * 1e6:.3f} um"
                  for p in self.points()]
        lines += [f"  {sp.kind} at {sp.lam * RPM_PER_RAD_S:.1f} rpm" for sp in b.special]
        lines += [f"  shooting: {c.kind} at {c.hb_speed * RPM_PER_RAD_S:.1f} rpm by harmonic balance (mu "
                  f"{c.hb_multiplier:.4f}), " + (f"{c.shooting_speed * RPM_PER_RAD_S:.1f} rpm by shooting (mu "
                                                 f"{c.shooting_multiplier:.4f}): " if c.shooting_speed is not None
                                                 else "") + f"{c.status.upper()}" for c in b.checks]
        unexamined = len(whirl_checks.sites(b)) - len(b.checks)
        return lines + ([f"  {unexamined} special point(s) not examined by shooting"] if unexamined > 0 else [])

    def _title(self):
        return (f"seal-whirl limit cycles, H = {self.harmonics} (Hopf point "
                f"{self.hopf.speed * RPM_PER_RAD_S:,.0f} rpm)")
