"""The work of a study, cut into tasks a worker runs from the spec alone (picklable, deterministic).

A task is a chunk of members for the closed-form inverses (one batch
evaluation: every method on every ``d`` on every member of the chunk), a
chunk of members for a per-member settle program, or the robust settle
program, which designs one input on a growing design set and verifies it on
every member (a cutting-plane loop).  :func:`run_task` returns the task's rows;
only the process that drives the study writes them.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..errors import OptseekError
from .fixed import fixed_order_rows
from .rows import UNSTABLE, Prepared, Task, evaluated_rows, modes_limit, prepare, row
from .spec import StudySpec

__all__ = ["DEFAULT_DESIGN_MEMBERS", "Task", "evaluated_rows", "prepare", "run_task", "tasks_of"]

#: Members in the robust program's first design set (besides the nominal model).
DEFAULT_DESIGN_MEMBERS = 3
#: The method label of the robust settle program's rows.
ROBUST = "min_ks(robust)"


def tasks_of(spec: StudySpec) -> list[Task]:
    """Every task of the study, in a fixed order."""
    n, c = spec.population.count, spec.chunk
    chunks = [tuple(range(a, min(a + c, n))) for a in range(0, n, c)]
    out = []
    if any(m.is_closed_form for m in spec.methods):
        out += [Task("closed", ch) for ch in chunks]
    for j, m in enumerate(spec.methods):
        if m.is_fixed_order:
            out.append(Task("fixed_order", tuple(range(n)), j))
        elif m.is_program:
            if m.options.get("robust", False):
                out.append(Task("robust", tuple(range(n)), j))
            else:
                # One member per task: a program takes seconds to a minute (ieej_hdd), and the store and
                # the progress bar move once per task.
                out += [Task("program", (i,), j) for i in range(n)]
    return out


def run_task(spec_dict: dict[str, Any], task: Task) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Run one task from the spec's dict (what a worker receives); returns ``(rows, info)``."""
    spec = StudySpec.from_dict(spec_dict)
    prep = prepare(spec)
    t0 = time.perf_counter()
    if task.kind == "closed":
        rows = _closed(prep, task)
        info: dict[str, Any] = {}
    elif task.kind == "program":
        rows = _program(prep, task)
        info = {}
    elif task.kind == "fixed_order":
        rows, info = fixed_order_rows(prep, task)
    else:
        rows, info = _robust(prep, task)
    per = (time.perf_counter() - t0) / max(len(rows), 1)
    for r in rows:
        r["eval_s"] = per
    return rows, info


def _closed(prep: Prepared, task: Task) -> list[dict[str, Any]]:
    everyone = prep.spec.population.members(prep.problem, task.members)
    return evaluated_rows(prep, everyone, [(j, design.label, design) for j, design in prep.designs])


def _program_kw(prep: Prepared, j: int) -> dict[str, Any]:
    o = prep.spec.methods[j].options
    kw: dict[str, Any] = {
        k: o[k] for k in ("r_max", "slew_max", "horizon", "objective", "band_margin", "rest") if k in o
    }
    if o.get("objective") == "vibration":
        kw["vibration"] = modes_limit(prep.spec.population, prep.problem)
    return kw | {"band": prep.band, "sensitivity_gains": None}


def _program(prep: Prepared, task: Task) -> list[dict[str, Any]]:
    from ..programs import min_settle_time

    spec, j = prep.spec, task.method
    rows = []
    for m in spec.population.members(prep.problem, task.members):
        try:
            res = min_settle_time(m.system, **_program_kw(prep, j))
            rows.append(row(prep, m, j, None, "min_ks", res.ks, res.status, peak_r=res.peak_r))
        except OptseekError as e:
            rows.append(row(prep, m, j, None, "min_ks", None, f"failed: {e}"))
    return rows


def _robust(prep: Prepared, task: Task) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """One input for the whole population: designed on a growing set, verified on every member."""
    from ..programs.robust import MAX_ROUNDS, robust_settle_time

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
