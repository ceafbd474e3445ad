"""The ``rotorgen`` command.

The command modules (cli/linear.py, ...), and the analyses they import, load when the parser is built, not
when this module is imported; matplotlib loads only when a plot is drawn, and SymPy only for a derivation.  :func:`main` is the one place where an
error becomes an exit status and a message (:data:`EXIT_STATUSES`): no traceback reaches the
user but with ``rotorgen --debug``.

Every message goes through the ``rotorgen`` logger to stderr, one line each, "rotorgen COMMAND: ...": notes and
progress (INFO), warnings (Python's, one line without the source line under them, and the logger's), errors; ``-q``
leaves warnings and errors, ``-v`` adds the debug detail (every step of a progress).  The results' summary alone
goes to stdout.
"""

import argparse
import logging
import re
import sys
import traceback
import warnings
from contextlib import contextmanager
from importlib import metadata

from tqdm import tqdm

from rotorgen.runtime import errors
from rotorgen.runtime.interrupts import EXIT_INTERRUPTED, reason, terminate_as_interrupt
from rotorgen.runtime.progress import close_open

#: Exit statuses of every command, as the epilog of ``rotorgen --help`` lists them.
EXIT_STATUSES = {
    0: "done",
    1: "a numerical failure, named with time or speed and reason (a solver that did not converge, a run or a point\n"
       "       that stopped early, a branch not completed); verify: the matrices differ; derive --check: a stale file",
    2: "bad input: an option, a model file, a matrix file or a folder, named in the message with what is allowed",
    3: "internal error: a bug of rotorgen (please report it with the command and the --debug output)",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C or SIGTERM); a long command keeps the points it finished",
}
FAILED, INPUT, INTERNAL = 1, 2, 3
#: The level of the ``rotorgen`` logger for -q, neither, -v.
LEVELS = {-1: logging.WARNING, 0: logging.INFO, 1: logging.DEBUG}
log = logging.getLogger("rotorgen")


class _Parser(argparse.ArgumentParser):
    """argparse's parser, taking ``-1e-4``, ``-inf``, ``-.5`` and a grid or list that starts with one (``-1:100:3``)
    for values: argparse itself knows only ``-1`` and ``-1.5`` as negative numbers and says "expected one argument"
    for ``--step -1e-4`` instead of refusing the value."""

    _NEGATIVE_NUMBER = re.compile(r"^-((\d+\.?\d*|\.\d+)(e[-+]?\d+)?|inf|infinity|nan)([:,].*)?$", re.IGNORECASE)

    def __init__(self, *args, **kwargs):
        # no abbreviations: an option's prefix would take a removed option's place unsaid (--step for --steps-per-cycle)
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = self._NEGATIVE_NUMBER


def _loaded(module, name):
    """The class ``name`` of ``module`` if that module is loaded, else None: an error of a module that was
    never imported cannot have been raised, and looking it up does not import SymPy for the runtime's commands."""
    return getattr(sys.modules.get(module), name, None)


def _status(exc):
    """(exit status, what it is) of an exception that ended a command."""
    numerical = (errors.ConvergenceError, errors.EquilibriumError, errors.ContinuationError, errors.EvaluationFailure,
                 errors.IntegrationError, errors.SingularSystemError)
    derive = [_loaded(f"rotorgen.derive.{m}", n) for m, n in
              (("errors", "DerivationError"), ("textmatrix", "MatrixFileError"), ("verify_inputs", "VerifyInputError"))]
    bad_input = (errors.ModelError, errors.OptionError, errors.PlotError, errors.ShootingError, errors.SweepError,
                 *filter(None, derive))
    if isinstance(exc, numerical):
        return FAILED, "failed"
    if isinstance(exc, bad_input):
        return INPUT, "error"
    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPTED, "interrupted"
    if isinstance(exc, MemoryError):
        return FAILED, "failed: out of memory"
    if isinstance(exc, OSError):  # a file or folder that cannot be read or written: named, without "[Errno n]"
        return INPUT, "error"
    return INTERNAL, "internal error"


def _message(exc, status):
    if isinstance(exc, KeyboardInterrupt):  # one the command did not handle: before its first finished point
        return f" ({reason(exc)}); only the files finished before it were written"
    if isinstance(exc, OSError):
        return f": {exc.filename}: {exc.strerror or exc}" if exc.filename is not None else f": {exc.strerror or exc}"
    if status == INTERNAL:
        first = (str(exc).strip().splitlines() or [""])[0]
        return (f": {type(exc).__name__}: {first}. This is a bug: please report it with the command and the "
                "--debug output.")
    return f": {exc}"


