"""Exact NMP inversion, Methods 1-5 of Fig. 12 (paper Section V-A, eqs. 22-36).

The exact inverse ``H^-1 = A_CL / (z^p B_mCL B_n)`` (eq. 22) is split by
partial fractions into a causal stable part ``H_s`` (poles at the roots of
``z^p B_mCL``) and an unstable part ``H_u = V / B_n``.  Filtering ``y_d`` by
``H_s`` forward in time and by ``H_u`` *backward* in time (its left-sided
inverse Z-transform) gives the bounded noncausal input of eq. (36) without
ever forming a growing signal:

* for ``k >= 1`` it equals the right-sided term ``U1 / (z^p B_mCL D)``;
* for ``k <= 0`` it is the left-sided sequence of ``U2 / B_n``, whose value
  at ``k = 0`` is the constant ``gamma = U2(0) / B_n(0)`` of eqs. (30), (35).

The methods differ only in how much of the left-sided part they keep and
whether the loop state is preloaded.

The gamma convention
--------------------
``gamma`` is the loop input at ``k0 = 0``, one sample before the first
``y_d``-driven input.  ``gamma="own_sample"`` applies it as its own sample, so
the settle clock starts there (eq. 30 read literally); ``gamma="folded"``
folds it into the preloaded state: Method 2 transfers the loop to the state
*after* that sample, and Method 5 (no physical preload) drops it, which makes
Method 5 identical to Method 4 with ``k0 = 0`` as the paper states.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Literal

import numpy as np

from ..checks import is_int
from ..errors import InverseError, UnboundedInputWarning
from ..lti import StateSpace, filter_tf, input_to_state_map, realize, simulate_ss, steady_state
from ..signals import LoopInput, stack_generators
from ..systems import System, as_system
from ..trajectories import Trajectory
from .base import FilterInverse, Inverse, Route, filter_from_bn_inverse

__all__ = [
    "DEFAULT_GAMMA",
    "TRUNCATION_RTOL",
    "Gamma",
    "PreloadedInverse",
    "exact",
    "preact_infinite",
    "preact_truncated",
    "state_transfer",
    "x0_zero",
]

Gamma = Literal["own_sample", "folded"]
#: The convention used unless the caller picks one (see the module docstring).
DEFAULT_GAMMA: Gamma = "own_sample"
#: Method 3 keeps left-sided samples down to this fraction of the largest one.
TRUNCATION_RTOL = 1e-15
#: Residual tolerance of the exact polynomial division in the H_s / H_u split.
SPLIT_RTOL = 1e-9
#: NMP zeros closer than this (relative) count as repeated.
REPEATED_ZERO_RTOL = 1e-6


def exact(system: System, *, warn: bool = True) -> FilterInverse:
    """Method 1: the causal exact inverse of eq. (22), ``kp = p``.

    With NMP zeros the inverse has unstable poles and ``r`` grows without
    bound while ``y`` tracks ``y_d`` delayed by ``p`` (eq. 23); an
    :class:`~optseek.errors.UnboundedInputWarning` says so unless
    ``warn=False``.

    Parameters
    ----------
    system : System
        The system to invert (``H_CL`` for FFCLI, the plant for FFPI/FFMPI).
    warn : bool
        Warn (UnboundedInputWarning) when ``r`` grows without bound.

    Returns
    -------
    FilterInverse
        ``H_CL^-1 z^-p``, unbounded (``bounded`` False) with NMP zeros.

    Examples
    --------
    >>> import optseek
    >>> H = optseek.load_problem("stw").system
    >>> optseek.inverses.exact(H, warn=False).kp
    2
    """
    system = as_system(system)
    f = system.factor()
    num, den, _, _ = filter_from_bn_inverse(f, [1.0], f.bn, f.p)
    # B_n cancels exactly in eq. (23): y/y_d = z^-p.
    tn, td = np.ones(1), np.concatenate([[1.0], np.zeros(f.p)])
    bounded = f.mn == 0
    if not bounded and warn:
        warnings.warn(
            f"the exact inverse of {system.name or 'this system'} has unstable poles "
            f"{np.round(f.nmp_zeros, 4).tolist()}: r grows without bound (Method 1); use a bounded method "
            "such as x0_zero or zero_order for a real seek",
            UnboundedInputWarning,
            stacklevel=2,
        )
    return FilterInverse(
        name="exact",
        method=1,
        system=system,
        num=num,
        den=den,
        kp=f.p,
        order=len(den) - 1,
        bounded=bounded,
        track_num=tn,
        track_den=td,
    )


def _check_gamma(gamma: str) -> Gamma:
    if gamma not in ("own_sample", "folded"):
        raise InverseError(f"gamma must be 'own_sample' or 'folded', got {gamma!r}")
    return gamma  # type: ignore[return-value]


@dataclass(frozen=True, eq=False)
class PreloadedInverse(Inverse):
    """Methods 2-5: the exact inverse with a preload strategy.

    ``k0`` is the number of left-sided samples kept (``None``: all of them,
    Method 3); ``preload`` transfers the loop state to the required
    ``x(k0)`` in ``n`` samples (Method 2).

    Attributes
    ----------
    k0 : int or None
        Preactuation samples (None: infinite).
    preload : ndarray
        The inputs before the exact inverse takes over.
    gamma : str
        The reading of eqs. (30)/(35).

    The other attributes are :class:`~optseek.inverses.Inverse`'s.
    """

    k0: int | None = 0
    preload: bool = False
    gamma: Gamma = DEFAULT_GAMMA

    # -- the H_s / H_u split ------------------------------------------------
    @cached_property
    def _split(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        f = self.system.factor()
        zeta = f.nmp_zeros
        zpb = np.polymul(np.concatenate([[1.0], np.zeros(f.p)]), f.bm_with_gain)  # z^p B_mCL
        if f.mn == 0:
            return f.a, zpb, np.zeros(1), np.ones(1)
        if f.mn > 1:
            gaps = np.abs(zeta[:, None] - zeta[None, :])
            np.fill_diagonal(gaps, np.inf)
            if np.min(gaps) <= REPEATED_ZERO_RTOL * np.max(np.abs(zeta)):
                raise InverseError(
                    "repeated NMP zeros: the partial-fraction split of the exact inverse needs distinct zeros; "
                    "perturb the model or use an approximate inverse (zpetc, zmetc, taylor, zero_order)"
                )
        dbn = np.polyder(f.bn)
        res = np.polyval(f.a, zeta) / (np.polyval(zpb, zeta) * np.polyval(dbn, zeta))
        v = np.zeros(f.mn, dtype=complex)
        for i in range(f.mn):
            v = v + res[i] * np.poly(np.delete(zeta, i))
        if np.max(np.abs(v.imag)) > 1e-9 * max(1.0, np.max(np.abs(v.real))):
            raise InverseError("the NMP zeros are not closed under conjugation; the model must have real coefficients")
        V = v.real
        vz = np.polymul(V, zpb)
        P = np.polysub(f.a, vz)
        # P = w B_n exactly.  Divide in ascending powers (reversed coefficients): B_n reversed has its
        # roots at 1/zeta, inside the unit circle, where synthetic division is stable; in descending
        # powers the rounding would grow like |zeta|^k.
        q, _ = np.polydiv(P[::-1], f.bn[::-1])
        w = q[::-1]
        resid: np.ndarray = np.polysub(P, np.polymul(w, f.bn))
        scale = max(float(np.max(np.abs(f.a))), float(np.max(np.abs(vz))))
        if np.max(np.abs(resid)) > SPLIT_RTOL * scale:
            raise InverseError(
                "the partial-fraction split of the exact inverse lost accuracy (NMP zeros too clustered)"
            )
        return w, zpb, V, f.bn

    @cached_property
    def stable_part(self) -> StateSpace:
        """Realization of ``H_s`` (causal, stable)."""
        w, zpb, _, _ = self._split
        return realize(w, zpb, balanced=True)

    @cached_property
    def _anticausal(self) -> tuple[np.ndarray, np.ndarray]:
        # H_u(z) = V/B_n run backward in time is G(w) = H_u(1/w): reversed polynomials.
        _, _, V, bn = self._split
        return np.concatenate([V[::-1], [0.0]]), bn[::-1]

    @cached_property
    def _anticausal_realization(self) -> StateSpace:
        return realize(*self._anticausal, balanced=True)

    @cached_property
    def _left_length(self) -> int:
        f = self.system.factor()
        if f.mn == 0:
            return 0
        rho = 1.0 / float(np.min(np.abs(f.nmp_zeros)))
        return int(np.ceil(np.log(TRUNCATION_RTOL) / np.log(rho))) + 1

    @property
    def hu_dc(self) -> float:
        """``H_u(1)``: the anticausal part's output for a constant input."""
        _, _, V, bn = self._split
        return float(np.polyval(V, 1.0) / np.polyval(bn, 1.0))

    # -- signals --------------------------------------------------------------
    def _parts(self, yd: Trajectory, length: int, route: Route) -> Any:
        """Causal part on ``[0, length)`` and anticausal part on ``[-L+1, length)``."""
        K = max(yd.last_change, 1)
        top = max(length, K)
        lo = -self._left_length + 1
        u = yd.padded(top)
        w, zpb, _, _ = self._split
        gnum, gden = self._anticausal
        # Backward over k = K-1 .. lo, from the steady state of y_d's final value.
        ks = np.arange(K - 1, lo - 1, -1)
        q = np.where(ks >= 0, u[np.clip(ks, 0, None)], 0.0)
        y_f = yd.final
        if route == "tf":
            c = filter_tf(w, zpb, u[:length])
            back = filter_tf(gnum, gden, q, initial_input=y_f)
            xc = None
        else:
            cs = self.stable_part
            c, xc = simulate_ss(cs, u[:length])
            gs = self._anticausal_realization
            back, _ = simulate_ss(gs, q, steady_state(gs, y_f))
        a = np.full(top - lo, self.hu_dc * y_f)
        a[: K - lo] = back[::-1]
        return c, a[: length - lo], lo, xc

    def _preload(self, left: np.ndarray) -> np.ndarray:
        """Inputs that move the loop from rest to the state ``left`` would leave (Method 2)."""
        ss = self.system.realization
        _, x_target = simulate_ss(ss, left)
        L = input_to_state_map(ss, ss.order)  # [A^{n-1}B ... AB B], eq. (46) with l = n
        r, *_ = np.linalg.lstsq(L, x_target, rcond=None)
        if float(np.linalg.norm(L @ r - x_target)) > 1e-8 * max(1.0, float(np.linalg.norm(x_target))):
            raise InverseError("the loop is not controllable enough to preload x(k0) in n samples")
        return r

    def apply(self, yd: Trajectory, length: int, *, route: Route = "ss") -> LoopInput:
        """Exact-inverse loop inputs for ``yd`` (see :meth:`Inverse.apply`)."""
        length = max(length, yd.last_change + 1)
        c, a, lo, xc = self._parts(yd, length, route)
        n = self.system.order
        own = self.gamma == "own_sample"
        body = c[1:] + a[1 - lo :]  # k >= 1: the right-sided term of eq. (36)
        if self.preload and own:
            pre = self._preload(a[:-lo])  # loop state at k = 0, before gamma
            k_start, r = -n, np.concatenate([pre, [a[-lo]], body])
        elif self.preload:
            pre = self._preload(a[: 1 - lo])  # loop state at k = 1, gamma included
            k_start, r = 1 - n, np.concatenate([pre, body])
        elif self.k0 is None:
            k_start, r = lo, np.concatenate([a[: 1 - lo], body])
        else:
            # k0 = 0 keeps the rest sample at k = 0 so every window starts at or before 0.
            k0 = max(self.k0, 1)
            kept = a[1 - lo - k0 : 1 - lo] if self.k0 else np.zeros(1)
            k_start, r = 1 - k0, np.concatenate([kept, body])
        tail = None
        if route == "ss":
            tail = stack_generators((self.stable_part, xc), None, u=yd.final, offset=(self.hu_dc * yd.final, 0.0))
        return LoopInput(k_start, r, np.zeros_like(r), tail)


