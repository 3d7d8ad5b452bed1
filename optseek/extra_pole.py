"""Drives the model does not describe: one more real lag in the loop or after it, an added mode, and a population.

A model of the loop gain alone describes the drives of :class:`~optseek.population.LoopGainPopulation`;
one with an unmodelled first-order lag (an actuator's current loop, a sensor's filter) is outside
its class, whatever its gain.  :class:`ExtraPolePopulation` draws such drives (kind
``"extra_pole"``), for tests and studies of laws on drives the model does not describe.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .checks import is_real
from .errors import InputError
from .population import Member, NominalLike, Population, _range, loop_gain, member_rng
from .systems import System, SystemLike, as_system
from .uncertainty import Parameter, Point, UncertaintySet

__all__ = ["ExtraPolePopulation", "added_resonance", "extra_pole", "series_pole"]


def _lag_pole(which: str, pole: object) -> float:
    """A first-order lag's pole, checked: a real number in ``[0, 1)``."""
    if not is_real(pole) or not 0.0 <= pole < 1.0:  # type: ignore[operator]
        raise InputError(f"the {which} pole must be a real number in [0, 1), got {pole!r}")
    return float(pole)  # type: ignore[arg-type]


def extra_pole(system: SystemLike, pole: float) -> System:
    """The closed loop of a loop with one more real pole at ``pole``, unity DC gain: a drive outside the model class.

    With ``L = H / (1 - H)`` the nominal open loop, the perturbed one is ``L (1 - p) / (z - p)``
    (a first-order lag, e.g. an actuator's current loop the model left out), closed again with unity feedback.

    Parameters
    ----------
    system : System or anything :func:`~optseek.as_system` takes
        The nominal closed loop ``H`` (unity feedback).
    pole : float
        The pole, in ``[0, 1)``.

    Returns
    -------
    System
        ``L' / (1 + L')``; it may be unstable (callers check).

    Raises
    ------
    InputError
        For a pole outside ``[0, 1)``.

    Examples
    --------
    >>> H = System([0.5], [1.0, -0.5], dt=1.0)
    >>> round(extra_pole(H, 0.3).dc_gain, 12)
    1.0
    """
    p = _lag_pole("extra", pole)
    H = as_system(system)
    pad = np.zeros(len(H.den) - len(H.num))
    open_den = np.polymul(H.den - np.concatenate([pad, H.num]), [1.0, -p])
    num = (1.0 - p) * np.asarray(H.num, float)
    den = np.polyadd(open_den, num)
    return System(num, den, H.dt, name=f"{H.name}+pole {p:g}" if H.name else f"pole {p:g}")


def series_pole(system: SystemLike, pole: float) -> System:
    """The closed loop in series with one more real lag ``(1 - p) / (z - p)``, unity DC gain (a sensor's filter).

    Unlike :func:`extra_pole` the lag sits outside the loop, so the loop's own poles stay.

    Parameters
    ----------
    system : System or anything :func:`~optseek.as_system` takes
        The closed loop ``H``.
    pole : float
        The pole, in ``[0, 1)``.

    Returns
    -------
    System
        ``H (1 - p) / (z - p)``.

    Raises
    ------
    InputError
        For a pole outside ``[0, 1)``.

    Examples
    --------
    >>> H = System([0.5], [1.0, -0.5], dt=1.0)
    >>> round(series_pole(H, 0.4).dc_gain, 12)
    1.0
    """
    p = _lag_pole("series", pole)
    H = as_system(system)
    name = f"{H.name}*pole {p:g}" if H.name else f"series pole {p:g}"
    return System(np.polymul(H.num, [1.0 - p]), np.polymul(H.den, [1.0, -p]), H.dt, name=name)


