"""What an adaptation law hands a drive: an input sequence, or a filter ``V`` and a trajectory ``y_d``.

Both give the loop input ``r`` of one seek (:meth:`~InputSequence.sequence`) and are evaluated
on a closed loop by the core metric, tail certificate included (:meth:`~InputSequence.seek_on`):
that is how a drive's *true* settle time is measured, noise-free.  ``to_dict()`` holds what
anyone needs to re-simulate it: ``r`` and ``r_ss`` for a sequence, ``num``, ``den``, ``kp`` and
``d`` for a filter.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np

from ..errors import InputError, SettleError
from ..inverses.base import Inverse, sequence_input
from ..settle import Band
from ..simulation import SeekResult, simulate
from ..systems import System
from ..trajectories import Trajectory, bang_bang

__all__ = ["Feedforward", "FilterInput", "InputSequence", "true_ks", "true_ks_between"]


def _step(band: Band) -> Trajectory:
    return Trajectory(np.array([0.0, band.target]))


def _from_first_change(r: np.ndarray) -> np.ndarray:
    """``r`` from its first non-zero sample: a seek's sample 0 is the first change of the loop input."""
    nz = np.flatnonzero(r)
    return r[int(nz[0]) :] if nz.size else r


@dataclass(frozen=True, eq=False)
class InputSequence:
    """An open-loop input: ``r`` from the seek's first sample, then ``r_ss`` for ever.

    Attributes
    ----------
    r : ndarray
        The free samples.
    r_ss : float
        The input after them (``1 / H(1)`` of the model it was designed on).
    """

    r: np.ndarray
    r_ss: float

    def __post_init__(self) -> None:
        r = np.asarray(self.r, dtype=float).ravel()
        if r.size == 0 or not np.all(np.isfinite(r)) or not np.isfinite(self.r_ss):
            raise InputError("an input sequence needs at least one sample, every sample and r_ss finite")
        object.__setattr__(self, "r", r)
        object.__setattr__(self, "r_ss", float(self.r_ss))

    @property
    def kind(self) -> str:
        """``"sequence"``."""
        return "sequence"

    def sequence(self, length: int) -> np.ndarray:
        """The loop input on ``length`` samples from its first change (``r``, then ``r_ss``).

        Parameters
        ----------
        length : int
            Samples wanted (at least ``r.size``).

        Returns
        -------
        ndarray
        """
        if length < self.r.size:
            raise InputError(f"a seek of {length} samples cannot hold an input of {self.r.size}; use a longer window")
        r = _from_first_change(np.concatenate([self.r, np.full(length - self.r.size + 1, self.r_ss)]))
        return r[:length]

    def seek_on(self, system: System, band: Band, *, max_window: int | None = None, plant: Any = None) -> SeekResult:
        """The noise-free seek on ``system``, its settle time proved by the tail certificate.

        Parameters
        ----------
        system : System
            The closed loop.
        band : Band
            The settle band.
        max_window : int, optional
            Longest window for the proof.
        plant : Member or SampledLoop, optional
            What carries ``system``'s continuous plant: the seek's ``between`` is then proved for every instant.

        Returns
        -------
        SeekResult
        """
        inv = sequence_input(system, self.r, r_final=self.r_ss, name="adapted")
        target = system if plant is None else plant
        return simulate(target, inv, _step(band), band=band, max_window=max_window, intersample=plant is not None)

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": "sequence", "r": [...], "r_ss": ...}``."""
        return {"kind": "sequence", "r": [float(x) for x in self.r], "r_ss": self.r_ss}


@dataclass(frozen=True, eq=False)
class FilterInput:
    """A dynamic inverse ``V`` driven by the bang-bang trajectory of duration ``2 d`` (paper Fig. 3).

    Attributes
    ----------
    inverse : Inverse
        The filter (its ``num``, ``den`` and preactuation ``kp``).
    d : int
        The trajectory's half-duration (:func:`optseek.bang_bang`).
    """

    inverse: Inverse
    d: int

    @property
    def kind(self) -> str:
        """``"filter"``."""
        return "filter"

    def sequence(self, length: int) -> np.ndarray:
        """The loop input on ``length`` samples from its first change (``k = -kp`` or later).

        Parameters
        ----------
        length : int
            Samples wanted.

        Returns
        -------
        ndarray
        """
        inp = self.inverse.apply(bang_bang(self.d), length + 2 * self.d + 2, route="tf")
        return _from_first_change(np.asarray(inp.r, dtype=float))[:length]

    def seek_on(self, system: System, band: Band, *, max_window: int | None = None, plant: Any = None) -> SeekResult:
        """The noise-free seek on ``system`` (the filter was designed on another model), tail proved.

        Parameters
        ----------
        system : System
            The closed loop.
        band : Band
            The settle band.
        max_window : int, optional
            Longest window for the proof.
        plant : Member or SampledLoop, optional
            What carries ``system``'s continuous plant: the seek's ``between`` is then proved for every instant.

        Returns
        -------
        SeekResult
        """
        yd = bang_bang(self.d, final=band.target)
        target = system if plant is None else plant
        return simulate(
            target, self.inverse, yd, band=band, max_window=max_window, allow_mismatch=True,
            intersample=plant is not None,
        )  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": "filter", "num": [...], "den": [...], "kp": ..., "d": ...}``."""
        inv = self.inverse
        return {
            "kind": "filter",
            "method": inv.name,
            "num": [float(x) for x in inv.num],
            "den": [float(x) for x in inv.den],
            "kp": int(inv.kp or 0),
            "d": int(self.d),
        }


#: What a law gives a drive.
Feedforward: TypeAlias = InputSequence | FilterInput


def true_ks(ff: Feedforward, system: System, band: Band, *, max_window: int | None = None) -> int | None:
    """The settle time of ``ff`` on ``system`` by the core metric (``None`` if it never provably settles).

    Parameters
    ----------
    ff : InputSequence or FilterInput
        The feedforward.
    system : System
        The true closed loop.
    band : Band
        The settle band.
    max_window : int, optional
        Longest window for the tail proof.

    Returns
    -------
    int or None
    """
    if not system.is_stable:
        return None
    try:
        return int(ff.seek_on(system, band, max_window=max_window).ks)
    except SettleError:
        return None


def true_ks_between(ff: Feedforward, member: Any, band: Band, *, max_window: int | None = None) -> int | None:
    """The settle time of ``ff`` for every instant on a drive that carries its continuous plant (else ``None``).

    Parameters
    ----------
    ff : InputSequence or FilterInput
        The feedforward.
    member : Member
        The drive (its ``system`` and ``sampled``).
    band : Band
        The settle band.
    max_window : int, optional
        Longest window for the tail proof.

    Returns
    -------
    int or None
        ``None`` without a continuous plant, or when it never provably settles.
    """
    if member is None or getattr(member, "sampled", None) is None or not member.system.is_stable:
        return None
    try:
        return int(ff.seek_on(member.system, band, max_window=max_window, plant=member).between.ks)
    except SettleError:
        return None
