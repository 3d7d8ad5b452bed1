"""``optseek design-inverse``: a low-order robust inverse filter for a population, from the command line."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..errors import InputError
from ..fixed_order.design import METHODS, design_inverse
from ..fixed_order.nlp import SIMULATIONS
from ..fixed_order.shape import DEFAULT_RHO
from ..fixed_order.table import order_table
from ..population_kinds import load_population
from ..problem import load_problem
from ..vibration import VibrationLimit
from .args import (
    Subparsers,
    check_file_target,
    int_list,
    nonneg_int,
    pos_float,
    pos_int,
    verification_flags,
    verification_options,
)
from .figures import write_figure
from .output import print_json
from .progress import say, step
from .verify import print_verified

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """Add ``design-inverse`` to the top-level subparsers.

    Parameters
    ----------
    sub : Subparsers
        The top-level subparsers.
    """
    q = sub.add_parser(
        "design-inverse",
        help="a low-order inverse filter for a plant population (LP with a fixed denominator, or NLP)",
        description="Design one fixed-order filter r = Q(z) y_d for every member of a population and verify it on "
        "all of them; compare with the closed-form inverses on the same members.",
    )
    q.add_argument("--problem", required=True, metavar="NAME|PATH", help="a shipped problem name or a .toml file")
    q.add_argument(
        "--population", required=True, metavar="FILE", help="a TOML file with a [population] table (as in study specs)"
    )
    g = q.add_mutually_exclusive_group(required=True)
    g.add_argument("--order", type=nonneg_int, metavar="N", help="filter order len(den) - 1")
    g.add_argument(
        "--orders",
        type=_orders,
        metavar="N,N,...",
        help="a table: the best verified worst case at each order, LP and NLP (e.g. 2,3,4,5,6,7,8)",
    )
    q.add_argument("--kp", type=nonneg_int, metavar="K", help="poles at the origin (default: order - deg B_mCL)")
    q.add_argument(
        "--d",
        type=_ds,
        default=1,
        metavar="D[,D...]",
        help="bang-bang trajectory d, or several (each member's worst over them; default 1)",
    )
    q.add_argument("--r-max", type=pos_float, metavar="X", help="bound on |r|")
    q.add_argument("--method", choices=METHODS, default="best", help="lp, nlp or the better of both (default best)")
    q.add_argument(
        "--vibration-level",
        type=pos_float,
        metavar="X",
        help="LP only: bound the filter output's residual vibration over the population's declared modes "
        "at X |r_ss| (e.g. 0.2)",
    )
    q.add_argument(
        "--band-margin",
        type=float,
        default=0.0,
        metavar="FRACTION",
        help="design on each band half-width tightened by this fraction, verify on the real band (default 0; "
        "e.g. 0.1 for room between the design set's plants)",
    )
    q.add_argument("--rho", type=pos_float, default=DEFAULT_RHO, help=f"pole radius (default {DEFAULT_RHO})")
    q.add_argument("--k-target", type=pos_int, metavar="K", help="design for this k_s only (no search)")
    q.add_argument("--design-members", type=pos_int, default=4, metavar="N", help="first design set size (default 4)")
    q.add_argument("--max-rounds", type=pos_int, metavar="N", help="cutting-plane rounds (default 8)")
    q.add_argument("--simulation", choices=SIMULATIONS, help="NLP simulation (default recursion)")
    q.add_argument("--worst-case", action="store_true", help="NLP: minimize the worst plant's violation (epigraph)")
    q.add_argument("--compare-starts", action="store_true", help="NLP: report cold and warm starts side by side")
    q.add_argument("--program-bound", action="store_true", help="also compute the robust settle program's worst case")
    q.add_argument(
        "--intersample",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also prove the filter's settle time for every instant on each member (about 0.1 s a member); "
        "default: on when the problem and the population's members carry continuous plants (ieej_hdd and an HDD "
        "population); the design and its worst k_s stay at the samples",
    )
    q.add_argument("--plot", metavar="FILE", help="write the k_s distribution (PNG)")
    q.add_argument("--json", action="store_true", help="print JSON instead of text")
    verification_flags(q)
    q.set_defaults(handler=run)


def _ds(text: str) -> int | list[int]:
    out = int_list(text, "bang-bang d values", 1)
    return out[0] if len(out) == 1 else out


def _orders(text: str) -> list[int]:
    return int_list(text, "filter orders", 0)


def run(args: argparse.Namespace) -> int:
    """Dispatch ``optseek design-inverse``; exit status 1 when no filter was found.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status.
    """
    check_file_target(args.plot, "--plot")  # before the design runs, not after
    nlp_only = [f for f, on in (("--simulation", args.simulation is not None), ("--worst-case", args.worst_case),
                                ("--compare-starts", args.compare_starts)) if on]  # fmt: skip
    if args.method == "lp" and nlp_only:
        raise InputError(f"{', '.join(nlp_only)}: NLP options, and --method lp was asked for; drop them or use nlp")
    pb = load_problem(args.problem)
    pop = load_population(args.population)
    kw: dict[str, Any] = {"max_rounds": args.max_rounds} if args.max_rounds is not None else {}
    kw |= {"kp": args.kp, "rho": args.rho, "k_target": args.k_target, "design_members": args.design_members}
    kw |= {"simulation": args.simulation or "recursion", "worst_case": args.worst_case, "band_margin": args.band_margin}
    kw |= verification_options(args) | {"intersample": args.intersample}
    if args.vibration_level is not None:
        kw["vibration"] = _vibration(args, pb, pop)
    if args.orders:
        return _table(args, pb, pop, kw)
    say(f"designing an order-{args.order} filter ({args.method}) over {pop.count} members")
    res = design_inverse(
        pb,
        pop,
        order=args.order,
        d=args.d,
        r_max=args.r_max,
        method=args.method,
        compare_starts=args.compare_starts,
        program_bound=args.program_bound,
        **kw,
    )
    if res.success and not res.agree:
        print(
            f"optseek: warning: the cutting planes stopped without agreement after {res.rounds} rounds: the filter "
            f"meets {res.k_target} on its design set but {res.worst_ks} on the verification set (reported); "
            "try --max-rounds or a larger --design-members",
            file=sys.stderr,
        )
    if args.json:
        print_json("design-inverse", res.to_dict() | {"problem": pb.name})  # a design file: load_design checks it
    else:
        _print(res, pb.name, pop.count)
    if args.plot:  # after the result: a figure that fails does not lose it
        _save(res, args.plot, f"{pb.name}: fixed order {args.order} over {pop.count} members")
    if not res.success:  # the report above says why; the exit status and stderr say it failed
        print(f"optseek: error: no filter: {res.note} ({res.solver.status})", file=sys.stderr)
        return 1
    return 0


def _vibration(args: argparse.Namespace, pb: Any, pop: Any) -> Any:
    """``--vibration-level``'s limit over the population's declared modes, or a clear error."""
    if args.method != "lp":
        raise InputError("--vibration-level bounds rows linear in the taps of a fixed denominator: add --method lp")
    modes = pop.declared_modes(pb, needed_by=f"--vibration-level (over the members of {args.population})")
    return VibrationLimit(modes, level=args.vibration_level)


def _save(result: Any, path: str, title: str) -> None:
    write_figure(path, lambda ax: result.plot(ax=ax), title=title)


def _table(args: argparse.Namespace, pb: Any, pop: Any, kw: dict[str, Any]) -> int:
    methods = ("lp", "nlp") if args.method == "best" else (args.method,)
    with step(f"designing filters of orders {', '.join(map(str, args.orders))} over {pop.count} members"):
        tab = order_table(
            pb, pop, args.orders, methods=methods, d=args.d, r_max=args.r_max, program_bound=args.program_bound,
            progress=say, **kw,
        )  # fmt: skip
    if args.json:
        print_json("design-inverse orders", tab.to_dict())
    else:
        _print_table(tab, pb, args, methods)
    if args.plot:  # after the result, as above
        _save(tab, args.plot, f"{pb.name}: worst k_s against order over {pop.count} members")
    return 0


def _print_table(tab: Any, pb: Any, args: argparse.Namespace, methods: tuple[str, ...]) -> None:
    bound = "" if tab.r_max is None else f", |r| <= {tab.r_max:g}"
    print(f"{pb.name}: best verified worst k_s at the samples over {tab.members} members at d = {tab.d}{bound}")
    print(f"{'order':>6}" + "".join(f"{m:>8}" for m in methods) + "   (kp, design set, rounds, time)")
    for o in args.orders:
        rows = [r for r in tab.rows if r.order == o]
        cells = "".join(f"{'-' if r.worst_ks is None else r.worst_ks:>8}" for r in rows)
        info = "; ".join(
            f"{r.method}: kp {r.kp}, {r.design_size}, {r.rounds}, {r.time_s:.1f} s"
            + ("" if r.worst_ks_between is None else f", every instant {r.worst_ks_between}")
            for r in rows
        )
        print(f"{o:>6}{cells}   ({info})")
    _print_comparisons(tab, "")


def _print_comparisons(res: Any, indent: str) -> None:
    """The closed-form worst cases and the robust program's, of a design or a table."""
    closed = ", ".join(f"{k} {v}" for k, v in res.closed_form_worst.items())
    print(f"{indent}closed-form worst on the same verification set: {closed}")
    if res.program_bound is not None:
        print(
            f"{indent}robust settle program (one open-loop input): worst {res.program_bound} on the members"
            + (f"; certified optimum {res.program_design_ks} on its design set" if res.program_design_ks else "")
        )


