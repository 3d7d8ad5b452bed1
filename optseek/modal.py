"""Modal forms of SISO systems and the modal tail bound that decides a settle time.

A proper ``H(z) = D + sum_i c_i / (z - p_i)`` with simple poles has the
modal state ``x_i+ = p_i x_i + u``.  Once the input is constant, the output
deviation from its steady state is ``sum_i G_i p_i^j``, bounded by
``sum_i |G_i| |p_i|^j``, which is non-increasing in ``j``: the first ``j``
where the bound fits the band ends the samples that must be evaluated.
:func:`decide_settle` does this for many cases at once (see :mod:`optseek.batch`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .settle import BAND_ATOL, Band
from .systems import System

__all__ = [
    "GRAZE_RTOL",
    "REPEATED_RTOL",
    "TAIL_RTOL",
    "Modal",
    "decide_settle",
    "modal_form",
    "product_modes",
    "residues",
    "simple_poles",
    "split_zero_poles",
]

#: Samples within this fraction of the band width of an edge go to the scalar route (the two
#: routes of :func:`optseek.simulate` may disagree on such a sample and it then refuses the case).
GRAZE_RTOL = 1e-6
#: Relative slack on the modal tail bound (floating point in the decomposition and the powers).
TAIL_RTOL = 1e-8
#: Poles closer than this (relative to their magnitude) count as repeated.
REPEATED_RTOL = 1e-6


@dataclass(frozen=True, eq=False)
class Modal:
    """A proper SISO ``H(z) = D + sum_i c_i / (z - p_i)`` with simple poles (``x_i+ = p_i x_i + u``)."""

    system: System
    poles: np.ndarray
    residues: np.ndarray
    D: float
    dc: float

    @property
    def h_l1(self) -> float:
        """``|D| + sum_i |c_i| / (1 - |p_i|)``, an upper bound on ``sum_k |h(k)|``."""
        return abs(self.D) + float(np.sum(np.abs(self.residues) / (1.0 - np.abs(self.poles))))


def simple_poles(poles: np.ndarray) -> bool:
    """True when no two poles lie within :data:`REPEATED_RTOL` of each other."""
    if poles.size < 2:
        return True
    gaps = np.abs(poles[:, None] - poles[None, :])
    np.fill_diagonal(gaps, np.inf)
    return bool(np.min(gaps) > REPEATED_RTOL * max(1.0, float(np.max(np.abs(poles)))))


def residues(num: np.ndarray, den: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Residues of ``num/den`` at its simple poles ``poles`` (``num(p) / den'(p)``)."""
    return np.polyval(num, poles) / np.polyval(np.polyder(den), poles)


def modal_form(system: System) -> Modal | None:
    """The partial fractions of ``system``, or ``None`` when a pole is repeated (to the scalar route)."""
    num, den = system.num / system.den[0], system.den / system.den[0]
    p = np.roots(den)
    if not simple_poles(p):
        return None
    D = float(num[0]) if num.size == den.size else 0.0
    c = residues(np.polysub(num, D * den), den, p) if p.size else np.zeros(0)
    return Modal(system, p, c, D, float(system.dc_gain))


def split_zero_poles(den: np.ndarray) -> tuple[np.ndarray, int]:
    """``den = z^m den'`` with ``den'(0) != 0``: returns ``(den', m)``."""
    den = np.trim_zeros(np.asarray(den, dtype=float), "f")
    m = 0
    while den.size > 1 and den[-1] == 0.0:
        den, m = den[:-1], m + 1
    return den, m


def product_modes(H: System, qnum: np.ndarray, qden: np.ndarray) -> tuple[np.ndarray, np.ndarray, int] | None:
    """Non-zero poles, their residues and the delay order ``m`` of ``G = H Q`` (``None``: repeated poles)."""
    hd = H.den / H.den[0]
    hn = H.num / H.den[0]
    qd0 = qden / qden[0]
    qn = qnum / qden[0]
    qd, m = split_zero_poles(qd0)
    ph = np.roots(hd)
    pq = np.roots(qd) if qd.size > 1 else np.zeros(0)
    if np.any(np.abs(ph) == 0):
        return None
    poles = np.concatenate([ph, pq])
    if not simple_poles(poles):
        return None
    # Residue of G at a pole of one factor: that factor's residue times the other factor there.
    ch = residues(hn, hd, ph) * (np.polyval(qn, ph) / np.polyval(qd0, ph))
    cq = residues(qn, qd0, pq) * (np.polyval(hn, pq) / np.polyval(hd, pq)) if pq.size else np.zeros(0)
    return poles, np.concatenate([ch, cq]), m


def decide_settle(
    Y: np.ndarray,
    G: np.ndarray,
    p: np.ndarray,
    y_ss: np.ndarray,
    bands: list[Band],
    usable: np.ndarray,
    first: np.ndarray,
    max_window: int,
    ks: np.ndarray,
    ok: np.ndarray,
    forced: np.ndarray | float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Settle samples from the window ``Y`` and the modal tail ``y(L+j) - y_ss = sum_i G_i p_i^j`` (+- ``forced``)."""
    L = Y.shape[1]
    lo_e = np.array([b.target - b.below for b in bands])
    hi_e = np.array([b.target + b.above for b in bands])
    width = hi_e - lo_e
    absp = np.abs(p)
    mag = np.abs(G)
    margin = np.minimum(y_ss - lo_e, hi_e - y_ss) - forced
    slack = TAIL_RTOL * np.maximum(1.0, mag.sum(axis=0))
    usable = usable & (margin >= 0) & (np.asarray(forced) <= 0.1 * GRAZE_RTOL * width)
    J = np.where(usable, -1, 0)
    j = 0
    while np.any(J < 0) and L + j <= max_window:
        J[(J < 0) & ((absp**j) @ mag * (1 + TAIL_RTOL) + slack <= margin)] = j
        j = 1 if j == 0 else 2 * j
    usable &= (J >= 0) & (L + J <= max_window)
    cases = np.nonzero(usable)[0]
    if cases.size == 0:
        return ks, ok
    Jmax = int(J[cases].max())
    tail = y_ss[cases][:, None] + ((p[None, :] ** np.arange(Jmax)[:, None]) @ G[:, cases]).real.T
    y = np.hstack([Y[cases], tail])
    lo, hi = lo_e[cases][:, None], hi_e[cases][:, None]
    graze = np.min(np.minimum(np.abs(y - lo), np.abs(y - hi)), axis=1) <= GRAZE_RTOL * width[cases]
    out = (y < lo - BAND_ATOL) | (y > hi + BAND_ATOL)
    settle = np.where(out.any(axis=1), y.shape[1] - np.argmax(out[:, ::-1], axis=1), 0)
    fine = ~graze & (settle < y.shape[1]) & (settle >= first[cases])
    ks[cases[fine]] = settle[fine] - first[cases[fine]]
    ok[cases[fine]] = True
    return ks, ok
