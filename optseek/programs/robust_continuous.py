"""One input for a population's members, its settle time proved for every instant: :func:`robust_between`.

The cutting planes of :func:`~optseek.programs.robust.robust_settle_time`, with both sets in
continuous time.  The **design set** is the nominal loop and a few members, each with its own
continuous plant (:attr:`Member.sampled <optseek.population.Member>`); the program over it is
:func:`~optseek.programs.min_settle_time` with ``plants`` and ``intersample`` (rows at the samples and
between them on every loop, the input proved on each).  The **verification set** is the members
checked: the input is proved on each by :func:`~optseek.intersample.settle_between`, and the worst are
added to the design set until the worst verified settle time equals the program's.

What each number is about:

* ``lower_bound`` is certified on the design set's rows at the samples and at instants between them,
  necessary conditions of settling every design loop for every instant: no input of the class settles
  all of them sooner, hence none settles any set that contains them sooner;
* ``worst_ks`` is proved on each point of the verification set, for every instant: the members checked
  and, when asked (``vertices``, ``grid``), the uncertainty set's vertices and a space-filling grid of it
  (:meth:`~optseek.population.Population.vertices`, :meth:`~optseek.population.Population.grid`, each
  point with its own continuous plant).  A statement about those points, not about every drive the set
  could hold: the adversarial search between them of the robust program at the samples
  (:func:`~optseek.programs.robust.robust_settle_time`) is not here.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..adversarial import search_worst
from ..errors import InputError
from ..intersample import DEFAULT_POINTS
from ..inverses.base import sequence_input
from ..members_between import between_on_members, design_inputs, median_ks_of, violation_between, worst_ks_of
from ..population import Population
from ..results import Result
from ..sampled import as_sampled
from ..settle import Band
from ..trajectories import Trajectory
from .between import check_points
from .result import SettleBound
from .settle_time import min_settle_time

__all__ = ["ADD_PER_ROUND", "MAX_ROUNDS", "RobustBetween", "robust_between"]

#: Cutting-plane rounds before the loop reports what it has.
MAX_ROUNDS = 8
#: Worst verified members added to the design set per round.
ADD_PER_ROUND = 3


@dataclass(frozen=True, eq=False)
class RobustBetween(Result):
    """The input designed for every instant over a design set of members, verified on more.

    Attributes
    ----------
    bound : SettleBound
        The last round's program over the design set (``instants == "continuous"``).
    design : tuple of int or str
        The points in the design set (the nominal loop comes on top): member indices, and labels such as
        ``"vertex 3"`` or ``"grid 7"`` for the uncertainty set's points.
    verified : tuple of int or str
        The points the input was proved on (the same keys).
    ks_members, ks_samples_members : tuple of int or None
        Per verified point, for every instant and at the samples (``None``: not settled, or unstable).
    rounds : int
    agree : bool
        The worst verified settle time equals the program's (the cutting planes converged).
    band : Band
    points : int
    timings : dict
    search : bool
        Whether each round searched the set between the verified points (``"search k"`` the points found).
    set_points : dict
        Each labelled point's parameters (vertices, grid and searched points): ``pop.member_at(problem,
        set_points[label])`` rebuilds it.
    round : int
        The round whose input is returned: the last when the cutting planes agree, else the best verified
        round (the least worst settle time), checked again on every point verified up to the last round
        (``bound``, ``design``, ``ks_members`` are that round's input's).
    """

    bound: SettleBound
    design: tuple[int | str, ...]
    verified: tuple[int | str, ...]
    ks_members: tuple[int | None, ...]
    ks_samples_members: tuple[int | None, ...]
    rounds: int
    agree: bool
    band: Band
    points: int
    timings: dict[str, float] = field(default_factory=dict)
    search: bool = False
    set_points: dict[str, dict[str, float]] = field(default_factory=dict)
    round: int = 0
    _exclude: ClassVar[frozenset[str]] = frozenset({"bound", "band"})

    @property
    def ks(self) -> int | None:
        """The program's settle time over the design set, for every instant."""
        return self.bound.ks

    @property
    def lower_bound(self) -> int | None:
        """Certified on the design set's rows (samples and instants): no input settles it sooner."""
        return self.bound.lower_bound

    @property
    def worst_ks(self) -> int | None:
        """The worst over the verified members, for every instant (``None``: one never settles)."""
        return worst_ks_of(self.ks_members)

    @property
    def worst_ks_samples(self) -> int | None:
        """The worst over the verified members at the samples."""
        return worst_ks_of(self.ks_samples_members)

    @property
    def median_ks(self) -> float | None:
        """The median over the verified members, for every instant."""
        return median_ks_of(self.ks_members)

    @property
    def claim(self) -> str:
        """What the numbers state: the band, the instants and the sets."""
        w = "never" if self.worst_ks is None else str(self.worst_ks)
        members = sum(isinstance(k, int) for k in self.verified)
        kinds = [f"{members} members"] + [
            f"{n} {name} of the uncertainty set"
            for kind, name in (("vertex", "vertices"), ("grid", "grid points"), ("search", "searched points"))
            if (n := sum(isinstance(k, str) and k.startswith(kind) for k in self.verified))
        ]
        if members == len(self.verified) and not self.search:
            what = "a sample of the population, not a bound over it"
        elif self.search:
            what = "points of the population and its set and a search between them, not a bound over the set"
        else:
            what = "points of the population and its set, not a bound over the set (no search between them)"
        return (
            f"one input, k_s {self.ks} for every instant on the design set (the nominal loop and {len(self.design)} "
            f"points), no input sooner there (lower bound {self.lower_bound}, {self.bound.status}); proved on each of "
            f"the {' and '.join(kinds)} verified: worst {w} for every instant, {self.worst_ks_samples} at the "
            f"samples, in the band {self.band.describe()}; {what}"
        )  # fmt: skip

    def _derived(self) -> dict[str, Any]:
        return {
            "ks": self.ks,
            "lower_bound": self.lower_bound,
            "status": self.bound.status,
            "worst_ks": self.worst_ks,
            "median_ks": self.median_ks,
            "worst_ks_samples": self.worst_ks_samples,
            "claim": self.claim,
            "r": self.bound.r,
            "r_ss": self.bound.r_ss,
        }


