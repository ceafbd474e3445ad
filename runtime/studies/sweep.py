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
compiled again, by every later task and worker on the machine (and by a resumed sweep).

The results folder
------------------
``results_path`` is a folder; the sweep's one results file is its ``index.jsonl``:

- ``sweep.json``: the format, the runner's description (``run_one.describe()`` or its qualified
  name) and the number of tasks; a resume with a different runner is refused (:class:`SweepError`).
- ``index.jsonl``: one JSON line per finished point, appended (and flushed to disk) as it finishes:
  ``{"key", "params", "status": "done" | "failed", "values": {...}, "arrays": file or null,
  "error", "traceback", "wall_time_s", "worker"}``.  ``values`` holds the results that are not
  NumPy arrays; a later line for a key supersedes an earlier one.  Lines are strict JSON: a number
  that is not finite (NaN, ±inf) is written as ``null``, and :meth:`SweepResult.values` reads
  ``null`` as NaN.
- ``points/<key>.npz``: the point's NumPy arrays, written to a temporary name and renamed before its
  index line, so the index never names a half-written file.

A damaged folder heals on resume: a line that is not a record (cut short when the process was
killed while writing it, ``null``, not an object, without one of :data:`RECORD_FIELDS`) and a
record whose point file is missing or does not load are ignored with a warning naming the line or
the file, and their points are run again.  A last line cut short is removed before anything is
appended, so that every new record stands on its own line.

The key of a point is the SHA-256 of its parameters as canonical JSON.  Running the same sweep again
into the same folder (after Ctrl-C, a killed worker or a lost node) skips every point the index
has as "done" and runs the rest; failed points are run again only with ``retry_failed=True``.  A
point whose ``run_one`` raises is recorded as "failed" with the exception's message and traceback;
the other points go on.

Runners
-------
:class:`TransientPoint` is the runner of ``rotorgen sweep``: the transient
(:func:`rotorgen.runtime.transient.integrate.run`) of a model at ``params["speed_rpm"]``, the unbalance scaled by
``params["me_scale"]`` and the ball bearings' clearance by ``params["clearance_scale"]`` (both 1 if
absent), summarised by the peak-to-peak motion at the reported nodes.  :func:`speed_tasks` and
:func:`monte_carlo_tasks` make its task lists.  :class:`CampbellPoint` is a Campbell diagram of the
model with parameters set by path (``{"bearing.0.kvv": 2e7, "disc.1.mass": 8.0}``, see
:func:`apply_changes`), over a full factorial grid from :func:`grid_tasks`.  :class:`PoincarePoint`
is one independent point of a brute-force bifurcation diagram (a transient from the start state,
sampled once per revolution or ball pass by :mod:`rotorgen.runtime.studies.bifurcation_diagram`'s own
functions), so that a diagram over many speeds runs on a Dask cluster and resumes.  Any other study
is a ``run_one`` of its own.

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
import warnings
import zipfile
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from rotorgen.runtime.errors import SweepError
from rotorgen.runtime.interrupts import raise_pending
from rotorgen.runtime.files import atomic_path, write_text
from rotorgen.runtime.present.results import strict_json, to_jsonable
from rotorgen.runtime.units import RPM_PER_RAD_S

FORMAT = "rotorgen-sweep 1"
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
        from rotorgen.runtime.model.toml_io import to_toml
        from rotorgen.runtime.system.system import System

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


# -- the results folder --------------------------------------------------------------------------------


