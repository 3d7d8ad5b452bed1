"""A simulated drive: one member of a population, hidden from the law, seen only through noisy seeks.

A :class:`Drive` holds its true closed loop and answers :meth:`Drive.seek` with the measured
output of one seek: the true output, plus white measurement noise (``noise`` times the step)
and, optionally, repeatable runout at the spindle frequency and its harmonics.  The runout is an
output disturbance of the track, so the loop rejects it as any disturbance: what reaches the
measured position is the disturbance filtered by the sensitivity ``S = 1 - H_CL`` (unity
feedback), at a phase set by the angle at which the seek starts (drawn per seek).

Seek ``j`` draws its noise from ``SeedSequence(seed, spawn_key=(j,))`` alone, so a drive's data
are the same on any machine and in any order.  The true settle time (:meth:`Drive.true_ks`) is
the core metric on the noise-free output, with the tail certificate; the measured one
(:func:`measured_ks`) is what the paper's experiments record per seek (Fig. 18) and average.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..checks import is_int, is_real
from ..errors import InputError, LimitError, UnstableSystemError
from ..lti import filter_tf
from ..population import Member, NominalLike, Population
from ..settle import Band
from ..systems import System
from .feedforward import Feedforward, true_ks

__all__ = ["DEFAULT_WINDOW", "MAX_SEEK_WINDOW", "MIN_SEEK_WINDOW", "Drive", "Runout", "drives_of", "measured_ks"]

#: Samples measured per seek unless the drive says otherwise (the settle programs' horizon M = 100
#: plus room for the tail to show).
DEFAULT_WINDOW = 200
#: Longest seek window accepted.
MAX_SEEK_WINDOW = 100_000
#: Fewest samples a seek may measure (the noise estimate reads its last quarter).
MIN_SEEK_WINDOW = 16


def _fraction(name: str, v: Any, high: float) -> float:
    if not is_real(v) or not np.isfinite(v) or not 0 <= v <= high:
        raise InputError(f"{name} must be a number in [0, {high:g}] (a fraction of the step), got {v!r}")
    return float(v)


@dataclass(frozen=True)
class Runout:
    """Repeatable runout: ``amplitude / h`` at the ``h``-th spindle harmonic, ``h = 1 .. harmonics``.

    Attributes
    ----------
    amplitude : float
        The fundamental's amplitude, a fraction of the step (before the loop rejects it).
    spindle_hz : float
        The spindle frequency (7200 rpm: 120 Hz).
    harmonics : int
        How many harmonics.
    """

    amplitude: float = 0.0
    spindle_hz: float = 120.0
    harmonics: int = 3

    def __post_init__(self) -> None:
        _fraction("runout", self.amplitude, 1.0)
        if not is_real(self.spindle_hz) or not np.isfinite(self.spindle_hz) or self.spindle_hz <= 0:
            raise InputError(f"spindle_hz must be a positive frequency, got {self.spindle_hz!r}")
        if not is_int(self.harmonics) or not 1 <= self.harmonics <= 20:
            raise InputError(f"harmonics must be an integer in 1 .. 20, got {self.harmonics!r}")

    def output(self, system: System, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` samples of runout as measured at the output of the closed loop ``system``."""
        if self.amplitude == 0.0:
            return np.zeros(n)
        k = np.arange(n)
        out = np.zeros(n)
        for h in range(1, self.harmonics + 1):
            w = 2 * np.pi * h * self.spindle_hz * system.dt
            if w >= np.pi:  # above Nyquist: not seen at this sample rate
                break
            z = np.exp(1j * w)
            S = 1.0 - np.polyval(system.num, z) / np.polyval(system.den, z)
            out += self.amplitude / h * abs(S) * np.sin(w * k + rng.uniform(0, 2 * np.pi) + np.angle(S))
        return out


