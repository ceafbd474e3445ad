"""benchmarks/transient_peers.py's IDAS set-up: the rotor as CasADi's semi-explicit DAE (x = (q, v), z = a,
0 = System.residual) integrated by SUNDIALS IDAS reproduces the exact response of a linear Jeffcott rotor.

The rotor: a 20 kg disc at mid-span of a 0.6 m × 40 mm steel shaft (2 Timoshenko elements, its real mass) on two
5e7 N/m bearings, Rayleigh damping C = 5 M + 2e-5 K (the stiffness part damps the bearing nodes' high modes, up to
2.3e4 rad/s, that an undamped model would leave on the imaginary axis, where IDAS's BDF3–5 are not stable), an
unbalance m e = 2e-4 kg·m at 300 rad/s (the gyroscopic coupling on), started from rest at q = 0.

The closed form (a second method: variation of constants for a linear time-invariant state equation; the
unbalance forcing as in Friswell, Penny, Garvey & Lees, *Dynamics of Rotating Machines*, 2010, §2.6 and §3.5): the
equations M q̈ + (C + Ω G) q̇ + K q = Re(F̂ e^{iΩt}) as ż = A z + Re(b̂ e^{iΩt}), z = (q, q̇), whose solution from
z(0) = 0 is
    z(t) = Re(Ẑ e^{iΩt}) − e^{At} Re(Ẑ),  Ẑ = (iΩ I − A)⁻¹ b̂
(the steady harmonic response plus the free response that cancels it at t = 0), with e^{At} by scipy.linalg.expm.
F̂: the unbalance spins from w to v (tests/runtime/linear/test_jeffcott.py), F_w = m e Ω² cos Ωt,
F_v = m e Ω² sin Ωt on the disc node.  IDAS's global error is of the order of its tolerances: measured 4.6e-8 of
the disc's amplitude at 1e-8, 5.7e-11 at 1e-10 (the bounds below leave 20× and 175×: the error must keep falling
with the tolerance, which a wrong equation would not).
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from rotorgen.runtime.forces.linear_bearing import LinearBearing
from rotorgen.runtime.model.rotor import Damping, Disc, Material, Rotor, ShaftSection, Unbalance
from rotorgen.runtime.system.system import System

SPEC = importlib.util.spec_from_file_location("transient_peers", Path(__file__).resolve().parents[2] / "benchmarks" / "transient_peers.py")
peers = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(peers)

ME, OMEGA, T_END = 2e-4, 300.0, 0.05  # kg·m, rad/s, s
DISC_NODE = 1


@pytest.fixture(scope="module")
def jeffcott():
    """(System, output times (s), the exact q on them (N, n), the disc's amplitude (m))."""
    steel = Material(E=2.1e11, rho=7800, G_shear=8.1e10)
    rotor = Rotor(sections=(ShaftSection(0.6, 0.04, steel, n_elements=2),), discs=(Disc(DISC_NODE, 20.0, 0.05, 0.1),),
                  bearings=tuple(LinearBearing(k, 5e7 * np.eye(2), np.zeros((2, 2))) for k in (0, 2)),
                  unbalances=(Unbalance(DISC_NODE, ME, 0.0),), damping=Damping(alpha=5.0, beta=2e-5))
    system = System(rotor)
    n = system.n
    M, C, K = system.M, system.C + OMEGA * system.G, system.K
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    F_hat = np.zeros(n, complex)
    F_hat[4 * DISC_NODE], F_hat[4 * DISC_NODE + 1] = -1j * ME * OMEGA**2, ME * OMEGA**2  # v: sin Ωt, w: cos Ωt
    Z_hat = np.linalg.solve(1j * OMEGA * np.eye(2 * n) - A, np.concatenate([np.zeros(n), np.linalg.solve(M, F_hat)]))
    grid = np.linspace(T_END / 200, T_END, 200)
    exact = np.array([(Z_hat * np.exp(1j * OMEGA * t)).real - scipy.linalg.expm(A * t) @ Z_hat.real for t in grid])[:, :n]
    return system, grid, exact, np.abs(exact[:, 4 * DISC_NODE : 4 * DISC_NODE + 2]).max()


@pytest.mark.parametrize("tol, bound", [(1e-8, 1e-6), (1e-10, 1e-8)])
def test_idas_integrates_linear_jeffcott_to_closed_form(jeffcott, tol, bound):
    system, grid, exact, amplitude = jeffcott
    n = system.n
    # abstol = tol × each component's size: the disc's amplitude, times Ω for rates and Ω² for accelerations
    scale = np.concatenate([np.full(n, amplitude), np.full(n, amplitude * OMEGA), np.full(n, amplitude * OMEGA**2)])
    q, stats, _ = peers.run_idas(peers.idas(system, grid, tol, scale), system, np.zeros(n), [OMEGA, 0.0])
    disc = slice(4 * DISC_NODE, 4 * DISC_NODE + 2)
    assert np.abs(q[:, disc] - exact[:, disc]).max() <= bound * amplitude
    assert stats["nsteps"] > 0


def test_consistent_acceleration_solves_the_residual(jeffcott):
    """a₀ = −M_eff⁻¹ r(q₀, q̇₀, 0): the residual vanishes at it (r is affine in q̈), here at a displaced, moving start."""
    system, *_ = jeffcott
    rng = np.random.default_rng(3)
    q0, qd0 = 1e-5 * rng.standard_normal(system.n), 1e-3 * rng.standard_normal(system.n)
    a0 = peers.consistent_acceleration(system, q0, qd0, [OMEGA, 0.0])
    r = np.asarray(system.residual(q0, qd0, a0, 0.0, [OMEGA, 0.0])).ravel()
    assert np.abs(r).max() <= 1e-12 * np.abs(system.M @ a0).max()
