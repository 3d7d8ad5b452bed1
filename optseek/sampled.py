"""Sampled-data loops: a continuous plant behind a zero-order hold and an input delay, a discrete compensator.

The drive's head moves between the samples.  :class:`SampledPlant` holds the continuous plant
``x' = A x + B u(t - tau)``, ``y = C x`` with its sample time ``T`` and input delay ``0 <= tau < T``;
:class:`SampledLoop` closes it by a discrete compensator.  Everything optseek computes at the
samples is derived from them: :meth:`SampledPlant.discrete` is the exact zero-order-hold
discretization (the delay as one extra state, the previous input), and :meth:`SampledLoop.loop` the
discrete :class:`~optseek.loops.Loop` the programs have always used.

Between the samples the output at any offset ``0 <= s < T`` is an exact linear map of the loop's
state and inputs at the sample before it (the lifting of :meth:`SampledLoop.lift`, by the matrix
exponential):

* ``x(kT + s) = e^{As} x(kT) + Gamma(s) u(k-1)`` for ``s <= tau``;
* ``x(kT + s) = e^{As} x(kT) + e^{A(s - tau)} Gamma(tau) u(k-1) + Gamma(s - tau) u(k)`` for ``s > tau``,

with ``Gamma(h) = int_0^h e^{A v} dv B``.  :meth:`SampledLoop.instant_systems` turns each offset
into a discrete transfer function from ``r`` (or ``u_ff``) to ``y(kT + s)``: the rows the programs
put at the instants between samples.  What holds *between* those instants is proved by
:mod:`optseek.intersample`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.signal as sig

from .basis import output_in_basis
from .checks import is_real
from .errors import ContinuousTimeError, InvalidSystemError
from .loops import Loop
from .lti import StateSpace
from .systems import System, as_system

__all__ = ["Lifting", "SampledLoop", "SampledPlant", "as_sampled", "zoh_with_delay"]


def _exp_pair(A: np.ndarray, B: np.ndarray, h: float, *, balance: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """``e^{A h}`` and ``Gamma(h) = int_0^h e^{A v} dv B`` from one exponential of the augmented matrix.

    With ``balance`` (the offsets between samples) the augmented matrix is balanced first (a diagonal
    similarity by powers of two, exact in binary floating point): a mode's ``[0, 1; -w^2, -2 zeta w]``
    block has a norm near ``w^2``, which costs ``expm`` squarings and time; balanced, near ``w``.
    """
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    if not balance:  # the discretization at the samples: as every program has always used it, bit for bit
        E = sla.expm(M * h)
        return E[:n, :n], E[:n, n:]
    Mb, (sc, _) = sla.matrix_balance(M * h, permute=False, separate=True)
    E = sla.expm(Mb) * sc[:, None] / sc[None, :]  # D e^{D^{-1} M h D} D^{-1}
    return E[:n, :n], E[:n, n:]


def zoh_with_delay(A: np.ndarray, B: np.ndarray, T: float, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact zero-order-hold sampling of ``x' = A x + B u(t - tau)``, ``0 <= tau < T``.

    Parameters
    ----------
    A, B : ndarray
        The continuous plant's state matrix and input column(s).
    T, tau : float
        The sample time and the input delay.

    Returns
    -------
    Phi, G0, G1 : ndarray
        ``x(k+1) = Phi x(k) + G0 u(k) + G1 u(k-1)``.
    """
    Phi, _ = _exp_pair(A, B, T, balance=False)
    E1, G_tail = _exp_pair(A, B, T - tau, balance=False)  # e^{A(T-tau)} and Gamma(T - tau)
    _, G_head = _exp_pair(A, B, tau, balance=False)
    return Phi, G_tail, E1 @ G_head


