"""Robust settle programs that hold where they are used: a design set, a verification set, cutting planes.

A robust program settles every plant it is given, and says nothing about the
plants between them.  :func:`robust_settle_time` separates the two sets: it
solves on a small **design set**, re-simulates the input on a denser
**verification set**, and adds the worst verified points to the design set
until the worst verified ``k_s`` equals the program's (a cutting-plane loop).

Given a :class:`~optseek.population.Population`, the design set starts with
the nominal model and the vertices of the population's uncertainty set, and
every round verifies on the members, the vertices, a grid and an adversarial
search between them (:func:`optseek.verification.verify_design`), so the
cutting planes run over the continuum, not over a sample; the returned input
is the best *verified* one over the rounds, and a loop-gain interval is then
proved (``verification.guarantee``).  The program's certificate is a lower
bound for the design set, hence for any set containing it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, TypeVar

import numpy as np

from ..batch import evaluate
from ..checks import is_int
from ..defaults import FACTORY, get
from ..errors import ProgramError
from ..inverses.base import sequence_input
from ..population import NominalLike, Population
from ..settle import Band
from ..systems import System, SystemLike, as_system
from ..trajectories import Trajectory
from ..verification import DEFAULT_GRID, VerifiedOn, points_of, require_stable_loops, verify_design
from ..vibration import VibrationLimit
from .band_bound import certify_real_band
from .minimum import set_settle_time
from .problem import SettleProblem
from .program import SamplesProgram
from .result import SettleBound, Verification
from .spec import plant_key
from .stall import STALL_POINTS, diagnose, label, violations

__all__ = [
    "ADD_PER_ROUND",
    "AUTO_MARGIN_MAX",
    "AUTO_MARGIN_START",
    "AUTO_MARGIN_STEP",
    "CERTIFY_TIME_LIMIT",
    "MAX_ROUNDS",
    "RELAX_STEPS",
    "ROBUST_VIBRATION_LEVEL",
    "STALL_ROUNDS",
    "Verification",
    "fresh_points",
    "robust_settle_time",
]

T = TypeVar("T")

#: Cutting-plane rounds before the loop reports what it has.
MAX_ROUNDS = 8
#: Worst verified members added to the design set per round.
ADD_PER_ROUND = 3
#: Settle times above the design set's minimum tried when the cutting planes stop without agreement.
RELAX_STEPS = 4
#: The automatic band margin (``band_margin=None``): where it starts with declared modes (0 without),
#: its largest growth (at least half of it) after :data:`STALL_ROUNDS` rounds in a row whose new points
#: did not lower the verified worst case, and its cap.  On ieej_hdd's resonance population a margin
#: grown after two such rounds ended one sample worse on the held-out members than 0.2 held (21 and 20).
AUTO_MARGIN_START = 0.2
AUTO_MARGIN_STEP = 0.05
AUTO_MARGIN_MAX = 0.3
STALL_ROUNDS = 3
#: With ``objective="vibration"``, declared modes and no ``vibration=``, the level of the residual
#: vibration bound over their ranges (the objective alone left a member ringing for 138 samples
#: between the design members on ieej_hdd with the tail box; docs/guide/hdd.md).
ROBUST_VIBRATION_LEVEL = 0.2
#: Seconds per solver call for the final certificate of the returned round's minimum (Clarabel proves
#: STW's in well under a second; on dozens of lightly damped HDD plants it ends in a numerical error
#: after a minute, which is not worth waiting for: the bound is then reported unverified).  The factory
#: value; ``optseek.defaults.get("programs.certify_time_limit")`` is the one in force.
CERTIFY_TIME_LIMIT = FACTORY["programs.certify_time_limit"].value


def fresh_points(candidates: Iterable[T], seen: set, n: int, *, key: Callable[[T], Any]) -> list[T]:
    """The first ``n`` candidates whose ``key`` is not in ``seen`` (added to it): a cutting plane's new points.

    Parameters
    ----------
    candidates : iterable
        Points, worst first.
    seen : set
        Keys already in the design set (updated).
    n : int
        How many to take.
    key : callable
        A point's key.

    Returns
    -------
    list
    """
    out: list[T] = []
    for c in candidates:
        if len(out) == n:
            break
        k = key(c)
        if k not in seen:
            seen.add(k)
            out.append(c)
    return out


def robust_settle_time(
    system: SystemLike,
    verify_plants: Sequence[Any] | Population,
    *,
    plants: Sequence[Any] | None = None,
    max_rounds: int = MAX_ROUNDS,
    add_per_round: int = ADD_PER_ROUND,
    nominal: NominalLike = None,
    grid: int = DEFAULT_GRID,
    search: bool = True,
    vertices: bool = True,
    progress: Callable[[str], None] | None = None,
    **kwargs: Any,
) -> SettleBound:
    """The minimum settle time of one input for the nominal loop and a design set, verified on ``verify_plants``.

    Parameters
    ----------
    system : System or Problem
        The nominal closed loop (always in the design set).
    verify_plants : Population or sequence of System
        The verification set: a population (its members, the vertices and a grid of its
        uncertainty set, and an adversarial search) or a list of closed loops.
    plants : sequence of System, optional
        The first design set besides ``system`` and, for a population, its vertices.
    max_rounds, add_per_round : int
        Cutting-plane limits.
    nominal : Problem, optional
        What the population perturbs (default ``system``; a resonance population needs the
        problem with its loop).
    grid, search, vertices
        With a population: grid points, the adversarial search, the vertices (in the first
        design set and the verification).
    progress : callable, optional
        Called with one line of text after each cutting-plane round (its design set, the design set's
        minimum and the verified worst case) and before the final proof: what a long design is doing.
    **kwargs
        Passed to :func:`~optseek.programs.min_settle_time` (``r_max``, ``horizon``, ``band`` ...).

    Returns
    -------
    SettleBound
        The answer of the round with the best verified worst case, with its :class:`Verification`.
    """
    t_start = time.perf_counter()
    clock = dict.fromkeys(("solve_s", "verify_s", "certify_s", "relax_s"), 0.0)
    for name, v in (("max_rounds", max_rounds), ("add_per_round", add_per_round)):
        if not is_int(v) or v < 1:
            raise ProgramError(f"{name} must be a positive integer, got {v!r}")
    nominal = system if nominal is None else nominal
    H = as_system(system.system if hasattr(system, "system") else system)
    pop = verify_plants if isinstance(verify_plants, Population) else None
    if pop is None and (not isinstance(verify_plants, (list, tuple)) or not verify_plants):
        raise ProgramError("verify_plants must be a Population or a non-empty list of closed loops")
    if pop is not None:
        verify = [m.system for m in points_of(pop, nominal, "members")]
    else:
        assert isinstance(verify_plants, (list, tuple))
        verify = [as_system(p) for p in verify_plants]
    design: list[System] = [as_system(p) for p in plants or ()]
    corners = points_of(pop, nominal, "vertices") if pop is not None and pop.uncertainty.kind == "box" else []
    require_stable_loops(verify, [m.system for m in corners], what="members" if pop is not None else "plants")
    if vertices:
        design += [m.system for m in corners]
    band = Band.coerce(kwargs.get("band"))
    kwargs["band"] = band
    # Defaults that work on lightly damped loops: with declared modes the program is solved on a
    # tightened band, and the margin grows when a round's new points do not lower the verified worst
    # case (AUTO_MARGIN_*); the result reports it.  The tail polytope (rest "auto") is what lets one
    # input settle them: with it, bounding the residual vibration costs settle time (docs/guide/hdd.md: 22
    # everywhere with the bound at level 0.2, 20 without), so the bound is asked for, not imposed.
    modes = pop.mode_ranges(nominal) if pop is not None else ()
    if kwargs.get("objective") is None:
        kwargs["objective"] = "feasibility"
    if kwargs["objective"] == "vibration" and kwargs.get("vibration") is None and modes:
        kwargs["vibration"] = VibrationLimit(modes, level=ROBUST_VIBRATION_LEVEL)
    auto = kwargs.get("band_margin") in (None, "auto")
    if auto:
        kwargs["band_margin"] = AUTO_MARGIN_START if modes else 0.0
    hint = kwargs.pop("incumbent", None)
    # Rounds ask only the primary solver: an infeasible probe it cannot certify itself is left
    # uncertified (it still brackets the search), since a fallback certificate over dozens of
    # lightly damped plants costs a minute a probe and the rounds only need the design set's minimum.
    # The returned round's minimum is certified once at the end (_certify).
    fallback = kwargs.pop("fallback", "clarabel")
    # Every option checked once, before the first round runs; each round changes only the design set,
    # the incumbent and the band margin.
    problem = SettleProblem.create(H, fallback=None, **kwargs).with_(certify_real_band=False)
    step = Trajectory(np.array([0.0, band.target]))
    never = np.iinfo(np.int64).max
    added: list[int] = []
    seen = {plant_key(p) for p in (H, *design)}  # a point already designed for is not added again
    best: tuple[int, int, SettleBound, np.ndarray, VerifiedOn | None, list[tuple[System, int]]] | None = None
    offenders: list[list[str]] = []  # the worst points of each round, for the stall report
    last: SettleBound | None = None
    rounds = 0

    def check(r: np.ndarray, r_ss: float) -> tuple[int, np.ndarray, list[tuple[System, int]], VerifiedOn | None]:
        """The verified worst k_s of an input, each member's k_s, the points worst first, the record."""
        t0 = time.perf_counter()
        try:
            return _check(r, r_ss)
        finally:
            clock["verify_s"] += time.perf_counter() - t0

    def _check(r: np.ndarray, r_ss: float) -> tuple[int, np.ndarray, list[tuple[System, int]], VerifiedOn | None]:
        inp = sequence_input(H, r, r_final=r_ss)
        if pop is not None:
            # The proof runs every round: a counterexample it finds between the points joins the design set.
            von = verify_design(
                nominal, pop, inp, step, band=band, grid=grid, search=search, vertices=vertices, certify=True
            )
            worst = never if von.worst_ks is None else von.worst_ks
            return worst, np.asarray(von.member_ks), [(m.system, m.index) for m in von.worst_members], von
        ks = evaluate(verify, [inp], [step], band=band).ks[:, 0, 0]
        order = np.argsort(-np.where(ks < 0, never, ks), kind="stable")
        return int(np.max(np.where(ks < 0, never, ks))), ks, [(verify[int(i)], int(i)) for i in order], None

    prev_worst: int | None = None  # the last round's verified worst case
    stalls = 0  # rounds in a row that did not lower it
    for rounds in range(1, max_rounds + 1):
        # The design set only grows, so its minimum k_s never falls: the last round's is the next one's
        # starting bracket (the search then skips the probes below it that the last round decided).
        t0 = time.perf_counter()
        res = last = set_settle_time(problem.with_(plants=tuple(design), incumbent=hint))
        clock["solve_s"] += time.perf_counter() - t0
        if res.ks is not None and problem.horizon is not None:
            hint = res.ks  # (with an automatic horizon an int incumbent would also decide the horizon)
        if res.r is None:
            break
        worst, ks, cands, von = check(res.r, res.r_ss)
        if progress is not None:
            w = "never" if worst == never else worst
            progress(
                f"round {rounds}: design set of {len(design) + 1} plants, its minimum {res.ks} on the solve band, "
                f"verified worst {w} over {len(ks)} members and the set's points"
            )
        M = res.spec.horizon
        offenders.append([label(i, pop is not None, von, n) for n, (_, i) in enumerate(cands[:STALL_POINTS])])
        if best is None or worst < best[0]:
            best = (worst, rounds, res, ks, von, cands)
        if res.ks is not None and worst <= res.ks:
            break
        # Stalled: STALL_ROUNDS rounds in a row whose new points did not lower the verified worst case
        # (such rounds are common while the cutting planes still fill in the set's corners).
        stalls = stalls + 1 if prev_worst is not None and worst >= prev_worst else 0
        prev_worst = worst
        if auto and res.ks is not None and stalls >= STALL_ROUNDS:
            # The new points did not help: what fails lies between the points.  Size the next margin
            # from how far the worst points leave the band just after the target.
            _, _, excess, _ = violations([p for p, _ in cands[:STALL_POINTS]], res.r, res.r_ss, res.ks, band, M)
            grow = min(max(excess, AUTO_MARGIN_STEP / 2), AUTO_MARGIN_STEP)
            problem = problem.with_(band_margin=min(AUTO_MARGIN_MAX, problem.band_margin + grow))
        new = fresh_points(cands, seen, add_per_round, key=lambda c: plant_key(c[0]))
        if not new:
            break
        added += [i for _, i in new]
        design += [p for p, _ in new]
    if best is None:
        assert last is not None
        ver = _verification(len(verify), None, None, design, rounds, added, 0)
        clock["total_s"] = time.perf_counter() - t_start
        return dataclasses.replace(last, verification=dataclasses.replace(ver, timings=clock))
    worst, chosen, res, ks, von, cands = best
    t0 = time.perf_counter()
    res = _certify(res, fallback, problem)
    clock["certify_s"] = time.perf_counter() - t0
    target = res.ks
    if res.ks is not None and worst > res.ks:
        t0, verify_before = time.perf_counter(), clock["verify_s"]
        relaxed = _relax(design, res, worst, check, problem)
        clock["relax_s"] = time.perf_counter() - t0 - (clock["verify_s"] - verify_before)
        if relaxed is not None:
            target, r, seeks, (worst, ks, cands, von) = relaxed
            note = (
                f"the design set's minimum k_s = {res.ks} did not hold over the verification set; the input returned "
                f"settles the design set by {target} and every point checked by {worst}"
            )
            res = dataclasses.replace(res, r=r, seeks=seeks, note="; ".join(x for x in (res.note, note) if x))
    if res.band_margin:
        # The rounds' bound is on the tightened band: prove the design set's bound on the real one.
        if progress is not None:
            progress(f"proving the design set's bound on the real band ({len(res.spec.plants)} plants)")
        t0 = time.perf_counter()
        res = certify_real_band(res, _program(res.spec.plants[1:], res, problem, fallback=fallback))
        clock["certify_s"] += time.perf_counter() - t0
    ver = _verification(len(verify), res, ks, design, rounds, added, chosen, von, target)
    clock["total_s"] = time.perf_counter() - t_start
    ver = dataclasses.replace(ver, band_margin=float(res.band_margin), timings=clock)
    if not ver.agree and res.r is not None:  # cands: the returned input's points, worst first
        ver = dataclasses.replace(
            ver, stall=diagnose(cands[:STALL_POINTS], res, target or 0, band, offenders, pop is not None, von)
        )
    return dataclasses.replace(res, verification=ver)


