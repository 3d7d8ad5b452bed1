"""optseek: settle-time-optimal rest-to-rest motions of discrete-time linear systems.

The public API (see README and the guide, docs/guide/):

>>> import optseek
>>> pb = optseek.load_problem("stw")
>>> inv = optseek.inverses.zero_order(pb.system)
>>> res = optseek.simulate(pb.system, inv, optseek.bang_bang(1))
>>> res.ks
5

Subpackages: :mod:`optseek.inverses` (the closed-form methods), :mod:`optseek.programs`
(settle programs with certificates), :mod:`optseek.batch` (many cases at once),
:mod:`optseek.population` (plant populations) and :mod:`optseek.studies` (design studies).
"""

from __future__ import annotations

import warnings

from . import batch, defaults, errors, fixed_order, inverses, population, programs, studies
from ._version import __version__
from .designs import DesignFile, load_design, save_design
from .errors import (
    ContinuousTimeError,
    ImproperSystemError,
    InaccurateSolutionWarning,
    InvalidSystemError,
    InverseError,
    NonFiniteError,
    NotSISOError,
    OptseekError,
    ProblemFileError,
    SettleError,
    SettleNotCertifiedError,
    TrajectoryError,
    UnboundedInputWarning,
    UnitCircleZeroError,
    UnstableSystemError,
    VerificationError,
)
from .family import Sweep, sweep
from .fixed_order import FixedOrderDesign, design_inverse
from .loops import Loop, margins
from .problem import Problem, list_problems, load_problem
from .programs import InfeasibilityCertificate, SettleBound, SettleProgram, min_settle_time, multirate_settle_time
from .programs.search import SettleSearch as _SettleSearch
from .settle import Band, TailCertificate
from .simulation import SeekResult, simulate
from .systems import Factorization, System, as_system
from .tradeoff import Tradeoff, settle_tradeoff
from .trajectories import Trajectory, bang_bang, bang_bang_family, trajectory_settle
from .transfer import TransferResult, min_energy_transfer

del annotations  # the __future__ import's name: not part of the package (dir(optseek) lists the public names)

__all__ = [
    "Band",
    "ContinuousTimeError",
    "DesignFile",
    "Factorization",
    "FixedOrderDesign",
    "ImproperSystemError",
    "InaccurateSolutionWarning",
    "InfeasibilityCertificate",
    "InvalidSystemError",
    "InverseError",
    "Loop",
    "NonFiniteError",
    "NotSISOError",
    "OptseekError",
    "Problem",
    "ProblemFileError",
    "SeekResult",
    "SettleBound",
    "SettleError",
    "SettleNotCertifiedError",
    "SettleProgram",
    "Sweep",
    "System",
    "TailCertificate",
    "Tradeoff",
    "Trajectory",
    "TrajectoryError",
    "TransferResult",
    "UnboundedInputWarning",
    "UnitCircleZeroError",
    "UnstableSystemError",
    "VerificationError",
    "__version__",
    "as_system",
    "bang_bang",
    "bang_bang_family",
    "batch",
    "defaults",
    "design_inverse",
    "errors",
    "fixed_order",
    "inverses",
    "list_problems",
    "load_design",
    "load_problem",
    "margins",
    "min_energy_transfer",
    "min_settle_time",
    "multirate_settle_time",
    "population",
    "programs",
    "save_design",
    "settle_tradeoff",
    "simulate",
    "studies",
    "sweep",
    "trajectory_settle",
]


def __getattr__(name: str) -> object:
    """``optseek.SettleSearch``: the engine behind :class:`SettleProgram`, no longer a second top-level program."""
    if name == "SettleSearch":
        warnings.warn(
            "optseek.SettleSearch is the engine of optseek.SettleProgram, the one compiled program at the top level "
            "(compile once, then probe with new bounds and bands); use SettleProgram, or import the engine from "
            "optseek.programs.search",
            DeprecationWarning,
            stacklevel=2,
        )
        return _SettleSearch
    raise AttributeError(f"module 'optseek' has no attribute {name!r}")
