"""Brute-force bifurcation diagrams: a parameter swept with transient runs, stroboscopic samples against it.

At each value of the parameter (the speed, or any model parameter through ``model(value) -> Rotor``)
the rotor is integrated (:func:`rotorgen.runtime.transient.integrate.run`) for ``t_end``, the first ``skip``
fraction of the run is discarded as the start-up, and one coordinate of one node is sampled once per
sampling period T: once per revolution (T = 2π/Ω, the Poincaré section of the unbalance-forced rotor,
as :func:`rotorgen.runtime.transient.post.poincare`), once per ball pass (T = 2π/(N_b c Ω), the
period of the varying compliance), or any T(Ω).  The samples are the coordinate at t = kT by cubic
Hermite interpolation of (q, q̇) between steps (fourth order in h, where linear interpolation's
O(h²) error would smear a single periodic point into a short line).  A motion of period T gives one
point per parameter value, period 2T two, a quasi-periodic or chaotic motion a cloud: the classic
figure of the ball-bearing rotor papers (e.g. Harsha 2005, Chaos Solitons Fractals 26; Tiwari,
Gupta & Prakash 2000, J. Sound Vib. 238).

Continuation or independent points
----------------------------------
``continuation=True`` (the default) starts each run from the previous run's end state, so the sweep
follows one attractor as the parameter moves and, swept up and then down (``down=True``), shows
hysteresis (coexisting attractors, jumps).  Each run's length is rounded up to a whole number of
sampling periods, so that its end state is in phase with the forcing at the next run's start (both
at φ = 0 modulo T).  The runs then depend on each other and go one after the other.
``continuation=False`` starts every run from the same start state (the averaged-bearing equilibrium,
or rest): the points are independent and run on ``workers`` local processes
(:class:`concurrent.futures.ProcessPoolExecutor`), about ``workers`` times faster, but each run must
then be long enough to settle from the start state, and where attractors coexist the diagram shows
whichever the start state falls to.  With ``results_path`` (a folder) or ``scheduler`` (a Dask
scheduler's address or ``distributed.Client``) the independent points of a speed sweep run through
:func:`rotorgen.runtime.studies.sweep.sweep` instead, one :class:`rotorgen.runtime.studies.sweep.PoincarePoint` per
speed: on ``workers`` local processes or the cluster, streamed into the folder and resumed from it
(a second call computes only the points it lacks).  A diagram against a model parameter runs through
the sweep by giving ``PoincarePoint`` tasks with a parameter path (``grid_tasks``) directly.

Every point has a status: "completed"; "stopped" (an event of the integrator, e.g. the rotor reached
a seal's clearance: ``messages`` says when and where; the samples before it are kept); "failed" (an
exception: its message is kept); "interrupted" (Ctrl-C or SIGTERM during the run) or "not run" (after an
interruption).  An interruption keeps every finished point, and the diagram says so (``interrupted_by``).

The time step's compiled code depends on the speed (its linear factorisation is a constant of it), so
every point is a new function: ``compile="auto"`` compiles to C only for runs of more than
:data:`COMPILE_MIN_STEPS` steps and otherwise uses CasADi's virtual machine (on the bundled
turbocharger compiling costs about 4 s, the virtual machine about 90 µs per step).
"""

import json
import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from rotorgen.runtime.transient import integrate
from rotorgen.runtime.errors import ModelError, OptionError
from rotorgen.runtime.interrupts import raise_pending, reason, say_kept
from rotorgen.runtime.forces.ball_bearing import BallBearing
from rotorgen.runtime.model.rotor import DOF_NAMES
from rotorgen.runtime.units import RPM_PER_RAD_S

STATUSES = ("completed", "stopped", "failed", "interrupted", "not run")
SAMPLINGS = ("revolution", "ball_pass")
#: Runs of more steps than this are compiled to C (see the module docstring).
COMPILE_MIN_STEPS = 50_000