def _verification(
    members: int,
    res: SettleBound | None,
    ks: np.ndarray | None,
    design: list[System],
    rounds: int,
    added: list[int],
    chosen: int,
    von: VerifiedOn | None = None,
    target: int | None = None,
) -> Verification:
    ok = res is not None and ks is not None and bool(np.all(ks >= 0))
    worst = int(ks.max()) if ok and ks is not None else None
    if von is not None:
        worst = von.worst_ks
    return Verification(
        members=members,
        ks=tuple(int(k) if k >= 0 else None for k in ks) if ks is not None else (),
        worst_ks=worst,
        design_size=len(design) + 1,
        rounds=rounds,
        added=tuple(added),
        agree=bool(worst is not None and res is not None and res.ks is not None and worst <= (target or res.ks)),
        target=target if target is not None else (res.ks if res is not None else None),
        round=chosen,
        guarantee=von.guarantee if von is not None else "sampled",
        verified_on=von,
    )


def _program(plants: Sequence[System], res: SettleBound, problem: SettleProblem, **over: Any) -> Any:
    """A :class:`~.program.SamplesProgram` like the one that gave ``res`` (its spec), over ``plants``."""

    spec = res.spec
    opts: dict[str, Any] = dict(
        plants=list(plants), horizon=spec.horizon, objective=spec.objective, rest=spec.rest, band=problem.band,
        solver=problem.solver, fallback=None, time_limit=problem.time_limit, vibration=spec.vibration,
    )  # fmt: skip
    return SamplesProgram(spec.plants[0], **(opts | over))


