"""Steady-state unbalance response: one complex solve per speed.

With the unbalance force Re(Ω² F_u e^{iΩt}) (see :mod:`rotorgen.runtime.system.assembly`), the
steady state q = Re(Q e^{iΩt}) solves

    (K + K_b(Ω) − Ω² M + iΩ (C + C_b(Ω) + Ω G)) Q = Ω² F_u.

Amplitude |Q| and phase arg Q per DOF (the phase of v and w relative to the unbalance's
reference at φ = 0: the w-component of an unbalance at phase 0 is Re(m e Ω² e^{iΩt})), and the
orbit ellipse at every node (:func:`rotorgen.runtime.linear.whirl.orbits`).
"""

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from rotorgen.runtime.system.assembly import Assembly
from rotorgen.runtime.errors import ModelError, SingularSystemError
from rotorgen.runtime.model.rotor import DOFS_PER_NODE
from rotorgen.runtime.linear.whirl import Orbit, orbits


@dataclass(frozen=True)
class UnbalanceResponse:
    """Steady unbalance response over speed.

    Attributes
    ----------
    assembly : the assembled rotor
    speeds : Ω (rad/s), shape (n_speeds,)
    Q : complex amplitudes, shape (n_speeds, n_dofs) (m and rad)
    orbit : node ellipses (:class:`Orbit`, arrays (n_speeds, n_nodes), m)
    """

    assembly: Assembly
    speeds: np.ndarray
    Q: np.ndarray
    orbit: Orbit

    def amplitude(self, node, dof="v"):
        """|Q| of coordinate ``dof`` at ``node`` over speed.

        Parameters
        ----------
        node : int
            the node.
        dof : str, optional
            the coordinate's name ("v", "w", ...); default "v".

        Returns
        -------
        ndarray of shape (n_speeds,)
            the amplitude (m or rad).
        """
        return np.abs(self.Q[:, self.assembly.rotor.dof(node, dof)])

    def phase(self, node, dof="v"):
        """arg Q of coordinate ``dof`` at ``node`` over speed.

        Parameters
        ----------
        node : int
            the node.
        dof : str, optional
            the coordinate's name ("v", "w", ...); default "v".

        Returns
        -------
        ndarray of shape (n_speeds,)
            the phase (rad).
        """
        return np.angle(self.Q[:, self.assembly.rotor.dof(node, dof)])


def unbalance_response(assembly: Assembly, speeds, progress=None) -> UnbalanceResponse:
    """Steady-state response to the model's unbalances at each of ``speeds``.

    Parameters
    ----------
    assembly : Assembly
        the assembled rotor.
    speeds : array_like of shape (n_speeds,)
        rotor speeds Ω (rad/s).
    progress : callable, optional
        ``progress(done, total)``, called after each speed.

    Returns
    -------
    UnbalanceResponse
        complex amplitudes (m and rad) and node orbits at each speed.

    Raises
    ------
    ModelError
        where the model has no unbalance.
    SingularSystemError
        where the dynamic stiffness is singular at a speed (an undamped critical speed or a free rigid-body mode).
    """
    speeds = np.asarray(speeds, float)
    if not np.any(assembly.F_unbalance):
        raise ModelError("unbalance response: the model has no unbalance; add [[unbalance]] entries")
    M, G = np.asarray(assembly.M, float), np.asarray(assembly.G, float)
    Q = np.empty((len(speeds), assembly.rotor.n_dofs), complex)
    for k, speed in enumerate(speeds):
        _, C, _, K = assembly.at(speed)
        dynamic = K - speed**2 * M + 1j * speed * (C + speed * G)
        try:
            Q[k] = scipy.linalg.solve(dynamic, speed**2 * assembly.F_unbalance)
        except scipy.linalg.LinAlgError:
            raise SingularSystemError(
                f"unbalance response at {speed:.6g} rad/s ({speed * 30 / np.pi:.6g} rpm): the dynamic stiffness is "
                "singular (an undamped critical speed or a free rigid-body mode); add damping or move the speed"
            ) from None
        if progress:
            progress(k + 1, len(speeds))
    nodes = Q.reshape(len(speeds), -1, DOFS_PER_NODE)
    return UnbalanceResponse(assembly, speeds, Q, orbits(nodes[..., 0], nodes[..., 1]))
