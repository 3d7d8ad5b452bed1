"""The adaptation figures: one drive's settle time by seek, a population's convergence, Fig. 18 before/after.

* :func:`plot_drive`: a drive's true ``k_s`` after each seek, its measured ``k_s`` per seek, and
  its own optimum;
* :func:`plot_convergence`: the median and worst true ``k_s`` over the drives after each seek,
  beside the median and worst own optimum (what each drive could reach);
* :func:`plot_measured`: the average measured ``t_s`` per drive (paper Fig. 18's average over
  seeks) with the starting and with the adapted design, against each drive's parameter;
* :func:`plot_measured_by_td`: Fig. 18 itself, the average measured ``t_s`` over the drives
  against the trajectory's ``t_d``, before and after, from runs at several ``start_d``.

They take results duck-typed (``ks_by_seek``, ``own_optimum``, ...) so that this module imports no
result class.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError
from ..plotting import new_axes, style

__all__ = ["measured_errorbar", "plot_convergence", "plot_drive", "plot_laws", "plot_measured", "plot_measured_by_td"]


def _ks(values: Any) -> np.ndarray:
    """``k_s`` values as floats, ``None`` (no proved settle) as ``nan``."""
    return np.array([np.nan if v is None else float(v) for v in values])


def plot_drive(result: Any, ax: Any = None, **kwargs: Any) -> Any:
    """One drive: true ``k_s`` against the physical seeks made, each step's measured ``k_s``, own optimum.

    The x axis counts physical seeks (repeats included) when the result records them
    (``seeks_by_step``), else steps.

    Parameters
    ----------
    result : DriveAdaptation
        The drive's adaptation.
    ax : Axes, optional
        Where to draw.
    **kwargs
        Passed to the true ``k_s`` series.

    Returns
    -------
    Axes
    """
    ax = new_axes(ax)
    by_step = tuple(getattr(result, "seeks_by_step", ()))
    physical = len(by_step) == len(result.measured_ks_by_seek) > 0
    seeks = np.array([0, *by_step]) if physical else np.arange(len(result.ks_by_seek))
    ax.plot(seeks, _ks(result.ks_by_seek), drawstyle="steps-post", **(style(0) | kwargs), label="true $k_s$ (accepted)")
    firsts = np.array([0, *by_step[:-1]]) + 1 if physical else seeks[1:]  # each step's first seek
    ax.plot(firsts, result.measured_ks_by_seek, linestyle="none", marker="x", color="C1", label="measured $k_s$")
    if result.own_optimum is not None:
        ax.axhline(result.own_optimum, color="C2", linestyle=":", label=f"own optimum {result.own_optimum}")
    ax.set_title(f"drive {result.member}, law {result.law}")
    ax.set_xlabel("physical seeks (repeats included)" if physical else "step")
    ax.set_ylabel("$k_s$ [samples]")
    ax.legend(fontsize=7)
    return ax


def plot_convergence(report: Any, ax: Any = None, **kwargs: Any) -> Any:
    """Median and worst true ``k_s`` over the drives after each step, with the own optima (seeks in the title).

    Parameters
    ----------
    report : AdaptReport
        The population's adaptation.
    ax : Axes, optional
        Where to draw.
    **kwargs
        Passed to the median series.

    Returns
    -------
    Axes
    """
    ax = new_axes(ax)
    seeks = np.arange(len(report.median_ks_by_seek))
    ax.plot(seeks, _ks(report.median_ks_by_seek), **(style(0) | kwargs), label="median")
    ax.plot(seeks, _ks(report.worst_ks_by_seek), **style(1), label="worst")
    own = _ks(d.own_optimum for d in report.drives)
    if np.any(np.isfinite(own)):
        ax.axhline(float(np.nanmedian(own)), color="C0", linestyle=":", label="median own optimum")
        ax.axhline(float(np.nanmax(own)), color="C1", linestyle=":", label="worst own optimum")
    phys = getattr(report, "physical_seeks", {}).get("median")
    spent = "" if phys is None else f", {phys:g} physical seeks per drive (median)"
    ax.set_title(f"{report.problem}: law {report.law}, {len(report.drives)} drives, noise {report.noise:g}{spent}")
    ax.set_xlabel("step (0: the nominal starting design; each step one proposal and its repeats)")
    ax.set_ylabel("true $k_s$ over the drives [samples]")
    ax.legend(fontsize=7)
    return ax


def plot_laws(reports: Any, ax: Any = None, *, gap: bool = True) -> Any:
    """One convergence curve per law: the median (solid) and worst (dashed) gap to the own optimum by seek.

    Parameters
    ----------
    reports : sequence of AdaptReport
        The same drives adapted by different laws (one report each).
    ax : Axes, optional
        Where to draw.
    gap : bool
        Plot ``k_s - own optimum`` (default); ``False`` plots the true ``k_s`` itself.

    Returns
    -------
    Axes
    """
    ax = new_axes(ax)
    for i, rep in enumerate(reports):
        ks = np.array([_ks(d.ks_by_seek) for d in rep.drives])
        own = _ks(d.own_optimum for d in rep.drives)[:, None] if gap else 0.0
        y = ks - own
        seeks = np.arange(y.shape[1])
        c = f"C{i % 10}"
        ax.plot(seeks, np.nanmedian(y, axis=0), color=c, label=f"{rep.law}: median")
        ax.plot(seeks, np.nanmax(y, axis=0), color=c, linestyle="--", label=f"{rep.law}: worst")
    first = reports[0] if len(reports) else None
    if first is not None:
        ax.set_title(f"{first.problem}: {len(first.drives)} drives, noise {first.noise:g}")
    ax.set_xlabel("step (0: the nominal starting design)")
    ax.set_ylabel("true $k_s$ - own optimum [samples]" if gap else "true $k_s$ [samples]")
    ax.legend(fontsize=7)
    return ax


def plot_measured(report: Any, ax: Any = None, *, param: str | None = None, **kwargs: Any) -> Any:
    """Average measured ``t_s`` per drive before and after adaptation, against a parameter (Fig. 18 style).

    Parameters
    ----------
    report : AdaptReport
        The population's adaptation (run with evaluation seeks).
    ax : Axes, optional
        Where to draw.
    param : str, optional
        The drive parameter on the x axis (default: the first).
    **kwargs
        Passed to the "after" series.

    Returns
    -------
    Axes
    """
    ax = new_axes(ax)
    drives = [d for d in report.drives if d.measured_before is not None and d.measured_after is not None]
    names = list(drives[0].params) if drives and drives[0].params else []
    param = param or (names[0] if names else None)
    x = np.array([d.params[param] if param else d.member for d in drives], dtype=float)
    order = np.argsort(x)
    ms = 1e3 * report.dt
    before = ms * np.array([d.measured_before for d in drives])
    after = ms * np.array([d.measured_after for d in drives])
    ax.plot(x[order], before[order], **style(1), label="nominal start")
    ax.plot(x[order], after[order], **(style(0) | kwargs), label=f"after {report.seeks} seeks ({report.law})")
    ax.set_title(f"{report.problem}: average measured $t_s$ per drive, noise {report.noise:g}")
    ax.set_xlabel(param or "member")
    ax.set_ylabel("average measured $t_s$ [ms]")
    ax.legend(fontsize=7)
    return ax


def plot_measured_by_td(reports: Any, ax: Any = None, **kwargs: Any) -> Any:
    """Average measured ``t_s`` against the trajectory's ``t_d``, before and after adaptation (Fig. 18).

    Each report is one run of :func:`~.report.adapt_population` from the nominal zero-order
    series at one ``start_d`` (its trajectory's own settle time ``start_td`` on the x axis, as in
    the study's ``ts_vs_td.png``).  For each, the average measured ``t_s``
    over the drives (each drive's own average over its evaluation seeks) with the start and with
    the adapted design, the bars one standard deviation over the drives (Fig. 18(a) and (b)).

    Parameters
    ----------
    reports : sequence of AdaptReport
        Runs of one law at several ``start_d`` (with evaluation seeks).
    ax : Axes, optional
        Where to draw.
    **kwargs
        Passed to the "after" series.

    Returns
    -------
    Axes
    """
    ax = new_axes(ax)
    reports = sorted(reports, key=lambda r: r.start_td or 0)
    if not reports:
        raise InputError("plot_measured_by_td needs at least one report")
    ms = 1e3 * reports[0].dt
    td = [(np.nan if r.start_td is None else r.start_td) * ms for r in reports]
    for k, key in enumerate(("measured_before", "measured_after")):
        groups = [[ms * getattr(d, key) for d in r.drives if getattr(d, key) is not None] for r in reports]
        label = "nominal start" if k == 0 else f"after {reports[0].seeks} seeks ({reports[0].law})"
        measured_errorbar(ax, td, groups, **(style(1 - k) | (kwargs if k else {})), label=label)
    ax.set_title(f"{reports[0].problem}: average measured $t_s$ over the drives, noise {reports[0].noise:g}")
    ax.set_xlabel("$t_d$ [ms]")
    ax.set_ylabel("average measured $t_s$ [ms]")
    ax.legend(fontsize=7)
    return ax


def measured_errorbar(ax: Any, td: Any, groups: Any, **kwargs: Any) -> Any:
    """One Fig. 18 series: at each ``t_d``, the mean of a group of measured ``t_s`` and one standard deviation.

    Parameters
    ----------
    ax : Axes
        Where to draw.
    td : sequence of float
        The x positions.
    groups : sequence of sequences of float
        The measured ``t_s`` at each (an empty group is drawn as a gap).
    **kwargs
        Passed to ``Axes.errorbar``.

    Returns
    -------
    ErrorbarContainer
    """
    stats = [(np.mean(g), np.std(g)) if len(g) else (np.nan, np.nan) for g in map(np.asarray, groups)]
    mean, std = np.array(stats, float).reshape(-1, 2).T
    return ax.errorbar(np.asarray(td, float), mean, yerr=std, capsize=3, **kwargs)