def _certify(res: SettleBound, fallback: str | None, problem: SettleProblem) -> SettleBound:
    """``res`` with its lower bound certified by ``fallback`` when the primary solver left it unproved."""
    if res.status == "optimal" or res.ks is None or res.ks < 1 or fallback is None or res.params is None:
        return res
    p = res.params
    # res.spec.plants is the design set res was solved on (the returned round's, not the last round's)
    given = problem.time_limit
    time_limit = min(get("programs.certify_time_limit"), get("programs.time_limit") if given is None else given)
    prog = _program(res.spec.plants[1:], res, problem, fallback=fallback, time_limit=time_limit)
    dec = prog.feasible(res.ks - 1, band=p.band, r_max=p.r_max, slew_max=p.slew_max)
    if dec.verdict == "infeasible" and dec.certificate is not None and dec.certificate.checked:
        return dataclasses.replace(res, status="optimal", certificate=dec.certificate)
    return res


def _relax(
    design: list[System], res: SettleBound, worst: int, check: Any, problem: SettleProblem
) -> tuple[int, np.ndarray, tuple, tuple] | None:
    """The first ``k`` above the design set's minimum whose input holds over the verification set.

    The minimum ``k_s`` of the design set is a lower bound and the best verified worst case an upper
    one; an input solved for a slightly longer settle time keeps room that the cutting planes at the
    minimum could not find.  Returns ``(k, r, seeks, check(r))`` or ``None``.
    """
    assert res.ks is not None and res.params is not None
    p = res.params
    prog = _program(design, res, problem)
    for k in range(res.ks + 1, min(worst, res.ks + RELAX_STEPS + 1)):
        dec = prog.feasible(k, band=p.band, r_max=p.r_max, slew_max=p.slew_max)
        if dec.r is None:
            continue
        out = check(dec.r, res.r_ss)
        if out[0] <= k:
            return k, dec.r, dec.seeks, out
    return None
