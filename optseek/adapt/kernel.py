"""A drive's own response from its seeks, without a parametric model: kernel-based identification.

The estimate behind the ``"kernel"`` law (:mod:`optseek.adapt.kernel_law`).

The drive's output to a loop input ``r`` is ``y = H_0 r + d * r + e``: the nominal closed loop
``H_0`` (filtered exactly, so its long lightly damped response is not truncated), plus the
convolution of ``r`` with an unknown deviation ``d`` of ``n`` taps, plus white noise of variance
``sigma^2``.  The deviation has the Gaussian prior ``d ~ N(0, lambda K(beta))`` of a *stable spline*
kernel (Pillonetto and De Nicolao 2010; Chen, Ohlsson and Ljung 2012):

* ``"tc"`` (tuned/correlated): ``K_ij = beta^max(i, j)``;
* ``"dc"`` (diagonal/correlated): ``K_ij = beta^((i + j) / 2) rho^|i - j|``;

both smooth and exponentially stable in the mean square, with ``beta`` the decay per sample.  The
hyperparameters ``(lambda, beta[, rho], sigma^2)`` maximise the marginal likelihood of the seeks
(empirical Bayes: ``lambda`` and ``sigma^2`` profiled out in the eigenbasis of ``L' G L``, one
eigendecomposition per decay tried; Chen and Ljung 2013 give the same reduction), and the
posterior of ``d`` is Gaussian: its mean is the estimate and its
covariance the uncertainty a redesign sizes its band margin from.

With ``Phi`` the stacked Toeplitz matrices of the seeks' inputs (``N x n``), ``z = y - H_0 r`` and
``K = L L'``, everything is computed in ``n`` dimensions (``N`` may be thousands of samples):

* ``-2 log p(z) = N log 2 pi + (N - n) log sigma^2 + log det(sigma^2 I + lambda L' G L)
  + (z'z - lambda b' L (sigma^2 I + lambda L' G L)^-1 L' b) / sigma^2``, with ``G = Phi' Phi`` and
  ``b = Phi' z`` (the matrix determinant and inversion lemmas);
* ``E[d | z] = lambda L (sigma^2 I + lambda L' G L)^-1 L' b`` and
  ``Cov[d | z] = sigma^2 lambda L (sigma^2 I + lambda L' G L)^-1 L'``.

References
----------
G. Pillonetto, G. De Nicolao, "A new kernel-based approach for linear system identification",
Automatica 46(1), 81-93, 2010.
T. Chen, H. Ohlsson, L. Ljung, "On the estimation of transfer functions, regularizations and
Gaussian processes - Revisited", Automatica 48(8), 1525-1535, 2012.
G. Pillonetto, F. Dinuzzo, T. Chen, G. De Nicolao, L. Ljung, "Kernel methods in system
identification, machine learning and function estimation: a survey", Automatica 50(3), 657-682, 2014.
T. Chen, L. Ljung, "Implementation of algorithms for tuning parameters in regularized least squares
problems in system identification", Automatica 49(7), 2213-2220, 2013.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.optimize as so

from ..checks import is_int, is_real
from ..errors import InputError
from ..lti import filter_tf
from ..results import Result
from ..systems import System
from .kernel_likelihood import _profile_ratio
from .kernel_prior import KERNELS, _factor, _tc_scale, kernel_matrix
from .tail import regressors, tail_posterior

__all__ = [
    "KERNELS",
    "MAX_TAPS",
    "ResponseEstimate",
    "check_options",
    "check_start",
    "estimate_response",
    "kernel_matrix",
]

#: Most taps an estimate may have (its ``n x n`` matrices are factored at every likelihood step).
MAX_TAPS = 1000
#: Bounds of the decay ``beta`` (and of ``rho``) searched by the marginal likelihood.
DECAY_BOUNDS = (0.5, 0.9999)
#: ``sigma^2`` is at least ``exp(-2 HYPER_LOG_RANGE)`` times the data's mean square: noise-free data
#: would otherwise send it to 0 and the likelihood to infinity.
HYPER_LOG_RANGE = 40.0
#: The ``"dc"`` kernel's search over ``(log(1 - beta), atanh rho)`` (Nelder-Mead), each point one
#: ``n x n`` eigendecomposition (``lambda`` and ``sigma^2`` are profiled out).
NM_OPTIONS = {"maxiter": 200, "xatol": 1e-3, "fatol": 1e-6}
#: Points of the ``"tc"`` kernel's cold search over ``log(1 - beta)`` before Brent refines it.
DECAY_GRID = 9
#: Half-width, in ``log(1 - beta)``, of the warm search around the last estimate's decay (``1 - beta``
#: within a factor 1.35 of the last: a seek or two move it by a few percent).
WARM_BRACKET = 0.3
#: The warm search's first step in ``log(1 - beta)``: the last decay and its two neighbours this far
#: away, one parabola through the three (a seek moves the decay by a few percent).
WARM_STEP = 0.1
#: Brent's tolerance on ``log(1 - beta)`` (a 1 % change of ``1 - beta``: the posterior moves far less than its spread).
DECAY_OPTIONS = {"xatol": 1e-2}


def check_options(taps: object, kernel: object) -> None:
    """Refuse a deviation length outside ``1 .. MAX_TAPS`` or a kernel not in :data:`KERNELS`.

    Parameters
    ----------
    taps, kernel : object
        As :func:`estimate_response` takes them.

    Raises
    ------
    InputError
        Naming the option and what it may be.
    """
    if kernel not in KERNELS:
        raise InputError(f"kernel must be one of {', '.join(KERNELS)}, got {kernel!r}")
    if not is_int(taps) or not 1 <= int(taps) <= MAX_TAPS:  # type: ignore[call-overload]
        raise InputError(f"taps must be an integer in 1 .. {MAX_TAPS}, got {taps!r}")


@dataclass(frozen=True, eq=False)
class ResponseEstimate(Result):
    """The posterior of a drive's deviation from its nominal impulse response.

    Attributes
    ----------
    nominal : System
        The prior mean ``H_0``.
    deviation : ndarray
        ``E[d | seeks]``, ``taps`` samples.
    covariance : ndarray
        ``Cov[d | seeks]``.
    kernel : str
        ``"tc"`` or ``"dc"``.
    hyper : dict
        ``lambda``, ``beta`` (and ``rho``), and ``sigma`` (the noise's standard deviation).
    log_likelihood : float
        The marginal log-likelihood at ``hyper``.
    samples : int
        The seeks' samples it used.
    evaluations : int
        Eigendecompositions the hyperparameter search made (its cost: about ``9 n^3`` multiply-adds each).
    tail_den, tail_gain : ndarray or None
        With a slow mode beside the taps (:mod:`optseek.adapt.tail`): its denominator ``A(z)`` and gains
        ``c``; the deviation is then ``sum_j d_j z^-j + (c_1 z^-1 + c_2 z^-2) / A(z)``.
    joint_covariance : ndarray or None
        With a mode: the posterior covariance over ``(d, c)``; ``covariance`` is its taps' block.
    """

    nominal: System
    deviation: np.ndarray
    covariance: np.ndarray
    kernel: str
    hyper: dict[str, float]
    log_likelihood: float
    samples: int
    evaluations: int = 0
    tail_den: np.ndarray | None = None
    tail_gain: np.ndarray | None = None
    joint_covariance: np.ndarray | None = None
    _exclude = frozenset({"nominal", "covariance", "joint_covariance"})
    std: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "std", np.sqrt(np.maximum(np.diag(self.covariance), 0.0)))

    @property
    def taps(self) -> int:
        """The deviation's length."""
        return int(self.deviation.size)

    def predict(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The predicted output to ``r`` and its standard deviation (the deviation's uncertainty, not the noise).

        Parameters
        ----------
        r : ndarray
            A loop input from rest.

        Returns
        -------
        tuple of ndarray
            ``(mean, std)``, one sample per sample of ``r``.
        """
        r = np.asarray(r, dtype=float)
        Phi = _toeplitz(r, self.taps)
        mean = filter_tf(self.nominal.num, self.nominal.den, r) + Phi @ self.deviation
        if self.tail_den is not None and self.tail_gain is not None and self.joint_covariance is not None:
            Psi = regressors(self.tail_den, r)
            mean = mean + Psi @ self.tail_gain
            Phi, C = np.hstack([Phi, Psi]), self.joint_covariance
        else:
            C = self.covariance
        var = np.sum((Phi @ C) * Phi, axis=1)  # diag(Phi C Phi'), by BLAS
        return mean, np.sqrt(np.maximum(var, 0.0))


def _toeplitz(r: np.ndarray, taps: int) -> np.ndarray:
    """``Phi[k, j] = r[k - j]`` (zero for ``k < j``): ``Phi d`` is the convolution of ``r`` with ``d``."""
    col = np.asarray(r, dtype=float)
    return sla.toeplitz(col, np.zeros(taps))


#: An input's fixed products for :func:`estimate_response`, keyed by ``(taps, r.tobytes())``.
Products = dict[tuple[int, bytes], tuple[np.ndarray, np.ndarray, np.ndarray]]


def _products(nominal: System, r: np.ndarray, taps: int, cache: Products | None) -> tuple[np.ndarray, ...]:
    """``(Phi, Phi' Phi, H_0 r)`` for input ``r``, from ``cache`` when it holds them."""
    key = (taps, r.tobytes())
    if cache is not None and key in cache:
        return cache[key]
    Phi = _toeplitz(r, taps)
    out = (Phi, Phi.T @ Phi, filter_tf(nominal.num, nominal.den, r))
    if cache is not None:
        cache[key] = out
    return out


def _parabola_step(f: Callable[[float], float], t0: float, lo: float, hi: float) -> float | None:
    """The warm decay search's common case: ``f`` at ``t0`` and ``t0 +- WARM_STEP``, one parabola, its vertex.

    When ``t0`` is the lowest of the three, the minimum lies within ``WARM_STEP`` of it and the
    parabola's vertex (within half a step) is the estimate, kept if ``f`` there is no higher than at
    ``t0``: four likelihood evaluations where Brent's bracket search spent six or seven.  ``None``
    when the minimum has moved beyond the step (or the step leaves ``[lo, hi]``): the caller searches.
    """
    h = WARM_STEP
    if not (lo <= t0 - h and t0 + h <= hi):
        return None
    f0, f1, f2 = f(t0 - h), f(t0), f(t0 + h)
    if not (np.isfinite(f0) and np.isfinite(f1) and np.isfinite(f2) and f1 <= min(f0, f2)):
        return None
    curv = f0 - 2.0 * f1 + f2
    if curv <= 0.0:  # flat to rounding: t0 is as good as any
        return t0
    t = t0 + 0.5 * h * (f0 - f2) / curv
    return t if f(t) <= f1 else t0


def check_start(start: Any) -> None:
    """A warm start for :func:`estimate_response`: ``None`` or a last estimate's ``hyper``.

    Parameters
    ----------
    start : dict or None
        ``beta`` in ``(0, 1)`` and, if given, ``rho`` in ``(-1, 1)``, ``lambda`` and ``sigma`` non-negative.

    Raises
    ------
    InputError
        For anything else (a start outside the search's domain would steer it silently).
    """
    if start is None:
        return
    if not isinstance(start, dict) or "beta" not in start:
        raise InputError(f"start must be a last estimate's hyper (a dict with beta), got {start!r}")
    limits = {"beta": (0.0, 1.0), "rho": (-1.0, 1.0), "lambda": (0.0, np.inf), "sigma": (0.0, np.inf)}
    for key, v in start.items():
        if key not in limits:
            raise InputError(f"start has an unknown key {key!r}; a hyper holds {', '.join(limits)}")
        lo, hi = limits[key]
        ok = is_real(v) and bool(np.isfinite(v))
        # the decay and correlation lie strictly inside their intervals; a scale may be 0
        if not ok or not (lo < float(v) < hi if key in ("beta", "rho") else float(v) >= lo):
            raise InputError(f"start[{key!r}] must be a finite number in ({lo:g}, {hi:g}), got {v!r}")


def estimate_response(
    nominal: System,
    seeks: Sequence[tuple[Any, ...]],
    *,
    taps: int = 100,
    kernel: str = "tc",
    start: dict[str, float] | None = None,
    cache: Products | None = None,
    tail: np.ndarray | None = None,
) -> ResponseEstimate:
    """The posterior of the drive's deviation from ``nominal``, hyperparameters by marginal likelihood.

    Parameters
    ----------
    nominal : System
        The prior mean (the nominal closed loop, from ``r`` to ``y``).
    seeks : sequence of (r, y) or (r, y, n)
        Each seek's loop input and measured output, from rest, of equal lengths; with ``n``, ``y``
        is the mean of ``n`` seeks of that input (it weighs as ``n`` seeks: ``optseek.adapt.laws.grouped``).
    taps : int
        The deviation's length (at most :data:`MAX_TAPS`).
    kernel : {"tc", "dc"}
        The prior's kernel.
    start : dict, optional
        A last estimate's ``hyper``: the decay is searched near its ``beta`` (and ``rho``) only, a
        warm start (an adapting drive's response changes little between seeks).
    cache : dict, optional
        The caller's store of each input's fixed products (its Toeplitz matrix, their Gram matrix,
        the nominal response), kept across calls with the same ``nominal`` and ``taps``: a design
        sought again costs ``O(N taps)``, not ``O(N taps^2)``.
    tail : ndarray, optional
        A slow mode's denominator ``A(z)`` (:func:`~optseek.adapt.tail.mode_den`): the deviation is then
        the taps plus ``(c_1 z^-1 + c_2 z^-2) / A(z)``, its gains ``c`` a fixed effect profiled out of the
        likelihood (:mod:`optseek.adapt.tail`).

    Returns
    -------
    ResponseEstimate

    Raises
    ------
    InputError
        For no seeks, mismatched lengths, non-finite samples, or ``taps`` out of range.
    """
    check_options(taps, kernel)
    check_start(start)
    if not seeks:
        raise InputError("give at least one seek (r, y) to estimate the response from")
    n = int(taps)
    G = np.zeros((n, n))
    b = np.zeros(n)
    zz, N = 0.0, 0
    P, PP, pz = np.zeros((n, 2)), np.zeros((2, 2)), np.zeros(2)  # the mode's products, with a tail
    for seek in seeks:
        r, y = np.asarray(seek[0], dtype=float).ravel(), np.asarray(seek[1], dtype=float).ravel()
        count = seek[2] if len(seek) > 2 else 1
        if r.size != y.size or not (np.all(np.isfinite(r)) and np.all(np.isfinite(y))):
            raise InputError("each seek needs finite r and y of the same length")
        if not is_int(count) or count < 1:
            raise InputError(f"a seek's count (the seeks its y averages) must be a positive integer, got {count!r}")
        Phi, gram, h0r = _products(nominal, r, n, cache)
        z = y - h0r
        # The mean of `count` seeks weighs as `count` seeks (its noise is sigma / sqrt(count)).
        G += count * gram
        b += count * (Phi.T @ z)
        zz += count * float(z @ z)
        N += z.size
        if tail is not None:
            Psi = regressors(tail, r)
            P += count * (Phi.T @ Psi)
            PP += count * (Psi.T @ Psi)
            pz += count * (Psi.T @ z)
    if N <= n:
        raise InputError(f"{N} samples cannot estimate {n} taps: give more or longer seeks, or fewer taps")

    s2 = max(zz / N, 1e-300)
    # noise-free data would send sigma^2 to 0; and data equal to the nominal response (zz = 0) would send
    # the floor itself below the smallest normal float, to 0, and the likelihood's log to -inf
    floor = max(s2 * float(np.exp(-2.0 * HYPER_LOG_RANGE)), float(np.finfo(float).tiny))

    seen: dict[tuple[float, float], tuple[np.ndarray, ...]] = {}
    if kernel == "tc":  # L' G L and L' b from U' G U and U' b (see _tc_scale), formed once
        GU, bU, PU = np.cumsum(np.cumsum(G, axis=0), axis=1), np.cumsum(b), np.cumsum(P, axis=0)

    def decompose(beta: float, rho: float) -> tuple[np.ndarray, ...]:
        """``(ev, V, V' L' b, V' L' P)`` for this decay (the last only with a tail)."""
        if (beta, rho) not in seen:  # the search's best point is decomposed again for the posterior
            if kernel == "tc":
                s = _tc_scale(n, beta)
                LGL, Lb, LP = GU * np.outer(s, s), s * bU, s[:, None] * PU
            else:
                L = _factor(kernel, n, beta, rho)
                LGL, Lb, LP = L.T @ G @ L, L.T @ b, L.T @ P
            ev, V = np.linalg.eigh(LGL)
            seen[beta, rho] = (np.maximum(ev, 0.0), V, V.T @ Lb, V.T @ LP)
        return seen[beta, rho]

    def fixed(c: np.ndarray, cp: np.ndarray) -> tuple[np.ndarray, ...] | None:
        return None if tail is None else (c, cp, PP, pz)

    def profile(beta: float, rho: float) -> float:
        """``-log p(z)`` maximised over ``lambda`` and ``sigma^2`` for this ``beta`` (and ``rho``)."""
        try:
            ev, _, c, cp = decompose(beta, rho)
        except np.linalg.LinAlgError:
            return float("inf")
        return _profile_ratio(ev, c**2, zz, N, floor, fixed(c, cp))[0]

    lo, hi = np.log1p(-DECAY_BOUNDS[1]), np.log1p(-DECAY_BOUNDS[0])  # t = log(1 - beta)
    t_start = None if start is None else float(np.log1p(-np.clip(start.get("beta", 0.9), *DECAY_BOUNDS)))
    if kernel == "tc":
        if t_start is None:  # a coarse grid, then Brent between the best point's neighbours
            grid = np.linspace(lo, hi, DECAY_GRID)
            vals = [profile(-float(np.expm1(t)), 0.0) for t in grid]
            k = int(np.argmin(vals))
            bracket = (grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)])
        else:  # warm: the last estimate's neighbourhood
            bracket = (max(lo, t_start - WARM_BRACKET), min(hi, t_start + WARM_BRACKET))

        def at(t: float) -> float:
            return profile(-float(np.expm1(t)), 0.0)

        def search(bracket: tuple[float, float]) -> float:
            opt = so.minimize_scalar(at, bounds=bracket, method="bounded", options=DECAY_OPTIONS)
            return float(opt.x)

        t_warm = None if t_start is None else _parabola_step(at, t_start, lo, hi)
        if t_warm is not None:
            t = t_warm
        else:
            t = search(bracket)
            edge = 2 * DECAY_OPTIONS["xatol"]
            if t_start is not None and min(t - bracket[0], bracket[1] - t) < edge and lo + edge < t < hi - edge:
                t = search((max(lo, t - 4 * WARM_BRACKET), min(hi, t + 4 * WARM_BRACKET)))  # moved further: wider
        beta, rho = -float(np.expm1(t)), 0.0
    else:
        x0 = np.array([np.log1p(-0.9) if t_start is None else t_start, 0.0 if start is None else start.get("rho", 0.0)])
        x0[1] = np.arctanh(np.clip(x0[1], -0.99, 0.99))

        def dc(x: np.ndarray) -> float:
            return profile(-float(np.expm1(np.clip(x[0], lo, hi))), float(np.tanh(np.clip(x[1], -10.0, 10.0))))

        opt = so.minimize(dc, x0, method="Nelder-Mead", options=NM_OPTIONS)
        beta, rho = -float(np.expm1(np.clip(opt.x[0], lo, hi))), float(np.tanh(np.clip(opt.x[1], -10.0, 10.0)))
    ev, V, c, cp = decompose(beta, rho)
    val, lam, sigma2 = _profile_ratio(ev, c**2, zz, N, floor, fixed(c, cp))
    LV = _factor(kernel, n, beta, rho) @ V
    joint = gain = None
    if tail is None:
        # In the eigenbasis: (sigma^2 I + lambda L' G L)^-1 = V diag(1 / (sigma^2 + lambda ev)) V'.
        w = 1.0 / (sigma2 + lam * ev)
        mean = lam * (LV @ (w * c))
        cov = sigma2 * lam * ((LV * w) @ LV.T)
    else:
        mean, gain, joint = tail_posterior(LV, ev, c, cp, PP, pz, lam, sigma2)
        cov = joint[:n, :n]
    hyper = {"lambda": lam, "beta": beta, "sigma": float(np.sqrt(sigma2))}
    if kernel == "dc":
        hyper["rho"] = rho
    return ResponseEstimate(
        nominal=nominal,
        deviation=mean,
        covariance=(cov + cov.T) / 2,
        kernel=kernel,
        hyper=hyper,
        log_likelihood=float(-val - 0.5 * N * np.log(2 * np.pi)),
        samples=N,
        evaluations=len(seen),
        tail_den=None if tail is None else np.asarray(tail, dtype=float),
        tail_gain=gain,
        joint_covariance=joint,
    )
