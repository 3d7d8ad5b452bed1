"""An output of one realization re-expressed on another realization's state (:func:`output_in_basis`).

The rows a program adds between samples are the loop's output at instants inside the period,
``y(kT + s) = C_s X(k) + D_s v(k)`` on the loop's physical state ``X``.  Each such output has the
closed loop's denominator, so on the closed loop's own (balanced) realization ``(A, B)`` it is
``C'_s x(k) + D_s r(k)`` for one row ``C'_s``: the program's band rows at the instant then read the
states the program already has, instead of a new block of states and dynamics per instant (on
``ieej_hdd`` with 16 instants, 726 512 nonzeros became about 90 000).

``C'_s`` is fitted on the frequency response: ``C'_s (zI - A)^{-1} B = C_s (zI - A_X)^{-1} B_X`` at
points of a circle outside the poles, both sides computed from state space (no polynomial), by
least squares; the caller checks the result against the transfer function
(:meth:`optseek.systems.System.with_realization`).
"""

from __future__ import annotations

import numpy as np

from .errors import InvalidSystemError
from .lti import StateSpace

__all__ = ["FIT_POINTS_PER_STATE", "FIT_RADIUS", "output_in_basis"]

#: Circle the frequency responses are matched on: outside every stable pole, where ``(zI - A)^{-1}`` is
#: well conditioned, and close enough to the unit circle that the slow modes stay distinct.
FIT_RADIUS = 1.1
#: Points on the upper half of that circle per state: three give a least-squares problem with six real
#: equations per unknown.
FIT_POINTS_PER_STATE = 3


def output_in_basis(like: StateSpace, A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Rows ``C'`` with ``C' (zI - like.A)^{-1} like.B = C (zI - A)^{-1} B`` for every ``z``.

    Parameters
    ----------
    like : StateSpace
        The realization whose state the rows read (minimal, stable: a program's plant).
    A : ndarray, (N, N)
        The other realization's state matrix (the loop's physical state).
    B : ndarray, (N,)
        Its input column for the same input as ``like``'s.
    C : ndarray, (m, N)
        Its output rows (one per instant).

    Returns
    -------
    ndarray, (m, n)
        The rows on ``like``'s state.  Exact when both realize transfer functions with the same
        denominator and ``like`` is minimal; the caller checks (a least-squares fit of anything
        else is not a realization).

    Raises
    ------
    InvalidSystemError
        For shapes that do not fit.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(-1)
    C = np.atleast_2d(np.asarray(C, dtype=float))
    N, n = A.shape[0], like.order
    if A.shape != (N, N) or B.size != N or C.shape[1] != N:
        raise InvalidSystemError(f"output_in_basis: A {A.shape}, B {B.shape}, C {C.shape} do not fit together")
    z = FIT_RADIUS * np.exp(1j * np.linspace(0.0, np.pi, FIT_POINTS_PER_STATE * max(n, 1)))
    eye_n, eye_N = np.eye(n), np.eye(N)
    b = like.B.reshape(-1)
    G = np.array([np.linalg.solve(zj * eye_n - like.A, b) for zj in z])  # (points, n)
    H = np.array([np.linalg.solve(zj * eye_N - A, B) for zj in z]) @ C.T  # (points, m)
    lhs = np.vstack([G.real, G.imag])
    rhs = np.vstack([H.real, H.imag])
    rows, *_ = np.linalg.lstsq(lhs, rhs, rcond=None)
    return np.asarray(rows.T)
