"""The minimum settle time of the head in continuous time (:func:`continuous_settle_time`).

Rows at instants between the samples are necessary conditions: an input that keeps ``y(t)`` in the
band for every ``t >= k_s T`` keeps it there at any chosen instants.  So a certificate that no input
settles the samples *and* some instants by ``k_s - 1`` proves that none settles by ``k_s - 1`` in
continuous time.  The input found is then proved between every pair of instants and over the whole
future by :func:`~optseek.intersample.settle_between`, an independent route (the loop's physical
state lifted by the matrix exponential).  When the two meet, the answer is optimal in continuous
time.

Rows are added lazily, as cutting planes: the program starts at the samples, and each round adds
the offsets where the input's output leaves the band between samples at or after the target (the
grid's stretches not proved inside), as further discrete systems ``Y_s(z)`` sharing ``H_CL``'s
denominator (:meth:`~optseek.sampled.SampledLoop.instant_systems`).  A handful usually suffices; the
whole grid is the limit.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from ..errors import ProgramError
from ..intersample import check_points, settle_between
from ..sampled import SampledLoop
from ..systems import System
from .minimum import set_settle_time
from .problem import SettleProblem
from .program import MAX_BAND_MARGIN
from .result import SettleBound

__all__ = ["MAX_ROUNDS", "check_points", "continuous_settle_time"]

#: Rounds of added instants before the answer is returned as it stands (status ``"feasible"``).
MAX_ROUNDS = 8
#: Largest band margin the rows at instants are tightened by to leave room for the proved gaps between them.
MAX_MARGIN = 0.1


@lru_cache(maxsize=512)
def _instants(loop: SampledLoop, like: System, offsets: tuple[float, ...]) -> tuple[System, ...]:
    # On the program's own plant for this loop: the rows at instants read its states (formulation.owners).
    return loop.instant_systems(offsets, like=like)


def _full_input(res: SettleBound) -> np.ndarray:
    assert res.r is not None
    # r(0..M-1), then r_ss held for ever (settle_between holds the last value).
    return np.concatenate([res.r, [res.r_ss]])


def continuous_settle_time(
    problem: SettleProblem,
    loop: SampledLoop | Sequence[SampledLoop],
    points: int,
    *,
    first: SettleBound | None = None,
) -> SettleBound:
    """:func:`~optseek.programs.min_settle_time` with the claim in continuous time on ``loop`` (or several).

    Round 1 solves at the samples: its certificate for ``k_s - 1`` is already a bound in continuous time.
    Later rounds add rows at instants (and, once every offending instant has its rows, tighten them to
    leave room for the proved gaps between), asking nothing below that bound; the answer is optimal when
    the input is proved for every instant from the bound on.  Otherwise the rows' own lower bound is
    certified on the real band.

    Parameters
    ----------
    problem : SettleProblem
        The question at the samples (its ``system`` is the first loop's closed loop, its ``plants``
        begin with the further loops' closed loops, in order).
    loop : SampledLoop or sequence of SampledLoop
        The nominal loop with its continuous plant, or the design set's loops (the nominal first): the
        input must settle each for every instant, and each gets its own rows between samples.
    points : int
        Grid points per period of the proof (and the offsets rows may be added at).
    first : SettleBound, optional
        Round 1's answer at the samples when the caller has it (a compiled
        :class:`~optseek.programs.SettleProgram`'s), for ``problem`` itself.

    Returns
    -------
    SettleBound
        ``instants == "continuous"``: ``ks`` is the input's settle time proved for every instant (the worst
        over the loops), ``lower_bound`` the certified minimum over rows at the samples and the instants
        added (valid in continuous time), ``between`` the nominal loop's proof, ``status`` ``"optimal"``
        when they meet.
    """
    t0 = time.perf_counter()
    loops = (loop,) if isinstance(loop, SampledLoop) else tuple(loop)
    if not loops or len(loops) - 1 > len(problem.plants):
        raise ProgramError("continuous_settle_time needs one loop per design plant, the nominal first")
    grids = [lp.grid(points) for lp in loops]
    first = res = set_settle_time(problem) if first is None else first
    lower = first.lower_bound  # rows at the samples are a subset of the instants': a bound in continuous time
    if res.r is None or res.ks is None:
        return dataclasses.replace(
            res, instants="continuous", continuous_lower_bound=lower, note=_join(res.note, _note(points, [], 1))
        )
    # Later rounds: the horizon and bracket of round 1, nothing asked below its bound.
    # The rows at instants are re-simulated by settle_between's proof (the loop's lifting, at every grid instant and
    # between them), not one by one as transfer functions: only the design set's plants are.
    later = problem.with_(
        horizon=res.spec.horizon,
        incumbent=False,
        certify_real_band=False,
        known_lower=lower or None,
        resimulate_plants=1 + len(problem.plants),
    )
    used: list[list[float]] = [[] for _ in loops]
    margin = 0.0
    rounds = 1

    likes = (problem.system, *problem.plants[: len(loops) - 1])  # each loop's closed loop in the program

    def rows_between() -> tuple[System, ...]:
        return tuple(
            s for lp, like, u in zip(loops, likes, used, strict=True) if u for s in _instants(lp, like, tuple(u))
        )

    while True:
        assert res.r is not None
        r = _full_input(res)
        checks = [
            settle_between(lp, r, band=problem.band, points=points, max_window=problem.max_window) for lp in loops
        ]
        target = int(res.ks or 0)
        settled = max(c.first_change + c.ks for c in checks)
        if settled <= target or rounds >= MAX_ROUNDS:
            break
        fresh = False
        room = 0.0
        for chk, grid, u in zip(checks, grids, used, strict=True):
            new = set()
            for i in np.nonzero(chk.outside_by_offset + chk.first_change >= target)[0]:
                for j in (i, (i + 1) % grid.size):  # both ends of the stretch not proved inside
                    if j and float(grid[j]) not in u:
                        new.add(float(grid[j]))
            if new:
                u[:] = sorted([*u, *new])
                fresh = True
            room = max(room, float(np.max(chk.gap_by_sample[chk.first_change + target :], initial=0.0)))
        # Rows at instants sit on the band's edge, and the output between them leaves it by up to the proved gap:
        # tighten them by twice the largest gap proved from the target on (from the first rows on, which saves a
        # round), and double that while every offending instant has its rows and the output still leaves.
        need = 2 * room / min(problem.band.below, problem.band.above)
        if fresh:
            margin = margin or need
        else:
            margin = max(2 * margin, need) if margin else need
        # MAX_MARGIN bounds the tightening itself: a problem's own band margin (an adaptive redesign's 0.5 and
        # more) leaves it whole, up to the program's limit on the total.
        if margin > MAX_MARGIN or problem.band_margin + margin > MAX_BAND_MARGIN:
            break
        nxt = set_settle_time(
            later.with_(plants=(*problem.plants, *rows_between()), band_margin=problem.band_margin + margin)
        )
        rounds += 1
        if nxt.r is None:
            break  # rows tightened past feasibility: keep the last proved input
        res = nxt
    chk = checks[0]
    ks = max(c.first_change + c.ks for c in checks) - chk.first_change
    proof = first
    if lower is None or chk.first_change + ks > lower:
        # Above round 1's bound: certify the rows' own bound on the real band (no margin), which may be higher.
        proof = set_settle_time(
            later.with_(plants=(*problem.plants, *rows_between()), band_margin=problem.band_margin,
                        incumbent=chk.first_change + ks, certify_real_band=True)
        )  # fmt: skip
        rounds += 1
        if proof.lower_bound is not None:
            lower = max(lower or 0, proof.lower_bound)
    if lower is not None and chk.first_change + ks <= lower:
        status = "optimal"
    elif lower is not None:
        status = "feasible"
    else:
        status = "unverified"
    cert = first.bound_certificate if proof is first else proof.bound_certificate
    flat = sorted({x for u in used for x in u})
    return dataclasses.replace(
        res,
        ks=ks,
        status=status,
        certificate=cert,
        real_certificate=cert,
        real_lower_bound=lower,
        between=chk,
        instants="continuous",
        intersample_offsets=tuple(flat),
        continuous_lower_bound=lower,
        note=_join(first.note, _note(points, flat, rounds, margin, len(loops))),
        timings=res.timings | {"total_s": time.perf_counter() - t0, "rounds": float(rounds)},
    )


def _note(points: int, used: list[float], rounds: int, margin: float = 0.0, loops: int = 1) -> str:
    found = f"with band rows at the samples and {len(used)} instants between them" if used else "at the samples"
    if loops > 1:
        found += f", on each of the {loops} loops of the design set"
    tight = f", those rows tightened by {margin:.3g} to leave room for the proved gaps" if margin else ""
    return (
        f"claims in continuous time (the problem has a continuous plant): the input was found {found}{tight} "
        f"({rounds} round{'s' if rounds > 1 else ''}) and its k_s is proved for every instant ({points} points per "
        "period, bounds between them, a tail certificate); the lower bound's rows are instants, so it holds in "
        "continuous time; intersample=False gives the claim at the samples"
    )


def _join(*parts: str) -> str:
    return "; ".join(p for p in parts if p)


def require_plant(loop: SampledLoop | None, explicit: bool) -> None:
    """Internal: an explicit ``intersample`` needs a continuous plant."""
    if loop is None and explicit:
        raise ProgramError(
            "intersample needs the continuous plant: pass a problem or member that carries one (e.g. "
            "load_problem('ieej_hdd')), not its closed loop alone; or intersample=False"
        )
