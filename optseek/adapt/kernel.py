"""A drive's own response from its seeks, without a parametric model: kernel-based identification.

Work in progress for issue 31: the estimate behind the ``"kernel"`` law (:mod:`optseek.adapt.kernel_law`).

The drive's output to a loop input ``r`` is ``y = H_0 r + d * r + e``: the nominal closed loop
``H_0`` (filtered exactly, so its long lightly damped response is not truncated), plus the
convolution of ``r`` with an unknown deviation ``d`` of ``n`` taps, plus white noise of variance
``sigma^2``.  The deviation has the Gaussian prior ``d ~ N(0, lambda K(beta))`` of a *stable spline*
kernel (Pillonetto and De Nicolao 2010; Chen, Ohlsson and Ljung 2012):

* ``"tc"`` (tuned/correlated): ``K_ij = beta^max(i, j)``;
* ``"dc"`` (diagonal/correlated): ``K_ij = beta^((i + j) / 2) rho^|i - j|``;

both smooth and exponentially stable in the mean square, with ``beta`` the decay per sample.  The
hyperparameters ``(lambda, beta[, rho], sigma^2)`` maximise the marginal likelihood of the seeks
(empirical Bayes), and the posterior of ``d`` is Gaussian: its mean is the estimate and its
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
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.optimize as so

from ..checks import is_int
from ..errors import InputError
from ..lti import filter_tf
from ..results import Result
from ..systems import System

__all__ = ["KERNELS", "MAX_TAPS", "ResponseEstimate", "check_options", "estimate_response", "kernel_matrix"]

#: The stable-spline kernels (see the module docstring).
KERNELS: tuple[str, ...] = ("tc", "dc")
#: Most taps an estimate may have (its ``n x n`` matrices are factored at every likelihood step).
MAX_TAPS = 1000
#: Relative jitter added to the kernel's diagonal before its Cholesky factor (the TC kernel's
#: smallest eigenvalues fall like ``beta^n``; the jitter is far below any posterior variance).
KERNEL_JITTER = 1e-10
#: Bounds of the decay ``beta`` (and of ``rho``) searched by the marginal likelihood.
DECAY_BOUNDS = (0.5, 0.9999)
#: Half-width of the hyperparameter search box in its unconstrained coordinates (log lambda and log sigma^2 around
#: the data's mean square; logits): noise-free data would otherwise send log sigma^2 to -infinity.
HYPER_LOG_RANGE = 40.0
#: The marginal likelihood's search (Nelder-Mead on the log/logit-transformed hyperparameters):
#: a few hundred evaluations of an ``n x n`` Cholesky factorization.
NM_OPTIONS = {"maxiter": 400, "xatol": 1e-4, "fatol": 1e-6}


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


def kernel_matrix(kind: str, taps: int, beta: float, rho: float = 0.0) -> np.ndarray:
    """The stable-spline kernel ``K`` on ``taps`` lags (see the module docstring).

    Parameters
    ----------
    kind : {"tc", "dc"}
        The kernel.
    taps : int
        Its size.
    beta : float
        The decay per sample, in ``(0, 1)``.
    rho : float
        ``"dc"`` only: the correlation between neighbouring lags, in ``(-1, 1)``.

    Returns
    -------
    ndarray
        ``taps x taps``, symmetric positive semidefinite.
    """
    if kind not in KERNELS:
        raise InputError(f"kernel must be one of {', '.join(KERNELS)}, got {kind!r}")
    i = np.arange(taps)
    if kind == "tc":
        return beta ** np.maximum.outer(i, i).astype(float)
    return beta ** (np.add.outer(i, i) / 2.0) * rho ** np.abs(np.subtract.outer(i, i)).astype(float)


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
    """

    nominal: System
    deviation: np.ndarray
    covariance: np.ndarray
    kernel: str
    hyper: dict[str, float]
    log_likelihood: float
    samples: int
    _exclude = frozenset({"nominal", "covariance"})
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
        var = np.einsum("ij,jk,ik->i", Phi, self.covariance, Phi)
        return mean, np.sqrt(np.maximum(var, 0.0))


def _toeplitz(r: np.ndarray, taps: int) -> np.ndarray:
    """``Phi[k, j] = r[k - j]`` (zero for ``k < j``): ``Phi d`` is the convolution of ``r`` with ``d``."""
    col = np.asarray(r, dtype=float)
    return sla.toeplitz(col, np.zeros(taps))


def _factor(kind: str, taps: int, beta: float, rho: float) -> np.ndarray:
    K = kernel_matrix(kind, taps, beta, rho)
    K[np.diag_indices(taps)] += KERNEL_JITTER * max(float(np.max(np.diag(K))), 1e-300)
    return np.linalg.cholesky(K)


