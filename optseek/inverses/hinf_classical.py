"""The classical H-infinity reference for Method 10: SLICOT ``sb10dd`` with bisection on gamma.

It gives the optimal level of the same weighted model-matching problem over
all stable causal ``Q``, to judge how close the fixed-order convex design of
:mod:`optseek.inverses.hinf` comes.  SLICOT is optional
(``pip install slycot``); without it :func:`classical_hinf` raises
:class:`~optseek.errors.SolverNotFound` with that line.
"""

from __future__ import annotations

import numpy as np

from ..errors import InverseError, SolverNotFound
from ..systems import SystemLike, as_system

__all__ = ["classical_hinf"]


def classical_hinf(
    system: SystemLike,
    *,
    delta: int = 3,
    weight_order: int = 2,
    bandwidth: float = 0.05,
    effort: float = 0.01,
    rtol: float = 1e-4,
) -> float:
    """The optimal H-infinity level over all stable causal ``Q`` (SLICOT ``sb10dd``, bisection on gamma).

    The generalized plant maps ``(y_d, r)`` to ``(W (z^-delta y_d - H r), eps r, y_d)``; the
    controller from ``y_d`` to ``r`` is ``Q``.  ``effort`` must be positive (``D12`` full rank).

    Parameters
    ----------
    system : SystemLike
        The system to invert.
    delta : int
        The target delay ``z^-delta`` of the model.
    weight_order, bandwidth, effort : int, float, float
        The error weight's order and bandwidth (fraction of Nyquist) and the effort penalty.
    rtol : float
        The bisection's relative tolerance.

    Returns
    -------
    float
        The optimal error norm of the classical synthesis (SLICOT ``sb10dd``).

    Raises
    ------
    SolverNotFound
        Without slycot (``pip install 'optseek[slicot]'``).
    """
    try:
        from slycot import sb10dd
    except ImportError:
        raise SolverNotFound(
            "classical_hinf needs SLICOT: pip install slycot  (or pip install 'optseek[slicot]')"
        ) from None

    H = as_system(system).require_stable()
    if effort <= 0:
        raise InverseError("the classical synthesis needs effort > 0 (D12 must have full column rank)")
    a = float(np.exp(-bandwidth * np.pi))
    hs = H.realization
    nh, m, d = hs.order, int(weight_order), int(delta)
    # W = ((1-a) z / (z - a))^m as a cascade of first-order sections, fed by e.
    nw = m
    n = nh + d + nw
    A = np.zeros((n, n))
    B = np.zeros((n, 2))  # columns: y_d, r
    C = np.zeros((3, n))
    D = np.zeros((3, 2))
    A[:nh, :nh] = hs.A
    B[:nh, 1] = hs.B[:, 0]
    # delay line of y_d
    for i in range(d):
        if i == 0:
            B[nh, 0] = 1.0
        else:
            A[nh + i, nh + i - 1] = 1.0
    # e = z^-d y_d - H r  (H strictly proper: no feedthrough of r)
    e_state = np.zeros(n)
    e_direct = np.zeros(2)
    if d > 0:
        e_state[nh + d - 1] = 1.0
    else:
        e_direct[0] = 1.0
    e_state[:nh] -= hs.C[0]
    e_direct[1] -= hs.D
    # each section: s+ = a s + (1-a) u_in ; out = a s + (1-a) u_in  (i.e. (1-a) z/(z-a))
    u_state, u_direct = e_state, e_direct
    for i in range(nw):
        j = nh + d + i
        A[j, :] += (1 - a) * u_state
        A[j, j] += a
        B[j, :] += (1 - a) * u_direct
        out_state = (1 - a) * u_state.copy()
        out_state[j] += a
        out_direct = (1 - a) * u_direct
        u_state, u_direct = out_state, out_direct
    C[0], D[0] = u_state, u_direct
    D[1, 1] = effort
    D[2, 0] = 1.0

    def feasible(g: float) -> bool:
        try:
            sb10dd(n, 2, 3, 1, 1, g, A, B, C, D)
            return True
        except Exception:  # SLICOT signals "no solution for this gamma" by an error code
            return False

    lo, hi = 0.0, 1.0
    while not feasible(hi):
        hi *= 2.0
        if hi > 1e6:
            raise InverseError("the classical H-infinity synthesis found no stabilizing solution")
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi
