"""A slow mode beside the kernel estimate's taps: the tail of a drive far from the model.

A drive with an unmodelled lag near the loop's crossover (an open-loop pole of 0.6 or 0.65 on STW)
moves one closed-loop pair close to the unit circle (radius 0.984 or 0.993): its deviation from the
nominal loop rings for hundreds of samples, past the estimate's taps and past the seek's window.
Truncated, that ring is read as noise: the noise estimate grows twentyfold, the band margin with it,
and the redesign stalls far from the drive's optimum (issue 42).

The deviation is then modelled as the taps ``d`` under their kernel prior *plus* one second-order
mode ``(c_1 z^-1 + c_2 z^-2) / A(z)``, ``A(z) = 1 - 2 a cos(w) z^-1 + a^2 z^-2``: ``c`` enters
linearly, with a flat prior (a fixed effect, profiled out by generalised least squares inside the
marginal likelihood), and the pole pair ``a e^(+-jw)`` is chosen by the marginal likelihood (Nelder-Mead
from the pair an AR(2) fit to the taps' last half suggests).  The mode extrapolates past the window,
so a settle proved on the estimated loop is proved over the ring the seeks could not show.

The tail is kept only when it raises the marginal log-likelihood by more than :data:`TAIL_EVIDENCE`
(four more parameters at a BIC's price), and it is sought only when the taps have not decayed by
their end (:func:`truncated`): on a drive the taps describe, no step pays for it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize as so
import scipy.signal as ss

__all__ = [
    "TAIL_EVIDENCE",
    "TAIL_RADIUS",
    "TAIL_WARM_SHRINK",
    "TailFit",
    "mode_den",
    "profile_fixed",
    "regressors",
    "search_pole",
    "tail_posterior",
    "tail_start",
    "truncated",
]

#: Log-likelihood gain per sample-decade the tail must bring to be kept, as a BIC: ``(k / 2) log N`` for
#: ``k = 4`` more parameters (two gains, a radius and an angle); this constant is the ``k / 2``.
TAIL_EVIDENCE = 2.0
#: Radii the mode's pole may take: slower than anything the taps describe, inside the unit circle.
TAIL_RADIUS = (0.8, 0.9995)
#: Fraction of the taps, at their end, whose size says the deviation has not decayed (:func:`truncated`).
TAIL_SHARE = 0.25
#: ``truncated`` holds when the last taps' root mean square exceeds this many posterior standard
#: deviations (a decayed deviation leaves its last taps within their spread of zero).
TAIL_SIGNIFICANCE = 3.0
#: Nelder-Mead over ``(log(1 - a), w)``: each point one decay search of the kernel's likelihood.
TAIL_NM = {"maxiter": 60, "xatol": 1e-3, "fatol": 1e-3}
#: A warm start's simplex is this many times smaller (:func:`search_pole`): the pair moved by 3e-4 in
#: radius and 2e-3 rad between the steps of the far STW drives.
TAIL_WARM_SHRINK = 10.0


def mode_den(radius: float, angle: float) -> np.ndarray:
    """``A(z) = 1 - 2 a cos(w) z^-1 + a^2 z^-2``, the mode's denominator (descending powers, monic).

    Parameters
    ----------
    radius : float
        The poles' radius ``a``.
    angle : float
        Their angle ``w`` in radians per sample (0 for a real double pole).

    Returns
    -------
    ndarray
        ``[1, -2 a cos(w), a^2]``.
    """
    return np.array([1.0, -2.0 * radius * np.cos(angle), radius * radius])


def regressors(den: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``[z^-1 / A(z) r, z^-2 / A(z) r]``: the mode's response to ``r`` is these times its gains ``c``.

    Parameters
    ----------
    den : ndarray
        The mode's denominator ``A(z)`` (:func:`mode_den`).
    r : ndarray
        A seek's loop input, ``N`` samples.

    Returns
    -------
    ndarray
        ``N x 2``.
    """
    first = ss.lfilter([0.0, 1.0], den, np.asarray(r, dtype=float))
    return np.column_stack([first, np.concatenate([[0.0], first[:-1]])])