@dataclass(frozen=True)
class BifurcationDiagram:
    """Stroboscopic samples of one coordinate against a parameter.

    Attributes
    ----------
    parameter : name of the swept parameter ("speed" or the user's name); unit : its unit ("rad/s" for speed)
    values : parameter value of each point, shape (n_points,), in sweep order (up, then down)
    direction : +1 for the upward sweep, −1 for the downward one, shape (n_points,)
    speeds : rotor speed Ω of each point (rad/s), shape (n_points,)
    samples : per point, the sampled coordinate (m or rad), arrays of shape (n_samples_k,)
    sampling : "revolution", "ball_pass" or "custom"; periods : sampling period T of each point (s)
    status, messages : per point, one of STATUSES and what happened ("" when completed)
    node, dof : the sampled coordinate
    q_end, qd_end : end state of each run, shape (n_points, n) (NaN where none)
    t_end, h, skip, scheme, continuation : the runs' length (s, before rounding to whole periods), step (s),
        discarded fraction, integrator name, whether runs were continued
    wall_time : seconds per point; rotor : the model (of the first value for a parameter sweep)
    interrupted_by : what interrupted the sweep, "Ctrl-C" or "SIGTERM" ("" when it ran to its end)
    """

    parameter: str
    unit: str
    values: np.ndarray
    direction: np.ndarray
    speeds: np.ndarray
    samples: tuple
    sampling: str
    periods: np.ndarray
    status: tuple
    messages: tuple
    node: int
    dof: str
    q_end: np.ndarray
    qd_end: np.ndarray
    t_end: float
    h: float
    skip: float
    scheme: str
    continuation: bool
    wall_time: np.ndarray
    rotor: object
    interrupted_by: str = ""

    @property
    def interrupted(self):
        """Whether Ctrl-C or SIGTERM stopped the sweep (the points before it are kept, the rest "not run")."""
        return bool(self.interrupted_by)

    def finished(self):
        """Indices of the points that ran to their end (completed, stopped or failed)."""
        return [k for k, s in enumerate(self.status) if s not in ("interrupted", "not run")]


@dataclass(frozen=True)
class Options:
    """The settings of one strobed run of :func:`run_point`: sampled ``node`` and ``dof``, length ``t_end`` (s),
    step ``h`` (s), start-up fraction ``skip``, ``sampling``, integration ``scheme``, ``start`` state and
    ``compile``."""

    node: int
    dof: str
    t_end: float
    h: float
    skip: float
    sampling: object
    scheme: integrate.Scheme
    start: str
    compile: object


def sampling_period(rotor, speed, sampling):
    """T (s) at ``speed`` (rad/s): "revolution" 2π/Ω, "ball_pass" 2π/(N_b c Ω) of the first ball bearing, or
    ``sampling(speed)`` for a callable."""
    if callable(sampling):
        return float(sampling(speed))
    if sampling == "revolution":
        return 2 * np.pi / speed
    if sampling == "ball_pass":
        balls = [b for b in rotor.bearings if isinstance(b, BallBearing)]
        if not balls:
            raise ModelError("sampling = 'ball_pass': the rotor has no ball bearing; allowed: 'revolution' or a function of the speed")
        b = balls[0]
        return 2 * np.pi / (b.n_balls * b.inner_race_radius / (b.inner_race_radius + b.outer_race_radius) * speed)
    raise ModelError(f"sampling = {sampling!r}; allowed: {', '.join(map(repr, SAMPLINGS))} or a function speed -> period (s)")


def strobe(tr, node, dof, period, skip):
    """(times, values): coordinate ``dof`` of ``node`` at t = kT after the first ``skip`` fraction of ``tr``,
    by cubic Hermite interpolation of its displacement and velocity."""
    i = tr.system.rotor.dof(node, dof)
    start = tr.t[0] + skip * (tr.t[-1] - tr.t[0])
    times = np.arange(np.ceil(start / period - 1e-9), np.floor(tr.t[-1] / period + 1e-9) + 1) * period
    slack = 1e-9 * period  # a sample on the last step is kept despite round-off in k T
    times = times[(times >= start - slack) & (times <= tr.t[-1] + slack)]
    keep = (tr.t >= start - 2 * tr.h) & np.isfinite(tr.qd[:, i])
    if len(times) == 0 or keep.sum() < 2:
        return times, np.full(len(times), np.nan)
    spline = CubicHermiteSpline(tr.t[keep], tr.q[keep, i], tr.qd[keep, i])
    return times, spline(times)


def _start_state(system, speed, start):
    n = system.n
    if start == "rest":
        return np.zeros(n), np.zeros(n)
    from rotorgen.runtime.nonlinear import equilibria

    # The averaged-bearing equilibrium without unbalance (16 points suffice for a start).
    auto = equilibria.autonomous(system, "averaged", quadrature=16)
    return equilibria.solve(auto, speed, equilibria.linear_guess(system))[0], np.zeros(n)


