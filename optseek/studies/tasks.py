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
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import OptseekError, UnboundedInputWarning
from ..population import Population
from ..problem import Problem, load_problem
from ..settle import Band
from ..trajectories import Trajectory, bang_bang
from ..vibration import VibrationLimit
from .spec import StudyError, StudySpec
from .store import row_key

__all__ = ["DEFAULT_DESIGN_MEMBERS", "Task", "evaluated_rows", "prepare", "run_task", "tasks_of"]

#: Members in the robust program's first design set (besides the nominal model).
DEFAULT_DESIGN_MEMBERS = 3
#: The status of a member whose loop is unstable (it cannot run any input).
UNSTABLE = "failed: the member's loop is unstable"
#: The method label of the robust settle program's rows.
ROBUST = "min_ks(robust)"


@dataclass(frozen=True)
class Task:
    """One unit of work: ``kind`` is ``"closed"``, ``"program"``, ``"robust"`` or ``"fixed_order"``."""

    kind: str
    members: tuple[int, ...]
    method: int = -1  # the spec's method index (programs); closed-form tasks run every closed-form method

    def keys(self, spec: StudySpec) -> list[str]:
        """The row keys this task writes."""
        if self.kind == "closed":
            closed = [j for j, m in enumerate(spec.methods) if m.is_closed_form]
            return [row_key(i, j, d) for i in self.members for j in closed for d in spec.d]
        if self.kind == "fixed_order":
            return [row_key(i, self.method, d) for i in self.members for d in spec.d]
        return [row_key(i, self.method, None) for i in self.members]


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
    if spec.architecture != "ffcli" and pb.loop is None:
        raise StudyError(f"architecture = {spec.architecture!r} needs a problem with a [loop]; {pb.name} has H_CL only")
    # What the closed-form methods invert: H_CL for FFCLI, the nominal plant for FFPI/FFMPI.
    base = pb.system if pb.loop is None or spec.architecture == "ffcli" else pb.loop.plant
    trajs = tuple(bang_bang(d, final=band.target) for d in spec.d)
    designs = []
    for j, m in enumerate(spec.methods):
        if m.name in ("min_ks", "fixed_order"):
            _check_options(j, m.name, m.options, pb, spec)
            continue
        if not m.is_closed_form:
            continue
        try:
            with warnings.catch_warnings():  # Method 1's unbounded-input warning: its rows say it fails
                warnings.simplefilter("ignore", UnboundedInputWarning)
                designs.append((j, METHODS[m.name](base, **m.options)))
        except TypeError as e:
            raise StudyError(f"methods[{j}] ({m.name}): {e}") from None
        except OptseekError as e:
            raise StudyError(f"methods[{j}] ({m.name}): {e}") from None
    if len(_CACHE) > 8:
        _CACHE.clear()
    out = _CACHE[key] = Prepared(spec, pb, band, trajs, tuple(designs))
    return out


def _modes_limit(population: Population, pb: Any) -> VibrationLimit:
    """The population's declared modes for the ``"vibration"`` objective (no level), or a clear error."""
    return VibrationLimit(population.declared_modes(pb, needed_by="objective = 'vibration'"), level=None)


def _check_options(j: int, name: str, opts: dict[str, Any], pb: Any, spec: StudySpec) -> None:
    """A program's or a fixed-order design's option values, checked by the functions that take them."""
    from ..fixed_order.design import _check, _check_counts

    try:
        _check_counts(design_members=opts.get("design_members"), max_rounds=opts.get("max_rounds"))
        if name == "min_ks":
            from ..programs import SettleProgram
            from ..programs.program import DEFAULT_HORIZON, margin_band

            objective = opts.get("objective", "feasibility")
            vib = _modes_limit(spec.population, pb) if objective == "vibration" else None
            prog = SettleProgram(
                pb.system,
                horizon=opts.get("horizon", DEFAULT_HORIZON),
                objective=objective,
                rest=opts.get("rest", "auto"),
                vibration=vib,
            )
            prog.probe(1, r_max=opts.get("r_max"), slew_max=opts.get("slew_max"))
            margin_band(pb.band, opts.get("band_margin", 0.0))
        else:
            _check(opts["order"], opts.get("kp"), opts.get("d", spec.d[0]), opts.get("r_max"),
                   opts.get("method", "best"), "recursion")  # fmt: skip
    except OptseekError as e:
        raise StudyError(f"methods[{j}] ({name}): {e}") from None


