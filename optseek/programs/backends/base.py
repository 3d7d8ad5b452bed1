"""The interface every backend implements."""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Literal

import numpy as np
import scipy.sparse as sp

from ..formulation import SparseProgram
from ..params import ProbeParams

if TYPE_CHECKING:
    from . import Capabilities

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
    """A solver compiled for one program; probes change bounds only.

    What a backend can do is declared in the registry
    (:data:`~optseek.programs.backends.BACKENDS`), not here, so that it can
    be read without importing the solver; :attr:`capabilities` looks it up.
    """

    #: The backend's registry name.
    name: ClassVar[str]

    @property
    def capabilities(self) -> Capabilities:
        """This backend's :class:`~optseek.programs.backends.Capabilities`."""
        from . import BACKENDS  # the registry imports this module, so look it up at call time

        return BACKENDS[self.name].can

    def __init__(self, program: SparseProgram, *, time_limit: float = DEFAULT_TIME_LIMIT) -> None:
        self.program = program
        #: Wall-clock seconds per solve; past it the answer is ``unknown`` with a status saying so.
        self.time_limit = float(time_limit)

    @abc.abstractmethod
    def solve(self, params: ProbeParams) -> ProbeAnswer:
        """Answer one probe."""

    @staticmethod
    def empty_polyhedron(A: sp.csc_matrix, b: np.ndarray, *, time_limit: float) -> np.ndarray | None:
        """Multipliers ``z >= 0`` with ``A' z = 0`` and ``b' z < 0`` (``{r : A r <= b}`` is empty), or ``None``.

        Offered by backends whose capabilities declare ``polyhedra``.
        """
        raise NotImplementedError("this backend does not declare polyhedra")
