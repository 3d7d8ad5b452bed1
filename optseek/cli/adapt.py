"""``optseek adapt``: adapt every drive of a population from its own noisy seeks."""

from __future__ import annotations

import argparse
from typing import Any

from ..adapt import ADAPT_BAND_MARGIN, DEFAULT_WINDOW, LAWS, AdaptReport, adapt_population
from ..adapt.budget import DEFAULT_MAX_SEEKS, MAX_BUDGET
from ..adapt.ident import REDESIGNS, ROBUST
from ..adapt.kernel import KERNELS
from ..adapt.kernel_law import TAPS
from ..adapt.run import EVALUATION_SEEKS
from ..errors import InputError
from ..population_kinds import load_population
from ..problem import load_problem
from ..studies.executors import progress
from .args import Subparsers, check_file_target, int_list, nonneg_int, pos_float, pos_int, problem_flags
from .figures import write_figure
from .output import print_json
from .progress import enabled, say

__all__ = ["add_parser"]


def _fraction(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not 0 <= v < 1:  # nan fails too
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1), got {text!r}")
    return v


def _budget(text: str) -> int | None:
    if text.strip().lower() == "none":
        return None
    try:
        v = int(text)
    except ValueError:
        v = 0
    if not 1 <= v <= MAX_BUDGET:
        raise argparse.ArgumentTypeError(f"expected a number of seeks in 1 .. {MAX_BUDGET} or 'none', got {text!r}")
    return v


def _members(text: str) -> list[int]:
    return int_list(text, "member", 0)


def add_parser(sub: Subparsers) -> None:
    """Add ``adapt`` to the top-level subparsers.

    Parameters
    ----------
    sub : Subparsers
        The top-level subparsers.
    """
    q = sub.add_parser(
        "adapt",
        help="adapt each drive of a population from its own noisy seeks (ident, ilc, inverse or kernel)",
        description="Start every drive of a population from the nominal zero-order design and adapt it from its "
        "own noisy seeks under the safeguard; report each drive's true settle time after every seek beside its own "
        "optimum.",
    )
    problem_flags(q, None)
    q.add_argument(
        "--population", required=True, metavar="FILE", help="a TOML file with a [population] table (as in study specs)"
    )
    q.add_argument(
        "--model",
        metavar="FILE",
        help="the model structure the laws are told, a population file (default --population's): drives from a "
        "wider population than it declares are drives the model does not describe",
    )
    q.add_argument("--law", choices=sorted(LAWS), default="ident", help="the adaptation law (default ident)")
    q.add_argument(
        "--steps",
        "--seeks",
        dest="seeks",
        type=pos_int,
        default=10,
        metavar="N",
        help="steps per drive, each one proposal judged with its repeats (default 10; --seeks is its former name)",
    )
    q.add_argument(
        "--max-seeks",
        type=_budget,
        default=DEFAULT_MAX_SEEKS,
        metavar="N",
        help=f"the budget: physical seeks per drive, repeats and evaluation seeks included (default "
        f"{str(DEFAULT_MAX_SEEKS).lower()}; 'none' for no budget; a single-track seek takes about a millisecond)",
    )
    q.add_argument("--noise", type=_fraction, default=0.01, metavar="SIGMA", help="noise, fraction of the step (0.01)")
    q.add_argument("--runout", type=_fraction, default=0.0, metavar="A", help="runout amplitude, fraction of the step")
    q.add_argument("--r-max", type=pos_float, metavar="R", help="bound on |r| for every design")
    q.add_argument("--horizon", type=pos_int, default=100, metavar="M", help="free input samples (default 100)")
    q.add_argument(
        "--window",
        type=pos_int,
        default=DEFAULT_WINDOW,
        metavar="N",
        help=f"samples measured per seek, more than --horizon (default {DEFAULT_WINDOW})",
    )
    q.add_argument(
        "--band-margin",
        type=_fraction,
        default=ADAPT_BAND_MARGIN,
        metavar="F",
        help=f"the designs' band margin, room for noise and estimate error (default {ADAPT_BAND_MARGIN})",
    )
    q.add_argument(
        "--start-d",
        type=pos_int,
        metavar="D",
        help="the start design's bang-bang trajectory d, 2 D samples long (default: the zero-order series' best)",
    )
    q.add_argument("--seed", type=nonneg_int, default=0, metavar="S", help="noise seed (default 0)")
    q.add_argument("--members", type=_members, metavar="I[,I...]", help="adapt only these members")
    q.add_argument("--count", type=pos_int, metavar="N", help="adapt only the first N members")
    q.add_argument(
        "--evaluation-seeks",
        type=nonneg_int,
        default=EVALUATION_SEEKS,
        metavar="N",
        help=f"seeks for the measured averages before and after (default {EVALUATION_SEEKS})",
    )
    q.add_argument("--no-optimum", action="store_true", help="skip each drive's own optimum (a program per drive)")
    q.add_argument("--redesign", choices=REDESIGNS, help="ident only: what is redesigned (default program)")
    q.add_argument(
        "--robust",
        choices=ROBUST,
        help="ident only: allow for the estimate's spread by a wider band margin (default), over its box's corners, "
        "or along its widest principal axes",
    )
    q.add_argument(
        "--order", type=pos_int, metavar="N", help="ident --redesign fixed_order: the filter's order (the start's)"
    )
    q.add_argument(
        "--no-model-check",
        action="store_true",
        help="ident only: keep the model to the end (default: hand a drive that fails the model checks to kernel)",
    )
    q.add_argument(
        "--intersample",
        choices=("auto", "off"),
        help="ident only: where the program redesign claims k_s: 'auto' (default) for every instant on a population "
        "whose members carry their continuous plants (the HDD populations), 'off' at the samples",
    )
    q.add_argument("--taps", type=pos_int, metavar="N", help=f"kernel only: the deviation's length (default {TAPS})")
    q.add_argument("--kernel", choices=KERNELS, help="kernel only: the prior's stable-spline kernel (default tc)")
    q.add_argument(
        "--probe",
        type=float,
        metavar="F",
        help="kernel only: add to each design a probing step of peak at most F * r_max, where the posterior is "
        "widest, kept only when the design still settles by its k_s on the estimate (default 0: none)",
    )
    q.add_argument("--workers", type=pos_int, default=1, metavar="N", help="worker processes (default 1)")
    q.add_argument("--plot", metavar="FILE", help="write the convergence figure (PNG)")
    q.set_defaults(handler=_cmd_adapt)