def _row(
    prep: Prepared,
    member: Any,
    j: int,
    d: int | None,
    method: str,
    ks: int | None,
    status: str,
    *,
    kp: int | None = None,
    peak_r: float | None = None,
) -> dict[str, Any]:
    """One row of the results table (``ts_ms`` from ``ks``, the key from member, method and ``d``)."""
    spec = prep.spec
    cols = {c: member.params.get(c) for c in spec.population.columns}
    return cols | {
        "key": row_key(member.index, j, d),
        "member": member.index,
        "member_params": json.dumps(member.params, sort_keys=True),
        "method": method,
        "params": spec.methods[j].params,
        "d": d,
        "ks": ks,
        "ts_ms": None if ks is None else 1e3 * (ks * prep.problem.dt),
        "kp": kp,
        "peak_r": peak_r,
        "status": status,
    }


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
        from .fixed import fixed_order_rows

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


def evaluated_rows(prep: Prepared, everyone: list[Any], designs: list[tuple[int, str, Any]]) -> list[dict[str, Any]]:
    """One row per member, design ``(method index, label, Inverse)`` and ``d``, by one batch evaluation."""
    from ..batch import evaluate

    spec = prep.spec
    ffcli = spec.architecture == "ffcli"
    members = [m for m in everyone if (m.system.is_stable if ffcli else m.loop is not None)]
    kept = {m.index for m in members}
    rows = [
        _row(prep, m, j, d, label, None, UNSTABLE, kp=design.kp)
        for m in everyone
        if m.index not in kept
        for j, label, design in designs
        for d in spec.d
    ]
    if not members:
        return rows
    plants = [m.system if ffcli else m.loop for m in members]
    res = evaluate(
        plants, [d for _, _, d in designs], list(prep.trajectories), band=prep.band, architecture=spec.architecture
    )
    for p, m in enumerate(members):
        for jj, (j, label, design) in enumerate(designs):
            for k, d in enumerate(spec.d):
                ks = int(res.ks[p, jj, k])
                peak = float(res.peak_r[p, jj, k])
                status = "ok" if ks >= 0 else "failed: " + res.reasons.get((p, jj, k), "no settle time")
                rows.append(
                    _row(
                        prep,
                        m,
                        j,
                        d,
                        label,
                        ks if ks >= 0 else None,
                        status,
                        kp=design.kp,
                        peak_r=peak if np.isfinite(peak) else None,
                    )
                )
    return rows


def _program_kw(prep: Prepared, j: int) -> dict[str, Any]:
    o = prep.spec.methods[j].options
    kw: dict[str, Any] = {
        k: o[k] for k in ("r_max", "slew_max", "horizon", "objective", "band_margin", "rest") if k in o
    }
    if o.get("objective") == "vibration":
        kw["vibration"] = _modes_limit(prep.spec.population, prep.problem)
    return kw | {"band": prep.band, "sensitivity_gains": None}


def _program(prep: Prepared, task: Task) -> list[dict[str, Any]]:
    from ..programs import min_settle_time

    spec, j = prep.spec, task.method
    rows = []
    for m in spec.population.members(prep.problem, task.members):
        try:
            res = min_settle_time(m.system, **_program_kw(prep, j))
            rows.append(_row(prep, m, j, None, "min_ks", res.ks, res.status, peak_r=res.peak_r))
        except OptseekError as e:
            rows.append(_row(prep, m, j, None, "min_ks", None, f"failed: {e}"))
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
        return [_row(prep, m, j, None, ROBUST, None, f"failed: {e}") for m in everyone], {"method": j, "error": str(e)}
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
        _row(prep, m, j, None, ROBUST, ks_of.get(m.index), status if m.index in ks_of else UNSTABLE, peak_r=res.peak_r)
        for m in everyone
    ]
    return rows, info
