"""The result of a fixed-order inverse design: the filter, its verified settle times and how it was found."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InverseError
from ..inverses.base import FilterInverse
from ..members_between import BetweenOnMembers
from ..results import Result
from ..systems import System
from ..verification import VerifiedOn
from .plots import plot_design

__all__ = ["METHOD_NUMBER", "FixedOrderDesign", "SolverReport", "StartReport", "filter_inverse"]

#: The method number of fixed-order inverses (after H-infinity's 10).
METHOD_NUMBER = 11


def filter_inverse(
    system: System, num: np.ndarray, den: np.ndarray, *, kp: int, options: dict[str, Any]
) -> FilterInverse:
    """``r = num/den y_d`` as an optseek inverse of ``system`` (``name="fixed_order"``).

    Parameters
    ----------
    system : System
        The nominal closed loop.
    num, den : ndarray
        The filter in descending powers of ``z`` (``den[0] != 0``).
    kp : int
        Poles at the origin (preactuation samples).
    options : dict
        What the design was (order, ``kp``, ``d``, method), for the label.

    Returns
    -------
    FilterInverse
        Run like any inverse (simulate, batch evaluation, verification, studies).
    """
    num = np.asarray(num, float)
    den = np.asarray(den, float)
    if len(num) > len(den):
        raise InverseError(f"a fixed-order filter must be causal: len(num) = {len(num)} > len(den) = {len(den)}")
    return FilterInverse(
        name="fixed_order",
        method=METHOD_NUMBER,
        system=system,
        num=num,
        den=den,
        kp=kp,
        order=len(den) - 1,
        options=options,
        track_num=np.polymul(system.num, num),
        track_den=np.polymul(system.den, den),
    )


@dataclass(frozen=True, eq=False)
class SolverReport(Result):
    """What the solver of the returned design did: IPOPT's (NLP) or HiGHS' (LP) status and effort.

    Attributes
    ----------
    status : str
        The solver's final status.
    success : bool
        Whether a design was returned.
    iterations : int
        Iterations of the returned solve.
    time_s : float
        Its wall time.
    """

    status: str
    success: bool
    iterations: int
    time_s: float


@dataclass(frozen=True, eq=False)
class StartReport(Result):
    """One NLP solve from one starting point, for the warm-start comparison.

    Attributes
    ----------
    start : str
        The starting point (cold, the LP design, a fitted closed-form inverse).
    k_target : int
        The settle target solved for.
    iterations, time_s : int, float
        IPOPT's effort from it.
    objective, violation : float
        The final objective and the scaled band violation.
    meets : bool
        Whether the target was met on the design set.
    worst_design_ks : int or None
        The design set's worst settle time of the result.
    """

    start: str
    k_target: int
    iterations: int
    time_s: float
    objective: float
    violation: float
    meets: bool
    worst_design_ks: int | None


@dataclass(frozen=True, eq=False)
class FixedOrderDesign(Result):
    """A low-order robust inverse filter, verified on a population.

    Attributes
    ----------
    method : str
        ``"lp"`` (fixed denominator, convex) or ``"nlp"`` (free poles, CasADi + IPOPT).
    success : bool
        False when no filter met any target; then ``num``/``den`` are ``None``.
    num, den : ndarray or None
        ``Q(z)`` in descending powers of ``z`` (``len(num) <= len(den)``); ``r = Q y_d``.
    kp, order : int
        Poles at the origin (the preactuation) and ``len(den) - 1``.
    d : int or tuple of int
        The bang-bang trajectory it was designed and verified for (several: ``ks_by_member``
        holds each member's worst over them).
    rho : float
        The pole radius every pole lies inside (checked).
    worst_ks : int or None
        The largest ``k_s`` over the verification set (the population).
    ks_by_member : ndarray
        ``k_s`` of every verification member (``-1``: no settle time).
    k_target, design_ks : int or None
        The target the last program met and the worst ``k_s`` on the final design set.
    design_size, rounds : int
        Plants in the final design set (the nominal model first) and cutting-plane rounds.
    certified_lower : int or None
        LP only: a checked certificate proves that no numerator over this denominator (taps
        within ``COEF_MAX``) settles the design set within ``certified_lower - 1`` samples.
    closed_form_worst : dict
        Per closed-form method: its worst ``k_s`` over the same members at the same ``d``.
    program_bound : int or None
        The robust settle program's verified worst case on the same members (one open-loop
        input for all of them), when computed.
    program_design_ks : int or None
        The program's certified minimum ``k_s`` on its final design set (the nominal model and
        some members): no input of any kind settles all of those sooner.
    solver : SolverReport
        The solver run that produced the returned filter.
    starts : tuple of StartReport
        NLP warm-start comparison (cold, the LP design, fitted closed-form inverses), when asked.
    note : str
        Why the design failed, or what limited it.
    agree : bool
        True when the verified worst case equals the target met on the design set.
    guarantee : {"certified", "sampled"}
        ``certified``: ``worst_ks`` is proved for every gain of the population's interval;
        ``sampled``: checked on the points of ``verified_on`` (or the members given) only.
    verified_on : VerifiedOn or None
        With a population: the members, vertices, grid and searched points, set by set.
    band_margin : float
        The fraction of each band half-width removed while designing (verification uses the
        real band); with a margin, ``certified_lower`` is not sought.
    between : BetweenOnMembers or None
        On a problem and population with continuous plants: the filter's settle time for every instant,
        proved on each member (``worst_ks`` and ``ks_by_member`` are at the samples); ``None`` otherwise.
    """

    method: str
    success: bool
    num: np.ndarray | None
    den: np.ndarray | None
    kp: int
    order: int
    d: int | tuple[int, ...]
    rho: float
    worst_ks: int | None
    ks_by_member: np.ndarray
    k_target: int | None
    design_ks: int | None
    design_size: int
    rounds: int
    certified_lower: int | None
    closed_form_worst: dict[str, int | None]
    program_bound: int | None
    solver: SolverReport
    starts: tuple[StartReport, ...] = ()
    note: str = ""
    system: System | None = field(default=None, repr=False)
    dt: float = 1.0
    program_design_ks: int | None = None
    agree: bool = False
    guarantee: str = "sampled"
    verified_on: VerifiedOn | None = None
    band_margin: float = 0.0
    between: BetweenOnMembers | None = None

    _exclude = frozenset({"system"})

    @property
    def inverse(self) -> FilterInverse:
        """The filter as an optseek inverse of the nominal model (for ``simulate``, studies, ...)."""
        if not self.success or self.num is None or self.den is None or self.system is None:
            raise InverseError(
                f"the {self.method} design failed ({self.note or self.solver.status}); there is no filter"
            )
        opts = {"order": self.order, "kp": self.kp, "d": self.d, "method": self.method}
        return filter_inverse(self.system, self.num, self.den, kp=self.kp, options=opts)

    @property
    def ts_ms(self) -> float | None:
        """The worst settle time in milliseconds."""
        return None if self.worst_ks is None else 1e3 * (self.worst_ks * self.dt)

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """The ``k_s`` distribution over the members, with the closed-form worst cases and the program bound.

        See :func:`optseek.fixed_order.plots.plot_design`; returns the axes.
        """
        return plot_design(self, ax, **kwargs)

    def to_pandas(self) -> Any:
        """One row per verification member: ``member`` and ``ks``."""
        import pandas as pd

        return pd.DataFrame({"member": np.arange(self.ks_by_member.size), "ks": self.ks_by_member})
