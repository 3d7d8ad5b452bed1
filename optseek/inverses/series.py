"""Methods 8 and 9: noncausal Taylor series of ``1/B_n`` (eqs. 42-45)."""

from __future__ import annotations

import numpy as np

from ..checks import is_int
from ..errors import InverseError, LimitError
from ..systems import System, as_system
from .base import FilterInverse, bn_inverse

__all__ = ["MAX_TAYLOR_ORDER", "taylor", "taylor_coefficients", "zero_order"]

#: Largest series order mT accepted: the filter has order about mT + n and kp = p + mn + mT samples
#: of preactuation, and the coefficients of 1/B_n shrink like ``|z_nmp|^-i``, so higher orders add nothing.
MAX_TAYLOR_ORDER = 200


def taylor_coefficients(bn: np.ndarray, order: int) -> np.ndarray:
    """``alpha_0 .. alpha_mT`` with ``1/B_n(z) = sum alpha_i z^i`` near ``z = 0``.

    The expansion in *positive* powers of ``z`` converges inside the smallest
    NMP zero, so it is the noncausal (anticausal) stable inverse.

    Parameters
    ----------
    bn : ndarray
        ``B_n``, descending powers of ``z``.
    order : int
        The series order ``mT``.

    Returns
    -------
    ndarray
        ``alpha_0 .. alpha_mT``.
    """
    beta = np.asarray(bn, dtype=float)[::-1]  # ascending powers of z
    alpha = np.zeros(order + 1)
    alpha[0] = 1.0 / beta[0]
    for i in range(1, order + 1):
        m = min(i, beta.size - 1)
        alpha[i] = -np.dot(beta[1 : m + 1], alpha[i - m : i][::-1]) / beta[0]
    return alpha


def taylor(system: System, *, order: int) -> FilterInverse:
    """Noncausal Taylor-series inverse of order ``mT`` (Method 8, eq. 42).

    ``Btilde_n^-1 = sum_{i<=mT} alpha_i z^i / (B_n(1) sum alpha_i)``; the
    ``y_d -> y`` map (eq. 43) is FIR with unity DC gain and
    ``kp = p + mn + mT``.

    Parameters
    ----------
    system : System
        The system to invert.
    order : int
        Series order ``mT >= 0``; ``order=0`` is the zero-order series (Method 9).

    Returns
    -------
    FilterInverse
        ``kp = p + mn + mT``.

    Raises
    ------
    InverseError, LimitError
        For an order that is not a non-negative integer, or above :data:`MAX_TAYLOR_ORDER`.

    Examples
    --------
    >>> import optseek
    >>> H = optseek.load_problem("stw").system
    >>> optseek.inverses.taylor(H, order=2).kp
    6
    """
    if not is_int(order) or order < 0:
        raise InverseError(f"the Taylor series order must be a non-negative integer, got {order!r}")
    if order > MAX_TAYLOR_ORDER:
        raise LimitError(f"Taylor order {order} exceeds the cap {MAX_TAYLOR_ORDER}; lower --order")
    order = int(order)
    system = as_system(system)
    f = system.factor()
    alpha = taylor_coefficients(f.bn, order)
    s = float(np.sum(alpha))
    if abs(s) < 1e-14 * float(np.max(np.abs(alpha))):
        raise InverseError(
            f"the Taylor coefficients of order {order} sum to zero; the DC normalization of eq. (42) fails"
        )
    kp = f.p + f.mn + order
    n_tilde = alpha[::-1] / (f.bn_at_one * s)  # descending powers of z
    return bn_inverse(system, name="taylor", method=8, n_tilde=n_tilde, d_tilde=[1.0], kp=kp, options={"order": order})


def zero_order(system: System) -> FilterInverse:
    """Zero-order series inverse (Method 9, eqs. 44-45): ``Btilde_n^-1 = 1/B_n(1)``.

    The NMP zeros are simply ignored; ``y_d -> y`` is the FIR filter
    ``B_n(z) / (z^(p+mn) B_n(1))`` and ``kp = p + mn``.

    Parameters
    ----------
    system : System
        The system to invert (``H_CL`` for FFCLI, the plant for FFPI/FFMPI).

    Returns
    -------
    FilterInverse
        ``kp = p + mn``.

    Examples
    --------
    >>> import optseek
    >>> H = optseek.load_problem("stw").system
    >>> optseek.inverses.zero_order(H).kp
    4
    """
    system = as_system(system)
    f = system.factor()
    return bn_inverse(system, name="zero_order", method=9, n_tilde=[1.0 / f.bn_at_one], d_tilde=[1.0], kp=f.p + f.mn)
