"""Where the linear analyses linearise the forces whose coefficients depend on the load: the rotor's static equilibrium
at each speed.

A journal bearing's eight coefficients depend on the speed and on the static load it carries, which the whole rotor
shares out among its bearings (:attr:`Force.needs_operating_point <rotorgen.runtime.forces.base.Force.needs_operating_point>`).
:class:`OperatingPoints` finds the static equilibrium under gravity (:func:`~rotorgen.runtime.system.static.static_equilibrium`)
once per speed, each Newton started from the equilibrium at the nearest speed found before (a Campbell sweep's previous
one), and :func:`with_operating_points` hands the linear analyses an Assembly whose
:meth:`~rotorgen.runtime.system.assembly.Assembly.bearing_matrices` take each such force's coefficients there (by AD of
its own force).  A rotor without such forces keeps its Assembly as it is (the same object: bit for bit as before).
"""

from dataclasses import replace


from rotorgen.runtime.errors import EquilibriumError
from rotorgen.runtime.system.assembly import Assembly
from rotorgen.runtime.system.static import static_equilibrium
from rotorgen.runtime.system.system import System

#: Equilibria an OperatingPoints keeps (a Campbell sweep's speeds, its bisections of thresholds and critical speeds).
KEPT = 4096


class OperatingPoints:
    """The static equilibrium q(Ω) of an assembly's rotor, by speed, each found once.

    Parameters
    ----------
    assembly : Assembly
        the rotor's (its own operating points, if any, unused).
    """

    def __init__(self, assembly: Assembly):
        self.system = System(assembly.rotor, replace(assembly, operating_points=None))
        self._found = {}  # speed (rad/s) -> q

    def __call__(self, speed):
        """q at rest under gravity at ``speed`` (rad/s): ndarray of shape (n_dofs,) (m, rad).

        Raises
        ------
        EquilibriumError
            naming the speed and the forces that needed it, where the static Newton fails (a journal bearing at rest
            carries no load: a loaded rotor on journal bearings has no equilibrium at speed 0).
        """
        speed = float(speed)
        if speed not in self._found:
            if len(self._found) >= KEPT:
                self._found.clear()
            nearest = min(self._found, key=lambda s: abs(s - speed), default=None)
            try:
                q = static_equilibrium(self.system, speed, guess=None if nearest is None else self._found[nearest])
            except EquilibriumError as exc:
                raise EquilibriumError(
                    f"{exc}. The linear analyses linearise {needing(self.system.rotor)} at the rotor's static "
                    "equilibrium at each speed "
                    "(a plain journal bearing carries no load at rest, a squeeze-film damper without a centring spring "
                    "none at all): choose speeds where it has one") from None
            self._found[speed] = q
        return self._found[speed]


def needing(rotor):
    """The forces of ``rotor`` that :attr:`~rotorgen.runtime.forces.base.Force.needs_operating_point`, in words
    ("the journal bearings at nodes 0, 4"), or "" for none.

    Parameters
    ----------
    rotor : Rotor

    Returns
    -------
    str
    """
    nodes = {}  # label -> nodes
    for f in rotor.forces:
        if f.needs_operating_point:
            nodes.setdefault(f.label, []).append(str(f.node))
    return " and ".join(f"the {label} at node {n[0]}" if len(n) == 1 else f"the {label}s at nodes {', '.join(n)}"
                        for label, n in nodes.items())


def at_rest(assembly):
    """Whether the linear analyses have an operating point at speed 0 (a loaded rotor on journal bearings has none).

    Parameters
    ----------
    assembly : Assembly
        with its operating points where it needs them (:func:`with_operating_points`).

    Returns
    -------
    bool
    """
    if assembly.operating_points is None:
        return True
    try:
        assembly.operating_points(0.0)
    except EquilibriumError:
        return False
    return True


def with_operating_points(assembly):
    """``assembly`` with :class:`OperatingPoints` where a force of its rotor needs them, else ``assembly`` itself.

    Parameters
    ----------
    assembly : Assembly

    Returns
    -------
    Assembly
        the linear analyses' assembly: its bearing matrices at the static equilibrium of each speed.
    """
    if assembly.operating_points is not None or not any(f.needs_operating_point for f in assembly.rotor.forces):
        return assembly
    return replace(assembly, operating_points=OperatingPoints(assembly))
