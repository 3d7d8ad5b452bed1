"""Settle-constrained rest-to-rest programs (QP/LP) and certified minimum settle times.

:func:`min_settle_time` finds the smallest ``k_s`` any input can reach, with
a re-simulated input and a checked infeasibility certificate for
``k_s - 1``.  :class:`SettleSearch` is the same program compiled once for
repeated probes.
"""

from .certificates import InfeasibilityCertificate
from .search import Probe, SettleBound, SettleSearch, min_settle_time
from .spec import OBJECTIVES, ProgramError, ProgramSpec

__all__ = [
    "OBJECTIVES",
    "InfeasibilityCertificate",
    "Probe",
    "ProgramError",
    "ProgramSpec",
    "SettleBound",
    "SettleSearch",
    "min_settle_time",
]
