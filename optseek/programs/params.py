"""What one probe of a compiled settle program asks: the only data that change between probes.

A :class:`~optseek.programs.spec.ProgramSpec` fixes what is compiled (plants,
horizon, objective and the step, which sets the rest state).  A
:class:`ProbeParams` holds everything a probe may change: the settle time
asked about, the band's widths and the input bounds.  Backends, certificate
checks and the verifier all take one, so a new bound is added here and in
the code that uses it, not in a dozen signatures.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..checks import is_int, is_real
from ..errors import ProgramError
from ..settle import Band

__all__ = ["ProbeParams", "check_bound"]


def check_bound(name: str, v: Any) -> float | None:
    """A bound on ``|r|`` or ``|r(k) - r(k-1)|``: None (no bound) or a positive, finite number (as float).

    Parameters
    ----------
    name : str
        ``"r_max"`` or ``"slew_max"``, for the message.
    v : object
        The value given.

    Returns
    -------
    float or None

    Raises
    ------
    ProgramError
        For anything else, naming the bound.
    """
    if v is None:
        return None
    if not is_real(v) or not (np.isfinite(v) and v > 0):
        raise ProgramError(f"{name} must be a positive, finite number (None for no bound), got {v!r}")
    return float(v)


@dataclass(frozen=True)
class ProbeParams:
    """One probe: can the output settle by ``ks`` in ``band`` with ``|r| <= r_max`` and ``|dr| <= slew_max``?

    Attributes
    ----------
    ks : int
        The settle time asked about, in samples.
    band : Band
        The band (its target must be the compiled program's step).
    r_max, slew_max : float or None
        Bounds on ``|r|`` and on ``|r(k) - r(k-1)|`` (``None``: none).

    Build one with :meth:`ProgramSpec.probe <optseek.programs.ProgramSpec.probe>`,
    which also checks the band against the program and drops bounds too large to bind.
    """

    ks: int
    band: Band
    r_max: float | None = None
    slew_max: float | None = None

    def __post_init__(self) -> None:
        if not is_int(self.ks) or self.ks < 0:
            raise ProgramError(f"ks must be a non-negative integer number of samples, got {self.ks!r}")
        object.__setattr__(self, "ks", int(self.ks))
        if not isinstance(self.band, Band):
            raise ProgramError(f"band must be a Band (use Band.coerce for a half-width), got {self.band!r}")
        for name in ("r_max", "slew_max"):
            object.__setattr__(self, name, check_bound(name, getattr(self, name)))

    @property
    def band_limits(self) -> tuple[float, float]:
        """``(lower, upper)`` edges of the band."""
        return self.band.target - self.band.below, self.band.target + self.band.above

    def at(self, ks: int) -> ProbeParams:
        """The same bounds, asked about another settle time."""
        if ks == self.ks:
            return self
        if not is_int(ks) or ks < 0:
            raise ProgramError(f"ks must be a non-negative integer number of samples, got {ks!r}")
        # The other fields were checked when self was built: copy them rather than check them again
        # (the search asks for several settle times per call).
        out = object.__new__(ProbeParams)
        object.__setattr__(out, "__dict__", {**self.__dict__, "ks": int(ks)})
        return out