def run_point(system_or_rotor, speed, state, opts):
    """One strobed transient run of ``system_or_rotor`` (a System or a Rotor) at ``speed`` (rad/s) from ``state``
    ((q, qd), or None for ``opts.start``) with the :class:`Options` ``opts``: returns (samples, period, status,
    message, q_end, qd_end, wall time); never raises but on Ctrl-C."""
    from rotorgen.runtime.system.system import System

    clock = time.perf_counter()
    try:
        system = system_or_rotor if isinstance(system_or_rotor, System) else System(system_or_rotor)
        period = sampling_period(system.rotor, speed, opts.sampling)
        if not (speed > 0 and period > 0):
            raise ModelError(f"speed = {speed} rad/s, sampling period = {period} s: both must be positive")
        t_run = np.ceil(opts.t_end / period - 1e-9) * period
        q0, v0 = state if state is not None else _start_state(system, speed, opts.start)
        steps = int(round(t_run / opts.h))
        compile = steps > COMPILE_MIN_STEPS if opts.compile == "auto" else bool(opts.compile)
        tr = integrate.run(system, opts.scheme, h=opts.h, t_end=steps * opts.h, speed=speed, q0=q0, v0=v0, compile=compile)
        _, samples = strobe(tr, opts.node, opts.dof, period, opts.skip)
        status = tr.status
        ok = tr.status == "completed"
        return (samples, period, status, tr.message, tr.q[-1] if ok else None, tr.qd[-1] if ok else None,
                time.perf_counter() - clock)
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # recorded per point, not dropped: the sweep goes on
        return (np.zeros(0), np.nan, "failed", f"{type(exc).__name__}: {exc}", None, None, time.perf_counter() - clock)


def _run_in_worker(rotor, speed, opts):
    return run_point(rotor, speed, None, opts)


def speed_sweep(rotor, speeds, node, dof="v", **options) -> BifurcationDiagram:
    """Bifurcation diagram of ``rotor`` against its speed: ``speeds`` (rad/s, > 0); options as :func:`sweep`."""
    speeds = np.asarray(speeds, float)
    return sweep(lambda value: rotor, speeds, speeds, node, dof, parameter="speed", unit="rad/s", **options)


def parameter_sweep(model, values, speed, node, dof="v", name="parameter", unit="", **options) -> BifurcationDiagram:
    """Bifurcation diagram against a model parameter: ``model(value) -> Rotor`` for each of ``values``, at
    constant ``speed`` (rad/s); options as :func:`sweep`."""
    values = np.asarray(values, float)
    return sweep(model, values, np.full(len(values), float(speed)), node, dof, parameter=name, unit=unit, **options)


