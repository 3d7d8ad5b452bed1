"""The safeguard every law runs under: an update that makes the measured settle worse is reverted.

A drive sees its own settle time only through noise, so the safeguard compares *measured*
settle samples on a band widened by what the noise explains: a sample counts as outside when it
leaves the band by more than ``z sigma``, with ``sigma`` estimated by the law from the seeks'
tails (the samples where the output rests, :func:`noise_level`) and ``z`` the two-sided
quantile at which a window of ``N`` samples of pure noise crosses with probability
:data:`FALSE_ALARM` (Bonferroni: ``z = Phi^-1(1 - alpha / 2N)``, 3.9 for ``N = 200``).  An
update is kept when its measured settle on that band is no later than that of the design it
would replace, *and* its measured settle on the real band is no later than the worst the
accepted design has shown there (:func:`no_worse`).  The second test matters at low noise: an
update that leaves the band by less than ``z sigma`` for a few samples (a systematic excursion,
which repeats seek after seek) passes the widened band but not the real one; at high noise the
real band's settle is the window for every design and the test is void, never blocking.  So the
accepted design's measured settle never grows: a law never leaves a drive worse than its
starting design by more than the noise allows.
"""

from __future__ import annotations

from collections.abc import Sequence
from statistics import NormalDist

import numpy as np

from ..settle import Band

__all__ = ["FALSE_ALARM", "TAIL_FRACTION", "no_worse", "noise_level", "noise_threshold", "score"]

#: Probability that noise alone puts one sample of a window outside the widened band.
FALSE_ALARM = 0.01
#: The last fraction of each seek's window taken as at rest, for the noise estimate.
TAIL_FRACTION = 0.25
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


def no_worse(trial_score: int, trial_raw: int, accepted_score: int, accepted_raw: int) -> bool:
    """The safeguard's verdict: keep an update whose two measured settles are no later than the accepted design's.

    Parameters
    ----------
    trial_score, trial_raw : int
        The update's measured settle on the noise-widened band (:func:`score`) and on the real
        band (:func:`~.drive.measured_ks`).
    accepted_score, accepted_raw : int
        The accepted design's worst of each over its seeks.

    Returns
    -------
    bool
    """
    return trial_score <= accepted_score and trial_raw <= accepted_raw
