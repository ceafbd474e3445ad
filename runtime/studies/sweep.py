"""Parameter studies at scale: many independent analyses on local cores or a Dask cluster, resumable.

One API, :func:`sweep`, runs ``run_one(params, cache) -> dict`` for every parameter dict of ``tasks``:

- ``workers=1`` and no scheduler: one after the other in this process;
- ``workers=N``: on a :class:`distributed.LocalCluster` of N single-threaded worker processes;
- ``scheduler="tcp://host:8786"`` (or a :class:`distributed.Client`): on that existing Dask cluster
  (its workers must be able to import rotorgen and ``run_one``).

Each worker owns one :class:`WorkerCache` (a Dask worker plugin; in the serial case the sweep's own):
``cache.system(rotor)`` builds a model's CasADi System once per worker, keyed by the SHA-256 of its
TOML, so tasks on the same model do not rebuild it.  Code compiled to C is cached on disk by content
hash (:mod:`rotorgen.runtime.compile`), so a function a worker has once compiled is loaded, not
compiled again, by every later task and worker on the machine (and by a resumed sweep); a runner with a
``prepare`` (:class:`~rotorgen.runtime.studies.tasks.TransientPoint`) compiles its step once, before the workers
start (:mod:`rotorgen.runtime.studies.shared_step`).  On a cluster the points start dearest first where the runner
estimates their ``cost``: the last to start, which no other point can balance, are then the short ones.

The results folder (:mod:`rotorgen.runtime.studies.folder`) is ``results_path``: a header ``sweep.json``, one
line per finished point in ``index.jsonl``, each point's NumPy arrays in ``points/<key>.npz``.  A damaged folder
heals on resume.

The key of a point names it in the folder (the SHA-256 of its parameters).  Running the same sweep again
into the same folder (after Ctrl-C, a killed worker or a lost node) skips every point the index
has as "done" and runs the rest; failed points are run again only with ``retry_failed=True``.  A
point whose ``run_one`` raises is recorded as "failed" with the exception's message and traceback;
the other points go on.

The task types (``run_one``) of ``rotorgen sweep``, Campbell grids and bifurcation diagrams are in
:mod:`rotorgen.runtime.studies.tasks`; any other study is a ``run_one`` of its own.

>>> import tempfile
>>> def square(params, cache):
...     return {"y": params["x"] ** 2}
>>> result = sweep([{"x": 1.0}, {"x": 2.0}], square, tempfile.mkdtemp(), workers=1)
>>> result.values("y").tolist(), result.status
([1.0, 4.0], ('done', 'done'))
"""

import hashlib
import json
import os
import socket
import time
import traceback
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rotorgen.runtime.errors import SweepError
from rotorgen.runtime.model.toml_io import to_toml
from rotorgen.runtime.present.results import to_jsonable
from rotorgen.runtime.studies.folder import ResultsFolder, read_index, task_key
from rotorgen.runtime.system.system import System

STATUSES = ("done", "failed", "not run")
PLUGIN_NAME = "rotorgen-sweep-cache"


# -- the cache each worker owns ------------------------------------------------------------------------


class WorkerCache:
    """Objects a worker builds once and reuses across its tasks (least recently used dropped first).

    ``get(key, build)`` returns the object stored under ``key``, calling ``build()`` the first time;
    ``system(rotor)`` is the CasADi System of ``rotor`` keyed by the SHA-256 of its TOML;
    ``builds`` counts the objects built (for tests and reports); ``max_items`` bounds the memory
    (a Monte Carlo draw is a model of its own, and its System is one entry).
    """

    def __init__(self, max_items=16):
        self.items, self.max_items, self.builds = OrderedDict(), max_items, 0

    def get(self, key, build):
        """The object stored under ``key``, calling ``build()`` the first time.

        Parameters
        ----------
        key : hashable
        build : callable
            ``build()`` makes the object; counted in ``builds``.

        Returns
        -------
        object
        """
        if key in self.items:
            self.items.move_to_end(key)
            return self.items[key]
        value = build()
        self.builds += 1
        self.items[key] = value
        while len(self.items) > self.max_items:
            self.items.popitem(last=False)
        return value

    def system(self, rotor):
        """The CasADi System of ``rotor``, keyed by the SHA-256 of its TOML.

        Parameters
        ----------
        rotor : Rotor

        Returns
        -------
        System
        """
        digest = hashlib.sha256(to_toml(rotor).encode()).hexdigest()
        return self.get(("system", digest), lambda: System(rotor))


