"""The shape of a fixed-order inverse filter and a pole parameterization that is stable by construction.

A fixed-order inverse is ``Q(z) = N(z) / (z^kp D(z))`` in descending powers of
``z``: ``N`` has ``order + 1`` taps, ``D`` is monic of degree ``poles`` and
``order = kp + poles``, so ``Q`` is causal (``len(num) == len(den)``) and
``r = Q y_d``.  The ``kp`` poles at the origin are the pure delays of eq. (13)'s
``z^kp``: the filter sees ``kp`` samples of ``y_d`` ahead of the output it aims
for (the preactuation).

The free poles ``D`` are written as second-order sections ``z^2 + a1 z + a2``
(and one first-order section ``z + a`` for an odd count) with

    a2 = rho^2 tanh(t2),   a1 = rho (1 + tanh(t2)) tanh(t1),   a = rho tanh(t),

which maps every real ``t`` onto the interior of the stability triangle of
``w^2 + (a1/rho) w + a2/rho^2``: every pole lies strictly inside the circle
``|z| < rho`` whatever the NLP does (``t = 0`` puts the poles at the origin).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..checks import is_int, is_real
from ..errors import InputError

__all__ = ["DEFAULT_RHO", "POLE_TOL", "THETA_MAX", "FilterShape", "den_from_theta", "theta_from_poles"]

#: Default pole radius: the filter's own transient decays at least like ``0.95^k``
#: (STW's minimum-phase closed-loop zeros, which the closed-form inverses put in ``D``, lie at 0.938).
DEFAULT_RHO = 0.95
#: A pole counts as inside ``rho`` when ``|p| <= rho + POLE_TOL`` (roots of a polynomial are
#: computed in floating point; a double root is found to about sqrt(eps)).
POLE_TOL = 1e-7
#: The NLP keeps ``|t| <= THETA_MAX``: ``tanh`` then stays ``6.7e-4`` away from 1, so the poles stay
#: a margin inside ``rho`` instead of reaching it in floating point.
THETA_MAX = 4.0
#: The inverse map clips the section coefficients to ``tanh(THETA_MAX)`` (``atanh`` is finite only inside).
_CLIP = float(np.tanh(THETA_MAX))


@dataclass(frozen=True)
class FilterShape:
    """``order`` = deg ``z^kp D``: ``kp`` poles at the origin, ``poles = order - kp`` free ones inside ``rho``.

    Parameters
    ----------
    order : int
        The filter's order, ``len(den) - 1``.
    kp : int
        Poles at the origin, ``0 <= kp <= order``.
    rho : float
        The free poles' radius bound, in ``(0, 1)``.

    Raises
    ------
    InputError
        For an order or ``kp`` out of range, or ``rho`` outside ``(0, 1)``.
    """

    order: int
    kp: int = 0
    rho: float = DEFAULT_RHO

    def __post_init__(self) -> None:
        if not is_int(self.order) or not 0 <= self.order <= 64:
            raise InputError(f"order must be an integer in [0, 64], got {self.order!r}")
        if not is_int(self.kp) or not 0 <= self.kp <= self.order:
            raise InputError(f"kp must be an integer in [0, order = {self.order}], got {self.kp!r}")
        if not is_real(self.rho) or not 0 < self.rho < 1:
            raise InputError(f"rho (the pole radius) must lie in (0, 1), got {self.rho!r}")

    @property
    def poles(self) -> int:
        """The number of free poles."""
        return self.order - self.kp

    @property
    def taps(self) -> int:
        """The numerator's length, ``order + 1``."""
        return self.order + 1

    @property
    def n_theta(self) -> int:
        """The number of pole parameters (one per free pole)."""
        return self.poles

    def den(self, theta: Any) -> np.ndarray:
        """``z^kp D(z)`` for the parameters ``theta`` (numpy)."""
        return np.concatenate([den_from_theta(np.asarray(theta, float), self.rho, np), np.zeros(self.kp)])

    def check_poles(self, den: np.ndarray) -> float:
        """The largest pole radius of ``den``; raises if it exceeds ``rho`` (a design this module made never does)."""
        roots = np.roots(np.asarray(den, float)) if len(den) > 1 else np.zeros(0)
        radius = float(np.max(np.abs(roots))) if roots.size else 0.0
        if radius > self.rho + POLE_TOL:
            raise InputError(f"a pole of the filter lies at radius {radius:.6g}, outside rho = {self.rho:g}")
        return radius


def den_from_theta(theta: Any, rho: float, xp: Any = None) -> Any:
    """The monic ``D(z)`` (descending powers) for pole parameters ``theta``; ``xp`` is numpy or casadi.

    With casadi the result is a list of symbolic coefficients (leading 1 first).

    Parameters
    ----------
    theta : array
        The pole parameters.
    rho : float
        The pole radius.
    xp : module, optional
        ``numpy`` (the default) or ``casadi``.

    Returns
    -------
    array
        ``D(z)``'s coefficients.
    """
    xp = np if xp is None else xp  # (a module as the default would print its path in the API pages)
    n = int(theta.shape[0]) if hasattr(theta, "shape") else len(theta)
    tanh = xp.tanh
    coeffs: Any = [1.0]
    for s in range(n // 2):
        c2 = tanh(theta[2 * s + 1])
        a2 = rho * rho * c2
        a1 = rho * (1 + c2) * tanh(theta[2 * s])
        coeffs = _polymul(coeffs, [1.0, a1, a2])
    if n % 2:
        coeffs = _polymul(coeffs, [1.0, rho * tanh(theta[n - 1])])
    if xp is np:
        return np.array([float(c) for c in coeffs])
    return coeffs


def _polymul(p: list[Any], q: list[Any]) -> list[Any]:
    out: list[Any] = [0.0] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] = out[i + j] + a * b
    return out


def theta_from_poles(poles: np.ndarray, rho: float) -> np.ndarray:
    """Parameters whose ``D`` has ``poles`` (complex ones in conjugate pairs), clipped strictly inside ``rho``.

    Complex pairs make one section each; real poles are paired by size, and an odd one
    left over makes the first-order section.

    Parameters
    ----------
    poles : ndarray
        The poles.
    rho : float
        The pole radius.

    Returns
    -------
    ndarray
    """
    p = np.asarray(poles, dtype=complex).ravel()
    r = np.abs(p)
    p = np.where(r > _CLIP * rho, p / np.maximum(r, 1e-300) * _CLIP * rho, p)
    cplx = p[p.imag > 1e-12]
    real = np.sort(p[np.abs(p.imag) <= 1e-12].real)
    rest = real[-1:] if p.size % 2 else real[:0]  # the first-order section (odd counts)
    real = real[:-1] if p.size % 2 else real
    quads = [(-2 * z.real, abs(z) ** 2) for z in cplx]
    quads += [(-(a + b), a * b) for a, b in zip(real[0::2], real[1::2], strict=True)]
    theta = []
    for a1, a2 in quads:
        c2 = np.clip(a2 / rho**2, -_CLIP, _CLIP)
        c1 = np.clip(a1 / rho / (1 + c2), -_CLIP, _CLIP)
        theta += [np.arctanh(c1), np.arctanh(c2)]
    for a in rest:
        theta.append(np.arctanh(np.clip(-a / rho, -_CLIP, _CLIP)))
    return np.array(theta, dtype=float)
