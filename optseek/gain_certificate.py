"""A proof over a whole loop-gain interval: every gain in ``[low, high]`` settles by ``k_s``.

Sampling a range says nothing about the gains between the samples; this
module proves a claim for all of them.  The loop-gain family of
:func:`optseek.population.loop_gain` is ``H_k = k L / (1 + k L)`` with
``L = H / (1 - H)``.  For an interval with centre ``c`` and half-width ``h``,
any gain ``k = c + delta`` (``|delta| <= h``) and the same loop input ``r``:

``(1 + c L)(y_k - y_c) = (k - c) L (r - y_k)``,   so   ``y_k - y_c = delta G (u_c - Delta)``

with ``G = L / (1 + c L) = H_c / c``, ``u_c = r - y_c`` and ``Delta = y_k - y_c``.
Write ``g`` for the impulse response of ``G``, ``w = g * u_c`` and
``G_1 = sum |g(i)|``.  Taking absolute values, ``D(t) = sup_|delta|<=h |Delta(t)|``
obeys

``D(t) <= h |w(t)| + h sum_i |g(i)| D(t - i)``.                      (A)

* **Global bound.**  If ``h G_1 < 1`` the perturbed loop is stable (small gain,
  ``||delta G||_inf <= h G_1``) and (A) gives ``sup_t D <= D* = h sup|w| / (1 - h G_1)``.
* **On the window** ``t < T``: the ``g(i)`` with ``i >= L_g`` weigh at most
  ``eps_g = sum_{i >= L_g} |g(i)|``, so ``D`` is bounded by the linear recursion
  ``(1 - h|g(0)|) D(t) = h |w(t)| + h sum_{1 <= i < L_g} |g(i)| D(t - i) + h eps_g D*``,
  computed by one ``lfilter`` (its kernel is non-negative, so the recursion is
  monotone and bounds the true ``D`` by induction).
* **After the window** ``t >= T``: with ``P`` the largest bound on the last
  ``L_g`` window samples and ``W_T = sup_{t >= T} |w(t)|``,
  ``sup_{t >= T} D <= max(P, (h W_T + h eps_g D*) / (1 - h |g(0)| - h sum_{1 <= i < L_g} |g(i)|))``.
* ``eps_g`` is bounded from the state: with ``||A^N|| <= 1/2``,
  ``sum_{i >= L} |C A^i B| <= 2 (sum_{i < N} ||C A^i||) ||A^L B||``.
  ``W_T`` and the tail of ``y_c`` come from the autonomous system that the
  input's generator, ``H_c`` and ``G`` form after ``T``, bounded by
  :func:`optseek.settle.tail_horizons` (the tail certificate's own bound).

The interval is **proved** when ``y_c(t) +- D(t)`` lies in the band for every
``t >= k_first + k_s`` (the window exactly, the tail by the bounds above).
Otherwise it is halved, until a centre itself leaves the band after
``k_s`` (**refuted**: a gain that settles later) or the budget is spent
(**undecided**).  Only FFCLI inputs (``r`` alone) are covered.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import scipy.signal as sig

from .checks import is_int, is_real
from .errors import InputError
from .inverses.base import Inverse
from .lti import StateSpace, fixed_point, realize, simulate_ss
from .population import loop_gain
from .results import Result
from .settle import Band, first_change, tail_horizons
from .systems import SystemLike, as_system
from .trajectories import Trajectory

__all__ = ["CERT_SLACK", "MAX_INTERVALS", "GainCertificate", "certify_gain_interval"]

#: Intervals examined before the proof gives up (``undecided``).
MAX_INTERVALS = 4096
#: Relative slack on every bound (floating-point rounding in the recursions and filters).
CERT_SLACK = 1e-9
#: Longest window the input is run on before the tail bounds take over.
MAX_CERT_WINDOW = 1 << 15
#: ``eps_g`` is driven below this fraction of ``G_1``.
IMPULSE_TAIL_RTOL = 1e-6


@dataclass(frozen=True)
class GainCertificate(Result):
    """The outcome of :func:`certify_gain_interval`.

    Attributes
    ----------
    low, high : float
        The gain interval.
    ks : int
        The settle time claimed for every gain in it.
    status : {"proved", "refuted", "undecided"}
        ``proved``: every gain settles by ``ks``; ``refuted``: ``counterexample`` does not;
        ``undecided``: the budget ran out before either.
    intervals : int
        Sub-intervals examined.
    proved_intervals : int
        Sub-intervals proved (they tile ``[low, high]`` when ``status == "proved"``).
    counterexample : float or None
        A gain whose output leaves the band after ``ks``.
    narrowest : float
        Width of the narrowest sub-interval examined.
    """

    low: float
    high: float
    ks: int
    status: str
    intervals: int
    proved_intervals: int
    counterexample: float | None
    narrowest: float

    @property
    def proved(self) -> bool:
        """True when every gain in ``[low, high]`` settles by ``ks``."""
        return self.status == "proved"

    def _derived(self) -> dict[str, Any]:
        return {"proved": self.proved}


@dataclass(frozen=True, eq=False)
class _Input:
    """The loop input on ``[0, T)``, its generator's state at ``T`` and the settle sample to check from."""

    r: np.ndarray
    gen: Any  # TailGenerator at T
    start: int  # k_first + ks, as a window index


