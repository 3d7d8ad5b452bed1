"""cvxpy, rebuilt for every probe: the naive baseline and a cross-check.

This is what a user would write first.  It is kept as the benchmark's
baseline and to check that another solver reaches the same ``k_s``; OSQP's
infeasibility verdicts are never trusted (``decides_infeasibility = False``).
"""

from __future__ import annotations

from typing import ClassVar

import cvxpy as cp
import numpy as np

from ...settle import Band
from .base import Backend, ProbeAnswer

__all__ = ["CvxpyClarabel", "CvxpyOSQP"]


class _Cvxpy(Backend):
    solver: ClassVar[str]

    def solve(self, ks: int, band: Band, r_max: float | None, slew_max: float | None) -> ProbeAnswer:
        """Build the cvxpy problem from scratch and solve it."""
        prog = self.program
        A = prog.matrix.tocsr()
        lo, hi, clo, chi = prog.bounds(ks, band, r_max, slew_max)
        z = cp.Variable(A.shape[1])
        cons = []
        eq = np.isfinite(lo) & (lo == hi)
        if eq.any():
            cons.append(A[eq] @ z == lo[eq])
        up, dn = np.isfinite(hi) & ~eq, np.isfinite(lo) & ~eq
        if up.any():
            cons.append(A[up] @ z <= hi[up])
        if dn.any():
            cons.append(A[dn] @ z >= lo[dn])
        fin_u, fin_l = np.isfinite(chi), np.isfinite(clo)
        if fin_u.any():
            cons.append(z[np.nonzero(fin_u)[0]] <= chi[fin_u])
        if fin_l.any():
            cons.append(z[np.nonzero(fin_l)[0]] >= clo[fin_l])
        P, q = prog.objective()
        obj = q @ z + (0.5 * cp.quad_form(z, P, assume_PSD=True) if P is not None else 0)
        problem = cp.Problem(cp.Minimize(obj), cons)
        try:
            problem.solve(solver=self.solver)
        except cp.error.SolverError as e:
            return ProbeAnswer("unknown", f"solver error: {e}")
        st = problem.status
        M = prog.spec.horizon
        if st in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            return ProbeAnswer("feasible", st, r=np.asarray(z.value[:M]).copy(), objective=float(problem.value))
        if st in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE) and self.decides_infeasibility:
            return ProbeAnswer("infeasible", st)
        return ProbeAnswer("unknown", st)


class CvxpyClarabel(_Cvxpy):
    """cvxpy with Clarabel, rebuilt per probe."""

    name: ClassVar[str] = "cvxpy-clarabel"
    solver: ClassVar[str] = "CLARABEL"
    decides_infeasibility: ClassVar[bool] = True
    objectives: ClassVar[frozenset[str]] = frozenset({"feasibility", "energy", "peak", "slew"})


class CvxpyOSQP(_Cvxpy):
    """cvxpy with OSQP, rebuilt per probe; its infeasibility verdicts count as unknown."""

    name: ClassVar[str] = "cvxpy-osqp"
    solver: ClassVar[str] = "OSQP"
    decides_infeasibility: ClassVar[bool] = False
    objectives: ClassVar[frozenset[str]] = frozenset({"feasibility", "energy", "peak", "slew"})
