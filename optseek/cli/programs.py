"""``optseek min-ks``, ``optseek robustness`` and ``optseek tradeoff``: the settle programs from the command line.

Each handler takes the parsed :class:`argparse.Namespace`, prints results to standard
output and messages to standard error, and raises :class:`~optseek.OptseekError` for bad
input (:func:`optseek.cli.main` turns it into ``optseek: error: ...`` and exit status 1).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..errors import InputError
from ..population_kinds import load_population
from ..problem import load_problem
from ..programs import min_settle_time, robust_between, robust_settle_time
from ..programs.backends import BACKENDS
from ..programs.robustness import robustness_table
from ..programs.spec import OBJECTIVES, PLANT_OBJECTIVES, RESTS
from ..settle import Band
from ..tradeoff import settle_tradeoff
from .args import (
    EXIT_ERROR,
    EXIT_OK,
    Subparsers,
    check_file_target,
    fractions,
    intersample_arg,
    objectives,
    pos_float,
    pos_int,
    problem_flags,
    program_flags,
    refuse_verification_flags,
    verification_flags,
    verification_options,
)
from .figures import write_figure
from .output import print_json
from .progress import say
from .verify import print_verified

__all__ = ["add_parser"]


def add_parser(sub: Subparsers) -> None:
    """Add ``min-ks``, ``robustness`` and ``tradeoff`` to the top-level subparsers.

    Parameters
    ----------
    sub : Subparsers
        The top-level subparsers.
    """
    m = sub.add_parser(
        "min-ks",
        help="certified minimum settle time of any input (QP/LP programs)",
        description="Search the minimum k_s of any input, re-simulate it and certify k_s - 1.",
    )
    problem_flags(m, None)
    program_flags(m)
    m.add_argument("--slew-max", type=pos_float, help="bound on |r(k) - r(k-1)|")
    m.add_argument("--band", type=pos_float, help="band half-width as a fraction of the step (default: the problem's)")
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
        help="which inputs the bound is over, by what they must do at the horizon M: 'hold': the input is held at "
        "r_ss after M samples, nothing asked of the state (the drive's own bound for M free samples); 'exact': "
        "every plant is exactly at rest at M; 'tail' / 'polytope': at M the state lies in a box / polytope from "
        "which the free response provably stays in the band; 'auto' (default): hold where a mode still rings at "
        "M, else exact for one plant and polytope for several",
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
    m.add_argument(
        "--intersample",
        type=intersample_arg,
        default="auto",
        metavar="auto|off|POINTS",
        help="where k_s is claimed: 'auto' (default): for every instant when the problem has a continuous plant "
        "(ieej_hdd: rows between samples, settling proved on 16 points per period and between them), else at the "
        "samples, and at the samples with --population; 'off': at the samples; a number: every instant, proved on "
        "that many points per period (with --population: the cutting planes over its members, every one proved "
        "for every instant)",
    )
    verification_flags(m)
    m.add_argument("--plot", metavar="FILE", help="write the input and every plant's output with the band (PNG)")

    m.set_defaults(handler=_cmd_min_ks)

    rb = sub.add_parser(
        "robustness",
        help="which program answers survive small loop-gain errors (objectives x band margins)",
        description="Solve min-ks with each objective and band margin; re-simulate every answer on nearby loops.",
    )
    problem_flags(rb, None)
    program_flags(rb)
    rb.add_argument(
        "--objectives",
        type=objectives,
        default=list(PLANT_OBJECTIVES),
        help=f"comma-separated, among {','.join(PLANT_OBJECTIVES)} (default: all)",
    )
    rb.add_argument(
        "--band-margins", type=fractions, default=[0.0, 0.2, 0.5], help="comma-separated (default 0,0.2,0.5)"
    )

    rb.set_defaults(handler=_cmd_robustness)

    t = sub.add_parser(
        "tradeoff",
        help="settle time against peak |r| and ||r - r_ss||: the Pareto frontier",
        description="Frontiers of k_s against effort, with the closed-form inverses as points.",
    )
    problem_flags(t, None)
    t.add_argument("--horizon", type=pos_int, default=100, help="program horizon M (default 100)")
    t.add_argument("--ks-max", type=pos_int, help="last k_s of the frontier (default: the methods' largest, <= 24)")
    t.add_argument("--plot", metavar="FILE", help="write the trade-off plot (PNG)")
    t.set_defaults(handler=_cmd_tradeoff)


def _band_of(pb: Any, width: float | None) -> Band:
    return pb.band if width is None else Band.fraction(width, step=pb.band.target)


def _cmd_min_ks(args: argparse.Namespace) -> int:
    check_file_target(args.plot, "--plot")  # before the work, not after
    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    solve: Any = min_settle_time
    pop = load_population(args.population) if args.population is not None else None
    if pop is None:
        refuse_verification_flags(args)
    if args.objective == "vibration":
        if pop is None:
            raise InputError(
                "--objective vibration keeps the input quiet over a population's lightly damped modes, and no "
                "--population was given; add --population with a resonance spec "
                "(e.g. problems/studies/hdd-resonance-ffcli.toml) or choose another --objective"
            )
        pop.declared_modes(pb, needed_by=f"--objective vibration (over the members of {args.population})")
    if pop is not None:
        solve = lambda system, **kw: robust_settle_time(  # noqa: E731
            system, pop, nominal=pb, progress=say, **verification_options(args), **kw
        )
    if pop is not None and args.intersample not in ("auto", "off"):
        return _robust_between(args, pb, pop)
    extra: dict[str, Any] = {}
    target: Any = pb.system
    if pop is None:
        target = pb  # the problem itself: its continuous plant, when it has one
        extra["intersample"] = {"auto": None, "off": False}.get(args.intersample, args.intersample)
    res = solve(
        target,
        **extra,
        band=_band_of(pb, args.band),
        r_max=args.r_max,
        slew_max=args.slew_max,
        horizon=args.horizon,
        objective=args.objective,
        rest=args.rest,
        solver=args.solver,
        time_limit=args.time_limit,
        incumbent=not args.no_incumbent,
        max_window=args.max_window,
        band_margin=args.band_margin,
        sensitivity_gains=args.sensitivity,
    )
    out = res.to_dict() | {"problem": pb.name, "dt": pb.dt}
    code = EXIT_OK if res.status != "unverified" else EXIT_ERROR
    if code == EXIT_ERROR:
        print(
            f"optseek: error: the bound could not be proved (status unverified): no checked certificate for "
            f"ks = {'-' if res.ks is None else res.ks - 1}; try --solver clarabel, a longer --time-limit, or "
            "another --horizon",
            file=sys.stderr,
        )
    if res.fragile:
        worst = ", ".join(f"{s.gain_change:+.2%}: {s.ks if s.ks is not None else 'never'}" for s in res.sensitivity)
        print(
            f"optseek: warning: the optimum is fragile: ks = {res.ks} nominally, but with the loop gain changed by "
            f"{worst}; try --objective energy --band-margin 0.5",
            file=sys.stderr,
        )
    if res.hint:
        print(f"optseek: hint: {res.hint}", file=sys.stderr)
    v = res.verification
    if v is not None and res.ks is not None and not v.agree:
        print(
            f"optseek: warning: the cutting planes stopped without agreement after {v.rounds} rounds: the input "
            f"settles its design set in {res.ks} but the verification set in "
            f"{'never' if v.worst_ks is None else v.worst_ks} (the best verified round, {v.round}, is returned)",
            file=sys.stderr,
        )
    if args.json:
        print_json("min-ks", out)
    else:
        _print_min_ks(res, pb)
    if args.plot and res.r is not None:  # after the result: a figure that fails does not lose it
        title = f"{pb.name}: minimum k_s = {res.ks} ({res.status})"
        write_figure(args.plot, lambda ax: res.plot(ax=ax), panels=2, title=title)
    return code


def _robust_between(args: argparse.Namespace, pb: Any, pop: Any) -> int:
    """``min-ks --population FILE --intersample POINTS``: the cutting planes for every instant over the members."""
    if pb.sampled is None:
        raise InputError(
            f"--intersample {args.intersample} needs the problem's continuous plant, and {pb.name!r} has none; drop "
            "--intersample (the robust program at the samples) or use a problem with one (ieej_hdd)"
        )
    given = [f for f, v in (("--objective", args.objective), ("--band-margin", args.band_margin),
                            ("--slew-max", args.slew_max)) if v is not None]  # fmt: skip
    if given:
        raise InputError(
            f"{', '.join(given)} with --population and --intersample POINTS: the every-instant cutting planes take "
            "--r-max, --horizon, --band, --solver and --time-limit only; drop the others"
        )
    vertices, grid = bool(getattr(args, "vertices", None)), int(getattr(args, "grid", None) or 0)
    search = bool(getattr(args, "search", None))
    on = " and the set's vertices" if vertices or grid else ""
    on += f" and {grid} grid points" if grid else ""
    on += ", searching between them" if search else ""
    say(f"every-instant cutting planes over the {pop.count} members of {args.population}{on}")
    rb = robust_between(
        pb, pop, r_max=args.r_max, horizon=args.horizon or 100, band=_band_of(pb, args.band),
        points=args.intersample, solver=args.solver, time_limit=args.time_limit, vertices=vertices, grid=grid,
        search=search,
    )  # fmt: skip
    res = rb.bound
    code = EXIT_OK if res.status != "unverified" else EXIT_ERROR
    if args.json:
        print_json("min-ks", res.to_dict() | {"problem": pb.name, "dt": pb.dt, "robust_between": rb.to_dict()})
    else:
        _print_min_ks(res, pb)
        print(rb.claim)
        if not rb.agree:
            print(f"the cutting planes stopped after {rb.rounds} rounds without agreement")
    if args.plot and res.r is not None:
        title = f"{pb.name}: k_s = {res.ks} for every instant on the design set ({res.status})"
        write_figure(args.plot, lambda ax: res.plot(ax=ax), panels=2, title=title)
    return code


def _print_min_ks(res: Any, pb: Any) -> None:
    v = res.verification
    if res.ks is None:
        print(f"{pb.name}: no input settles within the horizon M = {res.spec.horizon} ({res.status})")
    else:
        on = (
            ""
            if not res.band_margin or res.instants == "continuous"
            else f" on the tightened band {res.solve_band.describe()}"
        )
        where = "for every instant (continuous time)" if res.instants == "continuous" else "at the samples"
        print(
            f"{pb.name}: minimum ks{on} = {res.ks} samples ({1e3 * res.ks * pb.dt:.3f} ms) {where}, status {res.status}"
        )
        print(
            f"  input: peak |r| = {res.peak_r:.4g}, r_ss = {res.r_ss:.4g}, objective {res.spec.objective}"
            + (f" = {res.objective_value:.6g}" if res.objective_value is not None else "")
            + ("" if res.objective_status in ("none", "optimal") else f" ({res.objective_status})")
        )
        b = res.between
        if b is not None:
            print(
                f"  between samples: ks = {b.ks} for every instant (t_s <= {1e6 * b.t_s:.4g} us), {b.ks_samples} "
                f"at the samples; largest |y - {b.band.target:g}| on the grid after sample {b.ks_samples}: "
                f"{b.peak_after_samples:.4g}; proved on {b.points} points per period, bounds between them, tail from "
                f"sample {b.tail_start}"
            )
        else:
            print(f"  re-simulated (two routes) on the band {res.band.describe()}: ks = {max(s.ks for s in res.seeks)}")
        lb = "none proved" if res.lower_bound is None else f"{res.lower_bound} samples"
        at = " for every instant" if res.instants == "continuous" else " at the samples"
        print(f"  certified lower bound on the band {res.band.describe()}{at}: {lb}")
        print(f"  the bound covers {res.covers} (rest {res.spec.rest})")
        if res.sensitivity:
            print(
                "  nearby loop gains (at the samples): "
                + ", ".join(f"{s.gain_change:+.2%} -> {s.ks if s.ks is not None else 'never'}" for s in res.sensitivity)
            )
    if res.note:
        print(f"  note: {res.note}")
    if v is not None and v.verified_on is not None:
        print(f"  robust: design set of {v.design_size} plants after {v.rounds} round(s), round {v.round} returned")
        print_verified(v.verified_on)
    for c in dict.fromkeys(x for x in (res.certificate, res.bound_certificate) if x is not None):
        print(f"  certificate for ks = {c.ks}: {'checked' if c.checked else 'NOT checked'} ({c.kind}); {c.covers}")
    print(
        "  probes: " + ", ".join(f"{p.ks}:{p.verdict}" for p in res.probes) + f"; {1e3 * res.timings['total_s']:.1f} ms"
    )


def _cmd_robustness(args: argparse.Namespace) -> int:
    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    say(f"robustness table on {pb.name}: each objective and band margin, then the loop-gain changes")
    rows = robustness_table(
        pb.system,
        band=pb.band,
        r_max=args.r_max,
        horizon=args.horizon,
        objectives=args.objectives,
        band_margins=args.band_margins,
        gain_changes=args.sensitivity,
        time_limit=args.time_limit,
        max_window=args.max_window,
    )
    if args.json:
        print_json("robustness", {"problem": pb.name, "r_max": args.r_max, "rows": [r.to_dict() for r in rows]})
        return EXIT_OK
    gains = [c for c, _ in rows[0].nearby] if rows else []
    bound = f"|r| <= {args.r_max:g}" if args.r_max is not None else "no bound on |r|"
    print(f"{pb.name}: k_s of each min-ks answer on loops with the gain changed by ({bound})")
    print(f"{'objective':<13}{'margin':>7}{'ks':>5}{'peak|r|':>9}" + "".join(f"{c:>+9.2%}" for c in gains) + "   worst")
    for r in rows:
        cells = "".join(f"{'never' if k is None else k:>9}" for _, k in r.nearby)
        peak = "-" if r.peak_r is None else f"{r.peak_r:.3g}"
        ks = "-" if r.ks is None else str(r.ks)
        worst = "never" if r.worst is None else str(r.worst)
        print(f"{r.objective:<13}{r.band_margin:>7.2f}{ks:>5}{peak:>9}{cells}   {worst}")
    return EXIT_OK


def _cmd_tradeoff(args: argparse.Namespace) -> int:
    check_file_target(args.plot, "--plot")
    pb = load_problem(args.problem, normalize_dc=False if args.raw else None)
    tr = settle_tradeoff(pb.system, band=pb.band, horizon=args.horizon, ks_max=args.ks_max)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        axes = tr.plot()
        axes[0].figure.tight_layout()
        axes[0].figure.savefig(args.plot, dpi=110)
        plt.close(axes[0].figure)
        print(f"optseek: wrote {args.plot}", file=sys.stderr)
    if args.json:
        print_json("tradeoff", tr.to_dict())
        return 0
    print(f"{pb.name}: frontier from ks = {tr.min_ks} (horizon M = {tr.horizon})")
    print(f"{'ks':>4}{'ts [ms]':>9}{'min peak|r|':>13}{'min ||r-r_ss||':>16}")
    for k, p, e in zip(tr.ks, tr.peak_frontier, tr.energy_frontier, strict=True):
        print(f"{k:>4}{1e3 * k * pb.dt:>9.3f}{p:>13.4g}{e:>16.4g}")
    print("methods:")
    for pt in tr.points:
        print(f"  {pt.label:<34} ks={pt.ks:<4} peak|r|={pt.peak_r:<10.4g} ||r-r_ss||={pt.energy:.4g}")
    for s in tr.skipped:
        print(f"  skipped {s}")
    beyond = tr.beyond()
    print("no method lies beyond the frontier" if not beyond else f"BEYOND THE FRONTIER: {[p.label for p in beyond]}")
    if beyond:
        print(
            f"optseek: warning: {len(beyond)} method(s) beat the frontier, which covers inputs of M = {tr.horizon} "
            "free samples held at r_ss afterwards; a method whose input is longer can lie beyond it (try a longer "
            "--horizon); at a long horizon it is a bug to report",
            file=sys.stderr,
        )
    return 0 if not beyond else 1
