"""Shooting's verdict on the special points of a whirl branch: each fold, period-doubling, Neimark–Sacker or branch
point, and each change of stability between two points that none of them explains, found by the condensed harmonic
balance (:mod:`rotorgen.runtime.nonlinear.whirl`), is re-examined by shooting (:mod:`rotorgen.runtime.numerics
.limit_cycles`) at the same place.

Harmonic balance truncates the orbit's harmonics and samples the contact forces, which can make false folds and
stability changes where contacts open and close (Krack & Gross 2019, *Harmonic Balance for Nonlinear Vibration
Problems*, ch. 4).  Shooting integrates the equations of motion without truncation: a second method.  One shooting
correction per special point keeps the cost bounded: its Newton runs on the cycle (z₀, ω) and the speed together,
on the hyperplane through the harmonic-balance point orthogonal to the branch's secant there (Keller's
pseudo-arclength condition, which stays regular at a fold; Seydel, *Practical Bifurcation and Stability
Analysis*, 3rd ed. 2010, §4.5), from z₀ of the harmonic-balance orbit.  Its nontrivial multiplier nearest the
harmonic balance's critical one then says where shooting puts the special point:

* period doubling, Neimark–Sacker and a stability change: where |μ| = 1, from |μ| − 1 at the corrected point and
  the rate d|μ|/dλ along the harmonic-balance branch between the neighbouring points;
* fold and branch point: the corrected point's speed (on the hyperplane through the harmonic-balance fold, shooting's
  branch is within second order of its own fold if the two agree), with its multiplier nearest 1.

A special point is confirmed when the two speeds agree within ``tolerance`` (relative) and, for a fold, shooting's
multiplier is within ``multiplier_tol`` of 1; a disagreement, a failed shooting and a point left out for the time
budget are reported as such, with a warning.
"""

import time
import warnings
from dataclasses import dataclass
from typing import Optional

import numpy as np

from rotorgen.runtime.errors import ShootingConvergenceError, ShootingError
from rotorgen.runtime.numerics.spectra import split_trivial

#: The kinds of special point a whirl branch reports, and "stability" for a change between two points.
CHECKED = ("fold", "BP", "PD", "NS", "stability")


@dataclass(frozen=True)
class SpecialCheck:
    """Shooting's verdict on one special point of a whirl branch (speeds in rad/s).

    ``kind`` as :data:`CHECKED`; ``after`` the branch point before it; ``hb_speed``, ``hb_multiplier`` where the
    harmonic balance put it and its critical multiplier there; ``shooting_speed``, ``shooting_multiplier`` shooting's
    (None where shooting failed or was not run); ``confirmed`` whether the two agree within ``tolerance`` (relative
    speed); ``status`` "confirmed", "disagrees", "failed" or "skipped" (the time budget); ``message`` in words;
    ``seconds`` the shooting's wall time.
    """

    kind: str
    after: int
    hb_speed: float
    hb_multiplier: complex
    shooting_speed: Optional[float]
    shooting_multiplier: Optional[complex]
    confirmed: bool
    status: str
    tolerance: float
    message: str
    seconds: float = 0.0


def critical(kind, spectrum, near=None):
    """The multiplier a special point of ``kind`` is about, in ``spectrum`` (nontrivial multipliers).

    Parameters
    ----------
    kind : str
        as :data:`CHECKED`.
    spectrum : array_like of complex
    near : complex, optional
        take the multiplier nearest this instead (to follow one multiplier from point to point).

    Returns
    -------
    complex
    """
    mu = np.asarray(spectrum, complex).ravel()
    if near is not None:
        return complex(mu[np.argmin(np.abs(mu - near))])
    if kind in ("fold", "BP"):
        return complex(mu[np.argmin(np.abs(mu - 1))])
    if kind == "PD":
        return complex(mu[np.argmin(np.abs(mu + 1))])
    if kind == "NS":
        pair = mu[mu.imag > 0]
        mu = pair if pair.size else mu
    return complex(mu[np.argmin(np.abs(np.abs(mu) - 1))])


