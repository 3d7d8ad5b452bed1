"""The kernel estimate's marginal likelihood (:mod:`optseek.adapt.kernel`): ``lambda`` and ``sigma^2`` profiled out.

For one decay, in the eigenbasis of ``L' G L``, the likelihood is a function of the ratio
``gamma = lambda / sigma^2`` alone once ``sigma^2`` takes its closed form (:func:`_profile_ratio`); a
slow mode's gains beside the taps are profiled out too (:func:`~optseek.adapt.tail.profile_fixed`).
:func:`_neg_log_likelihood` is the same value by a Cholesky factor, for checking.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .tail import profile_fixed

__all__ = ["RATIO_GRID", "RATIO_RANGE", "RATIO_REFINE", "RATIO_XATOL"]

#: The ratio ``gamma = lambda / sigma^2`` searched, as ``log(gamma * max eigenvalue)``: from a prior
#: 400 times below the data's information to 1e12 above it (no regularisation at all).
RATIO_RANGE = (-6.0, 28.0)
#: Grid points over :data:`RATIO_RANGE` (a step of 1 in ``log gamma``) before finer grids refine the best.
RATIO_GRID = 35
#: Points of each finer grid, over the best point's two neighbouring steps (each step a tenth of the last).
RATIO_REFINE = 21
#: The last grid's step in ``log gamma`` (a 1 % change of the ratio).
RATIO_XATOL = 1e-2


def _neg_log_likelihood(
    lam: float, sigma2: float, L: np.ndarray, G: np.ndarray, b: np.ndarray, zz: float, N: int
) -> tuple[float, np.ndarray]:
    """``-log p(z)`` up to ``N log 2 pi / 2``, and the Cholesky factor of ``sigma^2 I + lambda L' G L``."""
    n = L.shape[0]
    S = sigma2 * np.eye(n) + lam * (L.T @ G @ L)
    C = np.linalg.cholesky((S + S.T) / 2)
    w = sla.solve_triangular(C, L.T @ b, lower=True)
    quad = (zz - lam * float(w @ w)) / sigma2
    logdet = (N - n) * np.log(sigma2) + 2.0 * float(np.sum(np.log(np.diag(C))))
    return 0.5 * (logdet + quad), C


def _profile_ratio(
    ev: np.ndarray, c2: np.ndarray, zz: float, N: int, floor: float, fixed: tuple[np.ndarray, ...] | None = None
) -> tuple[float, float, float]:
    """``-log p(z)`` over the ratio ``gamma = lambda / sigma^2``, ``sigma^2`` in closed form; its minimum.

    In the eigenbasis of ``L' G L`` (eigenvalues ``ev``, ``c2`` the squared coordinates of ``L' b``),
    ``-2 log p = N log sigma^2 + sum log(1 + gamma ev) + (z'z - gamma sum c2 / (1 + gamma ev)) / sigma^2``
    (plus ``N log 2 pi``), minimised by ``sigma^2 = (z'z - gamma sum c2 / (1 + gamma ev)) / N``: a
    one-dimensional search, ``O(n)`` per point.  With ``fixed = (cb, cp, Psi'Psi, Psi'z)`` a slow mode's
    gains are profiled out as well (:func:`~optseek.adapt.tail.profile_fixed`).  Returns ``(value, lambda, sigma^2)``.
    """
    top = max(float(np.max(ev, initial=0.0)), 1e-300)

    def residual(g: np.ndarray) -> np.ndarray:
        q = zz - np.sum(g * c2 / (1.0 + g * ev), axis=1)
        return q if fixed is None else q - profile_fixed(g, ev, *fixed)

    def value(lg: np.ndarray) -> np.ndarray:
        g = np.exp(lg)[:, None]
        sig2 = np.maximum(residual(g) / N, floor)
        return 0.5 * (N * np.log(sig2) + np.sum(np.log1p(g * ev), axis=1) + N)

    grid = np.linspace(RATIO_RANGE[0], RATIO_RANGE[1], RATIO_GRID) - np.log(top)
    lo, hi = grid[0], grid[-1]
    step = float(grid[1] - grid[0])
    vals = value(grid)
    k = int(np.argmin(vals))
    lg, best = float(grid[k]), float(vals[k])
    # Finer grids around the best point (each a tenth of the last step), vectorised: a scalar
    # search's Python overhead per point was most of this function's time.
    while step > RATIO_XATOL * (1.0 + 1e-9):  # (a tenth of 0.1 rounds above 0.01)
        grid = np.clip(np.linspace(lg - step, lg + step, RATIO_REFINE), lo, hi)
        step = 2.0 * step / (RATIO_REFINE - 1)
        vals = value(grid)
        k = int(np.argmin(vals))
        if vals[k] < best:
            lg, best = float(grid[k]), float(vals[k])
    g = float(np.exp(lg))
    if fixed is None:  # (the scalar form, as before the tail: the same rounding)
        sig2 = max((zz - g * float(np.sum(c2 / (1.0 + g * ev)))) / N, floor)
    else:
        sig2 = max(float(residual(np.array([[g]]))[0]) / N, floor)
    return best, g * sig2, sig2
