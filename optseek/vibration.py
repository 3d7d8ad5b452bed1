"""Vibration constraints: bound an input's spectrum where a population's modes may lie.

A lightly damped mode at frequency ``w`` (rad/sample) rings after an input
stops moving with an amplitude proportional to the input's *excitation
spectrum*

    X(w) = sum_{k=0..M} dr(k) exp(-i w k),    dr(k) = r(k) - r(k-1),

(``r(-1) = 0``, ``r(M) = r_ss`` held forever), the undamped residual of
input shaping.  A plain step has ``|X(w)| = |r_ss|`` at every frequency, so
``|X(w)| / |r_ss|`` is the *residual vibration* as a fraction of a step's.
A population that declares its uncertain modes as frequency ranges
(:class:`ModeRange`, from ``Population.mode_ranges``) lets a program ask
``|X(w)| <= level |r_ss|`` over each range (:class:`VibrationLimit`):

* ``kind="polygon"``: at ``points`` frequencies per range, the disc
  ``|X| <= eps`` is replaced by the regular polygon with ``sides`` sides
  *inscribed* in it (``sides / 2`` two-sided rows ``|c_p' [Re X, Im X]| <=
  eps cos(pi / sides)``), so every feasible input meets the disc bound at
  those points; linear rows for HiGHS, DAQP and Clarabel alike;
* ``kind="derivative"``: ``X = 0`` and ``dX/dw = 0`` at each range's centre
  (the ZVD idea: zero vibration with zero slope), four equality rows per
  mode; cheaper, with no level.

Both are linear in ``r``: rows ``lo <= A r <= hi`` (:func:`spectrum_rows`).
The ``"vibration"`` objective of the programs minimizes the mean of
``|X(w)|^2`` over the ranges' frequencies (:func:`spectrum_matrix`), which keeps
the input quiet where the population is uncertain without fixing a level.
:func:`residual_vibration` evaluates ``|X| / |r_ss|`` of an input directly
(an independent route, used to check the rows).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .checks import is_int, is_real
from .errors import InputError

__all__ = [
    "DEFAULT_LEVEL",
    "DEFAULT_SIDES",
    "KINDS",
    "ModeRange",
    "VibrationLimit",
    "points_per_range",
    "residual_vibration",
    "spectrum_matrix",
    "spectrum_rows",
]

#: Residual vibration allowed over a declared range, as a fraction of a plain step's.
DEFAULT_LEVEL = 0.05
#: Sides of the polygon that replaces each disc ``|X(w)| <= eps``.
DEFAULT_SIDES = 8
#: Frequency points per range per unit of ``span * M / pi`` (``|X|`` varies on the scale ``pi / M``).
POINTS_PER_BIN = 4
#: Fewest and most frequency points per range.
MIN_POINTS, MAX_POINTS = 5, 64
#: The constraint kinds and what they ask.
KINDS: dict[str, str] = {
    "polygon": "|X(w)| <= level |r_ss| at points across each range (an inscribed polygon: linear rows)",
    "derivative": "X = 0 and dX/dw = 0 at each range's centre (ZVD-style equalities; no level)",
}


@dataclass(frozen=True)
class ModeRange:
    """A lightly damped mode whose frequency lies somewhere in ``[low_hz, high_hz]``.

    Attributes
    ----------
    low_hz, high_hz : float
        The range (Hz, continuous time; above Nyquist it aliases, which the spectrum does too).
    name : str
        What it is (``"mode 6 (5000 Hz)"``).
    """

    low_hz: float
    high_hz: float
    name: str = ""

    def __post_init__(self) -> None:
        for v in (self.low_hz, self.high_hz):
            if not is_real(v) or not math.isfinite(v) or v <= 0:
                raise InputError(f"a mode range needs positive, finite frequencies in Hz, got {v!r}")
        if self.high_hz < self.low_hz:
            raise InputError(f"a mode range needs low_hz <= high_hz, got [{self.low_hz:g}, {self.high_hz:g}]")
        object.__setattr__(self, "low_hz", float(self.low_hz))
        object.__setattr__(self, "high_hz", float(self.high_hz))

    @property
    def centre_hz(self) -> float:
        """The middle of the range."""
        return 0.5 * (self.low_hz + self.high_hz)

    def omegas(self, dt: float, n: int) -> np.ndarray:
        """``n`` frequencies (rad/sample) evenly across the range, ends included."""
        return 2 * np.pi * dt * np.linspace(self.low_hz, self.high_hz, n)


@dataclass(frozen=True)
class VibrationLimit:
    """Bound the residual vibration of an input over uncertain modes.

    Attributes
    ----------
    modes : tuple of ModeRange
        Where the modes may lie (``Population.mode_ranges(problem)`` gives a population's).
    level : float or None
        ``|X(w)| <= level |r_ss|`` over every range (``"polygon"``); ``0 < level``.  ``None``: no
        rows, only the ranges (for the ``"vibration"`` objective, which minimizes ``|X|^2`` there).
    kind : {"polygon", "derivative"}
        See :data:`KINDS`.
    sides : int
        Polygon sides (even, ``>= 4``).
    points : int or None
        Frequencies per range (default from the horizon: :func:`points_per_range`).
    """

    modes: tuple[ModeRange, ...]
    level: float | None = DEFAULT_LEVEL
    kind: str = "polygon"
    sides: int = DEFAULT_SIDES
    points: int | None = None

    def __post_init__(self) -> None:
        modes = tuple(self.modes) if isinstance(self.modes, (list, tuple)) else None
        if not modes or not all(isinstance(m, ModeRange) for m in modes):
            raise InputError(
                "vibration.modes must be a non-empty list of ModeRange (e.g. population.mode_ranges(problem))"
            )
        object.__setattr__(self, "modes", modes)
        if self.kind not in KINDS:
            raise InputError(f"unknown vibration kind {self.kind!r}; choose one of {', '.join(KINDS)}")
        if self.level is not None and (not is_real(self.level) or not (math.isfinite(self.level) and self.level > 0)):
            raise InputError(f"vibration level must be a positive fraction of a step's residual, got {self.level!r}")
        if not is_int(self.sides) or self.sides < 4 or self.sides % 2:
            raise InputError(f"vibration sides must be an even integer >= 4, got {self.sides!r}")
        if self.points is not None and (not is_int(self.points) or not 1 <= self.points <= 4096):
            raise InputError(f"vibration points must be an integer in [1, 4096], got {self.points!r}")

    def to_dict(self) -> dict[str, object]:
        """JSON-ready summary."""
        return {
            "kind": self.kind,
            "level": self.level,
            "sides": self.sides,
            "points": self.points,
            "modes": [{"low_hz": m.low_hz, "high_hz": m.high_hz, "name": m.name} for m in self.modes],
        }


def points_per_range(mode: ModeRange, dt: float, horizon: int) -> int:
    """Frequencies needed across ``mode`` for an input of ``horizon`` samples (``|X|`` moves on the scale ``pi/M``).

    Parameters
    ----------
    mode : ModeRange
        The frequency range.
    dt : float
        The sample time.
    horizon : int
        The input's free samples ``M``.

    Returns
    -------
    int
        Frequencies to check across the range.
    """
    span = 2 * np.pi * dt * (mode.high_hz - mode.low_hz)
    return int(np.clip(math.ceil(POINTS_PER_BIN * span * horizon / np.pi) + 1, MIN_POINTS, MAX_POINTS))


def _exp_rows(omegas: np.ndarray, M: int, power: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``Re`` and ``Im`` of ``sum_k k^power dr(k) e^{-i w k}`` as rows on ``dr(0..M)``."""
    k = np.arange(M + 1, dtype=float)
    ph = np.outer(omegas, k)
    w = k**power
    return np.cos(ph) * w, -np.sin(ph) * w


def _on_r(C: np.ndarray, r_ss: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``C dr`` on the increments ``dr(0..M)`` as ``A r + shift`` on ``r(0..M-1)``.

    ``dr = D r + e`` with ``e = r_ss`` in the last increment, so ``c' dr = (c' D) r + c_M r_ss``
    with ``(c' D)_j = c_j - c_{j+1}``.
    """
    M = C.shape[1] - 1
    return C[:, :M] - C[:, 1:], C[:, M] * r_ss


def spectrum_matrix(
    limit: VibrationLimit, horizon: int, dt: float, r_ss: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(R, s, freqs_hz)``: ``R r + s`` stacks ``Re X`` and ``Im X`` at the frequencies of every range.

    Parameters
    ----------
    limit : VibrationLimit
        The ranges (and level).
    horizon : int
        The input's free samples ``M``.
    dt : float
        The sample time.
    r_ss : float
        The input's final value.

    Returns
    -------
    tuple of ndarray
        ``(R, s, freqs_hz)``.
    """
    freqs = np.concatenate(
        [np.linspace(m.low_hz, m.high_hz, limit.points or points_per_range(m, dt, horizon)) for m in limit.modes]
    )
    re, im = _exp_rows(2 * np.pi * dt * freqs, horizon)
    R, s = _on_r(np.vstack([re, im]), r_ss)
    return R, s, freqs


def spectrum_rows(
    limit: VibrationLimit, horizon: int, dt: float, r_ss: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Rows ``lo <= A r <= hi`` on ``r(0..M-1)`` that enforce ``limit`` (see the module docstring).

    ``None`` for a ``"polygon"`` limit without a level (the ranges are then for the objective only).

    Parameters
    ----------
    limit : VibrationLimit
        The ranges (and level).
    horizon : int
        The input's free samples ``M``.
    dt : float
        The sample time.
    r_ss : float
        The input's final value.

    Returns
    -------
    tuple of ndarray or None
        ``(A, lo, hi)``.
    """
    if limit.level is None and limit.kind == "polygon":
        return None
    M = horizon
    blocks, lo, hi = [], [], []
    for mode in limit.modes:
        if limit.kind == "derivative":
            w = np.array([2 * np.pi * dt * mode.centre_hz])
            for power in (0, 1):
                re, im = _exp_rows(w, M, power)
                blocks += [re, im]
                lo += [np.zeros(1), np.zeros(1)]
                hi += [np.zeros(1), np.zeros(1)]
            continue
        n = limit.points or points_per_range(mode, dt, M)
        re, im = _exp_rows(mode.omegas(dt, n), M)
        assert limit.level is not None
        eps = limit.level * abs(r_ss) * math.cos(math.pi / limit.sides)  # the inscribed polygon's inner radius
        for p in range(limit.sides // 2):
            th = 2 * np.pi * p / limit.sides
            blocks.append(math.cos(th) * re + math.sin(th) * im)
            lo.append(np.full(n, -eps))
            hi.append(np.full(n, eps))
    A, shift = _on_r(np.vstack(blocks), r_ss)
    return A, np.concatenate(lo) - shift, np.concatenate(hi) - shift


def residual_vibration(r: np.ndarray, r_ss: float, freqs_hz: np.ndarray, dt: float) -> np.ndarray:
    """``|X(w)| / |r_ss|`` of the input ``r`` (then ``r_ss``) at ``freqs_hz``, summed directly.

    An independent route to what :func:`spectrum_rows` constrains: the
    increments are formed from the input and summed against complex exponentials.

    Parameters
    ----------
    r : ndarray
        The input's free samples.
    r_ss : float
        Its final value (nonzero).
    freqs_hz : ndarray
        The frequencies.
    dt : float
        The sample time.

    Returns
    -------
    ndarray
        ``|X(w)| / |r_ss|`` at each frequency.
    """
    values = {"r": r, "freqs_hz": freqs_hz, "r_ss": r_ss, "dt": dt}
    try:
        arrays = {k: np.asarray(v, dtype=float) for k, v in values.items()}
    except (TypeError, ValueError):
        raise InputError("residual_vibration needs numbers: r and freqs_hz arrays, r_ss and dt scalars") from None
    for k, v in arrays.items():
        if not np.all(np.isfinite(v)) or (k in ("r", "freqs_hz") and v.ndim != 1) or (k in ("r_ss", "dt") and v.ndim):
            raise InputError(
                f"residual_vibration: {k} must be finite and {'1-D' if k in ('r', 'freqs_hz') else 'a scalar'}"
            )
    if arrays["r_ss"] == 0 or arrays["dt"] <= 0:
        raise InputError("residual_vibration: r_ss must be non-zero (the spectrum is relative to it) and dt positive")
    dr = np.diff(np.concatenate([[0.0], arrays["r"], [float(arrays["r_ss"])]]))
    z = np.exp(-1j * np.outer(2 * np.pi * float(arrays["dt"]) * arrays["freqs_hz"], np.arange(dr.size)))
    return np.abs(z @ dr) / abs(float(arrays["r_ss"]))