def sites(branch):
    """(kind, after, u, speed, HB critical multiplier) of every special point of ``branch`` and every change of
    stability between consecutive points with no special point between them (there at the speed where the largest
    |μ| crosses 1 by linear interpolation, u interpolated alike), in the order of the branch."""
    out = [(s.kind, s.after, np.asarray(s.u, float), float(s.lam), critical(s.kind, s.spectrum))
           for s in branch.special if s.kind in CHECKED]
    explained = {s.after for s in branch.special if s.kind in CHECKED}
    for i in range(len(branch.lam) - 1):
        if branch.stable[i] == branch.stable[i + 1] or i in explained:
            continue
        a, b = np.abs(branch.spectrum[i]).max() - 1, np.abs(branch.spectrum[i + 1]).max() - 1
        theta = a / (a - b) if a != b else 0.5
        u = branch.u[i] + theta * (branch.u[i + 1] - branch.u[i])
        lam = branch.lam[i] + theta * (branch.lam[i + 1] - branch.lam[i])
        mu_a = branch.spectrum[i][np.argmax(np.abs(branch.spectrum[i]))]
        out.append(("stability", i, u, float(lam), complex(critical("stability", branch.spectrum[i + 1], mu_a))))
    return sorted(out, key=lambda s: s[1])


def shooting_state(hb, u, speed):
    """z₀ = (q(0), q̇(0)) of the harmonic-balance cycle of unknowns u = (Y, ω) at ``speed``, shape (2n,)."""
    s = hb.solution(u[:-1], u[-1], speed=speed)
    return np.concatenate([s.q(0.0)[:, 0], s.q(0.0, 1)[:, 0]])


class OutOfTime(Exception):
    """The time budget of the confirmation ran out during a shooting correction."""


def correct_on_plane(lc, z_ref, omega, speed, direction, tol=1e-9, max_iter=8, deadline=None):
    """Shooting's cycle on the hyperplane through x* = (z_ref, ω, speed) orthogonal to ``direction``.

    Newton on [G(z₀, ω, λ); dᵀ(x − x*)] = 0, G the shooting residual and the phase condition through ``z_ref``
    (:meth:`rotorgen.runtime.numerics.limit_cycles.LimitCycles.zero_problem`), λ the speed.

    Parameters
    ----------
    lc : LimitCycles
        the shooting problem, one parameter (the speed, rad/s).
    z_ref : ndarray of shape (n,)
        the start and the phase condition's point.
    omega, speed : float
        the start's ω and speed (rad/s).
    direction : ndarray of shape (n + 2,)
        d, in (z₀, ω, λ).
    tol, max_iter : float, int
        converged when max |dx| ≤ tol·(1 + max |x|).
    deadline : float, optional
        a time.perf_counter() value after which no further Jacobian is evaluated (OutOfTime).

    Returns
    -------
    (ndarray of shape (n + 2,), ndarray of shape (n − 1,), float)
        x = (z₀, ω, λ), the nontrivial multipliers (by decreasing modulus) and the trivial one's distance from 1.

    Raises
    ------
    ShootingConvergenceError
        where Newton does not converge (or the integrator's inner solver fails).
    OutOfTime
        where the deadline passed between two iterations.
    """
    n = lc.n
    problem = lc.zero_problem(_Reference(np.asarray(z_ref, float), np.array([float(speed)])), 0)
    x_ref = np.concatenate([z_ref, [omega, speed]])
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    x = x_ref.copy()
    for it in range(1, max_iter + 1):
        if deadline is not None and time.perf_counter() > deadline:
            raise OutOfTime(f"after {it - 1} Newton iteration(s)")
        G, G_x, G_l = problem.evaluate(x[:-1], x[-1])
        A = np.vstack([np.column_stack([G_x, G_l]), d])
        dx = np.linalg.solve(A, -np.append(G, d @ (x - x_ref)))
        x = x + dx
        if not np.all(np.isfinite(x)) or not x[n] > 0:
            break
        if np.max(np.abs(dx)) <= tol * (1 + np.max(np.abs(x))):
            G_x = problem.evaluate(x[:-1], x[-1])[1]
            trivial, rest = split_trivial(np.linalg.eigvals(G_x[:n, :n] + np.eye(n)))
            return x, rest, float(abs(trivial - 1))
    raise ShootingConvergenceError(f"shooting near the special point at {speed:.8g} rad/s: Newton on the cycle and the "
                                   f"speed did not converge in {max_iter} iterations")


@dataclass(frozen=True)
class _Reference:
    """What LimitCycles.zero_problem reads of its start: the phase condition's point and the parameters."""

    z0: np.ndarray
    p: np.ndarray