def profile_fixed(
    g: np.ndarray, ev: np.ndarray, cb: np.ndarray, cp: np.ndarray, PP: np.ndarray, pz: np.ndarray
) -> np.ndarray:
    """What profiling the mode's gains out subtracts from ``z'z - gamma sum cb^2 / (1 + gamma ev)``, per ratio.

    For the ratio ``gamma`` (rows of ``g``), the residual's quadratic form minimised over ``c`` is
    ``q(gamma) - h' A^-1 h`` with ``A = Psi'Psi - gamma cp' W cp``, ``h = Psi'z - gamma cp' W cb`` and
    ``W = diag(1 / (1 + gamma ev))`` (the Woodbury form of ``(I + gamma Phi K Phi')^-1``): the
    generalised least-squares fit of the mode, in the kernel's eigenbasis.

    Parameters
    ----------
    g : ndarray
        Ratios ``gamma``, shape ``(G, 1)``.
    ev, cb : ndarray
        The eigenvalues of ``L' G L`` and the coordinates of ``L' b`` in its eigenbasis.
    cp : ndarray
        The coordinates of ``L' Phi' Psi`` (``n x 2``).
    PP, pz : ndarray
        ``Psi' Psi`` and ``Psi' z``.

    Returns
    -------
    ndarray
        ``h' A^-1 h``, shape ``(G,)``.
    """
    w = g / (1.0 + g * ev)  # (G, n)
    A = PP[None] - np.einsum("gi,ij,ik->gjk", w, cp, cp)
    h = pz[None] - np.einsum("gi,ij,i->gj", w, cp, cb)
    return np.einsum("gj,gj->g", h, np.linalg.solve(A, h[..., None])[..., 0])