def added_resonance(system: SystemLike, hz: float, zeta: float = 0.02) -> System:
    """The closed loop in series with a lightly damped resonance at ``hz``, unity DC gain (a mode the model lacks).

    The resonance is ``w^2 / (s^2 + 2 zeta w s + w^2)`` mapped by its poles, ``z = exp(s T)``, with
    the numerator that keeps the DC gain 1.

    Parameters
    ----------
    system : System or anything :func:`~optseek.as_system` takes
        The closed loop ``H``.
    hz : float
        The resonance's frequency, below Nyquist.
    zeta : float
        Its damping ratio, in ``(0, 1)``.

    Returns
    -------
    System

    Raises
    ------
    InputError
        For a frequency at or above Nyquist, or a damping outside ``(0, 1)``.

    Examples
    --------
    >>> H = System([0.5], [1.0, -0.5], dt=1e-4)
    >>> round(added_resonance(H, 2000.0).dc_gain, 12)
    1.0
    """
    H = as_system(system)
    if not is_real(hz) or not 0.0 < hz < 0.5 / H.dt:
        raise InputError(f"the resonance must lie in (0, {0.5 / H.dt:g}) Hz, below Nyquist, got {hz!r}")
    if not is_real(zeta) or not 0.0 < zeta < 1.0:
        raise InputError(f"the damping ratio must be in (0, 1), got {zeta!r}")
    w = 2.0 * np.pi * float(hz) * H.dt
    radius = float(np.exp(-zeta * w))
    den = np.array([1.0, -2.0 * radius * np.cos(w * np.sqrt(1.0 - zeta**2)), radius**2])
    name = f"{H.name}*mode {hz:g} Hz" if H.name else f"mode {hz:g} Hz"
    return System(np.polymul(H.num, [float(np.sum(den))]), np.polymul(H.den, den), H.dt, name=name)


@dataclass(frozen=True)
class ExtraPolePopulation(Population):
    """Drives with loop gain ``k`` and one extra real pole ``p``: ``extra_pole(H_k, p)``, both uniform.

    Parameters
    ----------
    count : int
        Members.
    seed : int
        Member ``i`` is drawn from ``member_rng(seed, i)`` alone.
    gain_low, gain_high : float
        The range of ``k``.
    pole_low, pole_high : float
        The range of ``p``, in ``[0, 1)``.

    Examples
    --------
    >>> import optseek
    >>> pop = ExtraPolePopulation(count=4, seed=1, pole_low=0.2, pole_high=0.4)
    >>> 0.2 <= pop.member(optseek.load_problem("stw"), 0).params["pole"] <= 0.4
    True
    """

    gain_low: float = 0.9
    gain_high: float = 1.1
    pole_low: float = 0.2
    pole_high: float = 0.4
    columns: tuple[str, ...] = field(default=("gain", "pole"), init=False, repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        _range("gain_", self.gain_low, self.gain_high)
        _range("pole_", self.pole_low, self.pole_high, positive=False)
        if not (0 <= self.pole_low and self.pole_high < 1):
            raise InputError(
                f"population.pole_low .. pole_high must lie in [0, 1), got {self.pole_low} .. {self.pole_high}"
            )

    @property
    def uncertainty(self) -> UncertaintySet:
        """``gain`` in ``[gain_low, gain_high]`` and ``pole`` in ``[pole_low, pole_high]``."""
        g0 = float(np.clip(1.0, self.gain_low, self.gain_high))
        return UncertaintySet(
            "box",
            (
                Parameter("gain", self.gain_low, self.gain_high, g0),
                Parameter("pole", self.pole_low, self.pole_high, self.pole_low),
            ),
        )

    def draw(self, i: int) -> Point:
        """``k`` and ``p`` uniform, from the member's generator."""
        u = member_rng(self.seed, i).random(2)
        return {
            "gain": float(self.gain_low + (self.gain_high - self.gain_low) * u[0]),
            "pole": float(self.pole_low + (self.pole_high - self.pole_low) * u[1]),
        }

    def build(self, nominal: NominalLike, point: Point) -> Member:
        H = nominal.system if hasattr(nominal, "system") else as_system(nominal)
        return Member(-1, dict(point), extra_pole(loop_gain(H, point["gain"]), point["pole"]), None)
