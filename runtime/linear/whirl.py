"""Whirl of a complex displacement field: the orbit ellipse at each node and its sense.

At a node with complex amplitudes (V, W) of v and w, the orbit w + i v (w along the real axis, v along
the imaginary: the spin's sense w -> v is positive) is F e^{iωt} + B e^{−iωt} with F = (W + iV)/2 and
B = (W̄ + iV̄)/2: a forward circle of radius |F| and a backward one of |B|.  The orbit is an ellipse of
semi-axes |F| + |B| and ||F| − |B||; it whirls forward when |F| > |B|.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Orbit:
    """Per-node ellipses of a complex displacement field, each array of shape (..., n_nodes).

    ``forward``, ``backward``: radii |F|, |B| of the forward and backward circular components (m or
    normalised); ``major``, ``minor``: semi-axes (minor signed: > 0 forward, < 0 backward);
    ``angle``: inclination of the major axis from w towards v (rad).
    """

    forward: np.ndarray
    backward: np.ndarray
    major: np.ndarray
    minor: np.ndarray
    angle: np.ndarray


def orbits(V, W):
    """Ellipses of the orbits with complex amplitudes V (of v) and W (of w).

    Parameters
    ----------
    V, W : complex arrays (..., n_nodes)
        The amplitudes of v and w at each node.

    Returns
    -------
    Orbit
        Its arrays of the same shape.
    """
    F = (W + 1j * V) / 2
    B = (np.conj(W) + 1j * np.conj(V)) / 2
    rf, rb = np.abs(F), np.abs(B)
    # The major axis lies where the two circles' phasors align: angle (arg F + arg B) / 2.
    angle = (np.angle(F) + np.angle(B)) / 2
    return Orbit(rf, rb, rf + rb, rf - rb, angle)


def whirl_direction(orbit, tol=1e-6):
    """'forward', 'backward' or 'mixed' per mode from the node orbits (nodes below tol of the largest are ignored).

    Parameters
    ----------
    orbit : Orbit
        Arrays (n_modes, n_nodes).
    tol : float
        Relative size below which a node counts as still, and a minor axis as zero.

    Returns
    -------
    tuple of str
        One per mode.
    """
    major, minor = np.asarray(orbit.major), np.asarray(orbit.minor)
    if major.shape[0] == 0:
        return ()
    moving = major > tol * major.max(axis=1, keepdims=True)
    ratio = minor / np.where(moving, major, 1.0)
    sign = np.sign(ratio) * (np.abs(ratio) > tol)
    forward = np.all((sign > 0) | ~moving, axis=1)
    backward = np.all((sign < 0) | ~moving, axis=1)
    return tuple(np.where(forward, "forward", np.where(backward, "backward", "mixed")).tolist())