class _Messages(logging.Handler):
    """The ``rotorgen`` logger's records on ``stream``, one line each, "rotorgen COMMAND: [warning: ]message",
    written above a progress bar (tqdm.write) rather than through it."""

    def __init__(self, command, stream):
        super().__init__()
        self.prefix, self.stream = f"rotorgen {command}: ", stream

    def emit(self, record):
        try:
            kind = "warning: " if record.levelno == logging.WARNING else ""
            tqdm.write(self.prefix + kind + record.getMessage(), file=self.stream)
        except Exception:  # logging's rule: a message that cannot be written does not end the command
            self.handleError(record)


@contextmanager
def _messages(command, verbosity):
    """The ``rotorgen`` logger on stderr at the level of ``verbosity`` (:data:`LEVELS`) while a command runs."""
    handler, level = _Messages(command, sys.stderr), log.level
    log.addHandler(handler)
    log.setLevel(LEVELS[verbosity])
    try:
        yield
    finally:
        log.removeHandler(handler)
        log.setLevel(level)


def _run(args):
    """The command of ``args`` after its options' cross-check; every error as its exit status and one message,
    every warning as one line (without the source line that Python shows, but with ``--debug``), SIGTERM taken as
    Ctrl-C (:func:`rotorgen.runtime.interrupts.terminate_as_interrupt`: the long commands keep what they finished)."""
    try:
        with warnings.catch_warnings(), terminate_as_interrupt():
            if not args.debug:
                warnings.showwarning = lambda message, *_, **__: log.warning(str(message))
            check = getattr(args, "check_options", None)
            if check is not None:
                check(args)
            return args.func(args)
    except (Exception, KeyboardInterrupt) as exc:
        status, what = _status(exc)
        close_open()
        if args.debug:
            traceback.print_exception(exc, file=sys.stderr)
        log.error(f"{what}{_message(exc, status)}")
        return status


def _derive(args):
    from rotorgen.derive.command import run

    return run(energies=args.energies, out=args.out, check=args.check, workers=args.workers)


def _check_derive(args):
    if args.energies and not args.out:
        raise errors.OptionError("--energies needs --out DIR (generated/ holds only the built-in models)")


def _workers(text):
    """``derive --workers``: :data:`rotorgen.runtime.cli.options.positive_int`, imported when the option is given
    (the options module imports NumPy, which a derivation does not need)."""
    from rotorgen.runtime.cli.options import positive_int

    return positive_int(text)


def _verify(args):
    from rotorgen.derive import verify_cli

    return verify_cli.run(args)


