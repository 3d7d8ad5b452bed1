"""The study methods ``min_ks`` and ``fixed_order``, declared in the registry (:mod:`optseek.studies.registry`).

``min_ks`` is the settle program (:func:`optseek.programs.min_settle_time`): one task
per member, or with ``robust = true`` one task that designs one input on a growing design
set and verifies it on every member (:func:`optseek.programs.robust_settle_time`).
``fixed_order`` designs one low-order filter for the population (:mod:`.fixed`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import OptseekError
from ..fixed_order.problem import FixedOrderProblem, check_counts
from ..programs import SettleProgram, min_settle_time
from ..programs.program import DEFAULT_HORIZON, margin_band
from ..programs.robust import MAX_ROUNDS, robust_settle_time
from .fixed import fixed_order_rows
from .registry import StudyMethod, register_study_method
from .rows import UNSTABLE, Prepared, Task, modes_limit, require_member_plant, row
from .spec import FIXED_ORDER_OPTIONS, PROGRAM_OPTIONS, StudySpec

__all__ = ["DEFAULT_DESIGN_MEMBERS", "FIXED_ORDER", "MIN_KS", "ROBUST"]

#: Members in the robust program's first design set (besides the nominal model).
DEFAULT_DESIGN_MEMBERS = 3
#: The method label of the robust settle program's rows.
ROBUST = "min_ks(robust)"


def _program_tasks(spec: StudySpec, j: int) -> list[Task]:
    n = spec.population.count
    if spec.methods[j].options.get("robust", False):
        return [Task("robust", tuple(range(n)), j)]
    # One member per task: a program takes seconds to a minute (ieej_hdd), and the store and the
    # progress bar move once per task.
    return [Task("program", (i,), j) for i in range(n)]


def _check_program(opts: Mapping[str, Any], pb: Any, spec: StudySpec) -> None:
    """The program's option values, checked by the functions that take them."""
    check_counts(design_members=opts.get("design_members"), max_rounds=opts.get("max_rounds"))
    objective = opts.get("objective", "feasibility")
    vib = modes_limit(spec.population, pb) if objective == "vibration" else None
    prog = SettleProgram(
        pb.system,
        horizon=opts.get("horizon", DEFAULT_HORIZON),
        objective=objective,
        rest=opts.get("rest", "auto"),
        vibration=vib,
    )
    prog.probe(1, r_max=opts.get("r_max"), slew_max=opts.get("slew_max"))
    margin_band(pb.band, opts.get("band_margin", 0.0))


def _run_program(prep: Prepared, task: Task) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    if task.kind == "robust":
        return _robust(prep, task)
    return _program(prep, task), {}


def _program_kw(prep: Prepared, j: int) -> dict[str, Any]:
    o = prep.spec.methods[j].options
    kw: dict[str, Any] = {
        k: o[k] for k in ("r_max", "slew_max", "horizon", "objective", "band_margin", "rest") if k in o
    }
    if o.get("objective") == "vibration":
        kw["vibration"] = modes_limit(prep.spec.population, prep.problem)
    return kw | {"band": prep.band, "sensitivity_gains": None}


def _program(prep: Prepared, task: Task) -> list[dict[str, Any]]:

    spec, j = prep.spec, task.method
    rows = []
    for m in spec.population.members(prep.problem, task.members):
        try:
            res = min_settle_time(m.system, **_program_kw(prep, j))
            out = row(prep, m, j, None, "min_ks", res.ks, res.status, peak_r=res.peak_r)
        except OptseekError as e:
            out = row(prep, m, j, None, "min_ks", None, f"failed: {e}")
        if spec.intersample:
            out["ks_between"] = _min_ks_between(prep, m, j)
        rows.append(out)
    return rows


