"""The shooting residual r(u, p) and its Jacobian as CasADi functions, for
:class:`~rotorgen.runtime.numerics.shooting.Shooting`: from the Gauss–Legendre segments of
:mod:`rotorgen.runtime.numerics.collocation` (their step-by-step sensitivities and stage residuals) or from CasADi's
CVODES integrator (AD), and compiled as one library."""

from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np

from rotorgen.runtime.compile import compiled
from rotorgen.runtime.numerics.collocation import CollocationSegment


@dataclass(frozen=True)
class ShootingFunctions:
    """The functions of one shooting problem.

    Attributes
    ----------
    residual : ``shooting_residual(u, p) -> r`` (n·N)
    jacobian : ``shooting_jacobian(u, p) -> (r, r_u, r_p, trace_integral)``
    checked_residual, checked_jacobian : the same with one more output, ``stage_residual`` (1, N·steps), each
        collocation step's max |G| / (1 + max |X|) (1 × 0 for CVODES), for the caller to check
    dae : the integrator's problem {"x": z, "p": P, "t": τ, "ode": T f, "quad": T tr ∂f/∂z}, P = (p, τ₀ of the segment)
    steps : steps per segment;  description : the integrator and its settings
    collocation : the CollocationSegment of one segment (None for CVODES)
    segment : CasADi's CVODES integrator over one segment (None for collocation)
    """

    residual: ca.Function
    jacobian: ca.Function
    checked_residual: ca.Function
    checked_jacobian: ca.Function
    dae: dict
    steps: int
    description: str
    collocation: Optional[CollocationSegment]
    segment: Optional[ca.Function]


def shooting_functions(system, n_segments, integrator, n_steps, degree, tol) -> ShootingFunctions:
    """The functions of shooting ``system`` (a ForcedSystem) with N = ``n_segments`` segments.

    Parameters
    ----------
    system : ForcedSystem
    n_segments : int
    integrator : "collocation" or "cvodes"
    n_steps, degree : collocation steps per forcing period and Gauss–Legendre stages
    tol : CVODES's abstol = reltol

    Returns
    -------
    ShootingFunctions
    """
    n, N, n_p = system.n, n_segments, len(system.p)
    z, tau, P = ca.SX.sym("z", n), ca.SX.sym("tau"), ca.SX.sym("p", n_p + 1)
    T = system.n_periods * 2 * ca.pi / P[system.omega_index]
    zdot = system.f(z, T * (P[n_p] + tau), P[:n_p])
    dae = {"x": z, "p": P, "t": tau, "ode": T * zdot, "quad": T * ca.trace(ca.jacobian(zdot, z))}
    steps = max(1, int(np.ceil(n_steps * system.n_periods / N)))
    u, pm = ca.MX.sym("u", n * N), ca.MX.sym("p", n_p)
    collocation = segment = None
    if integrator == "collocation":
        description = f"collocation (Gauss-Legendre, degree {degree}, {steps} steps per segment, {N} segment(s))"
        collocation = CollocationSegment(ca.Function("shooting_dae", [z, tau, P], [dae["ode"], dae["quad"]]), n_p,
                                         steps, 1.0 / (N * steps), int(degree))
        (r, r_u, r_p, quad, stage), (r_only, stage_only) = _collocation_outputs(collocation, n, N, u, pm)
    else:
        description = f"cvodes (abstol = reltol = {tol:g}, {N} segment(s))"
        segment = cvodes(dae, tol, "segment", 1.0 / N)
        (r, r_u, r_p, quad, stage), (r_only, stage_only) = _integrator_outputs(segment, n, N, u, pm)
    names = ["r", "r_u", "r_p", "trace_integral"]
    return ShootingFunctions(
        residual=ca.Function("shooting_residual", [u, pm], [r_only], ["u", "p"], ["r"]),
        jacobian=ca.Function("shooting_jacobian", [u, pm], [r, r_u, r_p, quad], ["u", "p"], names),
        checked_residual=ca.Function("shooting_residual_checked", [u, pm], [r_only, stage_only], ["u", "p"],
                                     ["r", "stage_residual"]),
        checked_jacobian=ca.Function("shooting_jacobian_checked", [u, pm], [r, r_u, r_p, quad, stage], ["u", "p"],
                                     names + ["stage_residual"]),
        dae=dae, steps=steps, description=description, collocation=collocation, segment=segment)