def tail_posterior(
    LV: np.ndarray, ev: np.ndarray, cb: np.ndarray, cp: np.ndarray, PP: np.ndarray, pz: np.ndarray,
    lam: float, sigma2: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The joint posterior of the taps and the mode's gains: means and covariance in ``(d, c)``.

    In the rotated coordinates ``v = V' L^-1 d`` the precision (times ``sigma^2``) is
    ``[[D, cp], [cp', Psi'Psi]]`` with ``D = diag(ev + sigma^2 / lambda)``; its Schur complement
    ``S = Psi'Psi - cp' D^-1 cp`` gives ``c = S^-1 (Psi'z - cp' D^-1 cb)`` and ``v = D^-1 (cb - cp c)``.

    Parameters
    ----------
    LV : ndarray
        ``L V``: the kernel's square root times the eigenvectors of ``L' G L`` (``n x n``).
    ev, cb, cp : ndarray
        The eigenvalues of ``L' G L`` and the coordinates of ``L' b`` and ``L' Phi' Psi`` in its eigenbasis.
    PP, pz : ndarray
        ``Psi' Psi`` and ``Psi' z``.
    lam, sigma2 : float
        The kernel's scale ``lambda`` and the noise variance ``sigma^2``.

    Returns
    -------
    tuple of ndarray
        ``(d, c, covariance)``, the covariance ``(n + 2) x (n + 2)`` over ``(d, c)``.
    """
    D = ev + sigma2 / lam
    Dcp = cp / D[:, None]
    S = PP - cp.T @ Dcp
    c = np.linalg.solve(S, pz - Dcp.T @ cb)
    v = (cb - cp @ c) / D
    Scc = sigma2 * np.linalg.solve((S + S.T) / 2, np.eye(2))  # 2 x 2: the gains' covariance
    Cvc = -Dcp @ Scc
    Cvv = sigma2 * np.diag(1.0 / D) + Dcp @ Scc @ Dcp.T
    n = LV.shape[0]
    cov = np.empty((n + 2, n + 2))
    cov[:n, :n] = LV @ Cvv @ LV.T
    cov[:n, n:] = LV @ Cvc
    cov[n:, :n] = cov[:n, n:].T
    cov[n:, n:] = Scc
    return LV @ v, c, (cov + cov.T) / 2


def truncated(deviation: np.ndarray, std: np.ndarray) -> bool:
    """Whether the taps have not decayed by their end: the last :data:`TAIL_SHARE` well outside their spread.

    Parameters
    ----------
    deviation, std : ndarray
        An estimate's taps and their posterior standard deviations.

    Returns
    -------
    bool
    """
    k = max(2, round(TAIL_SHARE * deviation.size))
    size = float(np.sqrt(np.mean(deviation[-k:] ** 2)))
    spread = float(np.sqrt(np.mean(std[-k:] ** 2)))
    return size > TAIL_SIGNIFICANCE * spread


def tail_start(deviation: np.ndarray) -> tuple[float, float]:
    """A pole pair to start from: an AR(2) fit to the taps' last half, clipped to :data:`TAIL_RADIUS`.

    Parameters
    ----------
    deviation : ndarray
        The taps.

    Returns
    -------
    tuple of float
        ``(radius, angle)``; a real pair's angle is 0.
    """
    half = deviation[deviation.size // 2 :]
    X = np.column_stack([half[1:-1], half[:-2]])
    coef, *_ = np.linalg.lstsq(X, half[2:], rcond=None)
    roots = np.roots([1.0, -coef[0], -coef[1]])
    p = roots[int(np.argmax(np.abs(roots)))]
    radius = float(np.clip(abs(p), *TAIL_RADIUS))
    return radius, float(abs(np.angle(p)))


@dataclass(frozen=True)
class TailFit:
    """The best pole pair the marginal likelihood found, and its value.

    Attributes
    ----------
    radius, angle : float
        The pair ``radius e^(+-j angle)``.
    value : float
        ``-log p(z)`` there.
    evaluations : int
        Likelihoods evaluated (each a decay search).
    """

    radius: float
    angle: float
    value: float
    evaluations: int


def search_pole(
    objective: Callable[[np.ndarray], float], radius: float, angle: float, *, warm: bool = False
) -> TailFit:
    """Nelder-Mead over ``(log(1 - radius), angle)`` from a start, the radius kept in :data:`TAIL_RADIUS`.

    Parameters
    ----------
    objective : callable
        ``-log p(z)`` of a mode denominator (:func:`mode_den`).
    radius, angle : float
        The start.
    warm : bool
        The start is the last step's pair (one more seek moves it little): a simplex
        :data:`TAIL_WARM_SHRINK` times smaller than the one about an AR(2) start.

    Returns
    -------
    TailFit
    """
    lo, hi = np.log1p(-TAIL_RADIUS[1]), np.log1p(-TAIL_RADIUS[0])
    count = [0]

    def f(x: np.ndarray) -> float:
        count[0] += 1
        a = -float(np.expm1(np.clip(x[0], lo, hi)))
        return objective(mode_den(a, float(np.clip(x[1], 0.0, np.pi))))

    x0 = np.array([np.log1p(-radius), angle])
    opt = so.minimize(
        f,
        x0,
        method="Nelder-Mead",
        options={**TAIL_NM, "initial_simplex": _simplex(x0, TAIL_WARM_SHRINK if warm else 1.0)},
    )
    a = -float(np.expm1(np.clip(opt.x[0], lo, hi)))
    return TailFit(a, float(np.clip(opt.x[1], 0.0, np.pi)), float(opt.fun), count[0])


def _simplex(x0: np.ndarray, shrink: float) -> np.ndarray:
    """A start simplex a factor 1.5 in ``1 - radius`` and 0.05 rad wide (the AR(2) start is that close), shrunk."""
    return np.array([x0, x0 + np.array([np.log(1.5) / shrink, 0.0]), x0 + np.array([0.0, 0.05 / shrink])])
