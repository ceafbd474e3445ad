"""One strobed transient run: the rotor integrated at one speed, one coordinate sampled once per period.

The sampling period T is one revolution (T = 2π/Ω, the Poincaré section of the unbalance-forced rotor), one ball
pass (T = 2π/(N_b c Ω), the period of the varying compliance) or any T(Ω).  The samples are the coordinate at
t = kT by cubic Hermite interpolation of (q, q̇) between steps (fourth order in h, where linear interpolation's
O(h²) error would smear a single periodic point into a short line).  This is the point of a brute-force
bifurcation diagram (:mod:`rotorgen.runtime.studies.bifurcation_diagram`) and of its Dask task
(:class:`rotorgen.runtime.studies.poincare_point.PoincarePoint`).

The time step's compiled code takes the speed as an input (one compiled function serves every speed, cached on
disk), but a point that compiles first pays for it: ``compile="auto"`` compiles to C only for runs of more than
:data:`COMPILE_MIN_STEPS` steps and otherwise uses CasADi's virtual machine (on the bundled turbocharger compiling
costs about 3–5 s, the virtual machine about 50 µs per step).
"""

import time
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from rotorgen.runtime.errors import ModelError
from rotorgen.runtime.nonlinear import equilibria
from rotorgen.runtime.system.system import System
from rotorgen.runtime.transient import integrate
from rotorgen.runtime.system.static import linear_guess

SAMPLINGS = ("revolution", "ball_pass")
#: Runs of more steps than this are compiled to C (see the module docstring).
COMPILE_MIN_STEPS = 50_000


@dataclass(frozen=True)
class Options:
    """The settings of one strobed run of :func:`run_point`: sampled ``node`` and ``dof``, length ``t_end`` (s),
    step ``h`` (s), start-up fraction ``skip``, ``sampling``, integration ``scheme``, ``start`` state and
    ``compile``."""

    node: int
    dof: str
    t_end: float
    h: float
    skip: float
    sampling: object
    scheme: integrate.Scheme
    start: str
    compile: object


def sampling_period(rotor, speed, sampling):
    """The sampling period: "revolution" 2π/Ω, "ball_pass" 2π/(N_b c Ω) of the first ball bearing (c its cage
    ratio r_i/(r_i + r_o)), or ``sampling(speed)`` for a callable.

    Parameters
    ----------
    rotor : Rotor
        the model (its first ball bearing for "ball_pass"; ModelError if it has none).
    speed : float
        rotor speed Ω (rad/s).
    sampling : str or callable
        one of SAMPLINGS, or a function speed (rad/s) -> period (s).

    Returns
    -------
    float
        T (s).
    """
    if callable(sampling):
        return float(sampling(speed))
    if sampling == "revolution":
        return 2 * np.pi / speed
    if sampling == "ball_pass":
        passes = [e[1] for e in (f.excitation() for f in rotor.forces) if e is not None]  # cycles a revolution
        if not passes:
            raise ModelError("sampling = 'ball_pass': the rotor has no ball bearing; allowed: 'revolution' or a function of the speed")
        return 2 * np.pi / (passes[0] * speed)
    raise ModelError(f"sampling = {sampling!r}; allowed: {', '.join(map(repr, SAMPLINGS))} or a function speed -> period (s)")


def strobe(tr, node, dof, period, skip):
    """Coordinate ``dof`` of ``node`` at t = kT after the first ``skip`` fraction of ``tr``, by cubic Hermite
    interpolation of its displacement and velocity.

    Parameters
    ----------
    tr : Transient
        the run (:func:`rotorgen.runtime.transient.integrate.run`).
    node : int
        the sampled node.
    dof : str
        one of DOF_NAMES.
    period : float
        T (s).
    skip : float
        the fraction of the run left out, from 0 to below 1.

    Returns
    -------
    times, values : ndarray
        t = kT (s) within the kept part and the coordinate there (m or rad); NaN where fewer than two finite
        steps are kept.
    """
    i = tr.system.rotor.dof(node, dof)
    start = tr.t[0] + skip * (tr.t[-1] - tr.t[0])
    times = np.arange(np.ceil(start / period - 1e-9), np.floor(tr.t[-1] / period + 1e-9) + 1) * period
    slack = 1e-9 * period  # a sample on the last step is kept despite round-off in k T
    times = times[(times >= start - slack) & (times <= tr.t[-1] + slack)]
    keep = (tr.t >= start - 2 * tr.h) & np.isfinite(tr.qd[:, i])
    if len(times) == 0 or keep.sum() < 2:
        return times, np.full(len(times), np.nan)
    spline = CubicHermiteSpline(tr.t[keep], tr.q[keep, i], tr.qd[keep, i])
    return times, spline(times)


def _start_state(system, speed, start):
    n = system.n
    if start == "rest":
        return np.zeros(n), np.zeros(n)
    # The averaged-bearing equilibrium without unbalance (16 points suffice for a start).
    auto = equilibria.autonomous(system, "averaged", quadrature=16)
    return equilibria.solve(auto, speed, linear_guess(system))[0], np.zeros(n)


def run_point(system_or_rotor, speed, state, opts):
    """One strobed transient run; never raises but on Ctrl-C (a failure is a point with status "failed").

    Parameters
    ----------
    system_or_rotor : System or Rotor
        the model (a Rotor gets its System built here).
    speed : float
        rotor speed Ω (rad/s), > 0.
    state : tuple or None
        the start (q, q̇), or None for ``opts.start``.
    opts : Options
        the run's settings.

    Returns
    -------
    tuple
        (samples, period (s), status, message, q_end, qd_end, wall time (s)); q_end and qd_end None unless the
        run completed.
    """
    clock = time.perf_counter()
    try:
        system = system_or_rotor if isinstance(system_or_rotor, System) else System(system_or_rotor)
        period = sampling_period(system.rotor, speed, opts.sampling)
        if not (speed > 0 and period > 0):
            raise ModelError(f"speed = {speed} rad/s, sampling period = {period} s: both must be positive")
        t_run = np.ceil(opts.t_end / period - 1e-9) * period
        q0, v0 = state if state is not None else _start_state(system, speed, opts.start)
        steps = int(round(t_run / opts.h))
        compile = steps > COMPILE_MIN_STEPS if opts.compile == "auto" else bool(opts.compile)
        tr = integrate.run(system, opts.scheme, h=opts.h, t_end=steps * opts.h, speed=speed, q0=q0, v0=v0, compile=compile)
        _, samples = strobe(tr, opts.node, opts.dof, period, opts.skip)
        status = tr.status
        ok = tr.status == "completed"
        return (samples, period, status, tr.message, tr.q[-1] if ok else None, tr.qd[-1] if ok else None,
                time.perf_counter() - clock)
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # recorded per point, not dropped: the sweep goes on
        return (np.zeros(0), np.nan, "failed", f"{type(exc).__name__}: {exc}", None, None, time.perf_counter() - clock)

