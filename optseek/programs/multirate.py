"""The minimum settle time with a multirate feedforward: :func:`multirate_settle_time`.

The loop inputs are the reference ``r(k)`` at the servo rate and a feedforward ``u_ff`` that changes
``rate`` times per sample period through its own hold (:mod:`optseek.multirate`).  The class of
inputs: ``|r| <= r_max`` and ``|u_ff| <= u_max``, free for the first ``M = horizon`` samples, then
``r`` held at ``r_ss`` (the value whose steady state is the target) and ``u_ff = 0``.  At
``rate = 1`` and ``u_max = 0`` it is :func:`~optseek.programs.min_settle_time`'s class.

Each probe "does an input settle by sample ``k``?" is one linear program over
``theta = [r(0..M-1), u_ff(0..rate M - 1)]`` that *maximizes the room* ``t`` left in the band by
every row (a row per instant ``(j, s)`` with ``k <= j < K``, at the samples and at offsets ``s``
added between them)::

    max t   s.t.   lower + t <= y(j T + s; theta) <= upper - t,   |theta| <= bounds.

``t* >= 0`` answers yes.  ``t* < 0`` answers no, and the LP's duals ``lambda >= 0``
(summing to 1) are the proof: for every ``theta`` in the box, ``lambda' (b - A theta) <= lambda' b +
sum_i |(A' lambda)_i| bound_i =: psi``, so ``psi < 0`` means some row fails for every input.
:func:`check_certificate` recomputes ``psi`` by a second route: ``A' lambda`` by the lifted loop's
adjoint recursion and the held input's response by its state recursion, never the LP's Toeplitz rows.
Rows at instants are necessary conditions of settling in continuous time, and rows over a finite
window are necessary conditions of settling for ever, so a checked ``psi < 0`` bounds the settle
time at the samples or in continuous time (as its rows are).

The input found is then proved by :func:`~optseek.intersample.settle_between` with the same rate:
every instant (grid, bounds between, tail), or the samples alone with ``intersample=False``.  Where
the proof finds the output out of the band between the rows, the offsets there are added as rows, as
in :func:`~optseek.programs.between.continuous_settle_time`; once they all are, no input at that ``k``
leaves more room at every row (the LP maximized it), and ``k`` moves on.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..errors import InputError, ProgramError
from ..highs_lp import solve_lp
from ..intersample import DEFAULT_POINTS, BetweenSamples, settle_between
from ..multirate import check_rate, multirate_grid, multirate_lift
from ..results import Result
from ..sampled import Lifting, SampledLoop, as_sampled
from ..settle import Band
from .between import MAX_ROUNDS, check_points

__all__ = ["CHECK_RTOL", "LP_TIME_LIMIT", "WINDOW_AFTER", "MultirateCertificate", "MultirateSettle",
           "check_certificate", "multirate_settle_time"]  # fmt: skip

#: Samples of band rows after the horizon (the window ``K = M + WINDOW_AFTER``); the proof covers the rest.
WINDOW_AFTER = 300
#: Rows added at an offset run this many samples past the last failing stretch there.
ROW_REACH = 8
#: HiGHS's methods in the order tried: on these dense rows near the optimum the dual simplex takes thousands of
#: iterations where the interior point method takes tens (and crosses over to a vertex for the duals).
LP_ORDER = ("highs-ipm", "highs-ds")
#: Time limit of one LP probe (s).
LP_TIME_LIMIT = 60.0
#: A certificate's ``psi`` must be below ``-CHECK_RTOL`` times the size of its terms.
CHECK_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class MultirateCertificate(Result):
    """A checked proof that no input of the class settles by sample ``ks`` (rows at ``offsets``, before ``window``).

    Attributes
    ----------
    ks : int
        The sample proved out of reach.
    offsets : tuple of float
        The instants in the period its rows are at (0: the samples).
    window : int
        Rows at samples ``ks <= j < window``.
    psi : float
        The bound of the module docstring (negative: no input fits), by the second route.
    checked : bool
        ``psi < -CHECK_RTOL * scale``.
    multipliers : ndarray
        On the upper rows, then the lower rows.
    rows : tuple of ndarray
        ``(sample, offset index)`` of each row, in the multipliers' order (the grid of the program's lifting).
    """

    ks: int
    offsets: tuple[float, ...]
    window: int
    psi: float
    checked: bool
    multipliers: np.ndarray = field(repr=False)
    rows: tuple[np.ndarray, np.ndarray] = field(repr=False, default=(np.zeros(0, int), np.zeros(0, int)))
    _exclude: ClassVar[frozenset[str]] = frozenset({"multipliers", "rows"})


@dataclass(frozen=True, eq=False)
class MultirateSettle(Result):
    """The minimum settle time with a feedforward of ``rate`` changes per period.

    Attributes
    ----------
    rate : int
        Feedforward changes per sample period.
    instants : str
        ``"continuous"`` (``ks`` proved for every instant) or ``"samples"``.
    ks : int or None
        The input's settle time, proved on :attr:`instants` (samples from the first change).
    ks_samples : int or None
        The same input's settle time at the samples.
    lower_bound : int or None
        No input of the class settles sooner on :attr:`instants` (:attr:`certificate` proves ``lower_bound - 1``).
    status : str
        ``"optimal"`` (``ks == lower_bound``), ``"feasible"`` or ``"infeasible"`` (nothing found within ``M``).
    r : ndarray or None
        ``r(0 .. M-1)``; ``r_ss`` after.
    r_ss : float
    u_ff : ndarray or None
        The feedforward at its own rate, ``rate * M`` values (0 after).
    between : BetweenSamples or None
        The proof of the input (every instant, and at the samples).
    certificate : MultirateCertificate or None
        The proof of ``lower_bound - 1`` (None when the bound is the trivial 1).
    band : Band
    r_max, u_max : float
    horizon : int
    offsets : tuple of float
        The instants between samples the rows were added at.
    note : str
    timings : dict
    """

    rate: int
    instants: str
    ks: int | None
    ks_samples: int | None
    lower_bound: int | None
    status: str
    r: np.ndarray | None
    r_ss: float
    u_ff: np.ndarray | None
    between: BetweenSamples | None
    certificate: MultirateCertificate | None
    band: Band
    r_max: float
    u_max: float
    horizon: int
    offsets: tuple[float, ...]
    note: str
    timings: dict[str, float] = field(default_factory=dict)
    _exclude: ClassVar[frozenset[str]] = frozenset({"band", "between"})

    @property
    def claim(self) -> str:
        """What :attr:`ks` and :attr:`lower_bound` state: the band, the instants and the class."""
        where = "for every instant (continuous time)" if self.instants == "continuous" else "at the samples"
        cls = (
            f"|r| <= {self.r_max:g}, |u_ff| <= {self.u_max:g} with {self.rate} feedforward change"
            f"{'s' if self.rate > 1 else ''} per period, held after M = {self.horizon}"
        )
        return (
            f"k_s {self.ks} {where} in the band {self.band.describe()}; no input with {cls} settles sooner "
            f"{where} (lower bound {self.lower_bound}, status {self.status})"
        )

    def _derived(self) -> dict[str, Any]:
        band = {"target": self.band.target, "below": self.band.below, "above": self.band.above}
        return {"band": band, "claim": self.claim, "between": None if self.between is None else self.between.to_dict()}

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """The head's output on the proof's grid (:meth:`optseek.intersample.BetweenSamples.plot`).

        Parameters
        ----------
        ax : Axes, optional
            Where to draw.
        **kwargs
            Passed on.

        Returns
        -------
        Axes
        """
        if self.between is None:
            raise ProgramError("no input was found: there is nothing to plot")
        return self.between.plot(ax, label=f"y, feedforward at {self.rate} per period", **kwargs)


@dataclass(frozen=True, eq=False)
class _Rows:
    """The program's data for one loop, rate, grid and horizon."""

    lift: Lifting  # at the grid (offset 0 first)
    H: np.ndarray  # (K, m, 1 + rate): the response at j T + s_i to a unit input at sample 0
    step: np.ndarray  # (K, m): the response to r = 1 from sample 0 on
    r_ss: float
    r_max: float
    u_max: float
    bounds: np.ndarray  # |theta| <= bounds
    M: int
    K: int
    rate: int