def _preloaded(
    system: System,
    *,
    name: str,
    method: int,
    kp: int | None,
    k0: int | None,
    preload: bool,
    gamma: Gamma,
    options: dict,
) -> PreloadedInverse:
    system = as_system(system)
    f = system.factor()
    num, den, _, _ = filter_from_bn_inverse(f, [1.0], f.bn, f.p)
    inv = PreloadedInverse(
        name=name,
        method=method,
        system=system,
        num=num,
        den=den,
        kp=kp,
        order=f.n,
        options=options,
        k0=k0,
        preload=preload,
        gamma=gamma,
    )
    inv._split  # noqa: B018 - fail at construction, not at first use
    return inv


def state_transfer(system: System, *, gamma: Gamma = DEFAULT_GAMMA) -> PreloadedInverse:
    """Method 2: preload the loop state ``x(k0)`` by an ``n``-sample state transfer (eqs. 24-35).

    The loop then tracks ``y_d`` exactly, delayed by ``p``.  ``kp = n + p``
    with ``gamma="folded"``; ``n + p + 1`` with ``gamma="own_sample"`` (the
    ``gamma`` sample follows the transfer).

    Parameters
    ----------
    system : System
        The system to invert (``H_CL`` for FFCLI, the plant for FFPI/FFMPI).
    gamma : {"own_sample", "folded"}
        Where the constant ``gamma`` of eqs. (30)/(35) goes (docs/guide/reproduction.md: two readings of the paper).

    Returns
    -------
    PreloadedInverse
        The transfer's inputs, then the exact inverse's.

    Raises
    ------
    InverseError
        For a system the method cannot invert (a zero on the unit circle, ...).

    Examples
    --------
    >>> import optseek
    >>> H = optseek.load_problem("stw").system
    >>> optseek.inverses.state_transfer(H).kp
    10
    """
    gamma = _check_gamma(gamma)
    f = as_system(system).factor()
    kp = f.n + f.p + (1 if gamma == "own_sample" else 0)
    return _preloaded(
        system, name="state_transfer", method=2, kp=kp, k0=None, preload=True, gamma=gamma, options={"gamma": gamma}
    )


