"""The compiled settle program: build once, then ask with new bounds, bands and margins.

In the idiom of cvxportfolio, :class:`SettleProgram` compiles the program
for a system, horizon, plant set and objective once; :meth:`~SettleProgram.min_ks`
and :meth:`~SettleProgram.feasible` only update bounds, so a study that asks
the same system many questions pays the compilation once.
:func:`~optseek.programs.min_settle_time` is a thin wrapper that adds the
closed-form incumbent and the automatic horizon.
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
    "SettleProgram",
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


class SettleProgram:
    """A settle-constrained program compiled once for a system, horizon, plant set and objective.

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
    >>> prog = optseek.SettleProgram(optseek.load_problem("stw").system, horizon=100)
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
        #: The system given carries a continuous plant: :meth:`min_ks` claims for every instant by default.
        self.has_plant = as_sampled(system) is not None
        self._loops = (as_sampled(system), *(as_sampled(p) for p in plants or ()))
        self._plants = tuple(as_system(p) for p in plants or ())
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
        intersample: bool | int | None = None,
    ) -> SettleBound:
        """The certified minimum settle time under these bounds (see :func:`~optseek.programs.min_settle_time`).

        ``lower``: a lower bound proved by the caller (see :meth:`~optseek.programs.search.SettleSearch.run`).

        ``intersample``: on a system with a continuous plant (a problem such as ``ieej_hdd``, and plants
        that carry theirs) the claim is for every instant by default, as ``min_settle_time``'s: this
        compiled program answers at the samples (round 1, warm), and the rounds with rows between samples
        compile their own (:func:`~optseek.programs.between.continuous_settle_time`).  ``True`` or the grid
        points per period insist; ``False`` claims at the samples and says so.
        """
        loops = [lp for lp in self._loops if lp is not None]
        continuous = intersample is not False and self.has_plant and len(loops) == len(self._loops)
        if intersample not in (None, False) and not continuous:
            raise ProgramError(
                "intersample needs the continuous plant of the system and of every plant: compile the program "
                "on a problem that carries one (SettleProgram(load_problem('ieej_hdd'))) and members that carry "
                "theirs, or intersample=False"
            )
        why = ""
        if self.has_plant and not continuous:
            missing = [i for i, lp in enumerate(self._loops[1:]) if lp is None]
            why = (
                "claims at the samples (intersample=False): min_ks() without it, or min_settle_time(problem), "
                "proves k_s for every instant on the continuous plant"
                if intersample is False
                else f"claims at the samples: plants {missing} carry no continuous plant (closed loops alone); give "
                "members that carry theirs (pop.member(problem, i)) for the claim for every instant"
            )
        res = self._min_ks(band, r_max, slew_max, upper, band_margin, sensitivity_gains, lower, note_samples=why)
        if not continuous:
            return res
        from .between import check_points, continuous_settle_time  # between (and problem) build on this module
        from .problem import SettleProblem

        p = self.probe(self.spec.horizon, band, r_max, slew_max)  # validated, as round 1's
        problem = SettleProblem.create(
            self.system, plants=list(self._plants), band=p.band, r_max=p.r_max, slew_max=p.slew_max,
            horizon=self.spec.horizon, objective=self.spec.objective, rest=self.spec.rest, solver=self.solver,
            fallback=self.fallback, time_limit=self.time_limit, max_window=self.max_window, band_margin=band_margin,
            sensitivity_gains=sensitivity_gains, vibration=self.spec.vibration,
        )  # fmt: skip
        points = check_points(True if intersample is None else intersample)
        return continuous_settle_time(problem, loops, points, first=res)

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
