"""The public compiled program: :class:`SettleProgram`, at the samples or for every instant.

:class:`~.program.SamplesProgram` compiles the program at the samples once.  On a system that carries
its continuous plant (a problem such as ``ieej_hdd``) the claim :func:`~optseek.programs.min_settle_time`
makes is for every instant; :class:`SettleProgram` makes the same claim from a compiled program: the
compiled program answers round 1 at the samples, warm, and the rounds with band rows between samples
(:func:`~.between.continuous_settle_time`) compile their own.  It lives above :mod:`.between` because
those rounds solve with :func:`~.minimum.set_settle_time`, which compiles a :class:`~.program.SamplesProgram`.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import ProgramError
from ..intersample import check_points
from ..settle import Band
from .between import continuous_settle_time
from .gain_sensitivity import DEFAULT_SENSITIVITY
from .problem import SettleProblem
from .program import SamplesProgram
from .result import SettleBound

__all__ = ["SettleProgram"]


class SettleProgram(SamplesProgram):
    """A settle-constrained program compiled once for a system, horizon, plant set and objective.

    On a system that carries its continuous plant (and plants that carry theirs) :meth:`min_ks` claims
    for every instant by default, as :func:`~optseek.programs.min_settle_time` does; on a closed loop
    alone it claims at the samples, as :class:`~.program.SamplesProgram`.

    Parameters
    ----------
    system : System, Problem or anything :func:`~optseek.as_system` takes
        The nominal closed loop ``H_CL``, or a problem that carries its continuous plant.
    horizon : int
        ``M`` free input samples; rest is required at ``M``.
    plants : list, optional
        Further closed loops the same input must settle (the robust program), or population members
        that carry their continuous plants.
    objective : {"feasibility", "energy", "peak", "slew", "vibration"}
        What to minimize among the inputs that settle in the minimum time.
    rest : {"auto", "exact", "tail", "polytope", "hold"}
        The condition at ``M`` (see :data:`~optseek.programs.spec.RESTS`).
    band : Band or float, optional
        The default band (its target, the step, is compiled in with the rest state).
    solver, fallback, time_limit, max_window, vibration
        As in :func:`~optseek.programs.min_settle_time`.
    resimulate : int, optional
        Re-simulate each input on the first this many plants only (default all).

    Examples
    --------
    >>> import optseek
    >>> prog = optseek.SettleProgram(optseek.load_problem("stw").system, horizon=100)
    >>> prog.min_ks(r_max=2.0).ks
    4
    >>> prog.feasible(3, r_max=2.0).verdict
    'infeasible'
    """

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
        loops = [lp for lp in self.loops if lp is not None]
        continuous = intersample is not False and self.has_plant and len(loops) == len(self.loops)
        if intersample not in (None, False) and not continuous:
            raise ProgramError(
                "intersample needs the continuous plant of the system and of every plant: compile the program "
                "on a problem that carries one (SettleProgram(load_problem('ieej_hdd'))) and members that carry "
                "theirs, or intersample=False"
            )
        why = ""
        if self.has_plant and not continuous:
            missing = [i for i, lp in enumerate(self.loops[1:]) if lp is None]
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
        p = self.probe(self.spec.horizon, band, r_max, slew_max)  # validated, as round 1's
        problem = SettleProblem.create(
            self.system, plants=list(self.plants), band=p.band, r_max=p.r_max, slew_max=p.slew_max,
            horizon=self.spec.horizon, objective=self.spec.objective, rest=self.spec.rest, solver=self.solver,
            fallback=self.fallback, time_limit=self.time_limit, max_window=self.max_window, band_margin=band_margin,
            sensitivity_gains=sensitivity_gains, vibration=self.spec.vibration,
        )  # fmt: skip
        points = check_points(True if intersample is None else intersample)
        return continuous_settle_time(problem, loops, points, first=res)