def sweep(model, values, speeds, node, dof="v", parameter="parameter", unit="", t_end=1.0, h=1e-4, skip=0.5,
          sampling="revolution", scheme=integrate.Scheme("newmark"), continuation=True, down=False, workers=2,
          start="equilibrium", compile="auto", progress=None, results_path=None, scheduler=None) -> BifurcationDiagram:
    """The sweep behind :func:`speed_sweep` and :func:`parameter_sweep` (module docstring).

    ``model(value) -> Rotor`` and ``speeds`` (rad/s) per value; ``node``, ``dof`` (one of DOF_NAMES) the
    sampled coordinate; ``t_end`` (s) each run's length (rounded up to whole sampling periods); ``h``
    (s) the step; ``skip`` the discarded fraction of each run; ``sampling`` "revolution", "ball_pass" or
    a function speed -> period (s); ``scheme`` the integrator; ``continuation`` start each run from the
    previous end state (else all from ``start``, "equilibrium" or "rest", on ``workers`` processes);
    ``down`` sweep back down as well (after the upward sweep, continued); ``compile`` "auto", True or
    False; ``progress(done, total, value, status)`` after each point; ``results_path``, ``scheduler``:
    independent points through :func:`rotorgen.runtime.studies.sweep.sweep` (module docstring).
    """
    values, speeds = np.asarray(values, float), np.asarray(speeds, float)
    if values.ndim != 1 or len(values) < 1 or speeds.shape != values.shape:
        raise ValueError(f"values: need a 1-D array of parameter values with one speed each, got shapes {values.shape}, {speeds.shape}")
    if np.any(~(speeds > 0)):
        raise ValueError(f"speeds: every speed must be positive (rad/s), got {speeds.min()}")
    if dof not in DOF_NAMES:
        raise ValueError(f"dof = {dof!r}; allowed: one of {', '.join(DOF_NAMES)}")
    if not (0 <= skip < 1 and t_end > 0 and h > 0):
        raise ValueError(f"skip = {skip}, t_end = {t_end}, h = {h}: need 0 <= skip < 1 and t_end, h > 0")
    if start not in ("equilibrium", "rest"):
        raise ValueError(f"start = {start!r}; allowed: 'equilibrium' or 'rest'")
    if not callable(sampling) and sampling not in SAMPLINGS:
        raise ValueError(f"sampling = {sampling!r}; allowed: {', '.join(map(repr, SAMPLINGS))} or a function speed -> period (s)")
    order = list(range(len(values))) + (list(range(len(values)))[::-1] if down else [])
    direction = np.array([1] * len(values) + ([-1] * len(values) if down else []))
    first = model(values[0])
    if not 0 <= node < first.n_nodes:
        raise ValueError(f"node = {node}: allowed 0..{first.n_nodes - 1}")
    opts = Options(node, dof, float(t_end), float(h), float(skip), sampling, scheme, start, compile)
    n_points = len(order)
    out = [None] * n_points
    interrupted_by = ""
    try:
        if not continuation and (results_path is not None or scheduler is not None):
            _through_sweep(model, values, speeds, order, opts, workers, out, progress, results_path, scheduler)
        elif continuation or workers <= 1:
            _sequential(model, values, speeds, order, opts, continuation, out, progress)
        else:
            _parallel(model, values, speeds, order, opts, workers, out, progress)
    except KeyboardInterrupt as exc:
        interrupted_by = reason(exc)  # the finished points are in ``out``; the rest are "not run"
    n = first.n_dofs
    status = tuple(o[2] if o else "not run" for o in out)
    messages = tuple(o[3] if o else "not run: the sweep was interrupted" for o in out)
    q_end, qd_end = np.full((n_points, n), np.nan), np.full((n_points, n), np.nan)
    for k, o in enumerate(out):
        if o and o[4] is not None:
            q_end[k], qd_end[k] = o[4], o[5]
    return BifurcationDiagram(
        parameter, unit, values[order], direction, speeds[order],
        tuple(o[0] if o else np.zeros(0) for o in out),
        sampling if isinstance(sampling, str) else "custom",
        np.array([o[1] if o else np.nan for o in out]), status, messages, node, dof, q_end, qd_end,
        float(t_end), float(h), float(skip), scheme.name, bool(continuation),
        np.array([o[6] if o else 0.0 for o in out]), first, interrupted_by)


def _rotor_or_failure(model, value):
    try:
        return model(value), None
    except Exception as exc:  # a model that cannot be built at this value is a failed point
        return None, (np.zeros(0), np.nan, "failed", f"model({value!r}): {type(exc).__name__}: {exc}", None, None, 0.0)


def _sequential(model, values, speeds, order, opts, continuation, out, progress):
    from rotorgen.runtime.system.system import System

    systems = {}  # id(rotor) -> System: a speed sweep builds its one System once
    state = None
    for k, j in enumerate(order):
        rotor, failure = _rotor_or_failure(model, values[j])
        if failure is None:
            if id(rotor) not in systems:
                try:
                    systems = {id(rotor): System(rotor)}
                except Exception as exc:
                    failure = (np.zeros(0), np.nan, "failed", f"{type(exc).__name__}: {exc}", None, None, 0.0)
        result = failure or run_point(systems[id(rotor)], speeds[j], state if continuation else None, opts)
        out[k] = result
        if result[2] == "completed":
            state = (result[4], result[5])
        if progress:
            progress(k + 1, len(order), values[j], result[2])
        if result[2] == "interrupted":
            raise_pending()  # the signal that stopped the run, if the command line's handlers saw it
            raise KeyboardInterrupt


