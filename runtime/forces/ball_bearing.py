"""The Hertzian ball bearing: paper Eqs. 14–17, with the reading in docs/paper-notes.md of Eq. 16, as a CasADi function.

Ball j (j = 1..N_b) sits at the angle, measured from w towards v (the spin direction),

    θ_j = c φ + 2π (j − 1) / N_b,   c = r_i / (r_i + R)                            (Eq. 17)

where φ is the shaft's spin angle (φ = Ω t at constant speed) and c the cage ratio: with the outer
race fixed and rolling without slip the cage turns at ω_cage = Ω r_i / (r_i + R) (r_i the inner
race radius, R the outer race radius, as the paper names them; docs/paper-notes.md).  The ball's deflection
and the bearing's force on the shaft are

    δ_j = w cos θ_j + v sin θ_j − r0                                              (Eq. 16, docs/paper-notes.md)
    F_w = −Σ_j C_b max(δ_j, 0)^(3/2) cos θ_j,   F_v = −Σ_j C_b max(δ_j, 0)^(3/2) sin θ_j   (Eqs. 14–15)

with r0 the radial clearance and C_b the Hertz contact stiffness (N/m^1.5; the paper's Table 1
"bearing damp. 13.34e9").  A ball carries load only where δ_j > 0 (Eq. 16's H); max(δ, 0)^(3/2) is
C¹ at δ = 0 and is used exactly (no smoothing; computed as d √d, d = max(δ, 0)).  An optional
viscous damping adds −c ẋ.  The stiffness varies with the ball positions at the varying-compliance
frequency N_b c Ω / (2π).
"""

import functools
import math
from dataclasses import dataclass, replace
from typing import Optional

import casadi as ca
import numpy as np
import scipy.special

from rotorgen.runtime import tables
from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.forces.base import INPUTS, Force, symbols
from rotorgen.runtime.tables import LENGTH, SMALL_LENGTH, STIFFNESS, VISCOUS_DAMPING, Key, nonnegative, positive


def cage_ratio(bearing):
    """c = ω_cage / Ω = r_i / (r_i + R) (fixed outer race, rolling without slip).

    Parameters
    ----------
    bearing : BallBearing

    Returns
    -------
    float
        the cage ratio c (dimensionless).
    """
    return bearing.inner_race_radius / (bearing.inner_race_radius + bearing.outer_race_radius)


def varying_compliance_frequency(bearing, Omega):
    """N_b c Ω / (2π): the rate at which balls pass a fixed direction.

    Parameters
    ----------
    bearing : BallBearing
    Omega : float
        shaft speed (rad/s).

    Returns
    -------
    float
        the varying-compliance frequency (Hz).
    """
    return bearing.n_balls * cage_ratio(bearing) * Omega / (2 * math.pi)


def ball_angles(bearing, phi):
    """θ_j = c φ + 2π (j − 1)/N_b, j = 1..N_b (Eq. 17).

    Parameters
    ----------
    bearing : BallBearing
    phi : float or casadi.SX
        spin angle (rad).

    Returns
    -------
    list
        the N_b ball angles θ_j (rad).
    """
    c = cage_ratio(bearing)
    return [c * phi + 2 * math.pi * j / bearing.n_balls for j in range(bearing.n_balls)]


def deflection(bearing, v, w, theta):
    """Ball deflection δ = w cos θ + v sin θ − r0 (Eq. 16).

    For numbers, NumPy arrays (NumPy's cos, sin) or CasADi symbols (CasADi's).

    Parameters
    ----------
    bearing : BallBearing
    v, w : float, ndarray or casadi.SX
        displacement (m).
    theta : float, ndarray or casadi.SX
        ball angle (rad).

    Returns
    -------
    float, ndarray or casadi.SX
        δ (m); positive where the ball carries load.
    """
    ops = ca if isinstance(theta, (ca.SX, ca.MX)) or isinstance(v, (ca.SX, ca.MX)) else np
    return w * ops.cos(theta) + v * ops.sin(theta) - bearing.clearance


