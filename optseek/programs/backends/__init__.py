"""Solver backends for the settle programs, behind one registry.

Each backend compiles a :class:`~optseek.programs.formulation.SparseProgram`
once and answers probes ``solve(ks, band, r_max, slew_max)`` with a
:class:`~optseek.programs.backends.base.ProbeAnswer`.  A backend declares
what it can do (``decides_infeasibility``, ``objectives``, ``max_horizon``);
its solver package is imported only when the backend is first used, so a
missing optional solver costs nothing until it is asked for.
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
    "Backend",
    "BackendInfo",
    "ProbeAnswer",
    "SolverNotFound",
    "available_solvers",
    "get_backend",
]


@dataclass(frozen=True)
class BackendInfo:
    """Where a backend lives and what it needs installed."""

    module: str  # submodule of optseek.programs.backends
    cls: str
    requires: tuple[str, ...]  # import names of the packages it needs
    pip: str  # what to pip install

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


#: Backend name -> where it lives and what it needs.
BACKENDS: dict[str, BackendInfo] = {
    "daqp": BackendInfo("daqp_dense", "DaqpBackend", ("daqp",), "daqp"),
    "highs": BackendInfo("highs", "HighsBackend", ("highspy",), "highspy"),
    "clarabel": BackendInfo("clarabel_direct", "ClarabelBackend", ("clarabel",), "clarabel"),
    "cvxpy-clarabel": BackendInfo("cvxpy_backend", "CvxpyClarabel", ("cvxpy", "clarabel"), "cvxpy clarabel"),
    "cvxpy-osqp": BackendInfo("cvxpy_backend", "CvxpyOSQP", ("cvxpy", "osqp"), "cvxpy osqp"),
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


def get_backend(name: str) -> type[Backend]:
    """The backend class called ``name``.

    Raises
    ------
    SolverNotFound
        For an unknown name, or a known one whose package is missing (with the
        ``pip install`` line that fixes it).
    """
    info = BACKENDS.get(name) if isinstance(name, str) else None
    if info is None:
        raise SolverNotFound(
            f"unknown solver {name!r}; choose one of {', '.join(BACKENDS)} "
            f"(installed here: {', '.join(available_solvers())})"
        )
    if not info.installed:
        raise SolverNotFound(
            f"solver {name!r} is not installed: pip install {info.pip}  (or pip install 'optseek[solvers]'); "
            f"installed here: {', '.join(available_solvers())}"
        )
    try:
        return info.load()
    except ImportError as e:
        raise SolverNotFound(f"solver {name!r} failed to import ({e}); reinstall it: pip install {info.pip}") from None
