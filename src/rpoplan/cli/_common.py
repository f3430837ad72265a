"""What every subcommand shares: output checks before work, the scenario of a planning subcommand, strict JSON,
notes on stderr."""

from __future__ import annotations

import contextlib
import sys

__all__ = ["check_outputs", "for_option", "load_targeted", "print_json", "note", "options_named", "whole_option"]


def _figure(args):
    from ..plotting import check_figure_path

    check_figure_path(args.plot)


def _html(args):
    from ..plotting import check_html_path

    check_html_path(args.html)


def _report(args):
    from ..report import check_report_path

    check_report_path(args.report, figure=getattr(args, "plot", None))


def _save(args):
    from ..sweep._save import check_save_path

    check_save_path(args.save)


#: Output option → its check, in the order they are checked.
_OUTPUTS = {"plot": _figure, "html": _html, "report": _report, "save": _save}


def check_outputs(args) -> None:
    """Reject unusable output names before any work is done (the error names the option).

    Parameters
    ----------
    args : argparse.Namespace
        A subcommand's arguments; those of ``--plot``, ``--html``, ``--report`` and ``--save`` it has are checked.
    """
    from .._errors import OutputPathError

    # The checkers are imported only for the options given: the plain exact path stays numpy-only.
    for name, check in _OUTPUTS.items():
        if getattr(args, name, None):
            try:
                check(args)
            except OutputPathError as exc:
                raise for_option(exc, "--" + name) from None


def for_option(exc, flag: str):
    """The same output-path error naming the command-line option that gave the path.

    Parameters
    ----------
    exc : OutputPathError
        The library's error, which names no option.
    flag : str
        The option, e.g. ``"--plot"``.

    Returns
    -------
    OutputPathError
        A new error with ``field=flag``, its message starting with the flag.
    """
    from .._errors import OutputPathError

    return OutputPathError(exc.message, path=exc.path, field=flag)


def load_targeted(path):
    """The scenario of a subcommand that plans burns; a glideslope approach is sent to ``rpoplan glideslope``.

    Parameters
    ----------
    path : str or os.PathLike
        The scenario file.

    Returns
    -------
    scenario : Scenario
    """
    from .._errors import ScenarioError
    from ..scenario import load_scenario

    sc = load_scenario(path)
    # A [glideslope] table alone has no burns or constraints: the planners would only say "add [[constraint]]".
    if "glideslope" in sc.extensions and not sc.constraints:
        raise ScenarioError(
            "this is a glideslope scenario (no burns or constraints to target): run 'rpoplan glideslope' on it",
            field="constraint",
        )
    return sc


def whole_option(minimum: int, maximum: int | None = None, what: str = "a whole number"):
    """An argparse ``type`` for a whole number from ``minimum`` (to ``maximum``), named ``what`` in the error.

    Parameters
    ----------
    minimum : int
    maximum : int, optional
    what : str
        The option's value in the message, e.g. ``"a whole number of epochs"``.

    Returns
    -------
    parse : callable
        ``str`` → ``int``, raising :class:`argparse.ArgumentTypeError`.
    """
    import argparse

    bounds = f"≥ {minimum}" if maximum is None else f"from {minimum} to {maximum}"

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what} {bounds}, got {text!r}") from None
        if n < minimum or (maximum is not None and n > maximum):
            raise argparse.ArgumentTypeError(f"expected {what} {bounds}, got {n}")
        return n

    return parse


def print_json(doc) -> None:
    """Print a JSON document; a non-finite number in it is an error (it would not be valid JSON)."""
    import json  # only for --json: a plain run does not load it

    from .._errors import RpoplanError

    try:
        text = json.dumps(doc, indent=2, allow_nan=False)
    except ValueError:
        raise RpoplanError("the result holds a non-finite number (nan or inf), which JSON cannot carry; this is a"
                           " numerical failure of the computation: report it with the scenario") from None
    print(text)


def note(args, msg: str) -> None:
    """Side information goes to stderr so that --json output stays parseable."""
    if not args.quiet:
        print(msg, file=sys.stderr)




@contextlib.contextmanager
def options_named(fields: dict):
    """An error about a value the command line passed names the option the user typed.

    ``fields`` maps the library's field name (``tol``, ``max_iter``, ``qp_steps``, …) to the
    option (``--tol``, …), or to the scenario field when the value came from the file.
    """
    from .._errors import ScenarioError

    try:
        yield
    except ScenarioError as exc:
        name = fields.get(exc.field)
        if name is None:
            raise
        raise ScenarioError(exc.message, field=name, source=exc.source) from None
