"""One drive's adaptation as a result: its steps, its physical seeks, its true settle times."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..results import Result
from .feedforward import Feedforward
from .plots import plot_drive

__all__ = ["DriveAdaptation"]


@dataclass(frozen=True, eq=False)
class DriveAdaptation(Result):
    """One drive's adaptation, step by step, with the physical seeks it cost.

    The ``*_by_seek`` names are per *step* (one proposal judged); the physical seeks, repeats and
    evaluation seeks included, are :attr:`physical_seeks` and ``seeks_by_step``.

    Attributes
    ----------
    member : int
        The drive's member index (-1 for a drive that is not a drawn member).
    params : dict
        Its true parameters (for evaluation; the law never saw them).
    law : str
        The law.
    ks_by_seek : tuple of int or None
        The accepted design's true ``k_s`` before the first step and after each (``None``: it
        does not provably settle); one entry per step made, after the start's.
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
        The average measured ``k_s`` over :data:`~.run.EVALUATION_SEEKS` seeks with the starting and the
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
    seeks_by_step : tuple of int
        Physical seeks made by the end of each step (repeats included, evaluation seeks not).
    physical_seeks : int
        Every call to :meth:`~.drive.Drive.seek` the adaptation made: steps, repeats and the
        evaluation seeks (at most ``max_seeks``).
    max_seeks : int or None
        The budget of physical seeks (``None``: none).
    steps_asked : int
        Steps asked for; fewer are made when the budget runs out (:attr:`steps`).
    budget_reverts : int
        Updates reverted because the seeks left, or the step's share of them, could not prove them
        (the budget, not the evidence, decided; a later step may propose them again).
    budget_exhausted : bool
        Whether the whole budget ran out: a step not made, or a proof stopped with no seek left.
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
    seeks_by_step: tuple[int, ...] = ()
    physical_seeks: int = 0
    max_seeks: int | None = None
    steps_asked: int = 0
    budget_reverts: int = 0
    budget_exhausted: bool = False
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
        """The adaptation's physical seeks: one per step, plus the repeats (the evaluation seeks not)."""
        return len(self.measured_ks_by_seek) + self.repeat_seeks

    @property
    def steps(self) -> int:
        """Steps made (``steps_asked`` unless the budget ran out)."""
        return len(self.measured_ks_by_seek)

    def ks_after_step(self, j: int) -> int | None:
        """The accepted design's true ``k_s`` after step ``j`` (a step the budget did not allow keeps the last)."""
        return self.ks_by_seek[min(int(j), len(self.ks_by_seek) - 1)]

    def ks_at_seeks(self, n: int) -> int | None:
        """The accepted design's true ``k_s`` once ``n`` physical seeks of the adaptation were made.

        The design accepted by the last step that ended within ``n`` seeks (the start's before any).
        """
        done = sum(1 for s in self.seeks_by_step if s <= n)
        return self.ks_by_seek[done]

    def _derived(self) -> dict[str, Any]:
        out = {"final_ks": self.final_ks, "gap": self.gap, "gap_between": self.gap_between,
               "repeat_seeks": self.repeat_seeks, "steps": self.steps}  # fmt: skip
        return dict(self.params) | self.final.to_dict() | out | {"seeks_total": self.seeks_total}

    def to_pandas(self) -> Any:
        """One row per step: ``seek`` (the step), ``ks`` (true), ``measured_ks``, ``score``, ``accepted``, ``repeats``,
        ``physical_seeks`` (made by the step's end)."""
        import pandas as pd

        n = len(self.measured_ks_by_seek)
        return pd.DataFrame(
            {
                "seek": np.arange(n + 1),
                "physical_seeks": [0, *self.seeks_by_step] if self.seeks_by_step else None,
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
