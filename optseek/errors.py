"""The exception hierarchy of optseek.

Every error optseek raises on purpose derives from :class:`OptseekError`, and
each message says what was wrong and what to do about it.  The invalid-input
errors also derive from :class:`ValueError` so that generic callers that catch
``ValueError`` keep working.
"""

from __future__ import annotations

__all__ = [
    "BandError",
    "ContinuousTimeError",
    "ImproperSystemError",
    "InaccurateSolutionWarning",
    "InputError",
    "InvalidSystemError",
    "InverseError",
    "LimitError",
    "NonFiniteError",
    "NotSISOError",
    "OptseekError",
    "ProblemFileError",
    "ProgramError",
    "SettleError",
    "SettleNotCertifiedError",
    "SolverNotFound",
    "TrajectoryError",
    "UnboundedInputWarning",
    "UnitCircleZeroError",
    "UnstableSystemError",
    "VerificationError",
]


class OptseekError(Exception):
    """Base class of every error optseek raises deliberately."""


class InputError(OptseekError, ValueError):
    """A parameter given to optseek is invalid; the message names it and what to change."""


class InvalidSystemError(InputError):
    """A system given to optseek cannot be used as it is."""


class ContinuousTimeError(InvalidSystemError):
    """The system is continuous-time or has no sample time."""


class ImproperSystemError(InvalidSystemError):
    """The transfer function is improper (non-causal): deg num > deg den."""


class UnstableSystemError(InvalidSystemError):
    """A closed loop that must be stable has a pole on or outside the unit circle."""


class NonFiniteError(InvalidSystemError):
    """A coefficient is NaN or infinite."""


class NotSISOError(InvalidSystemError):
    """The system has more than one input or output."""


class UnitCircleZeroError(InvalidSystemError):
    """A zero lies on the unit circle, so the exact inverse has a marginal pole."""


class ProblemFileError(InputError):
    """A problem definition (TOML) is missing, unreadable or incomplete."""


class TrajectoryError(InputError):
    """A desired-output trajectory is not a valid rest-to-rest motion."""


class InverseError(InputError):
    """An inversion method cannot be applied with the given options."""


class BandError(InputError):
    """A settle band is empty, negative, or contains the starting position (nothing to settle)."""


class ProgramError(InputError):
    """A settle program was specified with bad options."""


class SolverNotFound(ProgramError):
    """The requested solver is unknown, not installed, or cannot take this program."""


class LimitError(InputError):
    """A request exceeds a stated cap (memory, window, order, duration); the message names the flag."""


class SettleError(OptseekError):
    """The output can never settle (e.g. its steady state lies outside the band)."""


class SettleNotCertifiedError(SettleError):
    """Staying in the band could not be proved for the infinite future."""


class VerificationError(OptseekError):
    """Two independent computations of the same quantity disagree."""


class UnboundedInputWarning(UserWarning):
    """The loop input produced by an inverse grows without bound (Method 1)."""


class InaccurateSolutionWarning(UserWarning):
    """A solver marked its answer inaccurate; optseek checked the answer by a second route and kept it.

    The message says what was checked and by how much the two routes differ.
    """
