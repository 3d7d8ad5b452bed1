"""The adaptation loop: seek, let the law propose, try the update, keep it only when its seeks prove it no worse.

Step 1 runs the starting design (data only).  Each later step runs the law's proposal (the accepted
design once more when it has none) and asks the safeguard (:func:`~.safeguard.decide`): while the
two designs' brackets on their true settles overlap, the one with fewer seeks is sought again
(a *repeat*, counted in ``repeats_by_seek`` and seen by the law as data), up to
:data:`~.safeguard.MAX_LOOKS` seeks of each; the update is kept when its bracket proves it no
later than the accepted design, reverted otherwise.  After each step the accepted design's *true*
settle time on the drive (noise-free, tail proved) is recorded: that is ``ks_by_seek``, starting
with the starting design's.  The drive's own optimum is the certified minimum settle time of its
true loop with the same bounds, inputs held after the horizon (:func:`own_optimum`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..checks import is_int
from ..errors import InputError, OptseekError
from ..programs import min_settle_time
from ..results import Result
from ..systems import System
from .drive import Drive, measured_ks
from .feedforward import Feedforward, FilterInput, InputSequence, true_ks_between
from .laws import AdaptContext, AdaptLaw, SeekRecord, make_law, peak_input
from .plots import plot_drive
from .safeguard import Evidence, Look, Spread, decide, look, noise_level, sigma_bound, tied

__all__ = [
    "EVALUATION_SEEKS",
    "MAX_SEEKS",
    "DriveAdaptation",
    "adapt_drive",
    "check_seeks",
    "own_optimum",
    "own_optimum_between",
]

#: Seeks with the starting and with the final design after adaptation, for the measured averages (Fig. 18).
EVALUATION_SEEKS = 10
#: Most seeks one adaptation may make.
MAX_SEEKS = 10_000


@dataclass(frozen=True, eq=False)
class DriveAdaptation(Result):
    """One drive's adaptation, seek by seek.

    Attributes
    ----------
    member : int
        The drive's member index (-1 for a drive that is not a drawn member).
    params : dict
        Its true parameters (for evaluation; the law never saw them).
    law : str
        The law.
    ks_by_seek : tuple of int or None
        The accepted design's true ``k_s`` before the first seek and after each (``None``: it
        does not provably settle).
    measured_ks_by_seek : tuple of int
        Each seek's measured settle sample, raw band, noise and all (what the firmware records).
    score_by_seek : tuple of int
        Each seek's measured settle on the noise-widened band (what the safeguard compares).
    accepted_by_seek : tuple of bool
        Whether each seek's design was kept.
    reverted : int
        Updates the safeguard reverted.
    own_optimum : int or None
        The certified minimum ``k_s`` of the drive's true loop, same bounds, no margin (at the samples:
        what the drive measures).
    measured_before, measured_after : float or None
        The average measured ``k_s`` over :data:`EVALUATION_SEEKS` seeks with the starting and the
        final design (paper Fig. 18's average ``t_s``, in samples).
    final : InputSequence or FilterInput
        The final feedforward (``r`` and ``r_ss``, or ``num``, ``den``, ``kp`` and ``d``).
    info : dict
        What the law reports (the last estimate, the ILC's target, ...).
    repeats_by_seek : tuple of int
        Seeks each step spent repeating a design for the safeguard (beyond the step's first); the
        drive's seeks in all are ``len(repeats_by_seek) + repeat_seeks``.
    time_s : float
        Wall time of the adaptation (the own optimum and evaluation seeks excluded).
    dt : float
        Sample period.
    final_ks_between, own_optimum_between : int or None
        On a drive that carries its continuous plant (the HDD populations): the final design's ``k_s``
        for every instant, and the certified minimum for every instant (``min_settle_time`` on the
        member); ``None`` otherwise.  The laws learn from seeks at the samples: these say where the head is.
    refined_by_seek : tuple of bool
        Whether each step's update tied the accepted design at the samples and was sought again because
        the law's model prefers it for every instant (:meth:`~.laws.AdaptLaw.prefers`; the keep still
        needs the samples' proof).  Its repeats are in ``repeats_by_seek``.
    """

    member: int
    params: dict[str, float]
    law: str
    ks_by_seek: tuple[int | None, ...]
    measured_ks_by_seek: tuple[int, ...]
    score_by_seek: tuple[int, ...]
    accepted_by_seek: tuple[bool, ...]
    reverted: int
    own_optimum: int | None
    measured_before: float | None
    measured_after: float | None
    final: Feedforward
    info: dict[str, Any] = field(default_factory=dict)
    time_s: float = 0.0
    dt: float = 1.0
    repeats_by_seek: tuple[int, ...] = ()
    final_ks_between: int | None = None
    own_optimum_between: int | None = None
    refined_by_seek: tuple[bool, ...] = ()
    _exclude = frozenset({"final"})

    @property
    def start_ks(self) -> int | None:
        """The starting design's true ``k_s``."""
        return self.ks_by_seek[0]

    @property
    def final_ks(self) -> int | None:
        """The final design's true ``k_s``."""
        return self.ks_by_seek[-1]

    @property
    def gap(self) -> int | None:
        """``final_ks - own_optimum`` (None when either is unknown)."""
        if self.final_ks is None or self.own_optimum is None:
            return None
        return self.final_ks - self.own_optimum

    @property
    def gap_between(self) -> int | None:
        """``final_ks_between - own_optimum_between``: the same gap for every instant (None when unknown)."""
        if self.final_ks_between is None or self.own_optimum_between is None:
            return None
        return self.final_ks_between - self.own_optimum_between

    @property
    def repeat_seeks(self) -> int:
        """Seeks spent on repeats, in all."""
        return sum(self.repeats_by_seek)

    @property
    def seeks_total(self) -> int:
        """Every seek the adaptation made: one per step, plus the repeats."""
        return len(self.measured_ks_by_seek) + self.repeat_seeks

    def _derived(self) -> dict[str, Any]:
        out = {"final_ks": self.final_ks, "gap": self.gap, "gap_between": self.gap_between,
               "repeat_seeks": self.repeat_seeks}  # fmt: skip
        return dict(self.params) | self.final.to_dict() | out | {"seeks_total": self.seeks_total}

    def to_pandas(self) -> Any:
        """One row per step: ``seek``, ``ks`` (true), ``measured_ks``, ``score``, ``accepted``, ``repeats``."""
        import pandas as pd

        n = len(self.measured_ks_by_seek)
        return pd.DataFrame(
            {
                "seek": np.arange(n + 1),
                "ks": list(self.ks_by_seek),
                "measured_ks": [None, *self.measured_ks_by_seek],
                "score": [None, *self.score_by_seek],
                "accepted": [None, *self.accepted_by_seek],
                "repeats": [None, *self.repeats_by_seek] if self.repeats_by_seek else None,
            }
        )

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """True ``k_s`` after each seek, with the own optimum (see :func:`optseek.adapt.plots.plot_drive`)."""
        return plot_drive(self, ax=ax, **kwargs)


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


def own_optimum(ctx: AdaptContext, system: System) -> int | None:
    """The certified minimum ``k_s`` of ``system`` with the context's bounds, no band margin (None if not certified).

    What any input within the bounds can reach on that loop: the target of every law.

    Parameters
    ----------
    ctx : AdaptContext
        The bounds and horizon.
    system : System
        The drive's true loop.

    Returns
    -------
    int or None
    """
    return _certified_minimum(ctx, system, system, intersample=None)


def own_optimum_between(ctx: AdaptContext, member: Any) -> int | None:
    """The certified minimum ``k_s`` for every instant of a drive that carries its continuous plant (else None).

    Parameters
    ----------
    ctx : AdaptContext
        The bounds and horizon.
    member : Member or None
        The drive.

    Returns
    -------
    int or None
    """
    if member is None or getattr(member, "sampled", None) is None:
        return None
    return _certified_minimum(ctx, member, member.system, intersample=True)


def _certified_minimum(ctx: AdaptContext, target: Any, system: System, *, intersample: bool | None) -> int | None:
    """``min_settle_time`` on ``target`` with the context's bounds: its ``k_s`` when optimal, else None."""
    if not system.is_stable:
        return None
    try:
        res = min_settle_time(
            target, band=ctx.band, r_max=ctx.r_max, horizon=ctx.horizon, sensitivity_gains=None, intersample=intersample
        )
    except OptseekError:
        return None
    return int(res.ks) if res.status == "optimal" and res.ks is not None else None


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
    seeks: int = 10,
    evaluation_seeks: int = EVALUATION_SEEKS,
    optimum: bool = True,
    **options: Any,
) -> DriveAdaptation:
    """Adapt one drive from its own seeks under the safeguard.

    Parameters
    ----------
    drive : Drive
        The drive (its true loop is read only to evaluate).
    law : AdaptLaw or str
        A law instance for this drive, or a name of :data:`~.laws.LAWS` (with ``options``).
    ctx : AdaptContext
        What the law knows.
    seeks : int
        Seeks to adapt over (the first runs the starting design).
    evaluation_seeks : int
        Seeks with the starting and the final design afterwards, for the measured averages.
    optimum : bool
        Compute the drive's own optimum (a certified program on its true loop).
    **options
        The law's options when ``law`` is a name.

    Returns
    -------
    DriveAdaptation

    Raises
    ------
    InputError
        For a seek count outside ``1 .. MAX_SEEKS``, an unknown law or option.
    """
    check_seeks(seeks, evaluation_seeks)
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

    def measure(ff: Feedforward, spread: Spread) -> tuple[np.ndarray, np.ndarray, Look]:
        r = ff.sequence(drive.window)
        y = drive.seek(ff)
        return r, y, look(y, ctx.band, noise_level([*first_ys, y], ctx.band, spread))

    for j in range(seeks):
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
            continue
        step = [SeekRecord(trial, r, y, seen.score, False)]
        tried = Evidence().add(y)
        prefers: bool | None = None  # the law's model on the two designs for every instant, asked once a step
        while True:
            spread = closed + evidence.spread + tried.spread
            sigma = sigma_bound(first_ys, ctx.band, spread)
            if prefers is None and tied(tried, evidence, ctx.band, sigma):
                prefers = bool(law.prefers(trial, accepted))
            verdict = decide(tried, evidence, ctx.band, sigma, refine_ties=bool(prefers))
            if verdict in ("keep", "revert"):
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
    elapsed = time.perf_counter() - t0

    def average(ff: Feedforward) -> float | None:
        if not evaluation_seeks:
            return None
        return float(np.mean([measured_ks(drive.seek(ff), ctx.band) for _ in range(evaluation_seeks)]))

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
        measured_before=average(start),
        measured_after=average(accepted),
        final=accepted,
        info=law.info(),
        time_s=elapsed,
        dt=ctx.problem.dt,
        final_ks_between=true_ks_between(accepted, m, ctx.band),
        own_optimum_between=own_optimum_between(ctx, m) if optimum else None,
        refined_by_seek=tuple(refined),
    )
