"""The rows of the settle programs written once for every backend and check: slew and condensed rows.

The input is ``r(0 .. M-1)`` with ``r(-1) = 0`` (rest before the seek) and
``r(M) = r_ss`` (held forever after), so there are ``M + 1`` increments
``dr(k) = r(k) - r(k-1)``, ``k = 0 .. M``.  As rows on ``r`` they are
``dr = D r + e`` with the offset ``e = r_ss`` in the last row only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ..lti import filter_tf, input_to_state_map

if TYPE_CHECKING:
    from .spec import ProgramSpec

__all__ = ["condensed_offsets", "condensed_rows", "increments", "slew_limits", "slew_matrix"]


def slew_matrix(M: int) -> sp.csc_matrix:
    """``D`` (``(M + 1) x M``, sparse): row ``k`` is ``r(k) - r(k-1)`` with ``r(-1) = 0``; the last is ``-r(M-1)``.

    Parameters
    ----------
    M : int
        The horizon.

    Returns
    -------
    scipy.sparse.csc_matrix
    """
    # Column j holds +1 at row j and -1 at row j + 1 (built directly: scipy's eye is slow for this).
    data = np.tile([1.0, -1.0], M)
    indices = (np.arange(M)[:, None] + np.array([0, 1])).ravel()
    return sp.csc_matrix((data, indices, 2 * np.arange(M + 1)), shape=(M + 1, M))


def slew_limits(M: int, slew_max: float, r_ss: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on ``D r`` that keep every increment, the final one to ``r_ss`` included, within ``slew_max``.

    Parameters
    ----------
    M : int
        The horizon.
    slew_max : float
        The bound on ``|r(k) - r(k-1)|``.
    r_ss : float
        The final value.

    Returns
    -------
    tuple of ndarray
        ``(lower, upper)`` on ``D r``.
    """
    lo, hi = np.full(M + 1, -slew_max), np.full(M + 1, slew_max)
    lo[M] -= r_ss  # dr(M) = r_ss - r(M-1) = (D r)_M + r_ss
    hi[M] -= r_ss
    return lo, hi


def increments(r: np.ndarray, r_ss: float) -> np.ndarray:
    """``dr(0 .. M)`` of an input ``r(0 .. M-1)`` that starts from rest and ends at ``r_ss``.

    Parameters
    ----------
    r : ndarray
        The free samples.
    r_ss : float
        The final value.

    Returns
    -------
    ndarray
        ``M + 1`` increments.
    """
    return np.diff(np.concatenate([[0.0], np.asarray(r, dtype=float), [r_ss]]))


def _toeplitz_rows(num: np.ndarray, den: np.ndarray, M: int, rows: int) -> np.ndarray:
    imp = np.zeros(rows)
    imp[0] = 1.0
    h = filter_tf(num, den, imp)
    # S[k, j] = h[k - j] (y = S r, rows x M): with z = (0 x (M - 1), h), S[k, j] = z[M - 1 + k - j], a
    # view with strides (+1, -1) from z[M - 1] that never leaves z, copied once (scipy's toeplitz is
    # the same construction behind more checks: half again the time at M = 100).
    z = np.concatenate([np.zeros(M - 1), h])
    step = z.strides[0]
    return np.lib.stride_tricks.as_strided(z[M - 1 :], shape=(rows, M), strides=(step, -step), writeable=False).copy()


def condensed_rows(spec: ProgramSpec) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray], np.ndarray]:
    """``(S_i, E_i, x_ss_i, D)``: the condensed constraint data, rebuilt from the transfer functions.

    For ``rest="hold"`` the band rows run to ``M + hold_window`` (``S_i`` has
    :attr:`~optseek.programs.spec.ProgramSpec.band_rows` rows, and the held input adds
    :func:`condensed_offsets`) and there are no rest rows (``E_i`` is ``0 x M``).

    Parameters
    ----------
    spec : ProgramSpec
        The program.

    Returns
    -------
    tuple
        Each plant's output map ``S_i`` and state map ``E_i`` over ``r(0 .. M-1)``, its rest state
        ``x_ss_i``, and the slew matrix ``D``.
    """
    M, nb = spec.horizon, spec.band_rows
    Ss = [_toeplitz_rows(p.num, p.den, M, nb) for p in spec.plants]
    if spec.rest == "hold":
        Es, xs = [np.zeros((0, M)) for _ in spec.plants], [np.zeros(0) for _ in spec.plants]
    else:
        Es, xs = [input_to_state_map(p.realization, M) for p in spec.plants], list(spec.x_ss)
    # slew_matrix(M), dense, built directly: zeros (pages the allocator maps lazily) and 2 M writes,
    # where eye(M + 1, M) - eye(M + 1, M, k=-1) touched 16 MB at M = 1000 (2.5 ms)
    D = np.zeros((M + 1, M))
    i = np.arange(M)
    D[i, i] = 1.0
    D[i + 1, i] = -1.0
    return Ss, Es, xs, D


def condensed_offsets(spec: ProgramSpec) -> list[np.ndarray]:
    """Each plant's band-row offsets ``c_i`` (``y_i = S_i r + c_i``), filtered from its transfer function.

    Zero before ``M``; after, the response to ``r_ss`` switched on at ``M`` (``"hold"`` only has such
    rows).  The sparse form computes the same offsets from the balanced realization
    (:attr:`~optseek.programs.spec.ProgramSpec.hold_offsets`): two routes.

    Parameters
    ----------
    spec : ProgramSpec
        The program.

    Returns
    -------
    list of ndarray
        ``band_rows`` values per plant.
    """
    M, nb = spec.horizon, spec.band_rows
    out = []
    for p in spec.plants:
        c = np.zeros(nb)
        if nb > M:
            c[M:] = filter_tf(p.num, p.den, np.full(nb - M, spec.r_ss))
        out.append(c)
    return out
