"""The fixed-denominator design as a linear program, with a checked certificate when a target is out of reach.

For a fixed ``den = z^kp D(z)`` the taps ``b`` of the numerator enter the
input and every output linearly (:class:`~.design_set.DesignSet`), so "one
filter settles every design plant by ``k_target``" is a polyhedron in
``b``:

* band rows ``L <= (Y_i b)(k) <= U`` for ``k0 + k_target <= k < M`` (the band
  shrunk by :data:`BAND_SHRINK`, so the verifier's strict test passes, and by
  ``ds.band_margin`` when the design asks for room; then no certificate is sought);
* the tail box ``|X_i b - x_ss,i| <= rho_i`` at ``M`` and ``Q(1) = r_ss`` (rest);
* ``|Phi b| <= r_max`` when the input is bounded, and ``|b| <= COEF_MAX``;
* with ``ds.vibration``, the input's residual-vibration rows
  (:func:`optseek.vibration.spectrum_rows`) on ``r = Phi b``.

The LP minimizes the peak ``max |r|``.  When it is infeasible, a Farkas
certificate is sought on the *necessary* rows only (band rows, the input
bound and the coefficient box; the tail rows are a design choice, not a
consequence of settling): multipliers ``mu`` with ``w = G' mu`` and
``phi(mu) > COEF_MAX ||w||_1``, where ``phi`` takes ``L`` for positive and ``U``
for negative multipliers.  Every feasible ``b`` has ``w' b >= phi`` and
``|w' b| <= COEF_MAX ||w||_1``, so none exists.  The check rebuilds ``G`` by a
second route (each plant's state recursion) and uses products only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..defaults import FACTORY, get
from ..highs_lp import LP_METHODS, solve_lp
from ..lti import simulate_ss
from ..results import Result
from .design_set import DesignSet

__all__ = ["BAND_SHRINK", "COEF_MAX", "LP_METHODS", "LP_TIME_LIMIT", "LPAnswer", "check_farkas", "fixed_denominator"]

#: The LP's band is the verifier's shrunk by this fraction (the solvers' feasibility tolerance is ~1e-7 relative).
BAND_SHRINK = 1e-4
#: Bound on each numerator tap (den is monic): part of the problem a certificate speaks about.
COEF_MAX = 1e4
#: Time limit of one LP (s): the factory value; ``optseek.defaults.get("fixed_order.lp_time_limit")`` is in force.
LP_TIME_LIMIT = FACTORY["fixed_order.lp_time_limit"].value
#: Relative floating-point safety of the certificate inequality.
CHECK_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class LPAnswer(Result):
    """One LP probe: ``status`` is ``"feasible"``, ``"infeasible"`` (with ``certified``) or ``"failed: ..."``.

    Attributes
    ----------
    k_target : int
        The target probed.
    status : str
        ``"feasible"``, ``"infeasible"`` or ``"failed: ..."``.
    num : ndarray or None
        The numerator found.
    peak_r : float or None
        Its peak ``|r|``.
    certified : bool
        For an infeasible answer: the Farkas certificate was checked.
    time_s, iterations : float, int
        HiGHS' effort.
    """

    k_target: int
    status: str
    num: np.ndarray | None
    peak_r: float | None
    certified: bool
    time_s: float
    iterations: int


def _necessary_rows(
    ds: DesignSet, den: np.ndarray, k_target: int, r_max: float | None, route: str
) -> tuple[tuple[np.ndarray, ...], np.ndarray, np.ndarray, np.ndarray]:
    """``(Phis, G, L, U)``: the bases per ``d`` and the band (and input-bound) rows every settling filter meets."""
    Phis = ds.bases(den)
    band = ds.solve_band
    lo = band.target - band.below * (1 - BAND_SHRINK)
    hi = band.target + band.above * (1 - BAND_SHRINK)
    k1 = ds.rows_from(k_target)
    G, L, U = [], [], []
    for Phi in Phis:
        for i, p in enumerate(ds.plants):
            if route == "toeplitz":
                Y = ds.toeplitz[i] @ Phi
            else:  # the second route: each plant's state recursion, column by column
                Y = np.column_stack([simulate_ss(p.realization, Phi[:, j])[0] for j in range(Phi.shape[1])])
            G.append(Y[k1:])
            L.append(np.full(ds.horizon - k1, lo))
            U.append(np.full(ds.horizon - k1, hi))
        if r_max is not None:
            G.append(Phi)
            L.append(np.full(ds.horizon, -r_max))
            U.append(np.full(ds.horizon, r_max))
    return Phis, np.vstack(G), np.concatenate(L), np.concatenate(U)


def fixed_denominator(
    ds: DesignSet,
    den: np.ndarray,
    k_target: int,
    *,
    r_max: float | None = None,
    time_limit: float | None = None,
) -> LPAnswer:
    """The least-peak numerator over ``den`` settling every plant of ``ds`` by ``k_target``, or a proof of none.

    Parameters
    ----------
    ds : DesignSet
        Plants, trajectory, window and band.
    den : ndarray
        ``z^kp D(z)``, monic, descending powers; the numerator gets ``len(den)`` taps.
    k_target : int
        The settle time asked for, in samples from the first change of ``r``.
    r_max : float, optional
        Bound on ``|r|``.
    time_limit : float
        Seconds for HiGHS.

    Returns
    -------
    LPAnswer
    """
    t0 = time.perf_counter()
    den = np.asarray(den, float) / float(den[0])
    Phis, G, L, U = _necessary_rows(ds, den, k_target, r_max, "toeplitz")
    taps = den.size
    time_limit = get("fixed_order.lp_time_limit") if time_limit is None else float(time_limit)
    # Variables [b, t]: minimize t with |Phi b| <= t (the peak input).
    A_ub = [np.hstack([G, np.zeros((G.shape[0], 1))]), np.hstack([-G, np.zeros((G.shape[0], 1))])]
    b_ub = [U, -L]
    ones = np.ones((ds.horizon, 1))
    for Phi in Phis:
        A_ub += [np.hstack([Phi, -ones]), np.hstack([-Phi, -ones])]
        b_ub += [np.zeros(ds.horizon), np.zeros(ds.horizon)]
        for E, (x_ss, rho) in zip(ds.state_maps, ds.tail_box, strict=True):
            X = E @ Phi
            A_ub += [np.hstack([X, np.zeros((X.shape[0], 1))]), np.hstack([-X, np.zeros((X.shape[0], 1))])]
            b_ub += [x_ss + rho, -(x_ss - rho)]
        vib = ds.vibration_rows(Phi)
        if vib is not None:  # a design choice like the tail box: not among the certificate's necessary rows
            V, vlo, vhi = vib
            A_ub += [np.hstack([V, np.zeros((V.shape[0], 1))]), np.hstack([-V, np.zeros((V.shape[0], 1))])]
            b_ub += [vhi, -vlo]
    a, c = ds.dc_row(den)
    res, it = solve_lp(
        np.r_[np.zeros(taps), 1.0],
        A_ub=np.vstack(A_ub),
        b_ub=np.concatenate(b_ub),
        A_eq=np.r_[a, 0.0][None, :],
        b_eq=[c],
        bounds=[(-COEF_MAX, COEF_MAX)] * taps + [(0, None)],
        time_limit=time_limit,
    )
    if res.status == 0:
        b = np.asarray(res.x[:taps])
        peak = max(float(np.max(np.abs(Phi @ b))) for Phi in Phis)
        return LPAnswer(k_target, "feasible", b, peak, False, time.perf_counter() - t0, it)
    if res.status != 2:
        return LPAnswer(k_target, f"failed: {res.message}", None, None, False, time.perf_counter() - t0, it)
    # On a tightened band an infeasible target says nothing about the real one: no certificate is sought.
    certified = ds.band_margin == 0 and _certify(ds, den, k_target, r_max, (G, L, U), time_limit)
    return LPAnswer(k_target, "infeasible", None, None, certified, time.perf_counter() - t0, it)


def _certify(
    ds: DesignSet,
    den: np.ndarray,
    k_target: int,
    r_max: float | None,
    rows: tuple[np.ndarray, np.ndarray, np.ndarray],
    time_limit: float,
) -> bool:
    """Seek multipliers on the LP's necessary ``rows`` (an LP of its own) and check them by the second route."""
    G, L, U = rows
    m, taps = G.shape
    # max  L' mp - U' mm - C 1's   s.t.  -s <= G'(mp - mm) <= s,  sum(mp + mm) <= 1,  mp, mm, s >= 0
    Gt = G.T
    A_ub = np.vstack(
        [
            np.hstack([Gt, -Gt, -np.eye(taps)]),
            np.hstack([-Gt, Gt, -np.eye(taps)]),
            np.r_[np.ones(2 * m), np.zeros(taps)][None, :],
        ]
    )
    b_ub = np.r_[np.zeros(2 * taps), 1.0]
    cost = -np.r_[L, -U, -COEF_MAX * np.ones(taps)]
    res, _ = solve_lp(cost, A_ub=A_ub, b_ub=b_ub, bounds=(0, None), time_limit=time_limit)
    if res.status != 0 or -res.fun <= 0:
        return False
    mu = res.x[:m] - res.x[m : 2 * m]
    return check_farkas(ds, den, k_target, r_max, mu)


def check_farkas(ds: DesignSet, den: np.ndarray, k_target: int, r_max: float | None, mu: np.ndarray) -> bool:
    """True when ``mu`` proves that no numerator with ``|b| <= COEF_MAX`` meets the necessary rows.

    The rows are rebuilt by each plant's state recursion, not by the LP's Toeplitz products.

    Parameters
    ----------
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    den : ndarray
        The fixed denominator.
    k_target : int
        The target.
    r_max : float or None
        The bound on ``|r|``.
    mu : ndarray
        The multipliers.

    Returns
    -------
    bool
    """
    _, G, L, U = _necessary_rows(ds, np.asarray(den, float) / float(den[0]), k_target, r_max, "state")
    if mu.shape != (G.shape[0],):
        return False
    w = G.T @ mu
    phi = float(np.sum(np.where(mu > 0, mu * L, mu * U)))
    reach = COEF_MAX * float(np.sum(np.abs(w)))
    scale = float(np.sum(np.abs(mu) * np.maximum(np.abs(L), np.abs(U)))) + reach
    return phi - reach > CHECK_RTOL * scale