def _neg_log_likelihood(
    lam: float, sigma2: float, L: np.ndarray, G: np.ndarray, b: np.ndarray, zz: float, N: int
) -> tuple[float, np.ndarray]:
    """``-log p(z)`` up to ``N log 2 pi / 2``, and the Cholesky factor of ``sigma^2 I + lambda L' G L``."""
    n = L.shape[0]
    S = sigma2 * np.eye(n) + lam * (L.T @ G @ L)
    C = np.linalg.cholesky((S + S.T) / 2)
    w = sla.solve_triangular(C, L.T @ b, lower=True)
    quad = (zz - lam * float(w @ w)) / sigma2
    logdet = (N - n) * np.log(sigma2) + 2.0 * float(np.sum(np.log(np.diag(C))))
    return 0.5 * (logdet + quad), C


def estimate_response(
    nominal: System,
    seeks: Sequence[tuple[np.ndarray, np.ndarray]],
    *,
    taps: int = 100,
    kernel: str = "tc",
) -> ResponseEstimate:
    """The posterior of the drive's deviation from ``nominal``, hyperparameters by marginal likelihood.

    Parameters
    ----------
    nominal : System
        The prior mean (the nominal closed loop, from ``r`` to ``y``).
    seeks : sequence of (r, y)
        Each seek's loop input and measured output, from rest, of equal lengths.
    taps : int
        The deviation's length (at most :data:`MAX_TAPS`).
    kernel : {"tc", "dc"}
        The prior's kernel.

    Returns
    -------
    ResponseEstimate

    Raises
    ------
    InputError
        For no seeks, mismatched lengths, non-finite samples, or ``taps`` out of range.
    """
    check_options(taps, kernel)
    if not seeks:
        raise InputError("give at least one seek (r, y) to estimate the response from")
    n = int(taps)
    G = np.zeros((n, n))
    b = np.zeros(n)
    zz, N = 0.0, 0
    for r, y in seeks:
        r, y = np.asarray(r, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
        if r.size != y.size or not (np.all(np.isfinite(r)) and np.all(np.isfinite(y))):
            raise InputError("each seek needs finite r and y of the same length")
        z = y - filter_tf(nominal.num, nominal.den, r)
        Phi = _toeplitz(r, n)
        G += Phi.T @ Phi
        b += Phi.T @ z
        zz += float(z @ z)
        N += z.size
    if N <= n:
        raise InputError(f"{N} samples cannot estimate {n} taps: give more or longer seeks, or fewer taps")

    s2 = max(zz / N, 1e-300)
    # The search's box: noise-free data would walk log sigma^2 to -inf (and an exp to overflow).
    box = np.array([HYPER_LOG_RANGE, HYPER_LOG_RANGE, HYPER_LOG_RANGE, HYPER_LOG_RANGE])
    centre = np.array([np.log(s2), np.log(s2), 0.0, 0.0])

    def unpack(theta: np.ndarray) -> tuple[float, float, float, float]:
        theta = np.clip(theta, centre[: theta.size] - box[: theta.size], centre[: theta.size] + box[: theta.size])
        lam, sigma2 = float(np.exp(theta[0])), float(np.exp(theta[1]))
        lo, hi = DECAY_BOUNDS
        beta = lo + (hi - lo) / (1.0 + float(np.exp(-theta[2])))
        rho = float(np.tanh(theta[3])) if kernel == "dc" else 0.0  # (theta has 3 entries for "tc")
        return lam, sigma2, beta, rho

    def objective(theta: np.ndarray) -> float:
        lam, sigma2, beta, rho = unpack(theta)
        try:
            L = _factor(kernel, n, beta, rho)
            val, _ = _neg_log_likelihood(lam, sigma2, L, G, b, zz, N)
        except np.linalg.LinAlgError:
            return float("inf")
        return val if np.isfinite(val) else float("inf")

    starts = [np.array([np.log(s2), np.log(s2 / 10.0), 1.0, 0.0]), np.array([np.log(s2 * 10.0), np.log(s2), 3.0, 0.0])]
    best = None
    for x0 in starts:  # (log lambda, log sigma^2, logit beta[, atanh rho]): two starts, the better kept
        res = so.minimize(objective, x0 if kernel == "dc" else x0[:3], method="Nelder-Mead", options=NM_OPTIONS)
        if best is None or res.fun < best.fun:
            best = res
    assert best is not None
    lam, sigma2, beta, rho = unpack(best.x)
    L = _factor(kernel, n, beta, rho)
    val, C = _neg_log_likelihood(lam, sigma2, L, G, b, zz, N)
    # E[d] = lam L S^-1 L' b, Cov = sigma^2 lam L S^-1 L' (S = C C')
    W = sla.solve_triangular(C, L.T, lower=True)  # C^-1 L'
    mean = lam * (W.T @ (W @ b))
    cov = sigma2 * lam * (W.T @ W)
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
    )