def _worker_plugin():
    import distributed

    class CachePlugin(distributed.WorkerPlugin):
        """Gives each Dask worker its own WorkerCache, alive as long as the worker."""

        name = PLUGIN_NAME

        def setup(self, worker):
            self.cache = WorkerCache()

    return CachePlugin()


def _execute(run_one, params, cache=None):
    """One point, on whichever worker runs it: a record with its results or its error (never raises but on
    KeyboardInterrupt, which stops the sweep)."""
    where = f"{socket.gethostname()}:{os.getpid()}"
    if cache is None:
        import distributed

        worker = distributed.get_worker()
        cache, where = worker.plugins[PLUGIN_NAME].cache, worker.address
    clock = time.perf_counter()
    try:
        out = run_one(params, cache)
        if not isinstance(out, dict):
            raise SweepError(f"run_one returned {type(out).__name__}; it must return a dict of name -> value")
        values = {k: v for k, v in out.items() if not isinstance(v, np.ndarray)}
        arrays = {k: v for k, v in out.items() if isinstance(v, np.ndarray)}
        return {"status": "done", "values": to_jsonable(values), "arrays": arrays, "error": "", "traceback": "",
                "wall_time_s": time.perf_counter() - clock, "worker": where}
    except Exception as exc:  # recorded with the point, not dropped: the other points go on
        return _failure(exc, time.perf_counter() - clock, where)


def _failure(exc, wall_time, where):
    return {"status": "failed", "values": {}, "arrays": {}, "error": f"{type(exc).__name__}: {exc}",
            "traceback": "".join(traceback.format_exception(type(exc), exc, exc.__traceback__, limit=-4)),
            "wall_time_s": wall_time, "worker": where}


def describe(run_one):
    """What identifies the runner in ``sweep.json``: ``run_one.describe()`` if it has one, else its qualified name.

    Parameters
    ----------
    run_one : callable
        the sweep's runner.

    Returns
    -------
    object
        ``run_one.describe()`` as JSON-friendly values, or the text "<module>.<qualified name>".
    """
    if hasattr(run_one, "describe"):
        return to_jsonable(run_one.describe())
    return f"{getattr(run_one, '__module__', '?')}.{getattr(run_one, '__qualname__', type(run_one).__qualname__)}"


# -- the result ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepResult:
    """The points of a sweep, in task order.

    Attributes
    ----------
    path : the results folder
    tasks : the parameter dicts, as run (canonical JSON values)
    keys : each point's key (file names in the folder)
    status : per point, one of STATUSES
    records : per point, its index record (dict) or None where not run
    interrupted : True when the sweep stopped before every point had run (Ctrl-C)
    wall_time : seconds of this call
    """

    path: Path
    tasks: tuple
    keys: tuple
    status: tuple
    records: tuple
    interrupted: bool
    wall_time: float

    def values(self, name):
        """Result ``name`` of every point as an array (NaN where the point has none, or the index has null).

        Parameters
        ----------
        name : str
            a value the runner returned.

        Returns
        -------
        ndarray of shape (n_points,)
            NaN also where the point is not done.
        """
        return np.array([_nan_for_null(r["values"].get(name)) if r and r["status"] == "done" else np.nan
                         for r in self.records])

    def arrays(self, k):
        """{name: array} of point ``k`` (empty when it has none).

        Parameters
        ----------
        k : int
            the point's index in task order.

        Returns
        -------
        dict
            {name: ndarray}, read from the point's file in the folder.
        """
        r = self.records[k]
        if not r or not r["arrays"]:
            return {}
        with np.load(self.path / r["arrays"]) as data:
            return dict(data)

    @property
    def errors(self):
        """{task index: (error message, traceback)} of the failed points."""
        return {k: (r["error"], r["traceback"]) for k, r in enumerate(self.records) if r and r["status"] == "failed"}


