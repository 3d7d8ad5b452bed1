"""Starting points for the NLP: the convex design, or any closed-form inverse fitted to the chosen order.

A closed-form inverse ``Q = num/den`` is brought to a :class:`~.shape.FilterShape`
in two steps: its poles off the origin, largest first, become the free poles
(clipped inside ``rho``; missing ones start at the origin), and the taps are
the least-squares fit of its input ``r_Q = Q y_d`` on the design window with
the rest condition ``Q(1) = r_ss`` imposed exactly (a null-space solve).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..inverses.base import FilterInverse, Inverse
from ..lti import filter_tf
from .design_set import DesignSet
from .shape import FilterShape, theta_from_poles

__all__ = ["ORIGIN_TOL", "default_denominator", "fit_inverse", "from_denominator"]

#: A pole of a closed-form inverse this close to 0 is one of its delays (``z^kp``), not a free pole.
ORIGIN_TOL = 1e-8


def default_denominator(ds: DesignSet, shape: FilterShape) -> np.ndarray:
    """``z^kp B_mCL(z)`` (monic) when the shape's free poles number ``deg B_mCL``, else ``z^order`` (FIR).

    ``B_mCL`` is the nominal closed loop's minimum-phase numerator, the denominator
    the closed-form inverses of eqs. (38)-(44) share.

    Parameters
    ----------
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    shape : FilterShape
        The filter's order, ``kp`` and pole radius.

    Returns
    -------
    ndarray
    """
    bm = np.asarray(ds.plants[0].factor().bm_with_gain, float)
    bm = bm / bm[0]
    if shape.poles == bm.size - 1:
        return np.concatenate([bm, np.zeros(shape.kp)])
    return np.concatenate([[1.0], np.zeros(shape.order)])


def from_denominator(den: np.ndarray, num: np.ndarray, shape: FilterShape) -> tuple[np.ndarray, np.ndarray]:
    """NLP parameters of a design with a known denominator (e.g. the LP's): its free poles and its taps.

    Parameters
    ----------
    den, num : ndarray
        The design.
    shape : FilterShape
        The filter's order, ``kp`` and pole radius.

    Returns
    -------
    tuple of ndarray
        ``(theta, b)``.
    """
    den = np.asarray(den, float) / float(den[0])
    free = np.trim_zeros(den, "b")
    poles = np.roots(free) if free.size > 1 else np.zeros(0)
    return _theta(poles, shape), np.asarray(num, float) / float(np.asarray(den)[0])


def _theta(poles: np.ndarray, shape: FilterShape) -> np.ndarray:
    p = poles[np.abs(poles) > ORIGIN_TOL]
    p = p[np.argsort(-np.abs(p))][: shape.poles]
    # Keep conjugate pairs whole: a lone complex pole (its mate cut off) moves to the real axis.
    keep = [z if abs(z.imag) < 1e-12 or np.any(np.isclose(p, np.conj(z))) else complex(z.real) for z in p]
    full = np.r_[np.asarray(keep, complex), np.zeros(shape.poles - len(keep))]
    return theta_from_poles(full, shape.rho)


def fit_inverse(inverse: Inverse, ds: DesignSet, shape: FilterShape) -> tuple[np.ndarray, np.ndarray]:
    """``(theta, b)``: the closed-form ``inverse`` at the order of ``shape`` (see the module docstring).

    Parameters
    ----------
    inverse : Inverse
        A closed-form inverse.
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    shape : FilterShape
        The filter's order, ``kp`` and pole radius.

    Returns
    -------
    tuple of ndarray
    """
    if not isinstance(inverse, FilterInverse):
        raise TypeError(f"{inverse.label} is not an LTI filter; only filter inverses can start the NLP")
    theta = _theta(np.roots(np.asarray(inverse.den, float)), shape)
    den = shape.den(theta)
    r_q = np.concatenate([filter_tf(inverse.num, inverse.den, yd) for yd in ds.yds])
    Phi = np.vstack(ds.bases(den))  # one least-squares fit over every trajectory
    a, c = ds.dc_row(den)
    # min ||Phi b - r_q|| subject to a b = c: b = b0 + Z z with a b0 = c and Z spanning a's null space.
    b0 = a * (c / float(a @ a))
    Z = sla.null_space(a[None, :])
    z, *_ = np.linalg.lstsq(Phi @ Z, r_q - Phi @ b0, rcond=None)
    return theta, b0 + Z @ z
