"""The settle time of the head between samples, proved: :func:`settle_between`.

A settle time at the samples says nothing about the instants between them, and a lightly damped
mode can ring there unseen.  For a :class:`~optseek.sampled.SampledLoop` and its loop inputs,
:func:`settle_between` proves the first instant ``t_s`` after which ``|y(t) - target|`` stays
within the band for *every* later ``t``, in three parts:

1. **A grid of instants**, exact: ``points`` offsets per period and the delay instant, each the
   linear map of :meth:`~optseek.sampled.SampledLoop.lift` (matrix exponential, no integration
   error).
2. **Between two neighbouring instants** ``a < b`` the plant's input is constant (the grid is split
   at the delay), so ``y`` is smooth there and it stays within ``(b - a)^2 / 8 max |y''|`` of the
   chord through ``y(a)`` and ``y(b)``.  With ``y''(a + v) = C A e^{Av} x'(a)`` and a basis ``Q``
   in which ``||e^{Âv}|| <= e^{mu v}`` (``Â = Q^{-1} A Q``, ``mu`` its logarithmic norm; the real
   modal basis when it is well conditioned), ``max |y''| <= ||C Q Â|| e^{max(mu, 0)(b - a)}
   ||Q^{-1} x'(a)||``: :data:`GAP_RTOL` slack on top.
3. **The tail**: once the inputs are constant, the loop's deviation ``e`` from its steady state
   obeys ``e+ = A e``.  In the basis ``R`` of a Lyapunov function (``A' P A - P = -I``,
   ``P = R' R``) ``A`` is a contraction, so ``||R e||`` never grows and the grid values and the
   gaps of every later period are bounded by ``||R e_K||`` times the rows' norms.  The window
   ``K`` doubles until that fits in the band.

The result's ``ks`` counts, like every settle time of optseek, from the first change of the loop
inputs: the first sample ``k`` such that the band holds for every ``t >= (k0 + k) T``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.linalg as sla

from .checks import is_int
from .defaults import get
from .errors import InputError, ProgramError, SettleNotCertifiedError
from .lti import dlyap, spectral_norm, state_trajectory
from .multirate import check_rate, multirate_grid, multirate_lift
from .plotting import band_lines, new_axes
from .sampled import Lifting, SampledLoop, as_sampled
from .settle import BAND_ATOL, Band, first_change, settle_sample
from .signals import TailGenerator

__all__ = ["DEFAULT_POINTS", "GAP_RTOL", "BetweenSamples", "check_points", "settle_between"]

#: Grid points per sample period (the delay instant is added to them).
DEFAULT_POINTS = 16
#: Relative slack on every proved bound between grid points (floating point in the bound's own terms).
GAP_RTOL = 1e-9
#: A real modal basis whose condition number exceeds this is not used for the gap bound (balancing instead).
MODAL_COND_MAX = 1e8
#: Samples simulated past the last change of the inputs before the tail is first tried.
FIRST_MARGIN = 64


@dataclass(frozen=True, eq=False)
class BetweenSamples:
    """The settle time of one seek at the samples and between them, the latter proved.

    Attributes
    ----------
    ks : int
        Continuous time: the first sample ``k`` (from the first change of the inputs) with the band
        proved for every instant ``t >= (k0 + k) T``.
    ks_samples : int
        At the samples only (the metric of :func:`~optseek.settle.settle_sample`).
    t_s : float
        The proved instant (seconds from the first change): the end of the last stretch not proved
        inside the band.  An upper bound on the true settle instant.
    t_s_lower : float
        The last grid instant found outside the band (seconds from the first change; 0 if none): a
        lower bound on the true settle instant.
    peak_after_samples : float
        The largest ``|y - target|`` on the grid from the settle sample at the samples on (``band``
        exceeded there means the head rings out of the band the samples cannot see).
    gap : float
        The largest bound added between grid points from ``ks`` on.
    gap_by_sample : ndarray
        The largest bound between grid points in each period of the window (absolute samples): the room
        a program's rows at the grid must leave from a given sample on.
    band : Band
    points : int
        Grid points per period asked for (the delay instant comes on top).
    offsets : ndarray
        The grid's offsets in the period (s).
    tail_start, tail_bound, tail_margin : int, float, float
        The tail proof: from sample ``tail_start`` (absolute) on, ``|y(t) - y_ss| <= tail_bound <= tail_margin``.
    first_change : int
        ``k0``, the sample the inputs first change at.
    t, y : ndarray
        The grid instants (s, absolute) and the output there, up to the tail.
    outside_by_offset : ndarray of int
        For each offset, the last sample (from the first change) whose grid value or stretch after it
        was not proved inside the band (-1 if none): where rows between samples are needed.
    outside : ndarray of bool, (tail_start, offsets)
        Per sample (absolute) and offset: the stretch from that instant to the next was not proved inside.
    """

    ks: int
    ks_samples: int
    t_s: float
    t_s_lower: float
    peak_after_samples: float
    gap: float
    band: Band
    points: int
    offsets: np.ndarray
    tail_start: int
    tail_bound: float
    tail_margin: float
    first_change: int
    t: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    outside_by_offset: np.ndarray = field(repr=False)
    gap_by_sample: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    outside: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0), dtype=bool))

    @property
    def claim(self) -> str:
        """What :attr:`ks` states, in words: the band, the instants and the proof."""
        return (
            f"k_s {self.ks} samples in continuous time: |y(t) - {self.band.target:g}| within the band "
            f"{self.band.describe()} for every instant t >= {self.ks} T after the first change (t_s <= "
            f"{self.t_s * 1e6:.4g} us), proved on {self.points} points per period with bounds between them "
            f"and a tail certificate from sample {self.tail_start}; at the samples k_s is {self.ks_samples}"
        )

    def plot(
        self, ax: Any = None, *, label: str = "y between samples", samples: int | None = None, **kwargs: Any
    ) -> Any:
        """The output on the grid against time since the first change, the samples marked, the band and both k_s.

        Parameters
        ----------
        ax : Axes, optional
            Where to draw (new axes by default).
        label : str
            The grid line's legend entry.
        samples : int, optional
            Samples shown after the first change (default: ten past the later settle time).
        **kwargs
            ``Axes.plot`` keywords for the grid's line.

        Returns
        -------
        Axes
        """
        ax = new_axes(ax)
        m = self.offsets.size
        T = float(self.t[m] - self.t[0])  # the sample time, from the grid (its first instant of the next period)
        n = (samples if samples is not None else max(self.ks, self.ks_samples) + 10) + self.first_change
        t0 = self.first_change * T
        keep = self.t < n * T
        ax.plot(1e3 * (self.t[keep] - t0), self.y[keep], **({"lw": 1.0, "label": label} | kwargs))
        at = keep & np.isclose(np.mod(self.t, T), 0.0, atol=1e-12 * T)
        ax.plot(1e3 * (self.t[at] - t0), self.y[at], "o", ms=3, label="at the samples")
        band_lines(ax, self.band)
        ax.axvline(
            1e3 * self.ks_samples * T, color="C2", lw=0.8, ls=":", label=f"k_s = {self.ks_samples} at the samples"
        )
        ax.axvline(1e3 * self.ks * T, color="C3", lw=0.8, label=f"k_s = {self.ks} for every instant")
        ax.set_xlabel("time since the first change of the loop inputs [ms]")
        ax.set_ylabel("y (fraction of the step)")
        ax.legend(fontsize=7, loc="lower right")
        return ax

    def to_dict(self) -> dict[str, Any]:
        """The scalars as JSON-ready values."""
        return {
            "ks": self.ks,
            "ks_samples": self.ks_samples,
            "t_s": self.t_s,
            "t_s_lower": self.t_s_lower,
            "peak_after_samples": self.peak_after_samples,
            "gap": self.gap,
            "points": self.points,
            "tail_start": self.tail_start,
            "tail_bound": self.tail_bound,
            "tail_margin": self.tail_margin,
            "band": {"target": self.band.target, "below": self.band.below, "above": self.band.above},
            "claim": self.claim,
        }


@dataclass(frozen=True, eq=False)
class _Bounds:
    """What the proofs of one loop and grid need, computed once per loop and grid."""

    lift: Lifting
    h: np.ndarray  # each stretch's length (s)
    gap_coef: np.ndarray  # h^2/8 ||C Q Â|| e^{mu+ h}: times ||Q^{-1} x'(a)||
    R: np.ndarray  # the contraction basis of the loop: z = R X
    Az: np.ndarray  # R A R^{-1}, ||Az|| <= 1
    Bz: np.ndarray  # R B
    Cz: np.ndarray  # (m, N): C R^{-1}
    Wz: np.ndarray  # (m n, N): Q^{-1} W[i] R^{-1}, stacked
    Vz: np.ndarray  # (m n, 1 + rate): Q^{-1} V[i], stacked
    row_norm: float  # max_i ||Cz[i]||
    gap_tail: float  # max_i gap_coef[i] ||Q^{-1} W[i] R^{-1}||


def _gap_basis(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A basis ``Q`` for the continuous plant and ``Â = Q^{-1} A Q`` (real modal when well conditioned)."""
    try:
        w, V = np.linalg.eig(A)
        if np.linalg.cond(V) < MODAL_COND_MAX:
            _, Q = sla.cdf2rdf(w, V)
            if np.linalg.cond(Q) < MODAL_COND_MAX:
                return Q, np.linalg.solve(Q, A @ Q)
    except (np.linalg.LinAlgError, ValueError):
        pass
    _, (sc, _perm) = sla.matrix_balance(A, permute=False, separate=True)
    Q = np.diag(sc)
    return Q, np.linalg.solve(Q, A @ Q)


