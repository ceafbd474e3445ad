"""The linear part of a condensed harmonic balance, per ω: the receptances H_k = S Z_k⁻¹ Sᵀ of the nonlinear
coordinates, the linear response to the excitation, and their derivatives (docs/harmonic_balance.md).

Z_k(ω) = K − (kω)² M + ikω (D + speed·D_ω).  Where the linear part does not depend on the speed (D_ω = 0) and its
state-space modes are well conditioned, the receptances are the modal expansion (exact with all 2n modes); else H + 1
complex n × n solves per ω, whose errors say what is singular.
"""

import numpy as np

from rotorgen.runtime.errors import ModelError


class Receptances:
    """The receptances of one :class:`rotorgen.runtime.numerics.hb_condensed.CondensedHarmonicBalance` ``hb``, with
    the cache of the last two frequencies and of an excitation whose harmonics do not depend on ω.

    Attributes
    ----------
    modes : the modal data (λ, V's rows at all and at the nonlinear coordinates, V⁻¹[0; M⁻¹]) of the linear part, or
        None where the direct solves are used
    """

    def __init__(self, hb):
        self.hb = hb
        self._cache, self._g_value = {}, None
        self.modes = self._modal()

    def _modal(self):
        """The state-space modes (λ, V) of the linear part, where it does not depend on ω (D_ω = 0) and they are
        well conditioned: Z(iν)⁻¹ = [I 0] V (iν − Λ)⁻¹ V⁻¹ [0; M⁻¹], exact with all 2n modes.  None otherwise
        (then the receptances come from direct solves, whose errors say what is singular)."""
        if np.any(self.hb.D_omega):
            return None
        try:
            md = self.hb.lawson.state_modes(0.0)  # the decomposition the monodromy uses too
        except ModelError:
            return None
        lam = md["lam"]
        if md["cond"] > 1e8 or np.min(np.abs(lam)) < 1e-12 * np.max(np.abs(lam)):
            return None  # (nearly) defective, or a rigid-body mode
        n, S = self.hb.n, self.hb.nl_dofs
        return dict(lam=lam, top=md["V"][:n], left=md["V"][:n][S], right=md["right"], right_S=md["right"][:, S])

    def excitation(self, omega):
        """f̂_ex and its total ω-derivative (at fixed τ) as complex harmonics; not to be modified (cached).

        Parameters
        ----------
        omega : float
            ω (rad/s).

        Returns
        -------
        (ndarray of shape (H+1, n), ndarray of shape (H+1, n))
            complex; zeros where there is no excitation.
        """
        if self.hb._g is None:
            zero = np.zeros((self.hb.H + 1, self.hb.n), complex)
            return zero, zero
        if self._g_value is not None:
            return self._g_value
        t = self.hb.tau / omega
        g, gt, gw = self.hb._g(t.reshape(1, -1), omega)
        out = self.hb._complex((g @ self.hb.E_inv.T).T), self.hb._complex(((gw - gt * t / omega) @ self.hb.E_inv.T).T)
        if self.hb._g_fixed:
            self._g_value = out
        return out

    def linear(self, omega, speed=None):
        """Receptances H_k and the linear response Y_ex,k, with their ω-derivatives, at ``omega``.

        Cached for two values.

        Parameters
        ----------
        omega : float
            ω (rad/s).
        speed : float, optional
            the factor of D_ω when it is not ω (a limit cycle's speed parameter); then the ω-derivatives are at fixed
            speed and sHc, sYex are the speed-derivatives.

        Returns
        -------
        dict of ndarray
            ``Hc``, ``dHc`` (H+1, m, m) and ``Yex``, ``dYex`` (H+1, m), complex; with ``speed`` also ``sHc``, ``sYex``.
        """
        key = (float(omega), None if speed is None else float(speed))
        if key in self._cache:
            return self._cache[key]
        F_ex, dF_ex = self.excitation(omega)
        k = np.arange(self.hb.H + 1)
        if self.modes is not None:  # modal expansion: O((H + 1)·2n·m²)
            md = self.modes
            d = 1.0 / (1j * k[:, None] * omega - md["lam"])  # (H+1, 2n)
            dd = -1j * k[:, None] * d**2
            ex = F_ex @ md["right"].T  # (H+1, 2n): V⁻¹[0; M⁻¹] f̂_ex,k
            dex = dF_ex @ md["right"].T
            L, Rs = md["left"], md["right_S"]
            data = dict(Hc=np.einsum("ar,kr,rb->kab", L, d, Rs), Yex=(d * ex) @ L.T,
                        dHc=np.einsum("ar,kr,rb->kab", L, dd, Rs), dYex=(dd * ex + d * dex) @ L.T)
            if speed is not None:  # D_ω = 0: the linear part does not depend on the speed
                data.update(sHc=np.zeros_like(data["Hc"]), sYex=np.zeros_like(data["Yex"]))
        else:
            data = self._direct(omega, F_ex, dF_ex, speed)
        if len(self._cache) > 1:
            self._cache.clear()
        self._cache[key] = data
        return data

    def _Z(self, omega, speed=None):
        k = np.arange(self.hb.H + 1)[:, None, None]
        speed = omega if speed is None else speed
        return self.hb.K - (k * omega) ** 2 * self.hb.M + 1j * k * omega * (self.hb.D + speed * self.hb.D_omega)

    def solve_Z(self, omega, rhs, speed=None):
        """Z_k⁻¹ rhs_k for every harmonic, with a clear error where Z_k is singular.

        Parameters
        ----------
        omega : float
            ω (rad/s).
        rhs : ndarray of shape (H+1, n, k)
            the right-hand sides, complex.
        speed : float, optional
            the factor of D_ω when it is not ω.

        Returns
        -------
        ndarray of shape (H+1, n, k)
            complex.

        Raises
        ------
        ModelError
            where Z_k = K − (kω)²M + ikωD is singular.
        """
        Z = self._Z(omega, speed)
        try:
            X = np.linalg.solve(Z, rhs)
        except np.linalg.LinAlgError:
            X = None
        if X is None or not np.all(np.isfinite(X)) or np.max(np.abs(X)) * np.max(np.abs(Z)) > 1e13 * np.max(np.abs(rhs)):
            raise ModelError(
                f"condensed harmonic balance at ω = {omega:.8g} rad/s: the linear part Z_k = K − (kω)²M + ikωD is "
                "singular (the linear system has an undamped mode there, or K a rigid-body mode); set stiffness_shift "
                "(N/m) to a stiffness of the order of the nonlinear forces' (docs/harmonic_balance.md)"
            )
        return X

    def _direct(self, omega, F_ex, dF_ex, speed=None):
        """The receptances by H + 1 complex n × n solves (D_ω ≠ 0, or ill-conditioned modes); with ``speed``, the
        ω-derivatives at fixed speed and the speed-derivatives too."""
        n, m, S = self.hb.n, self.hb.m, self.hb.nl_dofs
        k = np.arange(self.hb.H + 1)[:, None, None]
        s = omega if speed is None else speed
        dZ_w = -2 * k**2 * omega * self.hb.M + 1j * k * (self.hb.D + s * self.hb.D_omega)  # ∂Z/∂ω at fixed speed
        dZ_s = 1j * k * omega * self.hb.D_omega  # ∂Z/∂speed
        rhs = np.zeros((self.hb.H + 1, n, m + 1), complex)
        rhs[:, S, np.arange(m)] = 1.0
        rhs[:, :, m] = F_ex
        X = self.solve_Z(omega, rhs, speed)  # Z⁻¹[Sᵀ, f̂_ex]
        if speed is None:  # the speed is ω: one total derivative
            drhs = -(dZ_w + dZ_s) @ X
            drhs[:, :, m] += dF_ex
            dX = self.solve_Z(omega, drhs)
            return dict(Hc=X[:, S, :m], Yex=X[:, S, m], dHc=dX[:, S, :m], dYex=dX[:, S, m])
        drhs = np.concatenate([-dZ_w @ X, -dZ_s @ X], axis=2)
        drhs[:, :, m] += dF_ex
        dX = self.solve_Z(omega, drhs, speed)
        return dict(Hc=X[:, S, :m], Yex=X[:, S, m], dHc=dX[:, S, :m], dYex=dX[:, S, m],
                    sHc=dX[:, S, m + 1:2 * m + 1], sYex=dX[:, S, 2 * m + 1])