def cvodes(dae, tol, name, tf, grid=None):
    """CasADi's CVODES integrator of ``dae`` from τ = 0 to ``tf`` (or over ``grid``), abstol = reltol = ``tol``."""
    opts = {"abstol": tol, "reltol": tol, "fsens_err_con": True, "max_num_steps": 10**6}
    return ca.integrator(name, "cvodes", dae, 0.0, tf if grid is None else list(grid), opts)


def _collocation_outputs(collocation, n, N, u, pm):
    """(r, r_u, r_p, trace integral, stage residuals) and (r, stage residuals) of the Gauss–Legendre segments: each
    segment's Φ_k and Ψ_k from its step-by-step sensitivities, r_u = diag(Φ_k) − (I on the next segment's block)."""
    full, alone = [], []
    for k in range(N):
        full.append(collocation.sensitivity(u[k * n:(k + 1) * n], ca.vertcat(pm, k / N)))
        alone.append(collocation.flow(u[k * n:(k + 1) * n], ca.vertcat(pm, k / N)))
    zf, Phi, Psi, qf, stage = zip(*full)
    shift = ca.sparsify(ca.DM(np.kron(np.roll(np.eye(N), 1, axis=1), np.eye(n))))  # u ↦ u_{k+1} on row block k
    u_next = ca.mtimes(shift, u)
    return ((ca.vertcat(*zf) - u_next, ca.diagcat(*Phi) - shift, ca.vertcat(*Psi), sum(qf), ca.horzcat(*stage)),
            (ca.vertcat(*[a[0] for a in alone]) - u_next, ca.horzcat(*[a[2] for a in alone])))


def _integrator_outputs(segment, n, N, u, pm):
    """The same outputs through CasADi's integrator and its AD sensitivities, with no stage residuals (1 × 0)."""
    r, quad = [], 0
    for k in range(N):
        out = segment(x0=u[k * n:(k + 1) * n], p=ca.vertcat(pm, k / N))
        r.append(out["xf"] - u[((k + 1) % N) * n:((k + 1) % N + 1) * n])
        quad += out["qf"]
    r = ca.vertcat(*r)
    J = ca.jacobian(r, ca.vertcat(u, pm))  # one joint Jacobian: about 3x cheaper than r_u and r_p apart
    none = ca.DM.zeros(1, 0)
    return (r, J[:, :n * N], J[:, n * N:], quad, none), (r, none)


def compiled_pair(residual, jacobian):
    """(residual, jacobian) evaluated from one compiled library, a switch on its first input (0 the residual, else
    the Jacobian; the residual's case fills the Jacobian's outputs with zeros), so that the code they share (a
    collocation step, its Newton solver) is compiled once: 40 % less compiling than two libraries.

    Parameters
    ----------
    residual, jacobian : casadi.Function
        ``(u, p) -> (r, stage_residual)`` and ``(u, p) -> (r, r_u, r_p, trace_integral, stage_residual)``.

    Returns
    -------
    (casadi.Function, casadi.Function)
        with the same inputs and outputs, calling the compiled library.
    """
    u, p = jacobian.mx_in(0), jacobian.mx_in(1)
    r, stage = residual(u, p)
    padded = ca.Function("shooting_residual_padded", [u, p],
                         [r] + [ca.MX(jacobian.sparsity_out(i)) for i in (1, 2, 3)] + [stage])
    both = compiled(ca.Function.conditional("shooting_functions", [padded], jacobian))
    alone = both(0, u, p)
    return (ca.Function("shooting_residual_compiled", [u, p], [alone[0], alone[4]], ["u", "p"], residual.name_out()),
            ca.Function("shooting_jacobian_compiled", [u, p], both(1, u, p), ["u", "p"], jacobian.name_out()))
