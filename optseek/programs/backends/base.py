"""The interface every backend implements."""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from ...settle import Band
from ..formulation import SparseProgram

__all__ = ["DEFAULT_TIME_LIMIT", "Backend", "ProbeAnswer", "Verdict"]

#: Seconds one solver call may run before its answer counts as "unknown" (the fallback then decides).
DEFAULT_TIME_LIMIT = 30.0

#: ``feasible``: a candidate input (still to be verified by re-simulation);
#: ``infeasible``: the solver claims infeasibility (to be certified);
#: ``unknown``: iteration limits, inaccurate answers, errors.
Verdict = Literal["feasible", "infeasible", "unknown"]


@dataclass(frozen=True, eq=False)
class ProbeAnswer:
    """A solver's raw answer to one probe."""

    verdict: Verdict
    status: str
    r: np.ndarray | None = None
    objective: float | None = None
    ray: np.ndarray | None = None  # row multipliers of the sparse program proving infeasibility
    #: condensed multipliers ``(mu per plant, v, lam per plant)`` (see certificates.check_multipliers)
    multipliers: tuple | None = None


class Backend(abc.ABC):
    """A solver compiled for one program; probes change bounds only."""

    name: ClassVar[str]
    #: Whether an ``infeasible`` verdict of this backend may be trusted at all.
    decides_infeasibility: ClassVar[bool]
    #: Objectives this backend solves.
    objectives: ClassVar[frozenset[str]]
    #: Longest horizon the backend takes (``None``: any).
    max_horizon: ClassVar[int | None] = None

    def __init__(self, program: SparseProgram, *, time_limit: float = DEFAULT_TIME_LIMIT) -> None:
        self.program = program
        #: Wall-clock seconds per solve; past it the answer is ``unknown`` with a status saying so.
        self.time_limit = float(time_limit)

    @abc.abstractmethod
    def solve(self, ks: int, band: Band, r_max: float | None, slew_max: float | None) -> ProbeAnswer:
        """Answer one probe."""
