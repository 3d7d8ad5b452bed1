"""Multirate feedforward: ``u_ff`` changes ``rate`` times per sample period, the compensator at the servo rate.

The plant's input is ``u(t) = w(t - tau)`` with ``w = u_fb + u_ff``: the compensator's output
``u_fb(k)`` held for the whole period ``T``, the feedforward ``u_ff(k, p)`` held for the ``p``-th of
``rate`` sub-periods of ``h = T / rate``, and both delayed by the plant's input delay ``tau``.  At
the servo rate this is one discrete system with inputs ``v(k) = [r(k), u_ff(k, 0), ..., u_ff(k,
rate - 1)]``, and the output at any offset of the period is again an exact linear map of its state
and ``v(k)`` (matrix exponentials over the stretches where ``u(t)`` is constant):
:func:`multirate_lift` builds it, in the same :class:`~optseek.sampled.Lifting` as
:meth:`SampledLoop.lift <optseek.sampled.SampledLoop.lift>`, so the proof between samples of
:func:`~optseek.intersample.settle_between` applies unchanged.

The loop's state is the plant's ``x(kT)``, the parts of the previous period's ``w`` still to enter
the plant after ``kT`` (those with ``(p + 1) h + tau > T``; at ``rate = 1`` the one delayed input
``u(k-1)`` of :attr:`SampledPlant.augmented <optseek.sampled.SampledPlant.augmented>`), and the
compensator's state.  At ``rate = 1`` the lifting is :meth:`SampledLoop.lift
<optseek.sampled.SampledLoop.lift>`'s (the tests compare them).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from .checks import is_int
from .errors import InputError, InvalidSystemError
from .sampled import Lifting, SampledLoop

__all__ = ["MAX_RATE", "check_rate", "feedforward_breaks", "multirate_grid", "multirate_lift"]

#: Largest number of feedforward changes per sample period.
MAX_RATE = 64
#: Two offsets closer than this fraction of ``T`` are one (the breaks are sums of floating-point times).
BREAK_RTOL = 1e-12


def check_rate(rate: object) -> int:
    """``rate`` as an int in ``[1, MAX_RATE]``, or a clear error.

    Parameters
    ----------
    rate : int
        Feedforward changes per sample period.

    Returns
    -------
    int

    Raises
    ------
    InputError
        For anything else.
    """
    if not is_int(rate) or not 1 <= int(rate) <= MAX_RATE:  # type: ignore[call-overload]
        raise InputError(
            f"the feedforward rate must be an integer in [1, {MAX_RATE}] changes per sample period, got {rate!r}"
        )
    return int(rate)  # type: ignore[call-overload]


def feedforward_breaks(loop: SampledLoop, rate: int) -> np.ndarray:
    """The offsets in ``[0, T)`` where the plant's input may change: ``0``, ``tau`` and ``tau + p T / rate`` mod ``T``.

    Parameters
    ----------
    loop : SampledLoop
        The loop (its plant's ``T`` and ``tau``).
    rate : int
        Feedforward changes per sample period.

    Returns
    -------
    ndarray
        Sorted offsets; between two neighbours ``u(t)`` is constant.
    """
    rate = check_rate(rate)
    T, tau = loop.dt, loop.plant.delay
    s = np.mod(tau + np.arange(rate) * (T / rate), T)
    return _unique(np.concatenate([[0.0, tau], s]), T)


def multirate_grid(loop: SampledLoop, points: int, rate: int) -> np.ndarray:
    """:meth:`SampledLoop.grid <optseek.sampled.SampledLoop.grid>` with the feedforward's breaks added.

    Parameters
    ----------
    loop : SampledLoop
        The loop.
    points : int
        Equally spaced points per period.
    rate : int
        Feedforward changes per sample period.

    Returns
    -------
    ndarray
        Sorted offsets in ``[0, T)``; the input is constant between neighbours (the proof between them needs it).
    """
    return _unique(np.concatenate([loop.grid(points), feedforward_breaks(loop, rate)]), loop.dt)


def _unique(s: np.ndarray, T: float) -> np.ndarray:
    s = np.sort(np.where(np.abs(s - T) <= BREAK_RTOL * T, 0.0, s))
    keep = np.concatenate([[True], np.diff(s) > BREAK_RTOL * T])
    return s[keep]


def _source(sigma: float, T: float, tau: float, rate: int) -> tuple[bool, int]:
    """Which ``w`` drives the plant at offset ``sigma``: (from the previous period, its sub-period)."""
    t = sigma - tau
    prev = t < 0
    p = int(np.floor((t + T if prev else t) / (T / rate)))  # at a midpoint: never near a break
    return bool(prev), min(max(p, 0), rate - 1)


def multirate_lift(loop: SampledLoop, rate: int, offsets: Sequence[float] | np.ndarray) -> Lifting:
    """The loop with a feedforward of ``rate`` changes per period, at ``offsets``, as one discrete system.

    Parameters
    ----------
    loop : SampledLoop
        The loop (continuous plant, delay, discrete compensator).
    rate : int
        Feedforward changes per sample period (1 is :meth:`SampledLoop.lift <optseek.sampled.SampledLoop.lift>`).
    offsets : sequence of float
        Offsets in ``[0, T)``, ascending and starting at 0 (e.g. :func:`multirate_grid`).

    Returns
    -------
    Lifting
        Inputs ``v(k) = [r(k), u_ff(k, 0), ..., u_ff(k, rate - 1)]`` (``B``, ``D``, ``V`` have ``1 + rate`` columns).

    Raises
    ------
    InvalidSystemError
        For a bad ``rate`` or offsets outside ``[0, T)``, unsorted or not starting at 0.
    """
    rate = check_rate(rate)
    p = loop.plant
    T, tau, n = loop.dt, p.delay, p.order
    s = np.asarray(offsets, dtype=float).reshape(-1)
    if s.size == 0 or s[0] != 0.0 or np.any(np.diff(s) <= 0) or s[-1] >= T:
        raise InvalidSystemError(f"offsets must be ascending in [0, dt={T:g}) s and start at 0")
    bounds = _unique(np.concatenate([s, feedforward_breaks(loop, rate)]), T)
    edges = np.concatenate([bounds, [T]])
    sources = [_source(float((a + b) / 2), T, tau, rate) for a, b in itertools.pairwise(edges)]
    mem = sorted({q for prev, q in sources if prev})  # the previous period's sub-periods still entering after kT
    c = loop.compensator.realization
    Ac, Bc, Cc, Dc = c.A, c.B[:, 0], c.C[0, :], float(c.D)
    nm, nc = len(mem), Ac.shape[0]
    N = n + nm + nc
    dim = N + 1 + rate  # xi = [x(kT), memory, compensator, r(k), u_ff(k, 0 .. rate-1)]
    Cp = p.C
    ku = np.zeros(dim)  # u_fb(k) = Cc xc + Dc (r - Cp x)
    ku[:n], ku[n + nm : N], ku[N] = -Dc * Cp, Cc, Dc

    def drive(prev: bool, q: int) -> np.ndarray:
        row = np.zeros(dim)
        if prev:
            row[n + mem.index(q)] = 1.0
        else:
            row = ku.copy()
            row[N + 1 + q] += 1.0
        return row

    X = np.zeros((n, dim))
    X[:, :n] = np.eye(n)
    m = s.size
    C, D = np.zeros((m, N)), np.zeros((m, 1 + rate))
    W, V = np.zeros((m, n, N)), np.zeros((m, n, 1 + rate))
    i = 0
    for (a, b), src in zip(itertools.pairwise(edges), sources, strict=True):
        u_row = drive(*src)
        if i < m and abs(a - s[i]) <= BREAK_RTOL * T:
            y_row = Cp @ X
            der = p.A @ X + np.outer(p.B, u_row)  # the plant state's derivative just after the offset
            C[i], D[i] = y_row[:N], y_row[N:]
            W[i], V[i] = der[:, :N], der[:, N:]
            i += 1
        E, G = p._exp(float(b - a))
        X = E @ X + G @ u_row[None, :]
    nxt = np.zeros((N, dim))
    nxt[:n] = X
    for j, q in enumerate(mem):
        nxt[n + j] = drive(False, q)  # this period's w(k, q), still to enter after (k + 1) T
    nxt[n + nm :, n + nm : N] = Ac
    nxt[n + nm :, :n] = -np.outer(Bc, Cp)
    nxt[n + nm :, N] = Bc
    return Lifting(s, nxt[:, :N], nxt[:, N:], C, D, W, V)