@dataclass(frozen=True, eq=False)
class SampledPlant:
    """A continuous plant ``x' = A x + B u(t - tau)``, ``y = C x``, behind a zero-order hold of period ``dt``.

    Parameters
    ----------
    A : array_like, (n, n)
        The continuous state matrix (1/s).
    B, C : array_like, (n,)
        The input column and the output row (strictly proper: the head cannot jump).
    dt : float
        The sample time ``T`` (s).
    delay : float
        The input delay ``tau`` with ``0 <= tau < T`` (s).
    name : str
        A label.

    Raises
    ------
    InvalidSystemError
        For shapes that do not fit, non-finite entries, ``dt <= 0`` or a delay outside ``[0, T)``.

    Examples
    --------
    >>> import numpy as np
    >>> from optseek.sampled import SampledPlant
    >>> p = SampledPlant(np.array([[0.0, 1.0], [0.0, -50.0]]), [0.0, 50.0], [1.0, 0.0], dt=1e-3, delay=2e-4)
    >>> p.discrete().order  # two plant states and the delayed input
    3
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    dt: float
    delay: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        try:
            A = np.atleast_2d(np.asarray(self.A, dtype=float))
            B = np.asarray(self.B, dtype=float).reshape(-1)
            C = np.asarray(self.C, dtype=float).reshape(-1)
        except (TypeError, ValueError) as e:
            raise InvalidSystemError(f"a sampled plant's A, B and C must be arrays of numbers ({e})") from None
        n = A.shape[0]
        if A.shape != (n, n) or B.shape != (n,) or C.shape != (n,) or n == 0:
            raise InvalidSystemError(
                f"a sampled plant needs A (n, n), B (n,) and C (n,) with n >= 1; got {A.shape}, {B.shape}, {C.shape}"
            )
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and np.all(np.isfinite(C))):
            raise InvalidSystemError("a sampled plant's A, B and C must be finite")
        if not is_real(self.dt) or not self.dt > 0 or not np.isfinite(self.dt):
            raise InvalidSystemError(f"a sampled plant's dt must be a positive number of seconds, got {self.dt!r}")
        if not is_real(self.delay) or not 0 <= self.delay < self.dt:
            raise InvalidSystemError(f"the input delay must lie in [0, dt={self.dt:g}) s, got {self.delay!r}")
        for name, v in (("A", A), ("B", B), ("C", C), ("dt", float(self.dt)), ("delay", float(self.delay))):
            object.__setattr__(self, name, v)

    @property
    def order(self) -> int:
        """The continuous plant's state count ``n``."""
        return int(self.A.shape[0])

    @classmethod
    def from_lti(cls, plant: Any, dt: float, *, delay: float = 0.0, name: str = "") -> SampledPlant:
        """A continuous python-control ``StateSpace`` / ``TransferFunction``, SciPy ``lti`` or ``(num, den)`` in ``s``.

        Parameters
        ----------
        plant : control.StateSpace, control.TransferFunction, scipy.signal.lti or tuple
            The continuous plant (SISO, strictly proper).
        dt : float
            The sample time.
        delay : float
            The input delay in ``[0, dt)``.
        name : str
            A label.

        Returns
        -------
        SampledPlant

        Raises
        ------
        InvalidSystemError
            For a discrete, MIMO or not strictly proper plant.
        """
        A, B, C, D = _continuous_abcd(plant)
        if abs(D) > 0:
            raise InvalidSystemError(
                f"the continuous plant must be strictly proper (D = 0), got D = {D:g}: its output would jump with "
                "the hold"
            )
        return cls(A, B, C, dt, delay, name)

    @cached_property
    def augmented(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Ad, Bd, Cd)`` of the exact discretization on the state ``[x(kT); u(k-1)]``."""
        n = self.order
        Phi, G0, G1 = zoh_with_delay(self.A, self.B[:, None], self.dt, self.delay)
        Ad = np.block([[Phi, G1], [np.zeros((1, n)), np.zeros((1, 1))]])
        Bd = np.vstack([G0, [[1.0]]])
        Cd = np.concatenate([self.C, [0.0]])
        return Ad, Bd[:, 0], Cd

    def discrete(self) -> System:
        """The exact zero-order-hold discretization from ``u(k)`` to ``y(kT)`` (delay included).

        Returns
        -------
        System
            ``P(z)`` of order ``n + 1`` (the delayed input is one state).
        """
        Ad, Bd, Cd = self.augmented
        num, den = sig.ss2tf(Ad, Bd[:, None], Cd[None, :], np.zeros((1, 1)))
        return System(num[0], den, self.dt, name=self.name)

    def offset_maps(
        self, offsets: Sequence[float] | np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The plant's state right after each offset ``s`` in ``[0, T)``, as maps of ``[x(kT); u(k-1)]`` and ``u(k)``.

        Parameters
        ----------
        offsets : sequence of float
            Offsets into the sample period, each in ``[0, T)``.

        Returns
        -------
        X, Xu : ndarray, (m, n, n + 1) and (m, n)
            ``x(kT + s) = X[i] @ [x(kT); u(k-1)] + Xu[i] * u(k)``.
        active_prev : ndarray of bool, (m,)
            True where ``u(k-1)`` still drives the plant just after ``s`` (``s < tau``).
        s : ndarray, (m,)
            The offsets.
        """
        s = np.asarray(offsets, dtype=float).reshape(-1)
        if np.any(s < 0) or np.any(s >= self.dt):
            raise InvalidSystemError(f"offsets must lie in [0, dt={self.dt:g}) s")
        n, tau = self.order, self.delay
        X = np.zeros((s.size, n, n + 1))
        Xu = np.zeros((s.size, n))
        self._chain([tau, *s, *(s[s > tau] - tau)])
        _, G_tau = self._exp(tau)
        for i, si in enumerate(s):
            if si <= tau:
                E, G = self._exp(float(si))
                X[i, :, :n], X[i, :, n] = E, G[:, 0]
            else:
                E, _ = self._exp(float(si))
                E2, G2 = self._exp(float(si - tau))
                X[i, :, :n], X[i, :, n], Xu[i] = E, (E2 @ G_tau)[:, 0], G2[:, 0]
        return X, Xu, s < tau, s

    def _chain(self, durations: Sequence[float]) -> None:
        """Put every duration's :meth:`_exp` in the cache from a few exponentials: ``e^{M(a + b)} = e^{Ma} e^{Mb}``.

        The offsets of a grid are multiples of its step and of the pieces the delay cuts, so walking the
        sorted durations needs an exponential per distinct increment (four on ``ieej_hdd``'s grid, where each
        offset's own took 27 per drive); the products add a rounding per step, far below the lifting's
        tolerance against the brute force.
        """
        cache: dict[float, tuple[np.ndarray, np.ndarray]] = self.__dict__.setdefault("_exp_cache", {})
        steps: dict[float, tuple[np.ndarray, np.ndarray]] = self.__dict__.setdefault("_step_cache", {})
        todo = sorted({float(h) for h in durations if float(h) > 0.0 and float(h) not in cache})
        prev, E, G = 0.0, np.eye(self.order), np.zeros(self.order)
        for h in sorted({*todo, *(x for x in cache if todo and x < todo[-1])}):
            if h in cache:  # a known point of the chain: walk on from it
                prev, (E, Gm) = h, cache[h]
                G = Gm[:, 0]
                continue
            key = float(np.round((h - prev) / self.dt, 12))  # the same increment, whatever its last bits
            if key not in steps:
                steps[key] = _exp_pair(self.A, self.B[:, None], h - prev)
            Ei, Gi = steps[key]
            E, G = E @ Ei, E @ Gi[:, 0] + G  # e^{M(prev + inc)} = e^{M prev} e^{M inc}
            cache[h] = (E, G[:, None])
            prev = h

    def _exp(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """:func:`_exp_pair` of this plant, kept per duration (the lifting and the instant systems share offsets)."""
        cache: dict[float, tuple[np.ndarray, np.ndarray]] = self.__dict__.setdefault("_exp_cache", {})
        if h not in cache:
            cache[h] = _exp_pair(self.A, self.B[:, None], h)
        return cache[h]


@dataclass(frozen=True, eq=False)
class Lifting:
    """A sampled loop at offsets inside the period, as one discrete system with many outputs.

    The loop's state ``X(k)`` (plant, delayed input, compensator) and inputs ``v(k) = [r(k), u_ff(k)]``:
    ``X(k+1) = A X(k) + B v(k)``; the output at ``kT + s_i`` is ``C[i] @ X(k) + D[i] @ v(k)``; the plant
    state's derivative just after ``kT + s_i`` is ``W[i] @ X(k) + V[i] @ v(k)`` (the input active on
    ``[s_i, s_{i+1})``).

    Attributes
    ----------
    offsets : ndarray, (m,)
        The offsets ``s_i`` (ascending, the first 0).
    A, B : ndarray
        The loop's update.
    C, D : ndarray, (m, N) and (m, 2)
        The output at each offset.
    W, V : ndarray, (m, n, N) and (m, n, 2)
        The plant state's derivative just after each offset.
    """

    offsets: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    W: np.ndarray
    V: np.ndarray


@dataclass(frozen=True, eq=False)
class SampledLoop:
    """A :class:`SampledPlant` closed by a discrete error-feedback compensator at the servo rate.

    Parameters
    ----------
    plant : SampledPlant
        The continuous plant with its hold and delay.
    compensator : SystemLike
        The discrete compensator ``C(z)`` (same sample time).
    name : str
        A label.

    Raises
    ------
    InvalidSystemError
        If the sample times differ; ``UnstableSystemError`` if the loop is unstable.
    """

    plant: SampledPlant
    compensator: System
    name: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.plant, SampledPlant):
            raise InvalidSystemError(f"plant must be a SampledPlant, got {type(self.plant).__name__}")
        object.__setattr__(self, "compensator", as_system(self.compensator))
        if not np.isclose(self.plant.dt, self.compensator.dt, rtol=1e-12):
            raise InvalidSystemError(
                f"the plant's dt={self.plant.dt:g} and the compensator's dt={self.compensator.dt:g} differ"
            )

    @property
    def dt(self) -> float:
        """The sample time."""
        return self.plant.dt

    @cached_property
    def loop(self) -> Loop:
        """The discrete loop at the samples (what every program of optseek has always used)."""
        return Loop(self.plant.discrete(), self.compensator, name=self.name)

    @property
    def closed_loop(self) -> System:
        """``H_CL`` at the samples."""
        return self.loop.closed_loop

    def grid(self, points: int) -> np.ndarray:
        """``points`` equally spaced offsets ``j T / points`` and the delay instant (sorted, unique).

        Parameters
        ----------
        points : int
            Points per sample period (>= 1).

        Returns
        -------
        ndarray
            The offsets in ``[0, T)``.
        """
        s = np.arange(points) * (self.dt / points)
        if self.plant.delay > 0:
            s = np.union1d(s, [self.plant.delay])
        return np.unique(s)

    def instant_systems(
        self, offsets: Sequence[float] | np.ndarray, *, input: str = "r", like: System | None = None
    ) -> tuple[System, ...]:
        """The discrete transfer function from ``r`` (or ``u_ff``) to ``y(kT + s)``, one per offset.

        ``Y_s(z) = P_s(z) C(z) / (1 + P(z) C(z))`` with ``P_s`` the plant from ``u(k)`` to ``y(kT + s)``
        (the modified z-transform, by :meth:`SampledPlant.offset_maps`); at ``s = 0`` it is ``H_CL``.

        Parameters
        ----------
        offsets : sequence of float
            Offsets in ``[0, T)``.
        input : {"r", "u_ff"}
            The loop input.
        like : System, optional
            A realization of this loop's closed loop from ``r`` (a program's plant, e.g. the problem's
            ``system``).  Each system returned then shares its realization's ``A`` and ``B`` (the same
            arrays) with an output row of its own (:func:`optseek.basis.output_in_basis`, checked against
            the transfer function), so a program reads the instant from the states it has
            (:class:`optseek.programs.formulation.SparseProgram`).  An offset whose row does not check
            keeps a realization of its own.

        Returns
        -------
        tuple of System
            One per offset, each with ``H_CL``'s denominator.
        """
        if input not in ("r", "u_ff"):
            raise InvalidSystemError(f"input must be 'r' or 'u_ff', got {input!r}")
        if like is not None and input != "r":
            raise InvalidSystemError("like realizes the loop from r: the systems from u_ff cannot share its state")
        Ad, Bd, _ = self.plant.augmented
        X, Xu, _, s = self.plant.offset_maps(offsets)
        P, Cz = self.loop.plant, self.compensator
        den = self.closed_loop.den  # H_CL's: C_D A + C_N B
        other = Cz.num if input == "r" else Cz.den
        out = []
        for i, si in enumerate(s):
            Cs = self.plant.C @ X[i]
            Ds = float(self.plant.C @ Xu[i])
            num, _ = sig.ss2tf(Ad, Bd[:, None], Cs[None, :], np.array([[Ds]]))
            Ps = System(num[0], P.den, self.dt)  # the same state, so the same denominator
            out.append(System(np.polymul(other, Ps.num), den, self.dt, name=f"y(kT+{si:.3g})"))
        return tuple(out) if like is None else self._sharing(out, s, like)

    def _sharing(self, systems: list[System], offsets: np.ndarray, like: System) -> tuple[System, ...]:
        """``systems`` realized on ``like``'s state (its ``A`` and ``B`` arrays), each checked; else its own."""
        base = like.realization
        lift = self.lift(offsets)
        rows = output_in_basis(base, lift.A, lift.B[:, 0], lift.C)
        out = []
        for sys_i, c, d in zip(systems, rows, lift.D[:, 0], strict=True):
            try:
                out.append(sys_i.with_realization(StateSpace(base.A, base.B, c[None, :], float(d))))
            except InvalidSystemError:  # the fit is not this system's realization: a state block of its own
                out.append(sys_i)
        return tuple(out)

    def lift(self, offsets: Sequence[float] | np.ndarray) -> Lifting:
        """The loop at ``offsets``, in its physical state (plant, delayed input, compensator).

        Parameters
        ----------
        offsets : sequence of float
            Offsets in ``[0, T)``.

        Returns
        -------
        Lifting
        """
        Ad, Bd, Cd = self.plant.augmented
        c = self.compensator.realization
        Ac, Bc, Cc, Dc = c.A, c.B[:, 0], c.C[0, :], float(c.D)
        na, nc = Ad.shape[0], Ac.shape[0]
        N = na + nc
        # u(k) = Ku X + Kv [r, u_ff], with y(k) = Cd x_aug (strictly proper plant).
        Ku = np.concatenate([-Dc * Cd, Cc])
        Kv = np.array([Dc, 1.0])
        A = np.zeros((N, N))
        A[:na, :] = np.outer(Bd, Ku)
        A[:na, :na] += Ad
        A[na:, :na] = -np.outer(Bc, Cd)
        A[na:, na:] = Ac
        B = np.zeros((N, 2))
        B[:na] = np.outer(Bd, Kv)
        B[na:, 0] = Bc
        X, Xu, prev, s = self.plant.offset_maps(offsets)
        m, n = s.size, self.plant.order
        Cp = self.plant.C
        C = np.zeros((m, N))
        D = np.zeros((m, 2))
        W = np.zeros((m, n, N))
        V = np.zeros((m, n, 2))
        e_prev = np.zeros(N)
        e_prev[n] = 1.0  # u(k-1) is the state's entry n
        for i in range(m):
            # x(kT + s) = X[i] x_aug + Xu[i] u(k) with u(k) = Ku X + Kv v.
            Xs = np.zeros((n, N))
            Xs[:, :na] = X[i]
            Xs += np.outer(Xu[i], Ku)
            Xv = np.outer(Xu[i], Kv)
            C[i], D[i] = Cp @ Xs, Cp @ Xv
            # The input on [s_i, s_{i+1}): u(k-1) before the delay instant, u(k) from it on.
            if prev[i]:
                U, Uv = e_prev, np.zeros(2)
            else:
                U, Uv = Ku, Kv
            W[i] = self.plant.A @ Xs + np.outer(self.plant.B, U)
            V[i] = self.plant.A @ Xv + np.outer(self.plant.B, Uv)
        return Lifting(s, A, B, C, D, W, V)


