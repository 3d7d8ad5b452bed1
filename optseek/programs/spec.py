"""What a settle-constrained program asks for (paper Section VI, extended).

Decision: the loop input ``r(0..M-1)``; ``r(k) = r_ss`` for ``k >= M``;
rest at the end, ``x(M) = x_ss`` for every plant, so the output equals its
steady state exactly for ``k >= M``; the output inside the band for every
``k >= k_s``; optional bounds ``|r| <= r_max`` and ``|r(k) - r(k-1)| <=
slew_max`` (with ``r(-1) = 0`` and ``r(M) = r_ss``).

:class:`ProgramSpec` is what is compiled (plants, horizon, objective, the
rest condition, and the step, which fixes the rest state); what a probe
changes is a :class:`~optseek.programs.params.ProbeParams` built by
:meth:`ProgramSpec.probe`.

The rest condition at ``M`` (:data:`RESTS`) is the paper's ``x(M) = x_ss``
(``"exact"``) or, for ``"tail"``, each plant's state within a box around
``x_ss`` small enough that its free response after ``M`` cannot leave the
band: ``|x_i(M) - x_ss,i|_inf <= rho_i`` with ``rho_i = margin_i /
(sqrt(n_i) sup_j ||C_i A_i^j||)``, so ``|y_i(M + j) - y_ss,i| <= margin_i``
for every ``j``.  The box contains exact rest, so ``"tail"`` is a
relaxation: its minimum ``k_s`` is never larger, and its certificates
also hold for ``"exact"``.  ``"polytope"`` asks instead ``sum_k G_k |e_k| <=
margin_i`` with ``G_k = sup_j |(C_i A_i^j)_k|`` (:func:`~optseek.settle.tail_weights`):
also sufficient, and far larger along the lightly damped modes, whose states
the box bounds by the worst coordinate's gain (on ``ieej_hdd`` a filter's
state 5 times outside the box sits at 0.57 of the polytope's margin).  It
needs one auxiliary variable per state.  Exact rest for many nearly equal
plants is numerically degenerate (their stacked rest rows are almost
dependent), which is why robust programs use the polytope by default; the
box is kept for comparison and for the fixed-order LP.

``"hold"`` asks nothing of the state at ``M``: the input is held at
``r_ss`` after its ``M`` free samples, and the band rows run on past ``M``
for :attr:`ProgramSpec.hold_window` samples (on ``x(M)``: ``y(M + j) -
y_ss = C A^j (x(M) - x_ss)``).  The window's rows are necessary conditions,
so an infeasibility certificate on them covers every input that is free for
``M`` samples and then held, whatever its state at ``M``: the drive's own
bound for ``M`` free samples.  A feasible answer counts only once its
re-simulation proves the band for ever (the tail certificate); when it does
not, the search doubles the window (:mod:`~optseek.programs.search`).  The
other three conditions are restrictions of this class, so their minima are
never smaller.  On a loop whose modes ring for longer than ``M`` (``ieej_hdd``:
pole radius 0.9986, ``0.9986^100 = 0.87``) resting by ``M`` binds: "exact" and
"polytope" report 52-54 samples on the HDD population where a held input
settles in 5.  ``"auto"`` picks ``"hold"`` there (:func:`auto_rest`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any, Literal

import numpy as np

from ..checks import is_int
from ..errors import LimitError, ProgramError
from ..lti import steady_state
from ..settle import Band, tail_horizons, tail_weights
from ..systems import System, as_system
from ..vibration import VibrationLimit, spectrum_matrix, spectrum_rows
from .params import ProbeParams

__all__ = [
    "AUTO_HOLD_DECAY",
    "BOUND_INACTIVE",
    "HOLD_WINDOW",
    "MAX_HOLD_WINDOW",
    "MAX_PROGRAM_BYTES",
    "OBJECTIVES",
    "PLANT_OBJECTIVES",
    "RESTS",
    "REST_SHRINK",
    "VIBRATION_REG",
    "Objective",
    "ProgramError",
    "ProgramSpec",
    "auto_rest",
    "check_horizon",
    "check_objective",
    "check_rest",
    "check_vibration",
    "distinct_plants",
    "estimated_bytes",
    "min_horizon",
    "plant_key",
]

Objective = Literal["feasibility", "energy", "peak", "slew", "vibration"]

#: Objective name -> what it minimizes.
OBJECTIVES: dict[str, str] = {
    "feasibility": "nothing: the least-energy input at the minimum k_s is returned (unique, whichever solver)",
    "energy": "||r - r_ss||_2 (QP)",
    "peak": "max |r| (LP)",
    "slew": "||r(k) - r(k-1)||_2 (QP)",
    "vibration": "mean |X(w)|^2 over the vibration modes' frequencies + VIBRATION_REG ||r - r_ss||^2 (QP, vibration=)",
}
#: The objectives that need nothing but the plants (``"vibration"`` also needs the modes' ranges).
PLANT_OBJECTIVES: tuple[str, ...] = ("feasibility", "energy", "peak", "slew")
#: Weight of ``||r - r_ss||^2`` in the ``"vibration"`` objective (it makes the optimum unique).
VIBRATION_REG = 1e-4

#: Rest condition name -> what it asks of each plant's state at M.
RESTS: dict[str, str] = {
    "exact": "x(M) = x_ss (paper, Section VI)",
    "tail": "x(M) in a box around x_ss whose free response stays in the band (a relaxation)",
    "polytope": "sum_i G_i |x_i(M) - x_ss,i| <= margin, G_i = sup_j |(C A^j)_i| (a relaxation; admits far more)",
    "hold": "nothing at M: r = r_ss after M and the band holds for ever (rows past M, the tail proved)",
    "auto": "hold if a mode rings past M (|pole|^M > AUTO_HOLD_DECAY); else exact for one plant, polytope for several",
}
#: What each rest condition's bound covers: the class of inputs an infeasibility certificate excludes.
REST_CLASSES: dict[str, str] = {
    "exact": "inputs free for M samples that bring every plant exactly to rest at k = M",
    "tail": "inputs free for M samples whose state at k = M lies in the tail box around rest",
    "polytope": "inputs free for M samples whose state at k = M lies in the tail polytope around rest",
    "hold": "every input free for M samples and then held at r_ss, whatever the state at k = M",
}
#: ``rest="auto"`` picks ``"hold"`` when some plant's slowest mode keeps more than this fraction of its
#: amplitude over the M free samples (``max |pole|^M``): resting by M would bind.
AUTO_HOLD_DECAY = 1e-2
#: Band rows past M in the first ``"hold"`` program (the search doubles them while an answer's tail
#: is not proved, up to :data:`MAX_HOLD_WINDOW`).
HOLD_WINDOW = 64
MAX_HOLD_WINDOW = 4096
#: The tail box uses this fraction of each plant's margin (floating-point room for the solvers).
REST_SHRINK = 1.0 - 1e-6

#: A bound on ``|r|`` or ``|dr|`` this many times ``max(1, |r_ss|)`` cannot bind any input the program
#: would return, and is treated as no bound (it would only worsen the solvers' scaling).
BOUND_INACTIVE = 1e12
#: Largest memory a program may need (condensed certificate rows, P M^2 doubles, dominate).
MAX_PROGRAM_BYTES = 4 << 30


def check_horizon(h: Any) -> int:
    """The horizon ``M``: a positive integer (the one check of it, for the spec and the problem).

    Parameters
    ----------
    h : object
        The value given.

    Returns
    -------
    int

    Raises
    ------
    ProgramError
        For anything but a positive integer.
    """
    if not is_int(h) or h < 1:
        raise ProgramError(f"the horizon M must be a positive integer, got {h!r}")
    return int(h)


def check_rest(rest: Any) -> str:
    """A rest condition of :data:`RESTS`.

    Parameters
    ----------
    rest : object
        The value given.

    Returns
    -------
    str

    Raises
    ------
    ProgramError
        For a value not in :data:`RESTS` (the message lists them).
    """
    if not isinstance(rest, str) or rest not in RESTS:
        raise ProgramError(f"unknown rest condition {rest!r}; choose one of {', '.join(RESTS)}")
    return rest


def auto_rest(plants: tuple[System, ...], horizon: int) -> str:
    """What ``rest="auto"`` means for these plants and horizon.

    ``"hold"`` when some plant has a pole with ``|p|^M > AUTO_HOLD_DECAY``
    (a mode that rings past the free samples, so that resting by ``M`` would
    bind); otherwise ``"exact"`` for one plant and ``"polytope"`` for several
    (exact rest for many nearly equal plants is numerically degenerate).

    Parameters
    ----------
    plants : tuple of System
        The program's closed loops.
    horizon : int
        ``M``.

    Returns
    -------
    str
        ``"hold"``, ``"exact"`` or ``"polytope"``.
    """
    radius = max((float(np.max(np.abs(p.poles), initial=0.0)) for p in plants), default=0.0)
    if radius > 0 and horizon * np.log(radius) > np.log(AUTO_HOLD_DECAY):
        return "hold"
    return "exact" if len(plants) == 1 else "polytope"


def check_objective(objective: Any) -> str:
    """An objective of :data:`OBJECTIVES`.

    Parameters
    ----------
    objective : object
        The value given.

    Returns
    -------
    str

    Raises
    ------
    ProgramError
        For a value not in :data:`OBJECTIVES` (the message lists them).
    """
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise ProgramError(f"unknown objective {objective!r}; choose one of {', '.join(OBJECTIVES)}")
    return objective


def check_vibration(vibration: Any) -> None:
    """None, or a :class:`~optseek.vibration.VibrationLimit`.

    Parameters
    ----------
    vibration : object
        The value given.

    Raises
    ------
    ProgramError
        For anything else.
    """
    if vibration is not None and not isinstance(vibration, VibrationLimit):
        raise ProgramError(f"vibration must be a VibrationLimit (optseek.vibration), got {vibration!r}")


def min_horizon(plants: tuple[System, ...]) -> int:
    """Smallest ``M`` a program over ``plants`` can have.

    Rest at ``M`` asks one input to reach every plant's steady state, an
    ``(sum n_i)``-dimensional target, so ``M >= sum n_i``; and no output moves
    before the relative degree, so ``M >= max p_i``.

    Parameters
    ----------
    plants : tuple of System
        The program's closed loops.

    Returns
    -------
    int
        Exact rest at ``M`` pins every plant's state: at least the total order, and the relative degree.
    """
    return max(sum(p.order for p in plants), max(p.relative_degree for p in plants), 1)


def plant_key(p: System) -> tuple[float, bytes, bytes]:
    """What makes two closed loops the same plant: sample time and coefficients, exactly.

    Parameters
    ----------
    p : System
        A closed loop.

    Returns
    -------
    tuple
        ``(dt, num bytes, den bytes)``, hashable.
    """
    return p.dt, np.asarray(p.num, float).tobytes(), np.asarray(p.den, float).tobytes()


def distinct_plants(plants: tuple[System, ...]) -> tuple[System, ...]:
    """``plants`` without exact repeats (:func:`plant_key`), in their order.

    A repeated plant adds the same rows again: no constraint, but a degenerate
    program (twenty copies of one plant kept an active-set phase 1 busy for minutes).

    Parameters
    ----------
    plants : tuple of System
        Closed loops.

    Returns
    -------
    tuple of System
        The first of each set of identical ones.
    """
    first: dict[tuple[float, bytes, bytes], System] = {}
    for p in plants:
        first.setdefault(plant_key(p), p)
    return tuple(first.values())


def estimated_bytes(n_plants: int, horizon: int, order: int, hold_window: int = 0) -> int:
    """Memory a program needs: condensed rows (``n_plants`` Toeplitz ``(M + W) x M`` plus copies) and sparse rows.

    Parameters
    ----------
    n_plants, horizon, order : int
        The program's size.
    hold_window : int
        ``W``, the band rows past ``M`` of a ``"hold"`` program.

    Returns
    -------
    int
        Bytes (checked against :data:`MAX_PROGRAM_BYTES`).
    """
    rows = horizon + hold_window
    return 8 * (
        3 * n_plants * rows * horizon + 4 * n_plants * horizon * (order + 2) ** 2 + n_plants * hold_window * order
    )


@dataclass(frozen=True, eq=False)
class ProgramSpec:
    """A settle-constrained rest-to-rest program.

    Attributes
    ----------
    plants : tuple of System
        Closed loops that one input must settle (more than one: the robust program).
    horizon : int
        ``M``, the number of free input samples.
    band : Band
        The default band; its target (the step) sets the rest state ``x_ss``.
    objective : str
        One of :data:`OBJECTIVES`.
    rest : str
        One of :data:`RESTS` (``"auto"`` is resolved here by :func:`auto_rest`: the field holds
        ``"exact"``, ``"tail"``, ``"polytope"`` or ``"hold"``).
    vibration : VibrationLimit, optional
        Rows bounding the input's residual vibration over uncertain modes (:mod:`optseek.vibration`).
    hold_window : int
        ``"hold"`` only: the band rows past ``M`` (``0``: :data:`HOLD_WINDOW`); 0 for the other rests.
    """

    plants: tuple[System, ...]
    horizon: int
    band: Band
    objective: str = "feasibility"
    rest: str = "auto"
    vibration: VibrationLimit | None = None
    hold_window: int = 0

    def __post_init__(self) -> None:
        plants = tuple(as_system(p).require_stable("closed loop in a settle program") for p in self.plants)
        if not plants:
            raise ProgramError("give at least one plant")
        object.__setattr__(self, "plants", plants)
        if not isinstance(self.band, Band):
            raise ProgramError(f"band must be a Band (use Band.coerce for a half-width), got {self.band!r}")
        if min(self.band.below, self.band.above) <= 0:
            raise ProgramError(
                f"a settle program needs room on both sides of the target: band below = {self.band.below:g}, "
                f"above = {self.band.above:g}. With a zero half-width the steady state sits on the band's edge and "
                "no finite window proves the output stays on one side; give both half-widths > 0"
            )
        plants[0].require_moderate_gain("nominal closed loop")
        object.__setattr__(self, "horizon", check_horizon(self.horizon))
        check_rest(self.rest)
        if self.rest == "auto":
            object.__setattr__(self, "rest", auto_rest(plants, self.horizon))
        if self.rest != "hold":
            object.__setattr__(self, "hold_window", 0)
        elif not is_int(self.hold_window) or not 0 <= self.hold_window <= MAX_HOLD_WINDOW:
            raise ProgramError(
                f"hold_window must be an integer in [0, {MAX_HOLD_WINDOW}] (0: {HOLD_WINDOW}), got {self.hold_window!r}"
            )
        else:
            object.__setattr__(self, "hold_window", int(self.hold_window) or HOLD_WINDOW)
        # Exact rest pins an (sum n_i)-dimensional state; the tail box only asks the state to be near it.
        need = min_horizon(plants) if self.rest == "exact" else max(max(p.relative_degree for p in plants), 1)
        # (rest "hold" asks nothing at M, so M only has to reach the relative degree)
        if self.horizon < need:
            raise ProgramError(
                f"horizon M = {self.horizon} is too short: rest at M for {len(plants)} plant(s) of total order "
                f"{sum(p.order for p in plants)} needs M >= {need} (--horizon {need} or more)"
            )
        nbytes = estimated_bytes(len(plants), self.horizon, max(p.order for p in plants), self.hold_window)
        if nbytes > MAX_PROGRAM_BYTES:
            raise LimitError(
                f"horizon M = {self.horizon} with {len(plants)} plant(s) needs about {nbytes / 2**30:.1f} GiB "
                f"(cap {MAX_PROGRAM_BYTES / 2**30:.0f} GiB); lower --horizon (horizon=) or the number of plants"
            )
        check_objective(self.objective)
        dts = {p.dt for p in plants}
        if len(dts) > 1:
            raise ProgramError(f"all plants must share one sample time, got {sorted(dts)}")
        check_vibration(self.vibration)
        if self.objective == "vibration" and self.vibration is None:
            raise ProgramError(
                "the 'vibration' objective needs the modes: give "
                "vibration=VibrationLimit(population.mode_ranges(problem), level=None) (or a level to bound them too)"
            )

    @cached_property
    def vibration_objective(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(R, s, freqs_hz)`` with ``R r + s`` the spectrum (Re, Im) scaled by ``1 / sqrt(points)``."""
        assert self.vibration is not None
        R, s, freqs = spectrum_matrix(self.vibration, self.horizon, self.dt, self.r_ss)
        w = 1.0 / np.sqrt(freqs.size)
        return w * R, w * s, freqs

    @cached_property
    def vibration_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(A, lo, hi)``: the vibration rows ``lo <= A r <= hi`` (``None`` without a limit)."""
        if self.vibration is None:
            return None
        return spectrum_rows(self.vibration, self.horizon, self.dt, self.r_ss)

    @property
    def dt(self) -> float:
        """Sample time."""
        return self.plants[0].dt

    @cached_property
    def r_ss(self) -> float:
        """The final input: the set-point over the nominal (first) plant's DC gain."""
        return self.band.target / self.plants[0].dc_gain

    @cached_property
    def x_ss(self) -> tuple[np.ndarray, ...]:
        """Each plant's rest state for ``r = r_ss`` in its balanced realization (eq. 50)."""
        return tuple(steady_state(p.realization, self.r_ss) for p in self.plants)

    @cached_property
    def y_ss(self) -> np.ndarray:
        """Each plant's final output ``H_i(1) r_ss``."""
        return np.array([p.dc_gain * self.r_ss for p in self.plants])

    @cached_property
    def tail_gains(self) -> np.ndarray:
        """``g_i = sqrt(n_i) sup_j ||C_i A_i^j||``: a rest error ``|e_i|_inf <= eps`` moves ``y_i`` <= ``g_i eps``."""
        out = []
        for p in self.plants:
            ss = p.realization
            if ss.order == 0:
                out.append(0.0)
                continue
            _, _, _, rows = tail_horizons(ss.A, ss.C[0], np.zeros(ss.order), np.ones(1))  # 2 J0 rows: the sup
            out.append(float(np.sqrt(ss.order) * np.max(np.linalg.norm(rows, axis=1))))
        return np.array(out)

    @property
    def band_rows(self) -> int:
        """Band rows per plant: ``M``, and ``M + hold_window`` for ``"hold"`` (rows ``k = 0 .. band_rows - 1``)."""
        return self.horizon + self.hold_window

    @property
    def covers(self) -> str:
        """The class of inputs this program's bound covers (:data:`REST_CLASSES`), with its horizon."""
        return (
            REST_CLASSES[self.rest]
            .replace("M samples", f"M = {self.horizon} samples")
            .replace("k = M", f"k = {self.horizon}")
        )

    @cached_property
    def hold_offsets(self) -> tuple[np.ndarray, ...]:
        """Each plant's band-row offsets ``c_i(k)`` (``y = S_i r + c_i``): the held input's response after ``M``.

        Zero for ``k < M``; ``y_ss,i - C_i A_i^j x_ss,i`` at ``k = M + j`` (the state-space route; the
        certificates rebuild them from the transfer function, :func:`~optseek.programs.rows.condensed_rows`).
        """
        M, W = self.horizon, self.hold_window
        out = []
        for p, x, y in zip(self.plants, self.x_ss, self.y_ss, strict=True):
            c = np.zeros(M + W)
            c[M:] = y - self.hold_powers(p) @ x
            out.append(c)
        return tuple(out)

    def hold_powers(self, p: System) -> np.ndarray:
        """``C A^j`` for ``j = 0 .. hold_window - 1`` (``W x n``): the hold rows on ``x(M)`` of plant ``p``."""
        ss = p.realization
        rows = np.empty((self.hold_window, ss.order))
        c = ss.C[0].astype(float)
        for j in range(self.hold_window):  # W small vector products (n <= a few dozen)
            rows[j] = c
            c = c @ ss.A
        return rows

    @cached_property
    def rest_weights(self) -> tuple[np.ndarray, ...]:
        """``G_i`` per plant, ``G_ik >= sup_j |(C_i A_i^j)_k|``: the weights of the ``"polytope"`` rest rows."""
        return tuple(tail_weights(p.realization.A, p.realization.C[0]) for p in self.plants)

    def rest_margins(self, band: Band) -> np.ndarray:
        """How far each plant's free response after ``M`` may move its output: its margin in ``band``, shrunk."""
        return np.maximum(band.margin_array(self.y_ss), 0.0) * REST_SHRINK

    def rest_box(self, band: Band) -> list[np.ndarray]:
        """Half-widths of the box each plant's state at ``M`` must lie in around ``x_ss`` (zeros for exact rest).

        For ``"polytope"`` rest there is no box (``inf``): the rows are
        ``sum_k G_ik |e_ik| <= margin_i`` (:attr:`rest_weights`, :meth:`rest_margins`).
        """
        if self.rest == "hold":  # no rest rows (and no rest state: x_ss would realize every plant)
            return [np.zeros(0) for _ in self.plants]
        if self.rest == "exact":
            return [np.zeros(x.size) for x in self.x_ss]
        if self.rest == "polytope":
            return [np.full(x.size, np.inf) for x in self.x_ss]
        margin = self.rest_margins(band)
        with np.errstate(divide="ignore"):
            rho = np.where(self.tail_gains > 0, margin / self.tail_gains, np.inf)
        return [np.full(x.size, r) for x, r in zip(self.x_ss, rho, strict=True)]

    def probe(
        self, ks: int, band: Band | None = None, r_max: float | None = None, slew_max: float | None = None
    ) -> ProbeParams:
        """The parameters of one probe of this program, validated.

        ``band`` defaults to the program's; its target must be the program's
        step (another step moves the rest state: compile another program).  A
        bound too large to bind (``>= BOUND_INACTIVE * max(1, |r_ss|)``) is
        dropped: it would only worsen the solvers' scaling.
        """
        band = self.band if band is None else band
        if isinstance(band, Band) and band.target != self.band.target:
            raise ProgramError(
                f"this program is compiled for the step {self.band.target:g}, not {band.target:g} "
                "(the step sets the rest state); build a program for the new step"
            )
        p = ProbeParams(ks, band, r_max, slew_max)
        inactive = BOUND_INACTIVE * max(1.0, abs(self.r_ss))
        if (p.r_max or 0.0) < inactive and (p.slew_max or 0.0) < inactive:
            return p
        return ProbeParams(
            p.ks,
            p.band,
            p.r_max if (p.r_max or 0.0) < inactive else None,
            p.slew_max if (p.slew_max or 0.0) < inactive else None,
        )

    @property
    def lower_bound(self) -> int:
        """No input settles before the largest relative degree: ``y(k) = 0`` for ``k < p``."""
        return max(p.relative_degree for p in self.plants)

    def with_(self, **changes: object) -> ProgramSpec:
        """A copy with some fields changed (keeping what it has computed of the plants that it still holds)."""
        names = ("plants", "horizon", "band", "objective", "rest", "vibration", "hold_window")
        fields = {f: getattr(self, f) for f in names}
        if all(
            k in fields and (fields[k] is v or (type(v) in (str, int) and fields[k] == v)) for k, v in changes.items()
        ):
            return self  # nothing changes (a search asks for its own objective): no new validation
        fields.update(changes)
        out = ProgramSpec(**fields)
        if "plants" not in changes:
            # Each plant's tail data depends on the plant alone, its rest state on the target too
            # (rest_weights is a few ms per plant: a search derives several specs per answer).
            keep = ["tail_gains", "rest_weights"]
            if out.band.target == self.band.target:
                keep += ["r_ss", "x_ss", "y_ss"]
            for name in keep:
                if name in self.__dict__:
                    out.__dict__[name] = self.__dict__[name]
        return out

    def same_rows(self, other: ProgramSpec) -> bool:
        """Whether ``other`` has this spec's condensed rows (the same plants, horizon, target, rest and window)."""
        return (
            len(other.plants) == len(self.plants)
            and all(a is b for a, b in zip(other.plants, self.plants, strict=True))
            and other.horizon == self.horizon
            and other.band.target == self.band.target
            and other.rest == self.rest
            and other.hold_window == self.hold_window
        )
