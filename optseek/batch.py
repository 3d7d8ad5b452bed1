"""Batch settle-time evaluation: many inputs on many plants, one filter call per group.

:func:`evaluate` measures the FFCLI settle time of every (plant, inverse,
trajectory) case.  It is the same metric as :func:`optseek.simulate`,
computed another way so that thousands of cases cost little:

* the loop inputs of one inverse over all trajectories are one window
  matrix ``R`` (one filter call for an LTI inverse, one
  :meth:`~optseek.inverses.base.Inverse.apply` per case otherwise);
* each plant filters all of ``R`` at once (``lfilter`` along rows) and
  gives its modal state at the end of the window (``x_i = sum_k p_i^(L-1-k) r(k)``,
  one matrix product);
* the tail, an autonomous stable system once the window ends, is bounded in
  modal coordinates: ``|y(L+j) - y_ss| <= sum_i |g_i| |lambda_i|^j``, which
  decreases in ``j``; samples before the bound fits the band are evaluated
  exactly.  The modal output at the last window sample must match the
  filtered one (a second route, to :data:`~optseek.simulation.ROUTE_RTOL`).

A case the fast route cannot decide with confidence (a repeated mode, a
sample within :data:`GRAZE_RTOL` of a band edge, an unstable or non-FFCLI
inverse, a tail that needs more than ``max_window`` samples) is handed to
:func:`optseek.simulate` itself, so every ``k_s`` returned is the two-route
verifier's (``fallback`` records which ones).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InverseError, OptseekError, TrajectoryError
from .inverses.base import FilterInverse, Inverse, SequenceInput
from .lti import filter_tf
from .modal import GRAZE_RTOL, TAIL_RTOL, Modal, decide_settle, modal_form, product_modes
from .results import Result
from .settle import CHANGE_ATOL, Band, _contractive_power
from .simulation import FIRST_MARGIN, MAX_WINDOW, ROUTE_RTOL, simulate
from .systems import System, as_system
from .trajectories import Trajectory

__all__ = ["GRAZE_RTOL", "BatchResult", "Modal", "evaluate", "modal_form"]


@dataclass(frozen=True, eq=False)
class BatchResult(Result):
    """Settle times of every (plant, inverse, trajectory) case.

    Attributes
    ----------
    ks : ndarray of int, shape (plants, inverses, trajectories)
        Settle time in samples; ``-1`` where the case has none (see ``reasons``).
    peak_r : ndarray of float
        ``max |r|`` over the window (``nan`` where the case failed).
    fallback : ndarray of bool
        Cases measured by :func:`optseek.simulate` instead of the fast route.
    reasons : dict
        ``(i, j, k) -> message`` for every case without a settle time.
    methods, labels : tuple of str
        The inverses' method names (``"zero_order"``) and labels.
    d : tuple
        The trajectories' ``d`` (or their index when they have none).
    dt : float
    """

    ks: np.ndarray
    peak_r: np.ndarray
    fallback: np.ndarray
    reasons: dict[tuple[int, int, int], str]
    methods: tuple[str, ...]
    labels: tuple[str, ...]
    d: tuple[Any, ...]
    dt: float
    seconds: float = 0.0

    #: the per-case messages are written as "failed" ("i,j,k" -> message)
    _exclude = frozenset({"reasons"})

    @property
    def cases(self) -> int:
        """Number of (plant, inverse, trajectory) cases."""
        return int(self.ks.size)

    @property
    def ts(self) -> np.ndarray:
        """Settle times in seconds (``nan`` where there is none)."""
        return np.where(self.ks >= 0, self.ks * self.dt, np.nan)

    def _derived(self) -> dict[str, Any]:
        return {
            "fallback_cases": int(self.fallback.sum()),
            "failed": {f"{i},{j},{k}": msg for (i, j, k), msg in self.reasons.items()},
        }

    def to_pandas(self) -> Any:
        """One row per case: ``plant``, ``method``, ``label``, ``d``, ``ks``, ``ts_ms``, ``peak_r``, ``fallback``."""
        import pandas as pd

        ii, jj, kk = np.indices(self.ks.shape)
        ks = self.ks.ravel()
        return pd.DataFrame(
            {
                "plant": ii.ravel(),
                "method": np.array(self.methods, dtype=object)[jj.ravel()],
                "label": np.array(self.labels, dtype=object)[jj.ravel()],
                "d": np.array(self.d, dtype=object)[kk.ravel()],
                "ks": np.where(ks >= 0, ks, -1),
                "ts_ms": np.where(ks >= 0, 1e3 * ks * self.dt, np.nan),
                "peak_r": self.peak_r.ravel(),
                "fallback": self.fallback.ravel(),
            }
        )

    def plot(self, ax: Any = None, *, plant: int = 0, **kwargs: Any) -> Any:
        """``t_s`` against ``d`` for every method on one plant."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        for j, m in enumerate(self.labels):
            ax.plot(self.d, 1e3 * self.ts[plant, j], marker=".", label=m, **kwargs)
        ax.set_xlabel("d")
        ax.set_ylabel("t_s [ms]")
        ax.legend()
        return ax


