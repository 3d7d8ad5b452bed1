"""The safeguard every law runs under: an update is kept only when its seeks prove it no worse.

A drive sees its settle time only through noise.  The safeguard keeps, per design, the average of
its seeks (:class:`Evidence`).  Around that average the true output lies within ``z sigma / sqrt(n)``
at every sample of the window, except with probability :data:`BRACKET_MISS` (Bonferroni over the
window's ``N`` samples and the :data:`LOOKS` sizes at which a design's average is read:
``z = Phi^-1(1 - alpha / 2 N L)`` with ``alpha =`` :data:`BRACKET_MISS`, 5.22 for ``N = 200`` and
the 28 sizes of :data:`LOOK_SIZES`).
So two settles bracket the design's true one (:meth:`Evidence.bounds`): the average's settle on
the band *widened* by that slack is a lower bound, its settle on the band *narrowed* by it an
upper bound.  ``sigma`` is the noise level the seeks show (:func:`noise_level`): their scatter
about their own design's mean once a design has been sought twice (:class:`Spread`, free of the
loop's own motion), the tails' before; it is taken at an upper confidence limit (:func:`sigma_bound`).

**The decision** (:func:`decide`) compares an update with the accepted design:

* ``"keep"`` when the update's upper bound lies inside the window and is no later than the
  accepted design's lower bound: then ``true k_s(update) <= true k_s(accepted)``;
* ``"revert"`` when the update's lower bound is no earlier than the accepted design's upper bound
  (it cannot be better), or when the evidence has reached :data:`MAX_LOOKS` seeks of each and still
  does not prove it no worse;
* ``"repeat_trial"`` or ``"repeat_accepted"`` otherwise: the design with fewer seeks is sought
  again and its average refined.  A *tie* (:func:`tied`: the update's lower bound is the accepted
  design's upper bound, so it cannot be better at the samples but may be as good) is reverted,
  unless the law's model prefers the update for every instant, which the samples cannot see
  (``refine_ties``, :meth:`optseek.adapt.AdaptLaw.prefers`): then it is sought again, and kept only
  on the same proof.  The loop (:func:`optseek.adapt.adapt_drive`) counts these repeats and reports them.

**The guarantee.**  Suppose the measured output is the true output plus white Gaussian noise of
a standard deviation at most the limit taken (the drive's model in :class:`~.drive.Drive`;
the limit falls below it with probability 0.1 %), and the seek window shows where the true output
rests (the true settle, and every excursion after it, lie inside the window).  Then one design's
bracket misses its true settle, at any of the sizes it is read at, with probability at most
:data:`FALSE_ALARM`; a kept update is no worse than the design it replaces, in true ``k_s``,
unless one of the two brackets missed; and a run that keeps ``u`` updates ends no worse than its
starting design except with probability at most ``(u + 1) BRACKET_MISS`` (plus the noise limit's
0.1 %).  Nothing here reads the drive's true loop: every input is a measured seek.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Literal

import numpy as np
from scipy.stats import chi2

from ..settle import Band
from .drive import measured_ks

__all__ = [
    "BRACKET_MISS",
    "FALSE_ALARM",
    "LOOKS",
    "LOOKS_PER_OCTAVE",
    "LOOK_SIZES",
    "MAX_LOOKS",
    "SIGMA_MISS",
    "SIGMA_Z",
    "TAIL_FRACTION",
    "Decision",
    "Evidence",
    "Look",
    "Spread",
    "decide",
    "look",
    "look_at_least",
    "look_at_most",
    "noise_level",
    "noise_threshold",
    "score",
    "sigma_bound",
    "tied",
]

#: Probability that noise alone puts one sample of a seek outside the band widened by :func:`noise_threshold`.
FALSE_ALARM = 0.01
#: Probability that one design's bracket misses its true settle, over every size it is read at.
BRACKET_MISS = 1e-3
#: The last fraction of each seek's window taken as at rest, for the noise estimate.
TAIL_FRACTION = 0.25
#: Most seeks of one design a decision averages (repeats included): the slack falls as ``1 / sqrt(n)``.
#: At 3 % noise 64 seeks leave a slack of 1.9 % of the step, too wide to tell apart the small steps
#: of ``ilc`` and ``inverse``; 1024 leave 0.5 % (a single-track seek takes about a millisecond).
MAX_LOOKS = 1024
#: Sizes per doubling at which a design's average may be read (issue 42).  Read only at powers of two,
#: a decision that needed 5 seeks of a design paid 8 (1.45 times what it needed, averaged over needs
#: spread evenly in log); three per doubling pay 1.25 times, the 28 sizes' Bonferroni ``z`` included
#: (5.22 against 5.04 for 11 sizes, 200 samples).
LOOKS_PER_OCTAVE = 3
#: The averages' sizes at which a decision may be read: ``round(2^(k / 3))`` up to :data:`MAX_LOOKS`
#: (``1, 2, 3, 4, 5, 6, 8, 10, 13, 16, 20, ..``).
LOOK_SIZES: tuple[int, ...] = tuple(
    sorted({round(2.0 ** (k / LOOKS_PER_OCTAVE)) for k in range(round(np.log2(MAX_LOOKS)) * LOOKS_PER_OCTAVE + 1)})
)
#: Their number: the Bonferroni count of every bracket.
LOOKS = len(LOOK_SIZES)
#: Probability that the noise level's upper confidence limit (:func:`sigma_bound`) falls below it.
SIGMA_MISS = 1e-3
#: Standard errors added to the tails' noise estimate for that limit (one-sided :data:`SIGMA_MISS`).
SIGMA_Z = 3.09
#: sigma from the median absolute deviation of Gaussian data.
MAD_TO_SIGMA = 1.4826
#: The median absolute deviation's efficiency against the sample standard deviation (Gaussian data).
MAD_EFFICIENCY = 0.37

#: What :func:`decide` answers.
Decision = Literal["keep", "revert", "repeat_trial", "repeat_accepted"]
_LOOK_SET = frozenset(LOOK_SIZES)


def look_at_most(n: int) -> int:
    """The largest of :data:`LOOK_SIZES` no larger than ``n`` (0 for ``n < 1``): what ``n`` seeks are read as.

    Parameters
    ----------
    n : int
        Seeks made of one design.

    Returns
    -------
    int
    """
    i = int(np.searchsorted(LOOK_SIZES, n, side="right"))
    return 0 if i == 0 else LOOK_SIZES[i - 1]


def look_at_least(x: np.ndarray) -> np.ndarray:
    """The least of :data:`LOOK_SIZES` no smaller than each ``x`` (1 for ``x <= 1``; ``inf`` past :data:`MAX_LOOKS`).

    Parameters
    ----------
    x : ndarray
        Seeks a proof needs (real, ``inf`` allowed).

    Returns
    -------
    ndarray
        Float, ``x``'s shape.
    """
    x = np.asarray(x, dtype=float)
    sizes = np.append(np.asarray(LOOK_SIZES, dtype=float), np.inf)
    finite = np.where(np.isfinite(x), x, np.inf)
    return sizes[np.searchsorted(sizes[:-1], np.ceil(np.maximum(finite, 1.0)), side="left")]


@dataclass(frozen=True)
class Spread:
    """The seeks' scatter about their own design's mean: pure noise, whatever the loop does.

    Two seeks of one design on a linear drive differ only by their noise, so the squared
    deviations from each design's mean, summed over samples and designs, estimate ``sigma^2``
    with ``dof`` degrees of freedom, free of the ringing or the slow creep that a tail at rest
    assumes away (:func:`noise_level`'s median absolute deviation reads those as noise).

    Attributes
    ----------
    ss : float
        Sum of squared deviations from each design's mean.
    dof : int
        Its degrees of freedom: ``(n - 1) N`` per design of ``n`` seeks of ``N`` samples.
    """

    ss: float = 0.0
    dof: int = 0

    def __add__(self, other: Spread) -> Spread:
        return Spread(self.ss + other.ss, self.dof + other.dof)


def noise_level(ys: Sequence[np.ndarray], band: Band, spread: Spread | None = None) -> float:
    """The measurement noise's standard deviation: from repeated seeks when there are any, else the tails.

    Parameters
    ----------
    ys : sequence of ndarray
        Measured outputs (read only when ``spread`` has no degrees of freedom).
    band : Band
        The band (its target is where the output rests).
    spread : Spread, optional
        The seeks' scatter about their designs' means: ``sqrt(ss / dof)`` when ``dof > 0``.

    Returns
    -------
    float
        In output units.  Without repeats: the median absolute deviation of the last
        :data:`TAIL_FRACTION` of each seek (robust, but a tail that still rings reads high).
    """
    if spread is not None and spread.dof > 0:
        return float(np.sqrt(spread.ss / spread.dof))
    tails = [np.asarray(y, float)[int(len(y) * (1 - TAIL_FRACTION)) :] for y in ys]
    dev = np.concatenate([t - np.median(t) for t in tails if t.size]) if tails else np.zeros(0)
    return float(MAD_TO_SIGMA * np.median(np.abs(dev))) if dev.size else 0.0


def sigma_bound(ys: Sequence[np.ndarray], band: Band, spread: Spread | None = None) -> float:
    """An upper confidence limit (one-sided :data:`SIGMA_MISS`) of the noise level (:func:`noise_level`).

    From repeats, the chi-square limit ``sqrt(ss / chi2_ppf(SIGMA_MISS, dof))`` (exact for white
    Gaussian noise).  Without, the tails' median absolute deviation of ``m`` samples plus
    :data:`SIGMA_Z` standard errors, ``1 / sqrt(2 MAD_EFFICIENCY m)`` relative.  The safeguard's
    brackets use this limit so that an estimate that came out low does not make them too narrow.

    Parameters
    ----------
    ys : sequence of ndarray
        Measured outputs (read only when ``spread`` has no degrees of freedom).
    band : Band
        The band.
    spread : Spread, optional
        The seeks' scatter about their designs' means.

    Returns
    -------
    float
    """
    if spread is not None and spread.dof > 0:
        return float(np.sqrt(spread.ss / chi2.ppf(SIGMA_MISS, spread.dof)))
    m = sum(len(y) - int(len(y) * (1 - TAIL_FRACTION)) for y in ys)
    if m == 0:
        return 0.0
    return noise_level(ys, band) * (1.0 + SIGMA_Z / float(np.sqrt(2.0 * MAD_EFFICIENCY * m)))


def noise_threshold(window: int, looks: int = 1, alpha: float = FALSE_ALARM) -> float:
    """``z``: ``window`` samples of white Gaussian noise, read at ``looks`` sizes, leave ``+-z sigma`` w.p. ``alpha``.

    Parameters
    ----------
    window : int
        Samples per seek.
    looks : int
        How many averages of the same seeks are read (Bonferroni over them too).
    alpha : float
        The probability (:data:`FALSE_ALARM` for one seek, :data:`BRACKET_MISS` for a bracket).

    Returns
    -------
    float
    """
    n = max(int(window), 1) * max(int(looks), 1)
    return float(NormalDist().inv_cdf(1.0 - alpha / (2.0 * n)))


def _settle(y: np.ndarray, band: Band, slack: float) -> int:
    """The first sample from which ``y`` stays in the band widened by ``slack`` (narrowed, for a negative one)."""
    lo, hi = band.target - band.below - slack, band.target + band.above + slack
    if lo > hi:  # narrowed to nothing: nothing is proved inside
        return int(y.size)
    out = np.flatnonzero((y < lo) | (y > hi))
    return 0 if out.size == 0 else int(out[-1]) + 1


def score(y: np.ndarray, band: Band, sigma: float) -> int:
    """The measured settle sample on the band widened by ``z sigma``: what the noise cannot explain.

    Parameters
    ----------
    y : ndarray
        One measured seek.
    band : Band
        The band.
    sigma : float
        The noise level (:func:`noise_level`).

    Returns
    -------
    int
        The first sample from which every later one lies in the widened band (``len(y)`` if the
        last does not).
    """
    y = np.asarray(y, float)
    return _settle(y, band, noise_threshold(y.size) * max(float(sigma), 0.0))


@dataclass(frozen=True, eq=False)
class Evidence:
    """The seeks of one design, averaged: its bracket on the true settle (see the module).

    Held as running sums, so a seek costs one pass over its samples however many came before
    (a design may be sought :data:`MAX_LOOKS` times).  Build it with :meth:`of` or :meth:`add`.

    Attributes
    ----------
    n : int
        Seeks held, at most :data:`MAX_LOOKS`.
    total : ndarray or None
        Their sum, sample by sample.
    ss : float
        Their squared deviations from their mean, summed (Welford's update): the noise they show.
    snapshot : ndarray or None
        The mean of the first :attr:`used` seeks (what :meth:`bounds` reads).
    """

    n: int = 0
    total: np.ndarray | None = field(default=None, repr=False)
    ss: float = 0.0
    snapshot: np.ndarray | None = field(default=None, repr=False)

    @classmethod
    def of(cls, ys: Sequence[np.ndarray]) -> Evidence:
        """The evidence of these seeks (the first :data:`MAX_LOOKS`)."""
        out = cls()
        for y in ys:
            out = out.add(y)
        return out

    def add(self, y: np.ndarray) -> Evidence:
        """This evidence with one more seek (unchanged once it holds :data:`MAX_LOOKS`)."""
        if self.full:
            return self
        y = np.asarray(y, float)
        if self.total is None:
            return Evidence(1, y.copy(), 0.0, y.copy())
        if y.shape != self.total.shape:
            raise ValueError(f"a seek of {y.size} samples added to seeks of {self.total.size}")
        n = self.n + 1
        dev = y - self.total / self.n
        total = self.total + y
        snapshot = total / n if n in _LOOK_SET else self.snapshot
        return Evidence(n, total, self.ss + float(dev @ dev) * (n - 1) / n, snapshot)

    @property
    def full(self) -> bool:
        """Whether it holds :data:`MAX_LOOKS` seeks (more would not be averaged)."""
        return self.n >= MAX_LOOKS

    @property
    def used(self) -> int:
        """Seeks averaged: the largest of :data:`LOOK_SIZES` up to :attr:`n` (the sizes the Bonferroni count covers)."""
        return look_at_most(self.n)

    @property
    def window(self) -> int:
        """Samples per seek (0 before the first)."""
        return 0 if self.total is None else int(self.total.size)

    @property
    def spread(self) -> Spread:
        """Its seeks' scatter about their mean (``(n - 1) N`` degrees of freedom)."""
        return Spread(self.ss, max(self.n - 1, 0) * self.window)

    def bounds(self, band: Band, sigma: float) -> tuple[int, int]:
        """``(lower, upper)`` on the true settle: the average's settles on the widened and the narrowed band.

        Parameters
        ----------
        band : Band
            The band.
        sigma : float
            The noise level (an upper limit: :func:`sigma_bound`).

        Returns
        -------
        tuple of int
            Samples; ``upper`` is the window's length when the average does not stay in the narrowed
            band to its end (nothing is proved).
        """
        if self.snapshot is None:
            raise ValueError("no seeks: nothing to bound")
        slack = self.slack(sigma)
        return _settle(self.snapshot, band, slack), _settle(self.snapshot, band, -slack)

    def slack(self, sigma: float, n: int | None = None) -> float:
        """The bracket's half-width in output units: ``z sigma / sqrt(n)``, ``n`` :attr:`used` by default."""
        n = self.used if n is None else n
        return noise_threshold(self.window, LOOKS, BRACKET_MISS) * max(float(sigma), 0.0) / float(np.sqrt(max(n, 1)))


def decide(trial: Evidence, accepted: Evidence, band: Band, sigma: float, *, refine_ties: bool = False) -> Decision:
    """The safeguard's verdict on an update from the two designs' seeks (see the module).

    Parameters
    ----------
    trial : Evidence
        The update's seeks.
    accepted : Evidence
        The accepted design's seeks.
    band : Band
        The band.
    sigma : float
        The noise level's upper limit (:func:`sigma_bound`).
    refine_ties : bool
        When the update's lower bound equals the accepted design's upper bound (:func:`tied`: it
        cannot be better at the samples, but may be as good), seek it again rather than revert.  The
        loop sets it when the law's model prefers the update for every instant (what the samples
        cannot see, :meth:`~optseek.adapt.AdaptLaw.prefers`); ``keep`` still needs the proof.

    Returns
    -------
    {"keep", "revert", "repeat_trial", "repeat_accepted"}
        ``keep`` only when the update is proved no worse; a repeat of the design with fewer seeks
        while the brackets overlap and either can still grow.
    """
    lo_t, hi_t = trial.bounds(band, sigma)
    lo_a, hi_a = accepted.bounds(band, sigma)
    if _proved(trial, (lo_t, hi_t), (lo_a, hi_a)):
        return "keep"
    if trial.full and accepted.full:
        return "revert"
    if lo_t > hi_a or (lo_t == hi_a and not refine_ties):
        return "revert"
    if accepted.full or (not trial.full and trial.n <= accepted.n):
        return "repeat_trial"
    return "repeat_accepted"


def tied(trial: Evidence, accepted: Evidence, band: Band, sigma: float) -> bool:
    """Whether the samples cannot tell the update from the accepted design yet, though it cannot be better there.

    The update is not proved no worse, its lower bound equals the accepted design's upper bound, and
    not both have their full :data:`MAX_LOOKS` seeks: :func:`decide` reverts it unless told to
    ``refine_ties``.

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
    bool
    """
    if trial.full and accepted.full:
        return False
    lo_t, hi_t = trial.bounds(band, sigma)
    lo_a, hi_a = accepted.bounds(band, sigma)
    return not _proved(trial, (lo_t, hi_t), (lo_a, hi_a)) and lo_t == hi_a  # a proved update is kept: no tie


def _proved(trial: Evidence, bounds: tuple[int, int], accepted: tuple[int, int]) -> bool:
    """The update is proved no worse: its upper bound inside the window and no later than the accepted's lower.

    An update not seen to settle inside the window is never proved (what follows the window is unseen).
    """
    hi_t, lo_a = bounds[1], accepted[0]
    return hi_t < trial.window and hi_t <= lo_a


@dataclass(frozen=True, eq=False)
class Look:
    """What one seek shows: its settles on the noise-widened and on the real band.

    Attributes
    ----------
    score : int
        Its settle on the noise-widened band (:func:`score`).
    raw : int
        Its settle on the real band.
    error : ndarray
        Its measured error ``y - target``.
    """

    score: int
    raw: int
    error: np.ndarray = field(repr=False)


def look(y: np.ndarray, band: Band, sigma: float) -> Look:
    """One measured seek's settles (what the run reports per seek).

    Parameters
    ----------
    y : ndarray
        The measured output.
    band : Band
        The band.
    sigma : float
        The noise level (:func:`noise_level`).

    Returns
    -------
    Look
    """
    y = np.asarray(y, float)
    return Look(score(y, band, sigma), measured_ks(y, band), y - band.target)