def as_sampled(obj: Any) -> SampledLoop | None:
    """The sampled-data loop an object carries (a :class:`SampledLoop`, or a problem or member with one), else None.

    Parameters
    ----------
    obj : Any
        A :class:`SampledLoop`, a :class:`~optseek.Problem` or population member with a ``sampled``
        attribute, or anything else (a bare closed loop has no plant: None).

    Returns
    -------
    SampledLoop or None
    """
    if isinstance(obj, SampledLoop):
        return obj
    s = getattr(obj, "sampled", None)
    return s if isinstance(s, SampledLoop) else None


def _continuous_abcd(plant: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """``A, B, C, D`` of a continuous SISO plant given as python-control, SciPy or ``(num, den)`` in ``s``."""
    if isinstance(plant, tuple) and len(plant) == 2:
        A, B, C, D = sig.tf2ss(np.asarray(plant[0], dtype=float), np.asarray(plant[1], dtype=float))
    elif isinstance(plant, sig.lti):
        ss = plant.to_ss()
        A, B, C, D = ss.A, ss.B, ss.C, ss.D
    elif hasattr(plant, "dt") and hasattr(plant, "ninputs"):  # python-control
        import control

        if plant.dt not in (0, None):
            raise ContinuousTimeError(
                f"a sampled plant is the continuous plant (dt = 0); got a discrete one (dt = {plant.dt}): "
                "give the plant before the hold"
            )
        if plant.ninputs != 1 or plant.noutputs != 1:
            raise InvalidSystemError(f"the plant must be SISO, got {plant.noutputs}x{plant.ninputs}")
        ss = control.ss(plant)
        A, B, C, D = ss.A, ss.B, ss.C, ss.D
    else:
        raise InvalidSystemError(
            "a continuous plant is a python-control StateSpace or TransferFunction, a scipy.signal.lti, or (num, den) "
            f"in s; got {type(plant).__name__}"
        )
    A, B, C, D = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (A, B, C, D))
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise InvalidSystemError(f"the plant must be SISO, got B {B.shape} and C {C.shape}")
    return A, B[:, 0], C[0, :], float(D.reshape(-1)[0]) if D.size else 0.0
