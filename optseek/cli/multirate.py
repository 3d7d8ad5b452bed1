"""``optseek multirate``: the minimum settle time with a feedforward that changes several times per sample period.

The handler prints one row per rate (text) or one document (``--json``), and raises
:class:`~optseek.OptseekError` for bad input (:func:`optseek.cli.main` turns it into
``optseek: error: ...`` and exit status 1).
"""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import InputError
from ..problem import load_problem
from ..programs.multirate import LP_TIME_LIMIT, multirate_settle_time
from ..settle import Band
from .args import EXIT_ERROR, EXIT_OK, Subparsers, int_list, intersample_arg, pos_float, pos_int, problem_flags
from .output import print_json

__all__ = ["add_parser"]


def _rates(text: str) -> list[int]:
    return int_list(text, "rate", 1)


def add_parser(sub: Subparsers) -> None:
    """Add ``multirate`` to the top-level subparsers.

    Parameters
    ----------
    sub : Subparsers
        The top-level subparsers.
    """
    q = sub.add_parser(
        "multirate",
        help="minimum settle time with a feedforward changing several times per sample period",
        description="For each rate, the minimum k_s over |r| <= r_max at the servo rate and |u_ff| <= u_max changing "
        "RATE times per period (its own hold into the plant; the compensator at the servo rate), held after M. "
        "The problem needs a continuous plant (ieej_hdd). Each k_s is proved, and its lower bound certified, at "
        "the samples or for every instant.",
    )
    problem_flags(q, None)
    q.add_argument("--rates", type=_rates, default=[1, 2, 4], help="comma-separated rates (default 1,2,4)")
    q.add_argument("--r-max", type=pos_float, required=True, help="bound on |r| (required)")
    q.add_argument(
        "--u-max", type=float, required=True, help="bound on |u_ff|, in the plant input's units (required; 0: none)"
    )
    q.add_argument("--horizon", type=pos_int, default=100, help="inputs free for M samples, then held (default 100)")
    q.add_argument("--band", type=pos_float, help="band half-width as a fraction of the step (default: the problem's)")
    q.add_argument(
        "--intersample",
        type=intersample_arg,
        default="auto",
        metavar="auto|off|POINTS",
        help="where k_s is claimed: 'auto' (default): for every instant, proved on 16 points per period; 'off': at "
        "the samples; a number: every instant on that many points per period",
    )
    q.add_argument(
        "--time-limit", type=pos_float, default=LP_TIME_LIMIT, help=f"seconds per LP (default {LP_TIME_LIMIT:g})"
    )
    q.set_defaults(handler=_cmd_multirate)


def _cmd_multirate(args: argparse.Namespace) -> int:
    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    if pb.sampled is None:
        raise InputError(
            f"problem {pb.name!r} has no continuous plant: a feedforward between samples needs one (try --problem "
            'ieej_hdd, or a TOML with [loop] builder = "sampled")'
        )
    band = pb.band if args.band is None else Band.fraction(args.band, step=pb.band.target)
    inter: Any = {"auto": True, "off": False}.get(args.intersample, args.intersample)
    results = [
        multirate_settle_time(
            pb, rate, r_max=args.r_max, u_max=args.u_max, horizon=args.horizon, band=band, intersample=inter,
            time_limit=args.time_limit,
        )
        for rate in args.rates
    ]  # fmt: skip
    if args.json:
        print_json("multirate", {"problem": pb.name, "dt": pb.dt, "results": [r.to_dict() for r in results]})
    else:
        where = "every instant" if inter is not False else "the samples"
        print(f"{pb.name}: |r| <= {args.r_max:g}, |u_ff| <= {args.u_max:g}, held after M = {args.horizon}; "
              f"k_s claimed at {where}, band {band.describe()}")  # fmt: skip
        print(f"{'rate':>5} {'k_s':>5} {'lower':>6} {'status':>9} {'k_s at samples':>15} {'rows between':>13} "
              f"{'seconds':>8}")  # fmt: skip
        for r in results:
            ks = "-" if r.ks is None else str(r.ks)
            kss = "-" if r.ks_samples is None else str(r.ks_samples)
            print(f"{r.rate:>5} {ks:>5} {r.lower_bound!s:>6} {r.status:>9} {kss:>15} {len(r.offsets):>13} "
                  f"{r.timings['total_s']:>8.2f}")  # fmt: skip
    return EXIT_OK if all(r.status != "infeasible" for r in results) else EXIT_ERROR
