"""The argument types and flag groups that the command groups share.

Each type raises :class:`argparse.ArgumentTypeError` with what was wrong and what is
expected, which ``argparse`` turns into a usage error (exit status 2).  The flag groups
use the names of the library's keywords (``--r-max`` is ``r_max``).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from ..checks import is_int
from ..errors import InputError
from ..programs.backends import DEFAULT_TIME_LIMIT
from ..programs.spec import PLANT_OBJECTIVES
from ..simulation import MAX_WINDOW
from ..uncertainty import GRID_MAX
from ..verification import DEFAULT_GRID

__all__ = [
    "EXIT_ERROR",
    "EXIT_INTERNAL",
    "EXIT_OK",
    "EXIT_USAGE",
    "VERIFICATION_DEFAULTS",
    "Subparsers",
    "check_d",
    "check_dir_target",
    "check_file_target",
    "fractions",
    "gain_list",
    "given_verification_flags",
    "grid_size",
    "int_list",
    "intersample_arg",
    "nonneg_int",
    "objectives",
    "pos_float",
    "pos_int",
    "problem_flags",
    "program_flags",
    "refuse_verification_flags",
    "verification_flags",
    "verification_options",
    "window_flag",
]

#: The top-level subparsers each command group adds its parser to.
Subparsers = argparse._SubParsersAction  # argparse names no public type for it

#: Exit statuses: success, an optseek error (bad input, a failed verification, an unproved bound),
#: a usage error (argparse) and an internal error (a bug).
EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


def nonneg_int(text: str) -> int:
    """An integer >= 0.

    Parameters
    ----------
    text : str
        The flag's value as typed.

    Returns
    -------
    int

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else (argparse makes it a usage error, exit status 2).
    """
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {v}")
    return v


def pos_float(text: str) -> float:
    """A finite number > 0.

    Parameters
    ----------
    text : str
        The flag's value as typed.

    Returns
    -------
    float

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else (argparse makes it a usage error, exit status 2).
    """
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def intersample_arg(text: str) -> str | int:
    """``--intersample``: ``auto``, ``off`` or the points per sample period (an integer in [2, 256]).

    Parameters
    ----------
    text : str
        The flag's value as typed.

    Returns
    -------
    str or int
    """
    if text in ("auto", "off"):
        return text
    try:
        v = int(text)
    except ValueError:
        v = 0
    if not 2 <= v <= 256:
        raise argparse.ArgumentTypeError(f"expected auto, off or points per period in [2, 256], got {text!r}")
    return v


def pos_int(text: str) -> int:
    """An integer >= 1.

    Parameters
    ----------
    text : str
        The flag's value as typed.

    Returns
    -------
    int

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else (argparse makes it a usage error, exit status 2).
    """
    v = nonneg_int(text)
    if v < 1:
        raise argparse.ArgumentTypeError("expected a positive integer")
    return v


def fractions(text: str) -> list[float]:
    """Comma-separated numbers, e.g. ``0,0.2,0.5``.

    Parameters
    ----------
    text : str
        The flag's value as typed.

    Returns
    -------
    list of float

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else (argparse makes it a usage error, exit status 2).
    """
    try:
        vals = [float(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated fractions like 0,0.2,0.5, got {text!r}") from None
    return vals


def objectives(text: str) -> list[str]:
    """Comma-separated objectives of one plant's program (``vibration`` needs a population).

    Parameters
    ----------
    text : str
        The flag's value as typed.

    Returns
    -------
    list of str

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else (argparse makes it a usage error, exit status 2).
    """
    vals = [t.strip() for t in text.split(",") if t.strip()]
    if "vibration" in vals:
        raise argparse.ArgumentTypeError(
            "'vibration' needs a population's modes, which this command does not take; use "
            "optseek min-ks --population SPEC --objective vibration"
        )
    bad = [v for v in vals if v not in PLANT_OBJECTIVES]
    if bad or not vals:
        raise argparse.ArgumentTypeError(f"objectives must be among {', '.join(PLANT_OBJECTIVES)}, got {text!r}")
    return vals


def gain_list(text: str) -> list[float]:
    """Relative loop-gain changes, each magnitude tried both ways (``none`` or ``off`` for none).

    Parameters
    ----------
    text : str
        The flag's value as typed.

    Returns
    -------
    list of float
        Sorted, each magnitude both ways.

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else (argparse makes it a usage error, exit status 2).
    """
    if text.strip().lower() in ("", "none", "off"):
        return []
    try:
        vals = [float(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers like 0.001,0.01, got {text!r}") from None
    if not all(-1 < v < float("inf") for v in vals):
        raise argparse.ArgumentTypeError(f"gain changes must be finite and > -1, got {text!r}")
    out = []
    for v in vals:
        out += [-abs(v), abs(v)] if v != 0 else [0.0]
    return sorted(set(out))


def int_list(text: str, what: str, minimum: int) -> list[int]:
    """Comma-separated integers >= ``minimum``; ``what`` names them in the message.

    Parameters
    ----------
    text : str
        The flag's value as typed.
    what : str
        What the integers are, for the message.
    minimum : int
        The smallest allowed.

    Returns
    -------
    list of int

    Raises
    ------
    argparse.ArgumentTypeError
        For an empty list, a non-integer, a value below ``minimum`` or a value given twice.
    """
    try:
        out = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        out = []
    if not out or any(v < minimum for v in out):
        raise argparse.ArgumentTypeError(f"expected comma-separated integers >= {minimum} ({what}), got {text!r}")
    twice = sorted({v for v in out if out.count(v) > 1})
    if twice:  # a repeat would be run (and reported) twice
        raise argparse.ArgumentTypeError(f"{what}: {', '.join(map(str, twice))} given more than once in {text!r}")
    return out


def grid_size(text: str) -> int:
    """Grid points of an uncertainty set, 1 to :data:`~optseek.uncertainty.GRID_MAX` (the grid holds the vertices).

    Parameters
    ----------
    text : str
        The flag's value as typed.

    Returns
    -------
    int

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else (argparse makes it a usage error, exit status 2).
    """
    v = nonneg_int(text)
    if not 1 <= v <= GRID_MAX:
        raise argparse.ArgumentTypeError(
            f"expected 1 to {GRID_MAX} grid points (the grid includes the vertices; --no-vertices skips those), got {v}"
        )
    return v


def problem_flags(q: argparse.ArgumentParser, default_problem: str | None) -> None:
    """``--problem``, ``--raw`` and ``--json``.

    Parameters
    ----------
    q : argparse.ArgumentParser
        The command's parser.
    default_problem : str or None
        The default ``--problem`` (None: required).
    """
    q.add_argument(
        "--problem",
        default=default_problem,
        required=default_problem is None,
        metavar="NAME|PATH",
        help="a shipped problem name or a .toml file" + (f" (default: {default_problem})" if default_problem else ""),
    )
    q.add_argument("--raw", action="store_true", help="use the model as printed, without DC normalization")
    q.add_argument("--json", action="store_true", help="print JSON instead of text")


def window_flag(q: argparse.ArgumentParser) -> None:
    """``--max-window``.

    Parameters
    ----------
    q : argparse.ArgumentParser
        The command's parser.
    """
    q.add_argument(
        "--max-window",
        type=pos_int,
        default=MAX_WINDOW,
        metavar="SAMPLES",
        help=f"longest window for proving a tail (default {MAX_WINDOW})",
    )


def program_flags(q: argparse.ArgumentParser) -> None:
    """Flags shared by the commands that solve settle programs (names match min_settle_time's keywords).

    Parameters
    ----------
    q : argparse.ArgumentParser
        The command's parser.
    """
    q.add_argument("--r-max", type=pos_float, help="bound on |r|")
    q.add_argument("--horizon", type=pos_int, help="free input samples M (default 100, doubled up to 400 if needed)")
    q.add_argument(
        "--time-limit",
        type=pos_float,
        default=DEFAULT_TIME_LIMIT,
        metavar="SECONDS",
        help=f"limit of each solver call; past it the fallback decides (default {DEFAULT_TIME_LIMIT:g})",
    )
    q.add_argument(
        "--sensitivity",
        type=gain_list,
        default="0.001,0.01",
        metavar="GAINS",
        help="after solving, re-simulate the input on the nominal loop with its gain changed by each of these "
        "fractions, up and down, to show how fragile the optimum is: 0.001,0.01 means gains x0.999, x1.001, "
        "x0.99, x1.01 (default 0.001,0.01; 'none' to skip)",
    )
    window_flag(q)


def check_file_target(path: str | None, flag: str, *, example: str = "figure.png") -> None:
    """Refuse an output file that cannot be written, before the work that produces it.

    Parameters
    ----------
    path : str or None
        The file (``None``: the flag was not given).
    flag : str
        The flag, for the message.
    example : str
        A file name the message suggests.

    Raises
    ------
    InputError
        For a path that is a directory, or whose directory is missing or not writable.
    """
    if path is None:
        return
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{flag}: {path!r} names a directory; give a file name (e.g. {p / example})")
    parent = p.resolve().parent
    if not parent.is_dir():
        raise InputError(
            f"{flag}: cannot write {path!r}: the directory {str(parent)!r} does not exist; create it first"
        )
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise InputError(f"{flag}: cannot write {path!r}: permission denied; choose a writable place")


def check_dir_target(path: str | None, flag: str) -> None:
    """Refuse an output directory that cannot be made or written, before the work that fills it.

    Parameters
    ----------
    path : str or None
        The directory (made if missing; ``None``: the flag was not given).
    flag : str
        The flag, for the message.

    Raises
    ------
    InputError
        For a path that is a file, a directory that is not writable, or a missing one whose
        nearest existing parent is not a writable directory.
    """
    if path is None:
        return
    p = Path(path).resolve()
    if p.exists() and not p.is_dir():
        raise InputError(f"{flag}: {path!r} is a file, and a directory is expected; give a directory")
    probe = p
    while not probe.exists():  # the directory is made with its parents: the nearest existing one decides
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(f"{flag}: cannot make {path!r}: {str(probe)!r} is a file")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise InputError(f"{flag}: cannot write into {path!r}: permission denied; choose a writable place")


#: What ``--grid``, ``--search`` and ``--vertices`` are when not given (the help says so).
VERIFICATION_DEFAULTS: dict[str, Any] = {"grid": DEFAULT_GRID, "search": True, "vertices": True}


def verification_flags(q: argparse.ArgumentParser) -> None:
    """``--grid N``, ``--search/--no-search`` and ``--vertices/--no-vertices`` (min-ks, design-inverse, verify).

    Parameters
    ----------
    q : argparse.ArgumentParser
        The command's parser.
    """
    q.add_argument(
        "--grid",
        type=grid_size,
        default=None,
        metavar="N",
        help=f"grid points of the population's uncertainty set checked, vertices included (default {DEFAULT_GRID}); "
        "with min-ks --intersample POINTS none unless given",
    )
    q.add_argument(
        "--search",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="search the set between the checked points for a later settle time (default on); with min-ks "
        "--intersample POINTS it is off unless given",
    )
    q.add_argument(
        "--vertices",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="start the design set from the set's vertices and check them (default on); with min-ks --intersample "
        "POINTS they are checked, and added where worst, only when given",
    )


def verification_options(args: argparse.Namespace) -> dict[str, Any]:
    """The verification keywords of :func:`~optseek.verification.verify_design` from the parsed flags.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.

    Returns
    -------
    dict
        ``grid``, ``search`` and ``vertices`` (a flag not given takes :data:`VERIFICATION_DEFAULTS`).
    """
    return {k: v if (v := getattr(args, k)) is not None else d for k, d in VERIFICATION_DEFAULTS.items()}


def refuse_verification_flags(args: argparse.Namespace) -> None:
    """Refuse ``--grid``, ``--[no-]search`` and ``--[no-]vertices`` given without ``--population``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags (``population`` unset).

    Raises
    ------
    InputError
        Naming the flags, when any was given: they would be ignored.
    """
    if given := given_verification_flags(args):
        raise InputError(
            f"{' '.join(given)}: the verification flags apply to a population's design; add --population FILE "
            "or drop them"
        )


def check_d(pb: Any, d: Any, what: str = "--d") -> int:
    """``d`` if it is an integer in the problem's ``d_range``, else an error that names the range.

    Parameters
    ----------
    pb : Problem
        The problem (its ``d_range`` and ``name``).
    d : int
        The trajectory's ``d``.
    what : str
        Where it came from, for the message (``--d``, a file's ``d``).

    Returns
    -------
    int

    Raises
    ------
    InputError
        Outside ``d_range``.
    """
    lo, hi = pb.d_range
    if not is_int(d) or not lo <= int(d) <= hi:
        raise InputError(f"{what} {d} is outside {pb.name}'s d_range [{lo}, {hi}]: give --d between {lo} and {hi}")
    return int(d)


def given_verification_flags(args: argparse.Namespace) -> list[str]:
    """The verification flags given on the command line (``--grid``, ``--[no-]search``, ``--[no-]vertices``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.

    Returns
    -------
    list of str
        Each as typed (for a message refusing flags that do not apply).
    """
    out = []
    for k in VERIFICATION_DEFAULTS:
        v = getattr(args, k, None)
        if v is not None:
            out.append(f"--grid {v}" if k == "grid" else f"--{'' if v else 'no-'}{k}")
    return out