def certify_gain_interval(
    system: SystemLike,
    design: Inverse,
    yd: Trajectory,
    *,
    low: float,
    high: float,
    ks: int,
    band: Band | float | None = None,
    max_intervals: int = MAX_INTERVALS,
) -> GainCertificate:
    """Prove that ``design`` settles ``H_k`` by ``ks`` for every loop gain ``k`` in ``[low, high]`` (FFCLI).

    Parameters
    ----------
    system : System
        The nominal closed loop ``H`` (``k = 1``); the family is :func:`~optseek.population.loop_gain`.
    design : Inverse
        Any FFCLI design: a filter (``optseek.inverses``, ``FixedOrderDesign.inverse``) or an
        input sequence (:func:`~optseek.inverses.base.sequence_input`).
    yd : Trajectory
        The desired output the design is run on.
    low, high : float
        The gain interval, ``0 < low <= high``.
    ks : int
        The settle time claimed (samples from the first change of ``r``).
    band : Band or float, optional
        Settle band (default +/-5 % of the step).
    max_intervals : int
        Sub-intervals examined before giving up.

    Returns
    -------
    GainCertificate
        The derivation is in the module docstring.
    """
    H = as_system(system)
    for name, v in (("low", low), ("high", high)):
        if not is_real(v) or not np.isfinite(v) or v <= 0:
            raise InputError(f"{name} must be a positive gain, got {v!r}")
    if low > high:
        raise InputError(f"low = {low} exceeds high = {high}")
    if not is_int(ks) or ks < 0:
        raise InputError(f"ks must be a non-negative integer, got {ks!r}")
    if not is_int(max_intervals) or max_intervals < 1:
        raise InputError(f"max_intervals must be a positive integer, got {max_intervals!r}")
    if not isinstance(design, Inverse):
        raise InputError("design must be an optseek Inverse (a filter, or sequence_input for an input sequence)")
    band = Band.coerce(band, step=yd.final)
    inp = _window_input(design, yd, int(ks))
    stack = [(float(low), float(high))]
    seen = proved = 0
    narrow = float(high - low)
    while stack:
        a, b = stack.pop()
        seen += 1
        narrow = min(narrow, b - a)
        verdict = _check(H, inp, band, a, b)
        if verdict == "proved":
            proved += 1
            continue
        if verdict == "refuted":
            return GainCertificate(low, high, int(ks), "refuted", seen, proved, 0.5 * (a + b), narrow)
        if seen + len(stack) >= max_intervals or b - a <= 1e-12 * b:
            return GainCertificate(low, high, int(ks), "undecided", seen, proved, None, narrow)
        m = 0.5 * (a + b)
        stack += [(m, b), (a, m)]
    return GainCertificate(low, high, int(ks), "proved", seen, proved, None, narrow)


