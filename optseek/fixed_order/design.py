"""``design_inverse``: a low-order inverse filter for a population of plants, designed and verified.

The paper's conclusion (Sections VII-VIII): an inverse tuned to the nominal
model loses its settle time across a drive population, and a drive's DSP runs
only a low-order LTI filter.  This designs one filter ``Q`` of a chosen order
for a design set drawn from the population and reports its settle time on
every member (the verification set), beside the closed-form inverses' worst
cases on the same members and, optionally, the robust settle program's.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InputError, LimitError, OptseekError
from ..inverses import METHODS as INVERSES
from ..members_between import between_points
from ..population import NominalLike, Population
from ..programs.robust import ADD_PER_ROUND, MAX_ROUNDS
from ..settle import Band
from ..systems import System, SystemLike
from ..verification import DEFAULT_GRID, VerifiedOn, points_of, require_stable_loops
from ..vibration import VibrationLimit
from .checking import PopulationCheck, between_of, closed_form_worst, members_of, program_bound_of
from .design_set import DesignSet, as_ds, horizon_for
from .lp import LPAnswer
from .nlp import CompiledNLP, NLPAnswer, cold_start
from .problem import DEFAULT_DESIGN_MEMBERS, METHODS, FixedOrderProblem
from .result import FixedOrderDesign, SolverReport, StartReport
from .search import (
    NEVER,
    Candidate,
    cutting_planes,
    lp_search,
    member_check,
    nlp_search,
    probe_summary,
    settle_times,
    worst,
)
from .shape import DEFAULT_RHO, FilterShape
from .warm import default_denominator, fit_inverse, from_denominator

__all__ = ["CLOSED_FORM", "DEFAULT_DESIGN_MEMBERS", "MAX_DESIGN_HORIZON", "METHODS", "design_inverse"]

#: Closed-form inverses compared on the same members (and fitted as NLP starts).
CLOSED_FORM: tuple[tuple[str, dict[str, Any]], ...] = (
    ("zero_order", {}),
    ("zpetc", {}),
    ("zmetc", {}),
    ("taylor", {"order": 1}),
    ("hinf", {}),
)
#: Longest design window (the LP's and NLP's rows grow with it; d = 10000 once ran out of memory).
MAX_DESIGN_HORIZON = 4096


def design_inverse(
    nominal: NominalLike,
    members: Population | Sequence[SystemLike],
    *,
    order: int,
    kp: int | None = None,
    d: int | Sequence[int] = 1,
    r_max: float | None = None,
    method: str = "best",
    rho: float = DEFAULT_RHO,
    den: Sequence[float] | None = None,
    k_target: int | None = None,
    band: Band | float | None = None,
    design_members: int = DEFAULT_DESIGN_MEMBERS,
    max_rounds: int = MAX_ROUNDS,
    add_per_round: int = ADD_PER_ROUND,
    compare_starts: bool = False,
    worst_case: bool = False,
    simulation: str = "recursion",
    program_bound: bool = False,
    horizon: int | None = None,
    grid: int = DEFAULT_GRID,
    search: bool = True,
    vertices: bool = True,
    vibration: VibrationLimit | None = None,
    band_margin: float = 0.0,
    compare: bool = True,
    intersample: bool | int | None = None,
) -> FixedOrderDesign:
    """A fixed-order inverse ``r = Q(z) y_d`` for every member of a population, verified on all of them.

    Parameters
    ----------
    nominal : Problem or System
        The nominal closed loop ``H_CL`` (always in the design set; the filter is its inverse).
    members : Population or list of System
        The verification set, e.g. ``LoopGainPopulation(low=0.85, high=1.15, count=1000)``.  A
        population is verified over its uncertainty set (members, vertices, grid, adversarial
        search; a loop-gain interval proved: ``verified_on``, ``guarantee``) and its vertices
        start the design set.
    order : int
        The filter's order ``len(den) - 1``; the numerator has ``order + 1`` taps.
    kp : int, optional
        Poles fixed at the origin (the preactuation).  Default ``order - deg B_mCL`` (the
        closed-form inverses' shape, eq. 13), or 0 when ``order < deg B_mCL``.
    d : int or sequence of int
        The bang-bang trajectory (or trajectories: every (member, ``d``) pair is a case, and a
        member's ``k_s`` is its worst over them) the filter is designed and verified for.
    r_max : float, optional
        Bound on ``|r|`` on the design window.
    method : {"best", "lp", "nlp"}
        ``"lp"``: the denominator ``den`` fixed (default ``z^kp B_mCL``, or ``z^order`` when
        the free poles are not ``deg B_mCL``), the taps by LP; ``"nlp"``: free poles inside
        ``rho`` and the taps by IPOPT, warm-started from the LP design; ``"best"``: both,
        the smaller verified worst case (ties: the LP).
    rho : float
        Every pole of an NLP design lies inside ``|z| < rho``.
    den : sequence of float, optional
        The LP's denominator (monic, ``len(den) == order + 1``).
    k_target : int, optional
        Design for this settle time only instead of searching for the smallest.
    band : Band or float, optional
        Settle band (default +/-5 % of the step).
    design_members, max_rounds, add_per_round : int
        The first design set (the nominal model and this many members, spread over the
        indices) and the cutting-plane limits.
    compare_starts : bool
        Also solve the first NLP target from a cold start and from every fitted closed-form
        inverse, and report iterations, time and objective (``starts``).
    worst_case : bool
        NLP objective: the worst plant's violation (epigraph) instead of the sum.
    simulation : {"recursion", "toeplitz", "mapaccum"}
        How the NLP simulates the design plants.
    program_bound : bool
        Also compute the robust settle program's verified worst case on the same members.
    horizon : int, optional
        The design window ``M`` (default from ``rho``: the filter's transient has decayed by then).
    grid, search, vertices
        With a population: grid points, the adversarial search, and the vertices (first design
        set and verification); see :func:`optseek.verification.verify_design`.
    vibration : VibrationLimit, optional
        Bound the filter output's residual vibration over uncertain modes (e.g.
        ``VibrationLimit(population.mode_ranges(problem), level=0.2)``): rows linear in the taps
        for the fixed denominator, so ``method="lp"`` only.
    band_margin : float
        Design on each band half-width tightened by this fraction (in ``[0, 0.9]``) and verify
        on the real band: room for the plants between the design set's points, as the robust
        settle program's ``band_margin``.  An LP target missed on the tightened band proves
        nothing about the real one, so no ``certified_lower`` is sought then.
    compare : bool
        Design the closed-form inverses too and report their worst case on the same members
        (``closed_form_worst``, default).  Off for a caller that redesigns often (adaptation): an
        LP design then builds none of them (the NLP still fits them as starts).
    intersample : bool, int or None
        Also prove the filter's settle time for every instant on each of the population's members
        (``between``, :func:`optseek.members_between.verify_between`; about 0.1 s a member): ``None``
        (default) when the nominal problem and the members carry continuous plants (``ieej_hdd`` and an HDD
        population), ``False`` never, ``True`` or the grid points per period to insist (an error without
        plants).  The design itself and ``worst_ks`` stay at the samples.

    Returns
    -------
    FixedOrderDesign
        ``success`` is False when no filter met any target (then there is no filter).

    Raises
    ------
    InputError, LimitError
        For bad options (order, ``kp``, ``d``, counts, margins), before any program runs.

    Examples
    --------
    >>> import optseek
    >>> from optseek.population import LoopGainPopulation
    >>> stw = optseek.load_problem("stw")
    >>> fo = optseek.design_inverse(stw, LoopGainPopulation(low=0.9, high=1.1, count=20, seed=7), order=4, method="lp")
    >>> fo.success, fo.worst_ks
    (True, 8)
    """
    t0 = time.perf_counter()
    # Every option checked once, before the population is built.
    problem = FixedOrderProblem(
        order=order, kp=kp, d=d, r_max=r_max, method=method, rho=rho, den=den, k_target=k_target,
        band=Band.coerce(band), design_members=design_members, max_rounds=max_rounds, add_per_round=add_per_round,
        compare_starts=compare_starts, worst_case=worst_case, simulation=simulation, program_bound=program_bound,
        horizon=horizon, grid=grid, search=search, vertices=vertices, vibration=vibration, band_margin=band_margin,
    )  # fmt: skip
    H, verify, pop = members_of(nominal, members)
    points = between_points(nominal, pop, intersample)  # refused here, before any program runs
    H.require_stable("nominal closed loop")
    m = H.factor().bm_with_gain.size - 1
    kp = max(0, order - m) if kp is None else int(kp)
    shape = FilterShape(int(order), kp, rho)
    band = problem.band  # coerced once, above
    M = horizon if horizon is not None else horizon_for(rho, shape.taps, d)
    if M > MAX_DESIGN_HORIZON:
        raise LimitError(
            f"the design window M = {M} samples (d = {d}, rho = {rho}) exceeds the cap {MAX_DESIGN_HORIZON}: every "
            "design plant's rows are M x taps; use a smaller d or rho"
        )
    idx = np.unique(np.linspace(0, len(verify) - 1, min(design_members, len(verify))).round().astype(int))
    first = [verify[i] for i in idx]
    if pop is not None and vertices and pop.uncertainty.kind == "box":
        corners = [m.system for m in points_of(pop, nominal, "vertices")]
        require_stable_loops(verify, corners)  # a corner no input settles is a claim no filter can keep: say so
        first = corners + first
    ds0 = DesignSet((H, *first), as_ds(d), int(M), band, vibration, band_margin)
    d_out: int | tuple[int, ...] = ds0.d[0] if len(ds0.d) == 1 else ds0.d
    k_min = max(p.relative_degree for p in ds0.plants)
    lp_den = default_denominator(ds0, shape) if den is None else _given_den(den, shape)
    rounds_kw = {"max_rounds": max_rounds, "add_per_round": add_per_round}
    opts = {"grid": grid, "search": search, "vertices": vertices}
    check = PopulationCheck(nominal, pop, ds0, kp, opts) if pop is not None else member_check(verify, ds0, kp)
    # Compared on the members, and fitted as NLP starts.
    built = _closed_forms(H) if compare or method != "lp" else {}

    lp_probes: list[LPAnswer] = []  # the last LP search's probes: a failed design says what they were

    def lp(ds: DesignSet) -> Candidate | None:
        return lp_search(ds, lp_den, kp, r_max=r_max, k_min=k_min, k_target=k_target, answers=lp_probes)

    results: dict[str, tuple[Candidate | None, np.ndarray, DesignSet, int]] = {}
    if method in ("lp", "best") or den is None:
        results["lp"] = cutting_planes(ds0, check, lp, **rounds_kw)
    starts: list[StartReport] = []
    failed: list[NLPAnswer] = []  # the last NLP solve of a failed search: its IPOPT status is the report
    if method in ("nlp", "best"):
        nlp_opts = {"worst_case": worst_case, "simulation": simulation}
        seed = results.get("lp", (None,))[0]
        # The LP design starts the NLP when it has the shape's free poles.
        lp_point = None
        if seed is not None and _free_poles(seed.den) == shape.poles:
            lp_point = from_denominator(seed.den, seed.num, shape)
        start, k_start = _start(ds0, shape, built, lp_point, seed, k_target)
        if compare_starts:
            starts = _compare_starts(ds0, shape, built, lp_point, k_start, r_max, nlp_opts)
        # When the last design does not carry over to a grown design set, the LP design
        # restarts the search at its verified worst case (it meets that on every member).
        restart = None if lp_point is None else (lp_point, worst(results["lp"][1]))

        def nlp(ds: DesignSet) -> Candidate | None:
            nonlocal start, k_start
            tries = [(start, k_start)] + ([restart] if restart is not None else [])
            for point, k in tries:
                cand, answers = nlp_search(
                    ds, shape, point, k, k_min=k_min, r_max=r_max, fixed_target=k_target is not None, **nlp_opts
                )
                if cand is not None:  # the next round starts where this one ended
                    start, k_start = from_denominator(cand.den, cand.num, shape), cand.k_target
                    failed.clear()
                    return cand
                failed[:] = answers[-1:]
            return None

        results["nlp"] = cutting_planes(ds0, check, nlp, **rounds_kw)
    chosen = _choose(results, method)
    cand, ks, ds, rounds = results[chosen]
    closed = closed_form_worst(built, verify, ds0, nominal, pop, opts) if compare else {}
    bound, bound_design = (
        program_bound_of(H, nominal, pop or verify, ds0, r_max, opts) if program_bound else (None, None)
    )
    dt = H.dt
    if cand is None:
        fail = failed[0] if chosen == "nlp" and failed else None
        status = fail.status if fail is not None else "no target met"
        note = f"no {chosen} design met any settle target on the design set"
        if k_target is not None:
            note = f"no {chosen} design of order {order} settles the design set within k_target = {k_target}"
        if chosen == "lp":
            note += f" ({probe_summary(lp_probes)})"
        solver = SolverReport(status, False, fail.iterations if fail else 0, time.perf_counter() - t0)
        return FixedOrderDesign(
            chosen, False, None, None, kp, order, d_out, rho, None, np.zeros(0, dtype=int), None, None,
            len(ds.plants), rounds, None, closed, bound, solver, tuple(starts), note, H, dt,
            program_design_ks=bound_design, band_margin=ds0.band_margin,
        )  # fmt: skip
    shape.check_poles(cand.den) if chosen == "nlp" else None
    design_ks = worst(settle_times(ds.plants, cand.num, cand.den, ds, kp))
    von = check.verified(cand) if isinstance(check, PopulationCheck) else None
    w = worst(ks) if von is None else (NEVER if von.worst_ks is None else von.worst_ks)
    success = bool(np.all(ks >= 0)) and w != NEVER
    solver = SolverReport(cand.status, True, cand.iterations, cand.time_s)
    agree = w <= cand.k_target
    note = "" if agree else f"the design set and the verification set disagree after {rounds} rounds"
    if von is not None and w == NEVER:  # not a disagreement to fix with rounds: points no input settles
        note = f"{_never_settled(von)} never settle (unstable loops?): narrow the population's ranges"
    out = FixedOrderDesign(
        chosen, success, cand.num, cand.den, kp, order, d_out, rho, w if success else None, ks, cand.k_target,
        design_ks, len(ds.plants), rounds, cand.certified_lower, closed, bound, solver, tuple(starts), note, H, dt,
        program_design_ks=bound_design, agree=agree, guarantee=von.guarantee if von is not None else "sampled",
        verified_on=von, band_margin=ds0.band_margin,
    )  # fmt: skip
    # The filter for every instant is the result's own inverse, proved on the members (the samples' claim above).
    return dataclasses.replace(out, between=between_of(nominal, pop, out.inverse, ds0, points)) if success else out


def _never_settled(von: VerifiedOn) -> str:
    """Which of the verification's sets hold points that never settle, with their counts."""
    parts = [f"{c.never} {n}" for n, c in von.checked_sets.items() if c.never]
    return ", ".join(parts) or "some points"


def _given_den(den: Sequence[float], shape: FilterShape) -> np.ndarray:
    a = np.asarray(den, dtype=float).ravel()
    if a.size != shape.taps or not np.all(np.isfinite(a)) or a[0] == 0:
        raise InputError(f"den must hold order + 1 = {shape.taps} finite coefficients, leading one nonzero")
    a = a / a[0]
    radius = float(np.max(np.abs(np.roots(a)))) if a.size > 1 else 0.0
    if radius >= 1:
        raise InputError(f"den has a pole at radius {radius:.4g}: the filter must be stable (every pole |z| < 1)")
    return a


def _start(
    ds: DesignSet,
    shape: FilterShape,
    built: dict[str, Any],
    lp_point: tuple[np.ndarray, np.ndarray] | None,
    seed: Candidate | None,
    k_target: int | None,
) -> tuple[tuple[np.ndarray, np.ndarray], int]:
    """The NLP's first point and target: the LP design (one sample below its target), else the best fitted inverse."""
    if lp_point is not None and seed is not None:
        k = seed.k_target - 1 if k_target is None else k_target
        return lp_point, max(k, 1)

    best: tuple[int, tuple[np.ndarray, np.ndarray]] | None = None
    for inv in built.values():
        if inv is None:
            continue
        th, b = fit_inverse(inv, ds, shape)
        w = worst(settle_times(ds.plants, b, shape.den(th), ds, shape.kp))
        if best is None or w < best[0]:
            best = (w, (th, b))
    if best is None:  # no closed-form inverse exists for this system: start cold at the longest target
        best = (ds.horizon, cold_start(ds, shape))
    k = min(best[0], ds.horizon - ds.k0 - 1) if k_target is None else k_target
    return best[1], max(k, 1)


def _free_poles(den: np.ndarray) -> int:
    """The poles of ``den`` off the origin (its degree less its trailing zeros)."""
    return int(np.trim_zeros(np.asarray(den, float), "b").size - 1)


def _closed_forms(H: System) -> dict[str, Any]:
    """Each method of :data:`CLOSED_FORM` designed for ``H`` (``None`` where the method does not apply to it)."""

    out: dict[str, Any] = {}
    for name, opts in CLOSED_FORM:
        try:
            out[name] = INVERSES[name](H, **opts)
        except OptseekError:  # e.g. H-infinity's order too low for this system: no comparison, no start
            out[name] = None
    return out


def _compare_starts(
    ds: DesignSet,
    shape: FilterShape,
    built: dict[str, Any],
    lp_point: tuple[np.ndarray, np.ndarray] | None,
    k: int,
    r_max: float | None,
    opts: dict,
) -> list[StartReport]:
    """The first NLP target from every start: cold, the LP design, each fitted closed-form inverse."""

    points: list[tuple[str, tuple[np.ndarray, np.ndarray]]] = [("cold", cold_start(ds, shape))]
    if lp_point is not None:
        points.append(("lp", lp_point))
    points += [(n, fit_inverse(inv, ds, shape)) for n, inv in built.items() if inv is not None]
    out = []
    program = CompiledNLP(ds, shape, r_max=r_max, **opts)  # built once: the starts differ, the program does not
    for name, start in points:
        a = program.solve(k, start)
        wd = worst(settle_times(ds.plants, a.num, a.den, ds, shape.kp)) if a.success else None
        out.append(StartReport(name, k, a.iterations, a.time_s, a.objective, a.violation, a.meets, wd))
    return out


def _choose(results: dict[str, tuple[Candidate | None, np.ndarray, DesignSet, int]], method: str) -> str:
    if method != "best":
        return method
    score = {k: worst(v[1]) if v[0] is not None else None for k, v in results.items()}
    ok = [k for k in ("lp", "nlp") if score.get(k) is not None]
    if not ok:
        return "nlp" if "nlp" in results else "lp"
    return min(ok, key=lambda k: (score[k], k != "lp"))
