"""Small numerical kernels for discrete SISO LTI systems.

Polynomials are numpy arrays of coefficients in *descending* powers of ``z``
(the convention of numpy, scipy and python-control).  Two simulation routes
live here on purpose, so that every settle time can be computed twice:

* :func:`simulate_ss` -- state-space recursion in a balanced realization;
* :func:`filter_tf` -- direct-form transfer-function filtering
  (:func:`scipy.signal.lfilter`) on the polynomial coefficients.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.signal as sig

__all__ = [
    "DLYAP_DIRECT_MAX",
    "StateSpace",
    "balance",
    "dlyap",
    "filter_tf",
    "fixed_point",
    "input_to_state_map",
    "poly_from_roots",
    "poly_trim",
    "realize",
    "reverse_poly",
    "simulate_ss",
    "steady_state",
]

#: Leading coefficients smaller than this (relative to the largest) are zeros.
POLY_TRIM_RTOL = 1e-13


def poly_trim(c: np.ndarray, rtol: float = POLY_TRIM_RTOL) -> np.ndarray:
    """Strip negligible leading coefficients of a polynomial.

    Parameters
    ----------
    c : ndarray
        Coefficients, descending powers.
    rtol : float
        Leading coefficients below ``rtol * max |c|`` are dropped.

    Returns
    -------
    ndarray
        The trimmed coefficients (at least one).
    """
    c = np.atleast_1d(np.asarray(c, dtype=float))
    if c.size == 0:
        return np.zeros(1)
    scale = np.max(np.abs(c))
    if scale == 0.0:
        return np.zeros(1)
    nz = np.nonzero(np.abs(c) > rtol * scale)[0]
    return c[nz[0] :].copy()


def poly_from_roots(roots: np.ndarray) -> np.ndarray:
    """Monic real polynomial with the given (conjugate-closed) roots.

    Parameters
    ----------
    roots : ndarray
        Real or conjugate-paired roots.

    Returns
    -------
    ndarray
        Real coefficients, descending powers.
    """
    if len(roots) == 0:
        return np.ones(1)
    return np.real(np.poly(roots))


def reverse_poly(c: np.ndarray) -> np.ndarray:
    """Coefficients of ``z^m c(1/z)``: the zeros reflected about the unit circle.

    Parameters
    ----------
    c : ndarray
        Coefficients, descending powers.

    Returns
    -------
    ndarray
        The reversed coefficients.
    """
    return np.asarray(c, dtype=float)[::-1].copy()


@dataclass(frozen=True, eq=False)
class StateSpace:
    """A discrete SISO realization ``x+ = A x + B u``, ``y = C x + D u``.

    Attributes
    ----------
    A, B, C : ndarray
        The state matrix, the input and the output vectors.
    D : float
        The feedthrough.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: float

    @property
    def order(self) -> int:
        """Number of states."""
        return self.A.shape[0]


def realize(num: np.ndarray, den: np.ndarray, *, balanced: bool = True) -> StateSpace:
    """A state-space realization of ``num/den``.

    The controllable canonical form from :func:`scipy.signal.tf2ss` is badly
    conditioned for NMP and high-order systems, so a stable system is
    transformed to balanced coordinates (its Gramians equal and diagonal)
    whenever ``balanced`` is true and the realization is minimal.

    Parameters
    ----------
    num, den : ndarray
        A proper transfer function, descending powers of ``z``.
    balanced : bool
        Balance it (stable systems); else the observable canonical form.

    Returns
    -------
    StateSpace
        A realization of the same transfer function.
    """
    num = poly_trim(num)
    den = poly_trim(den)
    if len(den) == 1:
        return StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), float(num[-1] / den[0]))
    A, B, C, D = sig.tf2ss(num, den)
    ss = StateSpace(A, B, C, float(D[0, 0]))
    if balanced and np.all(np.abs(np.linalg.eigvals(A)) < 1.0):
        ss = balance(ss)
    return ss


#: Up to this order :func:`dlyap` solves the vectorized equation directly (as scipy's "direct" method
#: does below 10 states, without its input validation: half the time of a cold realization on STW).
DLYAP_DIRECT_MAX = 9