class Drive:
    """A drive with a hidden closed loop, measured through noisy seeks.

    Parameters
    ----------
    system : System
        Its true closed loop (the law never reads it; evaluation does).
    band : Band
        The settle band (its ``target`` is the step).
    noise : float
        The measurement noise's standard deviation, a fraction of the step (white, Gaussian).
    runout : Runout or float, optional
        Repeatable runout (a float is its fundamental's amplitude).
    seed : int
        The noise's seed.
    window : int
        Samples measured per seek.
    member : Member, optional
        The population member it is (for its index and parameters).

    Examples
    --------
    >>> import optseek
    >>> from optseek.adapt import Drive, InputSequence
    >>> pb = optseek.load_problem("stw")
    >>> drive = Drive(optseek.population.loop_gain(pb.system, 1.1), pb.band, noise=0.01, seed=3)
    >>> drive.seek(InputSequence([1.0], 1.0)).shape
    (200,)
    """

    def __init__(
        self,
        system: System,
        band: Band,
        *,
        noise: float = 0.01,
        runout: Runout | float | None = None,
        seed: int = 0,
        window: int = DEFAULT_WINDOW,
        member: Member | None = None,
    ) -> None:
        if not isinstance(system, System):
            raise InputError(f"a drive's loop must be an optseek System, got {type(system).__name__}")
        if not isinstance(band, Band):
            raise InputError(f"a drive's band must be an optseek Band, got {type(band).__name__}")
        if not system.is_stable:  # its seeks diverge: there is no settle time to adapt
            rho = float(np.max(np.abs(system.poles)))
            raise UnstableSystemError(
                f"a drive's closed loop must be stable (pole radius {rho:.4g} >= 1): its seeks diverge and no "
                "feedforward settles it; stabilise the loop (the compensator) first"
            )
        self.noise = _fraction("noise", noise, 1.0)
        self.runout = runout if isinstance(runout, Runout) else Runout(0.0 if runout is None else runout)
        if not is_int(seed) or seed < 0:
            raise InputError(f"a drive's seed must be a non-negative integer, got {seed!r}")
        if not is_int(window) or not MIN_SEEK_WINDOW <= window <= MAX_SEEK_WINDOW:
            raise LimitError(
                f"a seek window must be an integer in {MIN_SEEK_WINDOW} .. {MAX_SEEK_WINDOW}, got {window!r}"
            )
        self._system = system
        self.band = band
        self.seed = int(seed)
        self.window = int(window)
        self.member = member
        #: Seeks performed so far.
        self.count = 0

    @classmethod
    def of(
        cls,
        population: Population,
        nominal: NominalLike,
        i: int,
        *,
        band: Band,
        noise: float = 0.01,
        runout: Runout | float | None = None,
        seed: int = 0,
        window: int = DEFAULT_WINDOW,
    ) -> Drive:
        """Member ``i`` of ``population`` as a drive; its noise seed is spawned from ``(seed, i)``.

        Parameters
        ----------
        population : Population
            The population.
        nominal : Problem or System
            Its nominal.
        i : int
            The member.
        band : Band
            The settle band.
        noise, runout, seed, window
            As for :class:`Drive`.

        Returns
        -------
        Drive
        """
        if not is_int(seed) or seed < 0:
            raise InputError(f"a drive's seed must be a non-negative integer, got {seed!r}")
        m = population.member(nominal, i)
        entropy = int(np.random.SeedSequence(seed, spawn_key=(int(i),)).generate_state(1)[0])
        return cls(m.system, band, noise=noise, runout=runout, seed=entropy, window=window, member=m)

    @property
    def truth(self) -> System:
        """The true closed loop: for evaluation and tests only, never for a law."""
        return self._system

    def seek(self, ff: Feedforward) -> np.ndarray:
        """One seek with the feedforward ``ff``: the measured output on ``window`` samples from its start.

        Parameters
        ----------
        ff : InputSequence or FilterInput
            The feedforward.

        Returns
        -------
        ndarray
            ``y`` measured (true output + noise + runout), sample 0 the first change of ``r``.
        """
        r = ff.sequence(self.window)
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(self.count,)))
        self.count += 1
        y = filter_tf(self._system.num, self._system.den, r)
        step = abs(self.band.target)
        return y + step * (
            self.noise * rng.standard_normal(self.window) + self.runout.output(self._system, self.window, rng)
        )

    def true_ks(self, ff: Feedforward) -> int | None:
        """The true settle time of ``ff`` on this drive (noise-free, tail proved); ``None`` if it never settles."""
        return true_ks(ff, self._system, self.band)


def measured_ks(y: np.ndarray, band: Band) -> int:
    """The settle sample of one measured seek, as a drive's firmware records it (noise and all).

    The first sample from which every later measured sample lies in ``band``; ``len(y)`` when the
    last one does not.

    Parameters
    ----------
    y : ndarray
        The measured output.
    band : Band
        The band.

    Returns
    -------
    int
    """
    out = np.flatnonzero(~band.inside(np.asarray(y, dtype=float)))
    return 0 if out.size == 0 else int(out[-1]) + 1


def drives_of(
    population: Population,
    nominal: NominalLike,
    indices: range | list[int],
    *,
    band: Band,
    noise: float = 0.01,
    runout: Runout | float | None = None,
    seed: int = 0,
    window: int = DEFAULT_WINDOW,
) -> list[Drive]:
    """The drives of ``population`` at ``indices`` (:meth:`Drive.of` each).

    Parameters
    ----------
    population : Population
        The population.
    nominal : Problem or System
        Its nominal.
    indices : range or list of int
        The members.
    band : Band
        The settle band.
    noise, runout, seed, window
        As for :class:`Drive`.

    Returns
    -------
    list of Drive
    """
    kw = {"band": band, "noise": noise, "runout": runout, "seed": seed, "window": window}
    return [Drive.of(population, nominal, i, **kw) for i in indices]  # type: ignore[arg-type]
