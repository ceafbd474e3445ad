"""The ``rotorgen`` command.

Subcommands load their stage lazily, so that ``rotorgen --help`` is quick and the runtime
never imports SymPy unless a derivation is asked for.
"""

import argparse
import sys
from importlib import metadata


def _derive(args):
    from rotorgen.derive.command import run
    from rotorgen.derive.errors import DerivationError

    try:
        return run(energies=args.energies, out=args.out, check=args.check)
    except DerivationError as exc:
        print(f"rotorgen derive: error: {exc}", file=sys.stderr)
        return 2


def _verify(args):
    from rotorgen.derive import verify_cli

    return verify_cli.run(args)


def build_parser():
    parser = argparse.ArgumentParser(
        prog="rotorgen",
        description="Rotor-bearing dynamics from energy expressions: derive element matrices, verify hand-derived ones.",
    )
    try:
        version = metadata.version("rotorgen")
    except metadata.PackageNotFoundError:
        version = "unknown"
    parser.add_argument("--version", action="version", version=f"rotorgen {version}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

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
    p.set_defaults(func=_derive)

    from rotorgen.derive import verify_cli

    p = sub.add_parser(
        "verify",
        help="compare hand-derived element matrices with the derivation, entry by entry",
        description=verify_cli.__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    verify_cli.add_arguments(p)
    p.set_defaults(func=_verify)

    for name, help_, add in (
        ("run", "the main job: modes at rest and at speed, Campbell diagram, unbalance response, with plots and files", "add_run"),
        ("modal", "complex modes at one speed: frequencies, damping ratios, log decrements, whirl, mode shapes", "add_modal"),
        ("campbell", "Campbell diagram with tracked branches, critical speeds and stability thresholds", "add_campbell"),
        ("unbalance", "steady-state unbalance response (Bode) and orbit ellipses over speed", "add_unbalance"),
        ("transient", "nonlinear time integration (seals, ball bearings): histories, orbits, phase planes, spectrum", "add_transient"),
        ("continue", "periodic orbits continued in speed by shooting, Floquet stability, folds and bifurcations", "add_continue"),
        ("whirl", "seal-whirl limit cycles past the Hopf point, continued in speed by harmonic balance, with stability", "add_whirl"),
        ("sweep", "transients over speeds or Monte Carlo draws, on local processes or a Dask cluster, resumable", "add_sweep"),
    ):
        p = sub.add_parser(name, help=help_, description=help_[0].upper() + help_[1:] + ". Without a model file: the bundled turbocharger (examples/turbocharger.toml).")
        getattr(_commands(), add)(p)
        p.set_defaults(func=lambda args, name=name: getattr(_commands(), f"{name}_command")(args))

    from rotorgen.runtime import bifurcation_diagram

    p = sub.add_parser("bifurcation", help="bifurcation diagram: a speed sweep of transients, Poincaré samples against speed",
                       description="Brute-force bifurcation diagram: transients over a speed range, Poincaré samples against speed.")
    bifurcation_diagram.add_bifurcation(p)
    p.set_defaults(func=bifurcation_diagram.bifurcation_command)
    return parser


def _commands():
    from rotorgen.runtime import commands

    return commands


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.command == "derive" and args.energies and not args.out:
        print("rotorgen derive: error: --energies needs --out DIR (generated/ holds only the built-in models)", file=sys.stderr)
        return 2
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())


def console():
    sys.exit(main())
