"""Clarabel through its own Python API (no cvxpy), the interior-point fallback.

Clarabel's homogeneous embedding returns a dual certificate for infeasible
problems, which the search then checks itself.  The cone structure depends
on which band rows are active, so the solver is rebuilt when ``ks`` changes
and reused otherwise.
"""

from __future__ import annotations

from typing import ClassVar

import clarabel
import numpy as np
import scipy.sparse as sp

from ..formulation import row_kinds
from ..params import ProbeParams
from .base import Backend, ProbeAnswer

__all__ = ["ClarabelBackend"]

_SOLVED = {"Solved"}
_ALMOST = {"AlmostSolved"}
_INFEAS = {"PrimalInfeasible", "AlmostPrimalInfeasible"}


class ClarabelBackend(Backend):
    """Clarabel interior point on the sparse formulation.

    Parameters
    ----------
    program : SparseProgram
        The compiled program (as :class:`~optseek.programs.backends.Backend`).
    time_limit : float, optional
        Seconds per solve (default ``optseek.defaults``).
    """

    name: ClassVar[str] = "clarabel"

    @staticmethod
    def empty_polyhedron(A: sp.csc_matrix, b: np.ndarray, *, time_limit: float) -> np.ndarray | None:
        """Multipliers ``z >= 0`` proving ``{r : A r <= b}`` empty, or ``None`` (not proved so).

        Used by the window relaxation (:mod:`optseek.programs.window`); the
        caller checks the multipliers itself.
        """
        n = A.shape[1]
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.time_limit = time_limit
        sol = clarabel.DefaultSolver(
            sp.csc_matrix((n, n)), np.zeros(n), A, b, [clarabel.NonnegativeConeT(b.size)], settings
        ).solve()
        return np.asarray(sol.z) if str(sol.status) in _INFEAS else None

    def solve(self, params: ProbeParams) -> ProbeAnswer:
        """Build the conic form for this probe and solve it."""
        prog = self.program
        A = prog.matrix.tocsr()
        lo, hi, clo, chi = prog.bounds(params)
        n = A.shape[1]
        rows = sp.vstack([A, sp.identity(n, format="csr")]).tocsr()
        lo_all, hi_all = np.concatenate([lo, clo]), np.concatenate([hi, chi])
        eq, up, dn = row_kinds(lo_all, hi_all)
        Acone = sp.vstack([rows[eq], rows[up], -rows[dn]]).tocsc()
        b = np.concatenate([lo_all[eq], hi_all[up], -lo_all[dn]])
        cones = [clarabel.ZeroConeT(int(eq.sum())), clarabel.NonnegativeConeT(int(up.sum() + dn.sum()))]
        P, q = prog.objective()
        P = sp.triu(P, format="csc") if P is not None else sp.csc_matrix((n, n))
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.time_limit = self.time_limit
        sol = clarabel.DefaultSolver(P, q, Acone, b, cones, settings).solve()
        status = str(sol.status)
        M = prog.spec.horizon
        if status in _SOLVED or status in _ALMOST:
            x = np.asarray(sol.x)
            return ProbeAnswer("feasible", status, r=x[:M].copy(), objective=float(sol.obj_val))
        if status in _INFEAS:
            z = np.asarray(sol.z)
            ne, nu = int(eq.sum()), int(up.sum())
            y = np.zeros(lo_all.size)
            y[eq] -= z[:ne]
            y[up] -= z[ne : ne + nu]
            y[dn] += z[ne + nu :]
            return ProbeAnswer("infeasible", status, ray=y[: lo.size])
        if status == "MaxTime":
            return ProbeAnswer("unknown", f"time limit ({self.time_limit:g} s) reached")
        return ProbeAnswer("unknown", status)