def task_key(params):
    """The SHA-256 (first 20 hex digits) of ``params`` as canonical JSON: the point's name in the folder."""
    return hashlib.sha256(json.dumps(params, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:20]


def describe(run_one):
    """What identifies the runner in ``sweep.json``: ``run_one.describe()`` if it has one, else its qualified name."""
    if hasattr(run_one, "describe"):
        return to_jsonable(run_one.describe())
    return f"{getattr(run_one, '__module__', '?')}.{getattr(run_one, '__qualname__', type(run_one).__qualname__)}"


#: The fields of an index record that the sweep reads, and their JSON types.
RECORD_FIELDS = {"key": str, "params": dict, "status": str, "values": dict, "error": str, "traceback": str}


def read_index(path):
    """{key: record} of the finished points in the folder ``path``: the last valid line of a key wins.

    A line that is not a record (module docstring) and a record whose point file is missing or does not load
    are left out with a warning naming the line or the file; their points count as not run."""
    index = Path(path) / "index.jsonl"
    records = {}
    if not index.exists():
        return records
    with open(index, encoding="utf-8", errors="replace") as lines:
        for number, line in enumerate(lines, 1):
            if not line.strip():
                continue  # no record, and no damage
            problem = _record_problem(line)
            if problem:
                warnings.warn(f"{index} line {number}: {problem}; ignored (a point it recorded is run again)", stacklevel=2)
                continue
            record = json.loads(line)
            records[record["key"]] = record
    for key, record in list(records.items()):
        problem = _arrays_problem(Path(path), record)
        if problem:
            warnings.warn(f"{index}: point {key}: {problem}; ignored (the point is run again)", stacklevel=2)
            del records[key]
    return records


def _record_problem(line):
    """What makes ``line`` of the index no record, or None where it is one."""
    try:
        record = json.loads(line)
    except json.JSONDecodeError:
        return f"not a JSON record ({_excerpt(line)}; cut short when a process was killed while writing it?)"
    if not isinstance(record, dict):
        return f"{_excerpt(line)} is not a record (a JSON object)"
    for name, kind in RECORD_FIELDS.items():
        if not isinstance(record.get(name), kind):
            return f"the record has no {name!r} ({kind.__name__})"
    if record["status"] not in ("done", "failed"):
        return f"status {record['status']!r}; allowed: 'done', 'failed'"
    if not (record.get("arrays") is None or isinstance(record["arrays"], str)):
        return f"arrays {record['arrays']!r}; allowed: a file name or null"
    return None


def _excerpt(line, n=60):
    line = line.rstrip("\n")
    return repr(line if len(line) <= n else line[:n] + "...")


def _arrays_problem(folder, record):
    """What is wrong with the point file a record names (missing, or it does not load), or None."""
    name = record.get("arrays")
    if name is None:
        return None
    path = folder / name
    if not path.is_file():
        return f"its point file {path} is missing"
    if not zipfile.is_zipfile(path):  # NumPy would try it as a pickle
        return f"its point file {path} is not a .npz (zip) file ({path.stat().st_size} bytes)"
    try:
        with np.load(path) as data:
            for array in data.files:
                data[array]
    except Exception as exc:  # a damaged file raises whatever its first bad byte leads to (zipfile, pickle, OS errors)
        return f"its point file {path} does not load ({type(exc).__name__}: {exc})"
    return None


class _Folder:
    """The results folder of one sweep; this process is its only writer."""

    def __init__(self, path, runner, n_tasks):
        self.path = Path(path)
        (self.path / "points").mkdir(parents=True, exist_ok=True)
        header = self.path / "sweep.json"
        if header.exists():
            _check_header(header, runner)
        write_text(header, json.dumps({"format": FORMAT, "runner": runner, "n_tasks": n_tasks}, indent=2) + "\n")
        self.index = open(_heal_tail(self.path / "index.jsonl"), "a", encoding="utf-8")

    def append(self, key, params, record):
        """Write the point's arrays and its index line (flushed to disk); the record as the index now reads it."""
        arrays = record.pop("arrays")
        record["arrays"] = None
        if arrays:
            name = f"points/{key}.npz"
            with atomic_path(self.path / name) as partial, open(partial, "wb") as file:
                np.savez(file, **arrays)
            record["arrays"] = name
        line = json.dumps(strict_json({"key": key, "params": params, **record}), ensure_ascii=False, allow_nan=False)
        self.index.write(line + "\n")
        self.index.flush()
        os.fsync(self.index.fileno())
        return json.loads(line)

    def close(self):
        self.index.close()


def _check_header(header, runner):
    """Refuse a folder whose ``sweep.json`` is not this sweep's (SweepError naming what differs)."""
    try:
        old = json.loads(header.read_text(encoding="utf-8"))
        problem = None if isinstance(old, dict) else f"not a JSON object: {_excerpt(json.dumps(old))}"
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        problem = f"not JSON: {exc}"
    if problem:
        raise SweepError(f"results folder {header.parent}: {header.name} is not a sweep's header ({problem}); use another "
                         f"folder (--out), or delete {header} to resume this folder with the present settings")
    before = old.get("runner")
    if old.get("format") != FORMAT or before != runner:
        if isinstance(before, dict) and isinstance(runner, dict):
            changed = sorted(k for k in before.keys() | runner.keys() if before.get(k) != runner.get(k))
            what = ", ".join(f"{k} {before.get(k)!r} there, {runner.get(k)!r} now" for k in changed)
        else:
            what = f"runner {before!r} there, {runner!r} now"
        raise SweepError(f"results folder {header.parent} holds another sweep ({what}); resume it with the same "
                         "settings, or use another folder (--out)")


def _heal_tail(index):
    """``index`` with a last line that was cut short (no newline, not JSON) removed, and a newline after a last
    record that lacks one, so that the next record appended stands on its own line.  Returns ``index``."""
    if not index.exists():
        return index
    with open(index, "rb+") as file:
        data = file.read()
        if not data or data.endswith(b"\n"):
            return index
        start = data.rfind(b"\n") + 1
        try:
            json.loads(data[start:])
            file.write(b"\n")
        except ValueError:  # JSONDecodeError or UnicodeDecodeError: the line was being written when the process died
            number = data.count(b"\n") + 1
            warnings.warn(f"{index} line {number}: cut short ({_excerpt(data[start:].decode('utf-8', 'replace'))}); "
                          "removed (a point it recorded is run again)", stacklevel=3)
            file.truncate(start)
        file.flush()
        os.fsync(file.fileno())
    return index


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
        """Result ``name`` of every point as an array (NaN where the point has none, or the index has null)."""
        return np.array([_nan_for_null(r["values"].get(name)) if r and r["status"] == "done" else np.nan
                         for r in self.records])

    def arrays(self, k):
        """{name: array} of point ``k`` (empty when it has none)."""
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

    ``tasks``: list of parameter dicts (JSON values; distinct).  ``run_one``: a picklable callable of
    (params, :class:`WorkerCache`) returning {name: value}; NumPy arrays go to the point's ``.npz``,
    everything else to its index line; an optional ``run_one.describe()`` identifies it in the folder, and
    an optional ``run_one.check(tasks)`` refuses bad tasks (raising :class:`SweepError`) before any runs.
    ``results_path``: the results folder (module docstring); points it has as done are not run again,
    nor failed ones unless ``retry_failed``.  ``scheduler``: address of an existing Dask scheduler
    ("tcp://host:8786") or a ``distributed.Client``; without one, ``workers`` local processes (a
    LocalCluster) or, for ``workers=1``, this process.  ``progress(SweepProgress)`` after each point.

    Ctrl-C stops the sweep, keeps every finished point and returns (``interrupted=True``).
    """
    start = time.perf_counter()
    tasks, keys = _canonical(tasks)
    if hasattr(run_one, "check"):
        run_one.check(tasks)  # e.g. every parameter path names a value of the model, before any point runs
    if scheduler is None and not (isinstance(workers, int) and workers >= 1):
        raise SweepError(f"workers = {workers!r}: need a whole number >= 1")
    folder = _Folder(results_path, describe(run_one), len(tasks))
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
        if pending and scheduler is None and workers == 1:
            cache = WorkerCache()
            begin()
            for k in pending:
                record(k, _execute(run_one, tasks[k], cache))
        elif pending:
            _distributed(run_one, tasks, pending, scheduler, workers, begin, record)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        folder.close()
    status = tuple(records[key]["status"] if key in records else "not run" for key in keys)
    return SweepResult(folder.path, tuple(tasks), tuple(keys), status, tuple(records.get(key) for key in keys),
                       interrupted or "not run" in status, time.perf_counter() - start)


def _distributed(run_one, tasks, pending, scheduler, workers, begin, record):
    import distributed

    cluster = None
    if isinstance(scheduler, distributed.Client):
        client, own_client = scheduler, False
    else:
        if scheduler is None:
            # One thread per process: CasADi's compiled code and NumPy's BLAS each get a core.
            cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                               dashboard_address=None)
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
        futures = {client.submit(_execute, runner, tasks[k], pure=False): k for k in pending}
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


# -- tasks and the transient runner of ``rotorgen sweep`` ----------------------------------------------


def speed_tasks(speeds_rpm):
    """One task per speed: ``[{"speed_rpm": s}, ...]``."""
    return [{"speed_rpm": float(s)} for s in speeds_rpm]


def monte_carlo_tasks(speeds_rpm, n, seed, unbalance_spread=0.1, clearance_spread=0.1):
    """``n`` draws at each speed: unbalance me × (1 + U(−u, u)) and ball-bearing clearance × (1 + U(−c, c)),
    u = ``unbalance_spread``, c = ``clearance_spread`` (fractions), from ``numpy.random.default_rng(seed)``.

    The same draws are used at every speed (common random numbers: speeds differ by speed alone).
    """
    if not (isinstance(n, int) and n >= 1):
        raise SweepError(f"monte carlo: n = {n!r}; need a whole number of draws >= 1")
    for name, x in (("unbalance_spread", unbalance_spread), ("clearance_spread", clearance_spread)):
        if not 0 <= x < 1:
            raise SweepError(f"monte carlo: {name} = {x!r}; allowed 0 <= spread < 1 (a fraction: 0.1 is ±10 %)")
    rng = np.random.default_rng(seed)
    me = 1 + rng.uniform(-unbalance_spread, unbalance_spread, n)
    clearance = 1 + rng.uniform(-clearance_spread, clearance_spread, n)
    return [{"speed_rpm": float(s), "draw": k, "seed": seed, "me_scale": float(me[k]), "clearance_scale": float(clearance[k])}
            for s in speeds_rpm for k in range(n)]


def perturbed(rotor, me_scale=1.0, clearance_scale=1.0):
    """``rotor`` with every unbalance's me times ``me_scale`` and every ball bearing's clearance times
    ``clearance_scale`` (its TOML source dropped: it no longer describes the model)."""
    from rotorgen.runtime.forces.ball_bearing import BallBearing

    if clearance_scale != 1.0 and not any(isinstance(b, BallBearing) for b in rotor.bearings):
        raise SweepError(f"clearance_scale = {clearance_scale}: rotor {rotor.name!r} has no ball bearing whose clearance "
                         "could vary; set the clearance spread to 0")
    return replace(
        rotor, source="",
        unbalances=tuple(replace(u, me=u.me * me_scale) for u in rotor.unbalances),
        bearings=tuple(replace(b, clearance=b.clearance * clearance_scale) if isinstance(b, BallBearing) else b
                       for b in rotor.bearings),
    )


@dataclass(frozen=True)
class TransientPoint:
    """The transient of a model at one speed, summarised: the runner of ``rotorgen sweep``.

    ``model_toml`` the model's TOML text; ``t_end`` (s), ``h`` (s), ``scheme`` and ``alpha`` as
    :func:`rotorgen.runtime.transient.integrate.run`; ``start`` "equilibrium" (static, under gravity) or "rest";
    ``compile`` True, False or "auto" (C for runs of more than
    :data:`rotorgen.runtime.studies.bifurcation_diagram.COMPILE_MIN_STEPS` steps); ``nodes`` the reported nodes
    (default: the discs'); ``skip`` the fraction of the run left out of the peak-to-peak;
    ``allow_python_elements`` as :func:`rotorgen.runtime.model.toml_io.loads` (element paths in ``model_toml`` are
    read from the current folder: give them absolute, as :func:`rotorgen.runtime.model.toml_io.to_toml` writes them).

    Returns per point: ``status`` and ``message`` of the transient, ``steps``, ``worst_residual_N``,
    ``nodes``, ``peak_to_peak_v_m`` and ``peak_to_peak_w_m`` (lists, one per node), ``transient_wall_time_s``;
    arrays ``q_end`` and ``qd_end`` (the last state, m or rad and per s) and, for a completed run, the amplitude
    spectrum of v over the kept part at each node (:func:`rotorgen.runtime.transient.post.spectrum`):
    ``spectrum_hz`` (n_f,) and ``spectrum_v_m`` (n_nodes, n_f), the rows of a waterfall.
    """

    model_toml: str
    t_end: float
    h: float = 1e-4
    scheme: str = "newmark"
    alpha: float = 0.0
    start: str = "equilibrium"
    compile: object = "auto"
    nodes: tuple = ()
    skip: float = 0.5
    allow_python_elements: bool = False

    def describe(self):
        config = {k: getattr(self, k) for k in ("t_end", "h", "scheme", "alpha", "start", "compile", "nodes", "skip")}
        return {"runner": "transient", "model_sha256": hashlib.sha256(self.model_toml.encode()).hexdigest(), **config}

    def __call__(self, params, cache):
        from rotorgen.runtime.transient import integrate
        from rotorgen.runtime.studies.bifurcation_diagram import COMPILE_MIN_STEPS
        from rotorgen.runtime.model.toml_io import loads
        from rotorgen.runtime.present.reports import transient_summary

        base = cache.get(("rotor", hashlib.sha256(self.model_toml.encode()).hexdigest()),
                         lambda: loads(self.model_toml, allow_python_elements=self.allow_python_elements))
        me, clearance = params.get("me_scale", 1.0), params.get("clearance_scale", 1.0)
        rotor = base if me == 1.0 and clearance == 1.0 else perturbed(base, me, clearance)
        system = cache.system(rotor)
        speed = params["speed_rpm"] / RPM_PER_RAD_S
        q0 = system.static_equilibrium(speed) if self.start == "equilibrium" else None
        steps = int(round(self.t_end / self.h))
        compile = steps > COMPILE_MIN_STEPS if self.compile == "auto" else bool(self.compile)
        tr = integrate.run(system, integrate.Scheme(self.scheme, self.alpha), h=self.h, t_end=self.t_end, speed=speed,
                           q0=q0, compile=compile)
        if tr.status == "interrupted":  # Ctrl-C or SIGTERM in a serial sweep: the point is not finished, not recorded
            raise_pending()
            raise KeyboardInterrupt
        nodes = list(self.nodes) or sorted(d.node for d in rotor.discs) or [0]
        summary = transient_summary(tr, nodes, self.skip)
        spectra = {}
        if tr.status == "completed" and len(tr.t) * (1 - self.skip) >= 16:  # the waterfall's rows: v at each node
            from rotorgen.runtime.transient.post import spectrum

            rows = [spectrum(tr, node, "v", self.skip) for node in nodes]
            spectra = {"spectrum_hz": rows[0].frequency_hz, "spectrum_v_m": np.array([r.amplitude for r in rows])}
        return {
            "status": tr.status, "message": tr.message, "steps": tr.steps, "worst_residual_N": tr.worst_residual,
            "transient_wall_time_s": tr.wall_time, "nodes": nodes,
            "peak_to_peak_v_m": [n["peak_to_peak_v_m"] for n in summary["nodes"]],
            "peak_to_peak_w_m": [n["peak_to_peak_w_m"] for n in summary["nodes"]],
            "q_end": tr.q[-1], "qd_end": tr.qd[-1], **spectra,
        }


# -- model parameters by path, Campbell grids and Poincaré points --------------------------------------
#
# A parameter path names one value of the model's canonical TOML document (the document
# :func:`rotorgen.runtime.model.toml_io.to_toml` writes, whatever spelling the model file used), as
# dot-separated parts: a top-level table and its key ("damping.beta", "gravity.g_v"), an array of
# tables, the entry's index from 0 and its key ("bearing.0.kvv", "disc.1.mass", "shaft.2.outer_diameter"),
# or nested tables ("materials.steel.E", "shaft.0.element_parameters.P").  The path must name a value
# the document already holds (e.g. a linear bearing's kvv, kww, kvw, kwv, cvv, ...; a ball bearing's
# clearance, contact_stiffness, ...), and the new value must be of the same kind (a number for a number,
# a list for a tabulated list).  The changed document is read by the model loader, so a value it does
# not allow (a negative mass) is refused with the loader's message.  Indices count from 0: "bearing.0"
# is the loader's "[[bearing]] #1".


def _canonical_document(model_toml, allow_python_elements=False):
    from rotorgen.runtime.model.toml_io import loads

    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    from rotorgen.runtime.model.toml_io import to_toml

    return tomllib.loads(to_toml(loads(model_toml, allow_python_elements=allow_python_elements)))


def _locate_path(doc, path):
    """(container, key) of the value ``path`` names in ``doc``, or SweepError naming the path and what is allowed."""
    if not isinstance(path, str) or not path or any(not p for p in path.split(".")):
        raise SweepError(f"parameter path {path!r}: need dot-separated parts such as 'bearing.0.kvv' or 'disc.1.mass'")
    parts = path.split(".")
    node, where = doc, ""
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list) and node and all(isinstance(e, dict) for e in node):
            if not part.isdigit() or int(part) >= len(node):
                raise SweepError(f"parameter path {path!r}: '{where}' has {len(node)} entries, not {part!r}; allowed: an index "
                                 f"0..{len(node) - 1} (counted from 0)")
            key = int(part)
        elif isinstance(node, dict):
            if part not in node:
                allowed = ", ".join(sorted(map(str, node))) or "nothing"
                head = f"'{where}'" if where else "the model"
                raise SweepError(f"parameter path {path!r}: {head} has no {part!r}; allowed: {allowed}")
            key = part
        else:
            raise SweepError(f"parameter path {path!r}: '{where}' is a value ({node!r}), not a table; the path must end there")
        if last:
            if isinstance(node[key], dict) or (isinstance(node[key], list) and node[key] and isinstance(node[key][0], dict)):
                inner = node[key]
                allowed = ", ".join(sorted(map(str, inner))) if isinstance(inner, dict) else f"an index 0..{len(inner) - 1}"
                raise SweepError(f"parameter path {path!r} names a table, not a value; continue it with one of: {allowed}")
            return node, key
        node, where = node[key], f"{where}.{part}" if where else part
    raise AssertionError("unreachable")


def _kind(value):
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    return type(value).__name__


def check_paths(model_toml, paths, allow_python_elements=False):
    """Raise SweepError for the first of ``paths`` that names no value of the model (see ``apply_changes``)."""
    doc = _canonical_document(model_toml, allow_python_elements)
    for path in paths:
        _locate_path(doc, path)


def apply_changes(model_toml, changes, allow_python_elements=False):
    """The Rotor of ``model_toml`` with each value named by a parameter path set: ``{"bearing.0.kvv": 2e7}``.

    Paths are over the model's canonical TOML document (see the comment above :func:`check_paths`); a path
    that names no value, or a value of another kind, raises :class:`SweepError` naming the path and what is
    allowed; a value the model loader refuses raises its :class:`rotorgen.runtime.errors.ModelError`.
    ``allow_python_elements``: as :func:`rotorgen.runtime.model.toml_io.loads` (a Python element module is run only then).
    """
    from rotorgen.runtime.model.reader import Reader

    doc = _canonical_document(model_toml, allow_python_elements)
    for path, value in changes.items():
        container, key = _locate_path(doc, path)
        old = container[key]
        if _kind(value) != _kind(old) and not (_kind(old) == "a number" and _kind(value) == "a number"):
            raise SweepError(f"parameter path {path!r} = {value!r}: the model holds {_kind(old)} there ({old!r}); "
                             f"allowed: {_kind(old)}")
        container[key] = float(value) if isinstance(old, float) and _kind(value) == "a number" else value
    where = "the sweep's model with " + ", ".join(f"{p} = {v!r}" for p, v in changes.items()) if changes else "the sweep's model"
    return replace(Reader(where, Path.cwd(), allow_python_elements).rotor(doc), source="")


def grid_tasks(axes):
    """The full factorial grid of ``axes`` ({parameter path or name: [values]}): one task per combination,
    the last axis varying fastest, e.g. ``grid_tasks({"bearing.0.kvv": [1e7, 2e7], "disc.1.mass": [3.0, 8.0]})``
    gives 4 tasks."""
    import itertools

    if not isinstance(axes, dict) or not axes:
        raise SweepError(f"grid_tasks: need a dict of parameter -> list of values, got {axes!r}")
    for name, values in axes.items():
        if isinstance(values, (str, bytes)) or not hasattr(values, "__len__") or len(values) == 0:
            raise SweepError(f"grid_tasks: {name!r} = {values!r}; allowed: a non-empty list of values")
    names = list(axes)
    return [dict(zip(names, combo)) for combo in itertools.product(*(list(axes[n]) for n in names))]


def _model_cached(cache, model_toml, changes, allow_python_elements=False):
    """The changed Rotor, built once per worker for the same model and changes."""
    digest = hashlib.sha256(model_toml.encode()).hexdigest()
    key = ("changed-rotor", digest, json.dumps(changes, sort_keys=True))
    return cache.get(key, lambda: apply_changes(model_toml, changes, allow_python_elements))


def _merged(fixed, params, reserved=()):
    changes = dict(fixed)
    for path, value in params.items():
        if path in reserved:
            continue
        if path in changes:
            raise SweepError(f"parameter path {path!r} is both fixed by the runner ({changes[path]!r}) and swept ({value!r})")
        changes[path] = value
    return changes


@dataclass(frozen=True)
class CampbellPoint:
    """A Campbell diagram (:func:`rotorgen.runtime.linear.campbell.campbell`) of a model with parameters set by path.

    ``model_toml`` the model's TOML text; ``speeds_rpm`` the speed grid (rpm, increasing); ``n_modes``,
    ``orders`` as ``campbell``; ``changes`` parameter paths set at every point (``{}``: none).  Each task
    is a dict of parameter path -> value (module comment above :func:`check_paths`), e.g.
    ``{"bearing.0.kvv": 2e7, "disc.1.mass": 8.0}``; :func:`grid_tasks` makes a full factorial grid.
    ``sweep`` checks every task's paths before running any (``check``).

    Returns per point: arrays ``frequency_hz`` and ``damping_ratio`` (n_speeds × n_branches),
    ``speeds_rpm``; values ``critical_speeds_rpm``, ``critical_branches``, ``critical_orders``,
    ``critical_frequencies_hz``, ``critical_whirl`` (lists, in order of speed), ``branch_whirl`` and
    ``threshold_speeds_rpm`` (the stability thresholds).
    """

    model_toml: str
    speeds_rpm: tuple
    n_modes: int = 8
    orders: tuple = (1.0,)
    changes: dict = field(default_factory=dict)
    allow_python_elements: bool = False

    def describe(self):
        return {"runner": "campbell", "model_sha256": hashlib.sha256(self.model_toml.encode()).hexdigest(),
                "speeds_rpm": [float(s) for s in self.speeds_rpm], "n_modes": self.n_modes,
                "orders": [float(o) for o in self.orders], "changes": dict(self.changes)}

    def check(self, tasks):
        check_paths(self.model_toml, set(self.changes) | {p for t in tasks for p in t}, self.allow_python_elements)
        for t in tasks:
            _merged(self.changes, t)

    def __call__(self, params, cache):
        from rotorgen.runtime.system.assembly import assemble
        from rotorgen.runtime.linear.campbell import campbell

        rotor = _model_cached(cache, self.model_toml, _merged(self.changes, params), self.allow_python_elements)
        c = campbell(assemble(rotor), np.asarray(self.speeds_rpm, float) / RPM_PER_RAD_S, self.n_modes, tuple(self.orders))
        return {
            "frequency_hz": c.frequency_hz, "damping_ratio": c.damping_ratio, "speeds_rpm": c.speeds * RPM_PER_RAD_S,
            "critical_speeds_rpm": [float(x.speed * RPM_PER_RAD_S) for x in c.critical_speeds],
            "critical_branches": [x.branch for x in c.critical_speeds],
            "critical_orders": [float(x.order) for x in c.critical_speeds],
            "critical_frequencies_hz": [x.frequency_hz for x in c.critical_speeds],
            "critical_whirl": [x.whirl for x in c.critical_speeds],
            "branch_whirl": list(c.branch_whirl),
            "threshold_speeds_rpm": [float(t.speed * RPM_PER_RAD_S) for t in c.thresholds],
        }


@dataclass(frozen=True)
class PoincarePoint:
    """One independent point of a brute-force bifurcation diagram: a transient at one speed from the start
    state, sampled once per revolution or per ball pass (the sampling, the run and the start state are those
    of :mod:`rotorgen.runtime.studies.bifurcation_diagram` with ``continuation=False``, by its own functions).

    ``model_toml``; ``node``, ``dof`` the sampled coordinate; ``t_end`` (s, rounded up to whole sampling
    periods), ``h`` (s), ``skip``, ``sampling`` ("revolution" or "ball_pass"), ``scheme``, ``alpha``,
    ``start`` ("equilibrium" or "rest"), ``compile`` as ``bifurcation_diagram.sweep``; ``changes``
    parameter paths set at every point.  Each task holds the speed, ``"speed_rpm"`` or ``"speed_rad_s"``,
    and optionally parameter paths (a diagram against a model parameter: ``grid_tasks`` over a path at
    one speed).  A diagram over many speeds: ``sweep(speed_tasks(rpm), PoincarePoint(...), folder,
    scheduler=...)``, or ``bifurcation_diagram.speed_sweep(..., continuation=False, results_path=folder)``.

    Returns per point: values ``status`` ("completed" or "stopped"; a failed run is a failed point),
    ``message``, ``period_s``, ``speed_rad_s``, ``n_samples``, ``transient_wall_time_s``; arrays ``samples``
    and, for a completed run, ``q_end``, ``qd_end``.
    """

    model_toml: str
    node: int
    dof: str = "v"
    t_end: float = 1.0
    h: float = 1e-4
    skip: float = 0.5
    sampling: str = "revolution"
    scheme: str = "newmark"
    alpha: float = 0.0
    start: str = "equilibrium"
    compile: object = "auto"
    changes: dict = field(default_factory=dict)
    allow_python_elements: bool = False

    SPEEDS = ("speed_rpm", "speed_rad_s")

    def describe(self):
        config = {k: getattr(self, k) for k in ("node", "dof", "t_end", "h", "skip", "sampling", "scheme", "alpha",
                                                "start", "compile")}
        return {"runner": "poincare", "model_sha256": hashlib.sha256(self.model_toml.encode()).hexdigest(),
                **config, "changes": dict(self.changes)}

    def check(self, tasks):
        from rotorgen.runtime.studies.bifurcation_diagram import SAMPLINGS

        if self.sampling not in SAMPLINGS:
            raise SweepError(f"PoincarePoint: sampling = {self.sampling!r}; allowed: {', '.join(map(repr, SAMPLINGS))}")
        for k, t in enumerate(tasks):
            if sum(s in t for s in self.SPEEDS) != 1:
                raise SweepError(f"tasks[{k}] = {t!r}: a Poincaré point needs one of 'speed_rpm' or 'speed_rad_s'")
            _merged(self.changes, t, self.SPEEDS)
        check_paths(self.model_toml, set(self.changes) | {p for t in tasks for p in t if p not in self.SPEEDS},
                    self.allow_python_elements)

    def __call__(self, params, cache):
        from rotorgen.runtime.transient import integrate
        from rotorgen.runtime.studies.bifurcation_diagram import Options, run_point

        rotor = _model_cached(cache, self.model_toml, _merged(self.changes, params, self.SPEEDS), self.allow_python_elements)
        system = cache.system(rotor)
        speed = params["speed_rad_s"] if "speed_rad_s" in params else params["speed_rpm"] / RPM_PER_RAD_S
        opts = Options(self.node, self.dof, float(self.t_end), float(self.h), float(self.skip), self.sampling,
                       integrate.Scheme(self.scheme, self.alpha), self.start, self.compile)
        samples, period, status, message, q_end, qd_end, wall = run_point(system, speed, None, opts)
        if status == "interrupted":
            raise KeyboardInterrupt  # Ctrl-C in a serial sweep: the point is not finished, it is not recorded
        if status == "failed":
            raise SweepError(message)
        out = {"status": status, "message": message, "period_s": period, "speed_rad_s": speed,
               "n_samples": len(samples), "transient_wall_time_s": wall, "samples": np.asarray(samples, float)}
        if q_end is not None:
            out.update(q_end=np.asarray(q_end, float), qd_end=np.asarray(qd_end, float))
        return out
