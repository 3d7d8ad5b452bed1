"""Why a robust program's cutting planes stop without agreement, and how far its points leave the band.

:func:`diagnose` simulates the worst points of the returned input and reports
when they leave the band, which points the rounds kept meeting, and what to
try (:class:`Stall`); :func:`violations` is the measurement it and the
automatic band margin share.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..lti import filter_tf
from ..settle import Band
from ..systems import System
from ..verification import VerifiedOn
from .result import SettleBound, Stall

__all__ = ["LATE_FACTOR", "STALL_POINTS", "Stall", "diagnose", "label", "violations"]

#: A violation this many times the target (or after the horizon) is "late": ringing, not a tight band.
LATE_FACTOR = 3
#: Points (worst first) whose violations a stall report describes.
STALL_POINTS = 5


def label(i: int, population: bool, von: VerifiedOn | None, n: int) -> str:
    """A point's name in a stall report.

    Parameters
    ----------
    i : int
        The point's index.
    population : bool
        Points are a population's.
    von : VerifiedOn or None
        The record that names them.
    n : int
        Its rank among the worst.

    Returns
    -------
    str
    """
    if not population:
        return f"plant {i}"
    if i >= 0:
        return f"member {i}"
    if von is not None and n < len(von.worst_members):
        return von.worst_members[n].origin
    return "a point between the members"


def diagnose(
    pts: list[tuple[System, int]],
    res: SettleBound,
    target: int,
    band: Band,
    offenders: list[list[str]],
    population: bool,
    von: VerifiedOn | None,
) -> Stall:
    """Simulate the worst points with the returned input; say when they leave the band and what to try.

    Parameters
    ----------
    pts : list
        The worst points and their indices.
    res : SettleBound
        The returned round's answer.
    target : int
        Its settle target.
    band : Band
        The band.
    offenders : list of list of str
        Each round's worst points.
    population : bool
        Points are a population's.
    von : VerifiedOn or None
        The verification record.

    Returns
    -------
    Stall
    """
    assert res.r is not None
    M = res.spec.horizon
    first, last, _, ks_out = violations([p for p, _ in pts], res.r, res.r_ss, target, band, M)
    names = [label(i, population, von, n) for n, (_, i) in enumerate(pts)]
    seen: dict[str, int] = {}
    for row in offenders:
        for name in set(row):
            seen[name] = seen.get(name, 0) + 1
    repeated = tuple(n for n, c in seen.items() if c >= 2 and n.startswith(("member", "plant")))
    late = last >= min(LATE_FACTOR * max(target, 1), M)
    margin = res.band_margin
    if late:
        advice = (
            f"the worst points leave the band late (up to sample {last}, target {target}): a lightly damped mode "
            "rings after the input has stopped. Bound the input's residual vibration over the uncertain modes "
            "(vibration=VibrationLimit(population.mode_ranges(problem)), or objective='vibration'), or solve on a "
            f"tightened band (band_margin, now {margin:g})"
        )
    else:
        advice = (
            f"the worst points leave the band just after the target (samples {first}..{last}): the design set's "
            f"minimum is too tight between its points. Raise band_margin (now {margin:g}, e.g. "
            f"{min(0.9, margin + 0.2):g}), add_per_round or max_rounds"
        )
    return Stall(
        points=tuple(names),
        ks=tuple(ks_out),
        repeated=repeated,
        first_violation=first if first is not None else target,
        last_violation=last,
        late=bool(late),
        advice=advice,
    )


def violations(
    plants: Sequence[System], r: np.ndarray, r_ss: float, target: int, band: Band, horizon: int
) -> tuple[int | None, int, float, list[int]]:
    """``(first, last, excess, ks)``: when the plants leave the band at or after ``target`` with input ``r``.

    ``excess`` is the largest distance outside the band, as a fraction of the half-width, between
    ``target`` and ``2 target + 1`` (the violations a tighter band can absorb; later ones ring).
    ``ks`` is each plant's settle time over the simulated window (``8 M + 1000`` samples).

    Parameters
    ----------
    plants : sequence of System
        The points.
    r : ndarray
        The input.
    r_ss : float
        Its final value.
    target : int
        The settle target.
    band : Band
        The band.
    horizon : int
        ``M``.

    Returns
    -------
    tuple
        ``(first sample out, samples out, largest excess, points out)``.
    """
    u = np.concatenate([np.asarray(r, dtype=float), np.full(8 * horizon + 1000, r_ss)])
    lo, hi = band.target - band.below, band.target + band.above
    half = min(band.below, band.above)
    first, last, excess, ks_out = None, -1, 0.0, []
    for p in plants:
        y = filter_tf(p.num, p.den, u)
        tail = y[target:]
        bad = np.nonzero((tail < lo) | (tail > hi))[0] + target
        if bad.size:
            first = int(bad[0]) if first is None else min(first, int(bad[0]))
            last = max(last, int(bad[-1]))
            near = y[target : 2 * target + 2]
            excess = max(excess, float(np.max(np.maximum(near - hi, lo - near))) / half)
        ks_out.append(int(bad[-1]) + 1 if bad.size else target)
    return first, last, max(excess, 0.0), ks_out
