"""The stable-spline priors of the kernel estimate (:mod:`optseek.adapt.kernel`): their matrices and square roots.

* ``"tc"`` (tuned/correlated): ``K_ij = beta^max(i, j)``, with an exact square root (:func:`_tc_scale`);
* ``"dc"`` (diagonal/correlated): ``K_ij = beta^((i + j) / 2) rho^|i - j|``, factored by Cholesky with a
  small jitter.

References: Pillonetto and De Nicolao 2010; Chen, Ohlsson and Ljung 2012 (see :mod:`optseek.adapt.kernel`).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = ["KERNELS", "KERNEL_JITTER", "kernel_matrix"]

#: The stable-spline kernels (see the module docstring).
KERNELS: tuple[str, ...] = ("tc", "dc")
#: Relative jitter added to the ``"dc"`` kernel's diagonal before its Cholesky factor (its smallest
#: eigenvalues fall like ``beta^n``; the jitter is far below any posterior variance).  The ``"tc"``
#: kernel has an exact factor and needs none.
KERNEL_JITTER = 1e-10


def kernel_matrix(kind: str, taps: int, beta: float, rho: float = 0.0) -> np.ndarray:
    """The stable-spline kernel ``K`` on ``taps`` lags (see the module docstring).

    Parameters
    ----------
    kind : {"tc", "dc"}
        The kernel.
    taps : int
        Its size.
    beta : float
        The decay per sample, in ``(0, 1)``.
    rho : float
        ``"dc"`` only: the correlation between neighbouring lags, in ``(-1, 1)``.

    Returns
    -------
    ndarray
        ``taps x taps``, symmetric positive semidefinite.
    """
    if kind not in KERNELS:
        raise InputError(f"kernel must be one of {', '.join(KERNELS)}, got {kind!r}")
    i = np.arange(taps)
    if kind == "tc":
        return beta ** np.maximum.outer(i, i).astype(float)
    return beta ** (np.add.outer(i, i) / 2.0) * rho ** np.abs(np.subtract.outer(i, i)).astype(float)


def _tc_scale(taps: int, beta: float) -> np.ndarray:
    """``s`` with ``K_tc = U diag(s^2) U'``, ``U`` the upper triangle of ones (``U_ik = 1`` for ``i <= k``).

    ``beta^max(i, j) = sum_{k >= max(i, j)} w_k`` with ``w_k = beta^k (1 - beta)`` below the last lag
    and ``w_{n-1} = beta^(n-1)``: an exact square root, and ``L' G L = (s s') * (U' G U)`` where
    ``U' G U`` is ``G``'s two-dimensional cumulative sum, the same for every ``beta``.
    """
    w = beta ** np.arange(taps, dtype=float)
    w[:-1] *= 1.0 - beta
    return np.sqrt(w)


def _factor(kind: str, taps: int, beta: float, rho: float) -> np.ndarray:
    """A square root ``L`` of the kernel, ``K = L L'``: exact for ``"tc"``, a jittered Cholesky factor for ``"dc"``."""
    if kind == "tc":
        return np.triu(np.ones((taps, taps))) * _tc_scale(taps, beta)
    K = kernel_matrix(kind, taps, beta, rho)
    K[np.diag_indices(taps)] += KERNEL_JITTER * max(float(np.max(np.diag(K))), 1e-300)
    return np.linalg.cholesky(K)
