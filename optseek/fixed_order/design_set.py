"""What a fixed-order design is asked on: plants, trajectories, a window, the band and the tail box.

With the denominator ``den`` fixed, ``r = N(z)/den(z) y_d = sum_j b_j v(k - j)``
with ``v = y_d / den`` (filtered once), so the loop input and every plant's
output are linear in the numerator taps ``b``: ``r = Phi b``, ``y_i = Y_i b``
and the state of plant ``i`` at the end of the window ``x_i(M) = X_i b``.
These matrices are the whole of the convex design (:mod:`.lp`); the NLP
(:mod:`optseek.fixed_order.nlp`) uses the plants' impulse-response (Toeplitz) matrices instead,
because its ``r`` moves with the poles.

The tail box is the settle programs' (:meth:`ProgramSpec.rest_box`): a state
of plant ``i`` at ``M`` within ``rho_i`` of its rest state cannot leave the
band afterwards, so a design that meets the band on the window and the box
at ``M`` settles for good, up to the filter's own residual after ``M``
(``|v(k) - v_ss| <= tail_eps``), which the window is made long enough to
neglect.  The verifier (:func:`optseek.simulate`) decides in the end.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.signal as sig

from ..checks import is_int
from ..errors import InputError
from ..lti import filter_tf, input_to_state_map
from ..programs.program import margin_band
from ..programs.spec import ProgramSpec
from ..settle import Band
from ..systems import System
from ..trajectories import Trajectory, bang_bang
from ..vibration import VibrationLimit, spectrum_rows

__all__ = ["DEFAULT_HORIZON", "TAIL_EPS", "DesignSet", "as_ds", "horizon_for"]

#: Shortest design window (samples).
DEFAULT_HORIZON = 200
#: The window is long enough that a filter with poles inside ``rho`` has decayed to this fraction by its end.
TAIL_EPS = 1e-6


def horizon_for(rho: float, taps: int, d: int | Sequence[int]) -> int:
    """A window past the motion (``2d``), the numerator's reach and the filter's decay to :data:`TAIL_EPS`.

    Parameters
    ----------
    rho : float
        The pole radius.
    taps : int
        The numerator's length.
    d : int or sequence of int
        The trajectories.

    Returns
    -------
    int
        The window ``M``.
    """
    decay = int(np.ceil(np.log(TAIL_EPS) / np.log(rho))) if rho > 0 else 0
    return max(DEFAULT_HORIZON, decay + taps + 2 * max(as_ds(d)))


def as_ds(d: Any) -> tuple[int, ...]:
    """``d`` (an integer or a sequence of them) as a non-empty tuple of positive integers.

    Parameters
    ----------
    d : int or sequence of int
        The value given.

    Returns
    -------
    tuple of int

    Raises
    ------
    InputError
        For anything else (or a value above ``MAX_D``).
    """
    out: tuple[Any, ...] = (d,) if is_int(d) else tuple(d) if isinstance(d, (list, tuple)) else ()
    if not out or any(not is_int(v) or v < 1 for v in out):
        raise InputError(f"d must be a positive integer or a list of them (bang-bang half-durations), got {d!r}")
    return tuple(int(v) for v in out)


@dataclass(frozen=True, eq=False)
class DesignSet:
    """Plants (closed loops ``H_CL``, the nominal model first), bang-bang ``d`` values, a window ``M`` and a band.

    Every (plant, ``d``) pair is a case the filter must settle.

    Attributes
    ----------
    plants : tuple of System
        The closed loops, nominal first.
    d : tuple of int
        The bang-bang trajectories (each plant's worst over them counts).
    horizon : int
        The window ``M``.
    band : Band
        The settle band.
    vibration : VibrationLimit or None
        Residual-vibration rows (LP only).
    band_margin : float
        Fraction the band is tightened by in the design.
    """

    plants: tuple[System, ...]
    d: Any  # an int or a sequence; held as a tuple of int
    horizon: int
    band: Band
    vibration: VibrationLimit | None = None  # rows on the filter's output spectrum (the LP's, linear in b)
    band_margin: float = 0.0  # the designs are solved on the band tightened by this fraction, verified on the real one

    def __post_init__(self) -> None:
        object.__setattr__(self, "d", as_ds(self.d))
        if not self.plants:
            raise InputError("a design set needs at least one plant")
        if self.vibration is not None and not isinstance(self.vibration, VibrationLimit):
            raise InputError(f"vibration must be a VibrationLimit (optseek.vibration), got {self.vibration!r}")
        margin_band(self.band, self.band_margin)  # names a margin outside [0, MAX_BAND_MARGIN]
        object.__setattr__(self, "band_margin", float(self.band_margin))
        if self.horizon < 2 * max(self.d) + 2:
            raise InputError(f"the window M = {self.horizon} must be longer than the motion (2d = {2 * max(self.d)})")

    @cached_property
    def spec(self) -> ProgramSpec:
        """The settle program over the same plants: its steady states, tail gains and tail box."""
        return ProgramSpec(self.plants, self.horizon, self.band, rest="tail")

    @cached_property
    def solve_band(self) -> Band:
        """The band the LP and the NLP are solved on: :attr:`band` tightened by :attr:`band_margin`.

        Verification always uses :attr:`band`; the margin buys room for the plants between the
        design set's points (the robust settle program's ``band_margin``, for a filter).
        """
        return margin_band(self.band, self.band_margin)

    @cached_property
    def trajectories(self) -> tuple[Trajectory, ...]:
        """``bang_bang(d)`` to the band's target, for each ``d``."""
        return tuple(bang_bang(d, final=self.band.target) for d in self.d)

    @cached_property
    def yds(self) -> tuple[np.ndarray, ...]:
        """``y_d(0 .. M-1)`` for each ``d``."""
        return tuple(t.padded(self.horizon) for t in self.trajectories)

    @cached_property
    def k0(self) -> int:
        """The first sample at which any ``y_d`` (and so any causal ``r = Q y_d``) can change."""
        firsts = [np.flatnonzero(y) for y in self.yds]
        return min(int(nz[0]) if nz.size else 0 for nz in firsts)

    @cached_property
    def r_ss(self) -> float:
        """The final input: the step over the nominal plant's DC gain."""
        return self.spec.r_ss

    def rows_from(self, k_target: int) -> int:
        """The first window sample that must be in the band for ``k_s <= k_target`` (counted from ``k0``)."""
        return min(self.k0 + k_target, self.horizon)

    @cached_property
    def toeplitz(self) -> tuple[np.ndarray, ...]:
        """Each plant's impulse-response matrix on the window (``y_i = S_i r``), by filtering."""
        M = self.horizon
        e = np.zeros(M)
        e[0] = 1.0
        return tuple(sla.toeplitz(filter_tf(p.num, p.den, e), np.zeros(M)) for p in self.plants)

    @cached_property
    def state_maps(self) -> tuple[np.ndarray, ...]:
        """``E_i`` with ``x_i(M) = E_i r`` in each plant's balanced realization (that of the tail box)."""
        return tuple(input_to_state_map(p.realization, self.horizon) for p in self.plants)

    @cached_property
    def tail_box(self) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        """``(x_ss,i, rho_i)``: the rest state and the half-widths of the box around it."""
        box = self.spec.rest_box(self.solve_band)
        return tuple(zip(self.spec.x_ss, box, strict=True))

    def bases(self, den: np.ndarray) -> tuple[np.ndarray, ...]:
        """``Phi`` for each ``d``: ``r = Phi b`` on the window for the denominator ``den`` (``len(b) == len(den)``)."""
        den = np.asarray(den, float)
        M, taps = self.horizon, den.size
        out = []
        for yd in self.yds:
            v = sig.lfilter([1.0], den, yd)
            Phi = np.zeros((M, taps))
            for j in range(taps):
                Phi[j:, j] = v[: M - j]
            out.append(Phi)
        return tuple(out)

    def dc_row(self, den: np.ndarray) -> tuple[np.ndarray, float]:
        """``(a, c)`` with ``a b = c`` the condition ``Q(1) y_d,final = r_ss`` (the input ends at rest)."""
        taps = len(den)
        return np.ones(taps), float(self.r_ss * np.sum(den) / self.band.target)

    def with_plants(self, plants: tuple[System, ...]) -> DesignSet:
        """The same window and trajectory on other plants (a grown design set)."""
        return DesignSet(plants, self.d, self.horizon, self.band, self.vibration, self.band_margin)

    def vibration_rows(self, Phi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``lo <= A b <= hi``: :attr:`vibration` on the input ``r = Phi b`` (``None`` without a level).

        The rows see ``r`` on the window and ``r_ss`` after it, as the settle program's do; the
        filter's output still moves after ``M`` by what its tail box allows, so the spectrum is
        re-measured on the whole simulated input (:func:`optseek.vibration.residual_vibration`)
        when it is checked.
        """
        if self.vibration is None:
            return None
        rows = spectrum_rows(self.vibration, self.horizon, self.plants[0].dt, self.r_ss)
        return None if rows is None else (rows[0] @ Phi, rows[1], rows[2])
