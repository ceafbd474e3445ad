"""A rotor model: data only, in SI units (m, kg, s, N, rad).

Nodes are numbered 0, 1, ... along the shaft in the order of the shaft sections; each section
of ``n_elements`` equal elements adds that many nodes after its first.  Coordinates per node
are ``(v, w, theta_y, theta_z)`` (see ``DOF_NAMES``): the convention of the paper's Eqs. 1–3 and
of Lalanne & Ferraris (θ_y = w', θ_z = −v' in the Euler–Bernoulli limit; the spin turns from
w towards v).  Global DOF of node ``n``, coordinate ``k``: ``4 n + k``.

Models are built by :func:`rotorgen.runtime.model.toml_io.load` from TOML or directly in Python;
both are checked by :func:`rotorgen.runtime.model.toml_io.validate`.
"""

import re
import unicodedata
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

DOF_NAMES = ("v", "w", "theta_y", "theta_z")
DOFS_PER_NODE = 4
MAX_COMPONENT_BYTES = 100  # of a folder name made from a rotor's name (file systems allow 255)
_WINDOWS_DEVICES = re.compile(r"(CON|PRN|AUX|NUL|COM\d|LPT\d)(\..*)?", re.IGNORECASE)


def path_component(name):
    """``name`` (a rotor's) as one safe file or folder name, e.g. ``rotorgen-output/<path_component(name)>``.

    The result has no path separator, is not ``.`` or ``..`` and holds no ``..``, does not start with a
    dot (hidden) nor end with a dot or space (Windows drops them), holds no control or format character
    (tab, newline, bidirectional overrides), no character Windows forbids (``: * ? " < > |``), is no
    Windows device name, and is 1 to MAX_COMPONENT_BYTES bytes in UTF-8.  Each such character becomes
    ``_``; letters of any script stay (``rötor``, NFC-normalised); an empty result is ``rotor``.  The
    name itself, in results and plots, stays as written: this is only its place on disc.
    """
    text = unicodedata.normalize("NFC", str(name))
    text = "".join("_" if (unicodedata.category(c)[0] in "CZ" and c != " ") or c in '/\\:*?"<>|' else c for c in text)
    text = re.sub(r"\.{2,}", ".", text)
    text = text.encode("utf-8")[:MAX_COMPONENT_BYTES].decode("utf-8", "ignore")  # whole characters only
    text = text.lstrip(". ").rstrip(". ")
    if _WINDOWS_DEVICES.fullmatch(text):
        text += "_"
    return text or "rotor"


@dataclass(frozen=True)
class Material:
    """Isotropic shaft material.

    Attributes: ``E`` Young's modulus (Pa); ``rho`` density (kg/m³); ``G_shear`` shear modulus
    (Pa), or ``nu`` Poisson's ratio from which G = E / (2 (1 + ν)); each defines the other.
    """

    E: float
    rho: float
    G_shear: Optional[float] = None
    nu: Optional[float] = None
    name: str = "material"

    @property
    def poisson(self):
        return self.nu if self.nu is not None else self.E / (2 * self.G_shear) - 1

    @property
    def shear_modulus(self):
        return self.G_shear if self.G_shear is not None else self.E / (2 * (1 + self.nu))


@dataclass(frozen=True)
class ShaftSection:
    """A uniform length of shaft, split into ``n_elements`` equal elements.

    Attributes: ``length`` (m); ``outer_diameter``, ``inner_diameter`` (m; 0 for solid);
    ``material``; ``n_elements``; ``kappa``: the shear coefficient, a number or the name of its
    formula ("hutchinson", the default, or "cowper"); ``shear``: False for the Rayleigh beam
    (Φ = 0); ``element``: the element model, "timoshenko_shaft" or the path of a module written by
    ``rotorgen derive --energies FILE --out DIR``; ``element_parameters``: values of that
    element's extra parameters (e.g. ``{"P": 1e4}`` for an axial preload in N).
    """

    length: float
    outer_diameter: float
    material: Material
    inner_diameter: float = 0.0
    n_elements: int = 1
    kappa: object = "hutchinson"
    shear: bool = True
    element: str = "timoshenko_shaft"
    element_parameters: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Disc:
    """A rigid disc at a node: ``mass`` (kg), diametral ``J_d`` and polar ``J_p`` moments of inertia (kg·m²)."""

    node: int
    mass: float
    J_d: float
    J_p: float
    name: str = ""


@dataclass(frozen=True)
class Unbalance:
    """Unbalance of the disc at ``node``: ``me`` mass × eccentricity (kg·m) at ``phase`` (rad, from w towards v at φ = 0)."""

    node: int
    me: float
    phase: float = 0.0