def _parallel(model, values, speeds, order, opts, workers, out, progress):
    # "spawn": fresh interpreters, no inherited CasADi or thread state; each builds its own System.
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    futures = {}
    done = 0
    try:
        for k, j in enumerate(order):
            rotor, failure = _rotor_or_failure(model, values[j])
            if failure is not None:
                out[k] = failure
                done += 1
                continue
            futures[pool.submit(_run_in_worker, rotor, speeds[j], opts)] = k
        for future in as_completed(futures):
            k = futures[future]
            try:
                out[k] = future.result()
            except Exception as exc:  # a worker that died (e.g. killed): the point failed
                out[k] = (np.zeros(0), np.nan, "failed", f"worker: {type(exc).__name__}: {exc}", None, None, 0.0)
            done += 1
            if progress:
                progress(done, len(order), values[order[k]], out[k][2])
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def _through_sweep(model, values, speeds, order, opts, workers, out, progress, results_path, scheduler):
    """The independent points as PoincarePoint tasks of :func:`rotorgen.runtime.studies.sweep.sweep` (one model only)."""
    import tempfile

    from rotorgen.runtime.studies import sweep as sw
    from rotorgen.runtime.model.toml_io import to_toml

    if callable(opts.sampling):
        raise ValueError("results_path/scheduler: the sampling must be 'revolution' or 'ball_pass' (a function cannot "
                         "be named in the results folder)")
    texts = {to_toml(model(v)) for v in values}
    if len(texts) != 1:
        raise ValueError("results_path/scheduler: only a speed sweep (one model) runs through rotorgen.runtime.studies.sweep "
                         "here; for a model parameter, sweep PoincarePoint tasks with a parameter path (sweep.grid_tasks)")
    runner = sw.PoincarePoint(texts.pop(), opts.node, opts.dof, opts.t_end, opts.h, opts.skip, opts.sampling,
                              opts.scheme.name, opts.scheme.alpha, opts.start, opts.compile)
    unique = sorted({float(speeds[j]) for j in order})  # one task per distinct speed (a sweep down repeats them)
    tasks = [{"speed_rad_s": s} for s in unique]

    def report(p):
        if progress:
            progress(p.done + p.failed, p.total, p.last["params"]["speed_rad_s"], p.last["status"])

    folder = results_path if results_path is not None else tempfile.mkdtemp(prefix="rotorgen-bifurcation-")
    result = sw.sweep(tasks, runner, folder, scheduler=scheduler, workers=max(1, workers), progress=report)
    for k, j in enumerate(order):
        i = unique.index(float(speeds[j]))
        r = result.records[i]
        if r is None:
            continue  # "not run" (interrupted)
        if r["status"] == "failed":
            out[k] = (np.zeros(0), np.nan, "failed", r["error"], None, None, r["wall_time_s"])
            continue
        arrays, v = result.arrays(i), r["values"]
        out[k] = (arrays["samples"], v["period_s"], v["status"], v["message"], arrays.get("q_end"), arrays.get("qd_end"),
                  r["wall_time_s"])
    if result.interrupted:
        raise KeyboardInterrupt


def distinct_points(samples, tol):
    """Number of clusters of ``samples`` (1-D), points closer than ``tol`` to a neighbour counting as one."""
    x = np.sort(np.asarray(samples, float)[np.isfinite(samples)])
    return int(len(x) and 1 + np.count_nonzero(np.diff(x) > tol))


