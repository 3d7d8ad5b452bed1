"""Uncertainty sets: what a population claims to cover, not only what it samples.

A robust design is a claim about the range a user states (+/-15 % loop gain,
+/-5 % mode frequency), so a population describes that range as data: its
:class:`Parameter` s (a name, a range, the nominal value, and whether the
range is spread linearly or logarithmically) form an :class:`UncertaintySet`,
a box (``kind = "box"``) or a finite list of models (``kind = "finite"``).

Points of the set are dictionaries ``{name: value}``; a population turns one
into a closed loop with ``Population.member_at``.  The set gives three
deterministic families of points that random members never reach:

* :meth:`UncertaintySet.vertices`, the corners.  A box of ``n`` parameters has
  ``2^n`` of them; up to :data:`FULL_VERTICES_MAX` parameters every corner is
  taken, beyond that the population's own rule (``vertex_groups``): every
  group's corners with the other parameters nominal, plus the combinations
  in which every group sits at the same corner (for the resonance population
  a group is one mode: ``8 m + 8`` vertices for ``m`` modes);
* :meth:`UncertaintySet.grid`, a space-filling design that includes the
  vertices: a uniform grid in one dimension, the vertices plus an unscrambled
  Halton sequence (:class:`scipy.stats.qmc.Halton`) in several;
* :meth:`UncertaintySet.from_unit` / :meth:`UncertaintySet.to_unit`, the map
  between the box and ``[0, 1]^n`` on which the adversarial search works
  (logarithmic parameters map through their logarithm).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .checks import is_int, is_real
from .errors import InputError

__all__ = ["FULL_VERTICES_MAX", "GRID_MAX", "SCALES", "Parameter", "Point", "UncertaintySet"]

#: Up to this many parameters every corner of the box is a vertex (2^10 = 1024 of them).
FULL_VERTICES_MAX = 10
#: Largest grid a caller may ask for (each point is one closed loop to build and simulate).
GRID_MAX = 100_000

#: How a parameter's points may be spread.
SCALES = ("linear", "log")
#: A point of an uncertainty set: parameter name -> value.
Point = dict[str, float]


@dataclass(frozen=True)
class Parameter:
    """One uncertain parameter: ``low <= value <= high``, ``nominal`` inside, spread ``"linear"`` or ``"log"``.

    Parameters
    ----------
    name : str
        The parameter's name (a column of a study's table).
    low, high, nominal : float
        Its range and nominal value, ``low <= nominal <= high``.
    scale : {"linear", "log"}
        How points are spread (log: positive ranges, factors).

    Raises
    ------
    InputError
        For a range or nominal value that is not finite, not ordered, or not positive for ``"log"``, and
        for a scale other than ``"linear"`` and ``"log"``.
    """

    name: str
    low: float
    high: float
    nominal: float
    scale: Literal["linear", "log"] = "linear"

    def __post_init__(self) -> None:
        if self.scale not in SCALES:  # anything else would silently spread points linearly
            raise InputError(f"parameter {self.name}: scale must be 'linear' or 'log', got {self.scale!r}")
        for what in ("low", "high", "nominal"):
            v = getattr(self, what)
            if not is_real(v) or not np.isfinite(v):
                raise InputError(f"parameter {self.name}: {what} must be a finite number, got {v!r}")
        if self.low > self.high:
            raise InputError(f"parameter {self.name}: low = {self.low} exceeds high = {self.high}")
        if self.scale == "log" and self.low <= 0:
            raise InputError(f"parameter {self.name}: a logarithmic range needs low > 0, got {self.low}")
        if not self.low <= self.nominal <= self.high:  # the nominal point is a point of the set
            raise InputError(f"parameter {self.name}: nominal = {self.nominal} lies outside [{self.low}, {self.high}]")

    @property
    def width(self) -> float:
        """``high - low``."""
        return self.high - self.low

    def to_unit(self, v: float) -> float:
        """``v`` on ``[0, 1]`` (0 at ``low``); a degenerate range maps to 0."""
        if self.high == self.low:
            return 0.0
        if self.scale == "log":
            return float(np.log(v / self.low) / np.log(self.high / self.low))
        return float((v - self.low) / self.width)

    def from_unit(self, u: float) -> float:
        """The value at ``u`` in ``[0, 1]`` (clipped into the range)."""
        u = float(np.clip(u, 0.0, 1.0))
        if self.scale == "log":
            return float(np.clip(self.low * (self.high / self.low) ** u, self.low, self.high))
        return float(np.clip(self.low + u * self.width, self.low, self.high))


@dataclass(frozen=True)
class UncertaintySet:
    """The set a population covers: a box of :class:`Parameter` s, or a finite list of models.

    Attributes
    ----------
    kind : {"box", "finite"}
        A box, or ``count`` given models (one parameter ``model``, the index).
    parameters : tuple of Parameter
        The box's axes (for ``"finite"``: ``model`` from 0 to ``count - 1``).
    vertex_groups : tuple of tuple of str
        Groups of parameters whose corners are combined (see the module docstring); empty:
        each parameter is its own group.
    count : int
        For ``"finite"``: the number of models.
    """

    kind: Literal["box", "finite"]
    parameters: tuple[Parameter, ...]
    vertex_groups: tuple[tuple[str, ...], ...] = ()
    count: int = 0

    @property
    def names(self) -> tuple[str, ...]:
        """The parameter names, in order."""
        return tuple(p.name for p in self.parameters)

    @property
    def nominal(self) -> Point:
        """The nominal point."""
        return {p.name: p.nominal for p in self.parameters}

    def describe(self) -> dict[str, Any]:
        """The set as JSON data: kind, and each parameter's range, nominal value and scale."""
        if self.kind == "finite":
            return {"kind": "finite", "models": self.count}
        return {
            "kind": "box",
            "parameters": [
                {"name": p.name, "low": p.low, "high": p.high, "nominal": p.nominal, "scale": p.scale}
                for p in self.parameters
            ],
        }

    def check(self, point: Mapping[str, Any]) -> Point:
        """``point`` validated: exactly the set's names, each a finite number within its range.

        Raises
        ------
        InputError
            Naming the missing, unknown or out-of-range parameter.
        """
        if not isinstance(point, Mapping):
            raise InputError(f"a point of the uncertainty set is a mapping name -> value, got {type(point).__name__}")
        unknown = sorted(set(point) - set(self.names))
        missing = [n for n in self.names if n not in point]
        if unknown or missing:
            raise InputError(
                f"the point must give exactly the parameters {', '.join(self.names)}"
                + (f"; unknown: {', '.join(map(str, unknown))}" if unknown else "")
                + (f"; missing: {', '.join(missing)}" if missing else "")
            )
        out: Point = {}
        for p in self.parameters:
            v = point[p.name]
            if not is_real(v) or not np.isfinite(v):
                raise InputError(f"parameter {p.name} must be a finite number, got {v!r}")
            tol = 1e-12 * max(1.0, abs(p.low), abs(p.high))  # values written to JSON and read back
            if not p.low - tol <= v <= p.high + tol:
                raise InputError(f"parameter {p.name} = {v} lies outside its range [{p.low}, {p.high}]")
            if self.kind == "finite" and float(v) != int(v):
                raise InputError(f"parameter {p.name} is a model index, got {v!r}")
            out[p.name] = float(np.clip(v, p.low, p.high))
        return out

    def to_unit(self, point: Mapping[str, float]) -> np.ndarray:
        """The point on ``[0, 1]^n``."""
        return np.array([p.to_unit(point[p.name]) for p in self.parameters])

    def from_unit(self, u: Sequence[float] | np.ndarray) -> Point:
        """The point at ``u`` in ``[0, 1]^n`` (clipped into the box)."""
        return {p.name: p.from_unit(x) for p, x in zip(self.parameters, np.asarray(u, float), strict=True)}

    def vertices(self) -> list[Point]:
        """The corners (all of them up to :data:`FULL_VERTICES_MAX` parameters, else the group rule)."""
        if self.kind == "finite":
            return [{"model": float(i)} for i in range(self.count)]
        params = [p for p in self.parameters if p.high > p.low]
        if not params:
            return [self.nominal]
        if len(params) <= FULL_VERTICES_MAX:
            corners = itertools.product(*[(p.low, p.high) for p in params])
            return _unique([self.nominal | dict(zip([p.name for p in params], c, strict=True)) for c in corners])
        groups = self.vertex_groups or tuple((p.name,) for p in params)
        by_name = {p.name: p for p in params}
        out: list[Point] = []
        for g in groups:  # each group's corners with the rest nominal
            names = [n for n in g if n in by_name]
            for c in itertools.product(*[(by_name[n].low, by_name[n].high) for n in names]):
                out.append(self.nominal | dict(zip(names, c, strict=True)))
        # every group at the same corner: the parameters' positions in their groups are the corner's axes
        width = max(len(g) for g in groups)
        for c in itertools.product((0, 1), repeat=width):
            pt = self.nominal
            for g in groups:
                for pos, n in enumerate(g):
                    if n in by_name:
                        pt = pt | {n: by_name[n].high if c[pos] else by_name[n].low}
            out.append(pt)
        return _unique(out)

    def grid(self, n: int) -> list[Point]:
        """A deterministic space-filling design that includes the vertices.

        One dimension: ``max(n, 2)`` evenly spaced values from ``low`` to ``high`` (in the
        parameter's scale).  Several: the vertices, then the first ``n`` points of the
        unscrambled Halton sequence (so ``n`` points inside the box besides the corners).
        ``"finite"``: every model.
        """

        if not is_int(n) or n < 0 or n > GRID_MAX:
            raise InputError(f"the grid size must be an integer from 0 to {GRID_MAX}, got {n!r}")
        if self.kind == "finite" or n == 0:
            return self.vertices() if self.kind == "finite" else []
        free = [p for p in self.parameters if p.high > p.low]
        if len(free) <= 1:
            if not free:
                return [self.nominal]
            p = free[0]
            return [self.nominal | {p.name: p.from_unit(u)} for u in np.linspace(0.0, 1.0, max(int(n), 2))]
        from scipy.stats import qmc

        u = qmc.Halton(d=len(self.parameters), scramble=False).random(int(n) + 1)[1:]  # the first point is a corner
        return self.vertices() + [self.from_unit(row) for row in u]


def _unique(points: list[Point]) -> list[Point]:
    seen: set[tuple[float, ...]] = set()
    out = []
    for p in points:
        key = tuple(p.values())
        if key not in seen:
            seen.add(key)
            out.append(p)
    return out