def _add_verbosity(parser, default):
    """-q/--quiet and -v/--verbose, on the main parser (``default`` 0) and on each command's (``default`` SUPPRESS,
    so that ``rotorgen -q run`` and ``rotorgen run -q`` mean the same)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-q", "--quiet", dest="verbosity", action="store_const", const=-1, default=default,
                       help="show only warnings and errors on stderr: no notes, no progress")
    group.add_argument("-v", "--verbose", dest="verbosity", action="store_const", const=1, default=default,
                       help="show debug detail on stderr as well: every step of a progress, every point of a "
                            "continuation")


def _add_derivation(sub):
    """The derivation side's commands, ``derive`` and ``verify``."""
    p = sub.add_parser(
        "derive",
        help="derive the element matrices from the energies and write their code",
        description=(
            "Derive the element matrices from the energy expressions through Lagrange's equations and write "
            "them as plain-arithmetic Python. Without options: the built-in Timoshenko shaft element and rigid "
            "disc (paper Eqs. 1-4, gravity) into rotorgen's generated/ folder."
        ),
    )
    p.add_argument("--check", action="store_true", help="write nothing; exit 1 and name each file that differs from what derive would write")
    p.add_argument("--energies", metavar="FILE",
                   help="a Python file defining models() -> list of EnergyModel (it is executed); each model is written into "
                        "--out as <name>.py and as <name>.element, the data file a model names (read, never run)")
    p.add_argument("--out", metavar="DIR", help="folder to write into (default: rotorgen's generated/ folder)")
    p.add_argument("--workers", metavar="N", type=_workers,
                   help="processes that derive the models side by side (default: one a core that the machine's load "
                        "leaves idle, at most one a model; 1: this process); the files are the same either way")
    p.set_defaults(func=_derive, check_options=_check_derive)
    _add_verbosity(p, argparse.SUPPRESS)

    from rotorgen.derive import verify_cli

    p = sub.add_parser(
        "verify",
        help="compare hand-derived element matrices with the derivation, entry by entry",
        description=verify_cli.DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    verify_cli.add_arguments(p)
    p.set_defaults(func=_verify)
    _add_verbosity(p, argparse.SUPPRESS)


#: The commands whose parser needs none of the runtime's: ``rotorgen derive`` and ``verify`` build only theirs.
DERIVATION_COMMANDS = ("derive", "verify")


def build_parser(derivation_only=False):
    """The ``rotorgen`` parser: every command, or with ``derivation_only`` only :data:`DERIVATION_COMMANDS`, whose
    parsers need none of the runtime's modules (NumPy, SciPy, CasADi: 1.3 s of CPU of a cold ``rotorgen derive``).

    Parameters
    ----------
    derivation_only : bool, optional

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = _Parser(
        prog="rotorgen",
        description="Rotor-bearing dynamics from energy expressions: derive element matrices, verify hand-derived ones.",
        epilog="exit status:\n" + "\n".join(f"  {code:<4d} {what}" for code, what in EXIT_STATUSES.items())
               + "\n\nEvery option is checked before any work; an error names the option, file or key, the value and "
                 "what is allowed.\nrotorgen --debug COMMAND ... shows the traceback of an error as well.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    try:
        version = metadata.version("rotorgen")
    except metadata.PackageNotFoundError:
        version = "unknown"
    parser.add_argument("--version", action="version", version=f"rotorgen {version}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error (for a bug report)")
    _add_verbosity(parser, 0)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    _add_derivation(sub)
    if derivation_only:
        return parser

    # The command modules import the analyses (NumPy, SciPy, CasADi): loaded here, when the parser is built.
    from rotorgen.runtime.cli import export, linear, nonlinear, response, run, show, static, studies, transient

    for name, help_, add, command in (
        ("run", "the main job: modes at rest and at speed, Campbell diagram, unbalance response, the stability map (seals) "
                "and the transient (seals, ball bearings), with plots and files",
         run.add_run, run.run_command),
        ("show", "the model as read: a drawing (rotor.png) and a table of its nodes, sections, discs, bearings, seals",
         show.add_show, show.show_command),
        ("modal", "complex modes at one speed: frequencies, damping ratios, log decrements, whirl, mode shapes",
         linear.add_modal, linear.modal_command),
        ("campbell", "Campbell diagram with tracked branches, critical speeds and stability thresholds",
         linear.add_campbell, linear.campbell_command),
        ("unbalance", "steady-state unbalance response (Bode) and orbit ellipses over speed",
         linear.add_unbalance, linear.unbalance_command),
        ("static", "static equilibrium under gravity and loads: deflection, bearing reactions, shear-force and "
                   "bending-moment diagrams",
         static.add_static, static.static_command),
        ("frf", "frequency response functions between any input and outputs: receptance, mobility, accelerance; "
                "Bode and Nyquist plots",
         response.add_frf, response.frf_command),
        ("stability", "API 684 Level I stability: log decrement of the first forward mode against added "
                      "cross-coupling, Q_A, Q_0 and the verdict",
         response.add_stability, response.stability_command),
        ("transient", "nonlinear time integration (seals, ball bearings): histories, orbits, phase planes, spectrum",
         transient.add_transient, transient.transient_command),
        ("continue", "periodic orbits continued in speed by shooting, Floquet stability, folds and bifurcations",
         nonlinear.add_continue, nonlinear.continue_command),
        ("whirl", "seal-whirl limit cycles past the Hopf point, continued in speed by harmonic balance, with stability",
         nonlinear.add_whirl, nonlinear.whirl_command),
        ("sweep", "transients over speeds or Monte Carlo draws, on local processes or a Dask cluster, resumable",
         studies.add_sweep, studies.sweep_command),
        ("bifurcation", "bifurcation diagram: a speed sweep of transients, Poincaré samples against speed",
         studies.add_bifurcation, studies.bifurcation_command),
        ("export", "the residual, its Jacobians and one integrator step as self-contained C, with an example program",
         export.add_export, export.export_command),
    ):
        p = sub.add_parser(name, help=help_, description=help_[0].upper() + help_[1:] + ". Without a model file: the bundled turbocharger (examples/turbocharger.toml).")
        add(p)
        _add_verbosity(p, argparse.SUPPRESS)
        p.set_defaults(func=command)
    return parser


def main(argv=None):
    """Run ``rotorgen`` with the arguments ``argv`` (default: the command line).

    Parameters
    ----------
    argv : list of str, optional
        the arguments after the program's name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        the exit status (:data:`EXIT_STATUSES`; argparse exits with 2 itself for an option it refuses).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    # The command is the first argument that is not an option (the main parser's options take no values).
    command = next((a for a in argv if not a.startswith("-")), None)
    args = build_parser(derivation_only=command in DERIVATION_COMMANDS).parse_args(argv)
    with _messages(args.command, args.verbosity):
        return _run(args)


if __name__ == "__main__":
    sys.exit(main())


def console():
    sys.exit(main())