def _min_ks_between(prep: Prepared, member: Any, j: int) -> int | None:
    """The member's own minimum for every instant (``min_settle_time`` on its continuous plant), when proved.

    The program's input is proved for every instant either way (``optimal`` or ``feasible``); an unproved
    or failed one gives ``None``, as a design whose tail cannot be proved does.
    """
    if not member.system.is_stable:
        return None  # its row says so (UNSTABLE or the program's failure); nothing settles it
    require_member_plant(member)
    try:
        res = min_settle_time(member, **_program_kw(prep, j), intersample=prep.spec.intersample)
    except OptseekError:
        return None
    return int(res.ks) if res.ks is not None and res.status in ("optimal", "feasible") else None


def _robust(prep: Prepared, task: Task) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """One input for the whole population: designed on a growing set, verified on every member."""

    spec, j = prep.spec, task.method
    o = spec.methods[j].options
    everyone = spec.population.members(prep.problem, task.members)
    members = [m for m in everyone if m.system.is_stable]
    H = prep.problem.system
    n = len(members)
    first = int(o.get("design_members", DEFAULT_DESIGN_MEMBERS))
    start = sorted({round(float(x)) for x in np.linspace(0, n - 1, min(first, n))})
    # The whole population, all stable, in FFCLI: verified over its set (vertices, grid, search).
    whole = spec.architecture == "ffcli" and len(members) == len(everyone) == spec.population.count
    verify: Any = spec.population if whole else [m.system for m in members]
    try:
        res = robust_settle_time(
            H,
            verify,
            nominal=prep.problem,
            plants=[members[i].system for i in start],
            max_rounds=int(o.get("max_rounds", MAX_ROUNDS)),
            **_program_kw(prep, j),
        )
    except OptseekError as e:  # e.g. a horizon too short: every member's row says so
        return [row(prep, m, j, None, ROBUST, None, f"failed: {e}") for m in everyone], {"method": j, "error": str(e)}
    v = res.verification
    info = {
        "method": j,
        "rounds": v.rounds,
        "design_size": v.design_size,
        "design_ks": res.ks,
        "design_status": res.status,
        "worst_verified_ks": v.worst_ks,
        "agree": v.agree,
        "peak_r": res.peak_r,
        "guarantee": v.guarantee,
        "verified_on": None if v.verified_on is None else v.verified_on.to_dict(),
        "input": None if res.r is None else {"r": [float(x) for x in res.r], "r_ss": float(res.r_ss)},
    }
    status = f"robust: {res.status}, design set {info['design_size']}, {v.rounds} rounds" + (
        "" if v.agree else ", disagree"
    )
    ks_of = {m.index: v.ks[c] for c, m in enumerate(members)}
    rows = [
        row(prep, m, j, None, ROBUST, ks_of.get(m.index), status if m.index in ks_of else UNSTABLE, peak_r=res.peak_r)
        for m in everyone
    ]
    return rows, info


def _fixed_order_tasks(spec: StudySpec, j: int) -> list[Task]:
    return [Task("fixed_order", tuple(range(spec.population.count)), j)]


def _check_fixed_order(opts: Mapping[str, Any], pb: Any, spec: StudySpec) -> None:
    """The design's option values, checked by the functions that take them."""
    FixedOrderProblem(**{k: v for k, v in opts.items() if k != "d"}, d=opts.get("d", spec.d[0]))


#: The settle program, per member or robust (``robust = true``).
MIN_KS = register_study_method(
    StudyMethod("min_ks", PROGRAM_OPTIONS, _program_tasks, _run_program, per_d=False, check=_check_program)
)
#: One low-order filter designed on the population and run on every member at every ``d``.
FIXED_ORDER = register_study_method(
    StudyMethod(
        "fixed_order",
        FIXED_ORDER_OPTIONS,
        _fixed_order_tasks,
        fixed_order_rows,
        per_d=True,
        required={"order": "order = N (the filter's order)"},
        check=_check_fixed_order,
        architectures=("ffcli",),
        architecture_hint="designs a filter on H_CL",
    )
)
