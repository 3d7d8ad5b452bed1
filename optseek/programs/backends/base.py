"""The interface every backend implements."""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from ...settle import Band
from ..formulation import SparseProgram

__all__ = ["Backend", "ProbeAnswer", "Verdict"]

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

    def __init__(self, program: SparseProgram) -> None:
        self.program = program

    @abc.abstractmethod
    def solve(self, ks: int, band: Band, r_max: float | None, slew_max: float | None) -> ProbeAnswer:
        """Answer one probe."""
