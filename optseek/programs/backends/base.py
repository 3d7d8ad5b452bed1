"""The interface every backend implements."""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
import scipy.sparse as sp

from ...defaults import FACTORY, get
from ..formulation import SparseProgram
from ..params import ProbeParams

__all__ = ["DEFAULT_TIME_LIMIT", "Backend", "Capabilities", "ProbeAnswer", "Verdict"]

#: Seconds one solver call may run before its answer counts as "unknown" (the fallback then decides): the
#: factory value; ``optseek.defaults.get("programs.time_limit")`` is the one in force.
DEFAULT_TIME_LIMIT = FACTORY["programs.time_limit"].value

#: ``feasible``: a candidate input (still to be verified by re-simulation);
#: ``infeasible``: the solver claims infeasibility (to be certified);
#: ``unknown``: iteration limits, inaccurate answers, errors.
Verdict = Literal["feasible", "infeasible", "unknown"]


_ALL = frozenset({"feasibility", "energy", "peak", "slew", "vibration"})


@dataclass(frozen=True)
class Capabilities:
    """What a backend can do, declared without importing it.

    Attributes
    ----------
    objectives : frozenset of str
        Objectives it minimizes.
    decides_infeasibility : bool
        Whether its ``infeasible`` verdicts may be trusted at all (each is still certified).
    max_horizon : int or None
        Longest horizon it takes (``None``: any).
    clock : bool
        Whether it honours ``time_limit`` itself (otherwise its own iteration limit bounds a solve).
    warm : bool
        Whether a compiled instance reuses work across probes (bounds only change).
    polyhedra : bool
        Whether the class offers ``empty_polyhedron(A, b, time_limit=)`` (multipliers
        proving ``{r : A r <= b}`` empty), used by window relaxations.
    least_energy : bool
        Whether its answer to a ``"feasibility"`` probe is already the least-energy input
        ``argmin ||r - r_ss||`` among those that settle (it solves that QP; the polytope's auxiliary
        weights excepted): the search then skips the separate least-energy solve at the answer.
    """

    objectives: frozenset[str] = _ALL
    decides_infeasibility: bool = True
    max_horizon: int | None = None
    clock: bool = True
    warm: bool = False
    polyhedra: bool = False
    least_energy: bool = False

    def takes(self, objective: str, horizon: int) -> bool:
        """True when the backend solves ``objective`` at this horizon."""
        return objective in self.objectives and (self.max_horizon is None or horizon <= self.max_horizon)


@dataclass(frozen=True, eq=False)
class ProbeAnswer:
    """A solver's raw answer to one probe.

    Attributes
    ----------
    verdict : {"feasible", "infeasible", "unknown"}
        The solver's claim (never trusted: re-simulated or certified).
    status : str
        Its own status.
    r : ndarray or None
        The candidate input.
    objective : float or None
        Its objective value.
    ray, multipliers : ndarray or tuple, optional
        The infeasibility evidence to check.
    """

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
    be read without importing the solver; :attr:`capabilities` holds it once loaded.

    Parameters
    ----------
    program : SparseProgram
        The compiled program.
    time_limit : float, optional
        Seconds per solve (default ``optseek.defaults``).
    certify : bool
        Return the multipliers proving an infeasible verdict (default).  Off for a caller that only
        needs feasible answers (the search's short-horizon attempt): a backend that has to solve a
        second problem for them (DAQP's phase 1) then skips it, and its infeasible verdicts carry none.
    """

    #: The backend's registry name.
    name: ClassVar[str]

    #: What it can do: set from its registry entry (:data:`~optseek.programs.backends.BACKENDS`) when
    #: the registry loads it, so that it is declared once, where it is read without importing the solver.
    capabilities: ClassVar[Capabilities]

    def __init__(self, program: SparseProgram, *, time_limit: float | None = None, certify: bool = True) -> None:
        self.program = program
        self.certify = bool(certify)
        #: Wall-clock seconds per solve; past it the answer is ``unknown`` with a status saying so.
        self.time_limit = get("programs.time_limit") if time_limit is None else float(time_limit)

    @abc.abstractmethod
    def solve(self, params: ProbeParams) -> ProbeAnswer:
        """Answer one probe."""

    @staticmethod
    def empty_polyhedron(A: sp.csc_matrix, b: np.ndarray, *, time_limit: float) -> np.ndarray | None:
        """Multipliers ``z >= 0`` with ``A' z = 0`` and ``b' z < 0`` (``{r : A r <= b}`` is empty), or ``None``.

        Offered by backends whose capabilities declare ``polyhedra``.
        """
        raise NotImplementedError("this backend does not declare polyhedra")