def dlyap(A: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """The solution ``X`` of ``A X A' - X + Q = 0`` (``A`` stable).

    Parameters
    ----------
    A, Q : ndarray
        ``n x n``.

    Returns
    -------
    ndarray
        ``X`` (symmetric when ``Q`` is).
    """
    n = A.shape[0]
    if n > DLYAP_DIRECT_MAX:
        return sla.solve_discrete_lyapunov(A, Q)
    # vec(A X A') = (A kron A) vec(X) in row-major order: (I - A kron A) vec(X) = vec(Q)
    return np.linalg.solve(np.eye(n * n) - np.kron(A, A), Q.ravel()).reshape(n, n)


def balance(ss: StateSpace) -> StateSpace:
    """Balanced realization of a stable, minimal system (square-root method).

    Returns ``ss`` unchanged when a Gramian is numerically singular (a
    non-minimal realization), rather than dividing by a vanishing singular value.

    Parameters
    ----------
    ss : StateSpace
        A stable, minimal realization.

    Returns
    -------
    StateSpace
        Equal controllability and observability Gramians (well scaled for NMP inversion).
    """
    A, B, C = ss.A, ss.B, ss.C
    Wc = dlyap(A, B @ B.T)
    Wo = dlyap(A.T, C.T @ C)
    try:
        Lc = np.linalg.cholesky((Wc + Wc.T) / 2)
        Lo = np.linalg.cholesky((Wo + Wo.T) / 2)
    except np.linalg.LinAlgError:
        return ss
    U, s, Vt = np.linalg.svd(Lo.T @ Lc)
    if s[-1] <= 1e-14 * s[0]:
        return ss
    sq = np.sqrt(s)
    T = Lc @ Vt.T / sq  # columns scaled by s^-1/2
    Tinv = (U.T @ Lo.T) / sq[:, None]
    return StateSpace(Tinv @ A @ T, Tinv @ B, C @ T, ss.D)


def simulate_ss(ss: StateSpace, u: np.ndarray, x0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Route A: run the state recursion; return the output and the final state.

    Parameters
    ----------
    ss : StateSpace
        The realization.
    u : ndarray
        The input samples.
    x0 : ndarray, optional
        The initial state (default rest at 0).

    Returns
    -------
    tuple of ndarray
        The outputs and the state after the last sample.
    """
    u = np.asarray(u, dtype=float)
    n = ss.order
    x = np.zeros(n) if x0 is None else np.array(x0, dtype=float)
    drive = np.outer(u, ss.B[:, 0])
    X = np.empty((u.size, n))
    A = ss.A
    for k in range(u.size):
        X[k] = x
        x = A @ x + drive[k]
    return X @ ss.C[0] + ss.D * u, x


def filter_tf(num: np.ndarray, den: np.ndarray, u: np.ndarray, *, initial_input: float = 0.0) -> np.ndarray:
    """Route B: transfer-function filtering of ``u`` by ``num/den``.

    ``initial_input`` starts the filter in the steady state of a constant
    input of that value held since ``k = -inf``.

    Parameters
    ----------
    num, den : ndarray
        The filter, descending powers of ``z``.
    u : ndarray
        The input samples.
    initial_input : float
        The constant input before ``u`` (the filter starts at rest for it).

    Returns
    -------
    ndarray
        The output, one sample per input sample.
    """
    num = poly_trim(num)
    den = poly_trim(den)
    # lfilter works in powers of z^-1: pad num to den's length (relative degree).
    b = np.concatenate([np.zeros(len(den) - len(num)), num])
    a = den
    if initial_input == 0.0 or max(len(a), len(b)) == 1:
        return sig.lfilter(b, a, u)
    zi = sig.lfilter_zi(b, a) * initial_input
    y, _ = sig.lfilter(b, a, u, zi=zi)
    return y


def fixed_point(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rest state ``x = A x + b``, i.e. ``(I - A)^-1 b`` by a solve (``A`` without a pole at 1).

    Parameters
    ----------
    A : ndarray
        The state matrix.
    b : ndarray
        The constant forcing.

    Returns
    -------
    ndarray
        The rest state.
    """
    n = A.shape[0]
    return np.linalg.solve(np.eye(n) - A, b) if n else np.zeros(0)


def steady_state(ss: StateSpace, u: float) -> np.ndarray:
    """State of a stable system held at the constant input ``u``.

    Parameters
    ----------
    ss : StateSpace
        A stable realization.
    u : float
        The constant input.

    Returns
    -------
    ndarray
        ``(I - A)^-1 B u``.
    """
    return fixed_point(ss.A, ss.B[:, 0] * u)


def input_to_state_map(ss: StateSpace, ell: int) -> np.ndarray:
    """``L_r = [A^(l-1) b, ..., A b, b]`` of eq. (46): ``x(l) = L_r r(0 .. l-1)`` from rest.

    Parameters
    ----------
    ss : StateSpace
        The realization.
    ell : int
        The transfer length ``l``.

    Returns
    -------
    ndarray
        ``n x l``.
    """
    # Doubling: [b, Ab, ..., A^(j-1) b] and A^j give the next j columns in one product (log2 l steps).
    K = ss.B[:, :1].astype(float)
    P = ss.A
    while K.shape[1] < ell:
        K = np.hstack([K, P @ K])
        P = P @ P
    return K[:, :ell][:, ::-1]