def _nan_for_null(value):
    if isinstance(value, list):
        return [_nan_for_null(v) for v in value]
    return np.nan if value is None else value


@dataclass(frozen=True)
class SweepProgress:
    """What a progress callback receives after each point: counts over the whole sweep, ``skipped`` of them
    found finished in the folder, seconds elapsed in this call, estimated seconds left (NaN before the first
    point of this call) and the record of the point just finished."""

    done: int
    failed: int
    remaining: int
    total: int
    skipped: int
    elapsed_s: float
    eta_s: float
    last: dict = field(repr=False)


# -- the sweep -----------------------------------------------------------------------------------------


def _canonical(tasks):
    out = []
    for k, params in enumerate(tasks):
        if not isinstance(params, dict):
            raise SweepError(f"tasks[{k}] = {params!r}: each task must be a dict of parameter name -> value")
        try:
            canon = json.loads(json.dumps(to_jsonable(params), allow_nan=False))
        except (TypeError, ValueError) as exc:
            raise SweepError(f"tasks[{k}] = {params!r}: parameters must be JSON values (finite numbers, strings, lists): "
                             f"{exc}") from None
        out.append(canon)
    keys = [task_key(p) for p in out]
    if len(set(keys)) != len(keys):
        seen = {}
        for k, key in enumerate(keys):
            if key in seen:
                raise SweepError(f"tasks[{k}] = {out[k]!r} repeats tasks[{seen[key]}]; each point must be distinct")
            seen[key] = k
    return out, keys


def sweep(tasks, run_one, results_path, scheduler=None, workers=2, progress=None, retry_failed=False) -> SweepResult:
    """Run ``run_one(params, cache) -> dict`` for each dict of ``tasks``, streaming into ``results_path``.

    Ctrl-C stops the sweep, keeps every finished point and returns (``interrupted=True``).

    Parameters
    ----------
    tasks : list of dict
        parameter dicts (JSON values), distinct.
    run_one : callable
        picklable, ``(params, WorkerCache) -> {name: value}``; NumPy arrays go to the point's ``.npz``, everything
        else to its index line.  An optional ``run_one.describe()`` identifies it in the folder, an optional
        ``run_one.check(tasks)`` refuses bad tasks (raising :class:`SweepError`) before any runs, an optional
        ``run_one.prepare(tasks, cache)`` returns the runner to use for the points still to run, prepared here once
        for all of them (e.g. its step compiled: :mod:`rotorgen.runtime.studies.shared_step`), and an optional
        ``run_one.cost(params)`` (a relative estimate) makes the workers take the dearest points first.
    results_path : str or Path
        the results folder (:mod:`rotorgen.runtime.studies.folder`); points it has as done are not run again, nor
        failed ones unless ``retry_failed``.
    scheduler : str or distributed.Client, optional
        an existing Dask scheduler ("tcp://host:8786"); without one, ``workers`` local processes (a LocalCluster)
        or, for ``workers=1``, this process.
    workers : int
        local worker processes without ``scheduler``.
    progress : callable, optional
        ``progress(SweepProgress)`` after each point.
    retry_failed : bool
        run again the points the folder has as failed.

    Returns
    -------
    SweepResult
        every task's status and record, in task order.
    """
    start = time.perf_counter()
    tasks, keys = _canonical(tasks)
    if hasattr(run_one, "check"):
        run_one.check(tasks)  # e.g. every parameter path names a value of the model, before any point runs
    if scheduler is None and not (isinstance(workers, int) and workers >= 1):
        raise SweepError(f"workers = {workers!r}: need a whole number >= 1")
    folder = ResultsFolder(results_path, describe(run_one), len(tasks))
    records = read_index(folder.path)
    finished = {key for key, r in records.items() if r["status"] == "done" or (r["status"] == "failed" and not retry_failed)}
    pending = [k for k, key in enumerate(keys) if key not in finished]
    counts = {"done": 0, "failed": 0}
    for key in keys:
        if key in finished:
            counts[records[key]["status"]] += 1
    skipped = len(tasks) - len(pending)
    ran, running = 0, []

    def begin():
        """The points start running now (the rate of the time-left estimate leaves the cluster's start-up out)."""
        running.append(time.perf_counter())

    def record(k, result):
        nonlocal ran
        records[keys[k]] = folder.append(keys[k], tasks[k], result)
        counts[result["status"]] += 1
        ran += 1
        if progress:
            now = time.perf_counter()
            left = len(tasks) - counts["done"] - counts["failed"]
            progress(SweepProgress(counts["done"], counts["failed"], left, len(tasks), skipped, now - start,
                                   (now - running[0]) / ran * left, records[keys[k]]))

    interrupted = False
    try:
        if pending:
            _run(run_one, tasks, pending, scheduler, workers, begin, record)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        folder.close()
    status = tuple(records[key]["status"] if key in records else "not run" for key in keys)
    return SweepResult(folder.path, tuple(tasks), tuple(keys), status, tuple(records.get(key) for key in keys),
                       interrupted or "not run" in status, time.perf_counter() - start)