@dataclass(frozen=True)
class LinearBearing:
    """A linear bearing between a node and the ground.

    ``K`` and ``C``: 2×2 stiffness (N/m) and damping (N·s/m) on (v, w), possibly non-symmetric
    (cross-coupled).  ``speeds`` (rad/s), if given, tabulates them: ``K`` and ``C`` are then
    arrays of shape (n_speeds, 2, 2), interpolated linearly in speed and held constant outside.
    """

    node: int
    K: np.ndarray
    C: np.ndarray
    speeds: Optional[np.ndarray] = None
    name: str = ""

    def coefficients(self, speed):
        """(K, C) at ``speed`` (rad/s), each 2×2."""
        if self.speeds is None:
            return np.asarray(self.K, float), np.asarray(self.C, float)
        K = np.asarray(self.K, float).reshape(len(self.speeds), 4)
        C = np.asarray(self.C, float).reshape(len(self.speeds), 4)
        k = np.array([np.interp(speed, self.speeds, K[:, i]) for i in range(4)]).reshape(2, 2)
        c = np.array([np.interp(speed, self.speeds, C[:, i]) for i in range(4)]).reshape(2, 2)
        return k, c

    def __eq__(self, other):
        # The coefficients are arrays: compare them entry by entry (the generated __eq__ cannot).
        if type(other) is not type(self):
            return NotImplemented

        def same(a, b):
            if a is None or b is None:
                return a is b
            return np.array_equal(np.asarray(a, dtype=object), np.asarray(b, dtype=object))

        return (self.node, self.name) == (other.node, other.name) and all(
            same(a, b) for a, b in ((self.K, other.K), (self.C, other.C), (self.speeds, other.speeds))
        )


@dataclass(frozen=True)
class BallBearing:
    """A ball bearing with Hertzian contacts (paper Eqs. 14–17), declared for the nonlinear analyses.

    ``n_balls`` N_b; ``contact_stiffness`` C_b (N/m^1.5); ``clearance`` r_0 (m); ``inner_race_radius``
    r_i and ``outer_race_radius`` R (m); ``damping`` (N·s/m, optional).  ``linear_stiffness`` (N/m)
    is the stiffness the linear analyses use in its place (paper Table 1), if given.
    ``max_deflection`` (m, optional): the bearing's limit, the largest Hertz deflection δ_j of any
    ball that a transient accepts (the contact load C_b δ^1.5 and stress follow from it; e.g. the
    deflection at the bearing's static load rating); a transient stops there, naming the time, node,
    ball and deflection.
    """

    node: int
    n_balls: int
    contact_stiffness: float
    clearance: float
    inner_race_radius: float
    outer_race_radius: float
    damping: float = 0.0
    linear_stiffness: Optional[float] = None
    name: str = ""
    max_deflection: Optional[float] = None


@dataclass(frozen=True)
class Seal:
    """A Muszynska seal (paper Eqs. 11–13 and Appendix), declared for the nonlinear analyses.

    ``radius`` R_g, ``length`` ℓ_g, ``clearance`` c_g (m); ``pressure_drop`` Δp (Pa);
    ``viscosity`` (kinematic, m²/s); ``n``, ``b``, ``tau0``; Childs' ``xi``, ``n0``, ``m0``;
    ``closure``: "paper" (as printed) or "childs"; ``fluid_density`` ρ (kg/m³) of the sealed
    fluid, used only by the "childs" closure to find the axial velocity from Δp (default 1.2,
    air at about 20 °C and 1 bar).  The coefficients are in :mod:`rotorgen.runtime.forces.seal`.
    """

    node: int
    radius: float
    length: float
    clearance: float
    pressure_drop: float
    viscosity: float = 1.5e-5
    n: float = 2.5
    b: float = 0.5
    tau0: float = 0.49
    xi: float = 0.1
    n0: float = 0.079
    m0: float = -0.25
    closure: str = "paper"
    name: str = ""
    fluid_density: float = 1.2


@dataclass(frozen=True)
class Damping:
    """Structural damping of the rotor: Rayleigh C = α M + β K (α in 1/s, β in s), or modal damping ratios."""

    alpha: float = 0.0
    beta: float = 0.0
    modal_ratios: tuple = ()


@dataclass(frozen=True)
class Rotor:
    """A rotor-bearing model.

    Attributes
    ----------
    sections : tuple of ShaftSection, in order along the shaft
    discs, unbalances, bearings, seals : tuples of Disc, Unbalance, LinearBearing/BallBearing, Seal
    gravity : (g_v, g_w), the gravity acceleration's components along v and w (m/s²)
    damping : Damping
    name, description : str
    node_labels : dict of node -> label (e.g. the paper's node numbers)
    source : the text the model was loaded from (TOML), carried into results; provenance, not
        part of the model, so it does not take part in ``==``
    """

    sections: tuple
    discs: tuple = ()
    unbalances: tuple = ()
    bearings: tuple = ()
    seals: tuple = ()
    gravity: tuple = (0.0, 0.0)
    damping: Damping = Damping()
    name: str = "rotor"
    description: str = ""
    node_labels: dict = field(default_factory=dict)
    source: str = field(default="", compare=False)

    @property
    def n_elements(self):
        return sum(s.n_elements for s in self.sections)

    @property
    def n_nodes(self):
        return self.n_elements + 1

    @property
    def n_dofs(self):
        return DOFS_PER_NODE * self.n_nodes

    @property
    def node_positions(self):
        """Axial position of each node (m), from 0 at node 0."""
        lengths = np.concatenate([np.full(s.n_elements, s.length / s.n_elements) for s in self.sections])
        return np.concatenate([[0.0], np.cumsum(lengths)])

    def element_sections(self):
        """The section of each element, in element order."""
        return [s for s in self.sections for _ in range(s.n_elements)]

    @staticmethod
    def dof(node, name):
        """Global index of coordinate ``name`` ("v", "w", "theta_y", "theta_z") of ``node``."""
        return DOFS_PER_NODE * node + DOF_NAMES.index(name)
