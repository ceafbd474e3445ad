"""The nonlinear-analysis commands: ``continue`` (periodic orbits of the forced rotor continued in speed, by
shooting or harmonic balance, with Floquet stability) and ``whirl`` (the seal-whirl limit cycles past the Hopf point
of the equilibrium, by the condensed harmonic balance)."""

import math
import time

from rotorgen.runtime.api.nonlinear import CONFIRM_BUDGET_S, CONFIRM_STEPS, whirl
from rotorgen.runtime.api.periodic import continuation
from rotorgen.runtime.cli import options
from rotorgen.runtime.cli.common import Job, add_common, node_option
from rotorgen.runtime.errors import OptionError
from rotorgen.runtime.interrupts import say_kept
from rotorgen.runtime.progress import Progress
from rotorgen.runtime.units import RPM_PER_RAD_S

#: The branch file of a running continuation is rewritten at most this often (s): _kept_in.
KEEP_EVERY_S = 10.0


def add_continue(p):
    """Options of ``rotorgen continue``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        the command's parser.
    """
    add_common(p)
    p.add_argument("--speeds-rpm", type=options.speed_range(), default=(10000.0, 20000.0), metavar="START:END",
                   help="start and end speed (rpm) of the continuation, END above or below START; default 10000:20000")
    p.add_argument("--node", metavar="NODE", type=options.nonnegative_int, default=None,
                   help="node of the amplitude, numbered as in the model file (default: the last disc's)")
    p.add_argument("--dof", choices=("v", "w"), default="v", help="coordinate of the amplitude (default v)")
    p.add_argument("--steps-per-cycle", metavar="N", type=options.positive_int, default=32,
                   help="collocation steps per cycle of the fastest excitation (default 32; check by doubling)")
    p.add_argument("--segments", metavar="N", type=options.positive_int, default=None,
                   help="shooting segments (default: one per revolution of the common period, at least 1)")
    p.add_argument("--arc-step", metavar="H", type=options.positive_float, default=0.05,
                   help="largest continuation step, a dimensionless arclength in the unknowns and the speed scaled by "
                        "their start values: about the relative change of speed per step (default 0.05)")
    p.add_argument("--max-points", metavar="N", type=options.points, default=100, help="most points on the branch (default 100)")
    p.add_argument("--method", choices=("shooting", "hb"), default="shooting",
                   help="shooting (default) or harmonic balance with Hill stability; its folds are confirmed by shooting")
    p.add_argument("--harmonics", metavar="H", type=options.positive_int, default=None,
                   help="harmonic balance: harmonics of the common period's frequency (default 16 per cycle of the fastest excitation)")
    p.add_argument("--samples", metavar="N", type=options.positive_int, default=None,
                   help="harmonic balance: AFT time samples per period (default: 16 per fastest cycle, at least 4H+1, "
                        "a power of 2; given: at least 2H+1)")
    p.add_argument("--condensed", action="store_true",
                   help="harmonic balance: unknowns on the bearing and seal coordinates only (the shaft solved exactly "
                        "by its receptances), stability from the monodromy along each orbit instead of Hill's method")
    p.set_defaults(check_options=check_continue)


def check_continue(args):
    """continue: the harmonic balance's options only with --method hb, samples >= 2H + 1.

    Parameters
    ----------
    args : argparse.Namespace
        the parsed options.

    Raises
    ------
    OptionError
        where one of these does not hold.
    """
    if args.method != "hb":
        given = [f for f, v in (("--harmonics", args.harmonics), ("--samples", args.samples), ("--condensed", args.condensed or None))
                 if v is not None]
        if given:
            raise OptionError(f"{', '.join(given)}: options of the harmonic balance; allowed with --method hb only")
    if args.harmonics is not None and args.samples is not None and args.samples < 2 * args.harmonics + 1:
        raise OptionError(f"--samples {args.samples} for --harmonics {args.harmonics}: allowed at least 2H + 1 = "
                          f"{2 * args.harmonics + 1}")


