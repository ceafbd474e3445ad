"""One amplitude of the periodic orbits along a branch, whatever method computed them.

A branch of periodic orbits (shooting, harmonic balance, the condensed limit cycles) holds unknowns, not orbits; its
problem object gives a coordinate over one period of the orbit at a point, ``over_period(u, lam, k, n_samples)``
(and ``period_samples``, its default number of samples), and :func:`measure` reduces that to one number per point
for plots and files.
"""

from dataclasses import dataclass

import numpy as np

from rotorgen.runtime.errors import ModelError

#: The reductions of a coordinate over a period, and their words in labels.
KINDS = {"peak_to_peak": "peak-to-peak", "max_abs": "largest |·| of"}


@dataclass(frozen=True)
class BranchMeasure:
    """An amplitude of the orbits along a branch, for plots and files.

    ``values`` (N,) at the branch points and ``special`` at its special points, in metres; ``label`` in words
    (e.g. "peak-to-peak v, node 2"); ``node``, ``dof``, ``kind`` ("peak_to_peak" or "max_abs").
    """

    values: np.ndarray
    special: np.ndarray
    label: str
    node: int
    dof: str
    kind: str


def measure(problem, branch, node: int, dof: str = "v", kind: str = "peak_to_peak", n_samples=None) -> BranchMeasure:
    """Peak-to-peak (or largest |·|) of coordinate ``dof`` of ``node`` over each orbit of a branch.

    Parameters
    ----------
    problem : the branch's problem, with ``rotor``, ``over_period(u, lam, k, n_samples)`` and ``period_samples``
        (RotorForced, RotorHB, RotorCycles)
    branch : the Branch of that problem's ``continue_branch`` (or, for RotorCycles, of its cycles')
    node, dof : the node (0 … n_nodes − 1) and its coordinate ("v", "w", …)
    kind : "peak_to_peak" or "max_abs"
    n_samples : samples per period; default the problem's ``period_samples``

    Returns
    -------
    BranchMeasure : at the branch points and at its special points
    """
    if kind not in KINDS:
        raise ModelError(f"kind = {kind!r}; allowed: {', '.join(map(repr, KINDS))}")
    rotor = problem.rotor
    if not 0 <= node < rotor.n_nodes:
        raise ModelError(f"node = {node!r}; allowed: 0 .. {rotor.n_nodes - 1}")
    k = rotor.dof(node, dof)
    n_samples = n_samples or problem.period_samples

    def of(u, lam):
        x = problem.over_period(u, lam, k, n_samples)
        return float(np.ptp(x) if kind == "peak_to_peak" else np.max(np.abs(x)))

    values = np.array([of(u, lam) for u, lam in zip(branch.u, branch.lam)])
    special = np.array([of(s.u, s.lam) for s in branch.special])
    return BranchMeasure(values, special, f"{KINDS[kind]} {dof}, node {node}", node, dof, kind)
