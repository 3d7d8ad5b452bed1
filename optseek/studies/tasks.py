"""The work of a study, cut into tasks a worker runs from the spec alone (picklable, deterministic).

A task is a chunk of members for the closed-form inverses (one batch
evaluation: every method on every ``d`` on every member of the chunk), a
chunk of members for a per-member settle program, or the robust settle
program, which designs one input on a growing design set and verifies it on
every member (a cutting-plane loop).  :func:`run_task` returns the task's rows;
only the process that drives the study writes them.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import OptseekError
from ..problem import Problem, load_problem
from ..settle import Band
from ..trajectories import Trajectory, bang_bang
from .spec import StudyError, StudySpec
from .store import row_key

__all__ = ["DEFAULT_DESIGN_MEMBERS", "DEFAULT_MAX_ROUNDS", "Task", "prepare", "run_task", "tasks_of"]

#: Members in the robust program's first design set (besides the nominal model).
DEFAULT_DESIGN_MEMBERS = 3
#: Cutting-plane rounds of the robust program before it reports what it has.
DEFAULT_MAX_ROUNDS = 8
#: Worst verified members added to the design set per round.
ADD_PER_ROUND = 3


@dataclass(frozen=True)
class Task:
    """One unit of work: ``kind`` is ``"closed"``, ``"program"`` or ``"robust"``."""

    kind: str
    members: tuple[int, ...]
    method: int = -1  # the spec's method index (programs); closed-form tasks run every closed-form method

    def keys(self, spec: StudySpec) -> list[str]:
        """The row keys this task writes."""
        if self.kind == "closed":
            closed = [j for j, m in enumerate(spec.methods) if not m.is_program]
            return [row_key(i, j, d) for i in self.members for j in closed for d in spec.d]
        return [row_key(i, self.method, None) for i in self.members]


def tasks_of(spec: StudySpec) -> list[Task]:
    """Every task of the study, in a fixed order."""
    n, c = spec.population.count, spec.chunk
    chunks = [tuple(range(a, min(a + c, n))) for a in range(0, n, c)]
    out = []
    if any(not m.is_program for m in spec.methods):
        out += [Task("closed", ch) for ch in chunks]
    for j, m in enumerate(spec.methods):
        if m.is_program:
            if m.options.get("robust", False):
                out.append(Task("robust", tuple(range(n)), j))
            else:
                out += [Task("program", ch, j) for ch in chunks]
    return out


@dataclass(frozen=True)
class Prepared:
    """What every task of a study needs, built once per process: problem, band, trajectories, designs."""

    spec: StudySpec
    problem: Problem
    band: Band
    trajectories: tuple[Trajectory, ...]
    designs: tuple[tuple[int, Any], ...]  # (method index, Inverse) of the closed-form methods


_CACHE: dict[str, Prepared] = {}


def prepare(spec: StudySpec) -> Prepared:
    """Load the problem and design every closed-form inverse on the nominal model (checked: errors name the method)."""
    key = json.dumps(spec.to_dict(), sort_keys=True, default=str)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    from ..inverses import METHODS

    try:
        pb = load_problem(spec.problem)
    except OptseekError as e:
        raise StudyError(f"problem: {e}") from None
    band = pb.band if spec.band is None else Band.fraction(spec.band, step=pb.band.target)
    trajs = tuple(bang_bang(d, final=band.target) for d in spec.d)
    designs = []
    for j, m in enumerate(spec.methods):
        if m.is_program:
            continue
        try:
            designs.append((j, METHODS[m.name](pb.system, **m.options)))
        except TypeError as e:
            raise StudyError(f"methods[{j}] ({m.name}): {e}") from None
        except OptseekError as e:
            raise StudyError(f"methods[{j}] ({m.name}): {e}") from None
    if len(_CACHE) > 8:
        _CACHE.clear()
    out = _CACHE[key] = Prepared(spec, pb, band, trajs, tuple(designs))
    return out


def _member_cols(spec: StudySpec, member: Any) -> dict[str, Any]:
    cols = {c: member.params.get(c) for c in spec.population.columns}
    return cols | {"member": member.index, "member_params": json.dumps(member.params, sort_keys=True)}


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
    else:
        rows, info = _robust(prep, task)
    per = (time.perf_counter() - t0) / max(len(rows), 1)
    for r in rows:
        r["eval_s"] = per
    return rows, info


def _closed(prep: Prepared, task: Task) -> list[dict[str, Any]]:
    from ..batch import evaluate

    spec = prep.spec
    members = spec.population.members(prep.problem, task.members)
    res = evaluate([m.system for m in members], [d for _, d in prep.designs], list(prep.trajectories), band=prep.band)
    rows = []
    for p, m in enumerate(members):
        base = _member_cols(spec, m)
        for jj, (j, design) in enumerate(prep.designs):
            for k, d in enumerate(spec.d):
                ks = int(res.ks[p, jj, k])
                rows.append(
                    base
                    | {
                        "key": row_key(m.index, j, d),
                        "method": design.label,
                        "params": spec.methods[j].params,
                        "d": d,
                        "ks": ks if ks >= 0 else None,
                        "ts_ms": 1e3 * ks * res.dt if ks >= 0 else None,
                        "kp": design.kp,
                        "peak_r": float(res.peak_r[p, jj, k]) if np.isfinite(res.peak_r[p, jj, k]) else None,
                        "status": "ok" if ks >= 0 else "failed: " + res.reasons.get((p, jj, k), "no settle time"),
                    }
                )
    return rows


def _program_kw(prep: Prepared, j: int) -> dict[str, Any]:
    o = prep.spec.methods[j].options
    kw = {k: o[k] for k in ("r_max", "slew_max", "horizon", "objective") if k in o}
    return kw | {"band": prep.band, "sensitivity_gains": None}


def _program(prep: Prepared, task: Task) -> list[dict[str, Any]]:
    from ..programs import min_settle_time

    spec, j = prep.spec, task.method
    rows = []
    for m in spec.population.members(prep.problem, task.members):
        row = _member_cols(spec, m) | {"key": row_key(m.index, j, None), "method": "min_ks"}
        row |= {"params": spec.methods[j].params, "d": None, "kp": None}
        try:
            res = min_settle_time(m.system, **_program_kw(prep, j))
            row |= {"ks": res.ks, "ts_ms": None if res.ts is None else 1e3 * res.ts, "peak_r": res.peak_r}
            row["status"] = res.status
        except OptseekError as e:
            row |= {"ks": None, "ts_ms": None, "peak_r": None, "status": f"failed: {e}"}
        rows.append(row)
    return rows


def _robust(prep: Prepared, task: Task) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """One input for the whole population: design on a growing set, verify on every member (cutting planes)."""
    from ..batch import evaluate
    from ..inverses.base import sequence_input
    from ..programs import min_settle_time

    spec, j = prep.spec, task.method
    o = spec.methods[j].options
    members = spec.population.members(prep.problem, task.members)
    H = prep.problem.system
    n = len(members)
    first = int(o.get("design_members", DEFAULT_DESIGN_MEMBERS))
    design = sorted({round(float(x)) for x in np.linspace(0, n - 1, min(first, n))})
    step = Trajectory(np.array([0.0, prep.band.target]))
    rounds, res, ks_all = 0, None, np.full(n, -1)
    for rnd in range(1, int(o.get("max_rounds", DEFAULT_MAX_ROUNDS)) + 1):
        rounds = rnd
        res = min_settle_time(H, plants=[members[i].system for i in design], **_program_kw(prep, j))
        if res.r is None:
            break
        ev = evaluate([m.system for m in members], [sequence_input(H, res.r, r_final=res.r_ss)], [step], band=prep.band)
        ks_all = ev.ks[:, 0, 0]
        worst = np.where(ks_all < 0, np.iinfo(np.int64).max, ks_all)
        if res.ks is not None and worst.max() <= res.ks:
            break
        order = [int(i) for i in np.argsort(-worst, kind="stable") if int(i) not in design]
        if not order:
            break
        design = sorted(design + order[:ADD_PER_ROUND])
    assert res is not None
    verified = bool(res.ks is not None and np.all(ks_all >= 0) and ks_all.max() <= res.ks)
    info = {
        "method": j,
        "rounds": rounds,
        "design_size": len(design) + 1,  # the nominal model is always in the design set
        "design_ks": res.ks,
        "design_status": res.status,
        "worst_verified_ks": None if np.any(ks_all < 0) else int(ks_all.max()),
        "agree": verified,
    }
    status = f"robust: {res.status}, design set {len(design) + 1}, {rounds} rounds" + ("" if verified else ", disagree")
    rows = []
    for i, m in enumerate(members):
        ks = int(ks_all[i])
        row = _member_cols(spec, m) | {"key": row_key(m.index, j, None), "method": "min_ks(robust)"}
        row |= {"params": spec.methods[j].params, "d": None, "kp": None, "ks": ks if ks >= 0 else None}
        row |= {"ts_ms": 1e3 * ks * H.dt if ks >= 0 else None, "peak_r": res.peak_r, "status": status}
        rows.append(row)
    return rows, info