@functools.lru_cache(maxsize=None)
def _arc_rule(n):
    """The n-point Gauss–Jacobi rule of weight (1 − u²)^(3/2) on [−1, 1] folded onto u² (the integrand is even).

    Parameters
    ----------
    n : int
        points of the rule (>= 1).

    Returns
    -------
    (tuple of float, tuple of float)
        the distinct u² and their weights (a node at u = 0, for odd n, counted once).
    """
    u, weight = scipy.special.roots_jacobi(n, 1.5, 1.5)
    keep = u >= 0
    return tuple(u[keep] ** 2), tuple(np.where(u[keep] > 0, 2 * weight[keep], weight[keep]))


def averaged_hertz_force(bearing, v, w, quadrature):
    """The Hertz force of Eqs. 14–16 averaged over one ball pass, without the damping (CasADi SX).

    Over one ball pass 2π/(N_b c) of φ the N_b balls' angles sweep the circle once between them, so the mean of
    Σ_j f(θ_j) is (N_b/2π) ∮ f(θ) dθ.  With r = |(v, w)| and ψ = θ − α (α the direction of (w, v)), a ball is
    loaded where r cos ψ > r0, |ψ| < ψ0 = arccos(r0/r); the odd part sin ψ integrates to zero, so

        F̄ = −C_b (N_b/2π) G(r) (v, w)/r,   G(r) = ∫_{−ψ0}^{ψ0} (r cos ψ − r0)^{3/2} cos ψ dψ.

    The substitution sin(ψ/2) = k u, k² = sin²(ψ0/2) = m = (r − r0)/(2r) (the large-amplitude pendulum's) gives r cos ψ − r0 = (r − r0)(1 − u²) and dψ = 2k du/√(1 − m u²):

        G(r)/r = √2 (r − r0)² r^(−3/2) J(m),   J(m) = ∫_{−1}^{1} (1 − u²)^{3/2} (1 − 2m u²) / √(1 − m u²) du,

    the edge's (ψ0 − |ψ|)^{3/2} now the Jacobi weight (1 − u²)^{3/2} and the rest analytic (m <= ½ for
    r0 >= 0: its singularity at |u| = 1/√m >= √2), so Gauss–Jacobi converges geometrically: 16 points within
    3e-14 relative of J at m = ½, fewer where m is smaller (J in elliptic integrals: the tests).  F̄ is C¹: zero
    with its Jacobian for r <= r0 (no ball touches), growing like (r − r0)²; at the centre of a bearing without
    clearance F̄ = −C_b (N_b/2π) √2 J(½) √r (v, w), whose Jacobian (∝ √r) tends to zero: both are 0 at r = 0.

    Parameters
    ----------
    bearing : BallBearing
    v, w : casadi.SX
        the journal's displacement relative to the outer race (m).
    quadrature : int
        points of the Gauss–Jacobi rule (>= 1).

    Returns
    -------
    casadi.SX of shape (2,)
        (F̄_v, F̄_w) (N).
    """
    r0 = bearing.clearance
    r2 = v * v + w * w
    loaded = r2 > r0 * r0
    # r where no ball touches is a guard (1 m) that keeps the unused branch's AD derivatives finite (√r2's is
    # infinite at the centre); the force there is the if_else's 0.
    r = ca.sqrt(ca.if_else(loaded, r2, 1))
    m = (r - r0) / (2 * r)
    nodes, weights = _arc_rule(quadrature)
    J = sum(weight * (1 - 2 * m * u2) / ca.sqrt(1 - m * u2) for u2, weight in zip(nodes, weights))
    g = bearing.contact_stiffness * bearing.n_balls / (2 * math.pi) * math.sqrt(2) * (r - r0) ** 2 / (r * ca.sqrt(r)) * J
    g = ca.if_else(loaded, g, 0)
    return -ca.vertcat(g * v, g * w)


