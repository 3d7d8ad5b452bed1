"""The study method ``adapt``: every member adapted from its own noisy seeks (:mod:`optseek.adapt`).

One task per chunk of members (the store and the progress bar move once per chunk); each member
becomes a :class:`~optseek.adapt.Drive` whose noise seed is spawned from ``(seed, member)``, so a
resumed or distributed study gives the rows an uninterrupted one would.  A row's ``ks`` is the
final design's true ``k_s``; its ``series`` column holds the per-seek record: ``ks_by_seek``
(from the nominal start), ``measured_ks_by_seek``, ``accepted_by_seek``, ``own_optimum``,
``measured_before``, ``measured_after``, ``final`` (the design's JSON form), ``start_d`` and
``start_td`` (the start trajectory's ``d`` and ``t_d``: ``adapt.png`` draws Fig. 18 from methods
that differ in ``start_d``).  The report's ``adapt`` entry has the median and worst
``k_s`` over the members after each seek.

Options: ``law`` (``ident``, ``ilc``, ``inverse``, ``kernel``), ``seeks``, ``noise``, ``runout``,
``r_max``, ``horizon``, ``window``, ``start_d``, ``band_margin``, ``seed``, ``evaluation_seeks``,
``optimum``, ``steps`` (``seeks``' newer name) and ``max_seeks`` (the budget of physical seeks, default
:data:`~optseek.adapt.budget.DEFAULT_MAX_SEEKS`); for ``ident``, ``redesign``, ``robust``, ``order``
and ``model_check``; for ``kernel``, ``taps`` and ``kernel``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..adapt import ADAPT_BAND_MARGIN, DEFAULT_WINDOW, AdaptContext, Drive, adapt_drive, ks_statistic, make_law
from ..adapt.budget import DEFAULT_MAX_SEEKS, check_budget
from ..adapt.run import EVALUATION_SEEKS, check_seeks, resolve_steps
from .registry import StudyMethod, register_study_method
from .rows import UNSTABLE, Prepared, Task, row
from .spec import StudySpec

__all__ = ["ADAPT", "ADAPT_OPTIONS", "CHUNK", "adapt_summary"]

#: Options of the study method ``adapt`` and their types.
ADAPT_OPTIONS: dict[str, type | tuple[type, ...]] = {
    "law": str,
    "seeks": int,
    "noise": (int, float),
    "runout": (int, float),
    "r_max": (int, float),
    "horizon": int,
    "band_margin": (int, float),
    "seed": int,
    "evaluation_seeks": int,
    "optimum": bool,
    "redesign": str,
    "robust": str,
    "order": int,
    "model_check": bool,
    "taps": int,
    "kernel": str,
    "probe": (int, float),
    "window": int,
    "start_d": int,
    "steps": int,
    "max_seeks": int,
}
#: Members per task.
CHUNK = 8
_LAW_OPTIONS = ("redesign", "robust", "order", "model_check", "taps", "kernel", "probe")


def _context(opts: Mapping[str, Any], pb: Any, spec: StudySpec, band: Any) -> AdaptContext:
    return AdaptContext(
        pb,
        spec.population,
        band,
        r_max=opts.get("r_max"),
        horizon=opts.get("horizon", 100),
        band_margin=opts.get("band_margin", ADAPT_BAND_MARGIN),
        window=opts.get("window", DEFAULT_WINDOW),
        start_d=opts.get("start_d"),
    )


def _drive(opts: Mapping[str, Any], pb: Any, spec: StudySpec, band: Any, i: int) -> Drive:
    return Drive.of(
        spec.population,
        pb,
        i,
        band=band,
        noise=opts.get("noise", 0.01),
        runout=opts.get("runout") or None,
        seed=opts.get("seed", 0),
        window=opts.get("window", DEFAULT_WINDOW),
    )


def _check(opts: Mapping[str, Any], pb: Any, spec: StudySpec) -> None:
    """Every value, checked by the functions that take it, before any drive seeks."""
    ctx = _context(opts, pb, spec, pb.band)
    make_law(opts.get("law", "ident"), ctx, **{k: opts[k] for k in _LAW_OPTIONS if k in opts})
    steps = resolve_steps(opts.get("seeks"), opts.get("steps"))
    check_seeks(steps, opts.get("evaluation_seeks", EVALUATION_SEEKS))
    check_budget(opts.get("max_seeks", DEFAULT_MAX_SEEKS), opts.get("evaluation_seeks", EVALUATION_SEEKS))
    # The drive's own options (noise, runout, seed, window) on the nominal loop: a member may be unstable.
    Drive(pb.system, pb.band, noise=opts.get("noise", 0.01), runout=opts.get("runout") or None,
          seed=opts.get("seed", 0), window=opts.get("window", DEFAULT_WINDOW))  # fmt: skip


def _tasks(spec: StudySpec, j: int) -> list[Task]:
    n = spec.population.count
    return [Task("adapt", tuple(range(k, min(k + CHUNK, n))), j) for k in range(0, n, CHUNK)]


def _run(prep: Prepared, task: Task) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    spec, j = prep.spec, task.method
    opts = spec.methods[j].options
    ctx = _context(opts, prep.problem, spec, prep.band)
    law = opts.get("law", "ident")
    law_kw = {k: opts[k] for k in _LAW_OPTIONS if k in opts}
    rows = []
    for i in task.members:
        m = spec.population.member(prep.problem, i)
        if not m.system.is_stable:  # a row that says so; the drive is not adapted (Drive refuses it)
            rows.append(row(prep, m, j, None, "adapt", None, UNSTABLE))
            continue
        drive = _drive(opts, prep.problem, spec, prep.band, i)
        res = adapt_drive(
            drive,
            law,
            ctx,
            steps=resolve_steps(opts.get("seeks"), opts.get("steps")),
            evaluation_seeks=opts.get("evaluation_seeks", EVALUATION_SEEKS),
            optimum=opts.get("optimum", True),
            max_seeks=opts.get("max_seeks", DEFAULT_MAX_SEEKS),
            **law_kw,
        )
        series = {
            # A step the budget did not allow keeps the design: every member has one entry per step asked.
            "ks_by_seek": [res.ks_after_step(k) for k in range(res.steps_asked + 1)],
            "measured_ks_by_seek": list(res.measured_ks_by_seek),
            "seeks_by_step": list(res.seeks_by_step),
            "physical_seeks": res.physical_seeks,
            "accepted_by_seek": list(res.accepted_by_seek),
            "own_optimum": res.own_optimum,
            "measured_before": res.measured_before,
            "measured_after": res.measured_after,
            "final": res.final.to_dict(),
            "start_d": ctx.start().d,
            "start_td": ctx.start_td(),
        }
        peak = float(np.max(np.abs(res.final.sequence(ctx.window))))
        status = "ok" if res.final_ks is not None else "failed: the final design does not provably settle"
        rows.append(row(prep, m, j, None, "adapt", res.final_ks, status, peak_r=peak, series=series))
    return rows, {}


def adapt_summary(df: Any) -> list[dict[str, Any]]:
    """Per ``adapt`` method of a results table: the median and worst true ``k_s`` after each seek.

    Parameters
    ----------
    df : pandas.DataFrame
        A study's results (:meth:`~optseek.studies.Study.to_pandas`).

    Returns
    -------
    list of dict
        ``params``, ``members``, ``median_ks_by_seek``, ``worst_ks_by_seek`` and the own optima's
        ``own_optimum`` (``median``, ``worst``), one per ``adapt`` entry of the spec.
    """
    if "series" not in df or "adapt" not in set(df["method"]):
        return []
    out = []
    for params, g in df[df["method"] == "adapt"].groupby("params", sort=False):
        series = [json.loads(x) for x in g["series"] if isinstance(x, str)]
        if not series:
            continue
        n = min(len(x["ks_by_seek"]) for x in series)
        by_seek = [[x["ks_by_seek"][k] for x in series] for k in range(n)]
        own = [x["own_optimum"] for x in series]
        out.append(
            {
                "params": json.loads(params),
                "members": len(series),
                "median_ks_by_seek": [ks_statistic(v, "median") for v in by_seek],
                "worst_ks_by_seek": [ks_statistic(v, "worst") for v in by_seek],
                "own_optimum": {"median": ks_statistic(own, "median"), "worst": ks_statistic(own, "worst")},
            }
        )
    return out


#: Each member adapted from its own seeks.
ADAPT = register_study_method(
    StudyMethod(
        "adapt",
        ADAPT_OPTIONS,
        _tasks,
        _run,
        per_d=False,
        check=_check,
        architectures=("ffcli",),
        architecture_hint="adapts the loop input r of H_CL",
    )
)