def preact_infinite(system: System) -> PreloadedInverse:
    """Method 3: the whole left-sided (noncausal) sequence of eq. (36).

    Exact delayed tracking with infinite preactuation (``kp = None``); the
    sequence is kept down to :data:`TRUNCATION_RTOL` of its size.

    Parameters
    ----------
    system : System
        The system to invert (``H_CL`` for FFCLI, the plant for FFPI/FFMPI).

    Returns
    -------
    PreloadedInverse
        The left-sided sequence (``kp = None``) and the exact inverse after it.

    Raises
    ------
    InverseError
        For a system the method cannot invert (a zero on the unit circle, ...).

    Examples
    --------
    >>> import optseek
    >>> H = optseek.load_problem("stw").system
    >>> optseek.inverses.preact_infinite(H).kp is None
    True
    """
    return _preloaded(
        system, name="preact_infinite", method=3, kp=None, k0=None, preload=False, gamma=DEFAULT_GAMMA, options={}
    )


def preact_truncated(system: System, *, k0: int) -> PreloadedInverse:
    """Method 4: the ``k0`` left-sided samples nearest the seek, ``kp = k0 + p``.

    ``k0 = 0`` leaves the loop at rest (the folded reading of Method 5);
    ``k0 = 1`` keeps only ``gamma`` (the own-sample reading of Method 5).

    Parameters
    ----------
    system : System
        The system to invert (``H_CL`` for FFCLI, the plant for FFPI/FFMPI).
    k0 : int
        Preactuation samples kept, ``k0 >= 0``.

    Returns
    -------
    PreloadedInverse
        ``kp = k0 + p``.

    Raises
    ------
    InverseError
        For a system the method cannot invert (a zero on the unit circle, ...).

    Examples
    --------
    >>> import optseek
    >>> H = optseek.load_problem("stw").system
    >>> optseek.inverses.preact_truncated(H, k0=3).kp
    5
    """
    if not is_int(k0) or k0 < 0:
        raise InverseError(f"k0 must be a non-negative integer number of samples, got {k0!r}")
    f = as_system(system).factor()
    inv = _preloaded(
        system, name="preact_infinite", method=3, kp=None, k0=None, preload=False, gamma=DEFAULT_GAMMA, options={}
    )
    if k0 > inv._left_length:
        raise InverseError(
            f"k0 = {k0} exceeds the {inv._left_length} left-sided samples of eq. (36) that are not negligible "
            f"(the rest are below {TRUNCATION_RTOL:g} of the largest); use k0 <= {inv._left_length}, "
            "or preact_infinite"
        )
    return _preloaded(
        system,
        name="preact_truncated",
        method=4,
        kp=int(k0) + f.p,
        k0=int(k0),
        preload=False,
        gamma=DEFAULT_GAMMA,
        options={"k0": int(k0)},
    )


