"""``optseek verify``: re-verify any design (a filter or an input sequence) against a population, from anywhere.

A design file is JSON: a filter ``{"num": [...], "den": [...], "kp": K, "d": D}``
(``optseek design-inverse --json`` writes one) or an input sequence
``{"r": [...], "r_ss": X}`` (``optseek min-ks --json`` writes one).  The
design is run on the population's members, the vertices and a grid of its
uncertainty set and an adversarial search between them; a loop-gain interval
is proved (:func:`optseek.verification.verify_design`).

The verification flags (``--grid``, ``--search``, ``--vertices``) that ``min-ks``
and ``design-inverse`` share are in :mod:`.args`.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from ..designs import load_design
from ..errors import InputError
from ..members_between import between_points, verify_between
from ..plotting import outside_legend, seek_end
from ..population import LoopGainPopulation
from ..population_kinds import load_population
from ..problem import load_problem
from ..simulation import simulate
from ..trajectories import Trajectory, bang_bang
from ..verification import VerifiedOn, verify_design
from .args import Subparsers, check_d, check_file_target, verification_flags, verification_options
from .figures import write_figure
from .output import print_json
from .progress import step

__all__ = ["add_parser", "print_verified", "run"]


def add_parser(sub: Subparsers) -> None:
    """Add ``verify`` to the top-level subparsers.

    Parameters
    ----------
    sub : Subparsers
        The top-level subparsers.
    """
    q = sub.add_parser(
        "verify",
        help="re-verify a filter or an input sequence (JSON) over a population's uncertainty set",
        description="Run a design on a population's members, the vertices and a grid of its uncertainty set and an "
        "adversarial search between them; prove a loop-gain interval (FFCLI). The design file holds num/den "
        "(a filter, e.g. from design-inverse --json) or r/r_ss (an input, e.g. from min-ks --json).",
    )
    q.add_argument("--problem", required=True, metavar="NAME|PATH", help="a shipped problem name or a .toml file")
    q.add_argument("--population", required=True, metavar="FILE", help="a TOML file with a [population] table")
    q.add_argument("--design", required=True, metavar="FILE.json", help="the design: num/den (filter) or r/r_ss")
    q.add_argument("--d", type=int, metavar="D", help="bang-bang d for a filter (default: the file's d, else 1)")
    verification_flags(q)
    q.add_argument(
        "--plot", metavar="FILE", help="write the design's output on the nominal loop and its worst point (PNG)"
    )
    q.add_argument(
        "--intersample",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also prove the design's settle time for every instant on each member (about 0.1 s a member); "
        "default: on when the problem and the population's members carry continuous plants (ieej_hdd and an HDD "
        "population), off otherwise; --no-intersample keeps the claims at the samples",
    )
    q.set_defaults(handler=run)
    q.add_argument("--json", action="store_true", help="print JSON instead of text")


def print_verified(von: VerifiedOn, indent: str = "  ") -> None:
    """The text report of a :class:`~optseek.verification.VerifiedOn`.

    Parameters
    ----------
    von : VerifiedOn
        The verification record.
    indent : str
        Prefix of each line.
    """
    cells = []
    for name, s in von.checked_sets.items():
        w = "-" if s.count == 0 else ("never" if s.worst_ks is None else s.worst_ks)
        cells.append(f"{name} {s.count}: {w}")
    print(f"{indent}verified on: " + "; ".join(cells))
    where = ", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}" for k, v in von.worst_point.items())
    print(f"{indent}worst k_s {'never' if von.worst_ks is None else von.worst_ks} at {where or '-'}")
    cert = von.certificate
    extra = f" ({cert.status} over [{cert.low:g}, {cert.high:g}], {cert.intervals} intervals)" if cert else ""
    print(f"{indent}guarantee: {von.guarantee}{extra}: {von.claim}")


def run(args: argparse.Namespace) -> int:
    """``optseek verify``: exit 0 with the report, 1 when a point never settles.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status.
    """
    check_file_target(args.plot, "--plot")  # before the work, not after
    pb = load_problem(args.problem)
    f = load_design(args.design, pb, what="--design")
    if f.kind == "input" and args.d is not None:
        raise InputError("--d applies to a filter design; an input sequence (r/r_ss) runs as it is: drop --d")
    if args.d is not None:
        check_d(pb, args.d)
    pop = load_population(args.population)
    ds: list[int] = []
    if f.kind == "filter":
        d = args.d if args.d is not None else f.d
        ds = [int(v) for v in (d if isinstance(d, list) else [d]) if v is not None]
        trajs = [bang_bang(v, final=pb.band.target) for v in ds]
    else:
        trajs = [Trajectory(np.array([0.0, pb.band.target]))]
    if args.intersample and pb.sampled is None:  # before the work, not after
        raise InputError(
            f"--intersample needs a problem with a continuous plant; {pb.name} has only its closed loop at the "
            "samples (ieej_hdd has one, or a problem file with a [loop] of builder 'sampled')"
        )
    points = between_points(pb, pop, args.intersample)
    opts = verification_options(args)
    what = f"{pop.count} members, the vertices, {opts['grid']} grid points" + (", a search" if opts["search"] else "")
    proof = " and proving the loop-gain interval" if isinstance(pop, LoopGainPopulation) else ""
    with step(f"verifying the {f.kind} on {what}{proof}"):
        von = verify_design(pb, pop, f.inverse, trajs, band=pb.band, **opts)
    between = None
    if points is not None:
        with step(f"proving the {f.kind} between samples on the {pop.count} members"):
            between = verify_between(pb, pop, f.inverse, trajs, band=pb.band, points=points)
    if args.json:
        extra = {} if between is None else {"between": between.to_dict()}
        print_json("verify", von.to_dict() | {"problem": pb.name, "design": f.kind, "d": ds or None} | extra)
    else:
        run_with = f" at d = {', '.join(map(str, ds))}" if ds else ""
        print(f"{pb.name}: {f.kind} from {args.design}{run_with} over the population ({pop.uncertainty.kind})")
        print_verified(von)
        if between is not None:
            print(
                f"  between samples (members): median {between.median_ks}, worst {between.worst_ks} for every "
                f"instant; at the samples median {between.median_ks_samples}, worst {between.worst_ks_samples}"
            )
    if args.plot:
        write_figure(
            args.plot, lambda ax: _draw(ax, pb, f.inverse, trajs[0], von), title=f"{pb.name}: {f.kind} verified"
        )
    if von.worst_ks is None:
        print("optseek: error: a checked point never settles with this design", file=sys.stderr)
        return 1
    return 0


def _draw(ax: Any, pb: Any, design: Any, yd: Trajectory, von: VerifiedOn) -> None:
    """The design's output on the nominal loop and on the worst point checked (named), zoomed to the seek."""
    worst = von.points[0][0] if von.points else None
    where = ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in von.worst_point.items())
    seeks: list[Any] = []
    for system, label in ((pb.system, "nominal"), (None if worst is None else worst.system, f"worst ({where})")):
        if system is None or not system.is_stable:
            continue
        res = simulate(system, design, yd, band=pb.band, allow_mismatch=True)
        res.plot(ax=ax, label=f"{label}: k_s = {'never' if res.ks is None else res.ks}", band=not seeks)
        seeks.append(res)
    if seeks:
        last = max((s.ks or 0) for s in seeks)
        end = seek_end(seeks[0].r, pb.band, last, len(seeks[0].k))
        ax.set_xlim(float(1e3 * seeks[0].k[0] * pb.dt), float(1e3 * seeks[0].k[min(end, len(seeks[0].k) - 1)] * pb.dt))
    ax.set_title(f"{von.claim}", fontsize=8)
    outside_legend(ax)
