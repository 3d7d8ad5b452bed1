"""The adaptation loop: seek, let the law propose, try the update, keep it only when its seeks prove it no worse.

A *step* is one proposal judged; a *physical seek* is one call to :meth:`~.drive.Drive.seek`, what
the drive pays for.  Step 1 runs the starting design (data only).  Each later step runs the law's
proposal (the accepted design once more when it has none) and asks the safeguard
(:func:`~.safeguard.decide`): while the two designs' brackets on their true settles overlap, one is
sought again (a *repeat*, counted in ``repeats_by_seek`` and seen by the law as data; the design
whose bracket is still open, :func:`~.budget.choose`), up to :data:`~.safeguard.MAX_LOOKS` seeks of
each; the update is kept when its bracket proves it no later than the accepted design, reverted
otherwise.  Every seek is drawn from the budget ``max_seeks`` (:mod:`.budget`): a step starts only
while a seek is left, and an update whose proof the seeks left cannot buy is reverted.  After each
step the accepted design's *true* settle time on the drive (noise-free, tail proved) is recorded:
that is ``ks_by_seek``, starting with the starting design's, and ``seeks_by_step`` is the physical
seeks made by then.  The drive's own optimum is the certified minimum settle time of its true loop
with the same bounds, inputs held after the horizon (:func:`~.optimum.own_optimum`).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from ..checks import is_int
from ..errors import InputError
from .adaptation import DriveAdaptation
from .budget import DEFAULT_MAX_SEEKS, SeekBudget, check_budget, choose, step_cap
from .drive import Drive, measured_ks
from .feedforward import Feedforward, FilterInput, InputSequence, true_ks_between
from .laws import AdaptContext, AdaptLaw, SeekRecord, make_law, peak_input
from .optimum import own_optimum, own_optimum_between
from .safeguard import Evidence, Look, Spread, decide, look, noise_level, sigma_bound, tied

__all__ = [
    "EVALUATION_SEEKS",
    "MAX_SEEKS",
    "DriveAdaptation",
    "adapt_drive",
    "check_seeks",
    "own_optimum",
    "own_optimum_between",
    "resolve_steps",
]

#: Seeks with the starting and with the final design after adaptation, for the measured averages (Fig. 18).
EVALUATION_SEEKS = 10
#: Most steps one adaptation may make (the name predates the budget of physical seeks, ``max_seeks``).
MAX_SEEKS = 10_000


def check_seeks(seeks: Any, evaluation_seeks: Any) -> None:
    """Raise :class:`InputError` unless ``seeks`` is in ``1 .. MAX_SEEKS``, ``evaluation_seeks`` in ``0 ..``.

    Parameters
    ----------
    seeks, evaluation_seeks : int
        The counts.
    """
    if not is_int(seeks) or not 1 <= seeks <= MAX_SEEKS:
        raise InputError(f"seeks must be an integer in 1 .. {MAX_SEEKS}, got {seeks!r}")
    if not is_int(evaluation_seeks) or not 0 <= evaluation_seeks <= MAX_SEEKS:
        raise InputError(f"evaluation_seeks must be an integer in 0 .. {MAX_SEEKS}, got {evaluation_seeks!r}")


def resolve_steps(seeks: Any, steps: Any) -> int:
    """The step count from ``steps`` or its former name ``seeks`` (default 10); both given is an error.

    Parameters
    ----------
    seeks, steps : int or None
        The counts as given.

    Returns
    -------
    int
    """
    if seeks is not None and steps is not None:
        raise InputError("give steps or seeks (its former name), not both")
    out = steps if steps is not None else seeks
    return 10 if out is None else out


def _proposal(law: AdaptLaw, history: list[SeekRecord], accepted: Feedforward, ctx: AdaptContext) -> Feedforward | None:
    """``law.propose``, its answer checked: a feedforward or ``None``, within ``r_max`` on the seek window.

    A law that proposes an input beyond the bound is a defect of the law, not a design to try on
    the drive: the loop stops with an error that names it.
    """
    out = law.propose(history, accepted)
    cls = type(law)
    where = f"the adaptation law {law.name!r} ({cls.__module__}.{cls.__qualname__})"
    if out is not None and not isinstance(out, (InputSequence, FilterInput)):
        raise InputError(
            f"{where} returned a {type(out).__name__} from propose(); a law returns an InputSequence, a FilterInput "
            "or None"
        )
    if out is not None and not ctx.within(out):
        peak = peak_input(out, ctx.window)
        raise InputError(f"{where} proposed an input with |r| = {peak:.6g} above r_max = {ctx.r_max:g}")
    return out


def adapt_drive(
    drive: Drive,
    law: AdaptLaw | str,
    ctx: AdaptContext,
    *,
    seeks: int | None = None,
    evaluation_seeks: int = EVALUATION_SEEKS,
    optimum: bool = True,
    steps: int | None = None,
    max_seeks: int | None = DEFAULT_MAX_SEEKS,
    **options: Any,
) -> DriveAdaptation:
    """Adapt one drive from its own seeks under the safeguard, within a budget of physical seeks.

    Parameters
    ----------
    drive : Drive
        The drive (its true loop is read only to evaluate).
    law : AdaptLaw or str
        A law instance for this drive, or a name of :data:`~.laws.LAWS` (with ``options``).
    ctx : AdaptContext
        What the law knows.
    seeks : int, optional
        The former name of ``steps`` (kept: it counts steps, not physical seeks).
    evaluation_seeks : int
        Seeks with the starting and the final design afterwards, for the measured averages (drawn
        from ``max_seeks``: ``2 * evaluation_seeks`` are set aside first).
    optimum : bool
        Compute the drive's own optimum (a certified program on its true loop).
    steps : int, optional
        Steps to adapt over, each one proposal judged (the first runs the starting design); default 10.
    max_seeks : int or None
        The budget: physical seeks the whole call may make, repeats and evaluation seeks included
        (default :data:`~.budget.DEFAULT_MAX_SEEKS`: none); ``None`` for none.  Steps stop when it
        runs out, and an update whose proof the seeks left cannot buy is reverted (:mod:`.budget`).
    **options
        The law's options when ``law`` is a name.

    Returns
    -------
    DriveAdaptation

    Raises
    ------
    InputError
        For a step count outside ``1 .. MAX_SEEKS``, both ``seeks`` and ``steps``, a budget that
        leaves no seek after the evaluation seeks, an unknown law or option.
    """
    steps = resolve_steps(seeks, steps)
    check_seeks(steps, evaluation_seeks)
    check_budget(max_seeks, evaluation_seeks)
    if drive.window != ctx.window:
        raise InputError(f"the drive measures {drive.window} samples per seek and the context says {ctx.window}")
    law = make_law(law, ctx, **options) if isinstance(law, str) else law
    t0 = time.perf_counter()
    start = law.start()
    accepted: Feedforward = start
    history: list[SeekRecord] = []
    ks = [drive.true_ks(start)]
    evidence = Evidence()  # the accepted design's seeks
    closed = Spread()  # the noise that designs no longer compared showed
    firsts: list[Look] = []  # each step's first seek
    first_ys: list[np.ndarray] = []  # their outputs: the noise level's tails until a design is repeated
    repeats: list[int] = []
    refined: list[bool] = []  # each update step: a tie at the samples sought again on the law's model
    kept: list[bool] = []  # each step's verdict (True for a look at the accepted design)
    # The evaluation seeks are set aside first: what is left is the adaptation's.
    budget = SeekBudget(None if max_seeks is None else max_seeks - 2 * evaluation_seeks)
    by_step: list[int] = []  # physical seeks made by the end of each step
    cut = 0  # updates the budget reverted
    exhausted = False  # the whole budget ran out
    count0 = drive.count

    def measure(ff: Feedforward, spread: Spread) -> tuple[np.ndarray, np.ndarray, Look]:
        budget.take()
        r = ff.sequence(drive.window)
        y = drive.seek(ff)
        return r, y, look(y, ctx.band, noise_level([*first_ys, y], ctx.band, spread))

    for j in range(steps):
        if budget.remaining < 1:  # no seek left for a step: the accepted design stays
            exhausted = True
            break
        budget.open_step()
        trial = accepted if j == 0 else (_proposal(law, history, accepted, ctx) or accepted)
        r, y, seen = measure(trial, closed + evidence.spread)
        firsts.append(seen)
        first_ys.append(y)
        if trial is accepted:  # the starting design, or no proposal: one more look at it
            evidence = evidence.add(y)
            history.append(SeekRecord(trial, r, y, seen.score, True))
            repeats.append(0)
            refined.append(False)
            kept.append(True)
            ks.append(ks[-1])
            by_step.append(budget.used)
            continue
        step = [SeekRecord(trial, r, y, seen.score, False)]
        tried = Evidence().add(y)
        prefers: bool | None = None  # the law's model on the two designs for every instant, asked once a step
        while True:
            spread = closed + evidence.spread + tried.spread
            sigma = sigma_bound(first_ys, ctx.band, spread)
            if prefers is None and tied(tried, evidence, ctx.band, sigma):
                prefers = bool(law.prefers(trial, accepted))
            verdict, why = choose(
                decide(tried, evidence, ctx.band, sigma, refine_ties=bool(prefers)),
                tried, evidence, ctx.band, sigma,
                budget.step_remaining(step_cap(ctx.band, sigma, ctx.window, ctx.band_margin)),
            )  # fmt: skip
            if verdict in ("keep", "revert"):
                cut += bool(why)
                exhausted = exhausted or budget.remaining < 1
                break
            again = trial if verdict == "repeat_trial" else accepted
            r, y, seen = measure(again, spread)
            step.append(SeekRecord(again, r, y, seen.score, again is accepted, repeat=True))
            if again is trial:
                tried = tried.add(y)
            else:
                evidence = evidence.add(y)
        keep = verdict == "keep"
        refined.append(bool(prefers))
        repeats.append(len(step) - 1)
        kept.append(keep)
        # Every seek of the trial carries the verdict (a law reads which designs the drive allowed).
        history.extend(replace(h, accepted=True) if h.ff is trial and keep else h for h in step)
        if keep:
            closed = closed + evidence.spread
            accepted, evidence = trial, tried
        else:
            closed = closed + tried.spread
            law.rejected(trial)
        ks.append(ks[-1] if not keep else drive.true_ks(accepted))
        by_step.append(budget.used)
    elapsed = time.perf_counter() - t0

    def average(ff: Feedforward) -> float | None:
        if not evaluation_seeks:
            return None
        return float(np.mean([measured_ks(drive.seek(ff), ctx.band) for _ in range(evaluation_seeks)]))

    before, after = average(start), average(accepted)
    m = drive.member
    return DriveAdaptation(
        member=-1 if m is None else m.index,
        params={} if m is None else dict(m.params),
        law=law.name,
        ks_by_seek=tuple(ks),
        measured_ks_by_seek=tuple(v.raw for v in firsts),
        score_by_seek=tuple(v.score for v in firsts),
        accepted_by_seek=tuple(kept),
        reverted=kept.count(False),
        repeats_by_seek=tuple(repeats),
        own_optimum=own_optimum(ctx, drive.truth) if optimum else None,
        measured_before=before,
        measured_after=after,
        final=accepted,
        info=law.info(),
        time_s=elapsed,
        dt=ctx.problem.dt,
        final_ks_between=true_ks_between(accepted, m, ctx.band),
        own_optimum_between=own_optimum_between(ctx, m) if optimum else None,
        refined_by_seek=tuple(refined),
        seeks_by_step=tuple(by_step),
        physical_seeks=drive.count - count0,  # the drive's own count: what it was asked for
        max_seeks=max_seeks,
        steps_asked=steps,
        budget_reverts=cut,
        budget_exhausted=exhausted,
    )
