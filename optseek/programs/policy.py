"""Which backend answers which probe: the choices, made from declared capabilities alone.

This module imports no solver.  It reads what each backend declares in the
registry (:data:`~optseek.programs.backends.BACKENDS`) and which packages are
installed, and decides: the default solver for a horizon, whether the
chosen solvers can take a program at all, the order in which they are
asked, which may minimize an objective, and when the cheaper routes (a
short horizon, a window relaxation) are tried first.
"""

from __future__ import annotations

from ..errors import SolverNotFound
from .backends import BACKENDS, available_solvers, info
from .params import ProbeParams
from .spec import ProgramSpec, min_horizon

__all__ = [
    "SHORT_HORIZON",
    "check_solvers",
    "default_solver",
    "optimizers",
    "polyhedron_solver",
    "probe_order",
    "use_short_horizon",
    "use_window",
]

#: Feasibility is tried on this horizon first (its inputs, held at r_ss, fit any longer one).
SHORT_HORIZON = 100
#: Solvers tried, in this order, to minimize an objective at the minimum k_s.  The objective is
#: solved once, cold, so the interior point method goes first: on ieej_hdd at M = 400 a cold HiGHS
#: solve (dual simplex, active-set QP) took 26-38 s where Clarabel took 0.6-1.3 s.
OPTIMIZERS = ("clarabel", "highs")


def default_solver(horizon: int) -> str:
    """The fastest installed backend for ``horizon``.

    DAQP on the condensed form for short horizons, warm-started HiGHS on the
    sparse form otherwise, Clarabel when neither is installed.

    Parameters
    ----------
    horizon : int
        The program's ``M``.

    Returns
    -------
    str
        DAQP up to its horizon, else HiGHS, else Clarabel (whichever is installed).
    """
    have = available_solvers()
    for name in ("daqp", "highs"):
        if name in have:
            cap = BACKENDS[name].can.max_horizon
            if cap is None or horizon <= cap:
                return name
    return "clarabel"


def check_solvers(spec: ProgramSpec, solver: str, fallback: str | None) -> None:
    """Fail before any work if a solver is unknown, missing, or cannot take this program.

    Parameters
    ----------
    spec : ProgramSpec
        The program.
    solver : str
        The primary backend.
    fallback : str or None
        The backend that decides what the primary leaves undecided.

    Raises
    ------
    SolverNotFound
        For an unknown or missing backend (with the ``pip install`` line), or one that cannot take
        the program's objective or horizon (with the fix: another solver or a shorter horizon).
    """
    for name in [solver] + ([fallback] if fallback else []):
        can = info(name).can
        if can.max_horizon is not None and spec.horizon > can.max_horizon:
            raise SolverNotFound(
                f"solver {name!r} takes horizons up to {can.max_horizon}, not M = {spec.horizon}; "
                f"use --solver highs or clarabel (solver=), or --horizon {can.max_horizon} or less"
            )


def probe_order(solver: str, fallback: str | None) -> list[str]:
    """The backends asked about a probe, in order (the fallback once, after the primary).

    Parameters
    ----------
    solver : str
        The primary backend.
    fallback : str or None
        The fallback.

    Returns
    -------
    list of str
    """
    return [solver] + ([fallback] if fallback and fallback != solver else [])


def optimizers(objective: str, horizon: int, solver: str, fallback: str | None) -> list[str]:
    """Installed backends that can minimize ``objective`` at ``horizon``, in the order to ask them.

    The search's own solver goes first unless it is a warm-started one
    (``Capabilities.warm``): its edge is reuse across probes, and the
    objective is one cold solve, where :data:`OPTIMIZERS` are faster.

    Parameters
    ----------
    objective : str
        The objective.
    horizon : int
        The program's ``M``.
    solver, fallback : str
        The caller's choice, asked first.

    Returns
    -------
    list of str
    """
    have = set(available_solvers())
    own = () if solver in BACKENDS and BACKENDS[solver].can.warm else (solver,)
    names = dict.fromkeys(n for n in (*own, *OPTIMIZERS, solver, fallback) if n and n in have)
    return [n for n in names if BACKENDS[n].can.takes(objective, horizon)]


def polyhedron_solver() -> str | None:
    """The first installed backend that can prove a polyhedron empty (for window relaxations), or ``None``.

    Returns
    -------
    str or None
    """
    return next((n for n in available_solvers() if BACKENDS[n].can.polyhedra), None)


def use_short_horizon(spec: ProgramSpec, params: ProbeParams) -> bool:
    """Try feasibility on :data:`SHORT_HORIZON` first?  Only when it is shorter and rest fits in it.

    Parameters
    ----------
    spec : ProgramSpec
        The program.
    params : ProbeParams
        The probe.

    Returns
    -------
    bool
    """
    return spec.horizon > SHORT_HORIZON > params.ks and min_horizon(spec.plants) <= SHORT_HORIZON


def use_window(spec: ProgramSpec, params: ProbeParams) -> bool:
    """Try a window relaxation before the full solver?  On large programs with a box on ``r``.

    Without ``r_max`` almost every window is feasible; on a small single-plant
    program the full solver is as fast as the relaxation.

    Parameters
    ----------
    spec : ProgramSpec
        The program.
    params : ProbeParams
        The probe.

    Returns
    -------
    bool
    """
    return params.r_max is not None and (spec.horizon > SHORT_HORIZON or len(spec.plants) > 1)
