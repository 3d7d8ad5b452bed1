"""Robust settle programs that hold where they are used: a design set, a verification set, cutting planes.

A robust program settles every plant it is given, and says nothing about the
plants between them.  :func:`robust_settle_time` separates the two sets: it
solves on a small **design set**, re-simulates the input on every member of a
denser **verification set** (one batch evaluation), and adds the worst
verified members to the design set until the worst verified ``k_s`` equals
the program's (a cutting-plane loop).  The program's certificate is a lower
bound for the design set, hence for any set containing it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..batch import evaluate
from ..checks import is_int
from ..errors import ProgramError
from ..inverses.base import sequence_input
from ..results import Result
from ..settle import Band
from ..systems import System, as_system
from ..trajectories import Trajectory
from .result import SettleBound

__all__ = ["ADD_PER_ROUND", "MAX_ROUNDS", "Verification", "robust_settle_time"]

#: Cutting-plane rounds before the loop reports what it has.
MAX_ROUNDS = 8
#: Worst verified members added to the design set per round.
ADD_PER_ROUND = 3


@dataclass(frozen=True)
class Verification(Result):
    """The input of a robust program re-simulated on a verification set.

    Attributes
    ----------
    members : int
        Size of the verification set.
    ks : tuple of int or None
        ``k_s`` per member (``None``: never settles).
    worst_ks : int or None
        The largest (``None`` when a member never settles).
    design_size : int
        Plants in the final design set (the nominal one included).
    rounds : int
        Cutting-plane rounds solved.
    added : tuple of int
        Verification members added to the design set, in order.
    agree : bool
        True when the worst verified ``k_s`` equals the program's ``k_s``.
    """

    members: int
    ks: tuple[int | None, ...]
    worst_ks: int | None
    design_size: int
    rounds: int
    added: tuple[int, ...]
    agree: bool


def robust_settle_time(
    system: Any,
    verify_plants: Sequence[Any],
    *,
    plants: Sequence[Any] | None = None,
    max_rounds: int = MAX_ROUNDS,
    add_per_round: int = ADD_PER_ROUND,
    **kwargs: Any,
) -> SettleBound:
    """The minimum settle time of one input for the nominal loop and a design set, verified on ``verify_plants``.

    Parameters
    ----------
    system : System
        The nominal closed loop (always in the design set).
    verify_plants : sequence of System
        The verification set (e.g. every member of a population).
    plants : sequence of System, optional
        The first design set besides ``system`` (default: none).
    max_rounds, add_per_round : int
        Cutting-plane limits.
    **kwargs
        Passed to :func:`~optseek.programs.min_settle_time` (``r_max``, ``horizon``, ``band`` ...).

    Returns
    -------
    SettleBound
        The last round's answer with its :class:`Verification` (``verification``).
    """
    from .settle_time import min_settle_time

    for name, v in (("max_rounds", max_rounds), ("add_per_round", add_per_round)):
        if not is_int(v) or v < 1:
            raise ProgramError(f"{name} must be a positive integer, got {v!r}")
    H = as_system(system)
    if not isinstance(verify_plants, (list, tuple)) or not verify_plants:
        raise ProgramError("verify_plants must be a non-empty list of closed loops")
    verify = [as_system(p) for p in verify_plants]
    design: list[System] = [as_system(p) for p in plants or ()]
    band = Band.coerce(kwargs.get("band"))
    step = Trajectory(np.array([0.0, band.target]))
    added: list[int] = []
    res: SettleBound | None = None
    ks = np.full(len(verify), -1)
    rounds = 0
    for rounds in range(1, max_rounds + 1):  # noqa: B007 (rounds is reported)
        res = min_settle_time(H, plants=list(design), **kwargs)
        if res.r is None:
            break
        ev = evaluate(verify, [sequence_input(H, res.r, r_final=res.r_ss)], [step], band=band)
        ks = ev.ks[:, 0, 0]
        worst = np.where(ks < 0, np.iinfo(np.int64).max, ks)
        if res.ks is not None and worst.max() <= res.ks:
            break
        new = [int(i) for i in np.argsort(-worst, kind="stable") if int(i) not in added][:add_per_round]
        if not new:
            break
        added += new
        design += [verify[i] for i in new]
    assert res is not None
    ok = res.r is not None and bool(np.all(ks >= 0))
    worst_ks = int(ks.max()) if ok else None
    ver = Verification(
        members=len(verify),
        ks=tuple(int(k) if k >= 0 else None for k in ks),
        worst_ks=worst_ks,
        design_size=len(design) + 1,
        rounds=rounds,
        added=tuple(added),
        agree=bool(ok and res.ks is not None and worst_ks == res.ks),
    )
    return dataclasses.replace(res, verification=ver)
