"""Desired-output trajectories ``y_d`` (paper Section II-B, eqs. 1-4).

A :class:`Trajectory` is a rest-to-rest motion given by its samples
``y_d(0), ..., y_d(K)``; it holds ``y_d(K)`` for every ``k > K``.  The time
origin is the sample *before* the motion starts, so ``y_d(0) = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import is_int, is_real
from .errors import LimitError, TrajectoryError
from .settle import Band, first_change, settle_sample

__all__ = ["MAX_D", "Trajectory", "bang_bang", "bang_bang_family", "trajectory_settle"]

#: Largest bang-bang half-duration d accepted (seeks of up to 2 * MAX_D samples).
MAX_D = 10_000


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A rest-to-rest desired output.

    Attributes
    ----------
    samples : ndarray
        ``y_d(0..K)``; ``samples[0]`` is 0 (at rest) and the motion holds
        ``samples[-1]`` afterwards.
    name : str
        Label for reports.
    d : int or None
        The bang-bang parameter when made by :func:`bang_bang`.
    """

    samples: np.ndarray
    name: str = ""
    d: int | None = None

    def __post_init__(self) -> None:
        s = np.asarray(self.samples, dtype=float).ravel()
        if s.size < 2:
            raise TrajectoryError("a trajectory needs at least two samples: y_d(0) = 0 and a final value")
        if not np.all(np.isfinite(s)):
            raise TrajectoryError("trajectory samples must be finite")
        if s[0] != 0.0:
            raise TrajectoryError(f"a seek starts at rest: y_d(0) must be 0, got {s[0]!r}; prepend a zero sample")
        object.__setattr__(self, "samples", s)

    @property
    def final(self) -> float:
        """The set-point ``y_d(k)`` for ``k >= K``."""
        return float(self.samples[-1])

    @property
    def last_change(self) -> int:
        """The index ``K`` from which ``y_d`` is constant."""
        diff = np.nonzero(self.samples != self.final)[0]
        return int(diff[-1] + 1) if diff.size else 0

    def padded(self, length: int) -> np.ndarray:
        """``y_d(0..length-1)``, holding the final value past ``K``."""
        if length <= self.samples.size:
            return self.samples[:length].copy()
        return np.concatenate([self.samples, np.full(length - self.samples.size, self.final)])


def bang_bang(d: int, *, final: float = 1.0) -> Trajectory:
    """The double-integrated bang-bang acceleration pulse of eqs. (1)-(4).

    ``Y_D(z) = (z+1)/(2 d^2 (z-1)) * (sum_{i<d} z^i)^2 / z^(2d-1)``: the
    motion lasts ``2d`` samples and reaches ``final`` at ``k = 2d``.

    Parameters
    ----------
    d : int
        Half the duration in samples (``d >= 1``).
    final : float
        The set-point (one track by default).

    Returns
    -------
    Trajectory
        The ``2d + 1`` samples from rest to ``final`` (constant after them).

    Raises
    ------
    TrajectoryError
        For ``d`` that is not a positive integer, or ``final`` that is not finite.
    LimitError
        For ``d`` above :data:`MAX_D`.

    Examples
    --------
    >>> import optseek
    >>> optseek.bang_bang(2).samples.tolist()
    [0.0, 0.125, 0.5, 0.875, 1.0]
    """
    if not is_int(d) or d < 1:
        raise TrajectoryError(f"d must be a positive integer number of samples, got {d!r}")
    if d > MAX_D:
        raise LimitError(f"d = {d} exceeds the cap {MAX_D} (a seek of {2 * d} samples); lower --d")
    if not is_real(final) or not np.isfinite(final):
        raise TrajectoryError(f"the set-point final must be a finite number, got {final!r}")
    d = int(d)
    # Coefficients of (z+1)(sum z^i)^2: a length-2d sequence summing to 2 d^2.
    c = np.convolve([1.0, 1.0], np.convolve(np.ones(d), np.ones(d)))
    yd = np.concatenate([[0.0], np.cumsum(c)]) / (2.0 * d * d)
    yd[-1] = 1.0  # exact: the cumulative sum is 2 d^2 / 2 d^2
    return Trajectory(final * yd, name=f"bang-bang d={d}", d=d)


def bang_bang_family(d_range: tuple[int, int] | range, *, final: float = 1.0) -> list[Trajectory]:
    """:func:`bang_bang` for every ``d`` in an inclusive range ``(d_min, d_max)`` or a ``range`` (eqs. 1-4).

    Parameters
    ----------
    d_range : tuple of int or range
        ``(d_min, d_max)``, both included, or a ``range`` of ``d``.
    final : float
        The set-point.

    Returns
    -------
    list of Trajectory
        One trajectory per ``d``, in order.

    Raises
    ------
    TrajectoryError
        For a range that is empty or not of positive integers.

    Examples
    --------
    >>> import optseek
    >>> [len(t.samples) for t in optseek.bang_bang_family((1, 3))]
    [3, 5, 7]
    """
    ds = range(d_range[0], d_range[1] + 1) if isinstance(d_range, tuple) else d_range
    if len(ds) > MAX_D:
        raise LimitError(f"a family of {len(ds)} trajectories exceeds the cap {MAX_D}; narrow d_range")
    return [bang_bang(d, final=final) for d in ds]


def trajectory_settle(yd: Trajectory, band: Band) -> int:
    """``t_d`` in samples: ``y_d``'s own settle time by the band rule of Section II-A.

    Counted, like ``k_s``, from ``y_d``'s first change to the first sample
    from which it stays in ``band`` (it is constant after ``K``, so the
    finite samples decide).

    Parameters
    ----------
    yd : Trajectory
        The desired output.
    band : Band
        The settle band.

    Returns
    -------
    int
        The samples from the first change until ``y_d`` stays in the band.

    Examples
    --------
    >>> import optseek
    >>> optseek.trajectory_settle(optseek.bang_bang(3), optseek.Band.fraction(0.05))
    5
    """
    s = yd.samples
    k0 = first_change(s)
    if k0 is None:
        raise TrajectoryError("the trajectory never moves")
    if band.margin(yd.final) < 0:
        raise TrajectoryError(f"the trajectory ends at {yd.final}, outside the band")
    return settle_sample(s, band) - k0
