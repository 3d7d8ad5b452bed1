"""cvxpy, modelled step by step and rebuilt for every probe: the naive baseline and a cross-check.

This is the program as a user would first write it in cvxpy: a state
variable per plant, one dynamics constraint per step, the band as
``abs(y - target)`` constraints, and the whole problem rebuilt for each probe.
It is the benchmark's baseline and a second opinion on ``k_s``; OSQP's
infeasibility verdicts are never trusted (``decides_infeasibility = False``).
"""

from __future__ import annotations

from typing import ClassVar

import cvxpy as cp
import numpy as np

from ..formulation import row_kinds
from ..params import ProbeParams
from ..rows import slew_matrix
from .base import Backend, ProbeAnswer

__all__ = ["CvxpyClarabel", "CvxpyClarabelMatrix", "CvxpyOSQP"]


class _Cvxpy(Backend):
    solver: ClassVar[str]

    def solve(self, params: ProbeParams) -> ProbeAnswer:
        """Build the cvxpy problem from scratch and solve it."""
        spec = self.program.spec
        M, r_ss = spec.horizon, spec.r_ss
        ks, band, r_max, slew_max = params.ks, params.band, params.r_max, params.slew_max
        r = cp.Variable(M)
        # the increments r(k) - r(k-1), k = 0..M, with r(-1) = 0 and r(M) = r_ss
        dr = slew_matrix(M).toarray() @ r + np.eye(M + 1)[M] * r_ss
        cons = []
        mid = band.target + (band.above - band.below) / 2
        half = (band.above + band.below) / 2
        margins = spec.rest_margins(band)
        for i, (p, x_ss, h) in enumerate(zip(spec.plants, spec.x_ss, spec.rest_box(band), strict=True)):
            ss = p.realization
            nb = spec.band_rows  # "hold": the input stays at r_ss for the W samples past M
            x = cp.Variable((nb + 1, ss.order))
            cons.append(x[0] == 0)
            for k in range(nb):
                rk = r[k] if k < M else r_ss
                cons.append(x[k + 1] == ss.A @ x[k] + ss.B[:, 0] * rk)
                if k >= ks:
                    cons.append(cp.abs(ss.C[0] @ x[k] + ss.D * rk - mid) <= half)
            if spec.rest == "hold":
                pass  # nothing at M: the band rows run on
            elif spec.rest == "exact":
                cons.append(x[M] == x_ss)
            elif spec.rest == "polytope":
                cons.append(spec.rest_weights[i] @ cp.abs(x[M] - x_ss) <= margins[i])
            else:
                cons.append(cp.abs(x[M] - x_ss) <= h)
        if r_max is not None:
            cons.append(cp.abs(r) <= r_max)
        if slew_max is not None:
            cons.append(cp.abs(dr) <= slew_max)
        objective = {
            "feasibility": cp.Minimize(0),
            "energy": cp.Minimize(cp.sum_squares(r - r_ss)),
            "peak": cp.Minimize(cp.maximum(cp.max(cp.abs(r)), abs(r_ss))),
            "slew": cp.Minimize(cp.sum_squares(dr)),
        }[spec.objective]
        problem = cp.Problem(objective, cons)
        try:
            problem.solve(solver=self.solver, time_limit=self.time_limit)
        except cp.error.SolverError as e:
            return ProbeAnswer("unknown", f"solver error: {e}")
        st = problem.status
        if st in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and r.value is not None:
            return ProbeAnswer("feasible", st, r=np.asarray(r.value).copy(), objective=float(problem.value))
        if st in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE) and self.capabilities.decides_infeasibility:
            return ProbeAnswer("infeasible", st)
        return ProbeAnswer("unknown", st)


class CvxpyClarabel(_Cvxpy):
    """cvxpy with Clarabel, rebuilt per probe.

    Parameters
    ----------
    program : SparseProgram
        The compiled program (as :class:`~optseek.programs.backends.Backend`).
    time_limit : float, optional
        Seconds per solve (default ``optseek.defaults``).
    """

    name: ClassVar[str] = "cvxpy-clarabel"
    solver: ClassVar[str] = "CLARABEL"


class CvxpyOSQP(_Cvxpy):
    """cvxpy with OSQP, rebuilt per probe; its infeasibility verdicts count as unknown.

    Parameters
    ----------
    program : SparseProgram
        The compiled program (as :class:`~optseek.programs.backends.Backend`).
    time_limit : float, optional
        Seconds per solve (default ``optseek.defaults``).
    """

    name: ClassVar[str] = "cvxpy-osqp"
    solver: ClassVar[str] = "OSQP"


class CvxpyClarabelMatrix(Backend):
    """cvxpy with Clarabel on optseek's pre-assembled sparse matrix, rebuilt per probe.

    A faster baseline than the step-by-step model: cvxpy sees one matrix
    constraint instead of one constraint per step.

    Parameters
    ----------
    program : SparseProgram
        The compiled program (as :class:`~optseek.programs.backends.Backend`).
    time_limit : float, optional
        Seconds per solve (default ``optseek.defaults``).
    """

    name: ClassVar[str] = "cvxpy-clarabel-matrix"

    def solve(self, params: ProbeParams) -> ProbeAnswer:
        """Build ``lo <= A z <= hi`` in cvxpy and solve it with Clarabel."""
        prog = self.program
        A = prog.matrix.tocsr()
        lo, hi, clo, chi = prog.bounds(params)
        z = cp.Variable(A.shape[1])
        eq, up, dn = row_kinds(lo, hi)
        cons = [A[eq] @ z == lo[eq], A[up] @ z <= hi[up], A[dn] @ z >= lo[dn]]
        fu, fl = np.isfinite(chi), np.isfinite(clo)
        if fu.any():
            cons.append(z[np.nonzero(fu)[0]] <= chi[fu])
        if fl.any():
            cons.append(z[np.nonzero(fl)[0]] >= clo[fl])
        P, q = prog.objective()
        obj = q @ z + (0.5 * cp.quad_form(z, P, assume_PSD=True) if P is not None else 0)
        problem = cp.Problem(cp.Minimize(obj), cons)
        try:
            problem.solve(solver="CLARABEL", time_limit=self.time_limit)
        except cp.error.SolverError as e:
            return ProbeAnswer("unknown", f"solver error: {e}")
        st = problem.status
        M = prog.spec.horizon
        if st in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and z.value is not None:
            return ProbeAnswer("feasible", st, r=np.asarray(z.value[:M]).copy(), objective=float(problem.value))
        if st in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            return ProbeAnswer("infeasible", st)
        return ProbeAnswer("unknown", st)
