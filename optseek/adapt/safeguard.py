"""The safeguard every law runs under: an update that makes the measured settle worse is reverted.

A drive sees its own settle time only through noise, so the safeguard compares *measured*
settle samples on a band widened by what the noise explains: a sample counts as outside when it
leaves the band by more than ``z sigma``, with ``sigma`` estimated by the law from the seeks'
tails (the samples where the output rests, :func:`noise_level`) and ``z`` the two-sided
quantile at which a window of ``N`` samples of pure noise crosses with probability
:data:`FALSE_ALARM` (Bonferroni: ``z = Phi^-1(1 - alpha / 2N)``, 4.06 for ``N = 200``).  An
update is kept when its measured settle on that band is no later than that of the design it
would replace, *and* its measured settle on the real band is no later than the worst the
accepted design has shown there, *and* its mean squared error over the tail is not significantly
larger (:func:`no_worse`).  The second test matters at low noise: an
update that leaves the band by less than ``z sigma`` for a few samples (a systematic excursion,
which repeats seek after seek) passes the widened band but not the real one; at high noise the
real band's settle is near the window's end for every design and the test is void, never a coin toss.  So the
accepted design's measured settle never grows: a law never leaves a drive worse than its
starting design by more than the noise allows.  The tail energy catches what single samples
cannot at high noise: a slow drift a few percent outside the band (an ILC learning the noise).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from statistics import NormalDist

import numpy as np

from ..settle import Band
from .drive import measured_ks

__all__ = [
    "ENERGY_Z",
    "FALSE_ALARM",
    "NEAR_MIN",
    "TAIL_FRACTION",
    "Look",
    "look",
    "no_worse",
    "noise_level",
    "noise_threshold",
    "score",
    "tail_energy",
]

#: Probability that noise alone puts one sample of a window outside the widened band.
FALSE_ALARM = 0.01
#: The last fraction of each seek's window taken as at rest, for the noise estimate.
TAIL_FRACTION = 0.25
#: Standard errors by which an update's tail energy may exceed the accepted design's (one-sided 1 % over two stretches).
ENERGY_Z = 2.58
#: The near stretch after the accepted design's settle ``k`` is ``max(NEAR_MIN, k)`` samples long.
NEAR_MIN = 10
#: sigma from the median absolute deviation of Gaussian data.
MAD_TO_SIGMA = 1.4826


def noise_level(ys: Sequence[np.ndarray], band: Band) -> float:
    """The measurement noise's standard deviation, from the seeks' tails (robust: median absolute deviation).

    Parameters
    ----------
    ys : sequence of ndarray
        Measured outputs.
    band : Band
        The band (its target is where the output rests).

    Returns
    -------
    float
        In output units.
    """
    tails = [np.asarray(y, float)[int(len(y) * (1 - TAIL_FRACTION)) :] for y in ys]
    dev = np.concatenate([t - np.median(t) for t in tails if t.size]) if tails else np.zeros(0)
    return float(MAD_TO_SIGMA * np.median(np.abs(dev))) if dev.size else 0.0


def noise_threshold(window: int) -> float:
    """``z``: ``window`` samples of white Gaussian noise leave ``+-z sigma`` with probability :data:`FALSE_ALARM`.

    Parameters
    ----------
    window : int
        Samples per seek.

    Returns
    -------
    float
    """
    return float(NormalDist().inv_cdf(1.0 - FALSE_ALARM / (2.0 * max(int(window), 1))))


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
    slack = noise_threshold(y.size) * max(float(sigma), 0.0)
    out = np.flatnonzero((y < band.target - band.below - slack) | (y > band.target + band.above + slack))
    return 0 if out.size == 0 else int(out[-1]) + 1


def tail_energy(e: np.ndarray, k: int) -> tuple[float, float]:
    """The mean of ``e^2`` from sample ``k`` on, and its standard error (from the samples' own spread).

    Parameters
    ----------
    e : ndarray
        One seek's measured error ``y - target``.
    k : int
        The first sample counted.

    Returns
    -------
    tuple of float
        ``(mean, standard error)``.
    """
    t = np.asarray(e, float)[min(max(int(k), 0), len(e) - 1) :] ** 2
    return float(np.mean(t)), float(np.std(t) / np.sqrt(t.size))


def no_worse(trial: Look, accepted: Sequence[Look]) -> bool:
    """The safeguard's verdict on an update: keep it unless its seek shows it worse than the accepted design.

    All of these must hold:

    * its settle on the noise-widened band (:func:`score`) is no later than the accepted design's
      worst;
    * its settle on the real band is no later than the accepted design's worst, when the accepted
      design is seen to settle on it before the last :data:`TAIL_FRACTION` of the window (void at
      high noise, where every seek leaves the real band to the end);
    * its mean squared error after the accepted design's settle is not larger than the accepted
      design's by more than :data:`ENERGY_Z` standard errors, just after the settle and to the
      window's end: a slow drift a few percent out of the band, which no single sample shows
      through the noise, shows in the mean over the tail; and when the settles tie, not larger
      at all just after the settle.

    Parameters
    ----------
    trial : Look
        The update's seek.
    accepted : sequence of Look
        The accepted design's seeks.

    Returns
    -------
    bool
    """
    k = max(a.score for a in accepted)
    raw = max(a.raw for a in accepted)
    # The real band speaks only when the accepted design is seen to settle on it before the tail;
    # otherwise the noise leaves it to the end of every seek and comparing would toss a coin.
    informative = raw <= (1.0 - TAIL_FRACTION) * trial.error.size
    if trial.score > k or (informative and trial.raw > raw):
        return False
    # The energy on two stretches: just after the settle, where a later settle shows, and to the
    # window's end, where a slow drift shows (ENERGY_Z is one-sided 1 % over the two).
    tie = trial.score == k and not (informative and trial.raw < raw)
    for stop in (min(trial.error.size, k + max(NEAR_MIN, k)), trial.error.size):
        m_t, se_t = tail_energy(trial.error[:stop], k)
        acc = [tail_energy(a.error[:stop], k) for a in accepted]
        m_a = float(np.mean([a[0] for a in acc]))
        se_a = float(np.sqrt(np.sum([a[1] ** 2 for a in acc]))) / len(acc)
        if m_t > m_a + ENERGY_Z * float(np.hypot(se_t, se_a)):
            return False
        # A tie on the settles must not be worse just after the settle: otherwise a law that
        # learns noise would walk, tie after tie, to a design that settles later.
        if tie and stop < trial.error.size and m_t > m_a:
            return False
    return True


@dataclass(frozen=True, eq=False)
class Look:
    """What one seek shows the safeguard.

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
    """The safeguard's view of one measured seek.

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
