"""The implicit time-integration schemes: Newmark (average acceleration), HHT-α, Houbolt and SDIRK4.

Each is written as affine maps of the step's unknown displacement (docs/transient.md, "Schemes"):
``v = c_v q + v₀``, ``a = c_a q + a₀``; :meth:`Scheme.coefficients` gives (c_v, c_a).
"""

from dataclasses import dataclass

import numpy as np

from rotorgen.runtime.errors import IntegrationError

SCHEMES = ("newmark", "hht", "houbolt", "sdirk")
# SDIRK4 of Hairer & Wanner, *Solving ODEs II*, §IV.6, Eq. (6.16): 5 stages, order 4, L-stable,
# stiffly accurate (its last stage is the step's end), every diagonal entry γ = 1/4.
SDIRK_GAMMA = 0.25
SDIRK_A = np.array([[1 / 4, 0, 0, 0, 0],
                    [1 / 2, 1 / 4, 0, 0, 0],
                    [17 / 50, -1 / 25, 1 / 4, 0, 0],
                    [371 / 1360, -137 / 2720, 15 / 544, 1 / 4, 0],
                    [25 / 24, -49 / 48, 125 / 16, -85 / 12, 1 / 4]])
SDIRK_C = SDIRK_A.sum(axis=1)  # the stages' times, in steps: 1/4, 3/4, 11/20, 1/2, 1


@dataclass(frozen=True)
class Scheme:
    """A time-integration scheme: ``name`` (one of ``SCHEMES``) and, for HHT, ``alpha`` (−1/3 <= α <= 0).

    HHT-α is Hilber, Hughes & Taylor (1977) with β = (1 − α)²/4, γ = (1 − 2α)/2; α = 0 is Newmark's
    average-acceleration rule.
    """

    name: str = "newmark"
    alpha: float = 0.0

    def __post_init__(self):
        if self.name not in SCHEMES:
            raise IntegrationError(f"scheme {self.name!r}: allowed are {', '.join(SCHEMES)}")
        if self.name == "hht" and not -1 / 3 <= self.alpha <= 0:
            raise IntegrationError(f"scheme hht: alpha = {self.alpha}; allowed is -1/3 <= alpha <= 0")
        if self.name != "hht" and self.alpha != 0:
            raise IntegrationError(f"scheme {self.name}: alpha is only for 'hht'")

    @property
    def beta(self):
        """Newmark's β = (1 − α)²/4."""
        return (1 - self.alpha) ** 2 / 4

    @property
    def gamma(self):
        """Newmark's γ = (1 − 2α)/2."""
        return (1 - 2 * self.alpha) / 2

    def coefficients(self, h):
        """(c_v, c_a): ∂v_{n+1}/∂q_{n+1} and ∂a_{n+1}/∂q_{n+1} for the step h (for SDIRK, of a stage:
        V_i = (Q_i − q̂_i)/(γ h), A_i = (V_i − v̂_i)/(γ h)).

        Parameters
        ----------
        h : float
            The step (s).

        Returns
        -------
        (float, float)
            c_v (1/s) and c_a (1/s²).
        """
        if self.name == "houbolt":
            return 11 / (6 * h), 2 / h**2
        if self.name == "sdirk":
            return 1 / (SDIRK_GAMMA * h), 1 / (SDIRK_GAMMA * h) ** 2
        return self.gamma / (self.beta * h), 1 / (self.beta * h**2)
