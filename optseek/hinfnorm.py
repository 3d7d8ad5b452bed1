"""The H-infinity norm of a stable discrete-time system, with or without SLICOT.

With SLICOT (``pip install slycot``) python-control's ``ab13dd`` route is
used.  Without it, the system is mapped to continuous time by the inverse
bilinear transform (which preserves the norm), and the norm is bracketed by
bisection on the Hamiltonian test of Boyd, Balakrishnan and Bruinsma /
Steinbuch: ``gamma`` exceeds the norm exactly when the Hamiltonian matrix of
level ``gamma`` has no eigenvalue on the imaginary axis.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import scipy.linalg as sla

__all__ = ["HINF_RTOL", "hinf_norm"]

#: Relative width of the final bisection bracket.
HINF_RTOL = 1e-10
#: An eigenvalue with |Re| below this fraction of its size counts as on the imaginary axis.
IMAG_AXIS_RTOL = 1e-9


def _has_imaginary_eigenvalue(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, gamma: float) -> bool:
    m, p = B.shape[1], C.shape[0]
    R = gamma**2 * np.eye(m) - D.T @ D
    S = gamma**2 * np.eye(p) - D @ D.T
    Ri_Dt = np.linalg.solve(R, D.T)
    Ri_Bt = np.linalg.solve(R, B.T)
    F = A + B @ Ri_Dt @ C
    H = np.block([[F, B @ Ri_Bt], [-(gamma**2) * C.T @ np.linalg.solve(S, C), -F.T]])
    lam = np.linalg.eigvals(H)
    return bool(np.any(np.abs(lam.real) <= IMAG_AXIS_RTOL * np.maximum(1.0, np.abs(lam))))


def hinf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, *, dt: float = 1.0) -> float:
    """``max_w sigma_max(G(e^jw))`` of the stable discrete system ``(A, B, C, D)``.

    Uses SLICOT when installed, otherwise the Hamiltonian bisection of the
    module docstring (exact to :data:`HINF_RTOL`).

    Parameters
    ----------
    A, B, C, D : ndarray
        A stable discrete realization.
    dt : float
        Its sample time.

    Returns
    -------
    float
    """
    A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C, D))
    if importlib.util.find_spec("slycot") is not None:
        import control

        return float(control.norm(control.ss(A, B, C, D, dt), p="inf", tol=HINF_RTOL))
    n = A.shape[0]
    if n == 0:
        return float(np.linalg.norm(D, 2))
    # Inverse bilinear transform z = (1 + s/2) / (1 - s/2): |z| = 1 <-> Re s = 0, same norm.
    In = np.eye(n)
    Ai = np.linalg.solve((A + In).T, In).T  # (A + I)^-1
    Ac, Bc, Cc, Dc = 2 * (A - In) @ Ai, 2 * Ai @ B, 2 * C @ Ai, D - C @ Ai @ B
    # Lower bound: a frequency grid (also the unit circle's ends); upper bound grows from it.
    w = np.concatenate([[0.0, np.pi], np.linspace(0.0, np.pi, 2049)[1:-1]])
    z = np.exp(1j * w)
    lo = max(float(np.linalg.norm(D, 2)), 0.0)
    for zz in z:
        G = C @ np.linalg.solve(zz * In - A, B) + D
        lo = max(lo, float(sla.svdvals(G)[0]))
    hi = 2.0 * lo + 1e-12
    while _has_imaginary_eigenvalue(Ac, Bc, Cc, Dc, hi):
        hi *= 2.0
    lo = max(lo, float(np.linalg.norm(Dc, 2)) * (1 + 1e-15))
    while hi - lo > HINF_RTOL * hi:
        mid = 0.5 * (lo + hi)
        if _has_imaginary_eigenvalue(Ac, Bc, Cc, Dc, mid):
            lo = mid
        else:
            hi = mid
    return hi