def _cmd_adapt(args: argparse.Namespace) -> int:
    check_file_target(args.plot, "--plot")  # before the drives run, not after
    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    pop = load_population(args.population)
    model = load_population(args.model) if args.model else None
    if args.members is not None and args.count is not None:
        raise InputError("give --members or --count, not both")
    members: Any = (
        args.members if args.members is not None else (range(min(args.count, pop.count)) if args.count else None)
    )
    law_options: dict[str, Any] = {}
    for flag, law in (
        ("redesign", "ident"),
        ("robust", "ident"),
        ("order", "ident"),
        ("taps", "kernel"),
        ("kernel", "kernel"),
        ("probe", "kernel"),
    ):
        if getattr(args, flag) is not None:
            if args.law != law:
                raise InputError(f"--{flag} is an option of the {law} law, not of {args.law}")
            law_options[flag] = getattr(args, flag)
    if args.intersample is not None:
        if args.law != "ident":
            raise InputError(f"--intersample is an option of the ident law, not of {args.law}")
        law_options["intersample"] = None if args.intersample == "auto" else False
    if args.no_model_check:
        if args.law != "ident":
            raise InputError(f"--no-model-check is an option of the ident law, not of {args.law}")
        law_options["model_check"] = False
    n = pop.count if members is None else len(members)
    budget = "no budget" if args.max_seeks is None else f"at most {args.max_seeks} physical seeks"
    say(f"adapting {n} drives with the {args.law} law, {args.seeks} steps each, {budget}")
    rep = adapt_population(
        pb,
        pop,
        args.law,
        seeks=args.seeks,
        noise=args.noise,
        runout=args.runout or None,
        r_max=args.r_max,
        horizon=args.horizon,
        window=args.window,
        start_d=args.start_d,
        band_margin=args.band_margin,
        seed=args.seed,
        members=members,
        evaluation_seeks=args.evaluation_seeks,
        optimum=not args.no_optimum,
        workers=args.workers,
        progress=progress(n, enabled=enabled()),
        law_options=law_options,
        model=model,
        max_seeks=args.max_seeks,
    )
    if args.json:  # the result first: a plot that fails afterwards does not lose it
        print_json("adapt", rep.to_dict())
    else:
        _print(rep)
    if args.plot:
        _save(rep, args.plot)
    return 0


def _print(rep: AdaptReport) -> None:
    own = rep.own_optimum
    print(
        f"{rep.problem}: law {rep.law}, {len(rep.drives)} drives, {rep.seeks} steps, noise {rep.noise:g}"
        + (", no budget" if rep.max_seeks is None else f", at most {rep.max_seeks} physical seeks per drive")
        + (f", runout {rep.runout:g}" if rep.runout else "")
        + (f", |r| <= {rep.r_max:g}" if rep.r_max is not None else "")
    )
    print(f"{'step':>5}{'median k_s':>12}{'worst k_s':>11}")
    for j, (m, w) in enumerate(zip(rep.median_ks_by_seek, rep.worst_ks_by_seek, strict=True)):
        print(f"{j:>5}{_fmt(m):>12}{_fmt(w):>11}")
    print(f"own optimum: median {_fmt(own['median'])}, worst {_fmt(own['worst'])}")
    gap, reps = rep.gap, rep.repeat_seeks
    print(
        f"gap to the own optimum at the last step: median {_fmt(gap['median'])}, worst {_fmt(gap['worst'])}; "
        f"{rep.worse_than_start} drives worse than their start (at the samples)"
    )
    gb = rep.gap_between
    if gb["worst"] is not None or gb["median"] is not None:
        print(
            f"gap to the own optimum for every instant (the head between samples): median {_fmt(gb['median'])}, "
            f"worst {_fmt(gb['worst'])}"
        )
    phys = rep.physical_seeks
    print(
        f"physical seeks per drive (steps, repeats and evaluation seeks): median {_fmt(phys['median'])}, worst "
        f"{_fmt(phys['worst'])} ({phys['total']} in all)"
        + (f"; the budget ended {rep.budget_exhausted} drives' adaptation early" if rep.budget_exhausted else "")
    )
    print(
        f"the safeguard's repeated seeks per drive: median {_fmt(reps['median'])}, worst {_fmt(reps['worst'])} "
        f"({reps['total']} in all)"
        + (f"; {rep.handovers} drives handed over to kernel" if rep.handovers else "")
        + (f"; {rep.refined_ties} ties at the samples sought again on the law's model" if rep.refined_ties else "")
    )
    before = [d.measured_before for d in rep.drives if d.measured_before is not None]
    after = [d.measured_after for d in rep.drives if d.measured_after is not None]
    if before and after:
        print(
            f"measured k_s, average over the drives: {sum(before) / len(before):.2f} before, "
            f"{sum(after) / len(after):.2f} after"
        )


def _fmt(v: Any) -> str:
    return "none" if v is None else f"{v:g}"


def _save(rep: AdaptReport, path: str) -> None:
    write_figure(path, lambda ax: rep.plot(ax=ax))
