"""The public entry point of the programs: :func:`min_settle_time`.

It checks every keyword once, into a :class:`~.problem.SettleProblem`.  Over one design set (the
nominal loop and ``plants``) it is :func:`~.minimum.set_settle_time`: the
closed-form incumbent, the horizon, the certified search and the input's sensitivity.  With a
verification set (``verify_plants``) it is the robust program, :func:`~.robust.robust_settle_time`,
which calls :func:`~.minimum.set_settle_time` on a growing design set.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..errors import ProgramError
from ..sampled import as_sampled
from ..settle import Band
from ..systems import SystemLike
from ..vibration import VibrationLimit
from .between import check_points, continuous_settle_time, require_plant
from .gain_sensitivity import DEFAULT_SENSITIVITY, sensitivity
from .minimum import AUTO_HORIZON_MAX, INCUMBENT_METHODS, set_settle_time
from .problem import SettleProblem
from .program import DEFAULT_HORIZON
from .result import SettleBound
from .robust import robust_settle_time

__all__ = [
    "AUTO_HORIZON_MAX",
    "DEFAULT_HORIZON",
    "DEFAULT_SENSITIVITY",
    "INCUMBENT_METHODS",
    "min_settle_time",
    "sensitivity",
]


def min_settle_time(
    system: SystemLike,
    *,
    band: Band | float | None = None,
    r_max: float | None = None,
    slew_max: float | None = None,
    horizon: int | None = None,
    objective: str | None = None,
    plants: list[Any] | None = None,
    verify_plants: list[Any] | None = None,
    rest: str = "auto",
    solver: str | None = None,
    fallback: str | None = "clarabel",
    incumbent: bool | int | None = None,
    time_limit: float | None = None,
    max_window: int | None = None,
    band_margin: float | None = None,
    sensitivity_gains: Sequence[float] | None = DEFAULT_SENSITIVITY,
    vibration: VibrationLimit | None = None,
    intersample: bool | int | None = None,
) -> SettleBound:
    """The minimum settle time of any input, with the input and a proof (Section VI, extended).

    Parameters
    ----------
    system : System or anything :func:`~optseek.as_system` takes
        The nominal closed loop ``H_CL``.
    band : Band or float, optional
        The band, or its half-width as a fraction of a unit step (default 0.05).
    r_max, slew_max : float, optional
        Bounds on ``|r|`` and ``|r(k) - r(k-1)|`` (positive and finite; a bound
        too large to bind is treated as none).
    horizon : int, optional
        ``M`` free input samples ``r(0..M-1)``; from ``M`` on the input is ``r_ss``, and what is
        asked of the state at ``M`` is ``rest``'s (exact rest, a box or polytope around it, or
        nothing with ``"hold"``).  By default 100, doubled up to :data:`AUTO_HORIZON_MAX` while
        the program is infeasible or the best closed-form inverse settles sooner (see ``note``);
        an explicit horizon is kept, and the bound covers that horizon only.
    objective : {"feasibility", "energy", "peak", "slew", "vibration"}, optional
        What to minimize among the inputs that settle in the minimum time.  Default
        ``"feasibility"`` (the least-energy input); for a robust program over a population that
        declares lightly damped modes (``mode_ranges``), ``"vibration"`` over those modes.
    plants : list, optional
        Further closed loops the same input must settle (the robust program).
    verify_plants : list, optional
        A verification set (e.g. every member of a population): the input is designed on
        ``system`` and ``plants`` (the design set), re-simulated on every member, and the worst
        verified members are added to the design set until the worst verified ``k_s`` equals the
        program's (see :func:`~optseek.programs.robust.robust_settle_time`; ``verification`` on
        the result).
    rest : {"auto", "exact", "tail", "polytope", "hold"}
        The class of inputs, by the condition on every plant's state at ``M``: ``"exact"``,
        ``x(M) = x_ss`` (Section VI); ``"tail"``, within a box around ``x_ss`` so small that the
        free response after ``M`` provably stays in the band (a relaxation: ``k_s`` never larger,
        certificates valid for both); ``"polytope"``, within ``sum_k G_k |e_k| <= margin`` (also
        sufficient, and much larger along lightly damped modes); ``"hold"``, nothing: the input is
        held at ``r_ss`` after ``M`` and the band is enforced for ever (the drive's own bound for
        ``M`` free samples, the largest class; see :data:`~optseek.programs.spec.RESTS`).
        ``"auto"`` (default): ``"hold"`` when a plant has a mode that still rings at ``M``
        (``|p|^M > AUTO_HOLD_DECAY``), else exact for one plant and polytope for several, since
        exact rest for many nearly equal plants is numerically degenerate.  ``res.covers`` says
        which class the bound is over.
    solver : str, optional
        Primary backend; by default the fastest installed one (DAQP on the
        condensed form up to M = 200, HiGHS beyond, else Clarabel).
    fallback : str or None
        Backend asked when the primary cannot prove its answer (default Clarabel).
    incumbent : bool, int or None
        ``True``: seed the search with the best closed-form inverse (methods
        that cannot be evaluated are skipped, see ``skipped``); an int: use it
        as the initial upper bracket; ``False``: gallop from ``p``.  ``None``
        (default): ``True`` when the horizon is automatic (the incumbent tells
        whether it is too short), else ``False``.
    time_limit : float
        Seconds per solver call (default: ``optseek.defaults.get("programs.time_limit")``, 30 s unless changed).
    max_window : int
        Longest window for proving a re-simulated tail.
    band_margin : float, optional
        Solve with each half-width tightened by this fraction (``0 <= m <= 0.9``)
        and verify on the real band: inputs that keep a margin survive small
        model errors better (see docs/guide/programs.md).  Default 0; for a robust program (``verify_plants``),
        automatic: 0.2 with declared modes (else 0), grown after three rounds in a row whose new points
        did not lower the verified worst case, by how far the worst points leave the band
        (``verification.band_margin``; see :data:`~optseek.programs.robust.AUTO_MARGIN_START`).
    sensitivity_gains : sequence of float or None
        Relative loop-gain changes at which the input is re-simulated
        (``SettleBound.sensitivity``, computed when first read); ``None`` or ``()`` for none.
    vibration : VibrationLimit, optional
        Bound the input's residual vibration ``|X(w)| / |r_ss|`` over uncertain modes'
        frequency ranges (:mod:`optseek.vibration`; a population's ranges: ``pop.mode_ranges(problem)``).
    intersample : bool, int or None
        Claim the settle time for every instant, not only the samples (:mod:`optseek.programs.between`):
        the input is proved between samples on a grid of this many points per period (``True``:
        :data:`~optseek.intersample.DEFAULT_POINTS`) and rows at the instants where it leaves the band
        are added until the certified bound and the proved settle time meet.  It needs the continuous
        plant: ``system`` a problem or member that carries one (``ieej_hdd``), and with ``plants`` each
        of them a member that carries its own (every loop gets rows between samples).  ``None`` (default):
        continuous time when ``system`` and every plant carry theirs (the note says so) and there is no
        ``verify_plants``, else the samples; ``False``: the samples.  ``res.instants`` says which.

    Returns
    -------
    SettleBound
        The minimum ``k_s``, its input ``r`` re-simulated by two routes, and the checked
        certificate that no input settles in ``k_s - 1`` (``status`` says what is proved).

    Raises
    ------
    ProgramError, BandError, InvalidSystemError, LimitError, SolverNotFound
        For bad input, before any solver runs.

    Examples
    --------
    >>> import optseek
    >>> res = optseek.min_settle_time(optseek.load_problem("stw").system, r_max=2.0)
    >>> res.ks, res.status, res.certificate.checked
    (4, 'optimal', True)
    """
    kw: dict[str, Any] = dict(
        band=band, r_max=r_max, slew_max=slew_max, horizon=horizon, objective=objective, rest=rest, solver=solver,
        fallback=fallback, incumbent=incumbent, time_limit=time_limit, max_window=max_window,
        band_margin=band_margin, sensitivity_gains=sensitivity_gains, vibration=vibration,
    )  # fmt: skip
    loop = as_sampled(system)
    explicit = intersample is not None and intersample is not False
    require_plant(loop, explicit)
    if explicit and verify_plants is not None:
        raise ProgramError(
            "intersample with verify_plants is not available yet: the robust program's claims are at the samples "
            "(give intersample=None or False); optseek.programs.robust_between designs for every instant over a "
            "population's members, and its vertices and a grid of its set (vertices=True, grid=N)"
        )
    if verify_plants is not None:
        return robust_settle_time(system, verify_plants, plants=plants, **kw)
    problem = SettleProblem.create(system, plants=plants, **kw)
    if intersample is False or loop is None:
        return set_settle_time(problem)
    loops = [as_sampled(p) for p in plants or ()]
    found = [lp for lp in loops if lp is not None]
    if len(found) < len(loops):
        if explicit:
            missing = [i for i, lp in enumerate(loops) if lp is None]
            raise ProgramError(
                f"intersample needs every plant's continuous plant, and plants {missing} carry none (closed loops "
                "alone): give population members that carry theirs (pop.member(problem, i)), or intersample=False"
            )
        return set_settle_time(problem)  # by default: the samples, as the design set's plants are
    return continuous_settle_time(problem, [loop, *found], check_points(True if intersample is None else intersample))
