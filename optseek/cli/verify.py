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
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..fixed_order.result import filter_inverse
from ..inverses.base import sequence_input
from ..jsonio import dumps
from ..population_kinds import load_population
from ..problem import load_problem
from ..systems import SystemLike, as_system
from ..trajectories import Trajectory, bang_bang
from ..verification import VerifiedOn, verify_design
from .args import Subparsers, verification_flags, verification_options

__all__ = ["add_parser", "design_from_json", "print_verified", "run"]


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
    q.set_defaults(handler=run)
    q.add_argument("--json", action="store_true", help="print JSON instead of text")


def design_from_json(path: str, system: SystemLike) -> tuple[Any, str, Any]:
    """The design in ``path`` as an optseek inverse of ``system``, its kind (``filter``/``input``) and its ``d``.

    Parameters
    ----------
    path : str
        The design file.
    system : SystemLike
        The nominal closed loop it is an inverse of.

    Returns
    -------
    tuple
        ``(inverse, "filter" or "input", d)``.

    Raises
    ------
    InputError
        For a file that cannot be read, is not JSON, or holds neither ``num``/``den`` nor ``r``/``r_ss``.
    """
    system = as_system(system)
    try:
        data = json.loads(Path(path).read_text())
    except OSError as e:
        raise InputError(f"--design: cannot read {path!r}: {e.strerror or e}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"--design: {path!r} is not JSON ({e}); give num/den or r/r_ss") from None
    if not isinstance(data, dict):
        raise InputError(f"--design: {path!r} must hold a JSON object with num/den or r/r_ss")

    def vector(key: str) -> np.ndarray:
        v = data.get(key)
        try:
            a = np.asarray(v, dtype=float).ravel()
        except (TypeError, ValueError):
            a = np.zeros(0)
        if a.size == 0 or not np.all(np.isfinite(a)) or (isinstance(v, list) and len(v) != a.size):
            raise InputError(f"--design: {key} must be a non-empty list of finite numbers in {path!r}")
        return a

    if "num" in data or "den" in data:
        num, den = vector("num"), vector("den")
        if den[0] == 0 or num.size > den.size:
            raise InputError(f"--design: the filter must be causal with den[0] != 0 (len(num) <= len(den)) in {path!r}")
        if np.max(np.abs(np.roots(den / den[0])), initial=0.0) >= 1:
            raise InputError(f"--design: the filter's poles must lie inside the unit circle in {path!r}")
        kp = data.get("kp", 0)
        if not isinstance(kp, int) or isinstance(kp, bool) or kp < 0:
            raise InputError(f"--design: kp must be a non-negative integer in {path!r}, got {kp!r}")
        d = data.get("d", 1)
        return filter_inverse(system, num, den, kp=kp, options={}), "filter", d
    if "r" in data:
        r = vector("r")
        r_ss = data.get("r_ss")
        if isinstance(r_ss, bool) or not isinstance(r_ss, (int, float)) or not np.isfinite(r_ss):
            raise InputError(f"--design: an input sequence needs r_ss, a finite number, in {path!r}")
        return sequence_input(system, r, r_final=float(r_ss)), "input", None
    raise InputError(f"--design: {path!r} holds neither num/den (a filter) nor r/r_ss (an input sequence)")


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
    print(f"{indent}guarantee: {von.guarantee}{extra}")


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
    pb = load_problem(args.problem)
    pop = load_population(args.population)
    design, kind, d_file = design_from_json(args.design, pb.system)
    if kind == "filter":
        d = args.d if args.d is not None else d_file
        ds = d if isinstance(d, list) else [d]
        if not ds or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in ds):
            raise InputError(f"d must be a positive integer (or a list of them), got {d!r}")
        trajs = [bang_bang(int(v), final=pb.band.target) for v in ds]
    else:
        trajs = [Trajectory(np.array([0.0, pb.band.target]))]
    von = verify_design(pb, pop, design, trajs, band=pb.band, **verification_options(args))
    if args.json:
        print(dumps(von.to_dict() | {"problem": pb.name, "design": kind}))
    else:
        print(f"{pb.name}: {kind} from {args.design} over the population ({pop.uncertainty.kind})")
        print_verified(von)
    if von.worst_ks is None:
        print("optseek: error: a checked point never settles with this design", file=sys.stderr)
        return 1
    return 0
