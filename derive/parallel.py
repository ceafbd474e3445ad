"""Element models derived side by side: each model's Lagrange step and its code in a worker process.

A cold ``rotorgen derive`` of the four built-in elements is seconds of SymPy for each, one after the other; they
are independent, so on a machine with two cores they take about half the time in two processes (benchmarks/RESULTS.md).
The workers are started by ``spawn`` (the same on every platform, and no copy of this process's threads or SymPy
cache) before this process builds the models: while it derives the shape functions that the shaft models share,
the workers import SymPy and write the files that hold no element.  Each model goes to a worker with its
interpolation (pickled), and comes back derived with its code; the results are gathered in the models' order.

The text does not depend on the process that derived a model (SymPy's results do not depend on its cache or hash
seed): ``tests/derive/test_parallel.py`` compares both ways.  This module imports SymPy only in its tasks, so that
the workers can start before the parent has imported it.
"""

import multiprocessing
import os
import pickle
from concurrent.futures import ProcessPoolExecutor


def usable_cores():
    """The number of CPU cores this process may run on (its affinity where the platform says, else all)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on every platform (macOS, Windows)
        return os.cpu_count() or 1


def worker_count(workers, tasks):
    """The processes for ``tasks`` independent tasks: ``workers`` if given, else one a usable core; never more than
    there are tasks.  1 means: in this process.

    Parameters
    ----------
    workers : int or None
        a positive whole number, or None for the default.
    tasks : int

    Returns
    -------
    int
    """
    return max(1, min(workers if workers is not None else usable_cores(), tasks))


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


class _Done:
    """The result of a task run in this process, with a future's ``result()``."""

    def __init__(self, value):
        self.value = value

    def result(self):
        return self.value


class Workers:
    """Tasks run in ``count`` spawned worker processes, or with a count of 1 in this process (at submission).

    A context manager: on leaving it the workers finish the tasks already running and exit; the tasks not yet
    started are cancelled when an exception (an error of a derivation, Ctrl-C) leaves it.

    Parameters
    ----------
    count : int
        from :func:`worker_count`.
    """

    def __init__(self, count):
        self.pool = None
        if count > 1:
            self.pool = ProcessPoolExecutor(count, mp_context=multiprocessing.get_context("spawn"), initializer=_start)
            # The pool starts a process at a submission that finds none idle: one empty task for each starts them
            # all now, so that they import SymPy while this process builds the models.
            for _ in range(count):
                self.pool.submit(_start)

    def submit(self, fn, *args):
        """``fn(*args)`` in a worker (a future), or at once here.

        Parameters
        ----------
        fn : callable
            a module-level function (a worker imports it by name).

        Returns
        -------
        concurrent.futures.Future or _Done
            whose ``result()`` is the value, or raises the task's exception.
        """
        if self.pool is None:
            return _Done(fn(*args))
        return self.pool.submit(fn, *args)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback):
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=kind is not None)
        return False


def derive_all(models, origin, data, workers):
    """([ElementMatrices], [{file name: text}]) of ``models``, in their order, derived in :class:`Workers`
    (``workers`` as given to :func:`Workers`, already started): the models that take longest first (by their count
    of parameters, a guess that only orders the work), so that the last to finish is not a long one started last.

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
    futures = {i: workers.submit(derived, models[i], origin, data) for i in order}
    results = [futures[i].result() for i in range(len(models))]
    return [element for element, _ in results], [files for _, files in results]
