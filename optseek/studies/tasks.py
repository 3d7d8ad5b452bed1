"""The work of a study, cut into tasks a worker runs from the spec alone (picklable, deterministic).

A task is a chunk of members for the closed-form inverses (one batch
evaluation: every method on every ``d`` on every member of the chunk), or a
task of a registered study method (:mod:`optseek.studies.registry`: the settle program per
member or robust, the fixed-order filter, or a method of your own).
:func:`run_task` returns the task's rows; only the process that drives the
study writes them.
"""

from __future__ import annotations

import time
from typing import Any

from ..plugins import load_plugins
from .methods import DEFAULT_DESIGN_MEMBERS
from .registry import STUDY_METHODS
from .rows import Prepared, Task, evaluated_rows, prepare
from .spec import StudySpec

__all__ = ["DEFAULT_DESIGN_MEMBERS", "Task", "evaluated_rows", "prepare", "run_task", "tasks_of"]


def tasks_of(spec: StudySpec) -> list[Task]:
    """Every task of the study, in a fixed order.

    Parameters
    ----------
    spec : StudySpec
        The spec.

    Returns
    -------
    list of Task
    """
    n, c = spec.population.count, spec.chunk
    chunks = [tuple(range(a, min(a + c, n))) for a in range(0, n, c)]
    out = []
    if any(m.is_closed_form for m in spec.methods):
        out += [Task("closed", ch) for ch in chunks]
    for j, m in enumerate(spec.methods):
        if not m.is_closed_form:
            out += STUDY_METHODS[m.name].tasks(spec, j)
    return out


def run_task(spec_dict: dict[str, Any], task: Task) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Run one task from the spec's dict (what a worker receives); returns ``(rows, info)``.

    Parameters
    ----------
    spec_dict : dict
        The spec.
    task : Task
        The task.

    Returns
    -------
    tuple
        ``(rows, info)``.
    """
    load_plugins()  # a worker process registers the plugins' methods and kinds before it reads the spec
    spec = StudySpec.from_dict(spec_dict)
    prep = prepare(spec)
    t0 = time.perf_counter()
    info: dict[str, Any] = {}
    if task.kind == "closed":
        rows = _closed(prep, task)
    else:
        rows, info = STUDY_METHODS[spec.methods[task.method].name].run(prep, task)
    per = (time.perf_counter() - t0) / max(len(rows), 1)
    for r in rows:
        r["eval_s"] = per
    return rows, info


def _closed(prep: Prepared, task: Task) -> list[dict[str, Any]]:
    everyone = prep.spec.population.members(prep.problem, task.members)
    return evaluated_rows(prep, everyone, [(j, design.label, design) for j, design in prep.designs])
