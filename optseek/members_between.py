"""A design's settle time between samples over a population's members (:func:`verify_between`).

:func:`~optseek.verification.verify_design` measures a design at the samples over the members, the
vertices, a grid and a search.  Where each member carries its continuous plant (the HDD
populations), :func:`verify_between` proves the same design's settle time for every instant on each
member (:func:`~optseek.intersample.settle_between`, the design's own tail generator driving the
loop after its window): a statement about the members checked, not about the uncertainty set.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .adversarial import NEVER_SETTLES
from .errors import InputError, SettleNotCertifiedError
from .intersample import DEFAULT_POINTS, check_points, settle_between
from .inverses.base import Inverse
from .population import Member, NominalLike, Population
from .results import Result
from .settle import Band
from .signals import LoopInput
from .trajectories import Trajectory
from .verification import as_trajectories

__all__ = [
    "WINDOW_MARGIN",
    "BetweenOnMembers",
    "between_on_members",
    "between_points",
    "design_inputs",
    "median_ks_of",
    "verify_between",
    "violation_between",
    "worst_ks_of",
]

#: Samples past the trajectory's last change that the design's loop input is written out to before its
#: tail generator takes over (the proof extends the window itself).
WINDOW_MARGIN = 64


@dataclass(frozen=True)
class BetweenOnMembers(Result):
    """A design's settle time on each member, at the samples and for every instant.

    Attributes
    ----------
    members : tuple of int
        The members' indices.
    ks, ks_samples : tuple of int or None
        Per member, the worst over the trajectories: for every instant (proved) and at the samples
        (``None``: the member's loop is unstable, or the proof's tail was not reached within
        ``simulation.max_window``, e.g. a filter whose poles near the unit circle ring past it).
    points : int
        Grid points per period of the proofs.
    band : Band
    """

    members: tuple[int, ...]
    ks: tuple[int | None, ...]
    ks_samples: tuple[int | None, ...]
    points: int
    band: Band

    @property
    def worst_ks(self) -> int | None:
        """The largest settle time for every instant (``None`` when a member never settles)."""
        return worst_ks_of(self.ks)

    @property
    def worst_ks_samples(self) -> int | None:
        """The largest at the samples."""
        return worst_ks_of(self.ks_samples)

    @property
    def median_ks(self) -> float | None:
        """The median for every instant (``None`` when a member never settles)."""
        return median_ks_of(self.ks)

    @property
    def median_ks_samples(self) -> float | None:
        """The median at the samples."""
        return median_ks_of(self.ks_samples)

    @property
    def claim(self) -> str:
        """What the worst case states: over the members checked, for every instant."""
        # None is a member the design does not provably settle: unstable, or its tail not proved in the window.
        w = "not proved" if self.worst_ks is None else f"{self.worst_ks} samples"
        s = "not proved" if self.worst_ks_samples is None else f"{self.worst_ks_samples}"
        return (
            f"worst k_s {w} for every instant (proved on each member, {self.points} points per period and between "
            f"them) over the {len(self.members)} members checked, a sample of the set; at the samples {s}"
        )

    def _derived(self) -> dict[str, Any]:
        return {
            "worst_ks": self.worst_ks,
            "median_ks": self.median_ks,
            "worst_ks_samples": self.worst_ks_samples,
            "median_ks_samples": self.median_ks_samples,
            "claim": self.claim,
        }


def between_points(nominal: Any, population: Population | None, intersample: bool | int | None) -> int | None:
    """The grid points per period a design's claim over ``population``'s members is proved with, or ``None``.

    The rule every population path shares: ``None`` (automatic) proves for every instant when the nominal
    problem and the population's members carry their continuous plants, and claims at the samples otherwise;
    ``False`` keeps the samples; ``True`` or a count of points asks for every instant and refuses members
    without their plants.

    Parameters
    ----------
    nominal : Problem or System
        What the population perturbs.
    population : Population or None
        The members (``None``: a list of closed loops, which have no plants).
    intersample : bool, int or None
        The caller's option.

    Returns
    -------
    int or None
        The points per period (:data:`~optseek.intersample.DEFAULT_POINTS` for ``True`` and automatic), or
        ``None`` for the claim at the samples.

    Raises
    ------
    InputError
        When every instant is asked for and the nominal or the members carry no continuous plant.
    """
    if intersample is False:
        return None
    carry = (
        getattr(nominal, "sampled", None) is not None and population is not None and _members_carry(nominal, population)
    )
    if intersample is None:
        return DEFAULT_POINTS if carry else None
    points = check_points(intersample)
    if not carry:
        raise InputError(
            "intersample needs the problem's continuous plant and each member's: use a problem with one (ieej_hdd) "
            "and an HDD population (kind 'resonance' or 'spread'), or intersample=False for the claim at the samples"
        )
    return points


def _members_carry(nominal: Any, population: Population) -> bool:
    """Whether the population's members carry their continuous plants (the first stable member says)."""
    for i in range(population.count):
        m = population.member(nominal, i)
        if m.sampled is not None or m.loop is not None:  # loop None, sampled None: unstable, says nothing
            return m.sampled is not None
    return False


