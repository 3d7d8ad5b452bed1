"""The fixed-order design with free poles as a CasADi NLP, solved by IPOPT.

Decision variables: the pole parameters ``theta`` of :class:`~.shape.FilterShape`
(poles inside ``rho`` by construction, ``|theta| <= THETA_MAX``) and the
numerator taps ``b``.  The input ``r = N / (z^kp D(theta)) y_d`` is built by the
symbolic recursion of the filter on the window; each design plant's output
is ``y_i = S_i r`` with its impulse-response matrix (``simulation="toeplitz"``)
or by ``mapaccum`` over the plants' stacked state-space models
(``simulation="mapaccum"``); :func:`optseek.bench` measures both.

Objective (a smooth surrogate of "settles by ``k_target``"): the squared band
violations ``max(0, |y_i(k) - target| - band')^2`` for ``k >= k0 + k_target``
over the band ``band'`` shrunk by :data:`NLP_MARGIN` (so that the small
violations a penalty leaves stay inside the real band), scaled by
``1/band^2``, summed over the plants (or, ``worst_case=True``, their maximum
in epigraph form), plus ``effort * mean((r - r_ss)^2)``.  Constraints:
``Q(1) = r_ss`` (rest), the settle programs' tail box at ``M`` and ``|r| <=
r_max`` when given.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..defaults import FACTORY, get
from ..errors import InputError, LimitError
from ..results import Result
from .design_set import DesignSet
from .shape import THETA_MAX, FilterShape, den_from_theta

__all__ = [
    "MEMORY_FRACTION",
    "NLP_MARGIN",
    "NLP_TIME_LIMIT",
    "RECURSION_BYTES",
    "SIMULATIONS",
    "CompiledNLP",
    "NLPAnswer",
    "cold_start",
    "physical_memory",
    "recursion_bytes",
    "solve_nlp",
]

#: The NLP's band is the verifier's shrunk by this fraction.
NLP_MARGIN = 0.05
#: Wall-clock limit of one IPOPT solve (s): the factory value; ``optseek.defaults.get("fixed_order.nlp_time_limit")``
#: is the one in force.
NLP_TIME_LIMIT = FACTORY["fixed_order.nlp_time_limit"].value
#: Default weight of ``mean((r - r_ss)^2)`` against the scaled violations.
EFFORT = 1e-6
#: How the NLP simulates the design plants.
SIMULATIONS = ("recursion", "toeplitz", "mapaccum")
#: A solve "meets the band" when its scaled violation sum is below this.
VIOLATION_TOL = 1e-6
#: Memory of the symbolic recursion (expression graph and exact Hessian) per plant, trajectory, window
#: sample and state (the plant's and the filter's taps): measured on ieej_hdd at order 16, 11 kB at
#: M = 295 and 16 kB at M = 709 (2 and 4 plants); 69 plants at M = 709 were killed for memory.
RECURSION_BYTES = 16e3
#: The recursion is refused when its estimate exceeds this fraction of the machine's memory.
MEMORY_FRACTION = 0.8


def physical_memory() -> int | None:
    """This machine's physical memory in bytes, or ``None`` where the OS does not say.

    Returns
    -------
    int or None
    """
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):  # e.g. Windows has no sysconf
        return None


def recursion_bytes(ds: DesignSet, shape: FilterShape) -> float:
    """The estimated memory of the symbolic-recursion NLP over ``ds`` (see :data:`RECURSION_BYTES`).

    Parameters
    ----------
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    shape : FilterShape
        The filter's order, ``kp`` and pole radius.

    Returns
    -------
    float
        Bytes.
    """
    states = sum(p.order for p in ds.plants) + len(ds.plants) * shape.taps
    return RECURSION_BYTES * len(ds.d) * ds.horizon * states


@dataclass(frozen=True, eq=False)
class NLPAnswer(Result):
    """One IPOPT solve.  ``success`` is IPOPT's own verdict; ``violation`` the scaled band violation left.

    Attributes
    ----------
    k_target : int
        The target solved for.
    num, den, theta : ndarray
        The design and its pole parameters.
    status : str
        IPOPT's status.
    success : bool
        IPOPT's own verdict (the design is still verified by simulation).
    iterations, time_s : int, float
        Its effort.
    objective, violation : float
        The final objective and the scaled band violation.
    """

    k_target: int
    num: np.ndarray
    den: np.ndarray
    theta: np.ndarray
    status: str
    success: bool
    iterations: int
    time_s: float
    objective: float
    violation: float

    @property
    def meets(self) -> bool:
        """IPOPT converged and no band violation is left on the design set (the verifier still decides)."""
        return self.success and self.violation <= VIOLATION_TOL


class CompiledNLP:
    """The NLP for one design set, shape and bound, built once; :meth:`solve` takes the target and the start.

    ``k_target`` enters as a parameter (a 0/1 mask on the band rows), so a target search
    rebuilds nothing: the symbolic graph and IPOPT's derivatives are made once per design set.

    Parameters
    ----------
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    shape : FilterShape
        The filter's order, ``kp`` and pole radius.
    r_max : float, optional
        Bound on ``|r|``.
    effort : float
        Weight of ``mean((r - r_ss)^2)``.
    worst_case : bool
        Minimize the worst plant's violation (epigraph) instead of the sum.
    simulation : {"recursion", "toeplitz", "mapaccum"}
        How the plants are simulated symbolically.
    max_iter : int
        IPOPT's iteration limit.
    time_limit : float, optional
        IPOPT's wall time (default ``optseek.defaults``).

    Raises
    ------
    InputError, LimitError
        For an unknown simulation, or a recursion past the machine's memory.
    """

    def __init__(
        self,
        ds: DesignSet,
        shape: FilterShape,
        *,
        r_max: float | None = None,
        effort: float = EFFORT,
        worst_case: bool = False,
        simulation: str = "recursion",
        max_iter: int = 500,
        time_limit: float | None = None,
    ) -> None:
        import casadi as ca

        if simulation not in SIMULATIONS:
            raise InputError(f"simulation must be one of {', '.join(SIMULATIONS)}, got {simulation!r}")
        total, need = physical_memory(), recursion_bytes(ds, shape)
        if simulation == "recursion" and total is not None and need > MEMORY_FRACTION * total:
            # Refused up front: past the machine's memory the build is killed, after minutes, with no message.
            raise LimitError(
                f"the NLP's symbolic recursion over {len(ds.plants)} plant(s) x {len(ds.d)} trajectory(ies) at "
                f"M = {ds.horizon} needs about {need / 2**30:.0f} GiB, this machine has "
                f"{total / 2**30:.0f} GiB: use --simulation toeplitz (simulation='toeplitz'), a smaller --rho "
                "(a shorter window) or fewer design plants"
            )
        t0 = time.perf_counter()
        self.ds, self.shape, self.worst_case = ds, shape, worst_case
        M, taps, nt = ds.horizon, shape.taps, shape.n_theta
        target, r_ss = ds.band.target, ds.r_ss
        theta = ca.SX.sym("theta", nt)
        b = ca.SX.sym("b", taps)
        D = den_from_theta(theta, shape.rho, ca)
        a = list(D) + [0.0] * shape.kp  # z^kp D(z): the monic denominator, descending powers
        rs = [_filter_recursion(a, b, yd, taps) for yd in ds.yds]  # one input per trajectory
        dc = D[0] if len(D) == 1 else sum(D[1:], D[0])  # D(1)
        w: Any
        sym: Any
        if simulation == "recursion":  # everything in SX: the plants' difference equations continue the graph
            w, d1 = ca.vertcat(theta, b), dc
            inputs = [ca.vertcat(*r) for r in rs]
            outputs = [y for r in rs for y in _recursions(ds, r)]
            sym = ca.SX
        else:
            f_r = ca.Function("r", [theta, b], [*(ca.vertcat(*r) for r in rs), dc])
            w = ca.MX.sym("w", nt + taps)
            *inputs, d1 = f_r(w[:nt], w[nt:])
            outputs = [y for rr in inputs for y in _outputs(ds, rr, simulation)]
            sym = ca.MX
        mask = sym.sym("mask", M)  # 1 on the rows that must be in the band (k >= k0 + k_target)
        band = ds.solve_band  # tightened by the design's band_margin
        half = 0.5 * (band.below + band.above)
        lo = target - band.below * (1 - NLP_MARGIN)
        hi = target + band.above * (1 - NLP_MARGIN)
        viol = ca.vertcat(*[ca.dot(mask, ca.fmax(0, y - hi) ** 2 + ca.fmax(0, lo - y) ** 2) / half**2 for y in outputs])
        eff = effort * sum(ca.sumsqr(rr - r_ss) for rr in inputs) / (M * len(inputs))
        g = [ca.sum1(w[nt:]) - (r_ss / target) * d1]
        lbg, ubg = [0.0], [0.0]
        for rr in inputs:
            for E, (x_ss, box) in zip(ds.state_maps, ds.tail_box, strict=True):
                g.append(ca.mtimes(ca.DM(E), rr))
                lbg += list(x_ss - box)
                ubg += list(x_ss + box)
            if r_max is not None:
                g.append(rr)
                lbg += [-r_max] * M
                ubg += [r_max] * M
        x = w
        lbx = [-THETA_MAX] * nt + [-np.inf] * taps
        ubx = [THETA_MAX] * nt + [np.inf] * taps
        if worst_case:
            t = sym.sym("t")
            x, f = ca.vertcat(w, t), t + eff
            g.append(t - viol)
            lbg += [0.0] * len(outputs)
            ubg += [np.inf] * len(outputs)
            lbx, ubx = [*lbx, 0.0], [*ubx, np.inf]
        else:
            f = ca.sum1(viol) + eff
        opts: dict[str, Any] = {
            "ipopt.max_iter": int(max_iter),
            "ipopt.max_wall_time": get("fixed_order.nlp_time_limit") if time_limit is None else float(time_limit),
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.tol": 1e-8,
            "ipopt.acceptable_tol": 1e-5,
            "ipopt.acceptable_iter": 5,
            "print_time": False,
        }
        problem: dict[str, Any] = {"x": x, "f": f, "g": ca.vertcat(*g), "p": mask}
        self._solver = ca.nlpsol("fixed_order", "ipopt", problem, opts)
        self._viol = ca.Function("viol", [w, mask], [ca.sum1(viol)])
        self._bounds = {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        self.build_s = time.perf_counter() - t0

    def solve(self, k_target: int, start: tuple[np.ndarray, np.ndarray] | None = None) -> NLPAnswer:
        """One IPOPT solve for ``k_target`` from ``start`` (default :func:`cold_start`)."""
        t0 = time.perf_counter()
        ds, shape = self.ds, self.shape
        nt, taps = shape.n_theta, shape.taps
        mask = (np.arange(ds.horizon) >= ds.rows_from(k_target)).astype(float)
        th0, b0 = start if start is not None else cold_start(ds, shape)
        x0 = np.r_[th0, b0, 1.0] if self.worst_case else np.r_[th0, b0]
        sol = self._solver(x0=x0, p=mask, **self._bounds)
        st = self._solver.stats()
        xs = np.asarray(sol["x"]).ravel()
        th, bb = xs[:nt], xs[nt : nt + taps]
        return NLPAnswer(
            k_target=k_target,
            num=bb,
            den=shape.den(th),
            theta=th,
            status=str(st.get("return_status", "unknown")),
            success=bool(st.get("success", False)),
            iterations=int(st.get("iter_count", 0)),
            time_s=time.perf_counter() - t0,
            objective=float(sol["f"]),
            violation=float(self._viol(xs[: nt + taps], mask)),
        )


def solve_nlp(
    ds: DesignSet,
    shape: FilterShape,
    k_target: int,
    *,
    start: tuple[np.ndarray, np.ndarray] | None = None,
    **options: Any,
) -> NLPAnswer:
    """Build the NLP (:class:`CompiledNLP`, ``options`` are its keywords) and solve it once for ``k_target``.

    Parameters
    ----------
    ds : DesignSet
        Plants, trajectory, window and band.
    shape : FilterShape
        Order, poles at the origin and the pole radius.
    k_target : int
        The settle time asked for, from the first change of ``r``.
    start : (theta, b), optional
        A warm start (the LP design or a fitted closed-form inverse, :mod:`.warm`);
        default a cold start: every pole at the origin, equal taps.
    **options
        ``r_max``, ``effort``, ``worst_case``, ``simulation`` (``"recursion"``, ``"toeplitz"``
        or ``"mapaccum"``), ``max_iter``, ``time_limit``.

    Returns
    -------
    NLPAnswer
    """
    return CompiledNLP(ds, shape, **options).solve(k_target, start)


def cold_start(ds: DesignSet, shape: FilterShape) -> tuple[np.ndarray, np.ndarray]:
    """Every free pole at the origin and equal taps that meet ``Q(1) = r_ss``.

    Parameters
    ----------
    ds : DesignSet
        The design set (plants, ``d``, window, band).
    shape : FilterShape
        The filter's order, ``kp`` and pole radius.

    Returns
    -------
    tuple of ndarray
        ``(theta, b)``.
    """
    c = ds.r_ss / ds.band.target
    return np.zeros(shape.n_theta), np.full(shape.taps, c / shape.taps)


def _filter_recursion(a: list[Any], b: Any, yd: np.ndarray, taps: int) -> list[Any]:
    """``r(k) = sum_j b_j y_d(k - j) - sum_{j >= 1} a_j r(k - j)``: the numerator part is linear in ``b``."""
    import casadi as ca

    u = ca.mtimes(ca.DM(sla.toeplitz(yd, np.zeros(taps))), b)
    r: list[Any] = []
    for k in range(yd.size):
        acc = u[k]
        for j in range(1, min(len(a), k + 1)):
            if not (isinstance(a[j], float) and a[j] == 0.0):  # the kp delays add nothing
                acc = acc - a[j] * r[k - j]
        r.append(acc)
    return r


def _recursions(ds: DesignSet, r: list[Any]) -> list[Any]:
    """Each plant's output by its difference equation on the symbolic input (``y = num/den r``)."""
    import casadi as ca

    out = []
    for p in ds.plants:
        d0 = np.asarray(p.den, float)
        # Python floats: numpy scalars times SX go through numpy's slow ufunc dispatch.
        num = [float(c) for c in np.r_[np.zeros(d0.size - len(p.num)), np.asarray(p.num, float)] / d0[0]]
        den = [float(c) for c in d0 / d0[0]]
        y: list[Any] = []
        for k in range(len(r)):
            acc: Any = 0
            for j in range(min(len(num), k + 1)):
                if num[j] != 0.0:
                    acc = acc + num[j] * r[k - j]
            for j in range(1, min(len(den), k + 1)):
                if den[j] != 0.0:
                    acc = acc - den[j] * y[k - j]
            y.append(acc)
        out.append(ca.vertcat(*y))
    return out


def _outputs(ds: DesignSet, r: Any, simulation: str) -> list[Any]:
    import casadi as ca

    if simulation == "toeplitz":
        return [ca.mtimes(ca.DM(S), r) for S in ds.toeplitz]
    # mapaccum: one step of every plant's state recursion, stacked, iterated over the window.
    ss = [p.realization for p in ds.plants]
    A = sla.block_diag(*[s.A for s in ss])
    B = np.vstack([s.B for s in ss])
    C = sla.block_diag(*[s.C for s in ss])
    Dd = np.array([[s.D] for s in ss], dtype=float)
    xk = ca.MX.sym("x", A.shape[0])
    uk = ca.MX.sym("u")
    step = ca.Function(
        "step", [xk, uk], [ca.mtimes(ca.DM(A), xk) + ca.DM(B) * uk, ca.mtimes(ca.DM(C), xk) + ca.DM(Dd) * uk]
    )
    run = step.mapaccum("run", ds.horizon, [0], [0])
    _, Y = run(ca.DM.zeros(A.shape[0]), r.T)
    return [Y[i, :].T for i in range(len(ss))]
