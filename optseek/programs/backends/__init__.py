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

from ...errors import ProgramError, SolverNotFound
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
    "register_backend",
]

#: Longest horizon for which the condensed (dense) form is used: its conditioning degrades like ``|z_nmp|^M``.
DENSE_MAX_HORIZON = 200


@dataclass(frozen=True)
class BackendInfo:
    """Where a backend lives, what it needs installed and what it can do.

    Attributes
    ----------
    module : str
        One of optseek's backend modules by its short name, or a module path of your own.
    cls : str
        The class in it.
    requires : tuple of str
        Import names of the packages it needs.
    pip : str
        What to ``pip install`` when one is missing.
    can : Capabilities
        What it can do, read by the policy without importing the solver.
    """

    module: str  # a module of optseek.programs.backends by its short name ("highs"), or a module of your own
    cls: str
    requires: tuple[str, ...]  # import names of the packages it needs
    pip: str  # what to pip install
    can: Capabilities = field(default_factory=Capabilities)

    def load(self) -> type[Backend]:
        """Import the backend class (raises ``ImportError`` when a package is missing)."""
        mod = importlib.import_module(self.module_path)
        cls: type[Backend] = getattr(mod, self.cls)
        cls.capabilities = self.can  # declared here, read by the policy without importing the solver
        return cls

    @property
    def module_path(self) -> str:
        """The module to import: one of optseek's backend modules by its short name, else ``module`` as given."""
        own = f"{__name__}.{self.module}"
        if "." not in self.module and importlib.util.find_spec(own) is not None:
            return own
        return self.module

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
        Capabilities(
            frozenset({"feasibility", "energy", "vibration"}), max_horizon=DENSE_MAX_HORIZON, least_energy=True
        ),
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


def register_backend(name: str, entry: BackendInfo, *, replace: bool = False) -> BackendInfo:
    """Add a backend to :data:`BACKENDS`, so that ``solver=name`` (and ``--solver name``) reaches it.

    Parameters
    ----------
    name : str
        The solver's name.
    entry : BackendInfo
        Where the class lives (a dotted ``module`` path for a backend outside optseek), what it
        needs installed, the ``pip install`` hint, and its :class:`Capabilities`.
    replace : bool
        Allow replacing a registered backend (default False: a clash is an error).

    Returns
    -------
    BackendInfo
        ``entry``.

    Raises
    ------
    ProgramError
        For a name that is not a non-empty string, an entry that is not a :class:`BackendInfo`,
        or a registered name without ``replace=True``.

    Examples
    --------
    >>> entry = BACKENDS["highs"]
    >>> register_backend("highs", entry, replace=True) is entry
    True
    """
    if not isinstance(name, str) or not name or name != name.strip():
        raise ProgramError(f"a backend's name must be a non-empty string without spaces, got {name!r}")
    if not isinstance(entry, BackendInfo):
        raise ProgramError(f"register_backend takes a BackendInfo, got {type(entry).__name__}")
    if name in BACKENDS and not replace:
        raise ProgramError(f"solver {name!r} is registered already; pass replace=True to replace it")
    BACKENDS[name] = entry
    return entry


def available_solvers() -> list[str]:
    """Names of the backends whose solver packages are installed, in the registry's order.

    Returns
    -------
    list of str
        Names accepted by ``solver=`` and ``--solver`` here.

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

    Parameters
    ----------
    name : str
        A key of :data:`BACKENDS`.

    Returns
    -------
    type
        The :class:`Backend` subclass, with its declared :class:`Capabilities`.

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