def worst_ks_of(ks: Sequence[int | None]) -> int | None:
    """The largest settle time of a set (``None`` when one of them never settles).

    Parameters
    ----------
    ks : sequence of int or None
        Per member.

    Returns
    -------
    int or None
    """
    return None if any(k is None for k in ks) else max(int(k) for k in ks if k is not None)


def median_ks_of(ks: Sequence[int | None]) -> float | None:
    """The median settle time of a set (``None`` when one of them never settles).

    Parameters
    ----------
    ks : sequence of int or None
        Per member.

    Returns
    -------
    float or None
    """
    return None if any(k is None for k in ks) else float(np.median([k for k in ks if k is not None]))


def verify_between(
    nominal: NominalLike,
    population: Population,
    design: Inverse,
    trajectories: Trajectory | Sequence[Trajectory],
    *,
    band: Band | float | None = None,
    points: int = DEFAULT_POINTS,
    indices: Sequence[int] | None = None,
) -> BetweenOnMembers:
    """Prove ``design``'s settle time for every instant on each member of ``population``.

    Parameters
    ----------
    nominal : Problem
        What the population perturbs (a problem with a continuous plant, e.g. ``ieej_hdd``).
    population : Population
        A population whose members carry their continuous plants (the HDD populations).
    design : Inverse
        A filter or an input sequence (FFCLI).
    trajectories : Trajectory or sequence of Trajectory
        A member's settle time is its worst over them.
    band : Band or float, optional
        The band (default +/-5 % of each trajectory's step).
    points : int
        Grid points per period.
    indices : sequence of int, optional
        The members (default all).

    Returns
    -------
    BetweenOnMembers

    Raises
    ------
    InputError
        When a member carries no continuous plant (a population that perturbs a closed loop only).
    """
    trajs = as_trajectories(trajectories)
    if not isinstance(design, Inverse):
        raise InputError(f"design must be an optseek Inverse, got {type(design).__name__}")
    idx = list(range(population.count)) if indices is None else [int(i) for i in indices]
    bands = [Band.coerce(band, step=t.final) for t in trajs]
    members = (population.member(nominal, i) for i in idx)
    ks, ks_s = between_on_members(members, design_inputs(design, trajs), bands, points)
    return BetweenOnMembers(tuple(idx), tuple(ks), tuple(ks_s), int(points), bands[0])


def design_inputs(design: Inverse, trajectories: Sequence[Trajectory]) -> list[LoopInput]:
    """``design``'s loop input on each trajectory, written out :data:`WINDOW_MARGIN` samples past its last change.

    Parameters
    ----------
    design : Inverse
        A filter or an input sequence.
    trajectories : sequence of Trajectory
        The trajectories.

    Returns
    -------
    list of LoopInput
        Each with its tail generator for what comes after the window.
    """
    return [design.apply(t, max(t.last_change, design.min_length) + WINDOW_MARGIN) for t in trajectories]


