"""What every adaptation law knows and does: the context, the seek record, the base class, the registry.

A law sees the nominal problem, the population's structure (its parameters and ranges, never a
drive's values), the bounds, and the seeks it has made: each seek's loop input and measured
output.  It starts every drive from the same nominal design (:func:`start_design`) and then
proposes updates (:meth:`AdaptLaw.propose`); the loop in :mod:`.run` tries each on the drive and
the safeguard (:mod:`.safeguard`) keeps it or reverts it.  A new law is a subclass with a
``name`` and one :func:`register_law` call.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, overload

import numpy as np

from ..checks import is_int, is_real
from ..errors import InputError, LimitError
from ..inverses import zero_order
from ..population import Population
from ..problem import Problem
from ..settle import Band
from ..systems import System
from ..trajectories import bang_bang, trajectory_settle
from .cost import UpdateCost
from .drive import DEFAULT_WINDOW, MAX_SEEK_WINDOW, MIN_SEEK_WINDOW
from .feedforward import Feedforward, FilterInput, true_ks

__all__ = [
    "ADAPT_BAND_MARGIN",
    "LAWS",
    "R_MAX_RTOL",
    "START_D_MAX",
    "AdaptContext",
    "AdaptLaw",
    "SeekRecord",
    "grouped",
    "make_law",
    "peak_input",
    "pooled",
    "register_law",
    "start_design",
]

#: The designs' default band margin: a design that rides the band's edge on the estimate leaves it on
#: the drive by the estimate's error, and the measured settle by the noise (at 1 % noise on
#: ``stw``, margin 0 leaves measured averages near 30 samples for true settle times of 4).
ADAPT_BAND_MARGIN = 0.5
#: The nominal starting design's ``d`` is the best of ``1 .. START_D_MAX`` on the nominal loop.
START_D_MAX = 10
#: Relative slack on ``r_max`` a design may use (a solver's feasibility tolerance, not a design freedom).
R_MAX_RTOL = 1e-6


@dataclass(frozen=True)
class AdaptContext:
    """What a law may use: the nominal model, the population's structure, the bounds.

    Attributes
    ----------
    problem : Problem
        The nominal problem.
    population : Population or None
        The model structure (parameters and ranges) for model-based laws.
    band : Band
        The settle band.
    r_max : float or None
        Bound on ``|r|``.
    horizon : int
        Free input samples of the settle programs and of the ILC's input.
    band_margin : float
        The designs' band margin (:data:`ADAPT_BAND_MARGIN`).
    window : int
        Samples measured per seek.
    start_d : int, optional
        The starting design's trajectory ``d`` (the bang-bang of duration ``t_d = 2 d`` samples);
        default the ``d`` at which the nominal zero-order series settles soonest (:func:`start_design`).
        Fig. 18 runs the same adaptation at several ``t_d``.
    """

    problem: Problem
    population: Population | None
    band: Band
    r_max: float | None = None
    horizon: int = 100
    band_margin: float = ADAPT_BAND_MARGIN
    window: int = DEFAULT_WINDOW
    start_d: int | None = None

    def __post_init__(self) -> None:
        if not is_int(self.window) or not MIN_SEEK_WINDOW <= self.window <= MAX_SEEK_WINDOW:  # before the horizon
            raise LimitError(
                f"a seek window must be an integer in {MIN_SEEK_WINDOW} .. {MAX_SEEK_WINDOW}, got {self.window!r}"
            )
        if self.r_max is not None and (not is_real(self.r_max) or not np.isfinite(self.r_max) or self.r_max <= 0):
            raise InputError(f"r_max must be a positive number, got {self.r_max!r}")
        if not is_int(self.horizon) or not 1 <= self.horizon < self.window:
            raise InputError(
                f"horizon must be an integer in 1 .. window - 1 = {self.window - 1} (the seek must show the rest "
                f"after the input), got {self.horizon!r}"
            )
        r_ss = abs(self.band.target / self.problem.system.dc_gain)
        if self.r_max is not None and self.r_max < r_ss:
            raise InputError(
                f"r_max = {self.r_max:g} is below the input's final value |r_ss| = {r_ss:.4g}: no input within the "
                "bound can rest at the target; raise --r-max"
            )
        if not is_real(self.band_margin) or not 0 <= self.band_margin < 1:
            raise InputError(f"band_margin must be in [0, 1), got {self.band_margin!r}")
        if self.start_d is not None and (not is_int(self.start_d) or not 1 <= self.start_d <= self.horizon):
            raise InputError(
                f"start_d must be an integer in 1 .. horizon = {self.horizon} (the trajectory lasts 2 d samples), "
                f"got {self.start_d!r}"
            )

    def start(self) -> FilterInput:
        """The design every drive starts from: the nominal zero-order series at ``start_d``.

        Returns
        -------
        FilterInput
            :func:`start_design` when ``start_d`` is not given (the best ``d`` within ``r_max`` if
            that one exceeds it).

        Raises
        ------
        InputError
            When the start exceeds ``r_max`` (no ``d`` of ``1 .. START_D_MAX`` keeps within it, or the
            given ``start_d`` does not).
        """
        best = start_design(self.problem)
        ff = best if self.start_d is None or self.start_d == best.d else FilterInput(best.inverse, int(self.start_d))
        if self.start_d is None and not self.within(ff):
            ff = best_zero_order(self.problem.system, self.band, r_max=self.r_max) or ff
        if not self.within(ff):
            raise InputError(
                f"the starting zero-order design (d = {ff.d}) reaches |r| = {peak_input(ff, self.window):.4g}, above "
                f"r_max = {self.r_max:g}: raise --r-max or choose a longer --start-d"
            )
        return ff

    def within(self, ff: Feedforward) -> bool:
        """Whether ``ff`` keeps ``|r| <= r_max`` over the seek window (to :data:`R_MAX_RTOL`)."""
        return self.r_max is None or peak_input(ff, self.window) <= self.r_max * (1.0 + R_MAX_RTOL)

    def start_td(self) -> int:
        """The start trajectory's ``t_d`` in samples (its own settle time in the band, as Fig. 18's axis)."""
        return trajectory_settle(bang_bang(self.start().d), self.band)


@dataclass(frozen=True, eq=False)
class SeekRecord:
    """One seek as the law saw it.

    Attributes
    ----------
    ff : InputSequence or FilterInput
        The feedforward tried.
    r, y : ndarray
        The loop input and the measured output (sample 0 the first change).
    score : int
        Its measured settle on the noise-widened band (:func:`~.safeguard.score`).
    accepted : bool
        Whether the safeguard kept it (the starting design's first seek counts as kept).
    repeat : bool
        Whether the seek repeats a design already sought in its step, for the safeguard.
    """

    ff: Feedforward
    r: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    score: int
    accepted: bool
    repeat: bool = False


def grouped(history: Sequence[SeekRecord]) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """The seeks by design: one ``(r, mean y, n)`` per design, in the order each was first sought.

    For a linear drive with white noise the mean of ``n`` seeks of one input is a sufficient
    statistic for the drive's response; its noise is ``sigma / sqrt(n)``.

    Parameters
    ----------
    history : sequence of SeekRecord
        The seeks.

    Returns
    -------
    list of (ndarray, ndarray, int)
    """
    groups: dict[int, list[SeekRecord]] = {}
    for h in history:
        groups.setdefault(id(h.ff), []).append(h)
    return [(g[0].r, np.mean([h.y for h in g], axis=0), len(g)) for g in groups.values()]


def pooled(history: Sequence[SeekRecord]) -> list[tuple[np.ndarray, np.ndarray]]:
    """The seeks as least-squares data, repeats pooled: one ``(sqrt(n) r, sqrt(n) mean y)`` per design.

    Scaling the mean of ``n`` seeks (:func:`grouped`) by ``sqrt(n)`` restores unit noise: a
    least-squares fit to the pooled data equals the fit to every seek (less a constant), at one
    seek's cost per design.

    Parameters
    ----------
    history : sequence of SeekRecord
        The seeks.

    Returns
    -------
    list of (ndarray, ndarray)
        In the order each design was first sought.
    """
    return [(float(np.sqrt(n)) * r, float(np.sqrt(n)) * m) for r, m, n in grouped(history)]


#: The last start design, keyed by what it is computed from: the loop's coefficients and the band (an
#: ``id`` would be reused by a new system once the old one is collected, and a name is shared by variants).
_START: dict[tuple, FilterInput] = {}


def start_design(problem: Problem) -> FilterInput:
    """The nominal design every law starts from: the zero-order series (Method 9) at its best ``d``.

    Parameters
    ----------
    problem : Problem
        The nominal problem.

    Returns
    -------
    FilterInput
    """
    H, band = problem.system, problem.band
    key = (problem.name, np.asarray(H.num).tobytes(), np.asarray(H.den).tobytes(), band.target, band.below, band.above)
    if key not in _START:
        _START.clear()
        _START[key] = best_zero_order(problem.system, problem.band)
    return _START[key]


def peak_input(ff: Feedforward, window: int) -> float:
    """``max |r|`` of ``ff`` over ``window`` samples (after them it holds its last value).

    Parameters
    ----------
    ff : InputSequence or FilterInput
        The feedforward.
    window : int
        Samples.

    Returns
    -------
    float
    """
    return float(np.max(np.abs(ff.sequence(window))))


@overload
def best_zero_order(system: System, band: Band) -> FilterInput: ...
@overload
def best_zero_order(system: System, band: Band, *, r_max: float | None) -> FilterInput | None: ...
def best_zero_order(system: System, band: Band, *, r_max: float | None = None) -> FilterInput | None:
    """The zero-order series (Method 9) of ``system`` at the ``d`` in ``1 .. START_D_MAX`` that settles it soonest.

    Parameters
    ----------
    system : System
        The loop it is designed on and evaluated on.
    band : Band
        The settle band.
    r_max : float, optional
        Only the ``d`` whose input keeps ``|r| <= r_max`` (to :data:`R_MAX_RTOL`) compete.

    Returns
    -------
    FilterInput or None
        The first best ``d`` on a tie; a ``d`` that never provably settles counts as infinite;
        ``None`` when no ``d`` keeps within ``r_max``.
    """
    inv = zero_order(system)
    cands = [FilterInput(inv, d) for d in range(1, START_D_MAX + 1)]
    window = max(DEFAULT_WINDOW, 4 * START_D_MAX + len(inv.den))
    if r_max is not None:
        cands = [ff for ff in cands if peak_input(ff, window) <= r_max * (1.0 + R_MAX_RTOL)]
        if not cands:
            return None
    ks = [true_ks(ff, system, band) for ff in cands]
    return cands[int(np.argmin([np.inf if k is None else k for k in ks]))]


class AdaptLaw:
    """Base of the adaptation laws: one instance per drive (it keeps that drive's state).

    Subclasses set :attr:`name` and implement :meth:`propose`; :meth:`start` and
    :meth:`rejected` have defaults.

    Parameters
    ----------
    ctx : AdaptContext
        What the law knows.
    """

    #: The registry name (``"ident"``, ``"ilc"``, ``"inverse"``).
    name: ClassVar[str] = ""

    def __init__(self, ctx: AdaptContext) -> None:
        self.ctx = ctx

    def start(self) -> Feedforward:
        """The drive's starting design (default: the context's, :meth:`AdaptContext.start`)."""
        return self.ctx.start()

    def propose(self, history: Sequence[SeekRecord], accepted: Feedforward) -> Feedforward | None:
        """The next update from the seeks so far, or ``None`` to repeat the accepted design."""
        raise NotImplementedError

    def rejected(self, ff: Feedforward) -> None:
        """The safeguard reverted ``ff`` (a law may back off)."""

    def prefers(self, trial: Feedforward, accepted: Feedforward) -> bool:
        """Whether the law's model says ``trial`` settles sooner than ``accepted`` for every instant.

        Asked only when the samples cannot tell the two apart (:func:`~.safeguard.tied`): a ``True``
        has the safeguard seek the update again instead of reverting it; keeping it still needs the
        samples' proof.  By default ``False`` (a law that sees only the samples has no say).

        Parameters
        ----------
        trial : Feedforward
            The update.
        accepted : Feedforward
            The accepted design.

        Returns
        -------
        bool
        """
        return False

    def info(self) -> dict[str, Any]:
        """What the law reports about itself after the run (JSON data)."""
        return {}

    def update_cost(self) -> UpdateCost:
        """One update's arithmetic and memory (:mod:`optseek.adapt.cost`); by default not counted."""
        return UpdateCost(self.name, None, None, None, "not counted for this law")


#: Law name -> its class (constructed as ``cls(ctx, **options)``).
LAWS: dict[str, Callable[..., AdaptLaw]] = {}


def register_law(cls: type[AdaptLaw], *, replace: bool = False) -> type[AdaptLaw]:
    """Add a law class to :data:`LAWS` under its ``name``; returns it.

    Parameters
    ----------
    cls : type
        A subclass of :class:`AdaptLaw` with a ``name``.
    replace : bool
        Allow replacing a registered law.

    Returns
    -------
    type

    Raises
    ------
    InputError
        For a class that is not a law, a name that is not an identifier, or a clash.
    """
    if not (isinstance(cls, type) and issubclass(cls, AdaptLaw)) or not str(cls.name).isidentifier():
        raise InputError("register_law takes an AdaptLaw subclass whose name is an identifier")
    if cls.name in LAWS and not replace:
        raise InputError(f"adaptation law {cls.name!r} is registered already; pass replace=True to replace it")
    LAWS[cls.name] = cls
    return cls


def make_law(name: str, ctx: AdaptContext, **options: Any) -> AdaptLaw:
    """A fresh law ``name`` for one drive.

    Parameters
    ----------
    name : str
        A key of :data:`LAWS`.
    ctx : AdaptContext
        What it knows.
    **options
        The law's own options.

    Returns
    -------
    AdaptLaw

    Raises
    ------
    InputError
        For an unknown law or an option it does not take.
    """
    if name not in LAWS:
        raise InputError(f"unknown adaptation law {name!r}; choose one of {', '.join(sorted(LAWS))}")
    try:
        return LAWS[name](ctx, **options)
    except TypeError as e:
        raise InputError(f"law {name!r}: {e}") from None
