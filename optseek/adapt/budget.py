"""The physical seeks a drive spends on its adaptation: the budget, and how a step spends it.

A *step* is one proposal of a law judged by the safeguard; a *physical seek* is one call to
:meth:`~.drive.Drive.seek`, what the drive pays for (about a millisecond for a single-track seek).
A step costs one seek and every repeat the safeguard asks for (:func:`~.safeguard.decide`), and
:func:`~.run.adapt_drive` adds its evaluation seeks.  The budget (``max_seeks``) caps them all:

* the evaluation seeks are set aside first (``2 * evaluation_seeks``: the start's and the final
  design's averages);
* a step starts only while a seek is left, and its repeats stop when none is left: the update is
  then reverted, since it is not proved;
* a step also stops when the cheapest proof that keeps the update would need more seeks than are
  left (:func:`keep_cost`, at the seeks' means moved towards the proof by the window's typical
  largest noise excursion): reverting what cannot be proved within the budget spares the seeks
  for the next steps.

A step may also spend at most :data:`STEP_SHARE` of the seeks left and :func:`step_cap` in all:
a proof stuck on an edge the noise hides is cut, and the law proposes again with those seeks as data.
Without a budget (``max_seeks=None``) none of this applies and the safeguard's own order stands.

Reverting never breaks the safeguard's guarantee (a kept update is still a proved one); it may only
leave an improvement unproved, which a later step can propose again with more data.

Under a budget, :func:`choose` also never seeks again a design whose bracket has closed (lower
bound equal to upper bound) while the other's is open, since more of its seeks cannot move the
decision.  Without one the safeguard's own order stands (the tables of the guide were run so).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import is_int
from ..errors import InputError
from ..settle import Band
from .safeguard import BRACKET_MISS, LOOKS, MAX_LOOKS, Decision, Evidence, look_at_least, noise_threshold

__all__ = [
    "DEFAULT_MAX_SEEKS",
    "EXCURSION_LEVEL",
    "MAX_BUDGET",
    "MIN_PROOF_MARGIN",
    "STEP_PROOFS",
    "STEP_SHARE",
    "SeekBudget",
    "check_budget",
    "choose",
    "keep_cost",
    "step_cap",
]

#: The physical seeks an adaptation may make unless told otherwise, evaluation seeks included: about a
#: second of single-track seeks (about a millisecond each), small enough for a drive's self-test.
DEFAULT_MAX_SEEKS: int | None = 1000
#: :func:`keep_cost` moves a mean's distance to the band towards the proof by the median of the largest
#: magnitude among a window's Gaussian noise samples, ``Phi^-1(1 - EXCURSION_LEVEL / 2 N)`` standard
#: errors (3.02 for ``N = 200``).
EXCURSION_LEVEL = 0.5
#: The share of the seeks left that one step may spend: a proof that would take more is cut (its update
#: reverted) so that later steps, with more data, keep seeks to propose and prove theirs.
STEP_SHARE = 0.5
#: Proofs at the designs' own margin one step may spend under a budget (:func:`step_cap`).
STEP_PROOFS = 8
#: The least margin :func:`step_cap` sizes a proof at (a design with no margin would allow no cap).
MIN_PROOF_MARGIN = 0.25
#: The largest budget accepted.
MAX_BUDGET = 10_000_000


def check_budget(max_seeks: object, evaluation_seeks: int) -> None:
    """Raise :class:`InputError` unless ``max_seeks`` is ``None`` or leaves a seek after the evaluation seeks.

    Parameters
    ----------
    max_seeks : int or None
        The budget of physical seeks (``None``: no budget).
    evaluation_seeks : int
        The evaluation seeks per design (two designs: ``2 * evaluation_seeks`` are set aside).
    """
    if max_seeks is None:
        return
    if not is_int(max_seeks) or not 1 <= max_seeks <= MAX_BUDGET:  # type: ignore[operator]
        raise InputError(f"max_seeks must be an integer in 1 .. {MAX_BUDGET} or None, got {max_seeks!r}")
    if int(max_seeks) <= 2 * int(evaluation_seeks):  # type: ignore[call-overload]
        raise InputError(
            f"max_seeks = {max_seeks} leaves no seek for the adaptation after its 2 x {evaluation_seeks} evaluation "
            f"seeks; raise --max-seeks above {2 * int(evaluation_seeks)} or lower --evaluation-seeks"
        )


@dataclass
class SeekBudget:
    """The physical seeks left to an adaptation (mutable: it counts them as they are made).

    Attributes
    ----------
    limit : int or None
        Seeks the adaptation may make (``None``: no limit).
    used : int
        Seeks made so far.
    """

    limit: int | None
    used: int = 0
    step_start: int = 0
    step_end: float = float("inf")

    @property
    def remaining(self) -> float:
        """Seeks left (``inf`` without a limit)."""
        return float("inf") if self.limit is None else float(self.limit - self.used)

    def open_step(self) -> None:
        """Start a step: it may spend at most :data:`STEP_SHARE` of the seeks left (at least one)."""
        left = self.remaining
        self.step_start = self.used
        self.step_end = left if left == float("inf") else self.used + max(1.0, float(np.floor(STEP_SHARE * left)))

    def step_remaining(self, cap: float = float("inf")) -> float:
        """Seeks the open step may still spend: its share of the budget, and at most ``cap`` in all (``inf``: none).

        Parameters
        ----------
        cap : float
            Most seeks the step may make (:func:`step_cap`); only under a limit.
        """
        if self.limit is None:
            return float("inf")
        return min(self.remaining, self.step_end - self.used, self.step_start + cap - self.used)

    def take(self) -> None:
        """Count one seek; a seek beyond the limit is a defect of the caller, so it raises."""
        if self.remaining < 1:
            raise RuntimeError(f"a seek beyond the budget of {self.limit} seeks")  # a defect: callers check first
        self.used += 1


def step_cap(band: Band, sigma: float, window: int, margin: float) -> float:
    """Most seeks one step may spend under a budget: :data:`STEP_PROOFS` proofs at the designs' own margin.

    A proof whose two designs sit ``margin`` of the band's half-width inside and outside its edges
    needs ``n = (z sigma / (margin w))^2`` seeks of each (at the next of :data:`~.safeguard.LOOK_SIZES`);
    a step that has spent :data:`STEP_PROOFS` times that is riding an edge the noise hides.  Its update is reverted
    and the law, with those seeks as data, proposes again: on ``stw`` with an unmodelled series pole
    at 0.45 and 1 % noise, a proof that takes 640 repeats without a budget is cut at 50 and the next
    proposal is proved in 7.

    Parameters
    ----------
    band : Band
        The band.
    sigma : float
        The noise level's upper limit.
    window : int
        Samples per seek.
    margin : float
        The designs' band margin, a fraction of the half-width (:data:`~.laws.ADAPT_BAND_MARGIN`).

    Returns
    -------
    float
    """
    w = min(band.below, band.above) * max(float(margin), MIN_PROOF_MARGIN)
    c = noise_threshold(window, LOOKS, BRACKET_MISS) * max(float(sigma), 0.0)
    n = float(_needed(c, np.array([w]))[0])
    return float(STEP_PROOFS * 2 * min(n, MAX_LOOKS))


def _needed(c: float, distance: np.ndarray) -> np.ndarray:
    """Seeks whose slack ``c / sqrt(n)`` is below each positive ``distance``, at the next look size (else inf)."""
    with np.errstate(divide="ignore"):
        n = np.where(distance > 0, (c / np.where(distance > 0, distance, 1.0)) ** 2, np.inf)
    return look_at_least(n)


def keep_cost(trial: Evidence, accepted: Evidence, band: Band, sigma: float) -> float:
    """The fewest more seeks (of both designs) after which the update would be proved no worse, at the current means.

    The keep proof at sample ``k`` needs the update's average in the band narrowed by its slack from
    ``k`` on, and the accepted design's outside the band widened by its slack at some sample from
    ``k - 1`` on (:meth:`~.safeguard.Evidence.bounds`).  Taking each mean as it is, the slack
    ``z sigma / sqrt(n)`` must fall below those distances: ``n >= (z sigma / distance)^2``, read at
    the next of :data:`~.safeguard.LOOK_SIZES` (the sizes the brackets are read at) and at most :data:`MAX_LOOKS`.  Each
    distance is first moved towards the proof by ``noise_threshold(N, 1, EXCURSION_LEVEL)`` standard
    errors ``sigma / sqrt(n)``: a distance read as the least over many samples is biased by the
    noise's largest excursion among them, and one seek's mean would otherwise read a good update as
    unprovable.

    Parameters
    ----------
    trial, accepted : Evidence
        The two designs' seeks.
    band : Band
        The band.
    sigma : float
        The noise level's upper limit.

    Returns
    -------
    float
        Seeks beyond those made; ``inf`` when no ``k`` can be proved within :data:`MAX_LOOKS` seeks of each.
    """
    if trial.total is None or accepted.total is None:
        raise ValueError("no seeks: nothing to cost")
    lo, hi = band.target - band.below, band.target + band.above
    m_t, m_a = trial.total / trial.n, accepted.total / accepted.n
    sigma = max(float(sigma), 0.0)
    q = noise_threshold(trial.window, 1, EXCURSION_LEVEL)
    inside = np.minimum(hi - m_t, m_t - lo)  # > 0 inside the band
    outside = np.maximum(m_a - hi, lo - m_a)  # > 0 outside it
    d_t = np.minimum.accumulate(inside[::-1])[::-1] + q * sigma / np.sqrt(trial.n)  # from k on
    e_a = np.maximum.accumulate(outside[::-1])[::-1] + q * sigma / np.sqrt(accepted.n)  # from k - 1 on
    c = noise_threshold(trial.window, LOOKS, BRACKET_MISS) * sigma
    k = np.arange(1, trial.window)
    n_t, n_a = _needed(c, d_t[k]), _needed(c, e_a[k - 1])
    ok = (n_t <= MAX_LOOKS) & (n_a <= MAX_LOOKS)
    if not ok.any():
        return float("inf")
    cost = np.maximum(n_t - trial.n, 0.0) + np.maximum(n_a - accepted.n, 0.0)
    return float(np.min(cost[ok]))


def choose(
    verdict: Decision, trial: Evidence, accepted: Evidence, band: Band, sigma: float, remaining: float
) -> tuple[Decision, str]:
    """The safeguard's verdict spent within the budget: which design to seek again, or revert.

    Parameters
    ----------
    verdict : {"keep", "revert", "repeat_trial", "repeat_accepted"}
        :func:`~.safeguard.decide`'s answer.
    trial, accepted : Evidence
        The two designs' seeks.
    band : Band
        The band.
    sigma : float
        The noise level's upper limit.
    remaining : float
        Physical seeks left.

    Returns
    -------
    tuple
        The verdict to act on and why it changed (``""``, ``"budget"``: no seek left, or
        ``"unprovable"``: the keep proof needs more seeks than are left, at the current means).
    """
    if verdict in ("keep", "revert"):
        return verdict, ""
    if remaining < 1:
        return "revert", "budget"
    if remaining == float("inf"):  # no budget: the safeguard's own order, as before budgets existed
        return verdict, ""
    if keep_cost(trial, accepted, band, sigma) > remaining:
        return "revert", "unprovable"
    # Not a design whose bracket has closed: more of its seeks cannot move the decision.
    lo_t, hi_t = trial.bounds(band, sigma)
    lo_a, hi_a = accepted.bounds(band, sigma)
    if verdict == "repeat_accepted" and lo_a == hi_a and not trial.full:
        return "repeat_trial", ""
    if verdict == "repeat_trial" and lo_t == hi_t and not accepted.full:
        return "repeat_accepted", ""
    return verdict, ""