def add_whirl(p):
    """Options of ``rotorgen whirl``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        the command's parser.
    """
    add_common(p)
    p.add_argument("--speeds-rpm", type=options.speed_range(start_optional=True, ascending=True), default=(None, 15000.0),
                   metavar="[START]:END",
                   help="start and end speed (rpm), START past the Hopf point of the seal whirl, below END; default :15000 "
                        "(START left out: 1.04 × the Hopf point's speed)")
    p.add_argument("--harmonics", metavar="H", type=options.positive_int, default=5,
                   help="harmonics of the whirl frequency (default 5; check by raising it)")
    p.add_argument("--amplitude", metavar="METRES", type=options.positive_float, default=1e-5,
                   help="amplitude (m) of the critical mode in the start guess, default 1e-5")
    p.add_argument("--arc-step", metavar="H", type=options.positive_float, default=60.0,
                   help="largest continuation step, an arclength in (harmonic amplitudes in m, whirl frequency and speed "
                        "in rad/s): about the change of speed per step in rad/s (default 60, about 573 rpm)")
    p.add_argument("--max-points", metavar="N", type=options.points, default=100, help="most points on the branch (default 100)")
    p.add_argument("--node", metavar="NODE", type=options.nonnegative_int, default=None,
                   help="node of the amplitude, numbered as in the model file (default: the first seal's)")
    p.add_argument("--bearings", choices=("averaged", "linear"), default="averaged",
                   help="ball bearings: Hertz force averaged over a ball pass (default) or their linear stiffness")
    p.add_argument("--no-confirm", action="store_true",
                   help="do not re-examine the branch's special points (folds, period doubling, Neimark-Sacker, "
                        "stability changes) by shooting")
    p.add_argument("--confirm-steps", metavar="N", type=options.positive_int, default=CONFIRM_STEPS,
                   help=f"Gauss-Legendre steps a period of the shooting that confirms (default {CONFIRM_STEPS})")
    p.add_argument("--confirm-budget", metavar="SECONDS", type=options.positive_float, default=CONFIRM_BUDGET_S,
                   help=f"wall time of that shooting, after which the special points left are reported as not "
                        f"examined (default {CONFIRM_BUDGET_S:g})")


def continue_command(args):
    """Periodic orbits of the forced rotor continued in speed by shooting, with Floquet stability per point.

    Parameters
    ----------
    args : argparse.Namespace
        the parsed options.

    Returns
    -------
    int
        0 for a completed branch, 1 for one not completed, or the exit status of an interruption (the points kept).
    """
    job = Job(args)
    hb = args.method == "hb"
    start_rpm, end_rpm = args.speeds_rpm
    path = job.file("continuation_hb.nc" if hb else "continuation.nc")
    what = "continuation (harmonic balance)" if hb else "continuation"
    with _PointReport(what, start_rpm, end_rpm, args.max_points) as progress:
        result = continuation(job.api, start_rpm, end_rpm, args.method, node_option(job.rotor, args.node, None),
                              args.dof, args.steps_per_cycle, args.segments, args.arc_step, args.max_points,
                              args.harmonics, args.samples, args.condensed, progress=progress, on_point=_kept_in(path))
    result.to_netcdf(path)
    if not hb:
        result.start.to_netcdf(job.file("orbit_start.nc"))
    if job.plots:
        job.plot("branch_hb.png" if hb else "branch.png", result.plot)
        if not hb:
            job.plot("floquet_start.png", result.start.plot_multipliers)
            job.plot("floquet_end.png", result.orbit_at(-1).plot_multipliers)
    job.summary["continue"] = result.to_dict()
    return _ended(job, result)


