"""The static analysis in the Python API: the deflection under gravity and applied loads, each bearing's reaction,
and the shear-force and bending-moment diagrams along the shaft."""

from dataclasses import replace

import numpy as np

from rotorgen.runtime.api import arguments
from rotorgen.runtime.api.result import Result
from rotorgen.runtime.errors import OptionError
from rotorgen.runtime.forces.reporting import force_name
from rotorgen.runtime.model.rotor import StaticLoad
from rotorgen.runtime.present.files_static import static_dataset
from rotorgen.runtime.system.diagrams import section_forces
from rotorgen.runtime.units import RAD_S_PER_RPM, RPM_PER_RAD_S


def static(rotor, speed_rpm=0.0, loads=()):
    """The static equilibrium under gravity and the model's and the given loads
    (:func:`rotorgen.runtime.system.static.equilibrium`): deflection, reactions, shear force and bending moment.

    Parameters
    ----------
    rotor : rotorgen.runtime.api.rotor.Rotor
    speed_rpm : float, optional
        the speed (rpm) whose seal coefficients apply; default 0.
    loads : sequence of StaticLoad or dict, optional
        loads besides the model's ``[[load]]`` tables: :class:`~rotorgen.runtime.model.rotor.StaticLoad`, or dicts of
        its fields (``{"node": 2, "force_v": -500.0}``: N along v and w, N·m for ``moment_y``, ``moment_z``).  The
        result's model holds them (its results file can be rerun).

    Returns
    -------
    StaticResult

    Raises
    ------
    OptionError
        for a speed outside 0..MAX_RPM, or a load that is neither a StaticLoad nor a dict of its fields.
    ModelError
        for a load at a node the rotor does not have or a bad value (named as ``[[load]] #k``); for a seal of the
        paper's closure at rest (it has no coefficients there).
    EquilibriumError
        where Newton finds no equilibrium.
    """
    from rotorgen.runtime.api.rotor import Rotor
    from rotorgen.runtime.system.static import equilibrium

    speed = arguments.speed_rpm("speed_rpm", speed_rpm) * RAD_S_PER_RPM
    if loads:
        # source "": the results file's model_toml is then the model as run, loads included (to_toml), not the file read
        added = tuple(_load(k, ld) for k, ld in enumerate(loads))
        rotor = Rotor(replace(rotor.model, loads=rotor.model.loads + added, source=""))
    return StaticResult(rotor, equilibrium(rotor.runtime_system, speed))


def _load(k, load):
    """A StaticLoad of ``loads[k]``; an OptionError for anything else."""
    if isinstance(load, StaticLoad):
        return load
    fields = set(StaticLoad.__dataclass_fields__)
    if not isinstance(load, dict) or not set(load) <= fields or "node" not in load:
        raise OptionError(f"loads[{k}] = {load!r}; allowed: a StaticLoad or a dict with 'node' and any of "
                          f"{', '.join(sorted(fields - {'node'}))}")
    return StaticLoad(**load)


