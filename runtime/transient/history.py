"""What a run keeps, and whether it fits: the history of (q, q̇, q̈) at every output_every-th step and the Newton
iterations of every step, filled block by block, and the memory check made before a run starts."""

import os

import numpy as np

from rotorgen.runtime.errors import IntegrationError

#: Share of the available memory a run's history may take: writing the results and drawing them copy parts of it.
MEMORY_SHARE = 0.5
ITERATION_TYPE = np.int32  # Newton iterations of a step, kept for every step


class History:
    """What a run keeps, filled block by block: (q, q̇, q̈) at every ``every``-th step (the steps between
    pass through one block's buffer only) and the Newton iterations of every step.

    Each row holds the velocity and acceleration of the scheme that computed it: the state itself for
    Newmark, HHT and SDIRK, Houbolt's formulas from its state's displacement history for Houbolt, and
    Newmark's for Houbolt's two starting steps."""

    def __init__(self, scheme, h, n, n_steps, every):
        self.houbolt, self.h, self.n, self.every = scheme.name == "houbolt", h, n, every
        self.rows = np.empty((n_steps // every + 1, 3 * n))
        self.iterations = np.zeros(n_steps, ITERATION_TYPE)

    def _kept(self, first, count):
        """Indices (into a run of ``count`` steps from step ``first``) of the steps kept, and the first one's row."""
        j = -first % self.every
        return np.arange(j, count, self.every), (first + j) // self.every

    def add(self, first, rows, iterations=()):
        """Keep ``rows`` (q, q̇, q̈) of the steps ``first``, ``first`` + 1, ..., and their Newton iterations.

        Parameters
        ----------
        first : int
            the number of the first step (from 1).
        rows : ndarray of shape (count, 3n)
            (q, q̇, q̈) of each step (m, rad; /s; /s²).
        iterations : array_like of int, optional
            the Newton iterations of each step; default none.

        Returns
        -------
        None
        """
        idx, row = self._kept(first, len(rows))
        self.rows[row : row + len(idx)] = rows[idx]
        self.iterations[first - 1 : first - 1 + len(iterations)] = iterations

    def add_states(self, first, states, before, iterations):
        """Keep the states X of the steps ``first``, ...: (q, q̇, q̈), but for Houbolt (q_j, q_{j−1}, q_{j−2}).

        For Houbolt the rows are given by Houbolt's formulas with q_{j−3} from the state before (``before`` for the
        first step).

        Parameters
        ----------
        first : int
            the number of the first step (from 1).
        states : ndarray of shape (count, 3n)
            the states X of the steps.
        before : ndarray of shape (3n,)
            the state before the first step.
        iterations : array_like of int
            the Newton iterations of each step.

        Returns
        -------
        None
        """
        if not self.houbolt:
            return self.add(first, states, iterations)
        n, h = self.n, self.h
        idx, row = self._kept(first, len(states))
        if len(idx):
            X = states[idx]
            q, q1, q2 = X[:, :n], X[:, n : 2 * n], X[:, 2 * n :]
            q3 = states[idx - 1, 2 * n :]
            if idx[0] == 0:
                q3[0] = before[2 * n :]
            self.rows[row : row + len(idx), :n] = q
            self.rows[row : row + len(idx), n : 2 * n] = (11 * q - 18 * q1 + 9 * q2 - 2 * q3) / (6 * h)
            self.rows[row : row + len(idx), 2 * n :] = (2 * q - 5 * q1 + 4 * q2 - q3) / h**2
        self.iterations[first - 1 : first - 1 + len(iterations)] = iterations

    def upto(self, k):
        """(t, q, q̇, q̈, iterations) of the steps 0..k kept.

        Parameters
        ----------
        k : int
            the last step.

        Returns
        -------
        tuple of ndarray
            t (s), shape (n_kept,); q, q̇, q̈, shape (n_kept, n) (m, rad; /s; /s²); iterations, shape (k,).
        """
        rows, n = self.rows[: k // self.every + 1], self.n
        t = np.arange(0, k + 1, self.every) * self.h
        return t, rows[:, :n], rows[:, n : 2 * n], rows[:, 2 * n :], self.iterations[:k]


#: Steps of one compiled block of a run (one CasADi call): the default of :func:`run`.
BLOCK_SIZE = 500


def history_bytes(n, n_steps, every, block_size):
    """Bytes a run of ``n_steps`` on ``n`` coordinates keeps: (q, q̇, q̈) at every ``every``-th step, one block's
    buffer of ``block_size`` states (3 n each) and the Newton iterations of every step.

    Parameters
    ----------
    n, n_steps, every, block_size : int
        Coordinates, steps of the run, output_every, steps of a block.

    Returns
    -------
    int
        Bytes.
    """
    return 8 * 3 * n * (n_steps // every + 1 + block_size) + np.dtype(ITERATION_TYPE).itemsize * n_steps


def available_memory():
    """Bytes of memory available to the process: /proc/meminfo's MemAvailable, else the free physical pages
    (os.sysconf), else None (unknown)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _size(nbytes):
    """``nbytes`` in words: "4.2 TB"."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if nbytes < 1000 or unit == "PB":
            return f"{nbytes:.3g} {unit}"
        nbytes /= 1000


def check_memory(n, n_steps, every, block_size, h):
    """Refuse a run whose history (:func:`history_bytes`) would take more than MEMORY_SHARE of the available
    memory, saying how much it needs, how much there is, and the output_every or t_end that would fit.

    Parameters
    ----------
    n, n_steps, every, block_size : int
        As for :func:`history_bytes`.
    h : float
        The step (s), to say the longest t_end that fits.

    Raises
    ------
    IntegrationError
        Where the history would not fit.
    """
    need, available = history_bytes(n, n_steps, every, block_size), available_memory()
    if available is None or need <= MEMORY_SHARE * available:
        return
    budget, row, step = MEMORY_SHARE * available, 8 * 3 * n, np.dtype(ITERATION_TYPE).itemsize
    rows = n_steps // every + 1
    # The most rows that fit beside the iterations and the block: output_every = ceil(n_steps / (rows − 1)).
    most = int((budget - step * n_steps) // row) - block_size
    hint = f"use output_every (--output-every) {-(-n_steps // (most - 1))} or more, or " if most >= 2 else "use "
    longest = max(0.0, (budget - row * (1 + block_size)) / (row / every + step)) * h
    raise IntegrationError(
        f"the history would need {_size(need)} ({rows:,} rows × {3 * n} columns × 8 bytes, with one block of "
        f"{block_size} rows and the Newton iterations of {n_steps:,} steps); available ~{_size(available)}, of which "
        f"a run may take {MEMORY_SHARE:.0%}; {hint}a shorter t_end (--t-end; at most {longest:.3g} s at this "
        f"output_every and step)"
    )
