"""The data of shooting (:mod:`rotorgen.runtime.numerics.shooting`): the forced system ż = f(z, t, p) and a periodic
orbit with its Floquet stability."""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from rotorgen.runtime.errors import ShootingError


@dataclass(frozen=True)
class ForcedSystem:
    """ż = f(z, t, p) forced with period T = n_periods · 2π / p[omega_index].

    Attributes
    ----------
    f : named ``casadi.Function`` ``f(z, t, p) -> zdot``, z (n,), t scalar (s), p (n_p,)
    p : (n_p,) default parameter values
    omega_index : index in p of the forcing angular frequency ω (rad/s)
    n_periods : number of forcing periods in the period sought (common period of commensurate excitations)
    parameter_names : names of the entries of p (default p0, p1, ...)
    nonsmooth : what f does with non-smooth terms ("smooth", "exact", "smoothed, width 1e-6 m", "guarded"),
        copied into every result
    """

    f: ca.Function
    p: tuple
    omega_index: int = 0
    n_periods: int = 1
    parameter_names: tuple = ()
    nonsmooth: str = "smooth"

    def __post_init__(self):
        f = self.f
        if not isinstance(f, ca.Function) or f.n_in() != 3 or f.n_out() != 1:
            raise ShootingError("ForcedSystem.f must be a casadi.Function f(z, t, p) -> zdot (3 inputs, 1 output)")
        if f.name_in() != ["z", "t", "p"]:
            raise ShootingError(f"ForcedSystem.f inputs are named {f.name_in()}; expected ['z', 't', 'p']")
        p = np.array(self.p, dtype=float).ravel()
        object.__setattr__(self, "p", tuple(p))
        if p.size != f.numel_in(2):
            raise ShootingError(f"ForcedSystem.p has {p.size} entries; f takes p of size {f.numel_in(2)}")
        if f.numel_out(0) != f.numel_in(0) or f.numel_in(1) != 1:
            raise ShootingError(f"f must map z ({f.numel_in(0)}) and scalar t to zdot of the size of z; got {f.numel_out(0)}")
        if not 0 <= self.omega_index < p.size:
            raise ShootingError(f"ForcedSystem.omega_index = {self.omega_index}; allowed 0 .. {p.size - 1}")
        if int(self.n_periods) != self.n_periods or self.n_periods < 1:
            raise ShootingError(f"ForcedSystem.n_periods = {self.n_periods}; allowed: an integer >= 1")
        names = tuple(self.parameter_names) or tuple(f"p{i}" for i in range(p.size))
        if len(names) != p.size:
            raise ShootingError(f"ForcedSystem.parameter_names has {len(names)} names for {p.size} parameters")
        object.__setattr__(self, "parameter_names", names)

    @property
    def n(self):
        """Number of states."""
        return self.f.numel_in(0)

    def index(self, parameter):
        """Index of a parameter given by name or index.

        Parameters
        ----------
        parameter : str or int

        Returns
        -------
        int

        Raises
        ------
        ShootingError
            where the name is unknown or the index outside p.
        """
        if isinstance(parameter, str):
            if parameter not in self.parameter_names:
                raise ShootingError(f"parameter {parameter!r} unknown; allowed: {list(self.parameter_names)}")
            return self.parameter_names.index(parameter)
        if not 0 <= int(parameter) < len(self.p):
            raise ShootingError(f"parameter index {parameter}; allowed 0 .. {len(self.p) - 1}")
        return int(parameter)

    def period(self, p=None):
        """The period T (s) at parameters p.

        Parameters
        ----------
        p : array_like, optional
            default the system's.

        Returns
        -------
        float
        """
        p = self.p if p is None else p
        return self.n_periods * 2 * np.pi / p[self.omega_index]



@dataclass
class PeriodicOrbit:
    """A periodic solution and its Floquet stability.

    Attributes
    ----------
    z0 : (n,) state at t = 0;  period : T (s);  p : (n_p,) parameters;  parameter_names : their names
    multipliers : (n,) complex Floquet multipliers, eigenvalues of the monodromy matrix, by decreasing modulus
    monodromy : (n, n) Φ = ∂z(T)/∂z(0)
    stable : all |μ| < 1
    diagnostic : |log det Φ − ∮ tr ∂f/∂z dt| (Liouville's formula), diagnostic_kind "Liouville"
    residual : max |z(T) − z(0)|
    t : (n_samples,) times over one period (s);  z : (n_samples, n) the orbit sampled there
    method : "shooting";  integrator : the integrator and its settings;  nonsmooth : as in the ForcedSystem
    """

    z0: np.ndarray
    period: float
    p: np.ndarray
    parameter_names: tuple
    multipliers: np.ndarray
    monodromy: np.ndarray
    stable: bool
    diagnostic: float
    diagnostic_kind: str
    residual: float
    t: np.ndarray
    z: np.ndarray
    method: str
    integrator: str
    nonsmooth: str