def _generator_gain(gen: Any) -> float:
    """``sup_{j >= 0} ||C_r A^j||`` (the max over ``j < J0`` where ``||A^J0|| <= 1``): how far the
    generator's ``r`` can move per unit of state deviation."""
    A = gen.A
    if A.size == 0:
        return 0.0
    J0 = _contractive_power(A)
    row, best = np.asarray(gen.C[0], dtype=float), 0.0
    for _ in range(J0):
        best = max(best, float(np.linalg.norm(row)))
        row = row @ A
    return best


def _lti_input(inv: Inverse, trajs: Sequence[Trajectory]):
    """``(q_num, q_den, U, R, last_change)`` when ``r = Q u`` with ``u`` constant after ``last_change``."""
    if isinstance(inv, SequenceInput):
        if len({t.final for t in trajs}) != 1:
            return None
        L = inv.r.size + FIRST_MARGIN
        r = np.concatenate([inv.r, np.full(L - inv.r.size, inv.r_final)])
        U = np.tile(r, (len(trajs), 1))
        return np.ones(1), np.ones(1), U, U, inv.r.size
    if isinstance(inv, FilterInverse) and inv.bounded and inv.kp is not None:
        K = max(t.last_change for t in trajs)
        L = K + len(inv.den) + FIRST_MARGIN
        U = np.vstack([t.padded(L) for t in trajs])
        R = np.atleast_2d(filter_tf(inv.num, inv.den, U))
        return np.asarray(inv.num, float), np.asarray(inv.den, float), U, R, K
    return None


def _window_inputs(
    inverse: Inverse, trajs: Sequence[Trajectory], r_tol: float, max_window: int
) -> list[tuple[list[int], np.ndarray, np.ndarray, np.ndarray]]:
    """Loop inputs on windows long enough that ``r`` stays within ``r_tol`` of ``r_ss`` after them.

    Returns groups ``(trajectory indices, R, r_ss, rho)`` sharing one window length, where
    ``rho`` bounds ``|r(k) - r_ss|`` for every ``k`` after the window.
    """
    margin = 8 if inverse.min_length else FIRST_MARGIN
    base = max(max(t.last_change for t in trajs), inverse.min_length) + margin
    gain: float | None = None
    todo, length = list(range(len(trajs))), base
    out: list[tuple[list[int], np.ndarray, np.ndarray, np.ndarray]] = []
    while todo:
        ins = [inverse.apply(trajs[k], length, route="ss") for k in todo]
        if len({i.k_start for i in ins}) != 1:
            raise InverseError(f"{inverse.label}: windows differ between trajectories")
        gens = [i.tail for i in ins if i.tail is not None and i.tail.stable]
        if len(gens) != len(ins):
            return out  # the rest goes to the scalar route
        if gain is None:
            gain = _generator_gain(gens[0])
        r_ss, rho = np.empty(len(todo)), np.empty(len(todo))
        for c, g in enumerate(gens):
            r_ss[c] = float(g.final[0])
            rho[c] = float(np.linalg.norm(g.x - g.x_ss)) * gain * (1 + TAIL_RTOL)
        done = rho <= r_tol
        if np.any(done):
            idx = np.nonzero(done)[0]
            out.append(([todo[c] for c in idx], np.vstack([ins[c].r for c in idx]), r_ss[idx], rho[idx]))
        todo = [k for k, d in zip(todo, done, strict=True) if not d]
        if 2 * length > max_window:
            break
        length *= 2
    return out


