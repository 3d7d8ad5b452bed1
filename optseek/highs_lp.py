"""One way to solve a linear program in optseek: HiGHS through SciPy, with a time limit and a fallback.

The fixed-denominator filters (:mod:`optseek.fixed_order.lp`) and the multirate feedforward
program (:mod:`optseek.programs.multirate`) both call :func:`solve_lp`.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.optimize as so

__all__ = ["LP_METHODS", "NUMERICAL_FAILURE", "solve_lp"]

#: HiGHS methods tried in turn while SciPy reports a numerical failure (the dual simplex first: fastest here).
LP_METHODS = ("highs", "highs-ipm")
#: SciPy's ``linprog`` status of a numerical failure.
NUMERICAL_FAILURE = 4


def solve_lp(
    cost: np.ndarray, *, time_limit: float, methods: tuple[str, ...] | None = None, **rows: object
) -> tuple[so.OptimizeResult, int]:
    """``scipy.optimize.linprog`` by each of :data:`LP_METHODS` in turn while the answer is a numerical failure.

    The dual simplex sometimes stops with "HiGHS Status 0: Not Set" (SciPy status 4) where the
    interior point method answers; a failure must not pass for an infeasible program.

    Parameters
    ----------
    cost : ndarray
        The objective (minimized).
    time_limit : float
        Wall-clock limit over all attempts (s).
    methods : tuple of str, optional
        SciPy's HiGHS methods in the order tried (default :data:`LP_METHODS`).
    **rows
        ``A_ub``, ``b_ub``, ``A_eq``, ``b_eq``, ``bounds`` as ``linprog`` takes them.

    Returns
    -------
    scipy.optimize.OptimizeResult
        The last answer (its ``status`` 0 optimal, 2 infeasible, 1 the time limit, 4 a numerical failure).
    int
        The iterations of all attempts.
    """
    t0, iterations = time.perf_counter(), 0
    res = so.OptimizeResult(status=1, message="time limit reached before the first attempt", nit=0)
    for method in LP_METHODS if methods is None else methods:
        left = time_limit - (time.perf_counter() - t0)
        if left <= 0:
            break
        res = so.linprog(cost, method=method, options={"time_limit": left}, **rows)
        iterations += int(getattr(res, "nit", 0) or 0)
        if res.status != NUMERICAL_FAILURE:
            break
    return res, iterations
