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

from ...settle import Band
from ..formulation import row_kinds
from .base import Backend, ProbeAnswer

__all__ = ["ClarabelBackend"]

_SOLVED = {"Solved"}
_ALMOST = {"AlmostSolved"}
_INFEAS = {"PrimalInfeasible", "AlmostPrimalInfeasible"}


class ClarabelBackend(Backend):
    """Clarabel interior point on the sparse formulation."""

    name: ClassVar[str] = "clarabel"
    decides_infeasibility: ClassVar[bool] = True
    objectives: ClassVar[frozenset[str]] = frozenset({"feasibility", "energy", "peak", "slew"})

    def solve(self, ks: int, band: Band, r_max: float | None, slew_max: float | None) -> ProbeAnswer:
        """Build the conic form for this probe and solve it."""
        prog = self.program
        A = prog.matrix.tocsr()
        lo, hi, clo, chi = prog.bounds(ks, band, r_max, slew_max)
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
