"""Solver backends for the settle programs, behind one registry.

Each backend compiles a :class:`~optseek.programs.formulation.SparseProgram`
once and answers probes ``solve(params)`` (a
:class:`~optseek.programs.params.ProbeParams`) with a
:class:`~optseek.programs.backends.base.ProbeAnswer`.  What a backend can do
is declared here, in :data:`BACKENDS` (:class:`Capabilities`), so that the
policy that chooses among them (:mod:`optseek.programs.policy`) reads it
without importing any solver.  A backend's solver package is imported only
when the backend is first used: a missing optional solver costs nothing
until it is asked for.  Nothing outside this package imports a backend module.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass

from ...errors import SolverNotFound
from .base import DEFAULT_TIME_LIMIT, Backend, ProbeAnswer

__all__ = [
    "BACKENDS",
    "DEFAULT_TIME_LIMIT",
    "DENSE_MAX_HORIZON",
    "Backend",
    "BackendInfo",
    "Capabilities",
    "ProbeAnswer",
    "SolverNotFound",
    "available_solvers",
    "get_backend",
]

#: Longest horizon for which the condensed (dense) form is used: its conditioning degrades like |z_nmp|^M.
DENSE_MAX_HORIZON = 200

_ALL = frozenset({"feasibility", "energy", "peak", "slew", "vibration"})


@dataclass(frozen=True)
class Capabilities:
    """What a backend can do, declared without importing it.

    Attributes
    ----------
    objectives : frozenset of str
        Objectives it minimizes.
    decides_infeasibility : bool
        Whether its ``infeasible`` verdicts may be trusted at all (each is still certified).
    max_horizon : int or None
        Longest horizon it takes (``None``: any).
    clock : bool
        Whether it honours ``time_limit`` itself (otherwise its own iteration limit bounds a solve).
    warm : bool
        Whether a compiled instance reuses work across probes (bounds only change).
    polyhedra : bool
        Whether the class offers ``empty_polyhedron(A, b, time_limit=)`` (multipliers
        proving ``{r : A r <= b}`` empty), used by window relaxations.
    """

    objectives: frozenset[str] = _ALL
    decides_infeasibility: bool = True
    max_horizon: int | None = None
    clock: bool = True
    warm: bool = False
    polyhedra: bool = False

    def takes(self, objective: str, horizon: int) -> bool:
        """True when the backend solves ``objective`` at this horizon."""
        return objective in self.objectives and (self.max_horizon is None or horizon <= self.max_horizon)


@dataclass(frozen=True)
class BackendInfo:
    """Where a backend lives, what it needs installed and what it can do."""

    module: str  # submodule of optseek.programs.backends
    cls: str
    requires: tuple[str, ...]  # import names of the packages it needs
    pip: str  # what to pip install
    can: Capabilities = Capabilities()

    def load(self) -> type[Backend]:
        """Import the backend class (raises ``ImportError`` when a package is missing)."""
        mod = importlib.import_module(f"{__name__}.{self.module}")
        return getattr(mod, self.cls)

    @property
    def installed(self) -> bool:
        """True when every package the backend needs can be imported (looked up once per process)."""
        hit = _INSTALLED.get(self.requires)
        if hit is None:
            hit = _INSTALLED[self.requires] = all(importlib.util.find_spec(m) is not None for m in self.requires)
        return hit


#: requires -> installed, so that choosing a solver costs nothing after the first call.
_INSTALLED: dict[tuple[str, ...], bool] = {}


#: Backend name -> where it lives, what it needs and what it can do.
BACKENDS: dict[str, BackendInfo] = {
    "daqp": BackendInfo(
        "daqp_dense",
        "DaqpBackend",
        ("daqp",),
        "'daqp>=0.11'",
        Capabilities(frozenset({"feasibility", "energy", "vibration"}), max_horizon=DENSE_MAX_HORIZON),
    ),
    "highs": BackendInfo("highs", "HighsBackend", ("highspy",), "highspy", Capabilities(warm=True)),
    "clarabel": BackendInfo(
        "clarabel_direct", "ClarabelBackend", ("clarabel",), "clarabel", Capabilities(polyhedra=True)
    ),
    "cvxpy-clarabel": BackendInfo("cvxpy_backend", "CvxpyClarabel", ("cvxpy", "clarabel"), "cvxpy clarabel"),
    "cvxpy-osqp": BackendInfo(
        "cvxpy_backend", "CvxpyOSQP", ("cvxpy", "osqp"), "cvxpy osqp", Capabilities(decides_infeasibility=False)
    ),
    "cvxpy-clarabel-matrix": BackendInfo(
        "cvxpy_backend", "CvxpyClarabelMatrix", ("cvxpy", "clarabel"), "cvxpy clarabel"
    ),
}


def available_solvers() -> list[str]:
    """Names of the backends whose solver packages are installed, in the registry's order.

    Examples
    --------
    >>> "clarabel" in available_solvers()
    True
    """
    return [name for name, info in BACKENDS.items() if info.installed]


def info(name: str) -> BackendInfo:
    """The registry entry ``name``, checked to be installed.

    Raises
    ------
    SolverNotFound
        For an unknown name, or a known one whose package is missing (with the
        ``pip install`` line that fixes it).
    """
    entry = BACKENDS.get(name) if isinstance(name, str) else None
    if entry is None:
        raise SolverNotFound(
            f"unknown solver {name!r}; choose one of {', '.join(BACKENDS)} "
            f"(installed here: {', '.join(available_solvers())})"
        )
    if not entry.installed:
        raise SolverNotFound(
            f"solver {name!r} is not installed: pip install {entry.pip}  (or pip install 'optseek[solvers]'); "
            f"installed here: {', '.join(available_solvers())}"
        )
    return entry


def get_backend(name: str) -> type[Backend]:
    """The backend class called ``name`` (imports its solver).

    Raises
    ------
    SolverNotFound
        As :func:`info`, or when the solver fails to import.
    """
    entry = info(name)
    try:
        return entry.load()
    except ImportError as e:
        raise SolverNotFound(f"solver {name!r} failed to import ({e}); reinstall it: pip install {entry.pip}") from None
