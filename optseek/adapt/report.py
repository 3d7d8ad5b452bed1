"""A population adapted drive by drive: :func:`adapt_population` and its :class:`AdaptReport`.

Every member of the population becomes a :class:`~.drive.Drive` with its own noise seed; each is
adapted independently (:func:`~.run.adapt_drive`) from the same nominal starting design, in
worker processes when ``workers > 1`` (members are independent, so the report does not depend on
the worker count).  The report holds the median and worst true ``k_s`` over the drives after
each seek (seek 0: the nominal starting design, i.e. the nominal zero-order inverse's spread over
the population) and every drive's record.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..checks import is_int
from ..errors import InputError, UnstableSystemError
from ..population import NominalLike, Population
from ..problem import Problem
from ..results import Result
from .budget import DEFAULT_MAX_SEEKS, check_budget
from .drive import DEFAULT_WINDOW, Drive, Runout
from .laws import ADAPT_BAND_MARGIN, AdaptContext, make_law
from .plots import plot_convergence
from .run import EVALUATION_SEEKS, DriveAdaptation, adapt_drive, check_seeks, resolve_steps

__all__ = ["AdaptReport", "adapt_population", "ks_statistic", "require_stable_drives"]

#: Most members per worker task (a task is a few seconds of work at most on ``stw``).
CHUNK = 8


def ks_statistic(values: Sequence[int | None], how: str) -> float | int | None:
    """The median or the worst of ``k_s`` values; a ``None`` (no proved settle) counts as infinite.

    Parameters
    ----------
    values : sequence of int or None
        One per drive.
    how : {"median", "worst"}
        Which statistic.

    Returns
    -------
    float, int or None
        ``None`` when the statistic is infinite (the worst when any drive does not settle).
    """
    x = np.array([np.inf if v is None else float(v) for v in values])
    if x.size == 0:
        return None
    v = float(np.median(x)) if how == "median" else float(np.max(x))
    if not np.isfinite(v):
        return None
    return int(v) if v == int(v) else v


def require_stable_drives(population: Population, nominal: NominalLike, members: Sequence[int]) -> None:
    """Refuse drives whose closed loops are unstable: no input settles them, and their window is no settle time.

    Parameters
    ----------
    population : Population
        The drives.
    nominal : Problem
        What the population perturbs.
    members : sequence of int
        The members to adapt.

    Raises
    ------
    UnstableSystemError
        Naming the unstable members (their parameters and pole radius for the first) and what to do.
    """
    bad = []
    for i in members:
        m = population.member(nominal, i)
        if not m.system.is_stable:
            bad.append((i, m))
    if not bad:
        return
    i, m = bad[0]
    rho = float(np.max(np.abs(m.system.poles)))
    where = ", ".join(f"{k} = {v:.6g}" for k, v in m.params.items())
    names = ", ".join(str(j) for j, _ in bad[:10]) + (" ..." if len(bad) > 10 else "")
    raise UnstableSystemError(
        f"{len(bad)} of {len(members)} drives have unstable closed loops (members {names}; member {i} at {where} has "
        f"pole radius {rho:.4g}): no feedforward settles them; narrow the population's range, or leave them out "
        "with --members / members="
    )


def _per_drive(counts: list[int]) -> dict[str, float | int | None]:
    """Seek counts, one per drive: their median, worst and total."""
    return {"median": ks_statistic(counts, "median"), "worst": ks_statistic(counts, "worst"), "total": sum(counts)}


@dataclass(frozen=True, eq=False)
class AdaptReport(Result):
    """The adaptation of every drive of a population.

    Attributes
    ----------
    problem : str
        The nominal problem's name.
    law : str
        The law.
    seeks : int
        Seeks per drive.
    noise : float
        The measurement noise (fraction of the step).
    runout : float
        The runout's fundamental amplitude (fraction of the step).
    r_max : float or None
        The input bound.
    median_ks_by_seek, worst_ks_by_seek : tuple
        The median and worst true ``k_s`` over the drives before the first seek and after each
        (``None``: some drive, for the worst, does not provably settle).
    drives : tuple of DriveAdaptation
        Each drive's record, by member.
    dt : float
        Sample period.
    start_d, start_td : int or None
        The starting design's trajectory ``d`` and its ``t_d`` in samples (its own settle time).
    max_seeks : int or None
        The budget of physical seeks per drive (``None``: none).

    Notes
    -----
    ``seeks`` and the ``*_by_seek`` names count *steps* (one proposal judged each; the names are
    kept); :attr:`physical_seeks` counts what the drives paid for.  A drive whose budget ended before
    its last step keeps its design for the steps it did not make.
    """

    problem: str
    law: str
    seeks: int
    noise: float
    runout: float
    r_max: float | None
    median_ks_by_seek: tuple[float | int | None, ...]
    worst_ks_by_seek: tuple[float | int | None, ...]
    drives: tuple[DriveAdaptation, ...]
    dt: float = 1.0
    start_d: int | None = None
    start_td: int | None = None
    max_seeks: int | None = None

    @property
    def steps(self) -> int:
        """Steps asked of each drive (the same as :attr:`seeks`, its former name)."""
        return self.seeks

    @property
    def physical_seeks(self) -> dict[str, float | int | None]:
        """The physical seeks per drive (steps, repeats and evaluation seeks): median, worst and total."""
        return _per_drive([d.physical_seeks for d in self.drives])

    @property
    def budget_exhausted(self) -> int:
        """Drives whose budget stopped a step or cut a proof short."""
        return sum(d.budget_exhausted for d in self.drives)

    @property
    def own_optimum(self) -> dict[str, float | int | None]:
        """Median and worst of the drives' own optima."""
        own = [d.own_optimum for d in self.drives]
        return {"median": ks_statistic(own, "median"), "worst": ks_statistic(own, "worst")}

    @property
    def gap(self) -> dict[str, float | int | None]:
        """Median and worst gap to the drives' own optima after the last seek."""
        gaps = [d.gap for d in self.drives]
        return {"median": ks_statistic(gaps, "median"), "worst": ks_statistic(gaps, "worst")}

    @property
    def gap_between(self) -> dict[str, float | int | None]:
        """Median and worst gap for every instant (drives that carry their continuous plants; else None)."""
        gaps = [d.gap_between for d in self.drives]
        if all(g is None for g in gaps):
            return {"median": None, "worst": None}
        return {"median": ks_statistic(gaps, "median"), "worst": ks_statistic(gaps, "worst")}

    @property
    def worse_than_start(self) -> int:
        """Drives whose final design is worse than their start in true ``k_s`` (or does not provably settle)."""
        return sum(d.final_ks is None or (d.start_ks is not None and d.final_ks > d.start_ks) for d in self.drives)

    @property
    def repeat_seeks(self) -> dict[str, float | int | None]:
        """The safeguard's repeated seeks per drive: median, worst and total."""
        return _per_drive([d.repeat_seeks for d in self.drives])

    @property
    def refined_ties(self) -> int:
        """Steps, over all drives, whose tie at the samples the law's model had sought again (``refined_by_seek``)."""
        return sum(sum(d.refined_by_seek) for d in self.drives)

    @property
    def handovers(self) -> int:
        """Drives the model-based law handed over to the data-driven one (its model checks failed)."""
        return sum(bool(d.info.get("handover")) for d in self.drives)

    def _derived(self) -> dict[str, Any]:
        return {
            "own_optimum": self.own_optimum,
            "gap": self.gap,
            "gap_between": self.gap_between,
            "worse_than_start": self.worse_than_start,
            "repeat_seeks": self.repeat_seeks,
            "refined_ties": self.refined_ties,
            "handovers": self.handovers,
            "steps": self.steps,
            "physical_seeks": self.physical_seeks,
            "budget_exhausted": self.budget_exhausted,
        }

    def to_pandas(self) -> Any:
        """One row per drive: ``member``, its parameters, ``start_ks``, ``final_ks``, ``own_optimum``, ``gap``, ...."""
        import pandas as pd

        return pd.DataFrame(
            [
                {"member": d.member, **d.params}
                | {
                    "start_ks": d.start_ks,
                    "final_ks": d.final_ks,
                    "own_optimum": d.own_optimum,
                    "gap": d.gap,
                    "final_ks_between": d.final_ks_between,
                    "own_optimum_between": d.own_optimum_between,
                    "gap_between": d.gap_between,
                    "reverted": d.reverted,
                    "repeat_seeks": d.repeat_seeks,
                    "seeks_total": d.seeks_total,
                    "physical_seeks": d.physical_seeks,
                    "steps": d.steps,
                    "handover": bool(d.info.get("handover")),
                    "measured_before": d.measured_before,
                    "measured_after": d.measured_after,
                    "time_s": d.time_s,
                }
                for d in self.drives
            ]
        )

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Median and worst true ``k_s`` by seek (:func:`~.plots.plot_convergence`)."""
        return plot_convergence(self, ax=ax, **kwargs)


@dataclass(frozen=True)
class _Job:
    """What a worker needs to adapt some members (picklable)."""

    ctx: AdaptContext
    drives: Population
    law: str
    options: dict[str, Any]
    seeks: int
    noise: float
    runout: Runout | None
    seed: int
    evaluation_seeks: int
    optimum: bool
    max_seeks: int | None = DEFAULT_MAX_SEEKS


def _run(job: _Job, members: Sequence[int]) -> list[DriveAdaptation]:
    pop = job.drives
    out = []
    for i in members:
        drive = Drive.of(
            pop,
            job.ctx.problem,
            i,
            band=job.ctx.band,
            noise=job.noise,
            runout=job.runout,
            seed=job.seed,
            window=job.ctx.window,
        )
        out.append(
            adapt_drive(
                drive,
                job.law,
                job.ctx,
                seeks=job.seeks,
                evaluation_seeks=job.evaluation_seeks,
                max_seeks=job.max_seeks,
                optimum=job.optimum,
                **job.options,
            )
        )
    return out


def adapt_population(
    problem: Problem,
    population: Population,
    law: str = "ident",
    *,
    seeks: int | None = None,
    noise: float = 0.01,
    runout: Runout | float | None = None,
    r_max: float | None = None,
    horizon: int = 100,
    band_margin: float = ADAPT_BAND_MARGIN,
    window: int = DEFAULT_WINDOW,
    start_d: int | None = None,
    seed: int = 0,
    members: Sequence[int] | range | None = None,
    evaluation_seeks: int = EVALUATION_SEEKS,
    optimum: bool = True,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
    law_options: dict[str, Any] | None = None,
    model: Population | None = None,
    steps: int | None = None,
    max_seeks: int | None = DEFAULT_MAX_SEEKS,
) -> AdaptReport:
    """Adapt every drive of ``population`` from its own seeks, starting from the nominal design.

    Parameters
    ----------
    problem : Problem
        The nominal problem (its band is the settle band).
    population : Population
        The drives (each member one drive; the model-based laws see only its structure, or ``model``'s).
    law : str
        A key of :data:`~.laws.LAWS`: ``"ident"``, ``"ilc"``, ``"inverse"`` or ``"kernel"``.
    seeks : int, optional
        The former name of ``steps``.
    noise : float
        Measurement noise, a fraction of the step.
    runout : Runout or float, optional
        Repeatable runout (a float: its fundamental's amplitude, a fraction of the step).
    r_max : float, optional
        Bound on ``|r|`` for every design.
    horizon : int
        Free input samples of the programs and the ILC.
    band_margin : float
        The designs' band margin (room for the noise and the estimate's error); the own optimum
        uses none.
    window : int
        Samples measured per seek.
    start_d : int, optional
        The starting design's trajectory ``d`` (default: the nominal zero-order series' best);
        :func:`~.plots.plot_measured_by_td` draws reports at several (Fig. 18).
    seed : int
        The drives' noise seeds are spawned from ``(seed, member)``.
    members : sequence of int, optional
        The members to adapt (default: all).
    evaluation_seeks : int
        Seeks with the start and the final design for the measured averages (Fig. 18).
    optimum : bool
        Compute each drive's own optimum (a certified program on its true loop).
    workers : int
        Worker processes.
    progress : callable, optional
        Called with the number of drives just finished.
    law_options : dict, optional
        The law's own options (``redesign``, ``confidence``, ``s``, ``rho``, ...).

    model : Population, optional
        The model structure the laws are told (its parameters and declared range; default
        ``population``): drives drawn from a wider population than the model declares are drives
        the model does not describe.
    steps : int, optional
        Steps per drive, each one proposal judged (the first runs the starting design); default 10.
    max_seeks : int or None
        The budget of physical seeks per drive, repeats and evaluation seeks included (default
        :data:`~.budget.DEFAULT_MAX_SEEKS`; ``None``: none): :func:`~.run.adapt_drive`.

    Returns
    -------
    AdaptReport

    Raises
    ------
    InputError
        For a bad count, member or option (checked before any drive runs).

    Examples
    --------
    >>> import optseek
    >>> from optseek.population import LoopGainPopulation
    >>> from optseek.adapt import adapt_population
    >>> stw = optseek.load_problem("stw")
    >>> rep = adapt_population(stw, LoopGainPopulation(count=2, seed=1), "ilc", seeks=3, r_max=2.0,
    ...                        evaluation_seeks=0, optimum=False)
    >>> len(rep.worst_ks_by_seek)
    4
    """
    if not isinstance(problem, Problem):
        raise InputError(f"adapt_population takes an optseek Problem, got {type(problem).__name__}")
    if not isinstance(population, Population):
        raise InputError(f"adapt_population takes an optseek Population, got {type(population).__name__}")
    if not is_int(workers) or workers < 1:
        raise InputError(f"workers must be a positive integer, got {workers!r}")
    idx = list(range(population.count)) if members is None else list(members)
    if not idx:
        raise InputError("no members to adapt")
    bad = [i for i in idx if not is_int(i) or not 0 <= i < population.count]
    if bad:
        raise InputError(f"members must be integers in 0 .. {population.count - 1}, got {bad[0]!r}")
    idx = [int(i) for i in idx]
    twice = sorted({i for i in idx if idx.count(i) > 1})
    if twice:
        raise InputError(f"members {twice} are given more than once: each drive is adapted once")
    if not is_int(seed) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    require_stable_drives(population, problem, idx)
    if model is not None and not isinstance(model, Population):
        raise InputError(f"model must be a Population (the structure the laws are told), got {type(model).__name__}")
    ctx = AdaptContext(problem, model or population, problem.band, r_max, horizon, band_margin, window, start_d)
    opts = dict(law_options or {})
    if isinstance(runout, (int, float)):
        runout = Runout(float(runout))
    seeks = resolve_steps(seeks, steps)
    check_seeks(seeks, evaluation_seeks)
    check_budget(max_seeks, evaluation_seeks)
    job = _Job(ctx, population, law, opts, seeks, noise, runout, seed, evaluation_seeks, optimum, max_seeks)
    # Fail fast on a bad law, option, seek count or noise: before any drive's work.
    Drive.of(population, problem, idx[0], band=problem.band, noise=noise, runout=runout, seed=seed, window=window)
    make_law(law, ctx, **opts)
    size = max(1, min(CHUNK, -(-len(idx) // workers)))  # every worker gets work, even for a few members
    chunks = [idx[k : k + size] for k in range(0, len(idx), size)]
    results: list[DriveAdaptation] = []
    if workers == 1 or len(chunks) == 1:
        for c in chunks:
            results += _run(job, c)
            if progress:
                progress(len(c))
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(chunks))) as pool:  # no idle processes
            for c, out in zip(chunks, pool.map(_run, [job] * len(chunks), chunks), strict=True):
                results += out
                if progress:
                    progress(len(c))
    n = seeks + 1
    return AdaptReport(
        problem=problem.name,
        law=law,
        seeks=seeks,
        noise=float(noise),
        runout=0.0 if runout is None else float(runout.amplitude),
        r_max=r_max,
        median_ks_by_seek=tuple(ks_statistic([d.ks_after_step(j) for d in results], "median") for j in range(n)),
        worst_ks_by_seek=tuple(ks_statistic([d.ks_after_step(j) for d in results], "worst") for j in range(n)),
        drives=tuple(results),
        dt=problem.dt,
        start_d=ctx.start().d,
        start_td=ctx.start_td(),
        max_seeks=max_seeks,
    )