class StaticResult(Result):
    """The rotor at rest under gravity and its static loads at a speed (:func:`rotorgen.runtime.system.static.equilibrium`):
    the unbalance left out, the seals' coefficients those of the speed.

    Attributes
    ----------
    data : rotorgen.runtime.system.static.StaticEquilibrium
        the analysis' own result.
    diagrams : rotorgen.runtime.system.diagrams.SectionForces
        the shear force and bending moment at each element's ends (the sign convention of
        :mod:`rotorgen.runtime.system.diagrams`: M = E I y'', V = dM/dx in each plane).
    speed_rpm : float
    q : ndarray of shape (n_dofs,)
        the deflection (m, rad), 4 per node (v, w, θ_y, θ_z).
    reactions : list of (str, int, ndarray of shape (2,))
        per force (bearings, then seals): its name, its node and its push on the shaft on (v, w) (N).  With no seal
        the pushes balance the weight and the loads.
    section_positions : ndarray of shape (n_elements, 2)
        the axial position (m) of each element's left and right end.
    shear_force, bending_moment : ndarray of shape (n_elements, 2, 2)
        V (N) and M (N·m) at [element, end (0 left, 1 right), plane (0: v, 1: w)].
    """

    def __init__(self, rotor, data):
        super().__init__(rotor, data)
        self.diagrams = section_forces(data.rotor, data.q)

    @property
    def speed_rpm(self):
        return self.data.speed * RPM_PER_RAD_S

    @property
    def q(self):
        return self.data.q

    @property
    def reactions(self):
        return [(force_name(f), f.node, push) for f, push in zip(self.data.forces, self.data.force_on_shaft)]

    @property
    def section_positions(self):
        return self.diagrams.x

    @property
    def shear_force(self):
        return self.diagrams.shear

    @property
    def bending_moment(self):
        return self.diagrams.moment

    def deflection(self, node=None, direction="v"):
        """The deflection of one coordinate at one node, or at every node.

        Parameters
        ----------
        node : int, optional
            the node (from 0); default every node.
        direction : {"v", "w", "theta_y", "theta_z"}, optional
            default "v".

        Returns
        -------
        float or ndarray of shape (n_nodes,)
            (m for v and w, rad for the rotations).

        Raises
        ------
        OptionError
            for a node or a direction the rotor does not have.
        """
        model = self.rotor.model
        k = model.dof(0, arguments.direction("direction", direction))
        per_node = model.nodal(self.data.q)[:, k]
        return per_node if node is None else float(per_node[arguments.node(model, "node", node)])

    def support_deflection(self, support, direction="v"):
        """The deflection of a support (bearing pedestal) under the bearing load and its own weight.

        Parameters
        ----------
        support : int
            the support's number in the model file's order (from 0).
        direction : {"v", "w"}, optional
            default "v".

        Returns
        -------
        float
            (m).

        Raises
        ------
        OptionError
            for a support or a direction the rotor does not have.
        """
        return float(self.data.q[arguments.support_column(self.rotor.model, support, direction)])

    def to_xarray(self):
        """The equilibrium as a dataset (:func:`rotorgen.runtime.present.files_static.static_dataset`).

        Returns
        -------
        xarray.Dataset
        """
        return static_dataset(self.data, self.diagrams)

    def plot(self, ax=None, path=None):
        """The deflection, shear force and bending moment along the shaft in both planes
        (:func:`rotorgen.runtime.present.plots_static.static_figure`); with ``ax`` the deflection alone in it.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            the axes to draw the deflection in; a new figure of three panels otherwise.
        path : str or Path, optional
            where to save the figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from rotorgen.runtime.present.plots_static import deflection, static_figure

        return deflection(self.data, ax=ax, path=path) if ax is not None else static_figure(self.data, self.diagrams, path)

    def summary(self):
        """The largest deflection, the largest bending moment and shear force, and each force's push on the shaft.

        Returns
        -------
        list of str
        """
        v, w = self.deflection(direction="v"), self.deflection(direction="w")
        k = int(abs(v + 1j * w).argmax())
        loads = f" and {len(self.data.rotor.loads)} load{'s' * (len(self.data.rotor.loads) != 1)}" if self.data.rotor.loads else ""
        # + 0.0: a deflection or a force of -0.0 is shown as 0
        lines = [f"static equilibrium under gravity{loads} at {self.speed_rpm:g} rpm: largest deflection at node {k}: "
                 f"v {v[k] * 1e6 + 0.0:.4g} um, w {w[k] * 1e6 + 0.0:.4g} um"]
        for name, values, unit in (("bending moment", self.bending_moment, "N·m"), ("shear force", self.shear_force, "N")):
            resultant = np.hypot(values[..., 0], values[..., 1])  # (n_elements, 2)
            e, end = np.unravel_index(int(resultant.argmax()), resultant.shape)
            lines.append(f"  largest {name} {resultant[e, end] + 0.0:.6g} {unit} at x = {self.section_positions[e, end]:.4g} m "
                         f"(v-plane {values[e, end, 0] + 0.0:.6g}, w-plane {values[e, end, 1] + 0.0:.6g})")
        lines.append("  forces on the shaft:")
        lines += [f"  {name}: {push[0] + 0.0:.6g} N along v, {push[1] + 0.0:.6g} N along w" for name, _, push in self.reactions]
        return lines