def _times_inverse(M: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``M R^{-1}`` by a solve (no inverse formed)."""
    return np.linalg.solve(R.T, M.T).T


def _tail_norms(rows: np.ndarray, der: np.ndarray, gap_coef: np.ndarray) -> tuple[float, float]:
    """``max_i ||rows[i]||`` and ``max_i gap_coef[i] ||der_i||_2`` (``der_i``: the ``i``-th of its equal row blocks).

    In a contraction basis, the output's deviation at offset ``i`` is at most ``||rows[i]|| ||z||`` and the gap
    after it ``gap_coef[i] ||der_i|| ||z||``, at that sample and every later one.
    """
    m = rows.shape[0]
    n = der.shape[0] // m
    gap = max(gap_coef[i] * spectral_norm(der[i * n : (i + 1) * n]) for i in range(m))
    return float(np.max(np.linalg.norm(rows, axis=1))), float(gap)


def _contraction_basis(A: np.ndarray) -> np.ndarray:
    """``R`` with ``||R A R^{-1}||_2 <= 1``: the inverse real modal basis, else a Lyapunov function's factor.

    In the real modal basis a diagonalizable ``A`` is block diagonal with scaled rotations, a contraction by
    ``max |lambda|``; a defective or badly conditioned one gets ``P = R' R`` from ``A' P A - P = -I`` (after
    balancing).  The contraction is checked either way.
    """

    def contracts(R: np.ndarray) -> bool:
        return bool(spectral_norm(_times_inverse(R @ A, R)) <= 1.0)  # ||R A R^{-1}||

    try:
        w, V = np.linalg.eig(A)
        if np.linalg.cond(V) < MODAL_COND_MAX:
            _, Vr = sla.cdf2rdf(w, V)
            R = np.linalg.inv(Vr) if np.linalg.cond(Vr) < MODAL_COND_MAX else None
            if R is not None and contracts(R):
                return R
    except (np.linalg.LinAlgError, ValueError):
        pass
    _, (sc, _perm) = sla.matrix_balance(A, permute=False, separate=True)
    Ab = A * sc[None, :] / sc[:, None]  # D^{-1} A D
    P = dlyap(Ab.T, np.eye(A.shape[0]))
    R = sla.cholesky((P + P.T) / 2, lower=False) / sc[None, :]  # R_b D^{-1}
    if not contracts(R):
        raise SettleNotCertifiedError(
            "no contractive basis of the loop was found in floating point (is the loop stable?): the head's tail "
            "cannot be proved"
        )
    return R


@lru_cache(maxsize=256)
def _bounds(loop: SampledLoop, points: int, rate: int = 1) -> _Bounds:
    lift = loop.lift(loop.grid(points)) if rate == 1 else multirate_lift(loop, rate, multirate_grid(loop, points, rate))
    s = lift.offsets
    h = np.diff(np.concatenate([s, [loop.dt]]))
    Q, Ah = _gap_basis(loop.plant.A)
    mu = float(np.max(np.linalg.eigvalsh((Ah + Ah.T) / 2)))
    c_hat = float(np.linalg.norm(loop.plant.C @ Q @ Ah))
    gap_coef = h**2 / 8 * c_hat * np.exp(max(mu, 0.0) * h) * (1 + GAP_RTOL)
    m, n, N = lift.W.shape
    Qinv_W = np.linalg.solve(Q, lift.W.transpose(1, 0, 2).reshape(n, m * N)).reshape(n, m, N).transpose(1, 0, 2)
    nv = lift.V.shape[2]  # the loop's inputs: r and u_ff (rate of them per period)
    Qinv_V = np.linalg.solve(Q, lift.V.transpose(1, 0, 2).reshape(n, m * nv)).reshape(n, m, nv).transpose(1, 0, 2)
    R = _contraction_basis(lift.A)
    Az = _times_inverse(R @ lift.A, R)
    Cz = _times_inverse(lift.C, R)
    Wz = _times_inverse(Qinv_W.reshape(m * n, N), R)
    row_norm, gap_tail = _tail_norms(Cz, Wz, gap_coef)
    return _Bounds(lift, h, gap_coef, R, Az, R @ lift.B, Cz, Wz, Qinv_V.reshape(m * n, nv), row_norm, gap_tail)


class _Generator:
    """The inputs after the window from an inverse's tail generator, produced on demand."""

    def __init__(self, tail: TailGenerator, v: np.ndarray) -> None:
        self.tail, self.v, self.n = tail, v, v.shape[0]
        g = tail
        self.x_ss = np.linalg.solve(np.eye(g.A.shape[0]) - g.A, g.B * g.u)
        self.v_ss = g.C @ self.x_ss + g.D * g.u + g.offset
        self.states = [np.asarray(g.x, dtype=float)]  # the generator's state at k = n, n + 1, ...

    def state(self, k: int) -> np.ndarray:
        """The generator's state at sample ``k >= n``."""
        g = self.tail
        while len(self.states) <= k - self.n:
            self.states.append(g.A @ self.states[-1] + g.B * g.u)
        return self.states[k - self.n]

    def inputs(self, k_from: int, k_to: int) -> np.ndarray:
        g = self.tail
        out = np.empty((k_to - k_from, 2))
        for j, k in enumerate(range(k_from, k_to)):
            out[j] = self.v[k] if k < self.n else g.C @ self.state(k) + g.D * g.u + g.offset
        return out


class _AugmentedTail:
    """The tail bound of the loop driven by a generator: both deviations decay together, in one contraction basis."""

    def __init__(self, b: _Bounds, g: TailGenerator) -> None:
        N, ng = b.Az.shape[0], g.A.shape[0]
        A = np.zeros((N + ng, N + ng))
        A[:N, :N], A[:N, N:], A[N:, N:] = b.Az, b.Bz @ g.C, g.A
        self.R = _contraction_basis(A)
        rows = np.hstack([b.Cz, b.lift.D @ g.C])  # y - y_ss at each offset
        der = np.hstack([b.Wz, b.Vz @ g.C])  # Q^{-1} x' at each offset
        self.row_norm, self.gap_tail = _tail_norms(
            _times_inverse(rows, self.R), _times_inverse(der, self.R), b.gap_coef
        )

    def bound(self, ez: np.ndarray, eg: np.ndarray) -> float:
        return float(np.linalg.norm(self.R @ np.concatenate([ez, eg]))) * (self.row_norm + self.gap_tail)


def _inputs(r: Any, u_ff: Any, rate: int = 1) -> np.ndarray:
    """``v(k) = [r(k), u_ff(k, 0 .. rate-1)]`` per row, from ``r`` and the feedforward at its own rate."""
    try:
        rr = np.asarray(r, dtype=float).reshape(-1)
        uu = np.zeros(rr.size * rate) if u_ff is None else np.asarray(u_ff, dtype=float).reshape(-1)
    except (TypeError, ValueError) as e:
        raise InputError(f"r and u_ff must be arrays of numbers ({e})") from None
    if rr.size == 0 or uu.size != rr.size * rate:
        each = "as long as r" if rate == 1 else f"{rate} values per sample of r ({rate} * {rr.size})"
        raise InputError(f"r must be non-empty and u_ff {each}; got {rr.size} and {uu.size}")
    if not (np.all(np.isfinite(rr)) and np.all(np.isfinite(uu))):
        raise InputError("r and u_ff must be finite")
    return np.column_stack([rr, uu.reshape(rr.size, rate)])


def check_points(points: object) -> int:
    """Grid points per period for the continuous-time claim, checked (``True`` is :data:`DEFAULT_POINTS`).

    Parameters
    ----------
    points : bool or int
        ``True`` or an integer in ``[2, 256]``.

    Returns
    -------
    int
    """
    if points is True:
        return DEFAULT_POINTS
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or not 2 <= int(points) <= 256:
        raise ProgramError(
            f"intersample must be True, False, None (automatic) or the points per sample period in [2, 256], "
            f"got {points!r}"
        )
    return int(points)


def settle_between(
    sampled: Any,
    r: Any,
    u_ff: Any = None,
    *,
    band: Band | float | None = None,
    points: int = DEFAULT_POINTS,
    max_window: int | None = None,
    tail: TailGenerator | None = None,
    rate: int = 1,
) -> BetweenSamples:
    """The settle time of the head at the samples and, proved, between them.

    Parameters
    ----------
    sampled : SampledLoop or a problem or member with one
        The loop with its continuous plant.
    r, u_ff : array_like
        The loop inputs at the samples ``k = 0, 1, ...`` (from rest), each held at its last value
        for ever after; ``u_ff`` defaults to zero.  With ``rate > 1``, ``u_ff`` has ``rate`` values
        per sample of ``r`` (its sub-periods in order, :mod:`optseek.multirate`).
    band : Band or float, optional
        The band (a half-width fraction of a unit step; default +/-5 %).
    points : int
        Grid points per period (the delay instant is added).
    max_window : int, optional
        Longest simulated window before the tail proof (default ``optseek.defaults``' ``simulation.max_window``).
    tail : TailGenerator, optional
        What generates the inputs after the last sample of ``r`` (an inverse's
        :attr:`~optseek.signals.LoopInput.tail`: a filter's output keeps changing after any window); by
        default they are held.  The tail proof then covers the loop and the generator together.
    rate : int
        Feedforward changes per sample period (:mod:`optseek.multirate`); the grid gets the
        feedforward's breaks.  With ``rate > 1`` the inputs after the last sample are held (no ``tail``).

    Returns
    -------
    BetweenSamples
        Both settle times, the proved instant and the proof's parts.

    Raises
    ------
    InputError
        For inputs that are not finite arrays, or an object without a continuous plant.
    SettleNotCertifiedError
        When the inputs never change, or the tail cannot be proved within ``max_window`` (its steady
        state outside the band, or a loop that decays too slowly).

    Examples
    --------
    >>> import numpy as np, optseek
    >>> from optseek.intersample import settle_between
    >>> pb = optseek.load_problem("ieej_hdd")
    >>> res = settle_between(pb, np.ones(10))
    >>> res.ks >= res.ks_samples
    True
    """
    loop = as_sampled(sampled)
    if loop is None:
        raise InputError(
            "settling between samples needs the continuous plant: give a SampledLoop, or a problem or member that "
            "carries one (e.g. ieej_hdd); a bare closed loop has only its samples"
        )
    if not is_int(points) or not 1 <= points <= 1024:
        raise InputError(f"points must be an integer in [1, 1024] per sample period, got {points!r}")
    bd = Band.coerce(band)
    rate = check_rate(rate)
    if rate > 1 and tail is not None:
        raise InputError("a tail generator drives r and u_ff at the servo rate: with rate > 1 the inputs are held")
    v = _inputs(r, u_ff, rate)
    k0 = first_change(v[:, 0], np.max(np.abs(v[:, 1:]), axis=1))
    if k0 is None:
        raise SettleNotCertifiedError("the inputs never change: there is no seek to settle")
    window_cap = int(get("simulation.max_window")) if max_window is None else int(max_window)
    b = _bounds(loop, int(points), rate)
    L = b.lift
    gen = _Generator(tail, v) if tail is not None and tail.A.size else None
    v_ss = v[-1] if gen is None else gen.v_ss
    N = L.A.shape[0]
    X_ss = np.linalg.solve(np.eye(N) - L.A, L.B @ v_ss)
    y_ss = float(L.C[0] @ X_ss + L.D[0] @ v_ss)
    margin = bd.margin(y_ss)
    if margin < 0:
        raise SettleNotCertifiedError(
            f"the steady-state output {y_ss:.6g} lies outside the band {bd.describe()}: this input never settles"
        )
    m, n = L.C.shape[0], loop.plant.order
    z_ss = b.R @ X_ss
    # The steady state's derivative is 0 up to rounding; its gap is added to the tail's all the same.
    d_ss = (b.Wz @ z_ss + b.Vz @ v_ss).reshape(m, n)
    drift = float(np.max(b.gap_coef * np.linalg.norm(d_ss, axis=1)))
    aug = None if gen is None else _AugmentedTail(b, gen.tail)

    def drive(k_from: int, k_to: int) -> np.ndarray:  # v(k) for k_from <= k < k_to (held or generated after)
        if gen is not None:
            return gen.inputs(k_from, k_to)
        idx = np.minimum(np.arange(k_from, k_to), v.shape[0] - 1)
        return v[idx]

    # The loop in its contraction basis (z = R X): the prefix scan of state_trajectory applies, and
    # ||z - z_ss|| never grows once the inputs are constant (the tail).
    K, done, z = v.shape[0] + FIRST_MARGIN, 0, np.zeros(N)
    parts: list[np.ndarray] = []
    while True:
        Zc, z = state_trajectory(b.Az, drive(done, K) @ b.Bz.T, z)
        parts.append(Zc)
        done = K
        if aug is None:
            dev = float(np.linalg.norm(z - z_ss)) * (b.row_norm + b.gap_tail)
        else:
            assert gen is not None
            dev = aug.bound(z - z_ss, gen.state(K) - gen.x_ss)
        tail_bound = (dev + drift) * (1 + GAP_RTOL) + GAP_RTOL
        if tail_bound <= margin or 2 * K > window_cap:
            break
        K *= 2
    if tail_bound > margin:
        raise SettleNotCertifiedError(
            f"the head's tail could not be proved within {K} samples (bound {tail_bound:.3g} > room {margin:.3g}): "
            "raise simulation.max_window, or check that this input settles"
        )
    Z = np.vstack(parts)  # z(0 .. K-1)
    vv = drive(0, K)
    Y = Z @ b.Cz.T + vv @ L.D.T  # (K, m): y at k T + s_i
    Z_next = np.vstack([Z[1:], z[None, :]])
    y_next0 = Z_next @ b.Cz[0] + drive(1, K + 1) @ L.D[0]  # y((k + 1) T): the last stretch's end
    Y_next = np.concatenate([Y[:, 1:], y_next0[:, None]], axis=1)
    deriv = (Z @ b.Wz.T + vv @ b.Vz.T).reshape(K, m, n)
    gaps = np.linalg.norm(deriv, axis=2) * b.gap_coef[None, :]
    lo = np.minimum(Y, Y_next) - gaps
    hi = np.maximum(Y, Y_next) + gaps
    bad = (lo < bd.lower - BAND_ATOL) | (hi > bd.upper + BAND_ATOL)  # (K, m): stretch not proved inside
    T, s = loop.dt, L.offsets
    t = (np.arange(K)[:, None] * T + s[None, :]).reshape(-1)
    y = Y.reshape(-1)
    out_pts = ~bd.inside(y)
    ks_samples = settle_sample(Y[k0:, 0], bd)
    rows = np.nonzero(bad.any(axis=1))[0]
    k_last = int(rows[-1]) if rows.size else -1
    ks = max(k_last + 1 - k0, 0)
    if rows.size:
        i_last = int(np.nonzero(bad[k_last])[0][-1])
        end = s[i_last + 1] if i_last + 1 < s.size else T  # the stretch's end
        t_s = max((k_last - k0) * T + end, 0.0)
    else:
        t_s = 0.0
    pts = np.nonzero(out_pts)[0]
    t_s_lower = max(float(t[pts[-1]]) - k0 * T, 0.0) if pts.size else 0.0
    after = slice((k0 + ks_samples) * s.size, None)
    dev = np.abs(y[after] - bd.target)
    peak_after = float(dev.max()) if dev.size else 0.0
    g_after = gaps[k0 + ks :]
    per_offset = np.full(s.size, -1)
    for i in range(s.size):
        ki = np.nonzero(bad[:, i])[0]
        if ki.size:
            per_offset[i] = int(ki[-1]) - k0
    return BetweenSamples(
        ks=ks,
        ks_samples=ks_samples,
        t_s=float(t_s),
        t_s_lower=t_s_lower,
        peak_after_samples=peak_after,
        gap=float(g_after.max()) if g_after.size else 0.0,
        band=bd,
        points=int(points),
        offsets=s,
        tail_start=K,
        tail_bound=tail_bound,
        tail_margin=margin,
        first_change=k0,
        t=t,
        y=y,
        outside_by_offset=per_offset,
        outside=bad,
        gap_by_sample=gaps.max(axis=1),
    )
