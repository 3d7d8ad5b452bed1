"""Batch settle-time evaluation: many inputs on many plants, one filter call per group.

:func:`evaluate` measures the settle time of every (plant, inverse,
trajectory) case, in any architecture (FFCLI, FFPI, FFMPI).  It is the same metric as :func:`optseek.simulate`,
computed another way so that thousands of cases cost little:

* the loop inputs of one inverse over all trajectories are one window
  matrix ``R`` with the exact generator of what follows it (one filter
  call for an LTI inverse, one :meth:`~optseek.inverses.base.Inverse.apply`
  per trajectory otherwise, shared by every plant);
* each plant filters all of ``R`` at once (route B, ``lfilter`` along rows)
  and gets its state at the end of the window from the input-to-state map
  of its balanced realization (route A, one matrix product); the two must
  give the same last output sample (to :data:`~optseek.simulation.ROUTE_RTOL`);
* after the window, generator and plant form one autonomous stable system,
  whose tail is bounded for every case at once by the certificate of
  :func:`optseek.settle.certify_tail` (:func:`~optseek.settle.tail_horizons`):
  the samples before the bound fits the band are evaluated exactly.

A case the fast route cannot decide with confidence (a sample within
:data:`GRAZE_RTOL` of a band edge, a route mismatch, an unstable or
non-FFCLI inverse, a tail that needs more than ``max_window`` samples) is
handed to :func:`optseek.simulate` itself, so every ``k_s`` returned is the
two-route verifier's (``fallback`` records which ones).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .architectures import ARCHITECTURES, loop_inputs
from .defaults import get
from .errors import InverseError, OptseekError, TrajectoryError
from .inverses.base import FilterInverse, Inverse, SequenceInput
from .loops import Loop
from .lti import StateSpace, filter_tf, fixed_point, input_to_state_map, realize
from .results import Result
from .seek_plots import plot_batch
from .settle import BAND_ATOL, CHANGE_ATOL, Band, tail_horizons
from .signals import TailGenerator
from .simulation import FIRST_MARGIN, ROUTE_RTOL, loop_model, simulate
from .systems import System, as_system
from .trajectories import Trajectory

__all__ = ["GRAZE_RTOL", "BatchResult", "evaluate"]

#: Samples within this fraction of the band width of an edge go to the scalar route (the two
#: routes of :func:`optseek.simulate` may disagree on such a sample and it then refuses the case).
GRAZE_RTOL = 1e-6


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
        """``t_s`` against ``d`` for every method on one plant; see :func:`optseek.seek_plots.plot_batch`."""
        return plot_batch(self, ax, plant=plant, **kwargs)


@dataclass(frozen=True, eq=False)
class _Inputs:
    """One inverse's loop inputs on some trajectories: the windows and the exact generator of the rest.

    For ``k >= L``: ``x_g+ = A x_g + B u``, ``[r; u_ff] = C x_g + D u + offset`` (per case ``x_g``, ``u``,
    ``offset``).
    """

    cases: list[int]  # trajectory indices
    R: np.ndarray  # (N, L): r(0 .. L-1)
    U: np.ndarray | None  # (N, L): u_ff(0 .. L-1), None for FFCLI
    A: np.ndarray
    B: np.ndarray  # (n_g,)
    C: np.ndarray  # (2, n_g)
    D: np.ndarray  # (2,)
    X: np.ndarray  # (n_g, N): generator state at L
    u: np.ndarray  # (N,)
    offset: np.ndarray  # (N, 2)


def _no_generator(cases: list[int], R: np.ndarray, r_ss: np.ndarray) -> _Inputs:
    N = R.shape[0]
    off = np.column_stack([r_ss, np.zeros(N)])
    return _Inputs(
        cases, R, None, np.zeros((0, 0)), np.zeros(0), np.zeros((2, 0)), np.zeros(2), np.zeros((0, N)), np.zeros(N), off
    )


def _inputs(inv: Inverse, trajs: Sequence[Trajectory], architecture: str) -> list[_Inputs]:
    """The windows and generators of ``inv`` on ``trajs`` (trajectories it cannot give go to the scalar route)."""
    T = list(range(len(trajs)))
    if architecture == "ffcli" and isinstance(inv, SequenceInput):
        if len({t.final for t in trajs}) != 1:
            return []
        L = inv.r.size + FIRST_MARGIN
        r = np.concatenate([inv.r, np.full(L - inv.r.size, inv.r_final)])
        return [_no_generator(T, np.tile(r, (len(trajs), 1)), np.full(len(trajs), inv.r_final))]
    if architecture == "ffcli" and isinstance(inv, FilterInverse) and inv.bounded and inv.kp is not None:
        num, den = np.asarray(inv.num, float), np.asarray(inv.den, float)
        if len(num) > len(den):
            return []
        L = max(t.last_change for t in trajs) + len(den) + FIRST_MARGIN
        Yd = np.vstack([t.padded(L) for t in trajs])
        R = np.atleast_2d(filter_tf(num, den, Yd))
        q = realize(num, den)
        if q.order == 0:
            return [_no_generator(T, R, q.D * Yd[:, -1])]
        X = input_to_state_map(q, L) @ Yd.T  # the filter's state at L (its input holds Yd[:, -1] from then on)
        C = np.vstack([q.C[0], np.zeros(q.order)])
        N = len(trajs)
        return [_Inputs(T, R, None, q.A, q.B[:, 0], C, np.array([q.D, 0.0]), X, Yd[:, -1], np.zeros((N, 2)))]
    if not inv.bounded:
        return []
    margin = 8 if inv.min_length else FIRST_MARGIN
    L = max(max(t.last_change for t in trajs), inv.min_length) + margin
    try:
        ins = [loop_inputs(architecture, inv, t, L, route="ss") for t in trajs]
    except OptseekError:
        return []  # the scalar route reports what is wrong with this inverse
    # Trajectories whose generators share their matrices and whose windows share their length form one
    # group (one composite system per plant; preactuation makes a window longer than L).
    groups: dict[bytes, list[tuple[int, TailGenerator, Any]]] = {}
    for k, i in enumerate(ins):
        g = i.tail
        if g is None or not g.stable:
            continue
        key = b"".join(np.ascontiguousarray(a, dtype=float).tobytes() for a in (g.A, g.B, g.C, g.D))
        key += i.r.size.to_bytes(8, "little")
        groups.setdefault(key, []).append((k, g, i))
    out = []
    for members in groups.values():
        g0 = members[0][1]
        N = len(members)
        X = np.column_stack([g.x for _, g, _ in members]) if g0.A.size else np.zeros((0, N))
        u = np.array([g.u for _, g, _ in members])
        off = np.vstack([g.offset for _, g, _ in members])
        R = np.vstack([i.r for _, _, i in members])
        U = None if architecture == "ffcli" else np.vstack([i.u_ff for _, _, i in members])
        out.append(_Inputs([k for k, _, _ in members], R, U, g0.A, g0.B, g0.C, g0.D, X, u, off))
    return out


def _input_map(A: np.ndarray, b: np.ndarray, L: int) -> np.ndarray:
    return input_to_state_map(StateSpace(A, b[:, None], np.zeros((1, A.shape[0])), 0.0), L)


def _cases(model: Any, inp: _Inputs, bands: list[Band], max_window: int) -> tuple[np.ndarray, np.ndarray]:
    """``(ks, ok)`` for every case of ``inp`` on one plant; cases with ``ok`` False go to the scalar route.

    ``model`` is :func:`~optseek.simulation.loop_model`'s ``(realization, T, PS)`` of the plant.
    """
    m, t_tf, ps_tf = model
    R, U = inp.R, inp.U
    N, L = R.shape
    ks, ok = np.full(N, -1), np.zeros(N, dtype=bool)
    n = m.A.shape[0]
    Y = np.atleast_2d(filter_tf(t_tf[0], t_tf[1], R))  # route B
    Er = _input_map(m.A, m.B[:, 0], L)
    x_end = Er @ R.T  # route A: the plant's state at L ...
    x_prev = Er[:, 1:] @ R[:, :-1].T
    last = m.D[0] * R[:, -1]
    if U is not None:
        Y = Y + np.atleast_2d(filter_tf(ps_tf[0], ps_tf[1], U))
        Eu = _input_map(m.A, m.B[:, 1], L)
        x_end = x_end + Eu @ U.T
        x_prev = x_prev + Eu[:, 1:] @ U[:, :-1].T
        last = last + m.D[1] * U[:, -1]
    y_last = m.C @ x_prev + last  # ... and its output at L - 1
    scale = np.maximum(1.0, np.max(np.abs(R), axis=1))
    moved = np.abs(R) > CHANGE_ATOL
    if U is not None:
        scale = np.maximum(scale, np.max(np.abs(U), axis=1))
        moved |= np.abs(U) > CHANGE_ATOL
    usable = (np.abs(y_last - Y[:, -1]) <= ROUTE_RTOL * scale) & moved.any(axis=1)
    first = np.argmax(moved, axis=1)
    # After the window: generator and plant as one autonomous system driven by constants.
    ng = inp.A.shape[0]
    A = np.block([[inp.A, np.zeros((ng, n))], [m.B @ inp.C, m.A]])
    Cc = np.concatenate([m.D @ inp.C, m.C])
    w = np.outer(inp.u, inp.D) + inp.offset  # (N, 2): the constant part of [r; u_ff] after the window
    F_u = fixed_point(A, np.concatenate([inp.B, np.zeros(n)]))
    F_w = np.column_stack([fixed_point(A, np.concatenate([np.zeros(ng), m.B[:, c]])) for c in range(2)])
    X_ss = np.outer(F_u, inp.u) + F_w @ w.T
    e = np.vstack([inp.X, x_end]) - X_ss
    y_ss = Cc @ X_ss + w @ m.D
    lo_e = np.array([bd.target - bd.below for bd in bands])
    hi_e = np.array([bd.target + bd.above for bd in bands])
    width = hi_e - lo_e
    margin = np.minimum(y_ss - lo_e, hi_e - y_ss)
    try:
        # As in simulate: the certificate may look far past the window; the settle sample may not.
        fits, h, _, rows = tail_horizons(A, Cc, e, margin)
    except OptseekError:
        return ks, ok
    usable &= fits
    cases = np.nonzero(usable)[0]
    if cases.size == 0:
        return ks, ok
    J = int(h[cases].max())
    dev = (rows[:J] @ e[:, cases]).T
    dev[np.arange(J)[None, :] >= h[cases][:, None]] = 0.0  # past each case's horizon the bound holds
    y = np.hstack([Y[cases], y_ss[cases][:, None] + dev])
    lo, hi = lo_e[cases][:, None], hi_e[cases][:, None]
    graze = np.min(np.minimum(np.abs(y - lo), np.abs(y - hi)), axis=1) <= GRAZE_RTOL * width[cases]
    out = (y < lo - BAND_ATOL) | (y > hi + BAND_ATOL)
    settle = np.where(out.any(axis=1), y.shape[1] - np.argmax(out[:, ::-1], axis=1), 0)
    fine = ~graze & (settle >= first[cases]) & (settle < max_window)
    ks[cases[fine]] = settle[fine] - first[cases[fine]]
    ok[cases[fine]] = True
    return ks, ok


def evaluate(
    plants: Sequence[Any],
    inverses: Sequence[Inverse],
    trajectories: Sequence[Trajectory],
    *,
    band: Band | float | None = None,
    architecture: str = "ffcli",
    max_window: int | None = None,
) -> BatchResult:
    """The settle time of every inverse on every trajectory and every plant.

    Each inverse is evaluated on every plant as it was designed (a nominal
    design on perturbed plants is the point of a population study); the
    settle metric is that of :func:`optseek.simulate` (Section II-A).

    Parameters
    ----------
    plants : sequence of System or Loop
        Closed loops ``H_CL`` the inputs are run on (FFCLI), or
        :class:`~optseek.loops.Loop` objects, whose plant is the perturbed
        member inside the loop (required for FFPI/FFMPI).
    inverses : sequence of Inverse
        Designs (of any model): of ``H_CL`` for FFCLI, of the plant for FFPI/FFMPI;
        ``sequence_input`` wraps a given ``r``.
    trajectories : sequence of Trajectory
        Desired outputs (e.g. ``bang_bang(d)`` for a range of ``d``).
    band : Band or float, optional
        Settle band; +/-5 % of each trajectory's final value by default.
    architecture : {"ffcli", "ffpi", "ffmpi"}
        Feedforward architecture (Section III).
    max_window : int
        Longest window for proving a tail.

    Returns
    -------
    BatchResult
    """
    t0 = time.perf_counter()
    max_window = get("simulation.max_window") if max_window is None else max_window
    if isinstance(plants, (System, Loop)) or not isinstance(plants, Sequence):
        raise InverseError("plants must be a sequence of closed loops or Loops (e.g. [H] or a population)")
    if architecture not in ARCHITECTURES:
        raise InverseError(f"unknown architecture {architecture!r}; choose one of {', '.join(ARCHITECTURES)}")
    if not all(isinstance(i, Inverse) for i in inverses):
        raise InverseError("inverses must be optseek Inverse objects (e.g. optseek.inverses.zpetc(H))")
    if not trajectories or not all(isinstance(t, Trajectory) for t in trajectories):
        raise TrajectoryError("trajectories must be a non-empty sequence of Trajectory objects")
    if architecture != "ffcli" and not all(isinstance(p, Loop) for p in plants):
        raise InverseError(f"{architecture.upper()} needs Loop plants (plant and compensator), not closed loops alone")
    targets = [
        p if isinstance(p, Loop) else as_system(p).require_stable("closed loop in a batch evaluation") for p in plants
    ]
    dts = sorted({t.dt for t in targets})
    if len(dts) > 1:
        # One BatchResult has one dt: ts of plants with another sample time would be wrong.
        raise InverseError(f"all plants must share one sample time, got {dts}; evaluate each sample time separately")
    models = [loop_model(t, architecture)[:3] for t in targets]
    bands = [Band.coerce(band, step=t.final) if not isinstance(band, Band) else band for t in trajectories]
    P, NI, T = len(targets), len(inverses), len(trajectories)
    ks = np.full((P, NI, T), -1)
    peak = np.full((P, NI, T), np.nan)
    fb = np.zeros((P, NI, T), dtype=bool)
    reasons: dict[tuple[int, int, int], str] = {}
    for j, inv in enumerate(inverses):
        fast = np.zeros((P, T), dtype=bool)
        for inp in _inputs(inv, trajectories, architecture):
            sub = [bands[k] for k in inp.cases]
            peaks = np.max(np.abs(inp.R), axis=1)
            for i, model in enumerate(models):
                kk, ok = _cases(model, inp, sub, max_window)
                for c in np.nonzero(ok)[0]:
                    k = inp.cases[c]
                    ks[i, j, k], peak[i, j, k], fast[i, k] = kk[c], peaks[c], True
        for i, target in enumerate(targets):
            for k in range(T):
                if fast[i, k]:
                    continue
                fb[i, j, k] = True
                try:
                    res = simulate(
                        target,
                        inv,
                        trajectories[k],
                        band=bands[k],
                        architecture=architecture,
                        max_window=max_window,
                        allow_mismatch=True,
                    )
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
        targets[0].dt if targets else 0.0,
        time.perf_counter() - t0,
    )
