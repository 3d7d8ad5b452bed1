"""What a settle-constrained program asks for (paper Section VI, extended).

Decision: the loop input ``r(0..M-1)``; ``r(k) = r_ss`` for ``k >= M``;
rest at the end, ``x(M) = x_ss`` for every plant, so the output equals its
steady state exactly for ``k >= M``; the output inside the band for every
``k >= k_s``; optional bounds ``|r| <= r_max`` and ``|r(k) - r(k-1)| <=
slew_max`` (with ``r(-1) = 0`` and ``r(M) = r_ss``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from ..errors import OptseekError
from ..settle import Band
from ..systems import System, as_system

__all__ = ["OBJECTIVES", "Objective", "ProgramError", "ProgramSpec"]

Objective = Literal["feasibility", "energy", "peak", "slew"]

#: Objective name -> what it minimizes.
OBJECTIVES: dict[str, str] = {
    "feasibility": "nothing (any feasible input)",
    "energy": "||r - r_ss||_2 (QP)",
    "peak": "max |r| (LP)",
    "slew": "||r(k) - r(k-1)||_2 (QP)",
}


class ProgramError(OptseekError, ValueError):
    """A settle program was specified with bad options."""


@dataclass(frozen=True, eq=False)
class ProgramSpec:
    """A settle-constrained rest-to-rest program.

    Attributes
    ----------
    plants : tuple of System
        Closed loops that one input must settle (more than one: the robust program).
    horizon : int
        ``M``, the number of free input samples.
    band : Band
    r_max, slew_max : float or None
        Input and slew bounds (``None``: unbounded).
    objective : str
        One of :data:`OBJECTIVES`.
    """

    plants: tuple[System, ...]
    horizon: int
    band: Band
    r_max: float | None = None
    slew_max: float | None = None
    objective: str = "feasibility"

    def __post_init__(self) -> None:
        plants = tuple(as_system(p).require_stable("closed loop in a settle program") for p in self.plants)
        if not plants:
            raise ProgramError("give at least one plant")
        object.__setattr__(self, "plants", plants)
        if isinstance(self.horizon, bool) or int(self.horizon) != self.horizon or self.horizon < 1:
            raise ProgramError(f"the horizon M must be a positive integer, got {self.horizon!r}")
        for name in ("r_max", "slew_max"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ProgramError(f"{name} must be a positive number or None, got {v!r}")
        if self.objective not in OBJECTIVES:
            raise ProgramError(f"unknown objective {self.objective!r}; choose one of {', '.join(OBJECTIVES)}")
        dts = {p.dt for p in plants}
        if len(dts) > 1:
            raise ProgramError(f"all plants must share one sample time, got {sorted(dts)}")

    @property
    def dt(self) -> float:
        """Sample time."""
        return self.plants[0].dt

    @cached_property
    def r_ss(self) -> float:
        """The final input: the set-point over the nominal (first) plant's DC gain."""
        return self.band.target / self.plants[0].dc_gain

    @property
    def lower_bound(self) -> int:
        """No input settles before the largest relative degree: ``y(k) = 0`` for ``k < p``."""
        return max(p.relative_degree for p in self.plants)

    def with_(self, **changes: object) -> ProgramSpec:
        """A copy with some fields changed."""
        fields = {f: getattr(self, f) for f in ("plants", "horizon", "band", "r_max", "slew_max", "objective")}
        fields.update(changes)
        return ProgramSpec(**fields)  # type: ignore[arg-type]
