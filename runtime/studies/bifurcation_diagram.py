"""Brute-force bifurcation diagrams: a parameter swept with transient runs, stroboscopic samples against it.

At each value of the parameter (the speed, or any model parameter through ``model(value) -> Rotor``) the rotor
is integrated, the start-up discarded, and one coordinate sampled once per revolution, per ball pass or per any
period (:mod:`rotorgen.runtime.studies.strobe`): one point per value for a periodic motion, a cloud for a chaotic
one.  With continuation (the default) each run starts from the previous one's end, so that a sweep up and down
shows hysteresis; independent points run in parallel, or through :func:`rotorgen.runtime.studies.sweep.sweep`
into a resumable folder.  Every point has a status and an interruption keeps the finished ones.  The choices and
their trade-offs are in docs/bifurcation-diagrams.md.
"""

import multiprocessing
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np

from rotorgen.runtime.interrupts import raise_pending, reason
from rotorgen.runtime.model.rotor import DOF_NAMES
from rotorgen.runtime.model.toml_io import to_toml
from rotorgen.runtime.studies.strobe import SAMPLINGS, Options, run_point
from rotorgen.runtime.studies.sweep import sweep as run_sweep
from rotorgen.runtime.studies.poincare_point import PoincarePoint
from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient import integrate

STATUSES = ("completed", "stopped", "failed", "interrupted", "not run")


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


def _run_in_worker(rotor, speed, opts):
    return run_point(rotor, speed, None, opts)


def speed_sweep(rotor, speeds, node, dof="v", **options) -> BifurcationDiagram:
    """Bifurcation diagram of ``rotor`` against its speed; options as :func:`sweep`.

    Parameters
    ----------
    rotor : Rotor
    speeds : array_like of float, shape (n,)
        the speeds (rad/s, > 0).
    node : int
    dof : str, optional
        with ``node`` the sampled coordinate; default "v".
    **options
        as :func:`sweep`.

    Returns
    -------
    BifurcationDiagram
    """
    speeds = np.asarray(speeds, float)
    return sweep(lambda value: rotor, speeds, speeds, node, dof, parameter="speed", unit="rad/s", **options)


def parameter_sweep(model, values, speed, node, dof="v", name="parameter", unit="", **options) -> BifurcationDiagram:
    """Bifurcation diagram against a model parameter, at constant ``speed``; options as :func:`sweep`.

    Parameters
    ----------
    model : callable
        ``model(value) -> Rotor`` for each of ``values``.
    values : array_like of float, shape (n,)
    speed : float
        the constant speed (rad/s).
    node : int
    dof : str, optional
        with ``node`` the sampled coordinate; default "v".
    name, unit : str, optional
        the parameter's name and unit, as the result gives them; default "parameter", "".
    **options
        as :func:`sweep`.

    Returns
    -------
    BifurcationDiagram
    """
    values = np.asarray(values, float)
    return sweep(model, values, np.full(len(values), float(speed)), node, dof, parameter=name, unit=unit, **options)


def sweep(model, values, speeds, node, dof="v", parameter="parameter", unit="", t_end=1.0, h=1e-4, skip=0.5,
          sampling="revolution", scheme=integrate.Scheme("newmark"), continuation=True, down=False, workers=2,
          start="equilibrium", compile="auto", progress=None, results_path=None, scheduler=None) -> BifurcationDiagram:
    """The sweep behind :func:`speed_sweep` and :func:`parameter_sweep` (docs/bifurcation-diagrams.md).

    Parameters
    ----------
    model : callable
        ``model(value) -> Rotor``.
    values, speeds : array_like of float, shape (n,)
        the parameter values and the speed (rad/s, > 0) per value.
    node : int
    dof : str, optional
        with ``node`` the sampled coordinate, one of DOF_NAMES.
    parameter, unit : str, optional
    t_end, h, skip : float, optional
        each run's length (s, rounded up to whole sampling periods); the step (s); the discarded fraction of each run.
    sampling : str or callable, optional
        "revolution", "ball_pass" or a function speed -> period (s).
    scheme : Scheme, optional
        the integrator.
    continuation, down : bool, optional
        start each run from the previous end state (else all from ``start``, "equilibrium" or "rest", on ``workers``
        processes); sweep back down as well (after the upward sweep, continued).
    start, workers, compile : optional
        see ``continuation``; ``compile`` "auto", True or False.
    progress : callable, optional
        ``progress(done, total, value, status)`` after each point.
    results_path, scheduler : optional
        independent points through :func:`rotorgen.runtime.studies.sweep.sweep` (docs/bifurcation-diagrams.md).

    Returns
    -------
    BifurcationDiagram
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
    if callable(opts.sampling):
        raise ValueError("results_path/scheduler: the sampling must be 'revolution' or 'ball_pass' (a function cannot "
                         "be named in the results folder)")
    texts = {to_toml(model(v)) for v in values}
    if len(texts) != 1:
        raise ValueError("results_path/scheduler: only a speed sweep (one model) runs through rotorgen.runtime.studies.sweep "
                         "here; for a model parameter, sweep PoincarePoint tasks with a parameter path (tasks.grid_tasks)")
    runner = PoincarePoint(texts.pop(), opts.node, opts.dof, opts.t_end, opts.h, opts.skip, opts.sampling,
                           opts.scheme.name, opts.scheme.alpha, opts.start, opts.compile)
    unique = sorted({float(speeds[j]) for j in order})  # one task per distinct speed (a sweep down repeats them)
    tasks = [{"speed_rad_s": s} for s in unique]

    def report(p):
        if progress:
            progress(p.done + p.failed, p.total, p.last["params"]["speed_rad_s"], p.last["status"])

    folder = results_path if results_path is not None else tempfile.mkdtemp(prefix="rotorgen-bifurcation-")
    result = run_sweep(tasks, runner, folder, scheduler=scheduler, workers=max(1, workers), progress=report)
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
    """Number of clusters of ``samples`` (1-D), points closer than ``tol`` to a neighbour counting as one.

    Parameters
    ----------
    samples : array_like of float, shape (n,)
        values that are not finite are left out.
    tol : float
        in the unit of ``samples``.

    Returns
    -------
    int
    """
    x = np.sort(np.asarray(samples, float)[np.isfinite(samples)])
    return int(len(x) and 1 + np.count_nonzero(np.diff(x) > tol))