def between_on_members(
    members: Iterable[Member], inputs: Sequence[LoopInput], bands: Sequence[Band], points: int
) -> tuple[list[int | None], list[int | None]]:
    """Each member's settle time for every instant and at the samples, the worst over ``inputs``.

    Parameters
    ----------
    members : iterable of Member
        Members that carry their continuous plants (``sampled`` None: a loop the nominal compensator does
        not stabilize, which never settles).
    inputs : sequence of LoopInput
        The loop inputs (:func:`design_inputs`).
    bands : sequence of Band
        One per input.
    points : int
        Grid points per period.

    Returns
    -------
    tuple of list
        ``(ks, ks_samples)`` per member; ``None`` where it never provably settles.

    Raises
    ------
    InputError
        When a stable member carries no continuous plant.
    """
    ks: list[int | None] = []
    ks_s: list[int | None] = []
    for m in members:
        if m.sampled is None and m.loop is not None:
            raise InputError(
                "settling between samples needs each member's continuous plant, and this population's members carry "
                "none: use an HDD population (kind 'resonance' or 'spread') of a problem with a plant"
            )
        if m.sampled is None:  # a drive the nominal compensator does not stabilize: it never settles
            ks.append(None)
            ks_s.append(None)
            continue
        worst: int | None = 0
        worst_s: int | None = 0
        for inp, b in zip(inputs, bands, strict=True):
            try:
                res = settle_between(m, inp.r, inp.u_ff, band=b, points=points, tail=inp.tail)
            except SettleNotCertifiedError:
                worst = worst_s = None
                break
            worst = max(worst or 0, res.ks)
            worst_s = max(worst_s or 0, res.ks_samples)
        ks.append(worst)
        ks_s.append(worst_s)
    return ks, ks_s


def violation_between(
    member: Member, inputs: Sequence[LoopInput], bands: Sequence[Band], points: int, K: int
) -> tuple[int, float]:
    """``(k_s, v)`` for every instant: the worst proved settle time over ``inputs`` and the band-violation margin.

    The continuous-time counterpart of :func:`optseek.adversarial.violation`, for the adversarial search:
    ``v`` is the largest, over the grid instants from ``K`` samples after the first change on, of
    ``(y + gap - upper) / above`` and ``(lower - y + gap) / below``, ``gap`` the proved bound between
    grid points in that period.  ``v <= 0`` means the output is proved in the band from ``K`` on (its
    tail after the window is proved by :func:`~optseek.intersample.settle_between` itself); ``v`` is an
    upper bound on the true excursion, continuous in the member's parameters.

    Parameters
    ----------
    member : Member
        The point, with its continuous plant.
    inputs : sequence of LoopInput
        The loop inputs (:func:`design_inputs`).
    bands : sequence of Band
        One per input.
    points : int
        Grid points per period.
    K : int
        The settle target (samples from the first change).

    Returns
    -------
    tuple
        ``(k_s, v)``; ``(-1, NEVER_SETTLES)`` for a member that is unstable, carries no plant, or whose
        tail cannot be proved.
    """
    if member.sampled is None or not member.system.is_stable:
        return -1, NEVER_SETTLES
    worst, v = 0, -np.inf
    for inp, b in zip(inputs, bands, strict=True):
        try:
            res = settle_between(member, inp.r, inp.u_ff, band=b, points=points, tail=inp.tail)
        except SettleNotCertifiedError:
            return -1, NEVER_SETTLES
        worst = max(worst, res.ks)
        Y = res.y.reshape(-1, res.offsets.size)[res.first_change + K :]
        g = res.gap_by_sample[res.first_change + K : res.first_change + K + Y.shape[0], None]
        if Y.size:
            up, lo = b.target + b.above, b.target - b.below
            v = max(v, float(np.max(np.maximum((Y + g - up) / b.above, (lo - Y + g) / b.below))))
    return worst, float(v)