def x0_zero(system: System, *, gamma: Gamma = DEFAULT_GAMMA) -> PreloadedInverse:
    """Method 5: preload the inverse but leave the loop state ``x(k0) = 0`` (eq. 30).

    ``gamma="own_sample"`` applies ``r(0) = gamma`` (``kp = p + 1``);
    ``gamma="folded"`` drops it (``kp = p``, identical to Method 4 with ``k0 = 0``).

    Parameters
    ----------
    system : System
        The system to invert (``H_CL`` for FFCLI, the plant for FFPI/FFMPI).
    gamma : {"own_sample", "folded"}
        Whether ``r(0) = gamma`` is applied as its own sample.

    Returns
    -------
    PreloadedInverse
        ``kp = p + 1`` (own sample) or ``p`` (folded).

    Raises
    ------
    InverseError
        For a system the method cannot invert (a zero on the unit circle, ...).

    Examples
    --------
    >>> import optseek
    >>> H = optseek.load_problem("stw").system
    >>> optseek.inverses.x0_zero(H).kp
    3
    """
    gamma = _check_gamma(gamma)
    f = as_system(system).factor()
    own = gamma == "own_sample"
    return _preloaded(
        system,
        name="x0_zero",
        method=5,
        kp=f.p + (1 if own else 0),
        k0=1 if own else 0,
        preload=False,
        gamma=gamma,
        options={"gamma": gamma},
    )
