"""HiGHS through highspy: one model per program, bounds changed between probes.

The dual simplex keeps its basis across probes, so a re-solve after a bound
change is a warm start.  Presolve is off so that infeasible probes come back
with a dual ray (a Farkas certificate candidate).
"""

from __future__ import annotations

import os
import sys
import time
from typing import Any, ClassVar

import highspy
import numpy as np

from ..formulation import SparseProgram
from ..params import ProbeParams
from .base import Backend, ProbeAnswer

__all__ = ["HighsBackend"]

_BANNER_SHOWN = False


def _new_highs() -> highspy.Highs:
    """A silent Highs object (the first construction prints a banner on the C stdout)."""
    global _BANNER_SHOWN
    if _BANNER_SHOWN:
        h = highspy.Highs()
    else:
        sys.stdout.flush()
        saved = os.dup(1)
        try:
            with open(os.devnull, "w") as null:
                os.dup2(null.fileno(), 1)
                h = highspy.Highs()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        _BANNER_SHOWN = True
    h.setOptionValue("output_flag", False)
    h.setOptionValue("presolve", "off")
    h.setOptionValue("primal_feasibility_tolerance", 1e-9)
    return h


#: Options tried, in order, when a run ends with no status (a solve error): primal simplex, then IPM.
RETRY_STRATEGIES: tuple[tuple[str, int | str], ...] = (("simplex_strategy", 4), ("solver", "ipm"))


class HighsBackend(Backend):
    """HiGHS dual simplex (LP) and active-set QP, compiled once, warm-started.

    Parameters
    ----------
    program : SparseProgram
        The compiled program (as :class:`~optseek.programs.backends.Backend`).
    time_limit : float, optional
        Seconds per solve (default ``optseek.defaults``).
    """

    name: ClassVar[str] = "highs"

    def __init__(self, program: SparseProgram, **kw: Any) -> None:
        super().__init__(program, **kw)
        A = program.matrix
        P, q = program.objective()
        lo, hi, clo, chi = program.bounds(program.spec.probe(program.spec.horizon))
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
        lp.col_cost_ = q
        lp.col_lower_, lp.col_upper_ = _finite(clo), _finite(chi)
        lp.row_lower_, lp.row_upper_ = _finite(lo), _finite(hi)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = A.indptr
        lp.a_matrix_.index_ = A.indices
        lp.a_matrix_.value_ = A.data
        self.h = _new_highs()
        self.h.passModel(lp)
        if P is not None:
            T = _lower_triangle(P)
            hess = highspy.HighsHessian()
            hess.dim_ = P.shape[0]
            hess.format_ = highspy.HessianFormat.kTriangular
            hess.start_, hess.index_, hess.value_ = T.indptr, T.indices, T.data
            self.h.passHessian(hess)
        self._inf = self.h.getInfinity()
        self._rows = np.arange(A.shape[0], dtype=np.int32)
        self._cols = np.arange(A.shape[1], dtype=np.int32)

    def solve(self, params: ProbeParams) -> ProbeAnswer:
        """One warm-started re-solve after a bound update."""
        lo, hi, clo, chi = self.program.bounds(params)
        h = self.h
        h.changeRowsBounds(self._rows.size, self._rows, self._inf_of(lo), self._inf_of(hi))  # type: ignore[attr-defined]
        h.changeColsBounds(self._cols.size, self._cols, self._inf_of(clo), self._inf_of(chi))
        # HiGHS compares time_limit with the object's cumulative run time, so offset it by that.
        deadline = time.perf_counter() + self.time_limit
        h.setOptionValue("time_limit", float(h.getRunTime()) + self.time_limit)
        h.run()
        st = h.getModelStatus()
        for strategy in RETRY_STRATEGIES:
            if st not in (highspy.HighsModelStatus.kNotset, highspy.HighsModelStatus.kSolveError):
                break
            # HiGHS >= 1.16's dual simplex bails out ("excessive primal values") on the free state
            # columns of these programs; primal simplex and the interior point method do not.
            left = deadline - time.perf_counter()
            if left <= 0:
                break
            h.setOptionValue(*strategy)
            h.setOptionValue("time_limit", float(h.getRunTime()) + left)
            h.run()
            st = h.getModelStatus()
        h.setOptionValue("simplex_strategy", 1)
        h.setOptionValue("solver", "choose")
        name = h.modelStatusToString(st)
        if st == highspy.HighsModelStatus.kOptimal:
            x = np.asarray(h.getSolution().col_value)
            return ProbeAnswer(
                "feasible",
                name,
                r=x[: self.program.spec.horizon].copy(),
                objective=float(h.getInfo().objective_function_value),
            )
        if st == highspy.HighsModelStatus.kInfeasible:
            _, has_ray, ray = h.getDualRay()  # type: ignore[attr-defined]
            return ProbeAnswer("infeasible", name, ray=np.asarray(ray).copy() if has_ray else None)
        if st == highspy.HighsModelStatus.kTimeLimit:
            return ProbeAnswer("unknown", f"time limit ({self.time_limit:g} s) reached")
        return ProbeAnswer("unknown", name)

    def _inf_of(self, v: np.ndarray) -> np.ndarray:
        return np.clip(v, -self._inf, self._inf)


def _finite(v: np.ndarray) -> np.ndarray:
    return np.clip(v, -highspy.kHighsInf, highspy.kHighsInf)


def _lower_triangle(P: Any) -> Any:
    import scipy.sparse as sp

    return sp.tril(P, format="csc")
