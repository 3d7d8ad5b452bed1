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
from dataclasses import dataclass, field

from ...errors import SolverNotFound
from .base import DEFAULT_TIME_LIMIT, Backend, Capabilities, ProbeAnswer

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


@dataclass(frozen=True)
class BackendInfo:
    """Where a backend lives, what it needs installed and what it can do."""

    module: str  # submodule of optseek.programs.backends
    cls: str
    requires: tuple[str, ...]  # import names of the packages it needs
    pip: str  # what to pip install
    can: Capabilities = field(default_factory=Capabilities)

    def load(self) -> type[Backend]:
        """Import the backend class (raises ``ImportError`` when a package is missing)."""
        mod = importlib.import_module(f"{__name__}.{self.module}")
        cls: type[Backend] = getattr(mod, self.cls)
        cls.capabilities = self.can  # declared here, read by the policy without importing the solver
        return cls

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
