"""Settle-constrained rest-to-rest programs (QP/LP) and certified minimum settle times.

:func:`min_settle_time` finds the smallest ``k_s`` any input can reach, with
a re-simulated input and a checked infeasibility certificate for
``k_s - 1``.  :class:`SettleProgram` is the same program compiled once, then probed with
new bounds and bands (the one compiled-program object; :class:`SettleSearch`
is its engine, one spec's probes and verification).  :func:`multirate_settle_time` optimizes a feedforward
that changes several times per sample period.  :func:`available_solvers` lists the installed backends.
"""

from .backends import SolverNotFound, available_solvers
from .certificates import InfeasibilityCertificate
from .compiled import SettleProgram
from .multirate import MultirateSettle, multirate_settle_time
from .params import ProbeParams
from .program import sensitivity
from .result import Decision, Probe, Sensitivity, SettleBound
from .robust import Verification, robust_settle_time
from .robust_continuous import RobustBetween, robust_between
from .search import SettleSearch
from .settle_time import min_settle_time
from .spec import OBJECTIVES, ProgramError, ProgramSpec

__all__ = [
    "OBJECTIVES",
    "Decision",
    "InfeasibilityCertificate",
    "MultirateSettle",
    "Probe",
    "ProbeParams",
    "ProgramError",
    "ProgramSpec",
    "RobustBetween",
    "Sensitivity",
    "SettleBound",
    "SettleProgram",
    "SettleSearch",
    "SolverNotFound",
    "Verification",
    "available_solvers",
    "min_settle_time",
    "multirate_settle_time",
    "robust_between",
    "robust_settle_time",
    "sensitivity",
]
