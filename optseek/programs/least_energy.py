"""The least-energy input at the answer, by a primal active-set method warm-started from a feasible input.

A search returns, for the ``"feasibility"`` objective, the least-energy input
among those that settle by ``k_s`` (:mod:`~optseek.programs.search`): the QP
``min ||r - r_ss||^2`` over the band rows, the rest rows and the box on
``r``.  At a long horizon that QP went to Clarabel on the sparse form, a
cold interior-point solve of ``(n + 1) M`` variables (110 ms of a 130 ms
call at ``M = 1000``).  The search already holds a feasible input (the
short horizon's, held at ``r_ss``), and at ``k_s`` only a few rows are
active, so a primal active-set method (Nocedal and Wright, *Numerical
Optimization*, 2nd ed., Algorithm 16.3) started there reaches the optimum
in a few steps, each a QR factorization of the ``M x |W|`` working-set rows
(never of the Toeplitz matrix itself, whose conditioning is ``|z_nmp|^M``).

The answer counts only when its KKT conditions hold to the tolerances below
(primal feasibility of every row, dual feasibility of every active
inequality, a stationarity residual), and the caller re-simulates it like
any solver's.  Anything else (a rest condition with a box or polytope, slew
or vibration rows, a rank-deficient working set, too many steps) returns
``None``, and the search asks the solvers.
"""

from __future__ import annotations

import numpy as np

from .formulation import BAND_SHRINK
from .params import ProbeParams
from .rows import condensed_offsets
from .spec import ProgramSpec

__all__ = ["ACTIVE_TOL", "DUAL_TOL", "MAX_STEPS", "STATIONARITY_RTOL", "least_energy_from"]

#: A row is active (in the first working set) within this distance of its bound, in band units.
ACTIVE_TOL = 1e-9
#: An active inequality's multiplier may be this negative (relative to the gradient's scale) at the optimum.
DUAL_TOL = 1e-9
#: ``||2 (r - r_ss) + G' lambda|| <= STATIONARITY_RTOL * (1 + ||2 (r - r_ss)||)`` at the optimum.
STATIONARITY_RTOL = 1e-8
#: Working-set changes before the method gives up (the solvers then answer).
MAX_STEPS = 60
#: A working set whose QR factor has a diagonal below this fraction of its largest is rank-deficient.
RANK_RTOL = 1e-10


def least_energy_from(spec: ProgramSpec, params: ProbeParams, data: tuple, r0: np.ndarray) -> np.ndarray | None:
    """``argmin ||r - r_ss||`` over the inputs that settle by ``params.ks``, from the feasible ``r0``; or ``None``.

    Parameters
    ----------
    spec : ProgramSpec
        The program (its rest ``"exact"`` or ``"hold"``, no vibration rows).
    params : ProbeParams
        The probe at the answer (no ``slew_max``).
    data : tuple
        The condensed rows ``(S_i, E_i, x_ss_i, D)`` (:func:`~optseek.programs.rows.condensed_rows`).
    r0 : ndarray
        A feasible input (``M`` samples).

    Returns
    -------
    ndarray or None
        The least-energy input when its KKT conditions are met, else ``None``.
    """
    if spec.rest not in ("exact", "hold") or spec.vibration is not None or params.slew_max is not None:
        return None
    Ss, Es = data[0], data[1]
    M, ks, r_ss = spec.horizon, params.ks, spec.r_ss
    band = params.band
    eps = BAND_SHRINK * (band.below + band.above)
    lo_b, hi_b = band.target - band.below + eps, band.target + band.above - eps
    # Inequalities lo <= a'r <= up: the band rows (both sides share a row), then the box (rows e_j, kept
    # implicit: a dense identity would double every product at M = 1000).
    offs = condensed_offsets(spec)
    B = (
        Ss[0][ks:] if len(Ss) == 1 else np.vstack([S[ks:] for S in Ss])
    )  # (one plant: a view, not an 8 MB copy at M = 1000)
    c = np.concatenate([o[ks:] for o in offs])
    nB = B.shape[0]
    box = params.r_max is not None
    rmax = np.inf if params.r_max is None else float(params.r_max)
    up = np.concatenate([hi_b - c, np.full(M if box else 0, rmax)])
    dn = np.concatenate([lo_b - c, np.full(M if box else 0, -rmax)])

    def times(v: np.ndarray) -> np.ndarray:
        return np.concatenate([B @ v, v]) if box else B @ v

    def row(i: int) -> np.ndarray:
        if i < nB:
            return B[i]
        e = np.zeros(M)
        e[i - nB] = 1.0
        return e

    E = np.vstack(Es) if Es and Es[0].shape[0] else np.zeros((0, M))
    r = np.asarray(r0, dtype=float).copy()
    Ar = times(r)
    if np.any(Ar > up + ACTIVE_TOL) or np.any(Ar < dn - ACTIVE_TOL):
        return None  # not a feasible start
    # working set: row index -> side (+1 at its upper bound, -1 at its lower)
    work: dict[int, int] = {int(i): 1 for i in np.nonzero(Ar >= up - ACTIVE_TOL)[0]}
    work |= {int(i): -1 for i in np.nonzero(Ar <= dn + ACTIVE_TOL)[0]}
    for _ in range(MAX_STEPS):
        idx = list(work)
        G = np.vstack([E, *[row(i)[None, :] for i in idx]]) if idx else E
        if G.shape[0] >= M:
            return None
        d = r - r_ss
        scale = 1.0 + float(np.linalg.norm(d))
        Q = R = None
        if G.shape[0]:
            Q, R = np.linalg.qr(G.T)
            diag = np.abs(np.diag(R))
            if diag.min() <= RANK_RTOL * diag.max():
                return None  # a degenerate working set: leave it to the solvers
            p = -(d - Q @ (Q.T @ d))  # the step to the working set's minimizer (H = 2 I)
        else:
            p = -d
        if np.linalg.norm(p) <= 1e-12 * scale:
            Ar = times(r)
            if np.any(Ar > up + ACTIVE_TOL) or np.any(Ar < dn - ACTIVE_TOL):
                return None  # (cannot happen with the ratio test below; checked, not assumed)
            if Q is None or R is None:
                return r
            lam = np.linalg.solve(R, Q.T @ (-2.0 * d))  # 2 d + G' lam = 0
            if np.linalg.norm(2.0 * d + G.T @ lam) > STATIONARITY_RTOL * (1.0 + 2.0 * float(np.linalg.norm(d))):
                return None
            mu = lam[E.shape[0] :] * np.array([work[i] for i in idx], dtype=float)  # >= 0 at an optimum
            if mu.size == 0 or mu.min() >= -DUAL_TOL * scale:
                return r
            del work[idx[int(np.argmin(mu))]]
            continue
        # the longest step along p that keeps every inequality; the first row it meets joins
        Ap, Ar = times(p), times(r)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_up = np.where(Ap > 0, (up - Ar) / Ap, np.inf)
            t_dn = np.where(Ap < 0, (dn - Ar) / Ap, np.inf)
        if work:
            t_up[idx] = np.inf
            t_dn[idx] = np.inf
        j_up, j_dn = int(np.argmin(t_up)), int(np.argmin(t_dn))
        alpha, block, side = 1.0, -1, 0
        if t_up[j_up] < alpha:
            alpha, block, side = max(float(t_up[j_up]), 0.0), j_up, 1
        if t_dn[j_dn] < alpha:
            alpha, block, side = max(float(t_dn[j_dn]), 0.0), j_dn, -1
        r = r + alpha * p
        if block >= 0:
            work[block] = side
    return None