def _print(res: Any, name: str, count: int) -> None:
    head = f"{name}: fixed-order inverse, order {res.order}, kp {res.kp}, d = {res.d}, method {res.method}"
    head += f", designed with band margin {res.band_margin:g}" if res.band_margin else ""
    print(head)
    if not res.success:
        print(f"  failed: {res.note} ({res.solver.status})")
        return
    print(
        f"  worst k_s {res.worst_ks} at the samples on {count} members; design set of {res.design_size} plants after "
        f"{res.rounds} round(s), target {res.k_target}"
        + (f"; certified: none over this denominator settles the design set in {res.certified_lower - 1}"
           if res.certified_lower is not None else "")
    )  # fmt: skip
    b = res.between
    if b is not None:
        head = f"  for every instant (proved on each of the {len(b.members)} members, {b.points} points per period): "
        if b.worst_ks is not None:
            body = f"median {b.median_ks}, worst {b.worst_ks}"
        else:
            body = (
                f"not proved on {sum(k is None for k in b.ks)} of them (unstable, or the tail not reached within the "
                "proof's window: see optseek.members_between.BetweenOnMembers)"
            )
        print(head + body + "; the worst k_s above is at the samples")
    _print_comparisons(res, "  ")
    if res.verified_on is not None:
        print_verified(res.verified_on)
    print(f"  num = {[float(f'{c:.10g}') for c in res.num]}")
    print(f"  den = {[float(f'{c:.10g}') for c in res.den]}")
    s = res.solver
    print(f"  solver: {s.status}, {s.iterations} iterations, {s.time_s:.2f} s")
    for st in res.starts:
        print(
            f"  NLP from {st.start:<24} target {st.k_target}: {st.iterations:4d} iterations, {st.time_s:6.2f} s, "
            f"objective {st.objective:.3g}, {'met' if st.meets else 'not met'}"
        )
    if res.note:
        print(f"  note: {res.note}")