def _window_input(design: Inverse, yd: Trajectory, ks: int) -> _Input:
    """The input on a window that ends well after the claimed settle sample, and its generator there."""
    length = max(yd.last_change, design.min_length) + 64
    inp = design.apply(yd, length, route="ss")
    gen = inp.tail
    if gen is None or not gen.stable:
        raise InputError(f"{design.label}: its input has no stable generator after the window; nothing to certify")
    if np.any(np.abs(inp.u_ff) > 0):
        raise InputError("the gain certificate covers FFCLI inputs (r alone), not u_ff")
    k_first = first_change(inp.r)
    if k_first is None:
        raise InputError(f"{design.label}: the input never changes; nothing to certify")
    # Run the generator on so that the window ends at least 256 samples after the settle sample.
    T = max(inp.r.size, k_first + ks + 256)
    r = list(inp.r)
    x = gen.x.copy()
    for _ in range(T - inp.r.size):
        r.append(float(gen.C[0] @ x + gen.D[0] * gen.u + gen.offset[0]))
        x = gen.A @ x + gen.B * gen.u
    return _Input(np.asarray(r), replace(gen, x=x), k_first + ks)


def _impulse(ss: StateSpace, T: int) -> tuple[np.ndarray, float]:
    """``|g(i)|`` for ``i < L_g`` and a bound ``eps_g`` on ``sum_{i >= L_g} |g(i)|`` (module docstring)."""
    A, b, c = ss.A, ss.B[:, 0], ss.C[0]
    n = A.shape[0]
    if n == 0:
        return np.array([abs(ss.D)]), 0.0
    N, P = 1, A.copy()  # ||A^N|| <= 1/2
    while np.linalg.norm(P, 2) > 0.5:
        if N >= MAX_CERT_WINDOW:
            return np.array([abs(ss.D)]), np.inf
        P, N = P @ P, 2 * N
    rows = [c]
    for _ in range(max(N, 64) - 1):
        rows.append(rows[-1] @ A)
    S_N = float(sum(np.linalg.norm(r) for r in rows[:N]))
    L = 64
    x = b.copy()  # A^(i-1) b
    g = [abs(ss.D)]
    while True:
        while len(g) < L:
            g.append(abs(float(c @ x)))
            x = A @ x
        # g(i) = c A^(i-1) b, so the tail from i = L starts at A^(L-1) b = x
        eps = 2.0 * S_N * float(np.linalg.norm(x)) * (1 + CERT_SLACK)
        if eps <= IMPULSE_TAIL_RTOL * sum(g) or L >= min(T, MAX_CERT_WINDOW):
            return np.array(g), eps
        L *= 2


def _tail_system(gen: Any, hc: StateSpace, gg: StateSpace) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple]:
    """The autonomous system after the window: generator -> ``H_c`` (``y_c``) -> ``G`` on ``u_c = r - y_c`` (``w``).

    Returns ``F``, its constant drive ``f``, the output rows ``[c_y; c_w]`` and constants ``(d_y, d_w)``.
    """
    ng, nh, nG = gen.A.shape[0], hc.order, gg.order
    cg, r0 = gen.C[0], float(gen.D[0] * gen.u + gen.offset[0])
    bh, ch, dh = hc.B[:, 0], hc.C[0], hc.D
    bG, cG, dG = gg.B[:, 0], gg.C[0], gg.D
    n = ng + nh + nG
    F = np.zeros((n, n))
    F[:ng, :ng] = gen.A
    F[ng : ng + nh, :ng] = np.outer(bh, cg)
    F[ng : ng + nh, ng : ng + nh] = hc.A
    F[ng + nh :, :ng] = np.outer(bG, (1 - dh) * cg)
    F[ng + nh :, ng : ng + nh] = -np.outer(bG, ch)
    F[ng + nh :, ng + nh :] = gg.A
    f = np.concatenate([gen.B * gen.u, bh * r0, bG * (1 - dh) * r0])
    cy = np.concatenate([dh * cg, ch, np.zeros(nG)])
    cw = np.concatenate([dG * (1 - dh) * cg, -dG * ch, cG])
    return F, f, np.vstack([cy, cw]), (dh * r0, dG * (1 - dh) * r0)


