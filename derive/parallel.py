"""Element models derived side by side: each model's Lagrange step and its code in a process of its own.

A cold ``rotorgen derive`` of the four built-in elements is seconds of SymPy for each, one after the other; they
are independent, so on an idle machine with two cores two processes take about two thirds of the time of one
(benchmarks/RESULTS.md).  The workers are started by ``spawn`` (the same on every platform, and no copy of this
process's threads or SymPy cache) before this process builds the models: while it derives the shape functions that
the shaft models share, the workers import SymPy and write the files that hold no element.  Then this process and
the workers take the models from one queue, the longest first; a model goes to a worker pickled, with its
interpolation, and comes back derived, with its code.  The results are gathered in the models' order.

The text does not depend on the process that derived a model (SymPy's results do not depend on its cache or hash
seed): ``tests/derive/test_parallel.py`` compares both ways.  This module imports SymPy only in its tasks, so that
the workers can start before this process has imported it."""

import collections
import multiprocessing
import os
import pickle
import threading
from concurrent.futures import ProcessPoolExecutor


def usable_cores():
    """The number of CPU cores this process may run on (its affinity where the platform says, else all)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on every platform (macOS, Windows)
        return os.cpu_count() or 1


def idle_cores():
    """The usable cores less those the machine's other work keeps busy (its 1-minute load average, where the platform
    has one), at least 1: on a busy core another process only adds to a derivation's CPU time (a cold derive of the
    built-in elements takes about 1.5 s more CPU in two processes than in one)."""
    cores = usable_cores()
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):  # no load average (Windows), or unobtainable
        return cores
    return max(1, min(cores, round(cores - load)))


def worker_count(workers, tasks):
    """The processes for ``tasks`` independent tasks: ``workers`` if given, else one an idle core (:func:`idle_cores`);
    never more than there are tasks.  1 means: in this process.

    Parameters
    ----------
    workers : int or None
        a positive whole number, or None for the default.
    tasks : int

    Returns
    -------
    int
    """
    return max(1, min(workers if workers is not None else idle_cores(), tasks))


def derived(model, origin, data):
    """One task: the model derived and written (:func:`rotorgen.derive.emit.element_files`).

    Parameters
    ----------
    model : EnergyModel
    origin : str
        where the energies come from, for the files' headers.
    data : bool
        write the element data file too.

    Returns
    -------
    tuple of (ElementMatrices, dict of str to str)
    """
    from . import emit
    from .lagrange import derive_element

    element = derive_element(model)
    return element, emit.element_files(element, origin, data)


def support_files():
    """One task: :func:`rotorgen.derive.emit.support_files` (generated/'s files that hold no element)."""
    from . import emit

    return emit.support_files()


def _start():
    """A worker's initializer: SymPy and the derivation imported at once, while the parent builds the models."""
    from . import emit, lagrange  # noqa: F401


def picklable(models):
    """Whether ``models`` can go to a worker: a user's energies may hold objects of classes defined in the energies
    file itself, which another process cannot import."""
    try:
        pickle.dumps(models)
    except (pickle.PicklingError, TypeError, AttributeError):
        return False
    return True


class _Task:
    """A task of :class:`Workers`: ``fn(*args)``, run by a worker or by this process."""

    def __init__(self, fn, args):
        self.fn, self.args, self.finished = fn, args, threading.Event()
        self.value = self.error = None

    def run(self, pool=None):
        """Run the task here, or in ``pool`` waiting for it; its value or exception is kept for :meth:`result`."""
        try:
            self.value = self.fn(*self.args) if pool is None else pool.submit(self.fn, *self.args).result()
        except Exception as exc:  # noqa: BLE001 - the task's error (or a broken pool's), raised by result()
            self.error = exc
        finally:
            self.finished.set()

    def result(self):
        """The task's value, or raises its exception, once it has run."""
        self.finished.wait()
        if self.error is not None:
            raise self.error
        return self.value


class Workers:
    """Tasks run by ``count`` processes: this one and ``count - 1`` spawned workers, each taking the next task of
    one queue when it has none (list scheduling: queue the longest first).

    Each worker is served by a thread of this process that takes its next task, hands it to the worker and waits for
    it; this process takes tasks too, in :meth:`run`.  A context manager: on leaving it the workers finish the tasks
    they are running and exit; an exception (an error of a derivation, Ctrl-C) leaves the queued tasks unstarted.

    Parameters
    ----------
    count : int
        from :func:`worker_count`; 1: every task in this process.
    """

    def __init__(self, count):
        self.queue, self.ready, self.closed = collections.deque(), threading.Condition(), False
        self.pool, self.threads = None, []
        if count > 1:
            self.pool = ProcessPoolExecutor(count - 1, mp_context=multiprocessing.get_context("spawn"), initializer=_start)
            # The pool starts a process at a submission that finds none idle: one empty task for each starts them
            # all now, so that they import SymPy while this process builds the models.
            for _ in range(count - 1):
                self.pool.submit(_start)
            self.threads = [threading.Thread(target=self._serve, daemon=True) for _ in range(count - 1)]
            for thread in self.threads:
                thread.start()

    def _next(self, wait):
        """The next queued task, or None: with ``wait``, when closed; else when the queue is empty."""
        with self.ready:
            while wait and not self.queue and not self.closed:
                self.ready.wait()
            return self.queue.popleft() if self.queue else None

    def _serve(self):
        """A worker's thread: its tasks one after the other, until closed."""
        while (task := self._next(wait=True)) is not None:
            task.run(self.pool)

    def submit(self, fn, *args):
        """Queue ``fn(*args)`` for the first process that is free (a worker, or this one in :meth:`run`).

        Parameters
        ----------
        fn : callable
            a module-level function (a worker imports it by name).

        Returns
        -------
        _Task
            whose ``result()``, once it has run, is the value or raises the task's exception.
        """
        task = _Task(fn, args)
        with self.ready:
            self.queue.append(task)
            self.ready.notify()
        return task

    def run(self, tasks):
        """The results of ``tasks`` [(fn, args)], in their order: this process takes queued tasks (these and those
        queued before) until none is left, then waits for the workers'.

        Parameters
        ----------
        tasks : list of (callable, tuple)

        Returns
        -------
        list
        """
        mine = [self.submit(fn, *args) for fn, args in tasks]
        while (task := self._next(wait=False)) is not None:
            task.run()
            if task.error is not None:  # the first error ends the derivation, as in one process
                raise task.error
        return [task.result() for task in mine]

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback):
        with self.ready:
            if kind is not None:
                self.queue.clear()
            self.closed = True
            self.ready.notify_all()
        for thread in self.threads:
            thread.join()
        if self.pool is not None:
            self.pool.shutdown(wait=True)
        return False


def derive_all(models, origin, data, workers):
    """([ElementMatrices], [{file name: text}]) of ``models``, in their order, derived by :class:`Workers` (already
    started), those that take longest first (by their count of parameters, a guess that only orders the work), so
    that the last to finish is not a long one started last.

    Parameters
    ----------
    models : list of EnergyModel
    origin : str
    data : bool
        see :func:`derived`.
    workers : Workers

    Returns
    -------
    tuple of (list of ElementMatrices, list of dict of str to str)
    """
    order = sorted(range(len(models)), key=lambda i: -len(models[i].parameters))
    results = dict(zip(order, workers.run([(derived, (models[i], origin, data)) for i in order])))
    return [results[i][0] for i in range(len(models))], [results[i][1] for i in range(len(models))]