def _route_check(y_last: np.ndarray, Y: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(usable, first)``: rows whose modal and filtered last samples agree and whose ``r`` moves,
    and the index of each row's first change."""
    scale = np.maximum(1.0, np.max(np.abs(R), axis=1))
    moved = np.abs(R) > CHANGE_ATOL
    usable = (np.abs(y_last - Y[:, -1]) <= ROUTE_RTOL * scale) & moved.any(axis=1)
    return usable, np.argmax(moved, axis=1)


def _fast_cases(
    m: Modal, R: np.ndarray, r_ss: np.ndarray, rho: np.ndarray, bands: list[Band], max_window: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(ks, ok)`` for every row of ``R`` on one plant; rows with ``ok`` False go to the scalar route.

    After the window ``r`` is within ``rho`` of ``r_ss``, so ``y(L + j) = y_ss + sum_i c_i p_i^j e_i``
    (the plant's free response from its modal state ``e``) up to ``||h||_1 rho``.
    """
    N, L = R.shape
    ks, ok = np.full(N, -1), np.zeros(N, dtype=bool)
    if np.any(np.abs(m.poles) >= 1.0):
        return ks, ok
    Y = np.atleast_2d(filter_tf(m.system.num, m.system.den, R))
    # Modal state at the end of the window, x_i(L) = sum_k p_i^(L-1-k) r(k), and at L - 1.
    W = m.poles[:, None] ** np.arange(L - 1, -1, -1)[None, :]
    Xl = W[:, 1:] @ R[:, :-1].T
    usable, first = _route_check(m.D * R[:, -1] + (m.residues @ Xl).real, Y, R)
    G = m.residues[:, None] * (W @ R.T - r_ss[None, :] / (1.0 - m.poles[:, None]))
    return decide_settle(Y, G, m.poles, m.dc * r_ss, bands, usable, first, max_window, ks, ok, m.h_l1 * rho)


def _lti_cases(
    H: System,
    qnum: np.ndarray,
    qden: np.ndarray,
    U: np.ndarray,
    R: np.ndarray,
    bands: list[Band],
    last_change: int,
    max_window: int,
) -> tuple[np.ndarray, np.ndarray]:
    """``(ks, ok)`` for inputs ``r = Q u`` (one row of ``U`` per case, constant after ``last_change``) on ``H``.

    ``y = G u`` with ``G = H Q``; once ``u`` has been constant for the delay order ``m``,
    ``y(k) - y_ss = sum_i c_i (x_i(k) - x_i,ss)`` over ``G``'s non-zero simple poles.
    """
    N, L = U.shape
    ks = np.full(N, -1)
    ok = np.zeros(N, dtype=bool)
    modes = product_modes(H, qnum, qden)
    if modes is None:
        return ks, ok
    p, c, m = modes
    if np.any(np.abs(p) >= 1.0) or L < last_change + m + 2:
        return ks, ok
    Y = np.atleast_2d(filter_tf(H.num, H.den, R))
    f = U[:, -1]
    Wt = p[:, None] ** np.arange(L - 1, -1, -1)[None, :]
    X = Wt @ U.T  # x_i(L)
    Xl = Wt[:, 1:] @ U[:, :-1].T  # x_i(L - 1)
    g1 = H.dc_gain * float(np.polyval(qnum, 1.0) / np.polyval(qden, 1.0))
    direct = g1 - np.sum(c / (1.0 - p))  # D + FIR part of G at DC
    usable, first = _route_check((direct * f + c @ Xl).real, Y, R)
    G = c[:, None] * (X - np.outer(1.0 / (1.0 - p), f))
    return decide_settle(Y, G, p, g1 * f, bands, usable, first, max_window, ks, ok)


def evaluate(
    plants: Sequence[Any],
    inverses: Sequence[Inverse],
    trajectories: Sequence[Trajectory],
    *,
    band: Band | float | None = None,
    max_window: int = MAX_WINDOW,
) -> BatchResult:
    """The FFCLI settle time of every inverse on every trajectory and every plant.

    Each inverse is evaluated on every plant as it was designed (a nominal
    design on perturbed plants is the point of a population study); the
    settle metric is that of :func:`optseek.simulate` (Section II-A).

    Parameters
    ----------
    plants : sequence of System (or anything :func:`~optseek.as_system` takes)
        Closed loops ``H_CL`` the inputs are run on.
    inverses : sequence of Inverse
        Designs (of any model); ``sequence_input`` wraps a given ``r``.
    trajectories : sequence of Trajectory
        Desired outputs (e.g. ``bang_bang(d)`` for a range of ``d``).
    band : Band or float, optional
        Settle band; +/-5 % of each trajectory's final value by default.
    max_window : int
        Longest window for proving a tail.

    Returns
    -------
    BatchResult
    """
    t0 = time.perf_counter()
    if isinstance(plants, System) or not isinstance(plants, Sequence):
        raise InverseError("plants must be a sequence of closed loops (e.g. [H] or a population)")
    if not all(isinstance(i, Inverse) for i in inverses):
        raise InverseError("inverses must be optseek Inverse objects (e.g. optseek.inverses.zpetc(H))")
    if not trajectories or not all(isinstance(t, Trajectory) for t in trajectories):
        raise TrajectoryError("trajectories must be a non-empty sequence of Trajectory objects")
    Hs = [as_system(p).require_stable("closed loop in a batch evaluation") for p in plants]
    bands = [Band.coerce(band, step=t.final) if not isinstance(band, Band) else band for t in trajectories]
    P, NI, T = len(Hs), len(inverses), len(trajectories)
    ks = np.full((P, NI, T), -1)
    peak = np.full((P, NI, T), np.nan)
    fb = np.zeros((P, NI, T), dtype=bool)
    reasons: dict[tuple[int, int, int], str] = {}
    modals: list[Modal | None] | None = None  # built only if an inverse needs the generator route
    r_tol = 0.0
    for j, inv in enumerate(inverses):
        fast = np.zeros((P, T), dtype=bool)
        lti = _lti_input(inv, trajectories)
        if lti is not None:
            qnum, qden, U, R, K = lti
            for i, H in enumerate(Hs):
                kk, ok = _lti_cases(H, qnum, qden, U, R, bands, K, max_window)
                ks[i, j, ok] = kk[ok]
                peak[i, j, ok] = np.max(np.abs(R[ok]), axis=1)
                fast[i, ok] = True
        elif inv.bounded:
            if modals is None:
                modals = [modal_form(H) for H in Hs]
                h_l1 = max((m.h_l1 for m in modals if m is not None), default=1.0)
                # r must have settled so well after the window that y's band decision cannot depend on it.
                r_tol = 0.1 * GRAZE_RTOL * min(b.below + b.above for b in bands) / max(h_l1, 1.0) / 2
            try:
                groups = _window_inputs(inv, trajectories, r_tol, max_window)
            except OptseekError:
                groups = []  # the scalar route reports what is wrong with this inverse
            for idx, R, r_ss, rho in groups:
                for i, m in enumerate(modals):
                    if m is None:
                        continue
                    kk, ok = _fast_cases(m, R, r_ss, rho, [bands[k] for k in idx], max_window)
                    for c, k in enumerate(idx):
                        if ok[c]:
                            ks[i, j, k], peak[i, j, k], fast[i, k] = kk[c], float(np.max(np.abs(R[c]))), True
        for i, H in enumerate(Hs):
            for k in range(T):
                if fast[i, k]:
                    continue
                fb[i, j, k] = True
                try:
                    res = simulate(H, inv, trajectories[k], band=bands[k], max_window=max_window, allow_mismatch=True)
                    ks[i, j, k], peak[i, j, k] = res.ks, res.peak_r
                except OptseekError as e:
                    reasons[(i, j, k)] = str(e)
    d = tuple(t.d if t.d is not None else k for k, t in enumerate(trajectories))
    return BatchResult(
        ks,
        peak,
        fb,
        reasons,
        tuple(i.name for i in inverses),
        tuple(i.label for i in inverses),
        d,
        Hs[0].dt if Hs else 0.0,
        time.perf_counter() - t0,
    )
