"""The ``rpoplan`` command line: the only package that parses arguments; it holds no mathematics.

One module per subcommand, each with ``configure(parser)``, ``run(args)``
and ``HELP``; a subcommand's module is imported only when it is called, so
``rpoplan solve --method exact`` imports numpy only.  The library raises plain
errors; this package turns them into one line on stderr and exit status 2
(adding the option that gave a bad output path).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

__all__ = ["main", "build_parser", "SUBCOMMANDS"]

#: subcommand → (module, one-line help).
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "solve": ("rpoplan.cli.solve", "solve a scenario's burns (exact MM_CW_TGT or a convex method)"),
    "problems": ("rpoplan.cli.problems", "list the bundled scenario files"),
    "glideslope": ("rpoplan.cli.glideslope", "compare the RPOP glideslope and optimal fixed-direction laws"),
    "verify": ("rpoplan.cli.verify", "propagate a plan in two-body dynamics and optionally iterate it to meet the constraints there"),
    "sweep": ("rpoplan.cli.sweep", "run a Monte Carlo dispersion sweep of a scenario's burn plan"),
    "covariance": ("rpoplan.cli.covariance",
                   "linear covariance analysis of a plan under navigation and burn-execution errors"),
    "compare": ("rpoplan.cli.compare", "cross-validate a formulation across every installed solver back-end"),
    "relative": ("rpoplan.cli.relative", "print the target's orbit and the chaser's relative state from absolute inputs"),
    "export": ("rpoplan.cli.export", "write a plan as CCSDS OEM/OPM (inertial ephemerides and maneuvers) and CSV"),
}


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser (subcommands listed; each adds its options when it is selected).

    Returns
    -------
    parser : argparse.ArgumentParser
        The ``rpoplan`` parser with ``--version`` and one bare sub-parser per subcommand.
    """
    from .._version import __version__

    parser = argparse.ArgumentParser(
        prog="rpoplan",
        description="Plan spacecraft rendezvous maneuvers with CW targeting and convex optimisation.",
        epilog=(
            "examples:\n"
            "  rpoplan problems\n"
            "  rpoplan solve problems/dannemiller-numerical-example.toml --plot plan.png\n"
            "  rpoplan glideslope problems/glideslope-vbar-shuttle.toml --simulate\n\n"
            "run 'rpoplan COMMAND --help' for the options and examples of a command"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"rpoplan {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, help_) in SUBCOMMANDS.items():
        sub.add_parser(name, help=help_, description=help_[0].upper() + help_[1:] + ".")
    return parser


def subcommand_parser(name: str) -> tuple[argparse.ArgumentParser, object]:
    """The full parser of one subcommand and its module."""
    mod = importlib.import_module(SUBCOMMANDS[name][0])
    sub = argparse.ArgumentParser(prog=f"rpoplan {name}", description=SUBCOMMANDS[name][1])
    mod.configure(sub)
    return sub, mod


def main(argv=None) -> int:
    """Entry point of the ``rpoplan`` command; returns the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name; ``sys.argv[1:]`` when omitted.

    Returns
    -------
    code : int
        The exit status: the subcommand's (0 on success), 2 on an rpoplan error or a missing subcommand, 130
        when interrupted.
    """
    from .._errors import RpoplanError

    argv = sys.argv[1:] if argv is None else list(argv)
    # Subcommands in their own modules add their options only when selected.
    if argv and argv[0] in SUBCOMMANDS:
        sub, mod = subcommand_parser(argv[0])
        args = sub.parse_args(argv[1:])
        runner = mod.run
    else:  # no subcommand: --help and --version exit inside argparse, anything else is a usage error
        parser = build_parser()
        parser.parse_args(argv)
        parser.print_help(sys.stderr)
        return 2
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            code = int(runner(args) or 0)
        except RpoplanError as exc:
            msg = str(exc)
            problem = getattr(args, "problem", None)
            if problem and str(problem) not in msg and not (getattr(exc, "source", None)):
                msg = f"{problem}: {msg}"  # errors found after loading name the file too
            # One line: the error is what matters; warnings raised on the way are dropped.
            print(f"rpoplan: error: {' '.join(msg.split())}", file=sys.stderr)
            return 2
        except BrokenPipeError:  # e.g. `rpoplan solve ... --json | head`
            sys.stderr.close()
            return 0
        except KeyboardInterrupt:
            print("rpoplan: interrupted", file=sys.stderr)
            return 130
    for w in caught:  # after the result, one line each, without Python's file:line decoration
        print(f"rpoplan: warning: {' '.join(str(w.message).split())}", file=sys.stderr)
    return code