def _sup_tail(F: np.ndarray, c: np.ndarray, e: np.ndarray, target: float) -> float:
    """A bound on ``sup_{j >= 0} |c F^j e|`` (exact samples, then the tail certificate's bound)."""
    if F.shape[0] == 0 or not np.any(e):
        return 0.0
    _, hs, bounds, rows = tail_horizons(F, c, e[:, None], np.array([target]), max_horizon=MAX_CERT_WINDOW)
    h = int(hs[0])
    exact = float(np.max(np.abs(rows[:h] @ e))) if h > 0 else 0.0
    return max(exact, float(bounds[0]))


def _check(H: Any, inp: _Input, band: Band, a: float, b: float) -> str:
    """``proved``, ``refuted`` (the centre leaves the band after the settle sample) or ``split``."""
    c, h = 0.5 * (a + b), 0.5 * (b - a)
    Hc = loop_gain(H, c)
    if not Hc.is_stable:
        return "refuted"
    hc = realize(Hc.num, Hc.den)
    gg = StateSpace(hc.A, hc.B, hc.C / c, hc.D / c)
    r = inp.r
    yc, xh = simulate_ss(hc, r)
    uc = r - yc
    w, xG = simulate_ss(gg, uc)
    lo, up = band.target - band.below, band.target + band.above
    s = inp.start
    if np.any((yc[s:] < lo) | (yc[s:] > up)):
        return "refuted"
    T = r.size
    gabs, eps_g = _impulse(gg, T)
    G1 = float(gabs.sum() + eps_g)
    if not np.isfinite(G1) or h * G1 >= 1.0:
        return "split"
    # Tail after T: y_c and w as outputs of one autonomous system.
    F, f, rows, (dy, dw) = _tail_system(inp.gen, hc, gg)
    z = np.concatenate([inp.gen.x, xh, xG])
    z_ss = fixed_point(F, f)
    e = z - z_ss
    y_ss, w_ss = float(rows[0] @ z_ss + dy), float(rows[1] @ z_ss + dw)
    room = band.margin(y_ss)
    if room <= 0:
        return "refuted"
    Yb = _sup_tail(F, rows[0], e, 0.01 * room)
    Wt = abs(w_ss) + _sup_tail(F, rows[1], e, 0.01 * room)
    Wsup = max(float(np.max(np.abs(w))), Wt)
    d_star = h * Wsup / (1.0 - h * G1) * (1 + CERT_SLACK)
    g0, gi = float(gabs[0]), gabs[1:]
    den = np.concatenate([[1.0 - h * g0], -h * gi])
    D = sig.lfilter([1.0], den, h * np.abs(w) + h * eps_g * d_star) * (1 + CERT_SLACK) + CERT_SLACK * h
    P = float(np.max(D[-max(gabs.size, 1) :]))
    X = (h * Wt + h * eps_g * d_star) / (1.0 - h * g0 - h * float(gi.sum())) * (1 + CERT_SLACK)
    MT = max(P, X)
    win_ok = bool(np.all(yc[s:] + D[s:] <= up) and np.all(yc[s:] - D[s:] >= lo))
    tail_ok = y_ss + Yb + MT <= up and y_ss - Yb - MT >= lo
    return "proved" if win_ok and tail_ok else "split"