def check_site(hb, lc, branch, site, tolerance, multiplier_tol, deadline=None):
    """Shooting's verdict on one site of :func:`sites` (module docstring); a SpecialCheck."""
    kind, after, u, lam, mu_hb = site
    t0 = time.perf_counter()
    i, j = after, min(after + 1, len(branch.lam) - 1)
    x_a = np.append(shooting_state(hb, branch.u[i], branch.lam[i]), [branch.u[i, -1], branch.lam[i]])
    x_b = np.append(shooting_state(hb, branch.u[j], branch.lam[j]), [branch.u[j, -1], branch.lam[j]])
    direction = x_b - x_a if np.any(x_b != x_a) else np.eye(x_a.size)[-1]
    z = shooting_state(hb, u, lam)
    try:
        x, rest, trivial_error = correct_on_plane(lc, z, u[-1], lam, direction, deadline=deadline)
    except OutOfTime as exc:
        return SpecialCheck(kind, after, lam, mu_hb, None, None, False, "skipped", tolerance,
                            f"{kind} at {lam:.6g} rad/s: shooting stopped by its time budget ({exc})",
                            time.perf_counter() - t0)
    except (ShootingConvergenceError, ShootingError, np.linalg.LinAlgError) as exc:
        return SpecialCheck(kind, after, lam, mu_hb, None, None, False, "failed", tolerance,
                            f"{kind} at {lam:.6g} rad/s: shooting failed ({exc})", time.perf_counter() - t0)
    mu_sh = critical(kind, rest, near=mu_hb)
    lam_c = float(x[-1])
    if kind in ("fold", "BP"):
        lam_sh = lam_c
        ok = abs(lam_sh - lam) <= tolerance * lam and abs(mu_sh - 1) <= multiplier_tol
        detail = f"|mu - 1| = {abs(mu_sh - 1):.2e} by shooting (allowed {multiplier_tol:.0e})"
    else:  # where |μ| = 1 by the rate of |μ| along the harmonic-balance branch between the neighbouring points
        m_a = abs(critical(kind, branch.spectrum[i], mu_hb))
        m_b = abs(critical(kind, branch.spectrum[j], mu_hb))
        rate = (m_b - m_a) / (branch.lam[j] - branch.lam[i]) if branch.lam[j] != branch.lam[i] else 0.0
        lam_sh = lam_c - (abs(mu_sh) - 1) / rate if rate != 0 else lam_c
        ok = abs(lam_sh - lam) <= tolerance * lam
        detail = f"|mu| = {abs(mu_sh):.6f} by shooting at {lam_c:.6g} rad/s, d|mu|/dspeed = {rate:.3e} s by HB"
    words = "confirmed" if ok else "not confirmed"
    message = (f"{kind} {words}: harmonic balance {lam:.6g} rad/s (mu {mu_hb:.5f}), shooting {lam_sh:.6g} rad/s "
               f"(mu {mu_sh:.5f}; {abs(lam_sh - lam) / lam:.2e} relative, allowed {tolerance:.0e}); {detail}; "
               f"shooting's trivial multiplier {trivial_error:.1e} from 1")
    return SpecialCheck(kind, after, lam, mu_hb, lam_sh, complex(mu_sh), bool(ok), "confirmed" if ok else "disagrees",
                        tolerance, message, time.perf_counter() - t0)


def confirm_special(hb, lc, branch, tolerance=0.01, multiplier_tol=0.01, budget_s=None):
    """Shooting's verdict on every site of ``branch`` (:func:`sites`), in order, within a time budget.

    Parameters
    ----------
    hb : CondensedHarmonicBalance
        the harmonic balance the branch was continued with.
    lc : LimitCycles
        shooting on the same system, its one parameter the branch's (the speed, rad/s).
    branch : Branch
        of :meth:`rotorgen.runtime.numerics.hb_limit_cycles.CondensedLimitCycles.continue_branch`.
    tolerance : float, default 0.01
        relative speed within which the two methods agree.
    multiplier_tol : float, default 0.01
        how far from 1 shooting's multiplier at a fold may be.
    budget_s : float, optional
        wall time (s) after which the sites left are "skipped" (a shooting under way stops at its next Newton
        iteration); default none.

    Returns
    -------
    list of SpecialCheck
        one per site; a warning for every one not confirmed.
    """
    checks, t0 = [], time.perf_counter()
    deadline = None if budget_s is None else t0 + budget_s
    for site in sites(branch):
        if budget_s is not None and time.perf_counter() - t0 > budget_s:
            check = SpecialCheck(site[0], site[1], site[3], site[4], None, None, False, "skipped", tolerance,
                                 f"{site[0]} at {site[3]:.6g} rad/s: not examined by shooting, its time budget of "
                                 f"{budget_s:g} s spent")
        else:
            check = check_site(hb, lc, branch, site, tolerance, multiplier_tol, deadline)
        if not check.confirmed:
            warnings.warn(f"whirl: {check.message}", stacklevel=2)
        checks.append(check)
    return checks