def robust_between(
    nominal: Any,
    population: Population,
    *,
    r_max: float,
    horizon: int = 100,
    band: Band | float | None = None,
    points: int = DEFAULT_POINTS,
    verify: Sequence[int] | None = None,
    start: Sequence[int] = (),
    add_per_round: int = ADD_PER_ROUND,
    max_rounds: int = MAX_ROUNDS,
    vertices: bool = False,
    grid: int = 0,
    search: bool = False,
    **program: Any,
) -> RobustBetween:
    """One input for the members of ``population``, designed and proved for every instant.

    Parameters
    ----------
    nominal : Problem
        The nominal problem with its continuous plant (``ieej_hdd``).
    population : Population
        A population whose members carry their continuous plants (the HDD populations).
    r_max : float
        Bound on ``|r|``.
    horizon : int
        ``M``: the input is free for ``M`` samples, then held at ``r_ss``.
    band : Band or float, optional
        The band (default the problem's).
    points : int
        Grid points per period of every proof.
    verify : sequence of int, optional
        The members the input is proved on each round (default all).
    start : sequence of int
        Members in the design set from the first round (default none: the nominal loop alone).
    add_per_round : int
        Worst verified members added per round.
    max_rounds : int
        Rounds before the loop returns what it has (``agree`` False).
    vertices : bool
        Also prove the input on the uncertainty set's vertices (``"vertex k"``), candidates for the design
        set like the members.
    grid : int
        Also prove it on a space-filling grid of the set with this many points inside the box
        (``"grid k"``; the vertices come with any grid, as in the robust program at the samples).
    search : bool
        Each round, also search the set between the verified points for one the input settles later
        (:func:`optseek.adversarial.search_worst` on the violation for every instant,
        :func:`optseek.members_between.violation_between`); the worst found (``"search k"``) join the
        verification set, and so may join the design set.
    **program
        Further keywords of :func:`~optseek.programs.min_settle_time` (``time_limit``, ``solver``, ...).

    Returns
    -------
    RobustBetween

    Raises
    ------
    InputError
        When the nominal problem or a member carries no continuous plant, or for bad counts.

    Examples
    --------
    >>> import optseek
    >>> from optseek.population_kinds import load_population
    >>> from optseek.programs.robust_continuous import robust_between
    >>> pb = optseek.load_problem("ieej_hdd")
    >>> pop = load_population("problems/populations/hdd-resonance-1000.toml")
    >>> res = robust_between(pb, pop, r_max=3, verify=range(6))
    >>> res.worst_ks <= res.ks + 2
    True
    """
    t0 = time.perf_counter()
    if as_sampled(nominal) is None:
        raise InputError("robust_between needs the nominal problem's continuous plant (e.g. load_problem('ieej_hdd'))")
    pts = check_points(points)
    for name, v in (("add_per_round", add_per_round), ("max_rounds", max_rounds)):
        if not isinstance(v, int) or isinstance(v, bool) or v < 1:
            raise InputError(f"{name} must be an integer >= 1, got {v!r}")
    if not isinstance(vertices, bool):
        raise InputError(f"vertices must be True or False, got {vertices!r}")
    if not isinstance(grid, int) or isinstance(grid, bool) or grid < 0:
        raise InputError(f"grid must be an integer >= 0 (points inside the uncertainty set), got {grid!r}")
    chosen = list(range(population.count)) if verify is None else [int(i) for i in verify]
    members: dict[int | str, Any] = {i: population.member(nominal, i) for i in {*chosen, *(int(j) for j in start)}}
    members |= _set_points(nominal, population, vertices, grid)
    idx: list[int | str] = [*chosen, *(k for k in members if isinstance(k, str))]
    for i, m in members.items():
        if m.sampled is None and m.loop is not None:
            raise InputError(
                f"{'member ' if isinstance(i, int) else ''}{i} carries no continuous plant: use an HDD population "
                "(kind 'resonance' or 'spread') of a problem with one"
            )
    bd = Band.coerce(nominal.band if band is None else band)
    step = Trajectory(np.array([0.0, bd.target]))
    design: list[int | str] = [int(j) for j in start]
    rounds = 0
    tried: list[tuple[int, int, SettleBound, Any, tuple[int | str, ...]]] = []  # worst, round, program, inputs, set
    while True:
        rounds += 1
        res = min_settle_time(
            nominal, plants=[members[j] for j in design], r_max=r_max, horizon=horizon, band=bd, intersample=pts,
            sensitivity_gains=None, **program,
        )  # fmt: skip
        if res.r is None or res.ks is None:
            return RobustBetween(
                res, tuple(design), (), (), (), rounds, False, bd, pts, _t(t0), search, _params(members), rounds
            )
        held = sequence_input(nominal.system, res.r, r_final=res.r_ss, name="robust_between")
        inputs = design_inputs(held, [step])
        ks, ks_s = between_on_members([members[i] for i in idx], inputs, [bd], pts)
        if search:
            found = _searched(nominal, population, [members[i] for i in idx], ks, inputs, bd, pts, res.ks)
            found = found[:add_per_round]
            more, more_s = between_on_members(found, inputs, [bd], pts)
            searched = sum(isinstance(k, str) and k.startswith("search") for k in members)
            for n, m in enumerate(found, start=searched):
                members[f"search {n}"] = m
                idx.append(f"search {n}")
            ks, ks_s = [*ks, *more], [*ks_s, *more_s]
        worst = worst_ks_of(tuple(ks))
        agree = worst is not None and worst <= res.ks
        never = 10**9  # a member that never settles is the worst
        score = [never if k is None else k for k in ks]
        order = sorted(range(len(idx)), key=lambda a: -score[a])  # worst first
        new = [idx[a] for a in order if idx[a] not in design and score[a] > res.ks][:add_per_round]
        tried.append((max(score), rounds, res, inputs, tuple(design)))
        if agree or not new or rounds >= max_rounds:
            out_res, out_design, ks, ks_s, best = res, tuple(design), list(ks), list(ks_s), rounds
            if not agree:  # the best verified round's input, checked again on every point verified since
                cand = min(tried, key=lambda t: (t[0], -t[1]))
                if cand[1] != rounds:
                    cks, cks_s = between_on_members([members[i] for i in idx], cand[3], [bd], pts)
                    if max(never if k is None else k for k in cks) < max(score):
                        out_res, out_design, ks, ks_s, best = cand[2], cand[4], cks, cks_s, cand[1]
            return RobustBetween(
                out_res,
                out_design,
                tuple(idx),
                tuple(ks),
                tuple(ks_s),
                rounds,
                agree,
                bd,
                pts,
                _t(t0),
                search,
                _params(members),
                best,
            )
        design.extend(new)


