"""The exception hierarchy of optseek.

Every error optseek raises on purpose derives from :class:`OptseekError`, and
each message says what was wrong and what to do about it.  The invalid-input
errors also derive from :class:`ValueError` so that generic callers that catch
``ValueError`` keep working.
"""

from __future__ import annotations

__all__ = [
    "ContinuousTimeError",
    "ImproperSystemError",
    "InvalidSystemError",
    "InverseError",
    "NonFiniteError",
    "NotSISOError",
    "OptseekError",
    "ProblemFileError",
    "SettleError",
    "SettleNotCertifiedError",
    "TrajectoryError",
    "UnboundedInputWarning",
    "UnitCircleZeroError",
    "UnstableSystemError",
    "VerificationError",
]


class OptseekError(Exception):
    """Base class of every error optseek raises deliberately."""


class InvalidSystemError(OptseekError, ValueError):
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


class ProblemFileError(OptseekError, ValueError):
    """A problem definition (TOML) is missing, unreadable or incomplete."""


class TrajectoryError(OptseekError, ValueError):
    """A desired-output trajectory is not a valid rest-to-rest motion."""


class InverseError(OptseekError, ValueError):
    """An inversion method cannot be applied with the given options."""


class SettleError(OptseekError):
    """The output can never settle (e.g. its steady state lies outside the band)."""


class SettleNotCertifiedError(SettleError):
    """Staying in the band could not be proved for the infinite future."""


class VerificationError(OptseekError):
    """Two independent computations of the same quantity disagree."""


class UnboundedInputWarning(UserWarning):
    """The loop input produced by an inverse grows without bound (Method 1)."""
