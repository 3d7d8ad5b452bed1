"""Feedback loops of a plant ``P`` and an error-feedback compensator ``C`` (Fig. 2).

``y = T r + PS u_ff`` with ``T = C_N B / (C_D A + C_N B)`` (eq. 10) and
``PS = C_D B / (C_D A + C_N B)``.  FFPI and FFMPI need the loop, FFCLI only
its closed loop ``T = H_CL``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from .errors import InvalidSystemError
from .lti import StateSpace, realize
from .systems import System, SystemLike, as_system

__all__ = ["Loop", "LoopRealization", "Margins", "closed_loop_realization", "feedback", "margins"]


@dataclass(frozen=True, eq=False)
class LoopRealization:
    """Two-input state space ``x+ = A x + B [r; u_ff]``, ``y = C x + D [r; u_ff]``.

    Attributes
    ----------
    A, B, C, D : ndarray
        The loop's state space, inputs ``(r, u_ff)``.
    """

    A: np.ndarray
    B: np.ndarray  # (n, 2)
    C: np.ndarray  # (n,)
    D: np.ndarray  # (2,)


@lru_cache(maxsize=4096)  # a verification set (members, vertices, grid) is revisited every cutting-plane round
def closed_loop_realization(hcl: System) -> LoopRealization:
    """The FFCLI view of a closed loop: ``u_ff`` does not enter (cached per system)."""
    ss = hcl.realization
    B = np.column_stack([ss.B[:, 0], np.zeros(ss.order)])
    return LoopRealization(ss.A, B, ss.C[0, :], np.array([ss.D, 0.0]))


@dataclass(frozen=True, eq=False)
class Loop:
    """A plant and a stabilizing error-feedback compensator.

    Parameters
    ----------
    plant : System
        Strictly proper plant ``P = B/A``.
    compensator : System
        Compensator ``C = C_N/C_D`` (stable, proper, minimum phase as
        Section III assumes).
    name : str
        Label for reports.

    Raises
    ------
    InvalidSystemError
        If the sample times differ or the plant is not strictly proper.
    UnstableSystemError
        If the closed loop is unstable.
    """

    plant: System
    compensator: System
    name: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "plant", as_system(self.plant))
        object.__setattr__(self, "compensator", as_system(self.compensator))
        if not np.isclose(self.plant.dt, self.compensator.dt, rtol=1e-12):
            raise InvalidSystemError(
                f"plant dt={self.plant.dt:g} and compensator dt={self.compensator.dt:g} differ; resample one"
            )
        if self.plant.relative_degree < 1:
            raise InvalidSystemError("the plant must be strictly proper (relative degree >= 1) for a well-posed loop")
        self.closed_loop.require_stable(f"closed loop of {self.name or 'this loop'}")

    @property
    def dt(self) -> float:
        """Sample time."""
        return self.plant.dt

    @cached_property
    def _char(self) -> np.ndarray:
        return _characteristic(self.plant, self.compensator)

    @cached_property
    def closed_loop(self) -> System:
        """``H_CL = T``, the closed loop from ``r`` to ``y`` (eq. 10)."""
        return feedback(self.plant, self.compensator, name=f"{self.name} H_CL")

    @cached_property
    def input_sensitivity(self) -> System:
        """``P S``, the closed loop from ``u_ff`` to ``y``."""
        return System(np.polymul(self.compensator.den, self.plant.num), self._char, self.dt, name=f"{self.name} PS")

    @cached_property
    def realization(self) -> LoopRealization:
        """State space of the interconnection built from the plant's and compensator's own realizations."""
        p = realize(self.plant.num, self.plant.den, balanced=False)
        c = self.compensator.realization
        return _interconnect(p, c)


def _characteristic(plant: System, compensator: System) -> np.ndarray:
    """``C_D A + C_N B``, the loop's characteristic polynomial (eq. 10's denominator)."""
    return np.polyadd(np.polymul(compensator.den, plant.den), np.polymul(compensator.num, plant.num))


def feedback(plant: SystemLike, compensator: SystemLike, *, name: str = "") -> System:
    """``T = C_N B / (C_D A + C_N B)`` (eq. 10), stable or not.

    :class:`Loop` refuses an unstable loop; a population needs the closed loop
    of a drive its compensator does not stabilize too, to report that drive
    as one that never settles.

    Parameters
    ----------
    plant, compensator : SystemLike
        The loop's parts (same sample time).
    name : str
        A name for the result.

    Returns
    -------
    System
        The closed loop, stable or not.
    """
    P, C = as_system(plant), as_system(compensator)
    return System(np.polymul(C.num, P.num), _characteristic(P, C), P.dt, name=name)


def _interconnect(p: StateSpace, c: StateSpace) -> LoopRealization:
    # u = C_c xc + D_c (r - y) + u_ff, y = C_p xp (strictly proper plant).
    Ap, Bp, Cp = p.A, p.B, p.C
    Ac, Bc, Cc, Dc = c.A, c.B, c.C, c.D
    A = np.block([[Ap - Dc * Bp @ Cp, Bp @ Cc], [-Bc @ Cp, Ac]])
    B = np.block([[Dc * Bp, Bp], [Bc, np.zeros((Ac.shape[0], 1))]])
    C = np.concatenate([Cp[0, :], np.zeros(Ac.shape[0])])
    return LoopRealization(A, B, C, np.zeros(2))


@dataclass(frozen=True)
class Margins:
    """Loop-gain margins read off a dense frequency grid.

    ``phase_margin_deg`` and ``crossover_hz`` are at the lowest gain
    crossover; ``gain_margin_db`` is the smallest over all phase crossovers;
    ``peak_sensitivity_db`` is ``max |1/(1+PC)|``.

    Attributes
    ----------
    phase_margin_deg, crossover_hz : float
        At the lowest gain crossover.
    gain_margin_db : float
        The smallest over the phase crossovers.
    peak_sensitivity_db : float
        ``max |1 / (1 + PC)|``.
    """

    phase_margin_deg: float
    crossover_hz: float
    gain_margin_db: float
    peak_sensitivity_db: float


def margins(loop: Loop, *, points: int = 20000) -> Margins:
    """Stability margins of ``loop`` on a log grid up to Nyquist.

    Parameters
    ----------
    loop : Loop
        The plant and compensator.
    points : int
        Grid points from 1 Hz to Nyquist (logarithmic).

    Returns
    -------
    Margins
        Phase margin and crossover, gain margin and peak sensitivity.

    Examples
    --------
    >>> import optseek
    >>> m = optseek.margins(optseek.load_problem("ieej_hdd").loop)
    >>> round(m.phase_margin_deg, 1), round(m.gain_margin_db, 1)
    (46.7, 6.8)
    """
    P, C = loop.plant, loop.compensator
    f = np.logspace(0, np.log10(0.4999 / loop.dt), points)
    z = np.exp(2j * np.pi * f * loop.dt)
    L = np.polyval(P.num, z) * np.polyval(C.num, z) / (np.polyval(P.den, z) * np.polyval(C.den, z))
    mag = np.abs(L)
    cross = np.nonzero(np.diff(np.sign(mag - 1.0)))[0]
    i = int(cross[0])
    pm = float(180.0 + np.degrees(np.angle(L[i])))
    # Phase crossovers: L crosses the negative real axis.
    pc = np.nonzero(np.diff(np.sign(np.imag(L))) != 0)[0]
    neg = [j for j in pc if np.real(L[j]) < 0]
    gm = float(min(-20 * np.log10(mag[j]) for j in neg)) if neg else float("inf")
    return Margins(pm, float(f[i]), gm, float(20 * np.log10(np.max(1 / np.abs(1 + L)))))