def _searched(
    nominal: Any,
    population: Population,
    points: list[Any],
    ks: Sequence[int | None],
    inputs: Sequence[Any],
    band: Band,
    pts: int,
    target: int,
) -> list[Any]:
    """Points of the set the search finds the input settles later than ``target`` for every instant, worst first."""

    def score(m: Any, K: int) -> tuple[int, float]:
        return violation_between(m, inputs, [band], pts, K)

    sampled = [(m, -1 if k is None else k) for m, k in zip(points, ks, strict=True)]
    found = [e for e in search_worst(population, nominal, sampled, score) if e.ks < 0 or e.ks > target]
    found.sort(key=lambda e: (e.ks >= 0, -e.ks, -e.violation))  # never first, then the latest, then the farthest out
    return [e.member for e in found]


def _params(members: dict[int | str, Any]) -> dict[str, dict[str, float]]:
    return {k: {n: float(v) for n, v in m.params.items()} for k, m in members.items() if isinstance(k, str)}


def _set_points(nominal: Any, population: Population, vertices: bool, grid: int) -> dict[int | str, Any]:
    """The uncertainty set's vertices and grid points as members (each with its plant), keyed by label."""
    out: dict[int | str, Any] = {}
    if vertices or grid:
        out |= {f"vertex {k}": m for k, m in enumerate(population.vertices(nominal))}
    if grid:
        inside = population.grid(nominal, grid)[len(out) :]  # the grid repeats the vertices first
        out |= {f"grid {k}": m for k, m in enumerate(inside)}
    return out


def _t(t0: float) -> dict[str, float]:
    return {"total_s": time.perf_counter() - t0}
