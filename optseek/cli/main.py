"""The ``optseek`` parser and entry point: each command group adds its parser and handler.

:func:`main` runs the handler that the parsed command names and turns every error into a
message and an exit status (:data:`~optseek.cli.args.EXIT_OK` and friends): an
:class:`~optseek.OptseekError` into ``optseek: error: ...`` (1), a bug into one line to
report (3), never a traceback.
"""

from __future__ import annotations

import argparse
import signal
import sys
import traceback
import warnings
from collections.abc import Sequence
from typing import Any

from .._version import __version__
from ..errors import OptseekError, UnboundedInputWarning
from ..plugins import load_plugins
from . import adapt, bench, design, export, inverse, multirate, output, programs, study, verify
from .args import EXIT_ERROR, EXIT_INTERNAL, EXIT_OK, EXIT_USAGE
from .helptext import HelpFormatter, Parser, examples_epilog

__all__ = ["EXIT_ERROR", "EXIT_INTERNAL", "EXIT_OK", "EXIT_USAGE", "build_parser", "main"]

#: Where to report an internal error.
REPORT = "please report it with the command line and this message to the optseek maintainers"

#: The command groups in the order ``optseek --help`` lists them; each has ``add_parser(sub)``.
GROUPS = (inverse, programs, multirate, bench, study, design, verify, adapt, export, output)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests).

    Every command's parser sets ``handler``, the function :func:`main` calls with the
    parsed arguments.

    Returns
    -------
    argparse.ArgumentParser
    """
    p = Parser(
        prog="optseek",
        description="Settle-time-optimal seeks: the least settle time of rest-to-rest inputs, with proof; dynamic "
        "inverses, design studies over populations of drives, robust designs, adaptation, fixed-point C.",
        epilog="Each command's help lists its flags with their defaults, and examples: optseek COMMAND --help.\n"
        "Exit status: 0 success, 1 an optseek error, 2 a usage error, 3 an internal error (please report it).",
        formatter_class=HelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"optseek {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for group in GROUPS:
        group.add_parser(sub)
    for name, q in sub.choices.items():
        _dress(q, name)
    return p


def _dress(q: argparse.ArgumentParser, name: str) -> None:
    """Every default said and the command's examples, on ``q`` and its own subcommands (``study run``)."""
    q.formatter_class = HelpFormatter
    if q.epilog is None:
        q.epilog = examples_epilog(name)
    for a in q._actions:
        if isinstance(a, argparse._SubParsersAction):
            for child, cq in a.choices.items():
                _dress(cq, f"{name} {child}")


def _warn(
    message: Any, category: type[Warning], filename: str, lineno: int, file: Any = None, line: str | None = None
) -> None:
    print(f"optseek: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``optseek`` console script; returns the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status (0, 1, 2, 3; 130 interrupted, 143 terminated).
    """
    try:
        load_plugins()  # before the parser: a plugin's inverse method brings its flags
    except OptseekError as e:
        print(f"optseek: error: {e}", file=sys.stderr)
        return EXIT_ERROR
    args = build_parser().parse_args(argv)

    def _terminated(signum: int, frame: Any) -> None:
        raise _Terminated(signum)

    try:
        previous = signal.signal(signal.SIGTERM, _terminated)
    except ValueError:  # not the main thread (an embedding application): leave its handler alone
        previous = None

    with warnings.catch_warnings():
        warnings.simplefilter("default", UnboundedInputWarning)
        warnings.showwarning = _warn
        try:
            return int(args.handler(args))
        except OptseekError as e:
            print(f"optseek: error: {e}", file=sys.stderr)
            return EXIT_ERROR
        except BrokenPipeError:  # e.g. `optseek ... | head`
            return EXIT_OK
        except OSError as e:  # the machine's, not optseek's: a full disk, a vanished directory
            place = f" ({e.filename})" if e.filename else ""
            print(f"optseek: error: {e.strerror or e}{place}; free space or choose another place", file=sys.stderr)
            return EXIT_ERROR
        except KeyboardInterrupt:
            print("optseek: interrupted", file=sys.stderr)
            return 130
        except _Terminated:
            # Only a study keeps what it finished; other commands simply stop.
            study = getattr(args, "study_command", None) in ("run", "resume")
            keep = "; a study keeps every task it finished: optseek study resume DIR" if study else ""
            print(f"optseek: terminated (SIGTERM){keep}", file=sys.stderr)
            return 143
        except MemoryError:
            print(
                "optseek: error: out of memory: the request is too large for this machine; lower the sizes it asks "
                "for (horizon, window, population count, d, grid)",
                file=sys.stderr,
            )
            return EXIT_ERROR
        except Exception as e:  # a bug: no traceback for the user, but everything needed to report it
            where = traceback.extract_tb(e.__traceback__)[-1]
            print(
                f"optseek: internal error: {type(e).__name__}: {e} (at {where.filename}:{where.lineno}); {REPORT}",
                file=sys.stderr,
            )
            return EXIT_INTERNAL
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)


class _Terminated(BaseException):
    """SIGTERM, raised where the process is so that it stops like an interrupt (with a message)."""
