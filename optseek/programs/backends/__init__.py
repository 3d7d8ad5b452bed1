"""Solver backends for the settle programs, behind one registry.

Each backend compiles a :class:`~optseek.programs.formulation.SparseProgram`
once and answers probes ``solve(ks, band, r_max, slew_max)`` with a
:class:`~optseek.programs.backends.base.ProbeAnswer`.  A backend declares
what it can decide (``decides_infeasibility``) and which objectives it takes.
"""

from __future__ import annotations

from collections.abc import Callable

from ..spec import ProgramError
from .base import Backend, ProbeAnswer

__all__ = ["BACKENDS", "Backend", "ProbeAnswer", "SolverNotFound", "get_backend"]


class SolverNotFound(ProgramError):
    """The requested solver is not installed or not known."""


def _highs() -> type[Backend]:
    from .highs import HighsBackend

    return HighsBackend


def _clarabel() -> type[Backend]:
    from .clarabel_direct import ClarabelBackend

    return ClarabelBackend


def _daqp() -> type[Backend]:
    from .daqp_dense import DaqpBackend

    return DaqpBackend


def _cvxpy_clarabel() -> type[Backend]:
    from .cvxpy_backend import CvxpyClarabel

    return CvxpyClarabel


def _cvxpy_matrix() -> type[Backend]:
    from .cvxpy_backend import CvxpyClarabelMatrix

    return CvxpyClarabelMatrix


def _cvxpy_osqp() -> type[Backend]:
    from .cvxpy_backend import CvxpyOSQP

    return CvxpyOSQP


#: Backend name -> (loader, pip package that provides it).
BACKENDS: dict[str, tuple[Callable[[], type[Backend]], str]] = {
    "highs": (_highs, "highspy"),
    "clarabel": (_clarabel, "clarabel"),
    "daqp": (_daqp, "daqp"),
    "cvxpy-clarabel": (_cvxpy_clarabel, "cvxpy clarabel"),
    "cvxpy-osqp": (_cvxpy_osqp, "cvxpy osqp"),
    "cvxpy-clarabel-matrix": (_cvxpy_matrix, "cvxpy clarabel"),
}


def get_backend(name: str) -> type[Backend]:
    """The backend class called ``name``.

    Raises
    ------
    SolverNotFound
        For an unknown name, or a known one whose package is missing (with the
        ``pip install`` line that fixes it).
    """
    if name not in BACKENDS:
        raise SolverNotFound(f"unknown solver {name!r}; available: {', '.join(BACKENDS)}")
    loader, package = BACKENDS[name]
    try:
        return loader()
    except ImportError as e:
        raise SolverNotFound(f"solver {name!r} needs {package}: pip install {package} ({e})") from None
