"""``ilc``: model-free norm-optimal iterative learning control with a settle-aware weight.

The accepted design's seeks, averaged (the safeguard's repeats included: ``n`` seeks carry
``sigma / sqrt(n)``), measure its error ``e_j = y_ref - mean(y_j)`` (``y_ref`` the step).  The next
input solves
the QP, on the nominal lifted model ``G_0`` (the ``window x horizon`` Toeplitz matrix of the
nominal closed loop's impulse response),

``min_D ||W^1/2 (e_j - G_0 D)||^2 + s ||D||^2 + rho ||r_j + D - r_ss||^2``,  ``|r_j + D| <= r_max``,

``r_{j+1} = r_j + D`` (free for ``horizon`` samples, then ``r_ss``), solved as bounded least
squares (``scipy.optimize.lsq_linear``).  ``W`` is settle-aware: weight ``EPS_WEIGHT`` before the
target sample ``k_t`` (the transient is free), 1 from it, and ``1 + EMPHASIS`` where the average
left the band after ``k_t``.  ``k_t`` starts at the starting design's measured settle and is
set one sample below what each accepted update reaches; a rejected update raises it by one.

**When it converges** (:func:`contraction`): on a drive with lifted model ``G``, the
unconstrained update is ``r_{j+1} = T r_j + c`` with ``T = I - Q^-1 (G_0^T W G + rho I)``,
``Q = G_0^T W G_0 + (s + rho) I``.  For a fixed ``W`` the unconstrained iteration converges iff
the spectral radius of ``T`` is below 1 (:func:`spectral_radius`).  The constrained update is the
``Q``-norm projection of the unconstrained one onto the box, which does not expand ``Q``-norm
distances, so it is a contraction, and converges to one input from any start, whenever
``||Q^1/2 T Q^-1/2||_2 < 1`` (:func:`contraction`, sufficient).  For ``G = G_0`` both hold; on
``stw`` with a loop gain ``k`` times the model's the norm exceeds 1 from about ``k = 1.5`` and
the spectral radius from about ``k = 2`` (1.9 there: the learning overshoots and diverges),
``tests/adapt/test_ilc.py`` brute-forces both.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.optimize as so

from ..errors import InputError
from ..lti import filter_tf
from ..systems import System
from .cost import UpdateCost
from .feedforward import Feedforward, InputSequence
from .laws import AdaptContext, AdaptLaw, SeekRecord, register_law
from .safeguard import Spread, noise_level, score

__all__ = [
    "EMPHASIS",
    "EPS_WEIGHT",
    "IlcLaw",
    "contraction",
    "design_spread",
    "lifted",
    "settle_weight",
    "spectral_radius",
]

#: Weight of the samples before the target (free transient; positive so that ``Q`` is definite).
EPS_WEIGHT = 1e-3
#: Extra weight where the last seek left the band after the target.
EMPHASIS = 4.0
#: Default ``s``: the step penalty (it also averages the noise over iterations).
STEP_PENALTY = 0.05
#: The step penalty is at least ``NOISE_PENALTY (sigma / half-width)^2`` (``sigma`` the noise estimate).
NOISE_PENALTY = 16.0
#: The ILC learns the first ``max(LEARNED_MIN, LEARNED_FACTOR * k_start)`` input samples (at most the horizon).
LEARNED_MIN = 16
LEARNED_FACTOR = 3
#: Default ``rho``: the pull of ``r`` towards ``r_ss``.
REST_PENALTY = 1e-4


def design_spread(history: Sequence[SeekRecord]) -> Spread:
    """The seeks' scatter about their own design's mean (:class:`~.safeguard.Spread`): the noise, from repeats.

    Parameters
    ----------
    history : sequence of SeekRecord
        The seeks.

    Returns
    -------
    Spread
        No degrees of freedom until some design has been sought twice.
    """
    groups: dict[int, list[np.ndarray]] = {}
    for h in history:
        groups.setdefault(id(h.ff), []).append(h.y)
    out = Spread()
    for ys in groups.values():
        if len(ys) > 1:
            Y = np.asarray(ys, float)
            out = out + Spread(float(np.sum((Y - Y.mean(axis=0)) ** 2)), (len(ys) - 1) * Y.shape[1])
    return out


def lifted(system: System, window: int, horizon: int) -> np.ndarray:
    """The lifted model: ``y = G r`` on ``window`` samples for ``r`` free on ``horizon`` samples.

    Parameters
    ----------
    system : System
        The closed loop.
    window, horizon : int
        Output and input samples.

    Returns
    -------
    ndarray
        ``window x horizon`` lower-triangular Toeplitz matrix of the impulse response.
    """
    imp = np.zeros(window)
    imp[0] = 1.0
    h = filter_tf(system.num, system.den, imp)
    return sla.toeplitz(h, np.zeros(horizon))


def settle_weight(e: np.ndarray, k_target: int, half_width: float) -> np.ndarray:
    """The settle-aware weight: ``EPS_WEIGHT`` before ``k_target``, 1 after, ``1 + EMPHASIS`` outside the band.

    Parameters
    ----------
    e : ndarray
        The last seek's error.
    k_target : int
        The target sample.
    half_width : float
        The band's half-width.

    Returns
    -------
    ndarray
    """
    w = np.full(e.size, EPS_WEIGHT)
    w[k_target:] = 1.0
    w[k_target:] += EMPHASIS * (np.abs(e[k_target:]) > half_width)
    return w


def _update_matrix(G0: np.ndarray, G: np.ndarray, w: np.ndarray, s: float, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """``T`` of the unconstrained update ``r <- T r + c`` and the Cholesky factor of its ``Q``."""
    M = G0.shape[1]
    Q = G0.T @ (w[:, None] * G0) + (s + rho) * np.eye(M)
    A = G0.T @ (w[:, None] * G) + rho * np.eye(M)
    return np.eye(M) - np.linalg.solve(Q, A), np.linalg.cholesky(Q)


def contraction(
    G0: np.ndarray, G: np.ndarray, w: np.ndarray, *, s: float = STEP_PENALTY, rho: float = REST_PENALTY
) -> float:
    """``||Q^1/2 T Q^-1/2||_2`` of the ILC update on a drive with lifted model ``G`` (< 1: it converges).

    Sufficient for the constrained update too (the box projection is non-expansive in the
    ``Q``-norm); :func:`spectral_radius` decides the unconstrained iteration.

    Parameters
    ----------
    G0, G : ndarray
        The nominal and the drive's lifted models (:func:`lifted`).
    w : ndarray
        The diagonal of ``W``.
    s, rho : float
        The step and rest penalties.

    Returns
    -------
    float
    """
    T, L = _update_matrix(G0, G, w, s, rho)
    # Q = L L^T: ||L^T T L^-T||_2 is T's norm in the Q-norm.
    M = L.T @ T @ sla.solve_triangular(L.T, np.eye(L.shape[0]), lower=False)
    return float(np.linalg.norm(M, 2))


def spectral_radius(
    G0: np.ndarray, G: np.ndarray, w: np.ndarray, *, s: float = STEP_PENALTY, rho: float = REST_PENALTY
) -> float:
    """The spectral radius of ``T``: the unconstrained ILC converges iff it is below 1.

    Parameters
    ----------
    G0, G : ndarray
        The nominal and the drive's lifted models (:func:`lifted`).
    w : ndarray
        The diagonal of ``W``.
    s, rho : float
        The step and rest penalties.

    Returns
    -------
    float
    """
    T, _ = _update_matrix(G0, G, w, s, rho)
    return float(np.max(np.abs(np.linalg.eigvals(T))))


class IlcLaw(AdaptLaw):
    """Norm-optimal ILC on the nominal lifted model, with the settle-aware weight (see the module).

    Parameters
    ----------
    ctx : AdaptContext
        What the law knows (the nominal model; no population needed).
    s, rho : float
        The step and rest penalties.
    """

    name = "ilc"

    def __init__(self, ctx: AdaptContext, *, s: float = STEP_PENALTY, rho: float = REST_PENALTY) -> None:
        super().__init__(ctx)
        for what, v in (("s", s), ("rho", rho)):
            if not np.isfinite(v) or v < 0:
                raise InputError(f"the ILC's {what} must be a non-negative number, got {v!r}")
        if s + rho <= 0:
            raise InputError("the ILC needs s + rho > 0 (the update's Hessian must be definite)")
        self.s, self.rho = float(s), float(rho)
        self.s_eff = self.s
        self.learned: int | None = None
        H = ctx.problem.system
        self.r_ss = 1.0 / H.dc_gain * ctx.band.target
        self.G0 = lifted(H, ctx.window, self._inputs())
        self.k_target: int | None = None
        self.targets: list[int] = []
        self._accepted: Feedforward | None = None

    def propose(self, history: Sequence[SeekRecord], accepted: Feedforward) -> Feedforward | None:
        """One norm-optimal step from the accepted design's seeks, averaged (repeats are data too)."""
        band = self.ctx.band
        last = next(h for h in reversed(history) if h.accepted)
        ys = np.array([h.y for h in history if h.ff is last.ff])
        sigma = noise_level([h.y for h in history if not h.repeat], band, design_spread(history))
        # The average of n seeks carries sigma / sqrt(n): the error learned is that much cleaner.
        noise = sigma / float(np.sqrt(len(ys)))
        mean = ys.mean(axis=0)
        seen = replace(last, y=mean, score=score(mean, band, noise))
        if self.k_target is None:
            self.k_target = max(1, seen.score - 1)
        elif accepted is not self._accepted and seen.score <= self.k_target:
            # The drive allowed a new design: ask one sample more than it reached.
            self.k_target = max(1, seen.score - 1)
        self._accepted = accepted
        self.targets.append(self.k_target)
        e = band.target - mean
        half = min(band.below, band.above)
        # The noise's share of the error decides the step penalty: learning the noise into r is
        # what makes an ILC drift at high noise, so the penalty grows with (noise / half-width)^2.
        self.s_eff = max(self.s, NOISE_PENALTY * (noise / half) ** 2)
        # The emphasis marks the samples outside the band tightened by the margin by more than the
        # noise explains (2 sigma of the average): room for the noise, and no chasing of it.
        return self._step(seen, e, settle_weight(e, self.k_target, (1.0 - self.ctx.band_margin) * half + 2.0 * noise))

    def _step(self, last: SeekRecord, e: np.ndarray, w: np.ndarray) -> Feedforward | None:
        """The bounded least-squares step on the first learned samples; the input after them is kept."""
        if self.learned is None:
            # Learn where the settle is decided: a few times the starting design's settle. Samples
            # further out would only learn the noise of the resting tail into r (a slow drift).
            self.learned = int(min(self.ctx.horizon, max(LEARNED_MIN, LEARNED_FACTOR * last.score)))
        M = self.learned
        full = last.r
        rm = np.inf if self.ctx.r_max is None else self.ctx.r_max
        out = np.flatnonzero(np.abs(full) > rm)
        if out.size:  # the kept input leaves the box (the nominal start may): learn up to there
            M = int(min(self.ctx.horizon, max(M, out[-1] + 1)))
        r = full[:M]
        sw = np.sqrt(w)
        G0 = self.G0[:, :M]
        A = np.vstack([sw[:, None] * G0, np.sqrt(self.s_eff) * np.eye(M), np.sqrt(self.rho) * np.eye(M)])
        b = np.concatenate([sw * e, np.zeros(M), -np.sqrt(self.rho) * (r - self.r_ss)])
        lo, hi = -rm - r, rm - r
        if np.any(lo > 0) or np.any(hi < 0):  # the last input broke the box: start from its projection
            r = np.clip(r, -rm, rm)
            lo, hi = -rm - r, rm - r
        sol = so.lsq_linear(A, b, bounds=(lo, hi), method="bvls" if np.isfinite(rm) else "trf", lsq_solver="exact")
        # Past the horizon nothing is learned; a sample there outside the box is clipped to it.
        return InputSequence(np.concatenate([r + sol.x, np.clip(full[M:], -rm, rm)]), self.r_ss)

    def _inputs(self) -> int:
        """Columns of the lifted model: the free input samples."""
        return self.ctx.horizon

    def rejected(self, ff: Feedforward) -> None:
        """Back off: the target goes up one sample."""
        if self.k_target is not None:
            self.k_target += 1

    def info(self) -> dict[str, Any]:
        """The target sample at each update."""
        return {"k_target_by_update": list(self.targets)}

    def update_cost(self) -> UpdateCost:
        """One step on ``m`` learned samples of an ``N``-sample seek (``m = M`` before the first step).

        As written: the weighted lifted model (``N m``) and the least-squares normal equations
        (``(N + 2 m) m^2``).  Firmware with the weight fixed: ``D = L e``, one ``m x N`` gain times
        the seek's error, keeping the gain, the error and the ``m`` inputs.
        """
        N, m = self.ctx.window, self.learned or self.ctx.horizon
        return UpdateCost(self.name, N * m + (N + 2 * m) * m * m, m * N, m * N + N + m)


register_law(IlcLaw)