def whirl_command(args):
    """The seal-whirl limit cycles of the balanced rotor past the Hopf point of its equilibrium.

    Continued in speed by the condensed harmonic balance, with Floquet stability per point (whirl.autonomous_hb).

    Parameters
    ----------
    args : argparse.Namespace
        the parsed options.

    Returns
    -------
    int
        0 for a completed branch, 1 for one not completed, or the exit status of an interruption (the points kept).

    Raises
    ------
    ModelError
        where the rotor has no seal, the equilibrium has no Hopf point below END of --speeds-rpm, or START does
        not lie between the Hopf point and END.
    ConvergenceError
        where no whirl cycle is found at the start speed.
    """
    job = Job(args)
    start_rpm, end_rpm = args.speeds_rpm
    path = job.file("whirl.nc")
    with _PointReport("whirl cycles", start_rpm, end_rpm, args.max_points) as progress:
        result = whirl(job.api, end_rpm, start_rpm, args.harmonics, args.amplitude, args.arc_step * RPM_PER_RAD_S,
                       args.max_points, node_option(job.rotor, args.node, None), args.bearings, progress=progress,
                       on_point=_kept_in(path), confirm=not args.no_confirm, confirm_steps=args.confirm_steps,
                       confirm_budget_s=args.confirm_budget)
    result.to_netcdf(path)
    if job.plots:
        job.plot("whirl.png", result.plot)
    job.summary["whirl"] = result.to_dict()
    return _ended(job, result)



def _ended(job, result):
    """Finish the command of a branch ``result``: its summary written and printed; its exit status (an interruption
    said on stderr with the files that keep its points)."""
    job.finish(result.summary())
    branch = result.data
    if branch.interrupted:
        return _kept(job, branch.interrupted_by, branch.lam[-1], len(branch.lam))
    return 0 if branch.status == "completed" else 1


def _kept(job, by, speed, points):
    """Say on stderr where an interrupted continuation stopped (``speed`` rad/s after ``points`` points) and which
    files keep them; the exit status of an interruption."""
    return say_kept(f"interrupted ({by}) at {speed * RPM_PER_RAD_S:,.0f} rpm after {points} points",
                    job.summary["files"])


def _kept_in(path, every_s=KEEP_EVERY_S):
    """The ``on_point`` of a continuation: the branch so far written to ``path`` (atomically) at its first point and
    then at the first point ``every_s`` seconds or more after the last write, so that a run killed at any time keeps
    what it computed but its last seconds (an interrupted or finished run writes its whole branch at the end).

    A point of the bundled turbocharger's whirl takes about a second and the file of a 40-point branch 0.2 s to
    write: rewritten at every point, the file was a sixth of the command's time, and it grows with the branch."""
    last = [-math.inf]

    def keep(result):
        if time.monotonic() - last[0] >= every_s:
            result.to_netcdf(path)
            last[0] = time.monotonic()

    return keep


class _PointReport(Progress):
    """Progress of a continuation from ``start_rpm`` to ``end_rpm``, a line at every point: the share of that speed
    range covered (it goes back at a fold) and the time left at the rate so far; as the note, the points done of
    ``max_points``, the point's speed, the speeds the branch has covered so far and its arc step.  ``start_rpm``
    None: the first point's speed (the whirl starts past a Hopf point the analysis finds)."""

    def __init__(self, what, start_rpm, end_rpm, max_points):
        super().__init__(what, every=0.0)
        self.from_, self.to, self.max_points = start_rpm, end_rpm, max_points
        self.low = self.high = start_rpm

    def __call__(self, i, speed, h):
        rpm = speed * RPM_PER_RAD_S
        if self.from_ is None:
            self.from_ = self.low = self.high = rpm
        self.low, self.high = min(self.low, rpm), max(self.high, rpm)
        span = abs(self.to - self.from_)
        super().__call__(min(abs(rpm - self.from_), span), span, self.note(i, rpm, h))

    def note(self, i, rpm, h):
        """"8 of at most 40 points, at 12,345 rpm; branch 11,000 to 12,345 rpm so far, arc step 0.05": the point's
        index ``i`` counts from the start point's 0."""
        return (f"{i + 1} of at most {self.max_points} points, at {rpm:,.0f} rpm; branch {self.low:,.0f} to "
                f"{self.high:,.0f} rpm so far, arc step {h:.3g}")
