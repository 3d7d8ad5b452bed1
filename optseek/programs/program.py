"""The compiled settle program at the samples: build once, then ask with new bounds, bands and margins.

In the idiom of cvxportfolio, :class:`SamplesProgram` compiles the program
for a system, horizon, plant set and objective once; :meth:`~SamplesProgram.min_ks`
and :meth:`~SamplesProgram.feasible` only update bounds, so a study that asks
the same system many questions pays the compilation once.
:func:`~optseek.programs.min_settle_time` is a thin wrapper that adds the
closed-form incumbent and the automatic horizon.  The public
:class:`~optseek.programs.SettleProgram` (:mod:`.compiled`) is this program with the claim for
every instant on a system that carries its continuous plant.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import Any

from ..checks import is_real
from ..defaults import get
from ..errors import ProgramError
from ..sampled import as_sampled
from ..settle import Band
from ..systems import System, as_system
from ..vibration import VibrationLimit
from .gain_sensitivity import DEFAULT_SENSITIVITY, gain_changes, sensitivity
from .params import ProbeParams
from .policy import check_solvers, default_solver
from .result import Decision, SettleBound
from .search import SettleSearch
from .spec import ProgramSpec, distinct_plants

__all__ = [
    "DEFAULT_HORIZON",
    "DEFAULT_SENSITIVITY",
    "MAX_BAND_MARGIN",
    "SamplesProgram",
    "gain_changes",
    "margin_band",
    "sensitivity",
]

#: Horizon used when none is given.
DEFAULT_HORIZON = 100
#: Largest band_margin (fraction of each half-width removed before solving).
MAX_BAND_MARGIN = 0.9


def margin_band(band: Band, band_margin: float) -> Band:
    """``band`` with each half-width tightened by the fraction ``band_margin`` (checked first).

    Parameters
    ----------
    band : Band
        The real band.
    band_margin : float
        A fraction in ``[0, MAX_BAND_MARGIN]``.

    Returns
    -------
    Band

    Raises
    ------
    ProgramError
        For a margin outside the range.
    """
    if not is_real(band_margin) or not 0 <= band_margin <= MAX_BAND_MARGIN:
        raise ProgramError(f"band_margin must be a fraction in [0, {MAX_BAND_MARGIN}], got {band_margin!r}")
    return Band(band.target, band.below * (1 - band_margin), band.above * (1 - band_margin))


class SamplesProgram:
    """A settle-constrained program compiled once for a system, horizon, plant set and objective, at the samples.

    The engine of :class:`~optseek.programs.SettleProgram` (which adds the claim for every instant on a
    system with a continuous plant) and of every program this package compiles.

    Parameters
    ----------
    system : System or anything :func:`~optseek.as_system` takes
        The nominal closed loop ``H_CL``.
    horizon : int
        ``M`` free input samples; rest is required at ``M``.
    plants : list, optional
        Further closed loops the same input must settle (the robust program).
    objective : {"feasibility", "energy", "peak", "slew", "vibration"}
        What to minimize among the inputs that settle in the minimum time.
    rest : {"auto", "exact", "tail", "polytope"}
        The condition at ``M`` (see :data:`~optseek.programs.spec.RESTS`): exact rest, or a state
        close enough to rest (a box, or the tail polytope) that the output provably stays in the
        band; ``"auto"``: exact for one plant, polytope for several.
    band : Band or float, optional
        The default band (its target, the step, is compiled in with the rest state).
    solver, fallback, time_limit, max_window, vibration
        As in :func:`~optseek.programs.min_settle_time`.
    resimulate : int, optional
        Re-simulate each input on the first this many plants only (default all): the others are rows
        another proof re-simulates (the instants between samples, :mod:`optseek.programs.between`).

    Examples
    --------
    >>> import optseek
    >>> from optseek.programs.program import SamplesProgram
    >>> prog = SamplesProgram(optseek.load_problem("stw").system, horizon=100)
    >>> prog.min_ks(r_max=2.0).ks
    4
    >>> prog.feasible(3, r_max=2.0).verdict
    'infeasible'
    """

    def __init__(
        self,
        system: Any,
        *,
        horizon: int = DEFAULT_HORIZON,
        plants: Sequence[Any] | None = None,
        objective: str = "feasibility",
        rest: str = "auto",
        band: Band | float | None = None,
        solver: str | None = None,
        fallback: str | None = "clarabel",
        time_limit: float | None = None,
        max_window: int | None = None,
        vibration: VibrationLimit | None = None,
        resimulate: int | None = None,
    ) -> None:
        if plants is not None and not isinstance(plants, (list, tuple)):
            raise ProgramError(f"plants must be a list of systems, got {type(plants).__name__}")
        # A repeated plant adds no constraint, only degeneracy: it is compiled once.
        allp = distinct_plants((as_system(system), *(as_system(p) for p in plants or ())))
        self.spec = ProgramSpec(allp, horizon, Band.coerce(band), objective, rest, vibration)
        self.solver = solver or default_solver(self.spec.horizon)
        check_solvers(self.spec, self.solver, fallback)
        self.fallback, self.time_limit = fallback, time_limit
        self.max_window: int = get("simulation.max_window") if max_window is None else max_window
        self.resimulate = resimulate
        #: The continuous plants the system and each plant carry (None for a closed loop alone).
        self.loops = (as_sampled(system), *(as_sampled(p) for p in plants or ()))
        self.has_plant = self.loops[0] is not None
        self.plants = tuple(as_system(p) for p in plants or ())
        self.search = self._compile()

    def _compile(self) -> SettleSearch:
        search = SettleSearch(
            self.spec,
            solver=self.solver,
            fallback=self.fallback,
            time_limit=self.time_limit,
            max_window=self.max_window,
        )
        search.resimulate = self.resimulate
        return search

    @property
    def system(self) -> System:
        """The nominal closed loop."""
        return self.spec.plants[0]

    def probe(
        self, ks: int, band: Band | float | None = None, r_max: float | None = None, slew_max: float | None = None
    ) -> ProbeParams:
        """The validated parameters of one probe (a bound too large to bind becomes none).

        A band with another target (step) recompiles the program, since the step sets the rest state.
        """
        b = self.spec.band if band is None else Band.coerce(band)
        if b.target != self.spec.band.target:
            self.spec = self.spec.with_(band=b)
            self.search = self._compile()
        return self.spec.probe(ks, b, r_max, slew_max)

    def feasible(
        self, ks: int, *, band: Band | float | None = None, r_max: float | None = None, slew_max: float | None = None
    ) -> Decision:
        """Can the output settle by ``ks``?  A verified input or a checked certificate (or ``undecided``)."""
        return self.search.decide(self.probe(ks, band, r_max, slew_max))

    def min_ks(
        self,
        *,
        band: Band | float | None = None,
        r_max: float | None = None,
        slew_max: float | None = None,
        upper: int | None = None,
        band_margin: float = 0.0,
        sensitivity_gains: Sequence[float] | None = DEFAULT_SENSITIVITY,
        lower: int | None = None,
    ) -> SettleBound:
        """The certified minimum settle time at the samples (see :func:`~optseek.programs.min_settle_time`).

        ``lower``: a lower bound proved by the caller (see :meth:`~optseek.programs.search.SettleSearch.run`).
        """
        return self._min_ks(band, r_max, slew_max, upper, band_margin, sensitivity_gains, lower, note_samples="")

    def _min_ks(
        self,
        band: Band | float | None,
        r_max: float | None,
        slew_max: float | None,
        upper: int | None,
        band_margin: float,
        sensitivity_gains: Sequence[float] | None,
        lower: int | None,
        *,
        note_samples: str,
    ) -> SettleBound:
        t0 = time.perf_counter()
        gains = gain_changes(sensitivity_gains)
        p = self.probe(self.spec.horizon, band, r_max, slew_max)
        real = p.band
        solve = margin_band(real, band_margin)
        self.search.verify_band = real if band_margin else None
        res = self.search.run(
            band=solve, r_max=p.r_max, slew_max=p.slew_max, upper=upper, objective=self.spec.objective, lower=lower
        )
        note = res.note
        if note_samples:
            note = f"{note}; {note_samples}" if note else note_samples
        return dataclasses.replace(
            res,
            note=note,
            sensitivity_gains=gains,
            max_window=self.max_window,
            band_margin=float(band_margin),
            verify_band=real if band_margin else None,
            horizons_tried=(self.spec.horizon,),
            timings=res.timings | {"total_s": time.perf_counter() - t0},
        )