@dataclass(frozen=True)
class BallBearing(Force):
    """A ball bearing with Hertzian contacts (paper Eqs. 14–17, derived in :mod:`rotorgen.runtime.forces.ball_bearing`), ``[[bearing]]`` of
    ``type = "ball"`` in a model file.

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

    table, type, place, label, contact_law = "bearing", "ball", "bearings", "ball bearing", "the Hertz contact max(δ, 0)^1.5 (C¹)"
    keys = {
        "n_balls": Key("integer", "number of balls N_b", low=3, high=100, required=True),
        "contact_stiffness": positive("Hertz contact stiffness C_b", unit="N/m^1.5", required=True, bounds=(1e3, 1e15)),
        "clearance": nonnegative("radial clearance r_0, less than the ball (R − r_i) and than r_i", unit="m", required=True,
                                 bounds=SMALL_LENGTH),
        "inner_race_radius": positive("inner race radius r_i", unit="m", required=True, bounds=LENGTH),
        "outer_race_radius": positive("outer race radius R, more than inner_race_radius", unit="m", required=True, bounds=LENGTH),
        "damping": nonnegative("viscous damping of the bearing", unit="N·s/m", bounds=VISCOUS_DAMPING, default=0.0),
        "linear_stiffness": positive("stiffness for the linear analyses (modal, Campbell, unbalance); absent: none",
                                     unit="N/m", bounds=STIFFNESS),
        "max_deflection": positive("largest ball deflection a transient accepts, its stop beyond; absent: no limit", unit="m",
                                   bounds=SMALL_LENGTH),
    }

    @classmethod
    def from_values(cls, values, where):
        """The bearing; its races checked: the outer outside the inner one, the clearance less than the ball (diameter
        R − r_i) and than the inner race.

        Parameters
        ----------
        values : dict
            {key: value} of the checked table.
        where : str
            names the table in messages.

        Returns
        -------
        BallBearing

        Raises
        ------
        ModelError
            where outer_race_radius <= inner_race_radius, or the clearance is not less than R − r_i and r_i.
        """
        r_i, R, r_0 = values["inner_race_radius"], values["outer_race_radius"], values["clearance"]
        if not any(map(tables.is_symbol, (r_i, R, r_0))):
            if R <= r_i:
                raise tables.bad(where, "outer_race_radius", R, f"more than inner_race_radius = {r_i:g} m")
            if r_0 >= min(R - r_i, r_i):
                raise tables.bad(where, "clearance", r_0, f"less than the ball's diameter outer_race_radius − inner_race_radius "
                                                          f"= {R - r_i:g} m and than inner_race_radius = {r_i:g} m")
        return cls(**values)

    def function(self, name):
        """The bearing's force on the shaft, the named ``casadi.Function`` ``ball_bearing_<name>``.

        Inputs :data:`~rotorgen.runtime.forces.base.INPUTS` (ẍ and Ω unused).  Outputs: ``F`` (2: force on v, on
        w; N), Eqs. 14–17 plus −c ẋ; ``n_contact`` (1: the number of balls with δ_j > 0); ``deflection`` (1: the
        largest δ_j, m, negative while no ball touches); ``margin`` (1: 1 − max δ_j / max_deflection, the
        bearing's limit value that must stay positive; +inf where the bearing has no ``max_deflection``).

        Parameters
        ----------
        name : str
            the suffix of the function's name.

        Returns
        -------
        casadi.Function
        """
        x, xd, xdd, phi, Omega = symbols()
        v, w = x[0], x[1]
        F_v, F_w, n_contact, deltas = 0, 0, 0, []
        for theta in ball_angles(self, phi):
            delta = deflection(self, v, w, theta)
            deltas.append(delta)
            # max(δ, 0)^(3/2) as d √d: a square root instead of a pow (about 11 % of the transient's
            # step).  The guard √1 for an unloaded ball keeps AD's derivatives finite (√d's is infinite
            # at d = 0), and d = δ only where δ > 0 makes the derivative at δ = 0 zero, as the pow's is
            # (fmax's derivative is ½ there).
            loaded = delta > 0
            load = self.contact_stiffness * ca.if_else(loaded, delta, 0) * ca.sqrt(ca.if_else(loaded, delta, 1))
            F_w -= load * ca.cos(theta)
            F_v -= load * ca.sin(theta)
            n_contact += ca.if_else(loaded, 1, 0)
        F = ca.vertcat(F_v, F_w) - self.damping * xd
        largest = ca.mmax(ca.vertcat(*deltas))
        margin = 1 - largest / self.max_deflection if self.max_deflection else ca.SX(np.inf)
        return ca.Function(f"ball_bearing_{name}", [x, xd, xdd, phi, Omega], [F, n_contact, largest, margin], list(INPUTS),
                           ["F", "n_contact", "deflection", "margin"])

    @property
    def limit(self):
        return "margin" if self.max_deflection else None

    def largest_deflection(self, x, phi):
        """(δ, j): the largest ball deflection and that ball's number.

        Parameters
        ----------
        x : array_like of shape (2,)
            displacement (v, w) (m).
        phi : float
            spin angle (rad).

        Returns
        -------
        delta : float
            the largest ball deflection δ (m, Eq. 16).
        j : int
            that ball's number (1..N_b).
        """
        delta = deflection(self, float(x[0]), float(x[1]), np.array(ball_angles(self, phi)))
        j = int(np.argmax(delta))
        return float(delta[j]), j + 1

    def limit_exceeded(self, x, phi):
        """Beyond max_deflection: which ball, by how much.

        Parameters
        ----------
        x : array_like of shape (2,)
            displacement (v, w) (m).
        phi : float
            spin angle (rad).

        Returns
        -------
        str or None
            the message (ball, δ and max_deflection in µm, v, w, clearance in m), None where the bearing has no
            max_deflection or δ is below it.
        """
        if not self.max_deflection:
            return None
        d, j = self.largest_deflection(x, phi)
        if d < self.max_deflection:
            return None
        name = f" '{self.name}'" if self.name else ""
        v, w = (float(c) for c in x)
        return (f"the rotor reached the limit of ball bearing{name} at node {self.node}: ball {j} is deflected by "
                f"δ = {d * 1e6:.4g} µm, more than its max_deflection {self.max_deflection * 1e6:.4g} µm "
                f"(v = {v:.4e} m, w = {w:.4e} m, clearance {self.clearance:.4e} m)")

    in_linear_analyses = True

    def linear_coefficients(self, speed):
        """``linear_stiffness`` k I and the viscous damping c I.

        Parameters
        ----------
        speed : float
            rotor speed (rad/s; unused).

        Returns
        -------
        K, C : ndarray of shape (2, 2)
            (N/m, N·s/m).

        Raises
        ------
        ModelError
            where no linear_stiffness is given.
        """
        if self.linear_stiffness is None:
            raise ModelError(
                f"ball bearing at node {self.node}: the linear analyses need its linear_stiffness (N/m); "
                "give it in the model (e.g. the tangent stiffness at static equilibrium)"
            )
        return self.linear_stiffness * np.eye(2), self.damping * np.eye(2)

    def averaged_force(self, function, x, xd, xdd, Omega, bearings, quadrature):
        """The Hertz force averaged over a ball pass 2π/(N_b c) of φ, exactly (:func:`averaged_hertz_force`, its
        loaded arc by a ``quadrature``-point Gauss–Jacobi rule), plus the viscous −c ẋ; or (bearings = "linear")
        −k x − c ẋ with its linear_stiffness k.

        Parameters
        ----------
        function, xdd, Omega : casadi.Function, casadi.SX, casadi.SX or float
            unused (the protocol's: the kind's :meth:`function`, ẍ, speed).
        x, xd : casadi.SX of shape (2,)
            x = (v, w) (m), ẋ (m/s).
        bearings : str
            "averaged" or "linear".
        quadrature : int
            the number of Gauss–Jacobi points on the loaded arc (16: within 3e-14 relative of the exact
            integral at any displacement).

        Returns
        -------
        casadi.SX of shape (2,)
            the force (N).

        Raises
        ------
        ModelError
            for bearings = "linear" where no linear_stiffness is given.
        """
        if bearings == "linear":
            if self.linear_stiffness is None:
                raise ModelError(f"ball bearing at node {self.node}: bearings = 'linear' needs its linear_stiffness (N/m); "
                                 "give it in the model or use bearings = 'averaged'")
            return -self.linear_stiffness * x - self.damping * xd
        return averaged_hertz_force(self, x[0], x[1], quadrature) - self.damping * xd

    @classmethod
    def averaged_note(cls, forces, bearings, quadrature):
        if not forces:
            return "no ball bearings"
        if bearings == "averaged":
            return (f"ball bearings: Hertz force averaged over one ball-pass period 2π/(N_b c) of the spin angle, exactly "
                    f"(the integral over the loaded arc by a {quadrature}-point Gauss–Jacobi rule; exact max(δ, 0)^1.5, "
                    "no smoothing; the varying compliance is left out)")
        return "ball bearings: linear_stiffness k I and their viscous damping (no clearance, no Hertz law)"

    def static_stiffness(self):
        """``linear_stiffness``, or C_b √r0 where none is given, and the clearance r0."""
        k = self.linear_stiffness if self.linear_stiffness is not None else self.contact_stiffness * np.sqrt(max(self.clearance, 1e-6))
        return k, self.clearance

    def longest_step(self, x, dx):
        """The journal moved by at most the radial clearance (within which its balls come into or out of contact).

        Parameters
        ----------
        x, dx : ndarray of shape (2,)
            displacement (v, w) and the step (m).

        Returns
        -------
        float
            α <= 1: clearance / |dx| where the step is longer than a positive clearance, else 1.
        """
        moved = np.hypot(*dx)
        return self.clearance / moved if self.clearance > 0 and moved > self.clearance else 1.0

    def excitation(self):
        """The ball pass, N_b r_i/(r_i + R) cycles a revolution."""
        nu = self.n_balls * self.inner_race_radius / (self.inner_race_radius + self.outer_race_radius)
        return f"ball_pass {self.name or 'node ' + str(self.node)}", nu, "ball-pass ratio N_b r_i/(r_i + R)"

    @property
    def smooth(self):
        return False  # the Hertz contact max(δ, 0)^1.5 is C¹ only

    def frequency_lines(self, speed):
        """The cage line c Ω/(2π) and the varying-compliance line N_b c Ω/(2π).

        Parameters
        ----------
        speed : float
            rotor speed Ω (rad/s).

        Returns
        -------
        dict
            {"cage": Hz, "N_b·cage": Hz}.
        """
        ratio = self.inner_race_radius / (self.inner_race_radius + self.outer_race_radius)
        return {"cage": ratio * speed / (2 * np.pi), "N_b·cage": self.n_balls * ratio * speed / (2 * np.pi)}

    def clearance_circles(self):
        return [("bearing", self.clearance, "bearing clearance r₀")]

    def contact_deflection(self, v, w, phi):
        """The most loaded ball's deflection max_j δ_j (Eq. 16, m; 0 where no ball touches) and its Hertz load
        C_b δ^(3/2) (Eq. 14, N), at each of the n displacements (v, w) and spin angles φ.

        Parameters
        ----------
        v, w, phi : ndarray of shape (n,)
            displacements (m) and spin angles (rad).

        Returns
        -------
        (ndarray of shape (n,), ndarray of shape (n,))
        """
        theta = np.column_stack(ball_angles(self, np.asarray(phi, float)))  # (n, N_b)
        delta = np.maximum(deflection(self, np.asarray(v, float)[:, None], np.asarray(w, float)[:, None], theta), 0.0)
        largest = delta.max(axis=1)
        return largest, self.contact_stiffness * largest**1.5

    def perturbed(self, clearance_scale):
        return replace(self, clearance=self.clearance * clearance_scale)
