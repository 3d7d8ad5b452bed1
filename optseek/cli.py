"""The ``optseek`` command line.

``optseek inverse METHOD --problem NAME|PATH`` evaluates one inversion method
over a problem's trajectory family; ``optseek reproduce`` prints the paper's
Table I and writes its figures; ``optseek min-ks`` certifies the minimum settle
time of any input; ``optseek robustness`` and ``optseek tradeoff`` study its
answers; ``optseek study`` runs design studies over plant populations;
``optseek design-inverse`` designs a low-order inverse filter for a population;
``optseek verify`` re-verifies any design over a population's uncertainty set;
``optseek bench`` times what users call; ``optseek problems`` lists shipped problems.
Results go to standard output (``--json`` for machines, strict JSON);
messages go to standard error.  Exit status: 0 success, 1 an optseek error
(bad input, verification failure, an unproved bound), 2 a usage error,
3 an internal error (a bug: please report it).
"""

from __future__ import annotations

import argparse
import signal
import sys
import traceback
import warnings
from collections.abc import Sequence
from typing import Any

from . import __version__
from .errors import OptseekError, UnboundedInputWarning
from .fixed_order.commands import add_parser as add_design_parser
from .inverses import METHODS
from .inverses.exact import DEFAULT_GAMMA
from .programs.backends import BACKENDS, DEFAULT_TIME_LIMIT
from .programs.spec import OBJECTIVES, PLANT_OBJECTIVES, RESTS
from .simulation import MAX_WINDOW
from .studies.commands import add_parser as add_study_parser
from .verify_command import add_parser as add_verify_parser
from .verify_command import add_verification_flags

__all__ = ["EXIT_ERROR", "EXIT_INTERNAL", "EXIT_OK", "EXIT_USAGE", "build_parser", "main"]

EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3
#: Where to report an internal error.
REPORT = "please report it with the command line and this message to the optseek maintainers"


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {v}")
    return v


def _pos_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _pos_int(text: str) -> int:
    v = _nonneg_int(text)
    if v < 1:
        raise argparse.ArgumentTypeError("expected a positive integer")
    return v


