"""The adversarial search: the point of an uncertainty set where a design settles last.

Sampled points (members, vertices, a grid) miss the cliffs between them.
Starting from the worst sampled points, this search maximizes a continuous
**band-violation margin** over the box: for a reference settle time ``K``,

``v(p) = max_{t >= k_first + K} max((y_p(t) - upper) / above, (lower - y_p(t)) / below)``

over every trajectory (``v > 0``: the design settles ``p`` later than ``K``;
the output after the simulated window stays in the band by the tail
certificate, so the window's maximum is the whole future's).  ``k_s`` is
integer-valued and flat almost everywhere; ``v`` is continuous in the
parameters and points towards the edge being crossed.

* one free parameter: golden-section search on the bracket between the start's
  neighbours among the sampled points;
* several: a bounded Nelder-Mead search on the unit cube
  (:meth:`~optseek.uncertainty.UncertaintySet.from_unit`).

Every search is bounded by an evaluation budget; every point evaluated is
returned with its ``k_s``, so the caller can add the worst to a design set.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize as so

from .errors import OptseekError
from .inverses.base import Inverse
from .population import Member, Population
from .settle import Band
from .simulation import simulate
from .trajectories import Trajectory

__all__ = ["SEARCH_EVALS", "SEARCH_STARTS", "Evaluated", "search_worst", "violation", "worst_points"]

#: Worst sampled points the search starts from.
SEARCH_STARTS = 3
#: Evaluations (simulations of every trajectory) per start: golden section narrows a bracket to 1e-4 of
#: its width in 20; Nelder-Mead gets this many past its first simplex (n + 1 points).
SEARCH_EVALS = 24
#: Sampled points tied at the worst ``k_s`` that are ranked by their band margin to pick the starts.
TIE_SIMULATIONS = 512
#: ``v`` of a point whose output never settles or cannot be simulated (worse than any band excursion).
NEVER_SETTLES = 1e6
_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


@dataclass(frozen=True, eq=False)
class Evaluated:
    """A point the search simulated: the member, its worst ``k_s`` over the trajectories (``-1``: never) and ``v``.

    Attributes
    ----------
    member : Member
        The point.
    ks : int
        Its settle time (-1: never).
    violation : float
        How far it leaves the band after the target.
    """

    member: Member
    ks: int
    violation: float


def violation(
    member: Member,
    design: Inverse,
    trajectories: Sequence[Trajectory],
    bands: Sequence[Band],
    K: int,
    architecture: str = "ffcli",
) -> tuple[int, float]:
    """``(k_s, v)`` of ``design`` on ``member``: the worst settle time and the band-violation margin after ``K``.

    Parameters
    ----------
    member : Member
        The point.
    design : Inverse
        The design.
    trajectories, bands
        What it is run on.
    K : int
        The settle target.
    architecture : str
        The feedforward architecture.

    Returns
    -------
    tuple
        ``(k_s, violation)``.
    """
    target = member.system if architecture == "ffcli" else member.loop
    worst_ks, v = 0, -np.inf
    for yd, band in zip(trajectories, bands, strict=True):
        try:
            res = simulate(target, design, yd, band=band, architecture=architecture, allow_mismatch=True)
        except OptseekError:
            return -1, NEVER_SETTLES
        worst_ks = max(worst_ks, res.ks)
        start = res.k_first + K - int(res.k[0])
        y = res.y[max(start, 0) :]
        if y.size:
            lo, up = band.target - band.below, band.target + band.above
            v = max(v, float(np.max(np.maximum((y - up) / band.above, (lo - y) / band.below))))
    return worst_ks, float(v)


def worst_points(
    population: Population,
    nominal: object,
    design: Inverse,
    trajectories: Sequence[Trajectory],
    bands: Sequence[Band],
    sampled: Sequence[tuple[Member, int]],
    *,
    starts: int = SEARCH_STARTS,
    evals: int = SEARCH_EVALS,
    architecture: str = "ffcli",
) -> list[Evaluated]:
    """Search the box from the worst of ``sampled`` (``(member, k_s)``, ``-1``: never); every point evaluated.

    The reference ``K`` is the worst sampled ``k_s``: the search looks for a point that settles later.
    A finite set (a model list) has nothing between its points: no search.

    Parameters
    ----------
    population : Population
        The set searched.
    nominal : NominalLike
        What it perturbs.
    design : Inverse
        The design.
    trajectories, bands
        What it is run on.
    sampled : sequence of tuple
        The points checked so far, with their settle times (the starts).
    starts, evals : int
        Searches and evaluations per search.

    Returns
    -------
    list
        Points, worst first.
    """

    def score(m: Member, K: int) -> tuple[int, float]:
        return violation(m, design, trajectories, bands, K, architecture)

    return search_worst(population, nominal, sampled, score, starts=starts, evals=evals)


def search_worst(
    population: Population,
    nominal: object,
    sampled: Sequence[tuple[Member, int]],
    score: Callable[[Member, int], tuple[int, float]],
    *,
    starts: int = SEARCH_STARTS,
    evals: int = SEARCH_EVALS,
) -> list[Evaluated]:
    """:func:`worst_points` with the measure given: ``score(member, K)`` is ``(k_s, v)`` (``k_s = -1``: never).

    The search is the same whatever the instants: :func:`violation` at the samples,
    :func:`optseek.members_between.violation_between` for every instant.

    Parameters
    ----------
    population : Population
        The set searched.
    nominal : NominalLike
        What it perturbs.
    sampled : sequence of tuple
        The points checked so far, with their settle times (the starts).
    score : callable
        ``(member, K) -> (k_s, v)``, ``v > 0`` where the design leaves the band after ``K``.
    starts, evals : int
        Searches and evaluations per search.

    Returns
    -------
    list
        Every point evaluated (unstable ones with ``k_s = -1``).
    """
    space = population.uncertainty
    if space.kind == "finite" or not sampled or evals < 1 or starts < 1:
        return []
    free = [i for i, p in enumerate(space.parameters) if p.high > p.low]
    if not free:
        return []
    never = np.iinfo(np.int64).max
    key = [never if k < 0 else k for _, k in sampled]
    K = max(key) if max(key) < never else max([k for k in key if k < never], default=0)
    out: list[Evaluated] = []
    order = _starts(sampled, key, K, starts, score)

    def f(u: np.ndarray) -> float:
        m = population.member_at(nominal, space.from_unit(u), origin="search")
        if not m.system.is_stable:
            out.append(Evaluated(m, -1, NEVER_SETTLES))
            return NEVER_SETTLES
        ks, v = score(m, K)
        out.append(Evaluated(m, ks, v))
        return v

    units = [space.to_unit(sampled[int(i)][0].params) for i in order]
    if len(free) == 1:
        axis = free[0]
        coords = np.unique([space.to_unit(m.params)[axis] for m, _ in sampled] + [0.0, 1.0])
        for u0 in units:

            def along(x: float, u0: np.ndarray = u0) -> float:
                return f(_set(u0, axis, x))

            _golden(along, _bracket(coords, u0[axis]), evals)
    else:
        for u0 in units:
            _nelder_mead(f, u0, free, evals + len(free) + 1)
    return out


def _starts(
    sampled: Sequence[tuple[Member, int]],
    key: list[int],
    K: int,
    starts: int,
    score: Callable[[Member, int], tuple[int, float]],
) -> np.ndarray:
    """Indices of the sampled points to start from: the latest to settle, ties broken by the band margin.

    Many points often share the worst ``k_s`` (a robust input settles most of them in the same
    sample); among those, the one whose output comes closest to leaving the band after ``K`` is the
    nearest to a cliff, so the ties (at most :data:`TIE_SIMULATIONS` of them) are simulated once more
    for their :func:`violation` rather than taken in the order they were drawn.
    """
    ks = np.asarray(key, dtype=float)
    order = np.argsort(-ks, kind="stable")
    tied = order[ks[order] == ks[order[0]]][:TIE_SIMULATIONS]
    if tied.size <= starts:
        return order[:starts]
    v = [score(sampled[int(i)][0], K)[1] for i in tied]
    return tied[np.argsort(-np.asarray(v), kind="stable")[:starts]]


def _set(u: np.ndarray, axis: int, x: float) -> np.ndarray:
    v = u.copy()
    v[axis] = x
    return v


def _bracket(coords: np.ndarray, x: float) -> tuple[float, float]:
    """The interval between the sampled neighbours of ``x`` (the gap a cliff can hide in)."""
    i = int(np.searchsorted(coords, x))
    lo = coords[max(i - 1, 0)]
    hi = coords[min(i + 1, coords.size - 1)] if i < coords.size and coords[i] == x else coords[min(i, coords.size - 1)]
    return float(lo), float(hi)


def _golden(f: Callable[[float], float], bracket: tuple[float, float], evals: int) -> None:
    """Golden-section maximization of ``f`` on ``bracket`` with ``evals`` evaluations (stops early once ``f > 0``)."""
    a, b = bracket
    if b <= a:
        return
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    fc, fd = f(c), f(d)
    n = 2
    while n < evals and max(fc, fd) <= 0:
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - _GOLDEN * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + _GOLDEN * (b - a)
            fd = f(d)
        n += 1


def _nelder_mead(f: Callable[[np.ndarray], float], u0: np.ndarray, free: list[int], evals: int) -> None:
    """Bounded Nelder-Mead maximization over the free axes from ``u0`` (stops early once ``f > 0``)."""

    class _Found(Exception):
        pass

    def neg(x: np.ndarray) -> float:
        u = u0.copy()
        u[free] = np.clip(x, 0.0, 1.0)
        v = f(u)
        if v > 0:
            raise _Found
        return -v

    x0 = u0[free]
    step = 0.25
    simplex = np.vstack([x0] + [np.clip(x0 + step * np.eye(len(free))[j] * (1 if x0[j] < 0.5 else -1), 0, 1)
                                for j in range(len(free))])  # fmt: skip
    try:
        so.minimize(
            neg,
            x0,
            method="Nelder-Mead",
            bounds=[(0.0, 1.0)] * len(free),
            options={"maxfev": evals, "initial_simplex": simplex, "xatol": 1e-4, "fatol": 1e-6},
        )
    except _Found:
        pass