def save_bifurcation(result: BifurcationDiagram, path):
    """The diagram as netCDF: samples padded with NaN to (point, sample), ``n_samples`` per point, status codes;
    the attribute ``interrupted`` 1 for the finished part of an interrupted sweep."""
    from rotorgen.runtime.present.results import write_netcdf

    counts = np.array([len(s) for s in result.samples], np.int32)
    width = int(counts.max(initial=0))
    padded = np.full((len(result.values), width), np.nan)
    for k, s in enumerate(result.samples):
        padded[k, : len(s)] = s
    unit = "rad" if result.dof.startswith("theta") else "m"
    variables = {
        "value": (("point",), result.values, {"units": result.unit, "long_name": result.parameter}),
        "direction": (("point",), result.direction, {"long_name": "+1 upward sweep, -1 downward"}),
        "speed": (("point",), result.speeds, {"units": "rad/s"}),
        "samples": (("point", "sample"), padded, {"units": unit, "long_name": f"{result.dof} at node {result.node}, once per sampling period",
                                                  "_FillValue": np.nan}),
        "n_samples": (("point",), counts, {}),
        "period": (("point",), result.periods, {"units": "s", "long_name": f"sampling period ({result.sampling})"}),
        "status": (("point",), np.array([STATUSES.index(s) for s in result.status], np.int32),
                   {"flag_values": np.arange(len(STATUSES), dtype=np.int32), "flag_meanings": " ".join(s.replace(" ", "_") for s in STATUSES)}),
        "q_end": (("point", "dof"), result.q_end, {"units": "m or rad"}),
        "qd_end": (("point", "dof"), result.qd_end, {"units": "m/s or rad/s"}),
        "wall_time": (("point",), result.wall_time, {"units": "s"}),
    }
    attrs = {"parameter": result.parameter, "node": result.node, "dof": result.dof, "sampling": result.sampling,
             "t_end": result.t_end, "h": result.h, "skip": result.skip, "scheme": result.scheme,
             "continuation": int(result.continuation), "interrupted": int(result.interrupted), "messages": json.dumps(list(result.messages), ensure_ascii=False)}
    write_netcdf(path, "bifurcation", result.rotor, {"point": len(result.values), "sample": width, "dof": result.q_end.shape[1]},
                 variables, attrs)


def bifurcation_plot(result: BifurcationDiagram, path=None):
    """The samples against the parameter (speed in rpm), upward sweep dark, downward orange; points that did
    not complete marked at the bottom.  Returns the Figure; saves it to ``path`` if given."""
    from rotorgen.runtime.present.plots import new_figure, save_figure, style_axes

    fig = new_figure()
    ax = fig.add_subplot()
    speed = result.parameter == "speed"
    x_all = result.values * RPM_PER_RAD_S if speed else result.values
    scale, label = (1.0, "rad") if result.dof.startswith("theta") else (1e6, "µm")
    for sign, color, name in ((1, "#222222", "sweep up"), (-1, "#d9711c", "sweep down")):
        xs = [np.full(len(s), x) for s, x, d in zip(result.samples, x_all, result.direction) if d == sign]
        ys = [s for s, d in zip(result.samples, result.direction) if d == sign]
        if xs:
            ax.plot(np.concatenate(xs), np.concatenate(ys) * scale, ".", ms=2.5, color=color, label=name, rasterized=True)
    bad = [x for x, s in zip(x_all, result.status) if s not in ("completed", "not run")]
    if bad:
        ax.plot(bad, np.full(len(bad), 0.0), "x", transform=ax.get_xaxis_transform(), color="#c62828", ms=7, clip_on=False,
                label="stopped or failed")
    ax.set_xlabel("speed (rpm)" if speed else f"{result.parameter}" + (f" ({result.unit})" if result.unit else ""))
    ax.set_ylabel(f"{result.dof} at node {result.node} ({label})")
    every = {"revolution": "once per revolution", "ball_pass": "once per ball pass"}.get(result.sampling, "once per period")
    ax.set_title(f"{result.rotor.name}: bifurcation diagram, samples {every}")
    style_axes(ax, rpm_axis=speed)
    if len(set(result.direction)) > 1 or bad:
        ax.legend(loc="best", fontsize="small")
    save_figure(fig, path)
    return fig


# -- command line -----------------------------------------------------------------------------------------------


def add_bifurcation(parser):
    """Options of ``rotorgen bifurcation``."""
    from rotorgen.runtime.cli import options
    from rotorgen.runtime.cli.commands import add_common

    add_common(parser)
    parser.add_argument("--min-rpm", type=options.positive_speed_rpm, default=1000.0, help="lowest speed (rpm), default 1000")
    parser.add_argument("--max-rpm", type=options.positive_speed_rpm, default=30000.0, help="highest speed (rpm), default 30000")
    parser.add_argument("--points", type=options.points, default=30, help="number of speeds (default 30)")
    parser.add_argument("--t-end", type=options.positive_float, default=1.0, help="simulated time per speed (s), default 1")
    parser.add_argument("--step", type=options.positive_float, default=1e-4, help="time step h (s), default 1e-4")
    parser.add_argument("--skip", type=options.fraction, default=0.5,
                        help="fraction of each run discarded as start-up (0 to below 1, default 0.5)")
    parser.add_argument("--node", type=options.nonnegative_int, default=None, help="sampled node (default: the last disc's)")
    parser.add_argument("--dof", choices=DOF_NAMES, default="v", help="sampled coordinate (default v)")
    parser.add_argument("--sampling", choices=SAMPLINGS, default="revolution", help="sample once per revolution (default) or per ball pass")
    parser.add_argument("--scheme", choices=integrate.SCHEMES, default="newmark", help="integrator (default newmark)")
    parser.add_argument("--down", action="store_true", help="sweep back down as well (hysteresis)")
    parser.add_argument("--independent", action="store_true",
                        help="start every speed from the equilibrium instead of the previous end state, on --workers processes")
    parser.add_argument("--workers", type=options.positive_int, default=2, help="processes for --independent (default 2)")
    parser.set_defaults(check_options=check_bifurcation)