def _fractions(text: str) -> list[float]:
    try:
        vals = [float(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated fractions like 0,0.2,0.5, got {text!r}") from None
    return vals


def _objectives(text: str) -> list[str]:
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


def _gain_list(text: str) -> list[float]:
    if text.strip().lower() in ("", "none", "off"):
        return []
    try:
        vals = [float(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers like 0.001,0.01, got {text!r}") from None
    if not all(-1 < v < float("inf") for v in vals):
        raise argparse.ArgumentTypeError(f"gain changes must be finite and > -1, got {text!r}")
    out = []
    for v in vals:  # each magnitude is tried both ways
        out += [-abs(v), abs(v)] if v != 0 else [0.0]
    return sorted(set(out))


def _window_flag(q: argparse.ArgumentParser) -> None:
    q.add_argument(
        "--max-window",
        type=_pos_int,
        default=MAX_WINDOW,
        metavar="SAMPLES",
        help=f"longest window for proving a tail (default {MAX_WINDOW})",
    )


def _program_flags(q: argparse.ArgumentParser) -> None:
    """Flags shared by the commands that solve settle programs (names match min_settle_time's keywords)."""
    q.add_argument("--r-max", type=_pos_float, help="bound on |r|")
    q.add_argument("--horizon", type=_pos_int, help="free input samples M (default 100, doubled up to 400 if needed)")
    q.add_argument(
        "--time-limit",
        type=_pos_float,
        default=DEFAULT_TIME_LIMIT,
        metavar="SECONDS",
        help=f"limit of each solver call; past it the fallback decides (default {DEFAULT_TIME_LIMIT:g})",
    )
    q.add_argument(
        "--sensitivity",
        type=_gain_list,
        default="0.001,0.01",
        metavar="GAINS",
        help="relative loop-gain changes to re-simulate the input at, each both ways (default 0.001,0.01; off)",
    )
    _window_flag(q)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    p = argparse.ArgumentParser(prog="optseek", description="Settle-time-optimal seeks: dynamic inverses and bounds.")
    p.add_argument("--version", action="version", version=f"optseek {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(q: argparse.ArgumentParser, default_problem: str | None) -> None:
        q.add_argument(
            "--problem",
            default=default_problem,
            required=default_problem is None,
            metavar="NAME|PATH",
            help="a shipped problem name or a .toml file"
            + (f" (default: {default_problem})" if default_problem else ""),
        )
        q.add_argument("--raw", action="store_true", help="use the model as printed, without DC normalization")
        q.add_argument("--json", action="store_true", help="print JSON instead of text")

    q = sub.add_parser(
        "inverse",
        help="evaluate one inversion method over a problem's y_d family",
        description="Evaluate one inversion method over the problem's d family (or one d).",
    )
    q.add_argument("method", choices=sorted(METHODS), metavar="METHOD", help=", ".join(sorted(METHODS)))
    common(q, None)
    q.add_argument("--d", type=_pos_int, help="evaluate a single bang-bang trajectory of this d")
    q.add_argument("--k0", type=_nonneg_int, help="preactuation samples (preact_truncated)")
    q.add_argument("--order", type=_nonneg_int, help="series order mT (taylor) or filter order (hinf, default 13)")
    q.add_argument("--delta", type=_nonneg_int, help="target delay (hinf; without it a settle-aware search picks it)")
    q.add_argument("--normalize-dc", action="store_true", help="scale the hinf design to unity DC gain")
    q.add_argument(
        "--gamma",
        choices=("own_sample", "folded"),
        help=f"gamma convention (state_transfer, x0_zero; default {DEFAULT_GAMMA})",
    )
    q.add_argument(
        "--architecture",
        choices=("ffcli", "ffpi", "ffmpi"),
        default="ffcli",
        help="feedforward architecture (ffpi/ffmpi need a problem with a [loop])",
    )
    _window_flag(q)

    r = sub.add_parser(
        "reproduce",
        help="reproduce the paper's Table I and figures",
        description="Print Table I (computed, beside the paper's values) and write figures.",
    )
    common(r, "stw")
    r.add_argument(
        "--gamma",
        choices=("own_sample", "folded"),
        default=DEFAULT_GAMMA,
        help=f"gamma convention for Table I (default {DEFAULT_GAMMA}); both are shown",
    )
    r.add_argument("--plots", metavar="DIR", help="write PNG figures (Figs. 9, 13-16) into DIR")
    r.add_argument("--no-architectures", action="store_true", help="skip the FFPI/FFCLI/FFMPI comparison (Fig. 9)")

    m = sub.add_parser(
        "min-ks",
        help="certified minimum settle time of any input (QP/LP programs)",
        description="Search the minimum k_s of any input, re-simulate it and certify k_s - 1.",
    )
    common(m, None)
    _program_flags(m)
    m.add_argument("--slew-max", type=_pos_float, help="bound on |r(k) - r(k-1)|")
    m.add_argument("--band", type=_pos_float, help="band half-width as a fraction of the step (default: the problem's)")
    m.add_argument(
        "--objective",
        choices=sorted(OBJECTIVES),
        default=None,
        help="what to minimize at the minimum k_s (default feasibility; with --population whose members "
        "declare lightly damped modes: vibration, the input kept quiet over the modes' ranges)",
    )
    m.add_argument(
        "--solver",
        choices=sorted(BACKENDS),
        help="primary solver (default: daqp for M <= 200, else highs, else clarabel)",
    )
    m.add_argument(
        "--rest",
        choices=tuple(RESTS),
        default="auto",
        help="condition at the horizon: exact rest x(M) = x_ss, or a state whose free response provably stays in "
        "the band (a relaxation: tail, a box; polytope, sum_k G_k |e_k| <= margin); auto: exact for one plant "
        "(default)",
    )
    m.add_argument("--no-incumbent", action="store_true", help="do not seed the search with the closed-form inverses")
    m.add_argument(
        "--band-margin",
        type=float,
        default=None,
        metavar="FRACTION",
        help="solve with each band half-width tightened by this fraction, verify on the real band (default 0; "
        "with --population: chosen automatically and reported)",
    )
    m.add_argument(
        "--population",
        metavar="FILE",
        help="the robust program: one input for a population ([population] table), designed from its vertices "
        "and verified over its uncertainty set",
    )
    add_verification_flags(m)

    rb = sub.add_parser(
        "robustness",
        help="which program answers survive small loop-gain errors (objectives x band margins)",
        description="Solve min-ks with each objective and band margin; re-simulate every answer on nearby loops.",
    )
    common(rb, None)
    _program_flags(rb)
    rb.add_argument(
        "--objectives",
        type=_objectives,
        default=list(PLANT_OBJECTIVES),
        help=f"comma-separated, among {','.join(PLANT_OBJECTIVES)} (default: all)",
    )
    rb.add_argument(
        "--band-margins", type=_fractions, default=[0.0, 0.2, 0.5], help="comma-separated (default 0,0.2,0.5)"
    )

    t = sub.add_parser(
        "tradeoff",
        help="settle time against peak |r| and ||r - r_ss||: the Pareto frontier",
        description="Frontiers of k_s against effort, with the closed-form inverses as points.",
    )
    common(t, None)
    t.add_argument("--horizon", type=_pos_int, default=100, help="program horizon M (default 100)")
    t.add_argument("--ks-max", type=_pos_int, help="last k_s of the frontier (default: the methods' largest, <= 24)")
    t.add_argument("--plot", metavar="FILE", help="write the trade-off plot (PNG)")

    b = sub.add_parser("bench", help="benchmark the min-k_s search: fast path against a naive cvxpy rebuild")
    b.add_argument("--quick", action="store_true", help="fewer repetitions and M = 100 only")
    b.add_argument("--json", action="store_true", help="print JSON instead of text")

    sub.add_parser("problems", help="list the shipped problems")
    add_study_parser(sub)
    add_design_parser(sub)
    add_verify_parser(sub)
    return p


def _warn(
    message: Any, category: type[Warning], filename: str, lineno: int, file: Any = None, line: str | None = None
) -> None:
    print(f"optseek: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``optseek`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    from .commands import HANDLERS as handlers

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
            return handlers[args.command](args)
        except OptseekError as e:
            print(f"optseek: error: {e}", file=sys.stderr)
            return EXIT_ERROR
        except BrokenPipeError:  # e.g. `optseek ... | head`
            return EXIT_OK
        except KeyboardInterrupt:
            print("optseek: interrupted", file=sys.stderr)
            return 130
        except _Terminated:
            print(
                "optseek: terminated (SIGTERM); a study keeps every task it finished: optseek study resume DIR",
                file=sys.stderr,
            )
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
