"""The ``fixed_order`` method of a study: one low-order filter designed on the population, run on every member.

The filter is designed by :func:`optseek.fixed_order.design_inverse` for one
trajectory (option ``d``, default the spec's first), with every stable
member as the verification set, then evaluated like a closed-form inverse on
every member at every ``d`` of the spec.  The design (``num``, ``den``, the
cutting-plane record and the solver report) goes into the study's metadata.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import OptseekError
from ..fixed_order import design_inverse
from .rows import Prepared, Task, evaluated_rows, row

__all__ = ["fixed_order_rows"]


def fixed_order_rows(prep: Prepared, task: Task) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Design the filter on the task's members and return one row per member and ``d``.

    Parameters
    ----------
    prep : Prepared
        The study's problem, band and trajectories.
    task : Task
        The fixed-order task.

    Returns
    -------
    tuple
        ``(rows, info)``.
    """

    spec, j = prep.spec, task.method
    # The study proves its rows for every instant itself (its own intersample option), not the design.
    o: dict[str, Any] = {"intersample": False} | dict(spec.methods[j].options)
    everyone = spec.population.members(prep.problem, task.members)
    members = [m for m in everyone if m.system.is_stable]
    d_design = o.pop("d", spec.d[0])
    label = spec.methods[j].label
    try:
        whole = len(members) == len(everyone) == spec.population.count  # verified over the population's set
        verify: Any = spec.population if whole else [m.system for m in members]
        res = design_inverse(prep.problem, verify, d=d_design, band=prep.band, **o)
    except OptseekError as e:
        rows = [row(prep, m, j, d, label, None, f"failed: {e}") for m in everyone for d in spec.d]
        return rows, {"method": j, "error": str(e)}
    info = {
        "method": j,
        "kind": "fixed_order",
        "design_method": res.method,
        "num": res.num,
        "den": res.den,
        "d": d_design,
        "rounds": res.rounds,
        "design_size": res.design_size,
        "design_ks": res.design_ks,
        "worst_verified_ks": res.worst_ks,
        "agree": res.worst_ks is not None and res.worst_ks == res.k_target,
        "solver": res.solver.to_dict(),
    }
    info = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in info.items()}
    if not res.success:
        status = f"failed: {res.note or res.solver.status}"
        return [row(prep, m, j, d, label, None, status) for m in everyone for d in spec.d], info
    return evaluated_rows(prep, everyone, [(j, label, res.inverse)]), info