def _run(run_one, tasks, pending, scheduler, workers, begin, record):
    """The points ``pending`` (indices into ``tasks``): the runner prepared once, then here or on the cluster."""
    cache = WorkerCache()  # the serial sweep's; else what prepare() builds here
    if hasattr(run_one, "prepare"):
        run_one = run_one.prepare([tasks[k] for k in pending], cache)
    if scheduler is None and workers == 1:
        begin()
        for k in pending:
            record(k, _execute(run_one, tasks[k], cache))
        return
    if hasattr(run_one, "cost"):  # the dearest first, so that the last points to start are the short ones
        pending = sorted(pending, key=lambda k: -run_one.cost(tasks[k]))
    _distributed(run_one, tasks, pending, scheduler, workers, begin, record)


def local_cluster(workers):
    """The LocalCluster of a sweep without scheduler: ``workers`` processes of one thread each (CasADi's code and
    NumPy's BLAS each get a core), no dashboard and so no statistical profiler in the workers (it samples every
    thread's stack every 10 ms, which took 5-10 % of a core beside each point's thread, on the points' cores:
    benchmarks/RESULTS_sweep.md).

    Parameters
    ----------
    workers : int
        worker processes.

    Returns
    -------
    distributed.LocalCluster
    """
    import dask
    import distributed

    with dask.config.set({"distributed.worker.profile.enabled": False}):  # read by the workers as they start
        return distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)


def _distributed(run_one, tasks, pending, scheduler, workers, begin, record):
    import distributed

    cluster = None
    if isinstance(scheduler, distributed.Client):
        client, own_client = scheduler, False
    else:
        if scheduler is None:
            cluster = local_cluster(workers)
        try:
            client = distributed.Client(cluster if cluster is not None else scheduler, timeout="30s")
        except (OSError, TimeoutError) as exc:
            if cluster is not None:
                cluster.close()
            raise SweepError(f"scheduler {scheduler!r}: cannot connect ({exc}); give the address of a running "
                             "Dask scheduler, e.g. tcp://host:8786") from None
        own_client = True
    futures = {}
    try:
        client.register_plugin(_worker_plugin())
        runner = client.scatter(run_one, broadcast=True, hash=False)  # sent once, not with every task
        futures = {client.submit(_execute, runner, tasks[k], pure=False, priority=len(pending) - rank): k
                   for rank, k in enumerate(pending)}  # in the order of pending
        begin()
        killed = []
        for future in distributed.as_completed(futures):
            k = futures.pop(future)
            try:
                result = future.result()
            except Exception as exc:  # the worker died running it (distributed.KilledWorker) or the task was lost
                if type(exc).__name__ == "KilledWorker":
                    killed.append(k)  # it may only have been on the worker another point killed
                    continue
                result = _failure(exc, float("nan"), "")
            record(k, result)
        # A dying worker takes every task it holds with it.  Each such point runs again alone: the one that kills
        # its worker dies again and is recorded as failed, the others complete.
        for k in killed:
            future = client.submit(_execute, run_one, tasks[k], pure=False)  # the scattered copy may have died too
            futures = {future: k}
            try:
                result = future.result()
            except Exception as exc:
                result = _failure(exc, float("nan"), "")
            futures = {}
            record(k, result)
    finally:
        if futures:
            client.cancel(list(futures))
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()
