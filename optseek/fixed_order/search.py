"""Settle-time searches over ``k_target`` and the cutting-plane loop that verifies every design on the population.

Both searches return the design that settles the *design set* soonest; the
cutting-plane loop (:func:`cutting_planes`) re-simulates it on the whole
verification set with the core metric (:func:`optseek.batch.evaluate`), adds
the worst verified members to the design set and repeats until the two agree.

* LP (fixed denominator): feasibility is monotone in ``k_target``, so the
  smallest feasible target is found by doubling and bisection; the largest
  infeasible one carries a checked certificate when HiGHS' answer allows one.
* NLP (free poles): from a starting design that meets ``k_start``, the target is
  lowered one sample at a time, each solve warm-started from the last, until
  IPOPT no longer meets the band on the design set or the verifier disagrees.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..batch import evaluate
from ..programs.robust import fresh_points
from ..programs.spec import plant_key
from ..systems import System
from .design_set import DesignSet
from .lp import LPAnswer, fixed_denominator
from .nlp import CompiledNLP, NLPAnswer
from .result import filter_inverse
from .shape import FilterShape

__all__ = [
    "Candidate",
    "Check",
    "cutting_planes",
    "lp_search",
    "member_check",
    "nlp_search",
    "probe_summary",
    "settle_times",
]

#: The NLP search raises an unmet starting target by at most this many samples.
NLP_UP_STEPS = 6
#: ``k_s`` of a member that never settles, for taking maxima.
NEVER = np.iinfo(np.int64).max


@dataclass(frozen=True, eq=False)
class Candidate:
    """A filter that met ``k_target`` on a design set, with the solver run that produced it.

    Attributes
    ----------
    num, den : ndarray
        The filter.
    k_target : int
        The target met on the design set.
    status, iterations, time_s
        The solver's run.
    certified_lower : int or None
        A certified lower bound on the design set's target (LP).
    answers : tuple
        The probes that led to it.
    """

    num: np.ndarray
    den: np.ndarray
    k_target: int
    status: str
    iterations: int
    time_s: float
    certified_lower: int | None = None  # LP: a certificate excludes every target below this
    answers: tuple[LPAnswer, ...] = field(default=(), repr=False)  # LP: every probe of the search


def settle_times(plants: Sequence[System], num: np.ndarray, den: np.ndarray, ds: DesignSet, kp: int) -> np.ndarray:
    """Each plant's worst ``k_s`` of ``r = num/den y_d`` over the design ``d`` values (``-1``: none).

    Parameters
    ----------
    plants : sequence of System
        The closed loops.
    num, den : ndarray
        The filter.
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    kp : int
        Preactuation.

    Returns
    -------
    ndarray of int
    """
    inv = filter_inverse(ds.plants[0], num, den, kp=kp, options={})
    ks = evaluate(list(plants), [inv], list(ds.trajectories), band=ds.band).ks[:, 0, :]
    return np.where(np.any(ks < 0, axis=1), -1, np.max(ks, axis=1))


def worst(ks: np.ndarray) -> int:
    """The largest ``k_s`` (:data:`NEVER` when a member never settles)."""
    return int(np.max(np.where(ks < 0, NEVER, ks))) if ks.size else 0


def lp_search(
    ds: DesignSet,
    den: np.ndarray,
    kp: int,
    *,
    r_max: float | None,
    k_min: int,
    k_target: int | None = None,
    answers: list[LPAnswer] | None = None,
) -> Candidate | None:
    """The smallest target the fixed-denominator LP meets on ``ds`` (or the given ``k_target``), verified there.

    ``answers``, when given, receives every probe (a failed search's report says what they were).

    Parameters
    ----------
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    den : ndarray
        The fixed denominator.
    kp : int
        Preactuation.
    r_max : float or None
        Bound on ``|r|``.
    k_min : int
        The smallest target worth probing.
    k_target : int, optional
        Probe only this target.
    answers : list, optional
        Filled with the probes (for the report of a failed search).

    Returns
    -------
    Candidate or None
    """
    answers = [] if answers is None else answers
    answers.clear()

    def probe(k: int) -> LPAnswer:
        a = fixed_denominator(ds, den, k, r_max=r_max)
        answers.append(a)
        return a

    def ok(a: LPAnswer) -> bool:
        return a.num is not None and worst(settle_times(ds.plants, a.num, den, ds, kp)) <= a.k_target

    if k_target is not None:
        best = probe(k_target)
        return _lp_candidate(best, den, answers) if ok(best) else None
    limit = ds.horizon - ds.k0 - 1
    lo, hi = k_min - 1, max(k_min, 1)
    found: LPAnswer | None = None
    while hi <= limit:  # doubling: the first target met
        a = probe(hi)
        if ok(a):
            found = a
            break
        lo, hi = hi, 2 * hi
    if found is None:
        return None
    while hi - lo > 1:  # bisection between the last target missed and the first met
        mid = (lo + hi) // 2
        a = probe(mid)
        if ok(a):
            found, hi = a, mid
        else:
            lo = mid
    return _lp_candidate(found, den, answers)


def probe_summary(answers: Sequence[LPAnswer]) -> str:
    """What the LP probes of a failed search were: how many targets were infeasible (certified), failed, or met
    the LP but not the verifier.

    Parameters
    ----------
    answers : sequence of LPAnswer
        The probes.

    Returns
    -------
    str
    """
    if not answers:
        return "no LP was solved"
    infeasible = [a for a in answers if a.status == "infeasible"]
    failed = [a for a in answers if a.status.startswith("failed")]
    met = [a for a in answers if a.status == "feasible"]
    n = len(answers)
    parts = [f"{n} target{'s' if n != 1 else ''} probed up to k = {max(a.k_target for a in answers)}"]
    if infeasible:
        cert = sum(a.certified for a in infeasible)
        parts.append(f"{len(infeasible)} infeasible ({cert} with a checked certificate)")
    if failed:
        parts.append(f"{len(failed)} failed (last: {failed[-1].status})")
    if met:
        parts.append(f"{len(met)} met by the LP but not by the verifier")
    return ", ".join(parts)


def _lp_candidate(a: LPAnswer, den: np.ndarray, answers: list[LPAnswer]) -> Candidate:
    assert a.num is not None
    below = [b.k_target for b in answers if b.status == "infeasible" and b.certified and b.k_target < a.k_target]
    return Candidate(
        num=a.num,
        den=den,
        k_target=a.k_target,
        status="optimal" if below and max(below) == a.k_target - 1 else "feasible",
        iterations=sum(b.iterations for b in answers),
        time_s=sum(b.time_s for b in answers),
        certified_lower=max(below) + 1 if below else None,
        answers=tuple(answers),
    )


def nlp_search(
    ds: DesignSet,
    shape: FilterShape,
    start: tuple[np.ndarray, np.ndarray],
    k_start: int,
    *,
    k_min: int,
    r_max: float | None,
    fixed_target: bool = False,
    **nlp_options: object,
) -> tuple[Candidate | None, list[NLPAnswer]]:
    """The smallest target IPOPT meets on ``ds`` with the verifier's agreement, searched from ``k_start``.

    Upwards (at most :data:`NLP_UP_STEPS` samples) until a target is met, then downwards while
    targets are met; every solve starts from the last design met.

    Parameters
    ----------
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    shape : FilterShape
        The filter's order, ``kp`` and pole radius.
    start : tuple of ndarray
        The starting ``(theta, b)``.
    k_start : int
        The first target.
    k_min : int
        The smallest target worth trying.
    r_max : float or None
        Bound on ``|r|``.
    fixed_target : bool
        Try ``k_start`` only.
    **nlp_options
        :class:`~optseek.fixed_order.nlp.CompiledNLP`'s keywords.

    Returns
    -------
    tuple
        ``(candidate or None, the NLP answers)``.
    """
    answers: list[NLPAnswer] = []
    best: Candidate | None = None
    theta, b = start
    program = CompiledNLP(ds, shape, r_max=r_max, **nlp_options)  # type: ignore[arg-type]

    def met(k: int) -> bool:
        nonlocal best, theta, b
        a = program.solve(k, (theta, b))
        answers.append(a)
        if not a.meets:
            return False
        shape.check_poles(a.den)
        if worst(settle_times(ds.plants, a.num, a.den, ds, shape.kp)) > k:
            return False
        spent = (sum(x.iterations for x in answers), sum(x.time_s for x in answers))
        best = Candidate(a.num, a.den, k, a.status, *spent)
        theta, b = a.theta, a.num
        return True

    k = max(k_start, k_min)
    limit = k if fixed_target else min(k + NLP_UP_STEPS, ds.horizon - ds.k0 - 1)
    while k <= limit and not met(k):
        k += 1
    if best is None or fixed_target:
        return best, answers
    k -= 1
    while k >= k_min and met(k):
        k -= 1
    return best, answers


#: A verifier: a candidate -> (its verified worst k_s, each member's k_s, the points checked, worst first).
Check = Callable[[Candidate], tuple[int, np.ndarray, list[System]]]


def member_check(verify: Sequence[System], ds: DesignSet, kp: int) -> Check:
    """The verifier over a list of closed loops: every one re-simulated with the core metric.

    Parameters
    ----------
    verify : sequence of System
        The members.
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    kp : int
        Preactuation.

    Returns
    -------
    Check
    """

    def check(cand: Candidate) -> tuple[int, np.ndarray, list[System]]:
        ks = settle_times(verify, cand.num, cand.den, ds, kp)
        order = np.argsort(-np.where(ks < 0, NEVER, ks), kind="stable")
        return worst(ks), ks, [verify[int(i)] for i in order]

    return check


def cutting_planes(
    ds: DesignSet,
    check: Check,
    search: Callable[[DesignSet], Candidate | None],
    *,
    max_rounds: int,
    add_per_round: int,
) -> tuple[Candidate | None, np.ndarray, DesignSet, int]:
    """Search, verify with ``check``, add the worst points to the design set; the best verified design.

    Returns ``(candidate, each member's k_s, final design set, rounds)``; the candidate is the one
    with the smallest verified worst case over the rounds.

    Parameters
    ----------
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    check : Check
        The verifier over the verification set.
    search : callable
        ``search(ds) -> Candidate | None`` on a design set.
    max_rounds, add_per_round : int
        The loop's limits.

    Returns
    -------
    tuple
        ``(candidate, ks on the verification set, final design set, rounds)``.
    """
    seen = {plant_key(p) for p in ds.plants}
    best: tuple[int, Candidate, np.ndarray, DesignSet] | None = None
    rounds = 0
    ks = np.zeros(0, dtype=int)
    for rounds in range(1, max_rounds + 1):  # noqa: B007 (rounds is reported)
        cand = search(ds)
        if cand is None:
            break
        w, ks, worst_first = check(cand)
        if best is None or w < best[0]:
            best = (w, cand, ks, ds)
        if w <= cand.k_target:
            break
        new = fresh_points(worst_first, seen, add_per_round, key=plant_key)
        if not new:
            break
        ds = ds.with_plants(ds.plants + tuple(new))
    if best is None:
        return None, np.full(ks.size, -1), ds, rounds
    return best[1], best[2], best[3], rounds
