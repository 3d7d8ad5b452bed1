"""Minimum-energy ``l``-step state transfer (paper Section VI, eqs. 46-50).

The loop is moved from rest to its steady state ``x_ss = (I - A)^-1 b r_ss``
(eq. 50) in ``l`` samples with the smallest ``||r||_2`` (eq. 48, ``l >= n``),
or as close as least squares allows (eq. 49, ``l < n``); then ``r = r_ss``.
Both are solved with :func:`numpy.linalg.lstsq` on the input-to-state map
``L_r`` of eq. (46), never by inverting the Gramian ``L_r L_r^T``.

The least-squares answer for ``l < n`` depends on the state coordinates, so
the paper's observable canonical form and a balanced realization are both
offered; the condition numbers of ``L_r`` in each are reported.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .errors import InvalidSystemError
from .inverses.base import sequence_input
from .lti import StateSpace, input_to_state_map, steady_state
from .results import Result
from .settle import Band
from .simulation import SeekResult, simulate
from .systems import System, as_system
from .trajectories import Trajectory

__all__ = ["TransferResult", "input_to_state_map", "min_energy_transfer", "observable_canonical"]

Realization = Literal["observable", "balanced"]


def observable_canonical(system: System) -> StateSpace:
    """The observable canonical realization used by the paper (Section V-A).

    Known to be badly conditioned; use it to reproduce the paper, not for design.

    Parameters
    ----------
    system : System
        The closed loop.

    Returns
    -------
    StateSpace
    """
    den = system.den
    n = system.order
    num = np.concatenate([np.zeros(n + 1 - system.num.size), system.num])
    b0 = num[0]
    A = np.zeros((n, n))
    A[:, 0] = -den[1:]
    A[: n - 1, 1:] = np.eye(n - 1)
    B = (num[1:] - den[1:] * b0)[:, None]
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    return StateSpace(A, B, C, float(b0))


@dataclass(frozen=True, eq=False)
class TransferResult(Result):
    """A minimum-energy transfer and its settle metric.

    Attributes
    ----------
    ell : int
        Transfer length ``l`` in samples.
    realization : str
        Coordinates of the least-squares problem.
    r : ndarray
        ``r(0..l-1)``; ``r = r_ss`` afterwards.
    r_ss : float
        The final input ``target / H_CL(1)``.
    exact : bool
        True when ``x(l) = x_ss`` is reached (``l >= n`` and ``L_r`` of full rank).
    residual : float
        ``||L_r r - x_ss||`` in the chosen coordinates.
    cond : float
        Condition number of ``L_r`` in the chosen coordinates.
    seek : SeekResult
        The re-simulated seek (two routes) with its settle time.
    """

    ell: int
    realization: str
    r: np.ndarray
    r_ss: float
    exact: bool
    residual: float
    cond: float
    seek: SeekResult

    @property
    def ks(self) -> int:
        """Settle time in samples."""
        return self.seek.ks

    @property
    def peak_y(self) -> float:
        """Largest ``|y|`` of the seek (Section VI: about 40x the set-point at ``l = 7``)."""
        return float(np.max(np.abs(self.seek.y)))

    @property
    def r_final(self) -> float:
        """Deprecated name of :attr:`r_ss`."""
        warnings.warn("TransferResult.r_final is deprecated; use r_ss", DeprecationWarning, stacklevel=2)
        return self.r_ss

    def _derived(self) -> dict[str, Any]:
        return {"ks": self.ks, "ts_ms": self.seek.ts_ms, "peak_y": self.peak_y}

    def to_pandas(self) -> Any:
        """The seek's signals by sample (see :meth:`SeekResult.to_pandas`)."""
        return self.seek.to_pandas()

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """The seek's output with the band (see :meth:`SeekResult.plot`)."""
        return self.seek.plot(ax, **kwargs)


def min_energy_transfer(
    system: System, ell: int, *, band: Band | None = None, target: float = 1.0, realization: Realization = "balanced"
) -> TransferResult:
    """Minimum-``||r||_2`` ``l``-step rest-to-rest transfer (eqs. 46-50).

    Parameters
    ----------
    system : System
        The stable closed loop ``H_CL``.
    ell : int
        Transfer length ``l >= 1``.
    band : Band, optional
        Settle band (+/-5% of ``target`` by default).
    target : float
        The set-point; ``r_ss = target / H_CL(1)``.
    realization : {"balanced", "observable"}
        Coordinates of ``L_r`` (they matter for ``l < n`` only).

    Returns
    -------
    TransferResult
        The input, its re-simulated seek and settle time.

    Examples
    --------
    >>> import optseek
    >>> H = optseek.load_problem("stw").system
    >>> optseek.min_energy_transfer(H, 7).ks
    7
    """
    system = as_system(system).require_stable()
    if isinstance(ell, bool) or int(ell) != ell or ell < 1:
        raise InvalidSystemError(f"the transfer length must be a positive integer, got {ell!r}")
    ell = int(ell)
    if realization == "balanced":
        ss = system.realization
    elif realization == "observable":
        ss = observable_canonical(system)
    else:
        raise InvalidSystemError(f"realization must be 'balanced' or 'observable', got {realization!r}")
    r_ss = target / system.dc_gain
    x_ss = steady_state(ss, r_ss)  # eq. (50)
    L = input_to_state_map(ss, ell)
    r, _, rank, sv = np.linalg.lstsq(L, x_ss, rcond=None)  # eqs. (48)/(49) without forming L L^T
    residual = float(np.linalg.norm(L @ r - x_ss))
    cond = float(sv[0] / sv[-1]) if sv.size and sv[-1] > 0 else float("inf")
    exact = bool(rank == ss.order and residual <= 1e-9 * max(1.0, float(np.linalg.norm(x_ss))))
    seek = simulate(
        system,
        sequence_input(system, r, r_final=r_ss, name=f"min_energy(l={ell})"),
        Trajectory(np.array([0.0, target])),
        band=band,
    )
    return TransferResult(
        ell=ell, realization=realization, r=r, r_ss=r_ss, exact=exact, residual=residual, cond=cond, seek=seek
    )