def check_bifurcation(args):
    """bifurcation: --min-rpm <= --max-rpm, one speed where they are equal, a step within each run."""
    from rotorgen.runtime.cli import options

    options.ordered(args, "min_rpm", "max_rpm")
    if args.min_rpm == args.max_rpm and args.points > 1:
        raise OptionError(f"--points {args.points} between equal --min-rpm and --max-rpm {args.min_rpm:g}: allowed --points 1")
    options.step_within(args)


class _PointProgress:
    """Progress on stderr: points done, the last one's status, elapsed and estimated remaining time."""

    def __init__(self):
        self.start = time.perf_counter()

    def __call__(self, done, total, value, status):
        now = time.perf_counter() - self.start
        print(f"bifurcation: point {done} of {total} ({value * RPM_PER_RAD_S:.0f} rpm) {status}, {now:.1f} s elapsed, "
              f"about {now / done * (total - done):.1f} s left", file=sys.stderr, flush=True)


def bifurcation_command(args):
    """``rotorgen bifurcation``: the speed sweep of the model, results file, plot and summary."""
    from rotorgen.runtime.cli.commands import Job, history_fits, node_option

    job = Job(args)
    history_fits(job.rotor, args.t_end, args.step)
    node = node_option(job.rotor, args.node, job.rotor.discs[-1].node if job.rotor.discs else 0)
    if args.sampling == "ball_pass":
        sampling_period(job.rotor, 1.0, args.sampling)  # a rotor without ball bearings fails here, not at every point
    speeds = np.linspace(args.min_rpm, args.max_rpm, args.points) / RPM_PER_RAD_S
    result = speed_sweep(job.rotor, speeds, node, args.dof, t_end=args.t_end, h=args.step, skip=args.skip,
                         sampling=args.sampling, scheme=integrate.Scheme(args.scheme), continuation=not args.independent,
                         down=args.down, workers=args.workers, progress=_PointProgress())
    save_bifurcation(result, job.file("bifurcation.nc"))
    job.plot("bifurcation.png", "bifurcation_plot", result, module="rotorgen.runtime.studies.bifurcation_diagram")
    summary = [{"speed_rpm": float(s * RPM_PER_RAD_S), "direction": int(d), "status": st, "n_samples": len(x),
                "spread_m": float(np.ptp(x)) if len(x) else None, "message": m}
               for s, d, st, x, m in zip(result.speeds, result.direction, result.status, result.samples, result.messages)]
    job.summary["bifurcation"] = {"node": node, "dof": args.dof, "sampling": args.sampling,
                                  "interrupted": result.interrupted, "points": summary}
    lines = [f"bifurcation diagram, {args.dof} at node {node}, {len(result.values)} runs of {args.t_end:g} s "
             f"({'continued' if result.continuation else 'independent'}), samples {args.sampling}:"]
    lines += [f"  {p['speed_rpm']:9.0f} rpm {'up  ' if p['direction'] > 0 else 'down'} {p['status']:10s} "
              f"{p['n_samples']:4d} samples" + (f", spread {p['spread_m'] * 1e6:.3f} um" if p["spread_m"] is not None else "")
              + (f"  {p['message']}" if p["message"] else "") for p in summary]
    job.finish(lines)
    if result.interrupted:
        done = result.finished()
        where = f" at {result.speeds[done[-1]] * RPM_PER_RAD_S:,.0f} rpm" if done else ""
        return say_kept(args.command, f"interrupted ({result.interrupted_by}){where} after {len(done)} of "
                                      f"{len(result.values)} points", job.summary["files"])
    return 0 if all(s == "completed" for s in result.status) else 1
