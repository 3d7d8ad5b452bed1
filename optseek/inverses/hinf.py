"""Method 10: H-infinity model matching, as a convex program (SOCP).

Find a stable, causal ``Q`` (the ``H_CL^-1`` of FFCLI) minimizing
``|| [ W (z^-delta - H_CL Q) ; eps Q ] ||_inf`` with a low-frequency weight
``W(z) = ((1 - a) / (1 - a z^-1))^m``, ``a = exp(-w_b T)``.  ``Q`` enters
linearly, so on a frequency grid the problem is one second-order cone per
frequency (cvxpy + Clarabel):

* ``parametrization="fixed_denominator"`` (default):
  ``Q = A_CL N(z) / (z^k B_mCL)`` with ``N`` free.  Then
  ``H_CL Q = B_n N / z^k`` is FIR (like eqs. 39, 43, 45) and the design
  chooses the FIR taps; its order is ``k + deg B_mCL``.
* ``parametrization="fir"``: ``Q = sum q_i z^-i``, any stable causal
  filter for long enough ``Q`` (used to compare with the classical synthesis).

The grid starts from a uniform grid plus points clustered at the angles of
the system's poles and zeros, and is refined where the error peaks on a
dense check grid.  After solving, the true H-infinity norm of the error
system is computed (SLICOT ``ab13dd`` through python-control) and reported
beside the grid value; the classical synthesis (SLICOT ``sb10dd``,
bisection on gamma) gives the reference the convex design is compared with.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any, Literal

import numpy as np

from ..defaults import FACTORY, get
from ..errors import InaccurateSolutionWarning, InverseError, LimitError
from ..hinfnorm import hinf_norm
from ..lti import gramians, realize
from ..systems import System, SystemLike, as_system
from .base import FilterInverse
from .hinf_classical import classical_hinf  # the classical reference, importable from here too
from .hinf_result import HinfDesign

__all__ = [
    "GRID_RTOL",
    "MAX_HINF_DELTA",
    "MAX_HINF_ORDER",
    "HinfDesign",
    "classical_hinf",
    "hinf",
    "hinf_design",
]

#: The dense check may exceed the grid optimum by at most this fraction before refinement stops.
GRID_RTOL = 1e-3
#: Grid refinement rounds.
MAX_REFINEMENTS = 8
#: Designs solved so far (a system, weights and order -> the SOCP's answer): the DC-normalized variant and a
#: repeated design are the same program, solved once (and its inaccuracy warned of once).
_DESIGNS: dict[tuple, tuple] = {}
_DESIGNS_MAX = 64
#: Dense check grid size.
CHECK_POINTS = 20000
#: Hankel singular values below this fraction of the largest count as numerically inert states.
INERT_HSV_RTOL = 1e-8
#: Largest filter order and target delay accepted (one SOCP cone per grid frequency and tap).
MAX_HINF_ORDER = 60
MAX_HINF_DELTA = 60
#: Seconds one H-infinity SOCP solve may take (past it the status is not optimal and the design fails): the
#: factory value; ``optseek.defaults.get("inverses.hinf_time_limit")`` is the one in force.
SOCP_TIME_LIMIT = FACTORY["inverses.hinf_time_limit"].value

Parametrization = Literal["fixed_denominator", "fir"]
#: ``maps(z) -> (H(z) q(z), q(z))``: the frequency responses the SOCP is written in, per coefficient.
Maps = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
#: ``filter(c) -> (num, den)``: the filter of coefficients ``c``.
Filter = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def _weight(a: float, m: int, z: np.ndarray) -> np.ndarray:
    return ((1.0 - a) / (1.0 - a / z)) ** m


def _basis(system: System, parametrization: str, order: int) -> tuple[int, Maps, Filter]:
    """Per-frequency maps ``z -> (H Q basis, Q basis)`` and the filter for coefficients ``c``."""
    f = system.factor()
    if parametrization == "fir":
        L = order + 1

        def fir_maps(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            Phi = z[:, None] ** (-np.arange(L)[None, :])
            Hz = np.polyval(system.num, z) / np.polyval(system.den, z)
            return Hz[:, None] * Phi, Phi

        def fir_filter(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return c.copy(), np.concatenate([[1.0], np.zeros(L - 1)])

        return L, fir_maps, fir_filter
    if parametrization != "fixed_denominator":
        raise InverseError(f"parametrization must be 'fixed_denominator' or 'fir', got {parametrization!r}")
    k = order - (len(f.bm) - 1)
    nN = k - f.p - f.mn + 1
    if nN < 1:
        raise InverseError(
            f"order {order} is too low for the fixed-denominator H-infinity inverse of this system: it needs "
            f"order >= {f.p + f.mn + len(f.bm) - 1} (relative degree + NMP zeros + minimum-phase zeros)"
        )
    zk = np.concatenate([[1.0], np.zeros(k)])

    def maps(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Zp = z[:, None] ** (nN - 1 - np.arange(nN)[None, :])
        hq = (np.polyval(f.bn, z) * z ** (-k))[:, None] * Zp
        q = (np.polyval(f.a, z) / (z**k * np.polyval(f.bm_with_gain, z)))[:, None] * Zp
        return hq, q

    def filt(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.polymul(f.a, c), np.polymul(zk, f.bm_with_gain)

    return nN, maps, filt


def _grid(system: System, points: int) -> np.ndarray:
    base = np.linspace(0.0, np.pi, points)
    angles = np.abs(np.angle(np.concatenate([system.poles, system.zeros])))
    near = [np.clip(a + np.linspace(-0.05, 0.05, 21), 0.0, np.pi) for a in angles]
    return np.unique(np.concatenate([base, *near]))


def _solve(
    maps: Maps, n: int, w: np.ndarray, W: np.ndarray, delta: int, eps: float
) -> tuple[str, np.ndarray | None, float | None]:
    import cvxpy as cp

    z = np.exp(1j * w)
    hq, q = maps(z)
    E = W[:, None] * hq
    tgt = W * z ** (-delta)
    c = cp.Variable(n)
    t = cp.Variable()
    X = cp.vstack(
        [np.real(tgt) - np.real(E) @ c, np.imag(tgt) - np.imag(E) @ c, eps * (np.real(q) @ c), eps * (np.imag(q) @ c)]
    )
    prob = cp.Problem(cp.Minimize(t), [cp.SOC(t * np.ones(w.size), X, axis=0)])
    try:
        with warnings.catch_warnings():
            # cvxpy's advice ("try another solver") is not what it means here: the status is returned, and
            # an inaccurate answer is kept only if its exact norm agrees (hinf, InaccurateSolutionWarning).
            warnings.filterwarnings("ignore", message="Solution may be inaccurate", category=UserWarning)
            prob.solve(solver="CLARABEL", time_limit=get("inverses.hinf_time_limit"))
    except cp.error.SolverError as e:
        raise InverseError(f"the H-infinity SOCP could not be solved ({e}); check the weights") from None
    return (
        prob.status,
        (None if c.value is None else np.asarray(c.value)),
        (None if t.value is None else float(t.value)),
    )


def _error_on(maps: Maps, c: np.ndarray, w: np.ndarray, a: float, m: int, delta: int, eps: float) -> np.ndarray:
    z = np.exp(1j * w)
    hq, q = maps(z)
    W = _weight(a, m, z)
    e1 = W * (z ** (-delta) - hq @ c)
    e2 = eps * (q @ c)
    return np.sqrt(np.abs(e1) ** 2 + np.abs(e2) ** 2)


def _error_system(system: System, num: np.ndarray, den: np.ndarray, a: float, m: int, delta: int, eps: float) -> Any:
    """The 2x1 error system ``[W (z^-delta - H Q); eps Q]``, built in state space (no polynomial products)."""
    import control

    dt = system.dt

    def ss_of(nm: Any, dn: Any, balanced: bool = True) -> Any:
        r = realize(nm, dn, balanced=balanced)
        return control.ss(r.A, r.B, r.C, r.D, dt)

    W = control.ss([], [], [], [[1.0]], dt)
    for _ in range(m):  # (1 - a) z / (z - a)
        W = control.series(W, ss_of([1.0 - a, 0.0], [1.0, -a]))
    Dl = (
        ss_of([1.0], np.concatenate([[1.0], np.zeros(delta)]), balanced=False)
        if delta
        else control.ss([], [], [], [[1.0]], dt)
    )
    Hs = control.ss(system.realization.A, system.realization.B, system.realization.C, system.realization.D, dt)
    Qs = ss_of(num, den)
    e1 = control.series(control.parallel(Dl, -control.series(Qs, Hs)), W)
    A = np.block([[e1.A, np.zeros((e1.nstates, Qs.nstates))], [np.zeros((Qs.nstates, e1.nstates)), Qs.A]])
    B = np.vstack([e1.B, Qs.B])
    C = np.block([[e1.C, np.zeros((1, Qs.nstates))], [np.zeros((1, e1.nstates)), eps * Qs.C]])
    D = np.vstack([e1.D, eps * Qs.D])
    return control.ss(A, B, C, D, dt)


def _exact_norm(system: System, num: np.ndarray, den: np.ndarray, a: float, m: int, delta: int, eps: float) -> float:

    e = _error_system(system, num, den, a, m, delta, eps)
    return hinf_norm(e.A, e.B, e.C, e.D, dt=system.dt)


def _minimal_order(num: np.ndarray, den: np.ndarray) -> int:

    ss = realize(num, den, balanced=False)
    if ss.order == 0:
        return 0
    Wc, Wo = gramians(ss)
    hsv = np.sqrt(np.abs(np.linalg.eigvals(Wc @ Wo)))
    return int(np.sum(hsv > INERT_HSV_RTOL * np.max(hsv)))


def _program(
    H: System, delta: int, m: int, bandwidth: float, effort: float, order: int, parametrization: str, grid_points: int
) -> tuple[np.ndarray, np.ndarray, float, float, str, int, int, float]:
    """The SOCP solved and refined on its grid: ``(num, den, grid norm, exact norm, status, grid size, rounds, dc)``."""
    a = float(np.exp(-bandwidth * np.pi))  # w_b T = bandwidth * pi
    n, maps, filt = _basis(H, parametrization, order)
    w = _grid(H, grid_points)
    dense = np.linspace(0.0, np.pi, CHECK_POINTS)
    status, c, t = "unsolved", None, None
    rounds = 0
    while rounds < MAX_REFINEMENTS:
        rounds += 1
        status, c, t = _solve(maps, n, w, _weight(a, m, np.exp(1j * w)), delta, effort)
        if c is None or t is None or status not in ("optimal", "optimal_inaccurate"):
            raise InverseError(
                f"the H-infinity program is ill-posed or failed (status {status}) for delta={delta}, m={m}, "
                f"bandwidth={bandwidth}, effort={effort}; change the weights"
            )
        err = _error_on(maps, c, dense, a, m, delta, effort)
        if err.max() <= t * (1.0 + GRID_RTOL):
            break
        w = np.unique(np.concatenate([w, dense[np.argsort(err)[-40:]]]))
    assert c is not None and t is not None
    num, den = filt(c)
    dc = float(np.polyval(num, 1.0) / np.polyval(den, 1.0) * H.dc_gain)
    exact = _exact_norm(H, num, den, a, m, delta, effort)
    if status == "optimal_inaccurate" and exact > t * (1.0 + 10 * GRID_RTOL):
        raise InverseError(f"the SOCP returned an inaccurate answer (grid {t:.4g}, exact {exact:.4g}); refused")
    if status == "optimal_inaccurate":
        warnings.warn(
            f"H-infinity design (delta={delta}): Clarabel marked the SOCP's optimum inaccurate; the design's "
            f"exact H-infinity norm {exact:.6g}, computed independently, is within a relative "
            f"{10 * GRID_RTOL:.0e} of the grid optimum {t:.6g}, so the design is kept (status "
            "optimal_inaccurate on the result)",
            InaccurateSolutionWarning,
            stacklevel=3,
        )
    return num, den, float(t), float(exact), status, int(w.size), rounds, dc


def hinf_design(
    system: SystemLike,
    *,
    delta: int = 3,
    weight_order: int = 2,
    bandwidth: float = 0.05,
    effort: float = 0.01,
    order: int = 13,
    parametrization: Parametrization = "fixed_denominator",
    normalize_dc: bool = False,
    grid_points: int = 600,
) -> HinfDesign:
    """Design the H-infinity model-matching inverse (Method 10) by SOCP.

    Parameters
    ----------
    system : System
        The stable closed loop ``H_CL``.
    delta : int
        Target delay ``z^-delta`` of ``H_CL Q``.
    weight_order : int
        Order ``m`` of the low-frequency weight ``W``.
    bandwidth : float
        Weight corner ``w_b`` as a fraction of the Nyquist frequency, in (0, 1).
    effort : float
        Weight ``eps >= 0`` on ``Q`` itself.
    order : int
        Order of ``Q``.
    parametrization : {"fixed_denominator", "fir"}
        How ``Q`` is parametrized (module docstring).
    normalize_dc : bool
        Rescale ``Q`` so that ``H_CL(1) Q(1) = 1`` (as the paper does for the other approximations).
    grid_points : int
        Size of the initial uniform frequency grid.

    Returns
    -------
    HinfDesign
        The filter, its grid and exact norms, status and minimal order.

    Raises
    ------
    InverseError
        For ill-posed weights or delays, or a program the solver cannot solve.
    """
    H = as_system(system).require_stable()
    if isinstance(delta, bool) or int(delta) != delta or delta < 0:
        raise InverseError(f"delta must be a non-negative integer delay, got {delta!r}")
    if isinstance(weight_order, bool) or int(weight_order) != weight_order or weight_order < 0:
        raise InverseError(f"weight_order must be a non-negative integer, got {weight_order!r}")
    if not (0.0 < bandwidth < 1.0):
        raise InverseError(f"bandwidth is a fraction of Nyquist in (0, 1), got {bandwidth!r}")
    if not (np.isfinite(effort) and effort >= 0.0):
        raise InverseError(f"effort must be a finite non-negative weight, got {effort!r}")
    if isinstance(order, bool) or int(order) != order or order < 0:
        raise InverseError(f"order must be a non-negative integer, got {order!r}")
    if order > MAX_HINF_ORDER:
        raise LimitError(f"H-infinity filter order {order} exceeds the cap {MAX_HINF_ORDER}; lower --order")
    if delta > MAX_HINF_DELTA:
        raise LimitError(f"delta = {delta} exceeds the cap {MAX_HINF_DELTA}; lower --delta")
    if weight_order > 8:
        raise LimitError(f"weight_order {weight_order} exceeds the cap 8")
    delta, m, order = int(delta), int(weight_order), int(order)
    if parametrization == "fir" and delta > order + H.order:
        raise InverseError(f"delta = {delta} is beyond what an order-{order} FIR inverse can match; lower it")
    key = (np.asarray(H.num).tobytes(), np.asarray(H.den).tobytes(), H.dt, delta, m, float(bandwidth), float(effort),
           order, parametrization, int(grid_points))  # fmt: skip
    if key not in _DESIGNS:  # the normalized design is the same program's answer, rescaled: solved once
        if len(_DESIGNS) >= _DESIGNS_MAX:
            _DESIGNS.clear()
        _DESIGNS[key] = _program(H, delta, m, bandwidth, effort, order, parametrization, grid_points)
    num, den, t, exact, status, grid_size, rounds, dc = _DESIGNS[key]
    if normalize_dc:
        if abs(dc) < 1e-12:
            raise InverseError("the design has zero DC gain; it cannot be normalized")
        num = num / dc
    opts = {
        "delta": delta,
        "weight_order": m,
        "bandwidth": bandwidth,
        "effort": effort,
        "parametrization": parametrization,
        "normalize_dc": normalize_dc,
    }
    inv = FilterInverse(
        name="hinf",
        method=10,
        system=H,
        num=num,
        den=den,
        kp=0,
        order=len(den) - 1,
        options={"delta": delta, "order": order} | ({"normalize_dc": True} if normalize_dc else {}),
        track_num=np.polymul(H.num, num),
        track_den=np.polymul(H.den, den),
    )
    return HinfDesign(
        inverse=inv,
        grid_norm=t,
        exact_norm=exact,
        grid_points=grid_size,
        refinements=rounds,
        status=status,
        order=len(den) - 1,
        minimal_order=_minimal_order(num, den),
        dc_gain=dc,
        normalized=normalize_dc,
        options=opts,
    )


def hinf(
    system: SystemLike,
    *,
    delta: int = 3,
    order: int = 13,
    weight_order: int = 2,
    bandwidth: float = 0.05,
    effort: float = 0.01,
    normalize_dc: bool = False,
) -> FilterInverse:
    """Method 10: the H-infinity model-matching inverse (see :func:`hinf_design`); ``kp = 0``.

    Parameters
    ----------
    system : SystemLike
        The system to invert.
    delta : int
        The target delay ``z^-delta`` of the model.
    weight_order, bandwidth, effort : int, float, float
        The error weight's order and bandwidth (fraction of Nyquist) and the effort penalty.
    order : int
        The filter's order.
    normalize_dc : bool
        Scale the design to unity DC gain.

    Returns
    -------
    FilterInverse

    Examples
    --------
    >>> import optseek
    >>> optseek.inverses.hinf(optseek.load_problem("stw").system, delta=3).kp
    0
    """
    return hinf_design(
        system,
        delta=delta,
        order=order,
        weight_order=weight_order,
        bandwidth=bandwidth,
        effort=effort,
        normalize_dc=normalize_dc,
    ).inverse