def _rows(
    loop: SampledLoop, rate: int, points: int, M: int, K: int, r_max: float, u_max: float, target: float
) -> _Rows:
    lift = multirate_lift(loop, rate, multirate_grid(loop, points, rate))
    H = np.empty((K, lift.C.shape[0], 1 + rate))
    H[0] = lift.D
    X = lift.B.copy()
    for j in range(1, K):  # C A^{j-1} B: the stable loop's forward response (no inverse)
        H[j] = lift.C @ X
        X = lift.A @ X
    bounds = np.concatenate([np.full(M, r_max), np.full(M * rate, u_max)])
    step = np.cumsum(H[:, :, 0], axis=0)
    return _Rows(lift, H, step, _held_r(lift, target), r_max, u_max, bounds, M, K, rate)


def _held_r(lift: Lifting, target: float) -> float:
    """``r_ss``: the held reference whose steady state at the samples is ``target`` (``u_ff = 0`` after ``M``)."""
    N = lift.A.shape[0]
    dc = float(lift.C[0] @ np.linalg.solve(np.eye(N) - lift.A, lift.B[:, 0]) + lift.D[0, 0])
    return target / dc


def _matrix(d: _Rows, jj: np.ndarray, ii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``y(j T + s_i) = G theta + c`` for the instants ``(jj, ii)``."""
    lag = jj[:, None] - np.arange(d.M)[None, :]
    ok = lag >= 0
    lg = np.clip(lag, 0, None)
    h = d.H[lg, ii[:, None], :]  # (rows, M, 1 + rate)
    Gr = np.where(ok, h[:, :, 0], 0.0)
    Gu = np.where(ok[:, :, None], h[:, :, 1:], 0.0).reshape(jj.size, d.M * d.rate)
    c = d.r_ss * np.where(jj >= d.M, d.step[np.clip(jj - d.M, 0, None), ii], 0.0)
    return np.hstack([Gr, Gu]), c


def _probe(
    d: _Rows, jj: np.ndarray, ii: np.ndarray, band: Band, time_limit: float
) -> tuple[float, np.ndarray, np.ndarray]:
    """``t*``, ``theta*`` and the duals on the rows ``A theta + t <= b`` at the instants ``(jj, ii)``."""
    G, c = _matrix(d, jj, ii)
    A = np.vstack([G, -G])
    b = np.concatenate([band.upper - c, -band.lower + c])
    nv = G.shape[1]
    res, _ = solve_lp(
        np.r_[np.zeros(nv), -1.0],
        A_ub=np.hstack([A, np.ones((A.shape[0], 1))]),
        b_ub=b,
        bounds=[(-x, x) for x in d.bounds] + [(None, min(band.below, band.above))],
        time_limit=time_limit,
        methods=LP_ORDER,
    )
    if res.status != 0:
        raise ProgramError(f"the multirate LP did not answer ({res.message}); raise time_limit or shorten the horizon")
    lam = np.maximum(-np.asarray(res.ineqlin.marginals, dtype=float), 0.0)
    return float(res.x[-1]), np.asarray(res.x[:nv]), lam


def check_certificate(
    lift: Lifting,
    rate: int,
    M: int,
    K: int,
    k: int,
    rows: tuple[np.ndarray, np.ndarray],
    band: Band,
    bounds: np.ndarray,
    lam: np.ndarray,
) -> MultirateCertificate:
    """Check multipliers ``lam`` on band rows by the second route (the lifted loop's recursions).

    Parameters
    ----------
    lift : Lifting
        The loop with its feedforward rate, at the grid whose offsets the rows index.
    rate, M, K, k : int
        The rate, the horizon, the window and the sample claimed out of reach (every row has ``j >= k``).
    rows : tuple of ndarray
        ``(jj, ii)``: the sample and the offset index of each row, in the LP's order.
    band : Band
        The real band (no margin).
    bounds : ndarray
        ``|theta| <= bounds``.
    lam : ndarray
        ``2 len(jj)`` multipliers: the upper rows, then the lower rows.

    Returns
    -------
    MultirateCertificate
    """
    jj, ii = rows
    up, lo = lam[: jj.size], lam[jj.size :]
    w_y = np.zeros((K, lift.C.shape[0]))  # the weight on y(j T + s_i): upper minus lower multipliers
    np.add.at(w_y, (jj, ii), up - lo)
    # Adjoint: A' lambda on input (j, col) is sum_{j' >= j} w(j')' H(j' - j)[:, col]; p(j) = A' p(j+1) + C' w(j+1).
    N = lift.A.shape[0]
    p = np.zeros(N)
    grad = np.zeros((K, 1 + rate))
    for j in range(K - 1, -1, -1):
        grad[j] = lift.D.T @ w_y[j] + lift.B.T @ p
        p = lift.A.T @ p + lift.C.T @ w_y[j]
    g = np.concatenate([grad[:M, 0], grad[:M, 1:].reshape(-1)])
    # The held input's response by the state recursion, and lambda' b.
    r_ss = _held_r(lift, band.target)  # the class's held input (its response below is by the state recursion)
    x = np.zeros(N)
    c = np.zeros((K, lift.C.shape[0]))
    v = np.zeros(1 + rate)
    for j in range(K):
        v[0] = r_ss if j >= M else 0.0
        c[j] = lift.C @ x + lift.D @ v
        x = lift.A @ x + lift.B @ v
    cj = c[jj, ii]
    lam_b = float(up @ (band.upper - cj) + lo @ (cj - band.lower))
    reach = float(np.abs(g) @ bounds)
    psi = lam_b + reach
    scale = float(up @ np.abs(band.upper - cj) + lo @ np.abs(cj - band.lower)) + reach + 1e-300
    ok = bool(np.all(lam >= 0) and np.all(jj >= k) and psi < -CHECK_RTOL * scale)
    offs = tuple(float(lift.offsets[i]) for i in np.unique(ii))
    return MultirateCertificate(k, offs, K, psi, ok, lam, (jj, ii))


def multirate_settle_time(
    system: Any,
    rate: int,
    *,
    r_max: float,
    u_max: float,
    horizon: int = 100,
    band: Band | float | None = None,
    intersample: bool | int = True,
    window: int | None = None,
    time_limit: float = LP_TIME_LIMIT,
) -> MultirateSettle:
    """The minimum settle time over ``|r| <= r_max`` and a feedforward ``|u_ff| <= u_max`` at ``rate`` per period.

    Parameters
    ----------
    system : SampledLoop, or a problem or member carrying one
        The loop with its continuous plant (e.g. ``load_problem("ieej_hdd")``).
    rate : int
        Feedforward changes per sample period (1, 2, 4, ...).
    r_max, u_max : float
        Bounds on ``|r|`` and ``|u_ff|`` (``u_max = 0``: no feedforward, the class of ``min_settle_time``).
    horizon : int
        ``M``: inputs free for ``M`` samples, then ``r = r_ss`` and ``u_ff = 0``.
    band : Band or float, optional
        The band (default +/-5 % of the step).
    intersample : bool or int
        True (default): claims for every instant, proved on :data:`~optseek.intersample.DEFAULT_POINTS`
        points per period (an int: that many); False: claims at the samples.
    window : int, optional
        Samples of rows (default ``M +`` :data:`WINDOW_AFTER`).
    time_limit : float
        Per LP (s).

    Returns
    -------
    MultirateSettle

    Raises
    ------
    InputError
        For a system without a continuous plant, or bounds, horizon or window out of range.
    ProgramError
        When an LP does not answer within ``time_limit``.

    Examples
    --------
    >>> import optseek
    >>> from optseek.programs.multirate import multirate_settle_time
    >>> res = multirate_settle_time(optseek.load_problem("ieej_hdd"), 2, r_max=3, u_max=0.03, horizon=40)
    >>> res.status, res.instants
    ('optimal', 'continuous')
    """
    t0 = time.perf_counter()
    loop = as_sampled(system)
    if loop is None:
        raise InputError(
            "a multirate feedforward drives the continuous plant: give a SampledLoop, or a problem or member that "
            "carries one (e.g. load_problem('ieej_hdd'))"
        )
    rate = check_rate(rate)
    for name, v in (("r_max", r_max), ("u_max", u_max)):
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not np.isfinite(v) or v < 0:
            raise InputError(f"{name} must be a finite number >= 0, got {v!r}")
    if not isinstance(horizon, int) or isinstance(horizon, bool) or not 1 <= horizon <= 1000:
        raise InputError(f"horizon must be an integer in [1, 1000] samples, got {horizon!r}")
    K = horizon + WINDOW_AFTER if window is None else window
    if not isinstance(K, int) or isinstance(K, bool) or not horizon < K <= 5000:
        raise InputError(f"window must be an integer in ({horizon}, 5000] samples, got {window!r}")
    continuous = intersample is not False
    points = check_points(intersample) if continuous else DEFAULT_POINTS
    bd = Band.coerce(band)
    d = _rows(loop, rate, points, horizon, K, float(r_max), float(u_max), bd.target)
    offsets = d.lift.offsets
    extra: set[tuple[int, int]] = set()  # rows between samples: (sample, offset index), added where the proof fails
    lower, cert = 1, None
    lp_s = 0.0

    def rows_at(k: int) -> tuple[np.ndarray, np.ndarray]:
        pairs = sorted((j, i) for j, i in extra if j >= k)
        jj = np.concatenate([np.arange(k, K), np.array([j for j, _ in pairs], dtype=int)])
        ii = np.concatenate([np.zeros(K - k, dtype=int), np.array([i for _, i in pairs], dtype=int)])
        return jj, ii

    def probe(k: int) -> tuple[float, np.ndarray]:
        nonlocal lower, cert, lp_s
        t1 = time.perf_counter()
        rows = rows_at(k)
        t_star, theta, lam = _probe(d, *rows, bd, time_limit)
        lp_s += time.perf_counter() - t1
        if t_star < 0:
            c = check_certificate(d.lift, rate, horizon, K, k, rows, bd, d.bounds, lam)
            if c.checked and k + 1 > lower:
                lower, cert = k + 1, c
        return t_star, theta

    # At the samples: the smallest k whose rows can be met (doubling, then bisection).
    k, best = 1, None
    while k <= horizon:
        t_star, theta = probe(k)
        if t_star >= 0:
            best = (k, theta)
            break
        k *= 2
    if best is None:
        k_hi = horizon + 1
        t_star, theta = probe(k_hi)
        if t_star < 0:
            return _result(d, loop, bd, rate, None, None, None, lower, cert, continuous, (), 1, t0, lp_s)
        best = (k_hi, theta)
    lo_k = max(lower, best[0] // 2 + 1)
    hi_k = best[0]
    while lo_k < hi_k:
        mid = (lo_k + hi_k) // 2
        t_star, theta = probe(mid)
        if t_star >= 0:
            hi_k, best = mid, (mid, theta)
        else:
            lo_k = mid + 1
    k, theta = best
    # Prove the input.  Where the proof finds the output out of the band between the rows, those offsets become
    # rows; when every offending offset is a row already, no input at this k has more room at all of them (the LP
    # maximized it), so k moves on.
    rounds = 1
    chk = _prove(loop, d, theta, bd, points, rate)
    while True:
        ks = chk.ks if continuous else chk.ks_samples
        if ks <= k or rounds >= 2 * MAX_ROUNDS:
            break
        new: set[tuple[int, int]] = set()
        if continuous:
            m = offsets.size
            # Each offset at either end of a stretch not proved inside gets rows from k to a few samples past the
            # last such stretch (one row per failing instant alone takes many more rounds).
            last: dict[int, int] = {}
            for j, i in zip(*np.nonzero(chk.outside[: K + chk.first_change]), strict=True):
                js = int(j) - chk.first_change  # the LP's inputs start at 0: its samples are the proof's less k0
                for jj, ii in ((js, int(i)), (js + (int(i) + 1) // m, (int(i) + 1) % m)):  # both ends of the stretch
                    if ii:
                        last[ii] = max(last.get(ii, -1), jj)
            for ii, j_last in last.items():
                new.update((jj, ii) for jj in range(k, min(j_last + ROW_REACH, K)) if (jj, ii) not in extra)
        if new:
            extra.update(new)
        else:
            k += 1
        rounds += 1
        t_star, theta_new = probe(k)
        if t_star < 0:  # the added rows cannot be met at k: a certificate (checked in probe), and k + 1 next
            k = max(k + 1, lower)
            t_star, theta_new = probe(k)
            if t_star < 0:
                continue
        theta = theta_new
        chk = _prove(loop, d, theta, bd, points, rate)
    used = tuple(float(offsets[i]) for i in sorted({i for _, i in extra}))
    return _result(d, loop, bd, rate, theta, chk, ks, lower, cert, continuous, used, rounds, t0, lp_s)


def _prove(loop: SampledLoop, d: _Rows, theta: np.ndarray, band: Band, points: int, rate: int) -> BetweenSamples:
    r = np.concatenate([theta[: d.M], [d.r_ss]])
    u = np.concatenate([theta[d.M :], np.zeros(rate)])
    return settle_between(loop, r, u, band=band, points=points, rate=rate)


def _result(
    d: _Rows,
    loop: SampledLoop,
    band: Band,
    rate: int,
    theta: np.ndarray | None,
    chk: BetweenSamples | None,
    ks: int | None,
    lower: int,
    cert: MultirateCertificate | None,
    continuous: bool,
    offsets: tuple[float, ...],
    rounds: int,
    t0: float,
    lp_s: float,
) -> MultirateSettle:
    if theta is None or chk is None or ks is None:
        status = "infeasible"
    else:
        status = "optimal" if ks <= lower else "feasible"
    where = "for every instant" if continuous else "at the samples"
    note = (
        f"claims {where}: rows at the samples"
        + (f" and {len(offsets)} instants between them" if offsets else "")
        + f", the input proved {where} by settle_between at rate {rate}; the lower bound's rows are necessary "
        f"conditions ({rounds} round{'s' if rounds > 1 else ''})"
    )
    return MultirateSettle(
        rate=rate,
        instants="continuous" if continuous else "samples",
        ks=ks,
        ks_samples=None if chk is None else chk.ks_samples,
        lower_bound=lower,
        status=status,
        r=None if theta is None else theta[: d.M],
        r_ss=d.r_ss,
        u_ff=None if theta is None else theta[d.M :],
        between=chk,
        certificate=cert,
        band=band,
        r_max=d.r_max,
        u_max=d.u_max,
        horizon=d.M,
        offsets=offsets,
        note=note,
        timings={"total_s": time.perf_counter() - t0, "lp_s": lp_s, "rounds": float(rounds)},
    )
