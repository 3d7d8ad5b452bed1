"""What one fixed-order design asks, as one checked object (:class:`FixedOrderProblem`).

:func:`~optseek.fixed_order.design_inverse` builds one from its keywords before the
population is touched; a study checks a ``fixed_order`` method's options by building one
(:mod:`optseek.studies.methods`).  Each option has one check and one message.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..checks import is_int, is_real
from ..errors import InputError
from ..programs.program import margin_band
from ..programs.robust import ADD_PER_ROUND, MAX_ROUNDS
from ..settle import Band
from ..verification import DEFAULT_GRID
from ..vibration import VibrationLimit
from .design_set import as_ds
from .nlp import SIMULATIONS
from .shape import DEFAULT_RHO, FilterShape

__all__ = ["DEFAULT_DESIGN_MEMBERS", "METHODS", "FixedOrderProblem", "check_counts"]

#: Design methods: the convex fixed-denominator LP, the free-pole NLP, or the better of the two.
METHODS = ("best", "lp", "nlp")
#: Members in the first design set besides the nominal model (spread over the population's indices).
DEFAULT_DESIGN_MEMBERS = 4


def check_counts(**values: Any) -> None:
    """Each of ``values`` None or a positive integer (``design_members=4`` ...), named in the message.

    Parameters
    ----------
    **values : int or None
        The counts, by name.

    Raises
    ------
    InputError
        For a value that is neither.
    """
    for name, v in values.items():
        if v is not None and (not is_int(v) or v < 1):
            raise InputError(f"{name} must be a positive integer, got {v!r}")


@dataclass(frozen=True)
class FixedOrderProblem:
    """The options of :func:`~optseek.fixed_order.design_inverse`, checked once (see its parameters).

    Attributes
    ----------
    order, kp : int
        The filter's order and its poles at the origin (``kp`` None: ``order - deg B_mCL``, set
        when the nominal model is known).
    d : int or tuple of int
        The bang-bang trajectory or trajectories designed for.
    r_max : float or None
        Bound on ``|r|``.
    method : {"best", "lp", "nlp"}
        The design programs tried.
    band : Band
        The settle band.
    band_margin : float
        Fraction each half-width is tightened by in the design.

    The other fields (``rho``, ``den``, ``k_target``, ``design_members``, ``max_rounds``,
    ``add_per_round``, ``compare_starts``, ``worst_case``, ``simulation``, ``program_bound``,
    ``horizon``, ``grid``, ``search``, ``vertices``, ``vibration``) are as in
    :func:`~optseek.fixed_order.design_inverse`.

    Raises
    ------
    InputError, LimitError
        For an option that is wrong, with its name and what to give.

    Examples
    --------
    >>> FixedOrderProblem(order=4, method="lp").band.below
    0.05
    >>> FixedOrderProblem(order=4, method="nlp", vibration=None).simulation
    'recursion'
    """

    order: int
    kp: int | None = None
    d: int | Sequence[int] = 1
    r_max: float | None = None
    method: str = "best"
    rho: float = DEFAULT_RHO
    den: Sequence[float] | None = None
    k_target: int | None = None
    band: Band = field(default_factory=Band)
    design_members: int = DEFAULT_DESIGN_MEMBERS
    max_rounds: int = MAX_ROUNDS
    add_per_round: int = ADD_PER_ROUND
    compare_starts: bool = False
    worst_case: bool = False
    simulation: str = "recursion"
    program_bound: bool = False
    horizon: int | None = None
    grid: int = DEFAULT_GRID
    search: bool = True
    vertices: bool = True
    vibration: VibrationLimit | None = None
    band_margin: float = 0.0

    def __post_init__(self) -> None:
        as_ds(self.d)  # names d when it is not a positive integer or a list of them
        r = self.r_max
        if r is not None and (not is_real(r) or not np.isfinite(r) or r <= 0):
            raise InputError(f"r_max must be a positive number, got {r!r}")
        if not isinstance(self.method, str) or self.method not in METHODS:
            raise InputError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if not isinstance(self.simulation, str) or self.simulation not in SIMULATIONS:
            raise InputError(f"simulation must be one of {', '.join(SIMULATIONS)}, got {self.simulation!r}")
        FilterShape(self.order, 0 if self.kp is None else self.kp)  # the shape's own checks name order and kp
        check_counts(
            k_target=self.k_target, design_members=self.design_members, max_rounds=self.max_rounds,
            add_per_round=self.add_per_round, horizon=self.horizon,
        )  # fmt: skip
        if not isinstance(self.band, Band):
            raise InputError(f"band must be a Band (Band.coerce turns a half-width into one), got {self.band!r}")
        margin_band(self.band, self.band_margin)  # a bad margin is named before the population is built
        if self.vibration is not None and self.method != "lp":
            raise InputError(
                "vibration rows are linear in the taps only for a fixed denominator: use method='lp' "
                f"(got {self.method!r})"
            )

    def with_(self, **changes: Any) -> FixedOrderProblem:
        """The same design with some options changed (checked again)."""
        return dataclasses.replace(self, **changes)
